//! `render --gltf` (issue 23, docs/gltf.md "Import"): glTF characters' own clips through
//! `render`'s frame loop, under validation with synchronization validation, against reference
//! images of the shared models (renders of them may be committed, the models may not).

mod common;

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use common::reference::{Tolerance, assert_matches_reference};
use image::RgbaImage;
use marionette::gpu::{Context, Validation};
use marionette::render::animation::{AnimationOptions, FrameLook, FrameSelection};
use marionette::render::framing::CameraMode;
use marionette::render::gltf_animation::render_gltf_animation;
use marionette::render::gltf_character::GltfCharacter;

/// `render --gltf`'s options at 256x256: the fixed camera framed on the whole clip, every
/// output frame selected by the character, with shadows or without.
fn fixed_256(shadows: bool) -> AnimationOptions {
    AnimationOptions {
        width: 256,
        height: 256,
        camera: CameraMode::Fixed,
        frames: FrameSelection::Output,
        progress: false,
        look: FrameLook {
            shadows,
            ..FrameLook::default()
        },
    }
}

/// The character's selected frames drawn by `render --gltf`'s frame loop on `ctx`.
fn draw(
    ctx: &Arc<Context>,
    character: &GltfCharacter,
    options: &AnimationOptions,
) -> Vec<RgbaImage> {
    let mut images: Vec<RgbaImage> = Vec::new();
    render_gltf_animation(
        ctx,
        character,
        options,
        &mut images,
        &AtomicBool::new(false),
    )
    .expect("render");
    images
}

/// Output frame `frame` of `clip` at `fps`, 256x256, the fixed camera framed on the whole
/// clip, shadows on, as `render --gltf` draws it; with the driver's name.
fn still(file: &Path, clip: &str, fps: f64, frame: u64) -> (RgbaImage, String) {
    let mut character = GltfCharacter::load(file, Some(clip), fps).expect("the model loads");
    character
        .select_frames(Some(frame), Some(frame + 1))
        .expect("the frame is in the clip");
    common::gpu::with_validated_context(Validation::Synchronization, "render --gltf", |ctx| {
        let mut images = draw(ctx, &character, &fixed_256(true));
        assert_eq!(images.len(), 1);
        let driver = common::reference::driver_string(ctx.info());
        (images.remove(0), driver)
    })
}

#[test]
fn cesium_man_at_two_times_matches_its_references() {
    let data = require_shared_data!();
    let file = data.join("gltf/CesiumMan_with_light.glb");
    // gltf_cesiumman_050: CesiumMan at 0.5 s of its 2 s walk (output frame 2 at 4 fps),
    // mid-stride, with its JPEG base-colour texture (a white suit with blue and green panels),
    // small in the frame because the framing holds the file's ground plane and its two walls
    // (no material: glTF's default white).
    // gltf_cesiumman_125: the same clip at 1.25 s (frame 5), the legs passing each other.
    for (frame, name) in [(2, "gltf_cesiumman_050"), (5, "gltf_cesiumman_125")] {
        let (image, driver) = still(&file, "0", 4.0, frame);
        assert_matches_reference(name, &image, &driver, Tolerance::default());
    }
}

#[test]
fn robot_expressive_dancing_matches_its_reference() {
    let data = require_shared_data!();
    let file = data.join("gltf/RobotExpressive.glb");
    // gltf_robot_dance_150: RobotExpressive at 1.5 s of `Dance` (frame 3 at 2 fps), leaning,
    // one arm swung out: its four skins and fifteen rigid parts in their materials' base
    // colours (orange body, grey metal, black eyes), the face's morph targets not applied.
    let (image, driver) = still(&file, "Dance", 2.0, 3);
    assert_matches_reference(
        "gltf_robot_dance_150",
        &image,
        &driver,
        Tolerance::default(),
    );
}

#[path = "common/gltf_build.rs"]
mod gltf_build;

/// The base-colour texture of `textured_quad_glb`: `width x height` sRGB RGBA8 texels (rows top
/// first), sampled with clamp-to-edge wrapping or glTF's default repeat, with `NEAREST`
/// filters or the default ones (unset: linear, mipmapped), and through `KHR_texture_transform`
/// (offset, scale) when given.
struct QuadTexture {
    width: u32,
    height: u32,
    texels: Vec<u8>,
    clamp: bool,
    nearest: bool,
    transform: Option<([f32; 2], [f32; 2])>,
}

