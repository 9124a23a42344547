//! The references a frame is compared with.
//!
//! - The **bare floor** (`crate::gpu::command::EmptySubmission`): an empty command buffer,
//!   submitted and waited for with a fence. The acceptance target is defined against it.
//! - The **empty pass** (`EmptyPass`): a command buffer that only begins and ends the same
//!   offscreen rendering pass as a frame (the same barriers, clears and attachments, into a
//!   target of the same size), with no draws. No upload strategy can remove that pass, so
//!   frame / empty pass is what the upload and the draws add over it.

use std::sync::Arc;

use ash::vk;

use crate::gpu::Context;
use crate::gpu::command::{CommandPool, Fence};
use crate::gpu::error::GpuResult;
use crate::gpu::image::RenderTarget;
use crate::gpu::pass;
use crate::render::scene::BACKGROUND;

/// A command buffer holding only the frame's rendering pass (clear and end, no draws), its
/// target and its fence.
pub struct EmptyPass {
    ctx: Arc<Context>,
    pool: CommandPool,
    cmd: vk::CommandBuffer,
    fence: Fence,
    target: RenderTarget,
}

impl EmptyPass {
    /// An empty pass into a `width` x `height` target like the frames' (same formats).
    pub fn new(ctx: &Arc<Context>, width: u32, height: u32) -> GpuResult<EmptyPass> {
        let pool = CommandPool::new(ctx, "empty pass commands")?;
        let cmd = pool.allocate("empty pass command buffer")?;
        let fence = Fence::new(ctx, "empty pass fence", false)?;
        let target = RenderTarget::offscreen(ctx, "empty pass target", width, height)?;
        Ok(EmptyPass {
            ctx: ctx.clone(),
            pool,
            cmd,
            fence,
            target,
        })
    }

    /// Seconds from `vkQueueSubmit2` of the empty pass to its fence's signal. The command
    /// buffer is re-recorded before the clock starts (a frame's recording is its own span).
    pub fn time(&self) -> GpuResult<f64> {
        let target = &self.target;
        self.pool.record_with(self.cmd, |rec| {
            pass::begin_pass(rec, target, BACKGROUND);
            pass::end_pass(rec);
            Ok(())
        })?;
        self.fence.time_submission(self.cmd)
    }
}

impl Drop for EmptyPass {
    fn drop(&mut self) {
        // The pool frees the command buffer and the target is destroyed after this: neither may
        // still be in use by the queue.
        let _ = self.ctx.wait_idle();
    }
}
