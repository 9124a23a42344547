//! `push-descriptor` (`VK_KHR_push_descriptor`): the palettes sit in a persistently mapped ring
//! as for ubo-dynamic, but no descriptor set exists: before each draw,
//! `vkCmdPushDescriptorSetKHR` writes the palette's buffer range straight into the command
//! buffer. Set 1's layout carries the PUSH_DESCRIPTOR flag, and its binding is a plain
//! (non-dynamic) uniform buffer, whose offset must still be a multiple of
//! `minUniformBufferOffsetAlignment`.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::layout::{PaletteLayout, offset_alignment};
use super::{FrameBinding, Palette, PaletteSource, PaletteSpec, UploadStrategy};
use crate::gpu::context::Context;
use crate::gpu::descriptor::{DescriptorSetLayout, layout_binding};
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::ring::UniformRing;

const PALETTE: Palette = Palette::Matrices(UploadStrategy::PushDescriptor);

pub struct PushDescriptor {
    spec: PaletteSpec,
    layout: PaletteLayout,
    /// One slice per (frame slot, instance), as in ubo-dynamic.
    ring: UniformRing,
    set_layout: DescriptorSetLayout,
}

impl PushDescriptor {
    pub fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<PushDescriptor> {
        if spec.entries > spec.max_entries {
            return Err(GpuError::Unsupported(format!(
                "push-descriptor: {} entries, but the shader's uniform block holds {}",
                spec.entries, spec.max_entries
            )));
        }
        let props = PALETTE.properties();
        let limits = ctx.limits();
        let layout = PaletteLayout::of(
            &spec,
            props.encoding,
            offset_alignment(limits, props.descriptor),
        );
        let palette_bytes = layout.palette_bytes();
        if palette_bytes > u64::from(limits.max_uniform_buffer_range) {
            return Err(GpuError::Unsupported(format!(
                "push-descriptor: a palette of {palette_bytes} bytes exceeds maxUniformBufferRange {}",
                limits.max_uniform_buffer_range
            )));
        }
        let ring = UniformRing::with_usage(
            ctx,
            "push-descriptor palettes",
            palette_bytes,
            layout.slots(),
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            layout.stride(),
        )?;
        let set_layout = DescriptorSetLayout::new(
            ctx,
            "push-descriptor set layout",
            &[layout_binding(
                spec.binding,
                props.descriptor,
                vk::ShaderStageFlags::VERTEX,
            )],
            vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR,
        )?;
        Ok(PushDescriptor {
            spec,
            layout,
            ring,
            set_layout,
        })
    }
}

impl PaletteSource for PushDescriptor {
    fn palette(&self) -> Palette {
        PALETTE
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set_layout.raw()
    }

    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let encoding = PALETTE.properties().encoding;
        self.layout
            .write_ring(&mut self.ring, frame, encoding, palettes)?;
        Ok(())
    }

    fn bind_instance(&self, at: FrameBinding<'_>, instance: u32) -> GpuResult<()> {
        at.rec.push_buffer_descriptor(
            at.layout,
            self.spec.set,
            self.spec.binding,
            PALETTE.properties().descriptor,
            self.ring.buffer(),
            self.layout.offset(at.frame, instance),
            self.layout.palette_bytes(),
        )
    }

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.ring.buffer().memory_properties()
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.layout.payload(instances)
    }
}
