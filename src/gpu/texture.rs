//! A sampled colour texture (a glTF base-colour map, docs/gltf.md "Materials"): an 8-bit sRGB
//! image whose mip chain is made on the GPU, each level blitted with linear filtering from the
//! one above, and the sampler the fragment shader reads it through (linear, mipmapped).
//!
//! The upload is one submission: staging buffer → level 0 (`vkCmdCopyBufferToImage`), then
//! level `i - 1` → level `i` (`vkCmdBlitImage`) down to 1×1, then every level to
//! `SHADER_READ_ONLY_OPTIMAL`. Each barrier below says which hazard it orders.

use std::sync::Arc;

use ash::vk;

use super::buffer::Buffer;
use super::command::CommandPool;
use super::context::Context;
use super::error::{GpuError, GpuResult, VkCall};
use super::image::{Image, Scope, subresource_range, transition};
use super::owned::Owned;
use super::recorder::Recorder;

/// The texture's format: glTF base-colour images are sRGB-encoded, so sampling decodes them to
/// linear light, where the shader multiplies them with the linear `baseColorFactor`.
pub const TEXTURE_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

/// The features the blit chain needs of `TEXTURE_FORMAT` with optimal tiling: blitting from and
/// to it, with linear filtering.
const MIP_BLIT_FEATURES: vk::FormatFeatureFlags = vk::FormatFeatureFlags::from_raw(
    vk::FormatFeatureFlags::BLIT_SRC.as_raw()
        | vk::FormatFeatureFlags::BLIT_DST.as_raw()
        | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR.as_raw(),
);

/// An image and its sampler, ready for fragment-shader reads in `SHADER_READ_ONLY_OPTIMAL`.
pub struct Texture {
    // The sampler and the image are independent; either may drop first.
    image: Image,
    sampler: Owned<vk::Sampler>,
    levels: u32,
}

/// How a texture is sampled: `address` wrapping in u and v, the filters when magnified and
/// minified, and between mip levels (`None`: level 0 alone).
#[derive(Clone, Copy, Debug)]
pub struct Sampling {
    pub address: [vk::SamplerAddressMode; 2],
    pub magnify: vk::Filter,
    pub minify: vk::Filter,
    pub mipmap: Option<vk::SamplerMipmapMode>,
}

/// Mip levels of a full chain down to 1×1: `floor(log2(max(w, h))) + 1`.
pub fn full_chain_levels(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

impl Texture {
    /// Uploads `rgba` (`width * height` sRGB RGBA8 texels, rows top first) through `pool`, with
    /// its mip chain when the device can blit the format with linear filtering (one level
    /// otherwise), sampled as `sampling` says. The chain is made whatever `sampling` says, so
    /// that one upload path serves every sampler.
    pub fn upload(
        ctx: &Arc<Context>,
        pool: &CommandPool,
        name: &str,
        (width, height): (u32, u32),
        rgba: &[u8],
        sampling: Sampling,
    ) -> GpuResult<Texture> {
        let limit = ctx.limits().max_image_dimension2_d;
        if width == 0 || height == 0 || width > limit || height > limit {
            return Err(GpuError::Unsupported(format!(
                "texture {name:?}: {width}x{height} is outside this device's 1..={limit} texels per side"
            )));
        }
        let bytes = u64::from(width) * u64::from(height) * 4;
        if rgba.len() as u64 != bytes {
            return Err(GpuError::Unsupported(format!(
                "texture {name:?}: {} bytes for {width}x{height} RGBA8 texels ({bytes} expected)",
                rgba.len()
            )));
        }
        let levels = if mip_blits_supported(ctx) {
            full_chain_levels(width, height)
        } else {
            1
        };
        let staging = Buffer::staging(ctx, name, rgba)?;
        let image = Image::new_2d(
            ctx,
            name,
            vk::Extent2D { width, height },
            TEXTURE_FORMAT,
            vk::ImageUsageFlags::TRANSFER_SRC
                | vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::SAMPLED,
            vk::ImageAspectFlags::COLOR,
            levels,
        )?;
        pool.run_once_with(&format!("upload {name}"), |rec| {
            record_upload(rec, &staging, &image, levels);
            Ok(())
        })?;
        let sampler = sampler(ctx, &format!("{name} sampler"), levels, sampling)?;
        Ok(Texture {
            image,
            sampler,
            levels,
        })
    }

    pub fn view(&self) -> vk::ImageView {
        self.image.view()
    }

    pub fn sampler(&self) -> vk::Sampler {
        self.sampler.raw()
    }

    /// Mip levels in the image (1 where the device cannot blit the format linearly).
    pub fn levels(&self) -> u32 {
        self.levels
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.image.extent()
    }
}

/// Whether `TEXTURE_FORMAT` can be blitted with linear filtering (lavapipe can).
fn mip_blits_supported(ctx: &Context) -> bool {
    // SAFETY: querying format properties of the context's physical device.
    let props = unsafe {
        ctx.instance()
            .get_physical_device_format_properties(ctx.physical_device(), TEXTURE_FORMAT)
    };
    props.optimal_tiling_features.contains(MIP_BLIT_FEATURES)
}

/// The layout transition of mip levels `first..first + count` of `image`.
fn levels_barrier(
    image: vk::Image,
    (first, count): (u32, u32),
    scopes: (Scope, Scope),
    layouts: (vk::ImageLayout, vk::ImageLayout),
) -> vk::ImageMemoryBarrier2<'static> {
    transition(image, vk::ImageAspectFlags::COLOR, scopes, layouts).subresource_range(
        subresource_range(vk::ImageAspectFlags::COLOR)
            .base_mip_level(first)
            .level_count(count),
    )
}

