//! The directional light's shadow pass (`--shadows`, docs/architecture.md "Shadows"): off, the
//! frames are the references made before it existed, byte for byte; on, a sveta frame and a demo
//! frame match their own references, every upload path draws it validation-clean (also under
//! synchronization validation), and the shadow on the ground moves with the feet.

mod common;

use std::path::{Path, PathBuf};

use common::gpu::with_validated_context;
use common::reference::{
    Tolerance, assert_identical_to_reference, assert_matches_reference, driver_string,
};
use common::stills::render_stills;
use image::RgbaImage;
use marionette::character::{Character, CharacterSpec};
use marionette::gpu::Validation;
use marionette::gpu::command::EmptySubmission;
use marionette::profiling::crowd::{self, Crowd};
use marionette::profiling::floor::EmptyPass;
use marionette::profiling::measure::{self, CellSettings};
use marionette::profiling::plan::MeshKind;
use marionette::render::animation::FrameLook;
use marionette::render::framing::CameraMode;
use marionette::render::light::LightView;
use marionette::render::overlay::Overlay;
use marionette::render::skinned::{RendererOptions, SkinnedRenderer, UploadOptions};
use marionette::render::upload::{Skinning, UploadPath};
use marionette::rig::{Retarget, RootMotion};

fn sveta(data: &Path) -> Character {
    Character::load(&CharacterSpec::shared_walk(
        data,
        Retarget::Seed,
        RootMotion::Full,
    ))
    .expect("load sveta")
}

fn shadowed() -> FrameLook {
    FrameLook {
        shadows: true,
        ..FrameLook::default()
    }
}

