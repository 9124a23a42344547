//! Base-colour textures (docs/gltf.md, "Materials"): the encoded images the file holds (in a
//! buffer view, a file beside it or a data URI), how a material samples one (its sampler's wrap
//! modes, `KHR_texture_transform`), and their decoding to RGBA8 (PNG or JPEG).
//!
//! An image that cannot be read or decoded is not an error: the material is drawn with its
//! `baseColorFactor` alone and a note says why.

use std::path::Path;

use super::container;

/// How a texture coordinate outside 0..1 wraps (glTF sampler `wrapS`/`wrapT`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// `KHR_texture_transform`: `uv' = T(offset) R(rotation) S(scale) uv`, the extension's
/// `translation * rotation * scale`. Its rotation turns the UVs counter-clockwise as seen in the
/// image (v points down), the sense of the extension's worked example ("the lower left
/// quadrant of the source image, rotated clockwise 90°") and of three.js's `setUvTransform`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    pub offset: [f64; 2],
    /// Radians, counter-clockwise in UV space.
    pub rotation: f64,
    pub scale: [f64; 2],
}

impl UvTransform {
    /// The extension's transform applied to `uv`:
    ///   u' =  cos r * sx * u + sin r * sy * v + ox
    ///   v' = -sin r * sx * u + cos r * sy * v + oy
    pub fn apply(&self, [u, v]: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.rotation.sin_cos();
        let (su, sv) = (self.scale[0] * u, self.scale[1] * v);
        [
            c * su + s * sv + self.offset[0],
            -s * su + c * sv + self.offset[1],
        ]
    }

    fn is_identity(&self) -> bool {
        self.offset == [0.0; 2] && self.rotation == 0.0 && self.scale == [1.0; 2]
    }
}

/// A texel filter: the nearest texel (or level), or a linear blend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    Nearest,
    Linear,
}

/// Texel filtering, glTF sampler `magFilter` and `minFilter`; linear and mipmapped (linear
/// between levels) where the file leaves them unset, as it lets the renderer choose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Filters {
    pub magnify: Filter,
    pub minify: Filter,
    /// Between mip levels; `None` reads level 0 alone (`minFilter` NEAREST or LINEAR).
    pub mipmap: Option<Filter>,
}

impl Default for Filters {
    fn default() -> Filters {
        Filters {
            magnify: Filter::Linear,
            minify: Filter::Linear,
            mipmap: Some(Filter::Linear),
        }
    }
}

/// How a material's `baseColorTexture` is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureSampling {
    /// `wrapS`, `wrapT` (repeat when the texture has no sampler).
    pub wrap: [Wrap; 2],
    pub filters: Filters,
    /// `KHR_texture_transform`, when present and not the identity.
    pub transform: Option<UvTransform>,
}

/// One image of the file, still encoded.
#[derive(Clone, Debug)]
pub struct GltfImage {
    /// The image's name, else `image N`.
    pub name: String,
    /// The encoded bytes, or why they cannot be read (a missing file, a view past its buffer).
    pub bytes: Result<Vec<u8>, String>,
}

