//! The gpu layer's error type. Every Vulkan failure names the call that failed; the set-up
//! failures a user can fix name the Debian package that fixes them.

use ash::vk;

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "cannot load the Vulkan loader (libvulkan.so.1): {0}\n  hint: install the Debian package libvulkan1 (`make deps` installs it)"
    )]
    NoLoader(String),
    #[error(
        "no Vulkan driver is installed (vkCreateInstance returned ERROR_INCOMPATIBLE_DRIVER)\n  hint: install the Debian package mesa-vulkan-drivers, which provides lavapipe, a CPU driver (`make deps` installs it)"
    )]
    NoDriver,
    #[error(
        "validation was requested but VK_LAYER_KHRONOS_validation is not installed\n  hint: install the Debian package vulkan-validationlayers (`make deps` installs it)"
    )]
    NoValidationLayer,
    #[error(
        "no suitable Vulkan device: {0}\n  hint: marionette needs Vulkan 1.3 with dynamic rendering and synchronization2; the Debian package mesa-vulkan-drivers provides lavapipe, which has both"
    )]
    NoDevice(String),
    #[error("{call} failed: {result}")]
    Vulkan {
        call: &'static str,
        result: vk::Result,
    },
    #[error("allocating memory for {what} failed")]
    Allocation {
        what: String,
        #[source]
        source: gpu_allocator::AllocationError,
    },
    #[error("{0}")]
    Unsupported(String),
}

/// Attaches the name of the Vulkan call to a raw `vk::Result`.
pub(crate) trait VkCall<T> {
    fn call(self, call: &'static str) -> Result<T, GpuError>;
}

impl<T> VkCall<T> for Result<T, vk::Result> {
    fn call(self, call: &'static str) -> Result<T, GpuError> {
        self.map_err(|result| GpuError::Vulkan { call, result })
    }
}

pub type GpuResult<T> = Result<T, GpuError>;
