//! `Owned`: the one owner of a Vulkan object that is created from the device, named once and
//! destroyed in `Drop` with nothing else to free (no memory, no views). Samplers, command pools,
//! fences, semaphores, shader modules, pipeline layouts, pipelines, query pools, descriptor set
//! layouts and pools are each an `Owned` of their handle, and add only their constructor and
//! their commands.

use std::sync::Arc;

use ash::vk;

use super::context::Context;

/// A device object `Owned` may hold: a handle with the `vkDestroy*` that frees it.
pub trait DeviceObject: vk::Handle + Copy {
    /// Destroys `self`.
    ///
    /// # Safety
    /// `self` was created from `device` and nothing uses it any more: no pending submission
    /// refers to it and nothing is created from it after this.
    unsafe fn destroy(self, device: &ash::Device);
}

/// Each handle with its `vkDestroy*`, and why its owner may destroy it when it drops.
macro_rules! device_objects {
    ($($(#[doc = $why:literal])* $handle:ty => $destroy:ident,)*) => {$(
        $(#[doc = $why])*
        impl DeviceObject for $handle {
            unsafe fn destroy(self, device: &ash::Device) {
                // SAFETY: the caller upholds `DeviceObject::destroy`'s contract (the reason
                // above names who guarantees it for this kind of object).
                unsafe { device.$destroy(self, None) }
            }
        }
    )*};
}

device_objects! {
    /// Owners wait for the GPU before dropping; no descriptor is used after this.
    vk::Sampler => destroy_sampler,
    /// Owners wait for their fences before dropping the pool, so none of its command buffers is
    /// pending; destroying the pool frees them.
    vk::CommandPool => destroy_command_pool,
    /// Owners wait on the fence (or never submitted it) before dropping it.
    vk::Fence => destroy_fence,
    /// The owner guarantees no pending submission or present still uses it.
    vk::Semaphore => destroy_semaphore,
    /// Modules are only needed while pipelines are created; no pipeline refers to them later.
    vk::ShaderModule => destroy_shader_module,
    /// Owners drop pipelines and wait for the GPU before dropping the layout.
    vk::PipelineLayout => destroy_pipeline_layout,
    /// Owners wait for the GPU before dropping pipelines.
    vk::Pipeline => destroy_pipeline,
    /// Owners wait for the submissions that use the pool before dropping it.
    vk::QueryPool => destroy_query_pool,
    /// Layouts may be destroyed once no further pipeline or set is created from them.
    vk::DescriptorSetLayout => destroy_descriptor_set_layout,
    /// Owners wait for the GPU before dropping; destroying the pool frees its sets.
    vk::DescriptorPool => destroy_descriptor_pool,
}

/// A device object with the context that must outlive it.
pub struct Owned<H: DeviceObject> {
    pub(super) ctx: Arc<Context>,
    pub(super) raw: H,
}

impl<H: DeviceObject> Owned<H> {
    /// Takes `raw`, just created from `ctx`'s device, and names it `name` for the validation
    /// messages.
    pub(super) fn created(ctx: &Arc<Context>, name: &str, raw: H) -> Owned<H> {
        ctx.name(raw, name);
        Owned {
            ctx: ctx.clone(),
            raw,
        }
    }

    pub fn raw(&self) -> H {
        self.raw
    }
}

impl<H: DeviceObject> Drop for Owned<H> {
    fn drop(&mut self) {
        // SAFETY: `raw` came from this context's device (`created`), and each kind of object's
        // owner guarantees nothing uses it once it drops (the reasons in `device_objects!`).
        unsafe { self.raw.destroy(self.ctx.device()) };
    }
}
