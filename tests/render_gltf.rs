//! `render --gltf` (issue 23, docs/gltf.md "Import"): glTF characters' own clips through
//! `render`'s frame loop, under validation with synchronization validation, against reference
//! images of the shared models (renders of them may be committed, the models may not).

mod common;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use common::reference::{Tolerance, assert_matches_reference};
use image::RgbaImage;
use marionette::gpu::Validation;
use marionette::render::animation::{AnimationOptions, FrameLook, FrameSelection};
use marionette::render::framing::CameraMode;
use marionette::render::gltf_animation::render_gltf_animation;
use marionette::render::gltf_character::GltfCharacter;

/// Output frame `frame` of `clip` at `fps`, 256x256, the fixed camera framed on the whole
/// clip, shadows on, as `render --gltf` draws it; with the driver's name.
fn still(file: &Path, clip: &str, fps: f64, frame: u64) -> (RgbaImage, String) {
    let mut character = GltfCharacter::load(file, Some(clip), fps).expect("the model loads");
    character
        .select_frames(Some(frame), Some(frame + 1))
        .expect("the frame is in the clip");
    let options = AnimationOptions {
        width: 256,
        height: 256,
        camera: CameraMode::Fixed,
        frames: FrameSelection::Output,
        progress: false,
        look: FrameLook {
            shadows: true,
            ..FrameLook::default()
        },
    };
    common::gpu::with_validated_context(Validation::Synchronization, "render --gltf", |ctx| {
        let mut images: Vec<RgbaImage> = Vec::new();
        render_gltf_animation(
            ctx,
            &character,
            &options,
            &mut images,
            &AtomicBool::new(false),
        )
        .expect("render");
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
    // mid-stride, untextured (white: the texture is not drawn yet), small in the frame because
    // the framing holds the file's ground plane and its two walls.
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
