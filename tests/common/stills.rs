//! Still frames through `render`'s own frame loop, kept in memory.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use image::RgbaImage;
use marionette::character::Character;
use marionette::gpu::{Context, Validation};
use marionette::render::animation::{
    AnimationOptions, FrameLook, FrameSelection, render_animation,
};
use marionette::render::framing::CameraMode;
use marionette::render::gltf_animation::render_gltf_animation;
use marionette::render::gltf_character::GltfCharacter;

/// The AMC `frames` of `character`, `width`x`height` a panel, with `camera` (framed on the whole
/// clip) and `look`, as `render` draws them.
pub fn render_stills(
    ctx: &Arc<Context>,
    character: &Character,
    frames: &[u64],
    (width, height): (u32, u32),
    camera: CameraMode,
    look: &FrameLook,
) -> Vec<RgbaImage> {
    let options = still_options(
        (width, height),
        camera,
        look,
        FrameSelection::Amc(frames.to_vec()),
    );
    let mut images: Vec<RgbaImage> = Vec::new();
    let summary = render_animation(
        ctx,
        character,
        &options,
        &mut images,
        &AtomicBool::new(false),
    )
    .expect("render");
    assert_eq!(summary.frames, frames.len());
    assert_eq!(images.len(), frames.len());
    images
}

/// `render`'s options for stills: `frames` at `width`x`height` a panel, with `camera` and
/// `look`, no progress bar.
pub fn still_options(
    (width, height): (u32, u32),
    camera: CameraMode,
    look: &FrameLook,
    frames: FrameSelection,
) -> AnimationOptions {
    AnimationOptions {
        width,
        height,
        camera,
        frames,
        progress: false,
        look: look.clone(),
    }
}

/// Output `frames` of a glTF character (its clip's, or its capture's), `size` a panel, with
/// `camera` (framed on the whole clip) and `look`, as `render --gltf` draws them, each on a
/// fresh context under validation; with the driver's name.
pub fn render_gltf_stills(
    character: &mut GltfCharacter,
    frames: &[u64],
    size: (u32, u32),
    camera: CameraMode,
    look: &FrameLook,
) -> (Vec<RgbaImage>, String) {
    let options = still_options(size, camera, look, FrameSelection::Output);
    let mut images = Vec::new();
    let mut driver = String::new();
    for &frame in frames {
        character
            .select_frames(Some(frame), Some(frame + 1))
            .expect("the frame is in the clip");
        let what = "render --gltf stills";
        let (mut image, name) = super::gpu::with_validated_context(Validation::On, what, |ctx| {
            let mut out: Vec<RgbaImage> = Vec::new();
            render_gltf_animation(ctx, character, &options, &mut out, &AtomicBool::new(false))
                .expect("render");
            (out, super::reference::driver_string(ctx.info()))
        });
        assert_eq!(image.len(), 1);
        images.push(image.remove(0));
        driver = name;
    }
    (images, driver)
}
