//! Still frames through `render`'s own frame loop, kept in memory.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use image::RgbaImage;
use marionette::character::Character;
use marionette::gpu::Context;
use marionette::render::animation::{
    AnimationOptions, FrameLook, FrameSelection, render_animation,
};
use marionette::render::framing::CameraMode;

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
    let options = AnimationOptions {
        width,
        height,
        camera,
        frames: FrameSelection::Amc(frames.to_vec()),
        progress: false,
        look: look.clone(),
    };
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
