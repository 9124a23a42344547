//! `Recorder`: a command buffer in the recording state, with one safe method per command that
//! marionette records. The render layer draws through it, so the `unsafe` of command recording
//! stays here.
//!
//! Every method takes the wrapper (`Buffer`, `Pipeline`, `PipelineLayout`, `TimestampPool`) of
//! each object it names, so the object is alive while the command is recorded. Keeping it alive
//! until the submission's fence has signalled is the owner's rule (docs/architecture.md,
//! "Ownership and destruction"). State rules that only the driver can see (a draw outside a
//! rendering pass, a missing binding) are the validation layer's to catch; the size and
//! alignment rules a method can check itself, it checks, and returns an error.

use std::cell::Cell;

use ash::vk;

use super::buffer::Buffer;
use super::context::Context;
use super::error::{GpuError, GpuResult};
use super::image::Scope;
use super::pipeline::{Pipeline, PipelineLayout};
use super::query::TimestampPool;

/// The one colour layer every copy in this project reads or writes.
const COLOR_LAYER: vk::ImageSubresourceLayers = vk::ImageSubresourceLayers {
    aspect_mask: vk::ImageAspectFlags::COLOR,
    mip_level: 0,
    base_array_layer: 0,
    layer_count: 1,
};

fn extent_3d(extent: vk::Extent2D) -> vk::Extent3D {
    vk::Extent3D {
        width: extent.width,
        height: extent.height,
        depth: 1,
    }
}

/// The most bytes one `vkCmdUpdateBuffer` may write (the Vulkan limit, not a device limit).
pub const UPDATE_BUFFER_MAX_BYTES: usize = 65536;

pub struct Recorder<'a> {
    ctx: &'a Context,
    cmd: vk::CommandBuffer,
    /// Draw and dispatch commands recorded so far: `bench` reports them per frame.
    draws: Cell<u32>,
    dispatches: Cell<u32>,
}