/// A unit quad standing in the x-y plane (y up, floor at 0), `TEXCOORD_0` with glTF's origin at
/// the image's top-left: v = 0 along its top edge (y = 1), v = 1 along its bottom. Its material
/// has `factor` as its `baseColorFactor` and samples `texture` as its `baseColorTexture` (none:
/// untextured). A second, untextured triangle with a green `baseColorFactor` stands beside it.
fn textured_quad_glb(texture: Option<&QuadTexture>, factor: [f32; 4]) -> Vec<u8> {
    use gltf_build::Builder;
    use gltf_json as json;
    use json::accessor::Type;
    use json::validation::Checked::Valid;
    let mut b = Builder::new();
    let corners = [
        ([0.0, 1.0, 0.0], [0.0, 0.0]),
        ([0.0, 0.0, 0.0], [0.0, 1.0]),
        ([1.0, 0.0, 0.0], [1.0, 1.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0]),
        ([1.0, 0.0, 0.0], [1.0, 1.0]),
        ([1.0, 1.0, 0.0], [1.0, 0.0]),
    ];
    let positions: Vec<[f32; 3]> = corners.iter().map(|c| c.0).collect();
    let uvs: Vec<f32> = corners.iter().flat_map(|c| c.1).collect();
    let quad = b.mesh(&positions, &[]);
    let uv = b.floats(&uvs, Type::Vec2);
    let base_color_texture = texture.map(|t| {
        let mut png = Vec::new();
        RgbaImage::from_raw(t.width, t.height, t.texels.clone())
            .expect("width * height texels")
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .expect("encode the PNG");
        let view = b.view(&png);
        let image = b.root.push(json::Image {
            buffer_view: Some(view),
            mime_type: Some(json::image::MimeType("image/png".into())),
            name: Some("quad texels".into()),
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
        let sampler = (t.clamp || t.nearest).then(|| {
            use json::texture::{MagFilter, MinFilter, Sampler, WrappingMode};
            let wrap = Valid(if t.clamp {
                WrappingMode::ClampToEdge
            } else {
                WrappingMode::Repeat
            });
            b.root.push(Sampler {
                wrap_s: wrap,
                wrap_t: wrap,
                mag_filter: t.nearest.then_some(Valid(MagFilter::Nearest)),
                min_filter: t.nearest.then_some(Valid(MinFilter::Nearest)),
                ..Default::default()
            })
        });
        let texture = b.root.push(json::Texture {
            name: None,
            sampler,
            source: image,
            extensions: None,
            extras: Default::default(),
        });
        let extensions = t.transform.map(|(offset, scale)| {
            use json::extensions::texture as ext;
            ext::Info {
                texture_transform: Some(ext::TextureTransform {
                    offset: ext::TextureTransformOffset(offset),
                    rotation: ext::TextureTransformRotation(0.0),
                    scale: ext::TextureTransformScale(scale),
                    tex_coord: None,
                    extras: Default::default(),
                }),
            }
        });
        json::texture::Info {
            index: texture,
            tex_coord: 0,
            extensions,
            extras: Default::default(),
        }
    });
    if texture.is_some_and(|t| t.transform.is_some()) {
        b.root.extensions_used = vec!["KHR_texture_transform".into()];
    }
    let quad_material = b.root.push(json::Material {
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(factor),
            base_color_texture,
            ..Default::default()
        },
        ..Default::default()
    });
    let green = b.root.push(json::Material {
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([0.0, 1.0, 0.0, 1.0]),
            ..Default::default()
        },
        ..Default::default()
    });
    let primitive = &mut b.root.meshes[quad.value()].primitives[0];
    primitive
        .attributes
        .insert(Valid(json::mesh::Semantic::TexCoords(0)), uv);
    primitive.material = Some(quad_material);
    let side = b.mesh(&[[1.2, 0.0, 0.0], [1.6, 0.0, 0.0], [1.4, 0.8, 0.0]], &[]);
    b.root.meshes[side.value()].primitives[0].material = Some(green);
    b.node(json::Node {
        mesh: Some(quad),
        ..Default::default()
    });
    b.node(json::Node {
        mesh: Some(side),
        ..Default::default()
    });
    b.glb()
}

/// `glb` written to the test directory as `name.glb` and loaded.
fn load_quad(name: &str, glb: Vec<u8>) -> GltfCharacter {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render_gltf");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.glb"));
    std::fs::write(&file, glb).unwrap();
    GltfCharacter::load(&file, None, 30.0).unwrap()
}

/// `glb` loaded (`load_quad`) and its first frame drawn at 256x256 (fixed camera, no shadows)
/// under synchronization validation, saved as `name.png`.
fn render_quad(name: &str, glb: Vec<u8>) -> (GltfCharacter, RgbaImage) {
    let character = load_quad(name, glb);
    let image = common::gpu::with_validated_context(Validation::Synchronization, name, |ctx| {
        draw(ctx, &character, &fixed_256(false)).remove(0)
    });
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render_gltf");
    image.save(dir.join(format!("{name}.png"))).unwrap();
    (character, image)
}

