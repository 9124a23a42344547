//! Binary semaphores: GPU-to-GPU ordering, which a window's frames need between the acquire,
//! the submission and the present (docs/viewer.md, "Presentation path"). What one submission
//! waits on and signals is `submit::Semaphores`.

use std::sync::Arc;

use ash::vk;

use super::context::Context;
use super::error::{GpuResult, VkCall};

/// A binary semaphore: GPU-to-GPU ordering between a signal and one wait.
pub struct Semaphore {
    ctx: Arc<Context>,
    raw: vk::Semaphore,
}

impl Semaphore {
    pub fn new(ctx: &Arc<Context>, name: &str) -> GpuResult<Semaphore> {
        let info = vk::SemaphoreCreateInfo::default();
        // SAFETY: valid create info; destroyed in Drop.
        let raw =
            unsafe { ctx.device().create_semaphore(&info, None) }.call("vkCreateSemaphore")?;
        ctx.name(raw, name);
        Ok(Semaphore {
            ctx: ctx.clone(),
            raw,
        })
    }

    pub fn raw(&self) -> vk::Semaphore {
        self.raw
    }
}

impl Drop for Semaphore {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no pending submission or present still uses it.
        unsafe { self.ctx.device().destroy_semaphore(self.raw, None) };
    }
}