impl<'a> Recorder<'a> {
    /// Wraps `cmd`, which the caller has begun (see `CommandPool::record_with`).
    pub(crate) fn new(ctx: &'a Context, cmd: vk::CommandBuffer) -> Recorder<'a> {
        Recorder {
            ctx,
            cmd,
            draws: Cell::new(0),
            dispatches: Cell::new(0),
        }
    }

    /// The draw commands (`vkCmdDraw`, `vkCmdDrawIndexed`) recorded so far.
    pub fn draw_calls(&self) -> u32 {
        self.draws.get()
    }

    /// The `vkCmdDispatch` commands recorded so far.
    pub fn dispatches(&self) -> u32 {
        self.dispatches.get()
    }

    pub fn ctx(&self) -> &Context {
        self.ctx
    }

    /// The device this buffer records for. Private: every command goes through a method, so no
    /// safe function anywhere records into a raw handle.
    fn device(&self) -> &ash::Device {
        self.ctx.device()
    }

    pub fn begin_label(&self, label: &str) {
        self.ctx.begin_label(self.cmd, label);
    }

    pub fn end_label(&self) {
        self.ctx.end_label(self.cmd);
    }

    pub fn bind_graphics_pipeline(&self, pipeline: &Pipeline) {
        // SAFETY: the command buffer is recording; the pipeline is alive (borrowed).
        unsafe {
            self.device().cmd_bind_pipeline(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                pipeline.raw(),
            )
        };
    }

    pub fn bind_compute_pipeline(&self, pipeline: &Pipeline) {
        // SAFETY: the command buffer is recording; the pipeline is alive (borrowed).
        unsafe {
            self.device().cmd_bind_pipeline(
                self.cmd,
                vk::PipelineBindPoint::COMPUTE,
                pipeline.raw(),
            )
        };
    }

    /// Binds `sets` from `first_set` on for the graphics pipelines; one dynamic offset per
    /// dynamic descriptor, in order.
    pub fn bind_descriptor_sets(
        &self,
        layout: &PipelineLayout,
        first_set: u32,
        sets: &[vk::DescriptorSet],
        dynamic_offsets: &[u32],
    ) {
        self.bind_descriptor_sets_at(
            vk::PipelineBindPoint::GRAPHICS,
            layout,
            first_set,
            sets,
            dynamic_offsets,
        );
    }

    /// `bind_descriptor_sets` at any bind point (the compute pipelines' among them).
    pub fn bind_descriptor_sets_at(
        &self,
        bind_point: vk::PipelineBindPoint,
        layout: &PipelineLayout,
        first_set: u32,
        sets: &[vk::DescriptorSet],
        dynamic_offsets: &[u32],
    ) {
        // SAFETY: recording; the layout is alive and the sets were allocated with layouts
        // compatible with it by their owner, who keeps them alive until the fence.
        unsafe {
            self.device().cmd_bind_descriptor_sets(
                self.cmd,
                bind_point,
                layout.raw(),
                first_set,
                sets,
                dynamic_offsets,
            )
        };
    }

    pub fn push_constants(
        &self,
        layout: &PipelineLayout,
        stages: vk::ShaderStageFlags,
        offset: u32,
        bytes: &[u8],
    ) {
        // SAFETY: recording; the layout is alive; the range lies in the layout's push range
        // (the validation layer checks it).
        unsafe {
            self.device()
                .cmd_push_constants(self.cmd, layout.raw(), stages, offset, bytes)
        };
    }

    /// `VK_KHR_push_descriptor`: writes one buffer descriptor of `set` straight into the command
    /// buffer, with no descriptor set object.
    #[allow(clippy::too_many_arguments)]
    pub fn push_buffer_descriptor(
        &self,
        layout: &PipelineLayout,
        set: u32,
        binding: u32,
        kind: vk::DescriptorType,
        buffer: &Buffer,
        offset: u64,
        range: u64,
    ) -> GpuResult<()> {
        let push = self.ctx.push_descriptor().ok_or_else(|| {
            GpuError::Unsupported("this device does not offer VK_KHR_push_descriptor".into())
        })?;
        let info = [vk::DescriptorBufferInfo::default()
            .buffer(buffer.raw())
            .offset(offset)
            .range(range)];
        let write = [vk::WriteDescriptorSet::default()
            .dst_binding(binding)
            .descriptor_type(kind)
            .buffer_info(&info)];
        // SAFETY: recording; the extension is enabled (push_descriptor() is Some only then);
        // the layout's set `set` was created with the PUSH_DESCRIPTOR flag by the caller.
        unsafe {
            push.cmd_push_descriptor_set(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layout.raw(),
                set,
                &write,
            )
        };
        Ok(())
    }

    /// Binds vertex buffers from binding `first` on, each at its byte offset.
    pub fn bind_vertex_buffers(&self, first: u32, buffers: &[(&Buffer, u64)]) {
        let raw: Vec<vk::Buffer> = buffers.iter().map(|(b, _)| b.raw()).collect();
        let offsets: Vec<u64> = buffers.iter().map(|&(_, o)| o).collect();
        // SAFETY: recording; every buffer is alive (borrowed) and was created for vertex input.
        unsafe {
            self.device()
                .cmd_bind_vertex_buffers(self.cmd, first, &raw, &offsets)
        };
    }

    pub fn bind_index_buffer(&self, buffer: &Buffer, offset: u64, kind: vk::IndexType) {
        // SAFETY: recording; the buffer is alive and was created for index input.
        unsafe {
            self.device()
                .cmd_bind_index_buffer(self.cmd, buffer.raw(), offset, kind)
        };
    }

    /// Restricts drawing to `area` of the target: the viewport maps NDC onto it (depth 0..1) and
    /// the scissor clips to it. Used for side-by-side panels; `pass::begin_pass` sets the
    /// whole target.
    pub fn set_viewport(&self, area: vk::Rect2D) {
        let viewport = vk::Viewport {
            x: area.offset.x as f32,
            y: area.offset.y as f32,
            width: area.extent.width as f32,
            height: area.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        // SAFETY: recording; the pipelines declare viewport and scissor dynamic.
        unsafe {
            self.device().cmd_set_viewport(self.cmd, 0, &[viewport]);
            self.device().cmd_set_scissor(self.cmd, 0, &[area]);
        }
    }

    pub fn draw(&self, vertex_count: u32, instance_count: u32) {
        self.draws.set(self.draws.get() + 1);
        // SAFETY: recording inside a rendering pass with a pipeline bound (validation checks).
        unsafe {
            self.device()
                .cmd_draw(self.cmd, vertex_count, instance_count, 0, 0)
        };
    }

    pub fn draw_indexed(&self, index_count: u32, instance_count: u32) {
        self.draws.set(self.draws.get() + 1);
        // SAFETY: as in draw, with an index buffer bound.
        unsafe {
            self.device()
                .cmd_draw_indexed(self.cmd, index_count, instance_count, 0, 0, 0)
        };
    }

    /// `vkCmdDispatch` of `groups` workgroups (x, y, z).
    pub fn dispatch(&self, groups: [u32; 3]) {
        self.dispatches.set(self.dispatches.get() + 1);
        // SAFETY: recording outside a rendering pass with a compute pipeline bound (validation
        // checks the bindings; the counts are within the device's limits by the caller's check).
        unsafe {
            self.device()
                .cmd_dispatch(self.cmd, groups[0], groups[1], groups[2])
        };
    }

    pub fn copy_buffer(
        &self,
        src: &Buffer,
        dst: &Buffer,
        regions: &[vk::BufferCopy],
    ) -> GpuResult<()> {
        for r in regions {
            if r.src_offset + r.size > src.size() || r.dst_offset + r.size > dst.size() {
                return Err(GpuError::Unsupported(format!(
                    "copy of {} bytes from {:?}+{} to {:?}+{} overruns a buffer",
                    r.size,
                    src.name(),
                    r.src_offset,
                    dst.name(),
                    r.dst_offset
                )));
            }
        }
        // SAFETY: recording outside a rendering pass; both buffers are alive; the regions lie
        // inside them (checked above).
        unsafe {
            self.device()
                .cmd_copy_buffer(self.cmd, src.raw(), dst.raw(), regions)
        };
        Ok(())
    }

    /// `vkCmdUpdateBuffer`: the bytes travel inside the command buffer. At most
    /// `UPDATE_BUFFER_MAX_BYTES` per call, offset and size multiples of 4.
    pub fn update_buffer(&self, dst: &Buffer, offset: u64, bytes: &[u8]) -> GpuResult<()> {
        let len = bytes.len() as u64;
        if bytes.is_empty()
            || bytes.len() > UPDATE_BUFFER_MAX_BYTES
            || !len.is_multiple_of(4)
            || !offset.is_multiple_of(4)
            || offset + len > dst.size()
        {
            return Err(GpuError::Unsupported(format!(
                "vkCmdUpdateBuffer of {len} bytes at {offset} into {:?} ({} bytes): size must be 4..=65536 and a multiple of 4, offset a multiple of 4, inside the buffer",
                dst.name(),
                dst.size()
            )));
        }
        // SAFETY: recording outside a rendering pass; the buffer is alive and created with
        // TRANSFER_DST by its owner; size and offset satisfy the rules checked above.
        unsafe {
            self.device()
                .cmd_update_buffer(self.cmd, dst.raw(), offset, bytes)
        };
        Ok(())
    }

    /// Records buffer memory barriers (synchronization2). Callers comment what each orders.
    pub fn buffer_barriers(&self, barriers: &[vk::BufferMemoryBarrier2<'_>]) {
        // SAFETY: recording; the barriers name live buffers (their owners keep them).
        unsafe {
            self.device().cmd_pipeline_barrier2(
                self.cmd,
                &vk::DependencyInfo::default().buffer_memory_barriers(barriers),
            )
        };
    }

    /// Makes `buffer`'s whole contents, written by `stage` with `access` in this submission,
    /// visible to the host once the submission's fence signals: the one copy-to-host barrier
    /// (the readbacks' copies, the capture path's storage writes). Callers say what wrote.
    pub fn host_read_barrier(
        &self,
        buffer: &Buffer,
        stage: vk::PipelineStageFlags2,
        access: vk::AccessFlags2,
    ) {
        let host_read = Scope(vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ);
        self.buffer_barriers(&[buffer.barrier(
            0,
            vk::WHOLE_SIZE,
            (Scope(stage, access), host_read),
        )]);
    }

    /// Records image memory barriers (synchronization2). Crate-private: the barriers name raw
    /// images, so only this layer's wrappers (`RenderTarget`, `ShadowMap`, a swapchain image)
    /// build them; callers comment what each orders.
    pub(crate) fn image_barriers(&self, barriers: &[vk::ImageMemoryBarrier2<'_>]) {
        // SAFETY: recording; the barriers name live images (their owners keep them).
        unsafe {
            self.device().cmd_pipeline_barrier2(
                self.cmd,
                &vk::DependencyInfo::default().image_memory_barriers(barriers),
            )
        };
    }

    /// Begins dynamic rendering over the whole of `extent` into the attachments, whose images
    /// the caller has moved into their layouts; viewport and scissor cover the whole area.
    pub(crate) fn begin_rendering(
        &self,
        extent: vk::Extent2D,
        colors: &[vk::RenderingAttachmentInfo<'_>],
        depth: &vk::RenderingAttachmentInfo<'_>,
    ) {
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        };
        let rendering = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(colors)
            .depth_attachment(depth);
        // SAFETY: recording outside a rendering pass; the attachments' images are live and in
        // the layouts the attachments name (the caller's barriers).
        unsafe { self.device().cmd_begin_rendering(self.cmd, &rendering) };
        self.set_viewport(area);
    }

    /// Ends the rendering pass `begin_rendering` began.
    pub(crate) fn end_rendering(&self) {
        // SAFETY: recording inside a rendering pass begun on this command buffer.
        unsafe { self.device().cmd_end_rendering(self.cmd) };
    }

    /// Copies all of `src` (in TRANSFER_SRC_OPTIMAL) into `dst` (in TRANSFER_DST_OPTIMAL), texel
    /// for texel: same extent, same texel order.
    pub(crate) fn copy_image(&self, src: vk::Image, dst: vk::Image, extent: vk::Extent2D) {
        let region = vk::ImageCopy::default()
            .src_subresource(COLOR_LAYER)
            .dst_subresource(COLOR_LAYER)
            .extent(extent_3d(extent));
        // SAFETY: recording outside a rendering pass; both images are live, in the layouts
        // named, and at least `extent` large.
        unsafe {
            self.device().cmd_copy_image(
                self.cmd,
                src,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dst,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
    }

    /// Blits all of `src` into `dst` at the same size with NEAREST: every texel maps to one
    /// texel, converted per texel (RGBA into BGRA).
    pub(crate) fn blit_image(&self, src: vk::Image, dst: vk::Image, extent: vk::Extent2D) {
        let corners = [
            vk::Offset3D { x: 0, y: 0, z: 0 },
            vk::Offset3D {
                x: extent.width as i32,
                y: extent.height as i32,
                z: 1,
            },
        ];
        let region = vk::ImageBlit::default()
            .src_subresource(COLOR_LAYER)
            .src_offsets(corners)
            .dst_subresource(COLOR_LAYER)
            .dst_offsets(corners);
        self.blit(src, dst, &[region], vk::Filter::NEAREST);
    }

    /// Blits `regions` of `src` (in TRANSFER_SRC_OPTIMAL) into `dst` (in TRANSFER_DST_OPTIMAL)
    /// with `filter`; `src` and `dst` may be two levels of one image. The caller sizes the
    /// regions to the images and checked the format's blit features for `filter`.
    pub(crate) fn blit(
        &self,
        src: vk::Image,
        dst: vk::Image,
        regions: &[vk::ImageBlit],
        filter: vk::Filter,
    ) {
        // SAFETY: recording outside a rendering pass; both images are live, in the layouts
        // named, and hold the regions (the caller's contract above).
        unsafe {
            self.device().cmd_blit_image(
                self.cmd,
                src,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dst,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                regions,
                filter,
            )
        };
    }

    /// Copies `src` into `region` of `dst` (in TRANSFER_DST_OPTIMAL); the caller checked that
    /// `src` holds the region's texels.
    pub(crate) fn copy_buffer_to_image(
        &self,
        src: &Buffer,
        dst: vk::Image,
        region: vk::BufferImageCopy,
    ) {
        // SAFETY: recording outside a rendering pass; the buffer and the image are live, the
        // image in the layout named, the buffer large enough (the caller's contract above).
        unsafe {
            self.device().cmd_copy_buffer_to_image(
                self.cmd,
                src.raw(),
                dst,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
    }

    /// Copies all of `src` (colour, in TRANSFER_SRC_OPTIMAL) into `dst`, tightly packed rows.
    pub(crate) fn copy_image_to_buffer(&self, src: vk::Image, extent: vk::Extent2D, dst: &Buffer) {
        let region = vk::BufferImageCopy::default()
            .buffer_offset(0)
            .buffer_row_length(0)
            .buffer_image_height(0)
            .image_subresource(COLOR_LAYER)
            .image_extent(extent_3d(extent));
        // SAFETY: recording outside a rendering pass; the image is live and in the layout
        // named; the buffer holds `extent` of 4-byte texels (the readback's size).
        unsafe {
            self.device().cmd_copy_image_to_buffer(
                self.cmd,
                src,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dst.raw(),
                &[region],
            )
        };
    }

    /// Resets every query of `pool`; must precede the first timestamp written in this buffer.
    pub fn reset_queries(&self, pool: &TimestampPool) {
        // SAFETY: recording outside a rendering pass; the pool is alive.
        unsafe {
            self.device()
                .cmd_reset_query_pool(self.cmd, pool.raw(), 0, pool.count())
        };
    }

    /// Writes the GPU clock into query `query` once the work before it in `stage` is done.
    pub fn write_timestamp(
        &self,
        stage: vk::PipelineStageFlags2,
        pool: &TimestampPool,
        query: u32,
    ) {
        debug_assert!(query < pool.count());
        // SAFETY: recording; the pool is alive and the query was reset earlier in this buffer.
        unsafe {
            self.device().cmd_write_timestamp2(
                self.cmd,
                stage,
                pool.raw(),
                query.min(pool.count() - 1),
            )
        };
    }
}
