//! The window's side of the context: the handles a surface is made from, and the instance
//! extensions and queue-family question that come with it (docs/viewer.md, "Presentation
//! path"). The context owns the surface, because it must exist before a device is chosen (the
//! queue family must be able to present to it) and die before the instance.

use std::ffi::c_char;

use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::error::{GpuError, GpuResult, VkCall};

/// The raw handles of a live window and its display. The window must outlive the context made
/// with them (the viewer drops the context first).
#[derive(Clone, Copy, Debug)]
pub struct WindowHandles {
    pub display: RawDisplayHandle,
    pub window: RawWindowHandle,
}

/// The instance extensions a surface on this display needs (`VK_KHR_surface` and the
/// platform's, `VK_KHR_xlib_surface` on X11).
pub(crate) fn required_extensions(handles: &WindowHandles) -> GpuResult<&'static [*const c_char]> {
    ash_window::enumerate_required_extensions(handles.display).map_err(|result| {
        GpuError::Unsupported(format!(
            "this display has no Vulkan surface extension ({result}); marionette view supports X11 (and Wayland through XWayland)"
        ))
    })
}

/// The surface and the instance-level functions that query it.
pub struct SurfaceParts {
    pub loader: ash::khr::surface::Instance,
    pub raw: vk::SurfaceKHR,
}

/// Creates the window's surface.
pub(crate) fn create_surface(
    entry: &ash::Entry,
    instance: &ash::Instance,
    handles: &WindowHandles,
) -> GpuResult<SurfaceParts> {
    // SAFETY: the instance was created with `required_extensions`; the handles belong to a
    // live window that outlives the surface (see `WindowHandles`).
    let raw = unsafe {
        ash_window::create_surface(entry, instance, handles.display, handles.window, None)
    }
    .call("vkCreateXlibSurfaceKHR")?;
    Ok(SurfaceParts {
        loader: ash::khr::surface::Instance::new(entry, instance),
        raw,
    })
}

/// Whether queue family `family` of `pd` can present to `surface`.
pub(crate) fn can_present(surface: &SurfaceParts, pd: vk::PhysicalDevice, family: u32) -> bool {
    // SAFETY: pd and the surface belong to the same instance; `family` is one of pd's families.
    unsafe {
        surface
            .loader
            .get_physical_device_surface_support(pd, family, surface.raw)
    }
    .unwrap_or(false)
}