/// The AMC `frames` of `character` at 256x256 with the fixed camera and `look`, through
/// `render`'s frame loop, on a context validated at `validation` (`what` names it).
fn stills(
    validation: Validation,
    what: &str,
    character: &Character,
    frames: &[u64],
    look: &FrameLook,
) -> Vec<RgbaImage> {
    with_validated_context(validation, what, |ctx| {
        render_stills(ctx, character, frames, (256, 256), CameraMode::Fixed, look)
    })
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// `marionette demo` at the references' size, validated, with `extra` flags.
fn demo(out: &Path, extra: &[&str]) {
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
        .arg("demo")
        .arg("--out")
        .arg(out)
        .args(["--size", "256x256", "--quiet", "--validate"])
        .args(extra)
        .output()
        .expect("run marionette demo");
    let log = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{log}");
    assert!(log.contains("validation: 0 message(s)"), "{log}");
}

fn frame(dir: &Path, index: usize) -> RgbaImage {
    image::open(dir.join(format!("frame_{index:05}.png")))
        .expect("frame")
        .to_rgba8()
}

fn driver() -> String {
    with_validated_context(Validation::On, "the driver's name", |ctx| {
        driver_string(ctx.info())
    })
}

#[test]
fn shadows_off_reproduces_the_sveta_references_byte_for_byte() {
    let data = require_shared_data!();
    let character = sveta(&data);
    let frames = [1, 100, 200, 300];
    let images = stills(
        Validation::On,
        "shadows off",
        &character,
        &frames,
        &FrameLook::default(),
    );
    let driver = driver();
    for (frame, image) in frames.iter().zip(&images) {
        assert_identical_to_reference(&format!("sveta_seed_{frame:03}"), image, &driver);
    }
}

#[test]
fn demo_with_shadows_off_reproduces_its_references_byte_for_byte() {
    let out = scratch("shadows_off_demo");
    demo(&out, &["--shadows", "off"]);
    let driver = driver();
    for index in [0usize, 22, 44] {
        assert_identical_to_reference(&format!("demo_{index:03}"), &frame(&out, index), &driver);
    }
}

#[test]
fn sveta_frame_with_shadows_matches_its_reference() {
    let data = require_shared_data!();
    let character = sveta(&data);
    let images = stills(
        Validation::On,
        "sveta with shadows",
        &character,
        &[100],
        &shadowed(),
    );
    assert_matches_reference(
        "sveta_shadows_100",
        &images[0],
        &driver(),
        Tolerance::default(),
    );
}

#[test]
fn demo_frame_with_shadows_matches_its_reference() {
    // Shadows are on by default in `demo`.
    let out = scratch("shadows_demo");
    demo(&out, &[]);
    assert_matches_reference(
        "demo_shadows_022",
        &frame(&out, 22),
        &driver(),
        Tolerance::default(),
    );
}

/// The pixels of `frame` that the character covers: those that differ from the same frame
/// rendered without its triangles (the camera, ground and light depend on the clip, not on the
/// triangles; see tests/common/framing.rs).
fn covered(with: &RgbaImage, without: &RgbaImage) -> Vec<bool> {
    with.pixels()
        .zip(without.pixels())
        .map(|(a, b)| a != b)
        .collect()
}

/// Pixels darker with shadows than without by more than the reference tolerance in every
/// colour channel: where the light is hidden.
fn darkened(on: &RgbaImage, off: &RgbaImage) -> Vec<bool> {
    on.pixels()
        .zip(off.pixels())
        .map(|(a, b)| (0..3).all(|c| u16::from(a[c]) + 2 < u16::from(b[c])))
        .collect()
}

#[test]
fn the_shadow_on_the_ground_moves_with_the_feet() {
    let data = require_shared_data!();
    let mut character = sveta(&data);
    // Two frames of the walk a step apart.
    let frames = [100, 160];
    let render = |character: &Character, look: &FrameLook| {
        stills(Validation::On, "moving shadow", character, &frames, look)
    };
    let on = render(&character, &shadowed());
    let off = render(&character, &FrameLook::default());
    let triangles = std::mem::replace(&mut character.obj.indices, vec![0, 0, 0]);
    let empty = render(&character, &FrameLook::default());
    character.obj.indices = triangles;

    let mut ground_shadow = Vec::new();
    let mut body = Vec::new();
    for i in 0..frames.len() {
        let body_pixels = covered(&off[i], &empty[i]);
        let dark = darkened(&on[i], &off[i]);
        // The character shades itself: some of its own pixels lose the light.
        let self_shadow = body_pixels
            .iter()
            .zip(&dark)
            .filter(|(b, d)| **b && **d)
            .count();
        assert!(
            self_shadow > 50,
            "frame {}: {self_shadow} self-shadowed pixels",
            frames[i]
        );
        ground_shadow.push(dark);
        body.push(body_pixels);
    }
    // The ground that neither frame's character hides.
    let ground: Vec<bool> = body[0]
        .iter()
        .zip(&body[1])
        .map(|(a, b)| !a && !b)
        .collect();
    let on_ground = |shadow: &[bool]| -> Vec<bool> {
        shadow.iter().zip(&ground).map(|(s, g)| *s && *g).collect()
    };
    let (a, b) = (on_ground(&ground_shadow[0]), on_ground(&ground_shadow[1]));
    let count = |m: &[bool]| m.iter().filter(|x| **x).count();
    let (in_a, in_b) = (count(&a), count(&b));
    assert!(
        in_a > 150 && in_b > 150,
        "a shadow on the ground in each frame: {in_a}, {in_b}"
    );
    let either = a.iter().zip(&b).filter(|(x, y)| **x || **y).count();
    let one_only = a.iter().zip(&b).filter(|(x, y)| **x != **y).count();
    assert!(
        one_only * 4 >= either,
        "the shadow moved: {one_only} of {either} ground pixels are shadowed in one frame only"
    );
}

#[test]
fn every_upload_path_draws_shadows_clean_under_synchronization_validation() {
    let data = require_shared_data!();
    let character = sveta(&data);
    // Three frames, so each frame-in-flight slot's shadow map is drawn, sampled, and drawn
    // again after the other slot's frame.
    let frames = [100, 104, 108];
    for upload in UploadPath::ALL {
        let look = FrameLook {
            upload,
            ..shadowed()
        };
        let images = stills(
            Validation::Synchronization,
            &format!("shadows with {upload}"),
            &character,
            &frames,
            &look,
        );
        assert_eq!(images.len(), frames.len());
    }
    // The compared panel casts its own shadow, from its own skinning.
    let look = FrameLook {
        compare: Some((Skinning::Dqs, ["LBS".into(), "DQS".into()])),
        ..shadowed()
    };
    stills(
        Validation::Synchronization,
        "shadows with --compare",
        &character,
        &frames,
        &look,
    );
}

#[test]
fn overlays_and_weight_views_draw_over_shadows_clean_under_synchronization_validation() {
    let data = require_shared_data!();
    let mut character = sveta(&data);
    let overlaid = FrameLook {
        overlay: Overlay::Skeleton,
        ..shadowed()
    };
    stills(
        Validation::Synchronization,
        "shadows with the skeleton overlay",
        &character,
        &[100, 104, 108],
        &overlaid,
    );
    // A weight view: the per-vertex colours are shadowed like the clay.
    character.colors = vec![[200, 40, 40, 255]; character.obj.vertices.len()];
    stills(
        Validation::Synchronization,
        "shadows with vertex colours",
        &character,
        &[100],
        &shadowed(),
    );
}

#[test]
fn the_benchmark_times_frames_with_the_shadow_pass_for_many_instances() {
    // `bench`'s own cell measurement on a renderer with shadows: timestamps, several instances
    // in the shadow pass and the main pass, no readback, every upload path.
    with_validated_context(
        Validation::Synchronization,
        "timed shadowed frames",
        |ctx| {
            let empty = EmptySubmission::new(ctx).expect("empty submission");
            let pass = EmptyPass::new(ctx, 64, 64).expect("empty pass");
            let mut crowd = Crowd::synthetic(31, 1.0, 4);
            let mut frame = 0;
            for upload in UploadPath::ALL {
                let mut renderer = SkinnedRenderer::with_upload(
                    ctx,
                    &crowd::tiny_mesh(31),
                    RendererOptions {
                        width: 64,
                        height: 64,
                        readback: false,
                        shadows: true,
                    },
                    UploadOptions {
                        upload,
                        instances: 4,
                        timestamps: true,
                        ..UploadOptions::default()
                    },
                )
                .expect("renderer with shadows");
                let settings = CellSettings {
                    mesh: MeshKind::Tiny,
                    instances: 4,
                    warmup: 1,
                    frames: 3,
                    view_proj: glam::Mat4::IDENTITY,
                    light: LightView::default(),
                };
                let cell = measure::measure_cell(
                    &mut renderer,
                    &mut crowd,
                    &settings,
                    &empty,
                    &pass,
                    &mut frame,
                )
                .unwrap_or_else(|e| panic!("{upload}: {e}"));
                assert_eq!(cell.frames, 3, "{upload}");
                // The capture path (`skin --gpu`) draws no shadow pass, on the same renderer.
                // compute-skin has none: it skins in a compute shader, and says so.
                let palette = vec![glam::Mat4::IDENTITY; renderer.bone_count()];
                if upload == UploadPath::ComputeSkin {
                    let refusal = renderer
                        .capture_positions(&palette)
                        .expect_err("compute-skin has no vertex-shader capture");
                    assert!(refusal.to_string().contains("compute"), "{refusal}");
                    continue;
                }
                let positions = renderer
                    .capture_positions(&palette)
                    .unwrap_or_else(|e| panic!("{upload}: capture: {e}"));
                // The identity palette leaves every vertex at rest.
                let rest = crowd::tiny_mesh(31).vertices;
                assert_eq!(positions.len(), rest.len(), "{upload}");
                for (p, v) in positions.iter().zip(&rest) {
                    let rest = glam::Vec3::from_array(v.position);
                    assert!(
                        (p.truncate() - rest).length() < 1e-5,
                        "{upload}: {p} vs {rest}"
                    );
                }
            }
        },
    );
}