/// The quad's pixels in `textured`: those where it differs from `white`, the same file drawn
/// with the quad untextured and white (the grid's red and blue axes, the green triangle and the
/// background are alike in both).
fn quad_pixels(textured: &RgbaImage, white: &RgbaImage) -> Vec<(u32, u32)> {
    white
        .enumerate_pixels()
        .filter(|&(x, y, p)| {
            let t = textured.get_pixel(x, y);
            (0..3).any(|c| t[c].abs_diff(p[c]) > 4)
        })
        .map(|(x, y, _)| (x, y))
        .collect()
}

/// A 1x1 white PNG with the default sampler.
fn one_white_texel() -> QuadTexture {
    QuadTexture {
        width: 1,
        height: 1,
        texels: vec![255; 4],
        clamp: false,
        nearest: false,
        transform: None,
    }
}

/// The mean image row (0 at the top) of the pixels of `among` that `pick` selects, and their
/// count.
fn mean_row(
    image: &RgbaImage,
    among: &[(u32, u32)],
    pick: impl Fn(&image::Rgba<u8>) -> bool,
) -> (f64, usize) {
    let rows: Vec<u32> = among
        .iter()
        .filter(|&&(x, y)| pick(image.get_pixel(x, y)))
        .map(|&(_, y)| y)
        .collect();
    let sum: f64 = rows.iter().map(|&y| f64::from(y)).sum();
    (sum / rows.len().max(1) as f64, rows.len())
}

#[test]
fn the_base_color_texture_is_drawn_upright_and_through_its_transform() {
    // A pixel whose channel `c` is bright and over 3 times each other channel.
    let dominant = |c: usize| {
        move |p: &image::Rgba<u8>| {
            let [r, g, b] = [p[0], p[1], p[2]].map(u32::from);
            let others = [r, g, b]
                .iter()
                .enumerate()
                .filter(|&(k, _)| k != c)
                .map(|(_, &v)| v)
                .max()
                .unwrap_or(0);
            [r, g, b][c] > 60 && [r, g, b][c] > 3 * others
        }
    };
    let (red, green, blue) = (dominant(0), dominant(1), dominant(2));
    // An 8x8 PNG, top half red and bottom half blue. No transform: the image's top rows (red)
    // lie on the quad's top half, so red is drawn above blue (a smaller mean row). With the
    // transform v' = 1 - v (scale (1, -1), offset (0, 1)) the halves swap. The untextured
    // triangle keeps its green factor either way (as many green pixels as without the texture).
    let (_, white) = render_quad("quad_untextured", textured_quad_glb(None, [1.0; 4]));
    let all: Vec<(u32, u32)> = white.enumerate_pixels().map(|(x, y, _)| (x, y)).collect();
    let (_, greens) = mean_row(&white, &all, green);
    let halves: Vec<u8> = (0..8 * 8)
        .flat_map(|i| {
            if i < 32 {
                [255, 0, 0, 255]
            } else {
                [0, 0, 255, 255]
            }
        })
        .collect();
    for (name, transform, red_on_top) in [
        ("quad_plain", None, true),
        ("quad_flipped", Some(([0.0, 1.0], [1.0, -1.0])), false),
    ] {
        let texture = QuadTexture {
            width: 8,
            height: 8,
            texels: halves.clone(),
            clamp: false,
            nearest: false,
            transform,
        };
        let (character, image) = render_quad(name, textured_quad_glb(Some(&texture), [1.0; 4]));
        let drawn = character
            .mesh
            .texture
            .as_ref()
            .expect("the texture is drawn");
        assert_eq!((drawn.texels.width, drawn.texels.height), (8, 8));
        let quad = quad_pixels(&image, &white);
        let (red_row, reds) = mean_row(&image, &quad, red);
        let (blue_row, blues) = mean_row(&image, &quad, blue);
        let greens_now = mean_row(&image, &all, green).1;
        assert!(
            greens_now.abs_diff(greens) < 10,
            "{name}: {greens_now} green pixels, {greens} untextured"
        );
        assert!(
            reds > 500 && blues > 500 && greens > 100,
            "{name}: {reds} red, {blues} blue, {greens} green pixels"
        );
        assert_eq!(
            red_row < blue_row,
            red_on_top,
            "{name}: red at row {red_row:.1}, blue at {blue_row:.1}"
        );
    }
}

