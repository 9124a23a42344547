//! Recording a pass into a render target with dynamic rendering (the copy of its colour out
//! for readback is `readback.rs`'s). Each barrier says what it orders and why.

use ash::vk;

use super::image::{RenderTarget, Scope, transition};
use super::recorder::Recorder;

/// Clears `target` and begins rendering into it; viewport and scissor cover the whole target.
pub fn begin_pass(rec: &Recorder<'_>, target: &RenderTarget, clear: [f32; 4]) {
    let extent = target.extent();
    // ALL_TRANSFER: the copy out may be a blit (a BGRA swapchain image).
    let copied_out = Scope(
        vk::PipelineStageFlags2::ALL_TRANSFER | vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        vk::AccessFlags2::NONE,
    );
    let barriers = [
        // Colour: the previous use of this image was a copy out of it (into a readback
        // buffer or a swapchain image) or nothing. Wait for that copy to finish reading before the attachment is overwritten (write-after-read), and
        // discard the old contents (UNDEFINED): the pass clears it anyway.
        transition(
            target.color.raw(),
            vk::ImageAspectFlags::COLOR,
            (copied_out, Scope::COLOR_WRITES),
            (
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            ),
        ),
        // Depth: the previous frame's depth writes must finish before this frame clears it
        // (write-after-write); old contents are discarded.
        depth_clear_barrier(
            target.depth.raw(),
            vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
            vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
        ),
    ];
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
    rec.image_barriers(&barriers);
    rec.begin_rendering(extent, &color_attachments, &depth_attachment);
}

/// The barrier before a pass clears the depth image `depth`: once `after`'s `access` is done,
/// the depth tests (early and late) may read and write it. Old contents are discarded
/// (UNDEFINED): the pass clears them. The caller's comment names the hazard `after` orders.
pub fn depth_clear_barrier(
    depth: vk::Image,
    after: vk::PipelineStageFlags2,
    access: vk::AccessFlags2,
) -> vk::ImageMemoryBarrier2<'static> {
    transition(
        depth,
        vk::ImageAspectFlags::DEPTH,
        (Scope(after, access), Scope::DEPTH_TESTS),
        (
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
        ),
    )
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

/// Ends the pass `begin_pass` began.
pub fn end_pass(rec: &Recorder<'_>) {
    rec.end_rendering();
}
