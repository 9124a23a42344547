//! The swapchain: the window's images, the present mode, and one "render finished" semaphore
//! per image (docs/viewer.md, "Presentation path").
//!
//! Why per image and not per frame in flight: a present waits on its semaphore, and nothing
//! tells the host when the presentation engine has consumed that wait. The next time the same
//! image is acquired, its previous present is known to be done, so a semaphore tied to the
//! image is free again exactly then; one tied to the frame slot might still be waited on.

use std::sync::Arc;

use ash::vk;

use super::context::Context;
use super::error::{GpuError, GpuResult, VkCall};
use super::semaphore::Semaphore;

/// `--present`: how finished images reach the screen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PresentMode {
    /// Wait for vertical blank; never tears, always offered.
    #[default]
    Fifo,
    /// Replace the queued image with the newest one; no tearing, no waiting.
    Mailbox,
    /// Present at once; may tear.
    Immediate,
}

impl PresentMode {
    pub fn name(self) -> &'static str {
        match self {
            PresentMode::Fifo => "fifo",
            PresentMode::Mailbox => "mailbox",
            PresentMode::Immediate => "immediate",
        }
    }

    fn raw(self) -> vk::PresentModeKHR {
        match self {
            PresentMode::Fifo => vk::PresentModeKHR::FIFO,
            PresentMode::Mailbox => vk::PresentModeKHR::MAILBOX,
            PresentMode::Immediate => vk::PresentModeKHR::IMMEDIATE,
        }
    }
}

/// What `acquire` found.
pub enum Acquired {
    /// Image `index` is ours once the semaphore given to `acquire` signals. `suboptimal`: it
    /// can still be presented, but the swapchain should be recreated afterwards.
    Image { index: u32, suboptimal: bool },
    /// The swapchain no longer matches the surface: recreate it, nothing was acquired (the
    /// semaphore will not be signalled).
    OutOfDate,
}

pub struct Swapchain {
    ctx: Arc<Context>,
    raw: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    format: vk::Format,
    extent: vk::Extent2D,
    mode: PresentMode,
    render_finished: Vec<Semaphore>,
}

impl Swapchain {
    /// A swapchain for the context's surface at the surface's current size (or `wanted`, when
    /// the surface lets the swapchain choose), presenting with `requested` or, when the surface
    /// does not offer it, with fifo (and a message saying so in the second value). `old` is the
    /// swapchain this one replaces, which may still have images in presentation.
    pub fn new(
        ctx: &Arc<Context>,
        wanted: vk::Extent2D,
        requested: PresentMode,
        old: Option<&Swapchain>,
    ) -> GpuResult<(Swapchain, Option<String>)> {
        let (Some(surface), Some(loader)) = (ctx.surface(), ctx.swapchain_loader()) else {
            return Err(GpuError::Unsupported(
                "a swapchain needs a context made for a window (Context::for_window)".into(),
            ));
        };
        let pd = ctx.physical_device();
        // SAFETY: pd and surface belong to the context's instance.
        let (caps, formats, modes) = unsafe {
            (
                surface
                    .loader
                    .get_physical_device_surface_capabilities(pd, surface.raw)
                    .call("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?,
                surface
                    .loader
                    .get_physical_device_surface_formats(pd, surface.raw)
                    .call("vkGetPhysicalDeviceSurfaceFormatsKHR")?,
                surface
                    .loader
                    .get_physical_device_surface_present_modes(pd, surface.raw)
                    .call("vkGetPhysicalDeviceSurfacePresentModesKHR")?,
            )
        };
        let format = choose_format(&formats)?;
        let (mode, fallback) = if modes.contains(&requested.raw()) {
            (requested, None)
        } else {
            (
                PresentMode::Fifo,
                Some(format!(
                    "present mode {} is not offered by this surface; using fifo",
                    requested.name()
                )),
            )
        };
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: wanted
                    .width
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: wanted
                    .height
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        // The frame is drawn offscreen and copied in (docs/viewer.md, "The copy"), and a
        // screenshot copies it out again: the images are transfer destinations and sources.
        let usage = vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC;
        if !caps.supported_usage_flags.contains(usage) {
            return Err(GpuError::Unsupported(format!(
                "the surface's images cannot be copied to and from (usage {:?})",
                caps.supported_usage_flags
            )));
        }
        // One more than the minimum, so acquiring never waits for the presentation engine to
        // release its last image while two frames are in flight.
        let mut image_count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            image_count = image_count.min(caps.max_image_count);
        }
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface.raw)
            .min_image_count(image_count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            // One queue draws, copies and presents (docs/viewer.md, "The queue").
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(choose_alpha(caps.supported_composite_alpha))
            .present_mode(mode.raw())
            .clipped(true)
            .old_swapchain(old.map_or(vk::SwapchainKHR::null(), |o| o.raw));
        // SAFETY: the surface is live; `old` (if any) is not retired yet.
        let raw = unsafe { loader.create_swapchain(&info, None) }.call("vkCreateSwapchainKHR")?;
        // SAFETY: raw was just created from this loader.
        let images = match unsafe { loader.get_swapchain_images(raw) } {
            Ok(images) => images,
            Err(result) => {
                // SAFETY: nothing uses the new swapchain yet.
                unsafe { loader.destroy_swapchain(raw, None) };
                return Err(GpuError::Vulkan {
                    call: "vkGetSwapchainImagesKHR",
                    result,
                });
            }
        };
        ctx.name(raw, "swapchain");
        let mut swapchain = Swapchain {
            ctx: ctx.clone(),
            raw,
            images,
            format: format.format,
            extent,
            mode,
            render_finished: Vec::new(),
        };
        for (i, &image) in swapchain.images.iter().enumerate() {
            ctx.name(image, &format!("swapchain image {i}"));
        }
        swapchain.render_finished = (0..swapchain.images.len())
            .map(|i| Semaphore::new(ctx, &format!("render finished (swapchain image {i})")))
            .collect::<GpuResult<Vec<_>>>()?;
        Ok((swapchain, fallback))
    }

