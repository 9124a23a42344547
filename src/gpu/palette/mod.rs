//! How per-instance palettes reach the vertex shader: the upload strategies behind the
//! `PaletteSource` trait that the skinned renderer drives. `marionette render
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
//! | `instanced` | host-visible ring, one storage range per frame | `gl_InstanceIndex` of one draw for all |
//!
//! Their fixed facts (name, entry encoding, descriptor type, shader, what the device must offer)
//! are rows of one table (`properties`), and every slot, offset and size comes from one
//! `PaletteLayout` (`layout`). Dual quaternion skinning's palette (`Palette::DualQuats`) is a
//! different palette rather than an upload strategy: it has one row of its own and travels the
//! `ubo-dynamic` way. `cpu-skinning`, which `bench` measures beside the strategies, uploads
//! skinned vertices instead of a palette (`VertexStream` here, the skinning in
//! `crate::skin::batch`; the render layer chooses between them).
//!
//! The palette set is descriptor set `spec.set`; the renderer owns the sets before it.
//! Frame slots: the caller writes slot `frame` only after the fence of the submission that last
//! read it has signalled (the same rule as `UniformRing`).

mod device_palette;
mod dynamic_palette;
mod encoding;
mod indexed;
mod layout;
mod packed;
mod properties;
mod push_descriptor;
mod staging_copy;
mod update_buffer;
mod vertex_stream;

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::context::Context;
use super::descriptor::BufferSet;
use super::error::{GpuError, GpuResult};
use super::pipeline::PipelineLayout;
use super::recorder::Recorder;
use dynamic_palette::DynamicPalette;
use indexed::IndexedPalette;
use push_descriptor::PushDescriptor;
use staging_copy::StagingCopy;
use update_buffer::UpdateBuffer;

pub use encoding::Encoding;
pub use layout::{PaletteLayout, offset_alignment};
pub use packed::PackedPalettes;
pub use properties::{Palette, PaletteProperties, Requirement, UploadStrategy};
pub use vertex_stream::VertexStream;

/// The descriptor set of a palette the vertex shader reads through `spec`'s binding, of
/// `kind`, over one palette of `buffer` (`layout.palette_bytes()`; for a dynamic descriptor the
/// dynamic offset picks which).
fn one_palette_set(
    ctx: &Arc<Context>,
    name: &str,
    spec: &PaletteSpec,
    kind: vk::DescriptorType,
    buffer: vk::Buffer,
    layout: &PaletteLayout,
) -> GpuResult<BufferSet> {
    BufferSet::new(
        ctx,
        name,
        spec.binding,
        kind,
        vk::ShaderStageFlags::VERTEX,
        buffer,
        layout.palette_bytes(),
    )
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

/// Where the draws of one frame bind their palettes: the command buffer inside the pass, the
/// pipeline layout whose set `spec.set` is the palette set, and the frame slot.
#[derive(Clone, Copy)]
pub struct FrameBinding<'a> {
    pub rec: &'a Recorder<'a>,
    pub layout: &'a PipelineLayout,
    pub frame: u32,
}

/// One way of uploading per-instance palettes, as the renderer drives it each frame:
/// `write` (host), then inside the command buffer `record_transfers` (before the rendering pass),
/// `bind_frame` once and `bind_instance` before each draw.
pub trait PaletteSource {
    /// The palette this source uploads (its row of the properties table).
    fn palette(&self) -> Palette;

    /// The layout of the palette's descriptor set (set `spec.set` of the pipeline layout).
    fn set_layout(&self) -> vk::DescriptorSetLayout;

    /// The SPIR-V of the skinning vertex shader that reads this layout: the palette's row of
    /// the properties table names it.
    fn vertex_shader(&self) -> &'static [u8] {
        self.palette().properties().shader
    }

    /// Writes frame slot `frame`'s palettes: `palettes` holds `instances` palettes of
    /// `spec.entries` matrices each, back to back.
    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()>;

    /// Records what moves the written bytes to where the shader reads them, with its barriers
    /// (outside the rendering pass). Nothing for the strategies the shader reads in place.
    fn record_transfers(&self, _rec: &Recorder<'_>, _frame: u32) -> GpuResult<()> {
        Ok(())
    }

    /// Binds what every draw of the frame shares (inside the pass, before the first draw).
    fn bind_frame(&self, _at: FrameBinding<'_>) {}

    /// Whether one draw with `instanceCount` = the frame's instances draws them all (the shader
    /// finds each palette from `gl_InstanceIndex`); otherwise each instance is a draw of its own,
    /// after `bind_instance`.
    fn draws_every_instance_at_once(&self) -> bool {
        false
    }

    /// Points the next draw at palette `instance` of the frame slot `at.frame`.
    fn bind_instance(&self, at: FrameBinding<'_>, instance: u32) -> GpuResult<()>;

    /// The property flags of the memory the host writes (the ring or the staging buffer).
    fn memory_properties(&self) -> vk::MemoryPropertyFlags;

    /// Bytes the host writes for `instances` palettes in one frame (payload, no padding).
    fn bytes_per_frame(&self, instances: u32) -> u64;
}

/// Creates the source that uploads `palette`: one implementation per way up, chosen here, each
/// reading the rest of what it needs from `palette.properties()`.
pub fn create(
    ctx: &Arc<Context>,
    palette: Palette,
    spec: PaletteSpec,
) -> GpuResult<Box<dyn PaletteSource>> {
    spec.check()?;
    if let Some(reason) = palette.properties().requires.unmet(ctx) {
        return Err(GpuError::Unsupported(reason));
    }
    use UploadStrategy::{
        Instanced, PushDescriptor as Push, SsboDynamic, SsboIndexed, StagingCopy as Staging,
        UboDynamic, UboMat3x4, UpdateBuffer as Update,
    };
    // The dynamic-offset ring serves every palette that differs only in its table row.
    Ok(match palette {
        Palette::DualQuats | Palette::Matrices(UboDynamic | SsboDynamic | UboMat3x4) => {
            Box::new(DynamicPalette::new(ctx, palette, spec)?)
        }
        Palette::Matrices(strategy @ (SsboIndexed | Instanced)) => {
            Box::new(IndexedPalette::new(ctx, strategy, spec)?)
        }
        Palette::Matrices(Push) => Box::new(PushDescriptor::new(ctx, spec)?),
        Palette::Matrices(Staging) => Box::new(StagingCopy::new(ctx, spec)?),
        Palette::Matrices(Update) => Box::new(UpdateBuffer::new(ctx, spec)?),
    })
}
