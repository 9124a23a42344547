//! Binary semaphores: GPU-to-GPU ordering, which a window's frames need between the acquire,
//! the submission and the present (docs/viewer.md, "Presentation path"). What one submission
//! waits on and signals is `submit::Semaphores`.

use std::sync::Arc;

use ash::vk;

use super::context::Context;
use super::error::{GpuResult, VkCall};
use super::owned::Owned;

/// A binary semaphore: GPU-to-GPU ordering between a signal and one wait.
pub type Semaphore = Owned<vk::Semaphore>;

impl Semaphore {
    pub fn new(ctx: &Arc<Context>, name: &str) -> GpuResult<Semaphore> {
        let info = vk::SemaphoreCreateInfo::default();
        // SAFETY: valid create info; destroyed in Drop.
        let raw =
            unsafe { ctx.device().create_semaphore(&info, None) }.call("vkCreateSemaphore")?;
        Ok(Owned::created(ctx, name, raw))
    }
}