fn level_layers(level: u32) -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .mip_level(level)
        .base_array_layer(0)
        .layer_count(1)
}

/// The far corner of mip level `level` of a `extent` image (each side halved, at least 1).
fn level_corner(extent: vk::Extent2D, level: u32) -> vk::Offset3D {
    vk::Offset3D {
        x: (extent.width >> level).max(1) as i32,
        y: (extent.height >> level).max(1) as i32,
        z: 1,
    }
}

/// Records the copy into level 0, the blit chain and the final transitions.
fn record_upload(rec: &Recorder<'_>, staging: &Buffer, image: &Image, levels: u32) {
    let raw = image.raw();
    let extent = image.extent();
    let layout_only = Scope(vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);
    let sampled = Scope(
        vk::PipelineStageFlags2::FRAGMENT_SHADER,
        vk::AccessFlags2::SHADER_SAMPLED_READ,
    );
    // The staging buffer's host write needs no barrier: the submission makes host writes made
    // before it visible to the device (vkQueueSubmit's implicit host-write ordering).
    // Every level to TRANSFER_DST before the copy and the blits write it. Nothing ran on the
    // new image before, so the source scope is empty; UNDEFINED discards nothing of value.
    rec.image_barriers(&[levels_barrier(
        raw,
        (0, levels),
        (layout_only, Scope::TRANSFER_WRITE),
        (
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        ),
    )]);
    let region = vk::BufferImageCopy::default()
        .image_subresource(level_layers(0))
        .image_extent(vk::Extent3D {
            width: extent.width,
            height: extent.height,
            depth: 1,
        });
    // The staging buffer holds width * height RGBA8 texels (checked by `upload`); level 0 is
    // in TRANSFER_DST_OPTIMAL.
    rec.copy_buffer_to_image(staging, raw, region);
    for level in 1..levels {
        // Read after write: the blit reads level - 1, which the copy (level 0) or the previous
        // blit wrote; the level moves to TRANSFER_SRC for it.
        rec.image_barriers(&[levels_barrier(
            raw,
            (level - 1, 1),
            (Scope::TRANSFER_WRITE, Scope::TRANSFER_READ),
            (
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            ),
        )]);
        let blit = vk::ImageBlit::default()
            .src_subresource(level_layers(level - 1))
            .src_offsets([vk::Offset3D::default(), level_corner(extent, level - 1)])
            .dst_subresource(level_layers(level))
            .dst_offsets([vk::Offset3D::default(), level_corner(extent, level)]);
        // Level - 1 is in TRANSFER_SRC_OPTIMAL and level in TRANSFER_DST_OPTIMAL, both within
        // the image; the format supports linear blits (`mip_blits_supported`, or there is no
        // level 1).
        rec.blit(raw, raw, &[blit], vk::Filter::LINEAR);
    }
    // Read after write, for the fragment shader: the last level was written by the copy or the
    // last blit (still TRANSFER_DST), the others were last read by a blit (TRANSFER_SRC; their
    // writes were made available by the barriers above). All go to SHADER_READ_ONLY before any
    // draw samples them; the reads need only the execution dependency before the transition.
    let last = levels - 1;
    let mut to_shader = vec![levels_barrier(
        raw,
        (last, 1),
        (Scope::TRANSFER_WRITE, sampled),
        (
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        ),
    )];
    if last > 0 {
        to_shader.push(levels_barrier(
            raw,
            (0, last),
            (
                Scope(
                    vk::PipelineStageFlags2::ALL_TRANSFER,
                    vk::AccessFlags2::NONE,
                ),
                sampled,
            ),
            (
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            ),
        ));
    }
    rec.image_barriers(&to_shader);
}

/// The sampler `sampling` describes, over the whole chain of `levels`, or over level 0 alone
/// without a mipmap filter: then `maxLod` is 0.25, the Vulkan spec's advice for OpenGL's
/// non-mipmapped minification (level 0 is read, and a minified texel still takes the minify
/// filter, which `maxLod` 0 would turn into the magnify one).
fn sampler(
    ctx: &Arc<Context>,
    name: &str,
    levels: u32,
    sampling: Sampling,
) -> GpuResult<Owned<vk::Sampler>> {
    let (mipmap_mode, max_lod) = match sampling.mipmap {
        Some(mode) => (mode, levels as f32),
        None => (vk::SamplerMipmapMode::NEAREST, 0.25),
    };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(sampling.magnify)
        .min_filter(sampling.minify)
        .mipmap_mode(mipmap_mode)
        .address_mode_u(sampling.address[0])
        .address_mode_v(sampling.address[1])
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .min_lod(0.0)
        .max_lod(max_lod);
    // SAFETY: valid create info; destroyed in Drop.
    let raw = unsafe { ctx.device().create_sampler(&info, None) }.call("vkCreateSampler")?;
    Ok(Owned::created(ctx, name, raw))
}

#[cfg(test)]
mod tests {
    use super::full_chain_levels;

    #[test]
    fn a_full_chain_ends_at_one_texel() {
        // 1 → 1 level; 2 → 2 (2, 1); 1024 → 11 (1024 .. 1); 1000x3 → 10 (512 > 1000 >= 512).
        for (width, height, levels) in [(1, 1, 1), (2, 1, 2), (1024, 1024, 11), (1000, 3, 10)] {
            assert_eq!(full_chain_levels(width, height), levels, "{width}x{height}");
        }
    }
}
