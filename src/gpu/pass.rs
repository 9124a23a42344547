//! Recording a pass into a render target with dynamic rendering, and copying its colour out for
//! readback.
//! Each barrier says what it orders and why.

use ash::vk;
use gpu_allocator::MemoryLocation;

use std::sync::Arc;

use super::buffer::Buffer;
use super::context::Context;
use super::error::GpuResult;
use super::image::{RenderTarget, subresource_range};

/// Clears `target` and begins rendering into it; viewport and scissor cover the whole target.
pub fn begin_pass(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    target: &RenderTarget,
    clear: [f32; 4],
) {
    let extent = target.extent();
    let barriers = [
        // Colour: the previous use of this image was a copy out of it (into a readback
        // buffer or a swapchain image) or nothing. Wait for that copy to finish reading before the attachment is overwritten (write-after-read), and
        // discard the old contents (UNDEFINED): the pass clears it anyway.
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(
                // ALL_TRANSFER: the copy out may be a blit (a BGRA swapchain image).
                vk::PipelineStageFlags2::ALL_TRANSFER
                    | vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            )
            .src_access_mask(vk::AccessFlags2::NONE)
            .dst_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .dst_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .image(target.color.raw())
            .subresource_range(subresource_range(vk::ImageAspectFlags::COLOR)),
        // Depth: the previous frame's depth writes must finish before this frame clears it
        // (write-after-write); old contents are discarded.
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS)
            .src_access_mask(vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE)
            .dst_stage_mask(
                vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                    | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
            )
            .dst_access_mask(
                vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ
                    | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
            )
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .image(target.depth.raw())
            .subresource_range(subresource_range(vk::ImageAspectFlags::DEPTH)),
    ];
    let dependency = vk::DependencyInfo::default().image_memory_barriers(&barriers);
    let color_attachments = [vk::RenderingAttachmentInfo::default()
        .image_view(target.color.view())
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue { float32: clear },
        })];
    let depth_attachment =
        cleared_depth_attachment(target.depth.view(), vk::AttachmentStoreOp::DONT_CARE);
    // SAFETY: cmd is recording; the target's images are live.
    unsafe { device.cmd_pipeline_barrier2(cmd, &dependency) };
    begin_rendering(device, cmd, extent, &color_attachments, &depth_attachment);
}

/// A depth attachment in `DEPTH_ATTACHMENT_OPTIMAL`, cleared to 1 (the far plane) at the start
/// of the pass, its contents kept or dropped at the end by `store`.
pub fn cleared_depth_attachment(
    view: vk::ImageView,
    store: vk::AttachmentStoreOp,
) -> vk::RenderingAttachmentInfo<'static> {
    vk::RenderingAttachmentInfo::default()
        .image_view(view)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(store)
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        })
}

/// Begins dynamic rendering over the whole of `extent` into the attachments, whose images the
/// caller has moved into their layouts; viewport and scissor cover the whole area.
pub fn begin_rendering(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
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
    let viewport = vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: extent.width as f32,
        height: extent.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    // SAFETY: cmd is recording outside a rendering pass; the attachments' images are live and
    // in the layouts the attachments name (the caller's barriers).
    unsafe {
        device.cmd_begin_rendering(cmd, &rendering);
        device.cmd_set_viewport(cmd, 0, &[viewport]);
        device.cmd_set_scissor(cmd, 0, &[area]);
    }
}

pub fn end_pass(device: &ash::Device, cmd: vk::CommandBuffer) {
    // SAFETY: pairs with begin_pass on the same recording command buffer.
    unsafe { device.cmd_end_rendering(cmd) };
}

/// A host-visible buffer that receives a target's colour, tightly packed RGBA8 rows.
pub struct Readback {
    buffer: Buffer,
    extent: vk::Extent2D,
}

impl Readback {
    pub fn new(ctx: &Arc<Context>, name: &str, extent: vk::Extent2D) -> GpuResult<Readback> {
        let size = u64::from(extent.width) * u64::from(extent.height) * 4;
        let buffer = Buffer::new(
            ctx,
            name,
            size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        Ok(Readback { buffer, extent })
    }

    /// Records the copy of `target`'s colour into this buffer, after the pass that rendered it.
    pub fn record_copy(&self, device: &ash::Device, cmd: vk::CommandBuffer, target: &RenderTarget) {
        // The pass's colour writes must land before the copy reads the image, which moves to
        // TRANSFER_SRC_OPTIMAL for the copy.
        let to_copy = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::COPY)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
            .old_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .image(target.color.raw())
            .subresource_range(subresource_range(vk::ImageAspectFlags::COLOR))];
        let region = vk::BufferImageCopy::default()
            .buffer_offset(0)
            .buffer_row_length(0)
            .buffer_image_height(0)
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: self.extent.width,
                height: self.extent.height,
                depth: 1,
            });
        // The copy's writes must be visible to the host once the fence signals.
        let to_host = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)
            .buffer(self.buffer.raw())
            .offset(0)
            .size(vk::WHOLE_SIZE)];
        // SAFETY: cmd is recording outside a rendering pass; image and buffer are live.
        unsafe {
            device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&to_copy),
            );
            device.cmd_copy_image_to_buffer(
                cmd,
                target.color.raw(),
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.buffer.raw(),
                &[region],
            );
            device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().buffer_memory_barriers(&to_host),
            );
        }
    }

    /// The copied pixels as an image; call after the fence of the copying submission signalled.
    pub fn to_image(&mut self) -> GpuResult<image::RgbaImage> {
        let (width, height) = (self.extent.width, self.extent.height);
        let bytes = self.buffer.read()?.to_vec();
        Ok(image::RgbaImage::from_raw(width, height, bytes)
            .expect("buffer size is width*height*4 by construction"))
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }
}
