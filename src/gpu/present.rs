//! Recording the copy of a finished frame from its render target into a swapchain image, and
//! optionally out again into a readback (the viewer's `--screenshot-at`), in three steps:
//! barriers to transfer, the copy or blit, barriers to presentation. Each barrier says what it
//! orders and why (docs/viewer.md, "The copy").

use std::sync::Arc;

use ash::vk;

use super::context::Context;
use super::error::GpuResult;
use super::image::{OFFSCREEN_COLOR_FORMAT, RenderTarget, Scope, transition};
use super::readback::Readback;
use super::recorder::Recorder;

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

impl SwapchainImage {
    /// A readback for a copy of this image (`--screenshot-at`), in the swapchain's format.
    pub fn readback(&self, ctx: &Arc<Context>) -> GpuResult<Readback> {
        Readback::of_format(ctx, "screenshot readback", self.extent, self.format)
    }
}

/// Records, after the pass that rendered `target`: the target's colour copied (same texel
/// order) or blitted (red and blue swapped) into `dst`, which ends in PRESENT_SRC_KHR; with
/// `screenshot`, `dst` is also copied into that readback before it is handed to presentation.
/// The target and `dst` have the same extent (the viewer renders at the window's size).
pub fn record_copy_to_swapchain(
    rec: &Recorder<'_>,
    target: &RenderTarget,
    dst: &SwapchainImage,
    screenshot: Option<&Readback>,
) {
    to_transfer(rec, target, dst);
    if same_texel_order(dst.format) {
        // The bytes as they are: RGBA into RGBA.
        rec.copy_image(target.color.raw(), dst.image, dst.extent);
    } else {
        // RGBA sRGB into BGRA sRGB: a blit converts per texel.
        rec.blit_image(target.color.raw(), dst.image, dst.extent);
    }
    let (present_from, written_by) = match screenshot {
        Some(readback) => {
            copy_out(rec, dst, readback);
            (
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                vk::AccessFlags2::NONE,
            )
        }
        None => (
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::AccessFlags2::TRANSFER_WRITE,
        ),
    };
    to_present(rec, dst, present_from, written_by);
}

/// The first barriers: the target to a copy source, the swapchain image to a copy destination.
fn to_transfer(rec: &Recorder<'_>, target: &RenderTarget, dst: &SwapchainImage) {
    let color = vk::ImageAspectFlags::COLOR;
    rec.image_barriers(&[
        // The target: the pass's colour writes must land before the copy reads them
        // (read-after-write); the copy reads it in TRANSFER_SRC_OPTIMAL.
        transition(
            target.color.raw(),
            color,
            (Scope::COLOR_WRITES, Scope::TRANSFER_READ),
            (
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            ),
        ),
        // The swapchain image: its source stages are those the "image available" wait
        // blocks, so this transition is ordered after the presentation engine's reads of its
        // previous contents (write-after-read, through the semaphore). The old contents are
        // discarded (UNDEFINED): the copy overwrites every texel.
        transition(
            dst.image,
            color,
            (
                Scope(SWAPCHAIN_COPY_STAGES, vk::AccessFlags2::NONE),
                Scope::TRANSFER_WRITE,
            ),
            (
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            ),
        ),
    ]);
}

/// `--screenshot-at`: the swapchain image, now holding the frame, copied into `readback`.
fn copy_out(rec: &Recorder<'_>, dst: &SwapchainImage, readback: &Readback) {
    // The copy's writes must land before the copy out reads them (read-after-write).
    rec.image_barriers(&[transition(
        dst.image,
        vk::ImageAspectFlags::COLOR,
        (Scope::TRANSFER_WRITE, Scope::COPY_READ),
        (
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        ),
    )]);
    readback.record_copy_from(rec, dst.image);
}

/// The last barrier: the swapchain image handed to presentation.
fn to_present(
    rec: &Recorder<'_>,
    dst: &SwapchainImage,
    present_from: vk::ImageLayout,
    written_by: vk::AccessFlags2,
) {
    // The transfers must finish before the layout changes to PRESENT_SRC_KHR. Nothing later
    // in this submission touches it; the present waits on the "render finished" semaphore the
    // submission signals when it completes, which makes the writes available to the
    // presentation engine.
    let nothing = Scope(vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);
    rec.image_barriers(&[transition(
        dst.image,
        vk::ImageAspectFlags::COLOR,
        (
            Scope(vk::PipelineStageFlags2::ALL_TRANSFER, written_by),
            nothing,
        ),
        (present_from, vk::ImageLayout::PRESENT_SRC_KHR),
    )]);
}

/// Whether a swapchain of `format` takes the offscreen bytes by a plain copy.
fn same_texel_order(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::R8G8B8A8_SRGB | vk::Format::R8G8B8A8_UNORM
    ) && OFFSCREEN_COLOR_FORMAT == vk::Format::R8G8B8A8_SRGB
}