/// A decoded image: `width * height` RGBA8 texels, rows top first, sRGB-encoded.
#[derive(Clone, Debug, PartialEq)]
pub struct Texels {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

pub fn wrap(mode: gltf::texture::WrappingMode) -> Wrap {
    match mode {
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    }
}

/// The filters of a glTF sampler (the default where a filter is unset).
pub fn filters(sampler: &gltf::texture::Sampler<'_>) -> Filters {
    use Filter::{Linear, Nearest};
    use gltf::texture::{MagFilter, MinFilter};
    let default = Filters::default();
    let magnify = match sampler.mag_filter() {
        Some(MagFilter::Nearest) => Nearest,
        Some(MagFilter::Linear) | None => default.magnify,
    };
    let (minify, mipmap) = match sampler.min_filter() {
        Some(MinFilter::Nearest) => (Nearest, None),
        Some(MinFilter::Linear) => (Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Nearest, Some(Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Linear, Some(Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Nearest, Some(Linear)),
        Some(MinFilter::LinearMipmapLinear) => (Linear, Some(Linear)),
        None => (default.minify, default.mipmap),
    };
    Filters {
        magnify,
        minify,
        mipmap,
    }
}

/// The sampling of `info` (a material's `baseColorTexture`) and the `TEXCOORD_n` set it reads
/// (the transform's `texCoord` overrides the texture's).
pub fn sampling(info: &gltf::texture::Info<'_>) -> (TextureSampling, u32) {
    let sampler = info.texture().sampler();
    let transform = info.texture_transform();
    let tex_coord = transform
        .as_ref()
        .and_then(|t| t.tex_coord())
        .unwrap_or(info.tex_coord());
    let transform = transform
        .map(|t| UvTransform {
            offset: t.offset().map(f64::from),
            rotation: f64::from(t.rotation()),
            scale: t.scale().map(f64::from),
        })
        .filter(|t| !t.is_identity());
    (
        TextureSampling {
            wrap: [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())],
            filters: filters(&sampler),
            transform,
        },
        tex_coord,
    )
}

/// Every image of the file, encoded: the bytes of its buffer view (bounds-checked), of the
/// file its URI names beside the asset, or of its data URI.
pub fn read_images(document: &gltf::Document, buffers: &[Vec<u8>], path: &Path) -> Vec<GltfImage> {
    document
        .images()
        .map(|image| {
            let index = image.index();
            let name = image
                .name()
                .map_or_else(|| format!("image {index}"), str::to_string);
            let bytes = match image.source() {
                gltf::image::Source::View { view, .. } => view_bytes(buffers, &view),
                gltf::image::Source::Uri { uri, .. } => uri_bytes(path, uri),
            };
            GltfImage { name, bytes }
        })
        .collect()
}

fn view_bytes(buffers: &[Vec<u8>], view: &gltf::buffer::View<'_>) -> Result<Vec<u8>, String> {
    let buffer = buffers
        .get(view.buffer().index())
        .ok_or_else(|| format!("buffer view {} names a missing buffer", view.index()))?;
    let (start, length) = (view.offset(), view.length());
    start
        .checked_add(length)
        .and_then(|end| buffer.get(start..end))
        .map(<[u8]>::to_vec)
        .ok_or_else(|| {
            format!(
                "buffer view {} (bytes {start}..{}) reaches past the end of buffer {}, which holds {} bytes",
                view.index(),
                start.saturating_add(length),
                view.buffer().index(),
                buffer.len()
            )
        })
}

fn uri_bytes(path: &Path, uri: &str) -> Result<Vec<u8>, String> {
    if let Some(data) = uri.strip_prefix("data:") {
        let (_, payload) = data
            .split_once(";base64,")
            .ok_or("expected a base64 data URI (data:...;base64,...)")?;
        return container::decode_base64(payload)
            .ok_or_else(|| "the data URI is not valid base64".into());
    }
    let file = container::sibling(path, uri);
    std::fs::read(&file).map_err(|e| format!("cannot read {} ({e})", file.display()))
}

/// Decodes `bytes` (PNG or JPEG, told by their first bytes) to RGBA8.
pub fn decode(bytes: &[u8]) -> Result<Texels, String> {
    let format = image::guess_format(bytes)
        .map_err(|_| "expected a PNG or JPEG image, found neither signature".to_string())?;
    if !matches!(format, image::ImageFormat::Png | image::ImageFormat::Jpeg) {
        return Err(format!("expected a PNG or JPEG image, found {format:?}"));
    }
    let decoded = image::load_from_memory_with_format(bytes, format)
        .map_err(|e| format!("cannot decode the {format:?} image: {e}"))?
        .into_rgba8();
    Ok(Texels {
        width: decoded.width(),
        height: decoded.height(),
        rgba: decoded.into_raw(),
    })
}

#[cfg(test)]
mod tests {
    use super::{UvTransform, decode};

    #[test]
    fn the_transform_maps_the_unit_square_as_the_extensions_example_says() {
        // The extension's first example, offset (0, 1), rotation pi/2, scale (0.5, 0.5):
        // "only the lower left quadrant of the source image, rotated clockwise 90°". The unit
        // square's corners land on that quadrant's (u in 0..0.5, v in 0.5..1, v down): uv (0, 0)
        // on its bottom-left corner (0, 1), (1, 0) on its top-left (0, 0.5), (0, 1) on its
        // bottom-right (0.5, 1), (1, 1) on its top-right (0.5, 0.5).
        let t = UvTransform {
            offset: [0.0, 1.0],
            rotation: std::f64::consts::FRAC_PI_2,
            scale: [0.5, 0.5],
        };
        for (uv, expected) in [
            ([0.0, 0.0], [0.0, 1.0]),
            ([1.0, 0.0], [0.0, 0.5]),
            ([0.0, 1.0], [0.5, 1.0]),
            ([1.0, 1.0], [0.5, 0.5]),
        ] {
            let [u, v] = t.apply(uv);
            assert!(
                (u - expected[0]).abs() < 1e-12 && (v - expected[1]).abs() < 1e-12,
                "{uv:?} -> ({u}, {v}), expected {expected:?}"
            );
        }
        // Its second example, offset (0, 1) and scale (1, -1), flips v alone.
        let flip = UvTransform {
            offset: [0.0, 1.0],
            rotation: 0.0,
            scale: [1.0, -1.0],
        };
        assert_eq!(flip.apply([0.25, 0.125]), [0.25, 0.875]);
    }

    #[test]
    fn a_png_decodes_to_its_texels_and_other_bytes_are_refused() {
        // A 2x1 PNG written by the image crate's encoder: red, then half-transparent blue.
        let mut png = Vec::new();
        let source = image::RgbaImage::from_raw(2, 1, vec![255, 0, 0, 255, 0, 0, 255, 128])
            .expect("2x1 texels");
        source
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .expect("encode");
        let texels = decode(&png).expect("decode");
        assert_eq!((texels.width, texels.height), (2, 1));
        assert_eq!(texels.rgba, vec![255, 0, 0, 255, 0, 0, 255, 128]);
        assert!(decode(b"not an image").unwrap_err().contains("PNG or JPEG"));
    }

    #[test]
    fn a_jpeg_decodes_to_its_colour_within_the_codecs_loss() {
        // An 8x8 block of one colour, JPEG-encoded at quality 95 by the image crate's encoder:
        // a flat block keeps only its DC term, so every texel decodes within a few codes of it
        // (chroma subsampling and rounding), opaque, rows and size kept.
        let colour = [200u8, 120, 40];
        let source = image::RgbImage::from_fn(8, 8, |_, _| image::Rgb(colour));
        let mut jpeg = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 95)
            .encode_image(&source)
            .expect("encode");
        let texels = decode(&jpeg).expect("decode");
        assert_eq!((texels.width, texels.height), (8, 8));
        for texel in texels.rgba.chunks(4) {
            for c in 0..3 {
                assert!(texel[c].abs_diff(colour[c]) <= 4, "{texel:?} vs {colour:?}");
            }
            assert_eq!(texel[3], 255);
        }
    }
}
