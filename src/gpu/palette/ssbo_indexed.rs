//! `ssbo-indexed`: every instance's palette back to back in one storage buffer range per frame
//! slot, bound once per frame (one dynamic offset); each draw pushes the index of its first bone
//! as a push constant (shaders/skin_ssbo_indexed.vert). One descriptor bind per frame instead of
//! one per draw, and no per-palette alignment padding.

use std::sync::Arc;

use ash::vk;
use glam::Mat4;

use super::layout::PaletteLayout;
use super::{Palette, PaletteSource, PaletteSpec, UploadStrategy};
use crate::gpu::context::Context;
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use crate::gpu::error::GpuResult;
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;

const PALETTE: Palette = Palette::Matrices(UploadStrategy::SsboIndexed);

pub struct SsboIndexed {
    spec: PaletteSpec,
    /// The palettes of a frame slot back to back, without padding: a draw finds its palette by
    /// index, not by offset.
    layout: PaletteLayout,
    /// One slice per frame slot, holding `spec.instances` palettes; the ring aligns the slices.
    ring: UniformRing,
    set: vk::DescriptorSet,
    _pool: DescriptorPool,
    set_layout: DescriptorSetLayout,
}

impl SsboIndexed {
    pub fn new(ctx: &Arc<Context>, spec: PaletteSpec) -> GpuResult<SsboIndexed> {
        let props = PALETTE.properties();
        let kind = props.descriptor;
        let layout = PaletteLayout::of(&spec, props.encoding, 1);
        let frame_bytes = layout.payload(spec.instances);
        let ring = UniformRing::new(ctx, "ssbo-indexed palettes", frame_bytes, spec.frames, kind)?;
        let set_layout = DescriptorSetLayout::new(
            ctx,
            "ssbo-indexed set layout",
            &[vk::DescriptorSetLayoutBinding::default()
                .binding(spec.binding)
                .descriptor_type(kind)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX)],
            vk::DescriptorSetLayoutCreateFlags::empty(),
        )?;
        let pool = DescriptorPool::new(
            ctx,
            "ssbo-indexed descriptors",
            1,
            &[vk::DescriptorPoolSize {
                ty: kind,
                descriptor_count: 1,
            }],
        )?;
        let set = pool.allocate("ssbo-indexed set", &set_layout)?;
        // The descriptor covers a whole frame's palettes; the dynamic offset picks the frame.
        descriptor::write_buffer(
            ctx,
            set,
            spec.binding,
            kind,
            ring.buffer().raw(),
            0,
            frame_bytes,
        );
        Ok(SsboIndexed {
            spec,
            layout,
            ring,
            set,
            _pool: pool,
            set_layout,
        })
    }
}

impl PaletteSource for SsboIndexed {
    fn palette(&self) -> Palette {
        PALETTE
    }

    fn set_layout(&self) -> vk::DescriptorSetLayout {
        self.set_layout.raw()
    }

    fn vertex_shader(&self) -> &'static [u8] {
        PALETTE.properties().shader
    }

    fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        let instances = self.layout.count(palettes)?;
        let len = self.layout.payload(instances);
        let slot = self.layout.frame_slot(frame);
        let dst = self.ring.slice_mut(slot)?;
        let encoding = PALETTE.properties().encoding;
        self.layout
            .scatter(encoding, palettes, &mut dst[..len as usize]);
        self.ring.flush(slot, len)
    }

    fn bind_frame(&self, rec: &Recorder<'_>, layout: &PipelineLayout, frame: u32) {
        let offset = self.ring.offset(self.layout.frame_slot(frame));
        rec.bind_descriptor_sets(layout, self.spec.set, &[self.set], &[offset]);
    }

    fn bind_instance(
        &self,
        rec: &Recorder<'_>,
        layout: &PipelineLayout,
        _frame: u32,
        instance: u32,
    ) -> GpuResult<()> {
        let bone_base = instance * self.layout.entries();
        rec.push_constants(
            layout,
            self.spec.push_stages,
            self.spec.push_offset,
            &bone_base.to_ne_bytes(),
        );
        Ok(())
    }

    fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.ring.buffer().memory_properties()
    }

    fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.layout.payload(instances)
    }
}
