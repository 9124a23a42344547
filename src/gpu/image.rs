//! Images with their views, and the colour + depth target every frame renders into.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::Allocation;

use super::context::Context;
use super::error::{GpuError, GpuResult, VkCall};

pub struct Image {
    ctx: Arc<Context>,
    raw: vk::Image,
    view: vk::ImageView,
    allocation: Option<Allocation>,
    format: vk::Format,
    extent: vk::Extent2D,
}

impl Image {
    /// A device-local 2D image with `levels` mip levels (1 for an attachment, a sampled
    /// texture's mip chain for `texture::Texture`) and a view over all of them.
    pub fn new_2d(
        ctx: &Arc<Context>,
        name: &str,
        extent: vk::Extent2D,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
        levels: u32,
    ) -> GpuResult<Image> {
        let device = ctx.device();
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            })
            .mip_levels(levels)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; destroyed in Drop or below on failure.
        let raw = unsafe { device.create_image(&info, None) }.call("vkCreateImage")?;
        // SAFETY: raw is a live image of this device.
        let requirements = unsafe { device.get_image_memory_requirements(raw) };
        let allocation = ctx
            .allocate(name, requirements, MemoryLocation::GpuOnly, false, || {
                format!("image {name:?}")
            })
            .inspect_err(|_| {
                // SAFETY: no memory bound, no other user.
                unsafe { device.destroy_image(raw, None) };
            })?;
        let mut image = Image {
            ctx: ctx.clone(),
            raw,
            view: vk::ImageView::null(),
            allocation: Some(allocation),
            format,
            extent,
        };
        let alloc = image.allocation.as_ref().expect("just set");
        // SAFETY: the allocation satisfies the image's requirements.
        unsafe { device.bind_image_memory(raw, alloc.memory(), alloc.offset()) }
            .call("vkBindImageMemory")?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(subresource_range(aspect).level_count(levels));
        // SAFETY: the image is live with bound memory; the view is destroyed before it in Drop.
        image.view =
            unsafe { device.create_image_view(&view_info, None) }.call("vkCreateImageView")?;
        ctx.name(raw, name);
        ctx.name(image.view, &format!("{name} view"));
        Ok(image)
    }

    pub fn raw(&self) -> vk::Image {
        self.raw
    }

    pub fn view(&self) -> vk::ImageView {
        self.view
    }

    pub fn format(&self) -> vk::Format {
        self.format
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the image; view before image.
        unsafe {
            if self.view != vk::ImageView::null() {
                self.ctx.device().destroy_image_view(self.view, None);
            }
            self.ctx.device().destroy_image(self.raw, None);
        }
        if let Some(allocation) = self.allocation.take() {
            let _ = self.ctx.allocator().free(allocation);
        }
    }
}

/// One side of a barrier: the pipeline stages, and the memory accesses in them, that the
/// barrier waits for (its source) or holds back (its destination).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scope(pub vk::PipelineStageFlags2, pub vk::AccessFlags2);

impl Scope {
    /// A pass's colour attachment writes.
    pub const COLOR_WRITES: Scope = Scope(
        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
    );
    /// Both depth tests (early and late), reading and writing the depth attachment.
    pub const DEPTH_TESTS: Scope = Scope(
        vk::PipelineStageFlags2::from_raw(
            vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS.as_raw()
                | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
        ),
        vk::AccessFlags2::from_raw(
            vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ.as_raw()
                | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw(),
        ),
    );
    /// A copy (`vkCmdCopy*`) reading its source.
    pub const COPY_READ: Scope = Scope(
        vk::PipelineStageFlags2::COPY,
        vk::AccessFlags2::TRANSFER_READ,
    );
    /// Any transfer command (a copy or a blit) reading its source.
    pub const TRANSFER_READ: Scope = Scope(
        vk::PipelineStageFlags2::ALL_TRANSFER,
        vk::AccessFlags2::TRANSFER_READ,
    );
    /// Any transfer command (a copy or a blit) writing its destination.
    pub const TRANSFER_WRITE: Scope = Scope(
        vk::PipelineStageFlags2::ALL_TRANSFER,
        vk::AccessFlags2::TRANSFER_WRITE,
    );
}