/// The sRGB transfer function (IEC 61966-2-1), 8-bit code to linear light.
fn srgb_to_linear(code: u8) -> f64 {
    let c = f64::from(code) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Its inverse, linear light to the nearest 8-bit code.
fn linear_to_srgb(linear: f64) -> f64 {
    let c = if linear <= 0.0031308 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    };
    c * 255.0
}

#[test]
fn textured_pixels_are_the_lit_factor_times_the_decoded_texels() {
    // A 2x2 texture of known sRGB colours, sampled clamp-to-edge, on the quad with the factor
    // (1, 0.5, 1): the quad faces one way and nothing shadows it, so every pixel of it is lit
    // alike, and the shading is linear in the albedo: a pixel of it is
    //   encode(L * factor * decode(texel))
    // where L is the lit colour of a white albedo (the same quad drawn untextured, factor 1)
    // and encode/decode the sRGB transfer function. A texture read without the sRGB decode,
    // or a factor not applied, gives other colours (128 would scale by 0.502 instead of 0.216).
    // With the default (linear) filters, near each corner of the quad (u, v < 1/4 from it) the
    // bilinear filter reads the corner texel alone, clamped, so each texel's colour appears
    // exactly there (1/16 of the quad each). With the sampler's magFilter and minFilter
    // NEAREST, each texel's colour fills its whole quarter of the quad.
    let texels: [[u8; 4]; 4] = [
        [255, 128, 0, 255], // top left
        [0, 255, 64, 255],  // top right
        [64, 0, 255, 255],  // bottom left
        [128, 128, 128, 255],
    ];
    let factor = [1.0, 0.5, 1.0, 1.0];
    let (_, white) = render_quad("quad_white", textured_quad_glb(None, [1.0; 4]));
    for nearest in [false, true] {
        let name = if nearest {
            "quad_texels_nearest"
        } else {
            "quad_texels"
        };
        let texture = QuadTexture {
            width: 2,
            height: 2,
            texels: texels.concat(),
            clamp: true,
            nearest,
            transform: None,
        };
        let (character, textured) = render_quad(name, textured_quad_glb(Some(&texture), factor));
        assert!(character.mesh.texture.is_some());
        // The quad's pixels: those the texture changed (no texel is white under the factor).
        let quad = quad_pixels(&textured, &white);
        assert!(quad.len() > 2000, "{name}: {} quad pixels", quad.len());
        // L: the untextured quad is one flat colour (to a code of rounding), its commonest.
        let mut counts = std::collections::HashMap::new();
        for &(x, y) in &quad {
            *counts.entry(white.get_pixel(x, y).0).or_insert(0usize) += 1;
        }
        let lit = counts
            .into_iter()
            .max_by_key(|&(_, n)| n)
            .map(|(p, _)| p)
            .expect("quad pixels");
        let flat = quad
            .iter()
            .filter(|&&(x, y)| (0..3).all(|c| white.get_pixel(x, y)[c].abs_diff(lit[c]) <= 1))
            .count();
        assert!(
            flat * 100 >= quad.len() * 99,
            "{flat} of {} pixels flat",
            quad.len()
        );
        let mut rows = Vec::new();
        let mut matched = 0;
        for (k, texel) in texels.iter().enumerate() {
            let expected: Vec<f64> = (0..3)
                .map(|c| {
                    linear_to_srgb(
                        srgb_to_linear(lit[c]) * f64::from(factor[c]) * srgb_to_linear(texel[c]),
                    )
                })
                .collect();
            let matching: Vec<(u32, u32)> = quad
                .iter()
                .copied()
                .filter(|&(x, y)| {
                    let p = textured.get_pixel(x, y);
                    (0..3).all(|c| (f64::from(p[c]) - expected[c]).abs() <= 2.5)
                })
                .collect();
            // A corner region is 1/16 of the quad, a quarter 1/4 (seen in perspective, a
            // far quarter covers fewer pixels); a few edge pixels are lost to coverage.
            let share = if nearest { 8 } else { 25 };
            assert!(
                matching.len() * share >= quad.len(),
                "{name}: texel {k} {texel:?}: {} of {} quad pixels within 2.5 codes of {expected:.1?} (lit {lit:?})",
                matching.len(),
                quad.len()
            );
            matched += matching.len();
            let mean =
                matching.iter().map(|&(_, y)| f64::from(y)).sum::<f64>() / matching.len() as f64;
            rows.push(mean);
        }
        // Nearest: every pixel is one texel's colour, none a blend.
        if nearest {
            assert!(
                matched * 100 >= quad.len() * 98,
                "{name}: {matched} of {} pixels are a texel's colour",
                quad.len()
            );
        }
        // The top texels are drawn on the quad's top (smaller rows), the bottom ones below.
        assert!(
            rows[0].max(rows[1]) < rows[2].min(rows[3]),
            "{name}: mean rows of the texels' pixels: {rows:?}"
        );
    }
}