    /// Asks for the next image; `image_available` signals when the presentation engine has
    /// released it. Blocks until an image index is known (not until it is free for writing:
    /// that is the semaphore's job).
    pub fn acquire(&self, image_available: vk::Semaphore) -> GpuResult<Acquired> {
        let loader = self.loader();
        // SAFETY: the semaphore has no pending signal (its frame slot's fence was waited for,
        // and that submission consumed its last signal).
        match unsafe {
            loader.acquire_next_image(self.raw, u64::MAX, image_available, vk::Fence::null())
        } {
            Ok((index, suboptimal)) => Ok(Acquired::Image { index, suboptimal }),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Acquired::OutOfDate),
            Err(result) => Err(GpuError::Vulkan {
                call: "vkAcquireNextImageKHR",
                result,
            }),
        }
    }

    /// Queues image `index` for presentation once its "render finished" semaphore signals.
    /// Returns whether the swapchain should be recreated (out of date or suboptimal).
    pub fn present(&self, index: u32) -> GpuResult<bool> {
        let waits = [self.render_finished[index as usize].raw()];
        let swapchains = [self.raw];
        let indices = [index];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        let queue = self.ctx.queue();
        // SAFETY: the queue is locked; the image was acquired and a submission that signals
        // `waits` was queued before this call.
        match unsafe { self.loader().queue_present(*queue, &info) } {
            Ok(suboptimal) => Ok(suboptimal),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(true),
            Err(result) => Err(GpuError::Vulkan {
                call: "vkQueuePresentKHR",
                result,
            }),
        }
    }

    /// The semaphore the frame drawn into image `index` signals, and its present waits on.
    pub fn render_finished(&self, index: u32) -> vk::Semaphore {
        self.render_finished[index as usize].raw()
    }

    pub fn image(&self, index: u32) -> vk::Image {
        self.images[index as usize]
    }

    pub fn image_count(&self) -> usize {
        self.images.len()
    }

    pub fn format(&self) -> vk::Format {
        self.format
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    pub fn mode(&self) -> PresentMode {
        self.mode
    }

    fn loader(&self) -> &ash::khr::swapchain::Device {
        self.ctx
            .swapchain_loader()
            .expect("a swapchain exists only on a context made for a window")
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        // The owner waited for the device to be idle: no submission uses the images or the
        // semaphores, and every present has consumed its wait.
        // SAFETY: as above; the images belong to the swapchain and are not destroyed by us.
        unsafe { self.loader().destroy_swapchain(self.raw, None) };
    }
}

/// The formats the offscreen frame (R8G8B8A8_SRGB) can reach unchanged: the same bytes by a
/// copy (RGBA), or the same colours with red and blue swapped by a blit (BGRA), sRGB both.
/// A UNORM swapchain would need the bytes copied into it as they are, which only RGBA allows.
fn choose_format(formats: &[vk::SurfaceFormatKHR]) -> GpuResult<vk::SurfaceFormatKHR> {
    let preference = [
        vk::Format::R8G8B8A8_SRGB,
        vk::Format::B8G8R8A8_SRGB,
        vk::Format::R8G8B8A8_UNORM,
    ];
    preference
        .iter()
        .find_map(|wanted| {
            formats.iter().copied().find(|f| {
                f.format == *wanted && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR
            })
        })
        .ok_or_else(|| {
            GpuError::Unsupported(format!(
                "the surface offers none of the 8-bit sRGB formats the frame can be copied to (it offers {:?})",
                formats.iter().map(|f| f.format).collect::<Vec<_>>()
            ))
        })
}

fn choose_alpha(supported: vk::CompositeAlphaFlagsKHR) -> vk::CompositeAlphaFlagsKHR {
    [
        vk::CompositeAlphaFlagsKHR::OPAQUE,
        vk::CompositeAlphaFlagsKHR::INHERIT,
        vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
        vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
    ]
    .into_iter()
    .find(|a| supported.contains(*a))
    .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE)
}
