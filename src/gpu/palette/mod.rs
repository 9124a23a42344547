//! How per-instance matrix palettes reach the vertex shader: one upload strategy per file,
//! behind the `PaletteSource` trait that the skinned renderer drives. `marionette render
//! --upload STRATEGY` picks one; `marionette bench` measures them side by side
//! (docs/profiling.md).
//!
//! Every strategy offers the same thing: `instances` palettes of `entries` matrices each, written
//! once per frame, and a way to point draw `i` at palette `i`. They differ in where the bytes
//! live, how the host writes them, what is recorded to move them, and how a draw finds its
//! palette:
//!
//! | strategy | memory the shader reads | how a draw finds its palette |
//! | --- | --- | --- |
//! | `ubo-dynamic` | host-visible ring, uniform buffer | dynamic offset |
//! | `ssbo-dynamic` | host-visible ring, storage buffer | dynamic offset |
//! | `ssbo-indexed` | host-visible ring, one storage range per frame | push constant base index |
//! | `push-descriptor` | host-visible ring, uniform buffer | `vkCmdPushDescriptorSetKHR` per draw |
//! | `staging-copy` | device-local uniform buffer, filled by `vkCmdCopyBuffer` | dynamic offset |
//! | `update-buffer` | device-local uniform buffer, filled by `vkCmdUpdateBuffer` | dynamic offset |
//! | `ubo-mat3x4` | host-visible ring, uniform buffer, 48-byte entries | dynamic offset |
//!
//! The eighth, `cpu-skinning`, uploads skinned vertices instead of palettes
//! (`VertexStream` here, the skinning in `crate::skin::batch`).
//!
//! The palette set is descriptor set `spec.set`; the renderer owns the sets before it.
//! Frame slots: the caller writes slot `frame` only after the fence of the submission that last
//! read it has signalled (the same rule as `UniformRing`).

mod device_palette;
mod dynamic_palette;
mod encoding;
mod push_descriptor;
mod ssbo_dynamic;
mod ssbo_indexed;
mod staging_copy;
mod ubo_dualquat;
mod ubo_dynamic;
mod ubo_mat3x4;
mod update_buffer;
mod vertex_stream;

use std::fmt;
use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::context::Context;
use super::error::{GpuError, GpuResult};
use super::pipeline::PipelineLayout;
use super::recorder::Recorder;

pub use encoding::Encoding;
pub use vertex_stream::VertexStream;

/// The eight ways of getting animation to the vertex shader that `bench` compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub enum UploadStrategy {
    #[default]
    UboDynamic,
    SsboDynamic,
    SsboIndexed,
    PushDescriptor,
    StagingCopy,
    UpdateBuffer,
    UboMat3x4,
    CpuSkinning,
    /// Dual quaternion skinning's palette (`--skinning dqs`): 2 vec4 a bone in a dynamic UBO.
    /// A skinning method rather than an upload path, so not in `ALL`: `bench` compares LBS
    /// uploads, which must all render the same image.
    UboDualQuat,
}

impl UploadStrategy {
    pub const ALL: [UploadStrategy; 8] = [
        UploadStrategy::UboDynamic,
        UploadStrategy::SsboDynamic,
        UploadStrategy::SsboIndexed,
        UploadStrategy::PushDescriptor,
        UploadStrategy::StagingCopy,
        UploadStrategy::UpdateBuffer,
        UploadStrategy::UboMat3x4,
        UploadStrategy::CpuSkinning,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            UploadStrategy::UboDynamic => "ubo-dynamic",
            UploadStrategy::SsboDynamic => "ssbo-dynamic",
            UploadStrategy::SsboIndexed => "ssbo-indexed",
            UploadStrategy::PushDescriptor => "push-descriptor",
            UploadStrategy::StagingCopy => "staging-copy",
            UploadStrategy::UpdateBuffer => "update-buffer",
            UploadStrategy::UboMat3x4 => "ubo-mat3x4",
            UploadStrategy::CpuSkinning => "cpu-skinning",
            UploadStrategy::UboDualQuat => "ubo-dualquat",
        }
    }

    pub fn from_name(name: &str) -> Option<UploadStrategy> {
        UploadStrategy::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Bytes of one palette entry as this strategy uploads it (0: no palette is uploaded).
    pub fn entry_bytes(self) -> u64 {
        match self {
            UploadStrategy::UboMat3x4 => 48,
            UploadStrategy::UboDualQuat => 32,
            UploadStrategy::CpuSkinning => 0,
            _ => 64,
        }
    }

    /// Why this device cannot run the strategy, if it cannot.
    pub fn unsupported_reason(self, ctx: &Context) -> Option<String> {
        match self {
            UploadStrategy::PushDescriptor if ctx.push_descriptor().is_none() => Some(format!(
                "{} does not offer VK_KHR_push_descriptor",
                ctx.info().name
            )),
            _ => None,
        }
    }
}

