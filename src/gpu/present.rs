//! Recording the copy of a finished frame from its render target into a swapchain image, and
//! optionally out again into a host buffer (the viewer's `--screenshot-at`). Each barrier says
//! what it orders and why (docs/viewer.md, "The copy").

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::context::Context;
use super::error::GpuResult;
use super::image::{OFFSCREEN_COLOR_FORMAT, RenderTarget, subresource_range};

/// The stages of the copy into the swapchain image: the submission's wait on "image
/// available" blocks these, and the first barrier below starts from them, so the layout
/// transition happens only after the presentation engine released the image.
pub const SWAPCHAIN_COPY_STAGES: vk::PipelineStageFlags2 = vk::PipelineStageFlags2::ALL_TRANSFER;

/// One swapchain image as a copy destination.
#[derive(Clone, Copy, Debug)]
pub struct SwapchainImage {
    pub image: vk::Image,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
}

/// A host-visible buffer for a copy of a swapchain image, tightly packed 4-byte texels in the
/// swapchain's format.
pub struct ScreenshotBuffer {
    buffer: Buffer,
    extent: vk::Extent2D,
    format: vk::Format,
}

impl ScreenshotBuffer {
    pub fn new(ctx: &Arc<Context>, image: &SwapchainImage) -> GpuResult<ScreenshotBuffer> {
        let size = u64::from(image.extent.width) * u64::from(image.extent.height) * 4;
        let buffer = Buffer::new(
            ctx,
            "screenshot readback",
            size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        Ok(ScreenshotBuffer {
            buffer,
            extent: image.extent,
            format: image.format,
        })
    }

    /// The copied pixels as RGBA (BGRA swapchains swapped back); call after the fence of the
    /// copying submission signalled.
    pub fn to_image(&mut self) -> GpuResult<image::RgbaImage> {
        let (width, height) = (self.extent.width, self.extent.height);
        let mut bytes = self.buffer.read()?.to_vec();
        if matches!(
            self.format,
            vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM
        ) {
            for texel in bytes.chunks_exact_mut(4) {
                texel.swap(0, 2);
            }
        }
        Ok(image::RgbaImage::from_raw(width, height, bytes)
            .expect("buffer size is width*height*4 by construction"))
    }
}

/// Records, after the pass that rendered `target`: the target's colour copied (same texel
/// order) or blitted (red and blue swapped) into `dst`, which ends in PRESENT_SRC_KHR; with
/// `screenshot`, `dst` is also copied into that buffer before it is handed to presentation.
/// The target and `dst` have the same extent (the viewer renders at the window's size).
pub fn record_copy_to_swapchain(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    target: &RenderTarget,
    dst: &SwapchainImage,
    screenshot: Option<&ScreenshotBuffer>,
) {
    let color = subresource_range(vk::ImageAspectFlags::COLOR);
    let to_transfer = [
        // The target: the pass's colour writes must land before the copy reads them
        // (read-after-write); the copy reads it in TRANSFER_SRC_OPTIMAL.
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
            .old_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .image(target.color.raw())
            .subresource_range(color),
        // The swapchain image: its source stages are those the "image available" wait
        // blocks, so this transition is ordered after the presentation engine's reads of its
        // previous contents (write-after-read, through the semaphore). The old contents are
        // discarded (UNDEFINED): the copy overwrites every texel.
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(SWAPCHAIN_COPY_STAGES)
            .src_access_mask(vk::AccessFlags2::NONE)
            .dst_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .image(dst.image)
            .subresource_range(color),
    ];
    let layers = vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let extent = dst.extent;
    // SAFETY (whole block): cmd is recording outside a rendering pass; the images and the
    // buffer are live and in the layouts the barriers give them.
    unsafe {
        device.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&to_transfer),
        );
        if same_texel_order(dst.format) {
            // The bytes as they are: RGBA into RGBA.
            let region = vk::ImageCopy::default()
                .src_subresource(layers)
                .dst_subresource(layers)
                .extent(vk::Extent3D {
                    width: extent.width,
                    height: extent.height,
                    depth: 1,
                });
            device.cmd_copy_image(
                cmd,
                target.color.raw(),
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dst.image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            );
        } else {
            // RGBA sRGB into BGRA sRGB: a blit converts per texel; at the same size with
            // NEAREST every texel maps to one texel.
            let corners = [
                vk::Offset3D { x: 0, y: 0, z: 0 },
                vk::Offset3D {
                    x: extent.width as i32,
                    y: extent.height as i32,
                    z: 1,
                },
            ];
            let region = vk::ImageBlit::default()
                .src_subresource(layers)
                .src_offsets(corners)
                .dst_subresource(layers)
                .dst_offsets(corners);
            device.cmd_blit_image(
                cmd,
                target.color.raw(),
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dst.image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
                vk::Filter::NEAREST,
            );
        }
        let mut present_from = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
        let mut written_by = vk::AccessFlags2::TRANSFER_WRITE;
        if let Some(screenshot) = screenshot {
            // The copy's writes must land before the copy out reads them (read-after-write).
            let to_source = [vk::ImageMemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::COPY)
                .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
                .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                .image(dst.image)
                .subresource_range(color)];
            device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&to_source),
            );
            let region = vk::BufferImageCopy::default()
                .image_subresource(layers)
                .image_extent(vk::Extent3D {
                    width: extent.width,
                    height: extent.height,
                    depth: 1,
                });
            device.cmd_copy_image_to_buffer(
                cmd,
                dst.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                screenshot.buffer.raw(),
                &[region],
            );
            // The buffer's bytes must be visible to the host once the fence signals.
            let to_host = [vk::BufferMemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)
                .buffer(screenshot.buffer.raw())
                .offset(0)
                .size(vk::WHOLE_SIZE)];
            device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().buffer_memory_barriers(&to_host),
            );
            present_from = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
            written_by = vk::AccessFlags2::NONE;
        }
        // Hand the image to presentation: the transfers must finish before the layout changes
        // to PRESENT_SRC_KHR. Nothing later in this submission touches it; the present waits
        // on the "render finished" semaphore the submission signals when it completes, which
        // makes the writes available to the presentation engine.
        let to_present = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
            .src_access_mask(written_by)
            .dst_stage_mask(vk::PipelineStageFlags2::NONE)
            .dst_access_mask(vk::AccessFlags2::NONE)
            .old_layout(present_from)
            .new_layout(vk::ImageLayout::PRESENT_SRC_KHR)
            .image(dst.image)
            .subresource_range(color)];
        device.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&to_present),
        );
    }
}

/// Whether a swapchain of `format` takes the offscreen bytes by a plain copy.
fn same_texel_order(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::R8G8B8A8_SRGB | vk::Format::R8G8B8A8_UNORM
    ) && OFFSCREEN_COLOR_FORMAT == vk::Format::R8G8B8A8_SRGB
}
