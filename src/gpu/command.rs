//! Command pools, command buffers and fences: recording and submitting work.

use std::sync::Arc;

use ash::vk;

use super::context::Context;
use super::error::{GpuResult, VkCall};
use super::owned::Owned;
use super::recorder::Recorder;

/// A pool whose command buffers can be reset one by one (each frame in flight re-records its own).
pub type CommandPool = Owned<vk::CommandPool>;

impl CommandPool {
    pub fn new(ctx: &Arc<Context>, name: &str) -> GpuResult<CommandPool> {
        let info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
            .queue_family_index(ctx.queue_family());
        // SAFETY: valid create info; destroyed in Drop.
        let raw =
            unsafe { ctx.device().create_command_pool(&info, None) }.call("vkCreateCommandPool")?;
        Ok(Owned::created(ctx, name, raw))
    }

    /// A primary command buffer; it is freed with the pool.
    pub fn allocate(&self, name: &str) -> GpuResult<vk::CommandBuffer> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.raw)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is live and used from one thread at a time (it is not Sync-shared).
        let buffers = unsafe { self.ctx.device().allocate_command_buffers(&info) }
            .call("vkAllocateCommandBuffers")?;
        let cmd = buffers[0];
        self.ctx.name(cmd, name);
        Ok(cmd)
    }

    /// Records `record` into `cmd` from a fresh begin to end (one-time submit).
    pub fn record(
        &self,
        cmd: vk::CommandBuffer,
        record: impl FnOnce(&ash::Device, vk::CommandBuffer) -> GpuResult<()>,
    ) -> GpuResult<()> {
        let device = self.ctx.device();
        // SAFETY: the caller has waited for the fence of the last submission of cmd, so it is
        // not pending; the pool was created with RESET_COMMAND_BUFFER.
        unsafe {
            device
                .reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .call("vkResetCommandBuffer")?;
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            device
                .begin_command_buffer(cmd, &begin)
                .call("vkBeginCommandBuffer")?;
        }
        record(device, cmd)?;
        // SAFETY: cmd is in the recording state.
        unsafe { device.end_command_buffer(cmd) }.call("vkEndCommandBuffer")
    }

    /// Like `record`, through a `Recorder` (the safe command methods).
    pub fn record_with(
        &self,
        cmd: vk::CommandBuffer,
        record: impl FnOnce(&Recorder<'_>) -> GpuResult<()>,
    ) -> GpuResult<()> {
        let ctx = &self.ctx;
        self.record(cmd, |_, cmd| record(&Recorder::new(ctx, cmd)))
    }

    /// Like `run_once`, through a `Recorder`.
    pub fn run_once_with(
        &self,
        name: &str,
        record: impl FnOnce(&Recorder<'_>) -> GpuResult<()>,
    ) -> GpuResult<()> {
        let ctx = &self.ctx;
        self.run_once(name, |_, cmd| record(&Recorder::new(ctx, cmd)))
    }

    /// An empty command buffer, recorded once, for measuring the bare submit + fence cost.
    pub fn allocate_empty(&self, name: &str) -> GpuResult<vk::CommandBuffer> {
        let cmd = self.allocate(name)?;
        // Without ONE_TIME_SUBMIT it may be submitted again and again.
        let device = self.ctx.device();
        // SAFETY: cmd is freshly allocated (initial state); it is begun and ended right away.
        unsafe {
            device
                .begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
                .call("vkBeginCommandBuffer")?;
            device.end_command_buffer(cmd).call("vkEndCommandBuffer")?;
        }
        Ok(cmd)
    }

    /// Records, submits and waits: for set-up work (uploads) and single frames.
    pub fn run_once(
        &self,
        name: &str,
        record: impl FnOnce(&ash::Device, vk::CommandBuffer) -> GpuResult<()>,
    ) -> GpuResult<()> {
        let cmd = self.allocate(name)?;
        let fence = Fence::new(&self.ctx, &format!("{name} fence"), false)?;
        let result = self
            .record(cmd, record)
            .and_then(|()| self.ctx.submit(cmd, fence.raw()))
            .and_then(|()| fence.wait());
        // SAFETY: either the fence signalled (the buffer is done) or submission failed (it was
        // never pending); on a wait error the device is lost and freeing is still allowed.
        unsafe { self.ctx.device().free_command_buffers(self.raw, &[cmd]) };
        result
    }
}

/// An empty command buffer and its fence, for measuring the bare cost of a submission: the
/// floor under any frame's submit + fence wait.
pub struct EmptySubmission {
    ctx: Arc<Context>,
    _pool: CommandPool,
    cmd: vk::CommandBuffer,
    fence: Fence,
}

impl EmptySubmission {
    pub fn new(ctx: &Arc<Context>) -> GpuResult<EmptySubmission> {
        let pool = CommandPool::new(ctx, "empty submission commands")?;
        let cmd = pool.allocate_empty("empty command buffer")?;
        let fence = Fence::new(ctx, "empty submission fence", false)?;
        Ok(EmptySubmission {
            ctx: ctx.clone(),
            _pool: pool,
            cmd,
            fence,
        })
    }

    /// Seconds from `vkQueueSubmit2` of the empty command buffer to its fence's signal.
    pub fn time(&self) -> GpuResult<f64> {
        self.fence.time_submission(self.cmd)
    }
}

impl Drop for EmptySubmission {
    fn drop(&mut self) {
        // The command buffer is freed with the pool (dropped after this); it must not be pending.
        let _ = self.ctx.wait_idle();
    }
}

pub type Fence = Owned<vk::Fence>;

impl Fence {
    pub fn new(ctx: &Arc<Context>, name: &str, signalled: bool) -> GpuResult<Fence> {
        let flags = if signalled {
            vk::FenceCreateFlags::SIGNALED
        } else {
            vk::FenceCreateFlags::empty()
        };
        // SAFETY: valid create info; destroyed in Drop.
        let raw = unsafe {
            ctx.device()
                .create_fence(&vk::FenceCreateInfo::default().flags(flags), None)
        }
        .call("vkCreateFence")?;
        Ok(Owned::created(ctx, name, raw))
    }

    pub fn wait(&self) -> GpuResult<()> {
        // SAFETY: the fence is live.
        unsafe {
            self.ctx
                .device()
                .wait_for_fences(&[self.raw], true, u64::MAX)
        }
        .call("vkWaitForFences")
    }

    pub fn reset(&self) -> GpuResult<()> {
        // SAFETY: callers reset only after a wait, so the fence is not in use by a pending submit.
        unsafe { self.ctx.device().reset_fences(&[self.raw]) }.call("vkResetFences")
    }

    /// Seconds from `vkQueueSubmit2` of the recorded `cmd`, signalling this (unsignalled) fence,
    /// to the fence's signal; the fence is reset after, ready for the next measurement. The
    /// bare submission floor and the empty pass are both timed this way, so they compare.
    pub fn time_submission(&self, cmd: vk::CommandBuffer) -> GpuResult<f64> {
        let started = std::time::Instant::now();
        self.ctx.submit(cmd, self.raw)?;
        self.wait()?;
        let seconds = started.elapsed().as_secs_f64();
        self.reset()?;
        Ok(seconds)
    }
}
