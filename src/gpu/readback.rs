//! The one host readback: a host-visible buffer that receives a colour image, tightly packed
//! 4-byte texels, read back as an RGBA image. `render` copies its targets into one per frame
//! slot (`Readback::record_copy`); the viewer's `--screenshot-at` copies a swapchain image into
//! one (`present::record_copy_to_swapchain`). Each barrier says what it orders and why.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::context::Context;
use super::error::GpuResult;
use super::image::{OFFSCREEN_COLOR_FORMAT, RenderTarget, Scope, transition};
use super::recorder::Recorder;

/// A host-visible buffer for a copy of a `format` image of `extent`.
pub struct Readback {
    buffer: Buffer,
    extent: vk::Extent2D,
    /// The copied image's format: a BGRA swapchain's texels are swapped back to RGBA.
    format: vk::Format,
}

impl Readback {
    /// A readback for an offscreen target's colour (`OFFSCREEN_COLOR_FORMAT`).
    pub fn new(ctx: &Arc<Context>, name: &str, extent: vk::Extent2D) -> GpuResult<Readback> {
        Readback::of_format(ctx, name, extent, OFFSCREEN_COLOR_FORMAT)
    }

    /// A readback for an image of `format` (4 bytes a texel: RGBA8 or BGRA8).
    pub fn of_format(
        ctx: &Arc<Context>,
        name: &str,
        extent: vk::Extent2D,
        format: vk::Format,
    ) -> GpuResult<Readback> {
        let size = u64::from(extent.width) * u64::from(extent.height) * 4;
        let buffer = Buffer::new(
            ctx,
            name,
            size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        Ok(Readback {
            buffer,
            extent,
            format,
        })
    }

    /// Records the copy of `target`'s colour into this buffer, after the pass that rendered it.
    pub fn record_copy(&self, rec: &Recorder<'_>, target: &RenderTarget) {
        // The pass's colour writes must land before the copy reads the image, which moves to
        // TRANSFER_SRC_OPTIMAL for the copy.
        rec.image_barriers(&[transition(
            target.color.raw(),
            vk::ImageAspectFlags::COLOR,
            (Scope::COLOR_WRITES, Scope::COPY_READ),
            (
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            ),
        )]);
        self.record_copy_from(rec, target.color.raw());
    }

    /// Copies `image` (in TRANSFER_SRC_OPTIMAL, this readback's extent) into the buffer and makes
    /// the bytes visible to the host.
    pub(crate) fn record_copy_from(&self, rec: &Recorder<'_>, image: vk::Image) {
        rec.copy_image_to_buffer(image, self.extent, &self.buffer);
        // The copy's writes must be visible to the host once the fence signals.
        rec.host_read_barrier(
            &self.buffer,
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        );
    }

    /// The copied pixels as RGBA (a BGRA image's texels swapped back); call after the fence of
    /// the copying submission signalled.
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

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }
}