#[test]
fn the_mip_chain_averages_the_texels_in_linear_light() {
    // A 512x512 checkerboard of black and white texels on the quad, which covers about 100
    // pixels across: minified 4 to 5 times, so the sampler reads levels 2 and beyond, never
    // level 0. Each blitted level halves the one above with a linear filter, which averages
    // 2x2 texels in linear light (the format is sRGB): every level from 1 down is uniformly
    // 0.5, and the quad is drawn as encode(L x 0.5), L its untextured lit colour (188 for a
    // white L = 255). Without the mip chain the checks alias into black and white speckle;
    // averaged in sRGB codes instead the grey would be decode(127.5) = 0.212 of L.
    let side = 512;
    let checker: Vec<u8> = (0..side * side)
        .flat_map(|i| {
            let (x, y) = (i % side, i / side);
            if (x + y) % 2 == 0 {
                [0, 0, 0, 255]
            } else {
                [255; 4]
            }
        })
        .collect();
    let texture = QuadTexture {
        width: side as u32,
        height: side as u32,
        texels: checker,
        clamp: false,
        nearest: false,
        transform: None,
    };
    let (character, textured) =
        render_quad("quad_checker", textured_quad_glb(Some(&texture), [1.0; 4]));
    assert!(character.mesh.texture.is_some());
    let (_, white) = render_quad("quad_checker_white", textured_quad_glb(None, [1.0; 4]));
    let quad = quad_pixels(&textured, &white);
    assert!(quad.len() > 2000, "{} quad pixels", quad.len());
    let grey = quad
        .iter()
        .filter(|&&(x, y)| {
            let (t, w) = (textured.get_pixel(x, y), white.get_pixel(x, y));
            (0..3).all(|c| {
                let expected = linear_to_srgb(srgb_to_linear(w[c]) * 0.5);
                (f64::from(t[c]) - expected).abs() <= 3.0
            })
        })
        .count();
    assert!(
        grey * 100 >= quad.len() * 95,
        "{grey} of {} quad pixels within 3 codes of encode(L x 0.5)",
        quad.len()
    );
}

#[test]
fn an_image_that_does_not_decode_leaves_the_factor_and_says_why() {
    // The quad's texture swapped for bytes that are no image: the file still loads, nothing is
    // textured, and a note names the material, the image and the cause.
    let glb = textured_quad_glb(Some(&one_white_texel()), [1.0; 4]);
    let png_signature = [0x89, b'P', b'N', b'G'];
    let at = glb
        .windows(4)
        .position(|w| w == png_signature)
        .expect("the PNG is in the binary chunk");
    let mut broken = glb.clone();
    broken[at..at + 4].copy_from_slice(b"JUNK");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render_gltf");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("quad_junk_image.glb");
    std::fs::write(&file, broken).unwrap();
    let character = GltfCharacter::load(&file, None, 30.0).expect("loads without the texture");
    assert!(character.mesh.texture.is_none());
    assert!(character.mesh.uvs.is_empty());
    assert!(
        character
            .asset
            .notes
            .iter()
            .any(|n| n.contains("baseColorTexture image 0 (quad texels)")
                && n.contains("expected a PNG or JPEG image")
                && n.contains("drawn with its baseColorFactor")),
        "{:?}",
        character.asset.notes
    );
    // `skin` and `pose` load without decoding: no texture and no note about it.
    let untextured = GltfCharacter::load_untextured(&file, None, 30.0).unwrap();
    assert!(untextured.mesh.texture.is_none() && untextured.texture_decode_seconds.is_none());
    assert!(
        !untextured
            .asset
            .notes
            .iter()
            .any(|n| n.contains("baseColorTexture")),
        "{:?}",
        untextured.asset.notes
    );
}

#[test]
fn a_weight_views_colours_replace_the_texture_too() {
    // A view's colours (`--view truncation`) are drawn as they are, not times the texels.
    let mut viewed = load_quad(
        "quad_viewed",
        textured_quad_glb(Some(&one_white_texel()), [1.0; 4]),
    );
    assert!(viewed.mesh.texture.is_some() && !viewed.mesh.uvs.is_empty());
    let colors = vec![[10, 20, 30, 255]; viewed.figure.positions.len()];
    viewed.show_view_colors(colors.clone());
    assert_eq!(viewed.mesh.colors, colors);
    assert!(viewed.mesh.texture.is_none() && viewed.mesh.uvs.is_empty());
}