impl fmt::Display for UploadStrategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What a palette source holds and where the shader expects it.
#[derive(Clone, Copy, Debug)]
pub struct PaletteSpec {
    /// Matrices per palette (one palette per instance).
    pub entries: u32,
    /// Palettes per frame: the most instances any frame draws.
    pub instances: u32,
    /// Frame slots (frames in flight).
    pub frames: u32,
    /// The descriptor set and binding the shader reads the palette from.
    pub set: u32,
    pub binding: u32,
    /// The most entries the shader's uniform block declares (uniform-buffer strategies).
    pub max_entries: u32,
    /// Byte offset of the `uint` base index in the push constants (ssbo-indexed), and the
    /// stages of the pipeline layout's push-constant range that holds it.
    pub push_offset: u32,
    pub push_stages: vk::ShaderStageFlags,
}

impl PaletteSpec {
    fn check(&self) -> GpuResult<()> {
        if self.entries == 0 || self.instances == 0 || self.frames == 0 {
            return Err(GpuError::Unsupported(format!(
                "a palette needs at least one entry, instance and frame (got {self:?})"
            )));
        }
        Ok(())
    }
}

/// The number of palettes in `palettes`: a whole number of palettes, at most `spec.instances`.
pub(crate) fn check_palette_len(spec: &PaletteSpec, palettes: &[Mat4]) -> GpuResult<u32> {
    let entries = spec.entries as usize;
    let instances = palettes.len() / entries;
    if palettes.len() % entries != 0 || instances == 0 || instances > spec.instances as usize {
        return Err(GpuError::Unsupported(format!(
            "{} matrices are not 1 to {} palettes of {} entries",
            palettes.len(),
            spec.instances,
            spec.entries
        )));
    }
    Ok(instances as u32)
}

/// One way of uploading per-instance palettes, as the renderer drives it each frame:
/// `write` (host), then inside the command buffer `record_transfers` (before the rendering pass),
/// `bind_frame` once and `bind_instance` before each draw.
pub trait PaletteSource {
    fn strategy(&self) -> UploadStrategy;

    /// The layout of the palette's descriptor set (set `spec.set` of the pipeline layout).
    fn set_layout(&self) -> vk::DescriptorSetLayout;

    /// The SPIR-V of the skinning vertex shader that reads this layout.
    fn vertex_shader(&self) -> &'static [u8];

    /// Writes frame slot `frame`'s palettes: `palettes` holds `instances` palettes of
    /// `spec.entries` matrices each, back to back.
    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()>;

    /// Records what moves the written bytes to where the shader reads them, with its barriers
    /// (outside the rendering pass). Nothing for the strategies the shader reads in place.
    fn record_transfers(&self, _rec: &Recorder<'_>, _frame: u32) -> GpuResult<()> {
        Ok(())
    }

    /// Binds what every draw of the frame shares (inside the pass, before the first draw).
    fn bind_frame(&self, _rec: &Recorder<'_>, _layout: &PipelineLayout, _frame: u32) {}

    /// Points the next draw at palette `instance` of frame slot `frame`.
    fn bind_instance(
        &self,
        rec: &Recorder<'_>,
        layout: &PipelineLayout,
        frame: u32,
        instance: u32,
    ) -> GpuResult<()>;

    /// The property flags of the memory the host writes (the ring or the staging buffer).
    fn memory_properties(&self) -> vk::MemoryPropertyFlags;

    /// Bytes the host writes for `instances` palettes in one frame (payload, no padding).
    fn bytes_per_frame(&self, instances: u32) -> u64;
}

/// Creates the palette source of `strategy` (not `cpu-skinning`, which uploads vertices through
/// a `VertexStream`).
pub fn create(
    ctx: &Arc<Context>,
    strategy: UploadStrategy,
    spec: PaletteSpec,
) -> GpuResult<Box<dyn PaletteSource>> {
    spec.check()?;
    if let Some(reason) = strategy.unsupported_reason(ctx) {
        return Err(GpuError::Unsupported(reason));
    }
    Ok(match strategy {
        UploadStrategy::UboDynamic => Box::new(ubo_dynamic::new(ctx, spec)?),
        UploadStrategy::SsboDynamic => Box::new(ssbo_dynamic::new(ctx, spec)?),
        UploadStrategy::SsboIndexed => Box::new(ssbo_indexed::SsboIndexed::new(ctx, spec)?),
        UploadStrategy::PushDescriptor => {
            Box::new(push_descriptor::PushDescriptor::new(ctx, spec)?)
        }
        UploadStrategy::StagingCopy => Box::new(staging_copy::StagingCopy::new(ctx, spec)?),
        UploadStrategy::UpdateBuffer => Box::new(update_buffer::UpdateBuffer::new(ctx, spec)?),
        UploadStrategy::UboMat3x4 => Box::new(ubo_mat3x4::new(ctx, spec)?),
        UploadStrategy::UboDualQuat => Box::new(ubo_dualquat::new(ctx, spec)?),
        UploadStrategy::CpuSkinning => {
            return Err(GpuError::Unsupported(
                "cpu-skinning uploads vertices (VertexStream), not a palette".into(),
            ));
        }
    })
}