/// The barrier that moves all of `image`'s `aspect` (its one mip and layer) from layout
/// `layouts.0` to `layouts.1` once `scopes.0` is done and before `scopes.1` begins. The caller's
/// comment names the hazard it orders.
pub fn transition(
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    (src, dst): (Scope, Scope),
    (old, new): (vk::ImageLayout, vk::ImageLayout),
) -> vk::ImageMemoryBarrier2<'static> {
    vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)
        .old_layout(old)
        .new_layout(new)
        .image(image)
        .subresource_range(subresource_range(aspect))
}

pub fn subresource_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(aspect)
        .base_mip_level(0)
        .level_count(1)
        .base_array_layer(0)
        .layer_count(1)
}

/// The colour format of every offscreen target: 8-bit sRGB, so shaders work in linear light and
/// the bytes read back are ready for a PNG. A window's frames are rendered in it too and then
/// copied to the swapchain image, so the window shows the bytes `render` writes
/// (docs/viewer.md, "Presentation path").
pub const OFFSCREEN_COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

/// The attachment formats a pipeline is built for: those of the target it draws into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TargetFormats {
    pub color: vk::Format,
    pub depth: vk::Format,
}

/// Where a frame draws: a colour + depth pair of any size, rendered with dynamic rendering.
/// What happens to the colour afterwards (readback into a buffer, a copy to a swapchain image)
/// is the caller's business, not the target's.
pub struct RenderTarget {
    pub color: Image,
    pub depth: Image,
}

impl RenderTarget {
    /// An offscreen target: `OFFSCREEN_COLOR_FORMAT` colour (readable by copies) and the first
    /// depth format the device can attach.
    pub fn offscreen(
        ctx: &Arc<Context>,
        name: &str,
        width: u32,
        height: u32,
    ) -> GpuResult<RenderTarget> {
        let limits = ctx.limits();
        if width == 0
            || height == 0
            || width > limits.max_image_dimension2_d
            || height > limits.max_image_dimension2_d
        {
            return Err(GpuError::Unsupported(format!(
                "a {width}x{height} target is outside this device's 1..={} pixels per side",
                limits.max_image_dimension2_d
            )));
        }
        let extent = vk::Extent2D { width, height };
        let color = Image::new_2d(
            ctx,
            &format!("{name} colour"),
            extent,
            OFFSCREEN_COLOR_FORMAT,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            vk::ImageAspectFlags::COLOR,
            1,
        )?;
        let depth = Image::new_2d(
            ctx,
            &format!("{name} depth"),
            extent,
            depth_format(ctx)?,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            vk::ImageAspectFlags::DEPTH,
            1,
        )?;
        Ok(RenderTarget { color, depth })
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.color.extent()
    }

    /// The formats a pipeline drawing into this target must be built for.
    pub fn formats(&self) -> TargetFormats {
        TargetFormats {
            color: self.color.format(),
            depth: self.depth.format(),
        }
    }
}

/// The formats of every offscreen target on `ctx` (`RenderTarget::offscreen`), for pipelines
/// built before their targets.
pub fn offscreen_formats(ctx: &Context) -> GpuResult<TargetFormats> {
    Ok(TargetFormats {
        color: OFFSCREEN_COLOR_FORMAT,
        depth: depth_format(ctx)?,
    })
}

/// The first depth format the device can attach (the spec guarantees one of these).
pub fn depth_format(ctx: &Context) -> GpuResult<vk::Format> {
    for format in [
        vk::Format::D32_SFLOAT,
        vk::Format::X8_D24_UNORM_PACK32,
        vk::Format::D16_UNORM,
    ] {
        // SAFETY: querying format properties of the context's physical device.
        let props = unsafe {
            ctx.instance()
                .get_physical_device_format_properties(ctx.physical_device(), format)
        };
        if props
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT)
        {
            return Ok(format);
        }
    }
    Err(GpuError::Unsupported("no depth attachment format".into()))
}
