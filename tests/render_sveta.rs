//! GPU skinning of the shared Pinocchio-rigged mesh (sveta + cmu02_nothumbs + 02_01): the
//! vertex shader against the CPU reference, reference frames, validation over a 60-frame run,
//! the GIF, interruption, and bad inputs caught before any GPU work.

mod common;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use common::gpu::with_validated_context;
use common::reference::{Tolerance, assert_matches_reference, driver_string};
use common::stills::render_stills;
use glam::{DMat4, Mat4};
use marionette::character::{Character, CharacterSpec};
use marionette::gpu::Validation;
use marionette::render::animation::{
    AnimationOptions, FrameLook, FrameSelection, render_animation,
};
use marionette::render::framing::CameraMode;
use marionette::render::output::{FrameWriter, OutputPlan};
use marionette::render::overlay::{ADAPTED_COLOR, DROPPED_COLOR, Overlay};
use marionette::render::skinned::{RendererOptions, SkinnedMesh, SkinnedRenderer};
use marionette::render::upload::Skinning;
use marionette::rig::{Retarget, RootMotion};

fn spec(data: &Path, retarget: Retarget) -> CharacterSpec {
    CharacterSpec::shared_walk(data, retarget, RootMotion::Full)
}

fn bounding_diagonal(character: &Character) -> f64 {
    let (mut min, mut max) = (glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY);
    for p in &character.obj.positions {
        min = min.min(*p);
        max = max.max(*p);
    }
    (max - min).length()
}

#[test]
fn gpu_positions_match_the_cpu_reference_in_both_retarget_modes() {
    let data = require_shared_data!();
    with_validated_context(Validation::On, "capture", |ctx| {
        for retarget in [Retarget::Seed, Retarget::Absolute] {
            let character = Character::load(&spec(&data, retarget)).expect("load sveta");
            let diagonal = bounding_diagonal(&character);
            let mut renderer = SkinnedRenderer::new(
                ctx,
                &SkinnedMesh::of(&character),
                RendererOptions {
                    width: 256,
                    height: 256,
                    readback: false,
                    shadows: false,
                },
            )
            .expect("renderer");
            let mut animator = character.animator();
            for frame in [1u64, 86, 171, 256, 343] {
                animator.pose_amc_frame(frame).expect("frame exists");
                let mut p32 = vec![Mat4::IDENTITY; character.rig.len()];
                let mut p64 = vec![DMat4::IDENTITY; character.rig.len()];
                animator.current_palette_f32(&mut p32);
                animator.current_palette_f64(&mut p64);
                let gpu = character
                    .scatter_to_positions(&renderer.capture_positions(&p32).expect("capture"));
                let cpu = character.skin_cpu(&p64);
                let worst = gpu
                    .iter()
                    .zip(&cpu)
                    .map(|(g, c)| g.distance(*c))
                    .fold(0.0, f64::max);
                assert!(
                    worst <= 1e-5 * diagonal,
                    "{retarget:?} frame {frame}: GPU and CPU differ by {worst} (> 1e-5 of the diagonal {diagonal})"
                );
            }
        }
    });
}

/// Renders the given AMC frames with the camera of the whole clip.
fn render_amc_frames(
    character: &Character,
    frames: &[u64],
    camera: CameraMode,
    validation: Validation,
) -> (Vec<image::RgbaImage>, String) {
    render_amc_frames_with(character, frames, camera, validation, &FrameLook::default())
}

/// `render_amc_frames` with the frames' `look` (overlay, legend, compared panel), 256x256 a
/// panel, through `render`'s own frame loop with the frames kept in memory.
fn render_amc_frames_with(
    character: &Character,
    frames: &[u64],
    camera: CameraMode,
    validation: Validation,
    look: &FrameLook,
) -> (Vec<image::RgbaImage>, String) {
    let (images, driver) = with_validated_context(validation, "reference frames", |ctx| {
        let images = render_stills(ctx, character, frames, (256, 256), camera, look);
        (images, driver_string(ctx.info()))
    });
    (images, driver)
}

/// Frames 1, 100, 200 and 300 of the walk against `sveta_{mode}_{frame}.png`.
fn walk_frames_match_references(test: &str, retarget: Retarget, mode: &str) {
    let data = require_shared_data!(test);
    let character = Character::load(&spec(&data, retarget)).expect("load");
    let frames = [1, 100, 200, 300];
    let (images, driver) =
        render_amc_frames(&character, &frames, CameraMode::Fixed, Validation::On);
    for (frame, image) in frames.iter().zip(&images) {
        assert_matches_reference(
            &format!("sveta_{mode}_{frame:03}"),
            image,
            &driver,
            Tolerance::default(),
        );
    }
}

#[test]
fn seed_walk_frames_match_their_references() {
    walk_frames_match_references(
        "seed_walk_frames_match_their_references",
        Retarget::Seed,
        "seed",
    );
}

#[test]
fn absolute_walk_frames_match_their_references() {
    walk_frames_match_references(
        "absolute_walk_frames_match_their_references",
        Retarget::Absolute,
        "absolute",
    );
}

#[test]
fn follow_camera_frame_matches_its_reference() {
    let data = require_shared_data!();
    let character = Character::load(&spec(&data, Retarget::Absolute)).expect("load");
    let (images, driver) =
        render_amc_frames(&character, &[300], CameraMode::Follow, Validation::On);
    assert_matches_reference(
        "sveta_follow_300",
        &images[0],
        &driver,
        Tolerance::default(),
    );
}

#[test]
fn sixty_frames_of_the_walk_are_clean_under_synchronization_validation() {
    let data = require_shared_data!();
    let mut s = spec(&data, Retarget::Seed);
    // 60 output frames at 30 fps from 120 fps: 237 source frames (1 + 59 * 4).
    s.frames = "1..238".parse().expect("range");
    let character = Character::load(&s).expect("load");
    assert_eq!(character.frame_count(), 60);
    let out = scratch("sync60");
    let mut writer = FrameWriter::spawn(OutputPlan {
        png_dir: Some(out.clone()),
        gif: None,
    })
    .expect("writer");
    let summary = with_validated_context(
        Validation::Synchronization,
        "60 frames under synchronization validation",
        |ctx| {
            render_animation(
                ctx,
                &character,
                &AnimationOptions {
                    width: 256,
                    height: 256,
                    camera: CameraMode::Fixed,
                    frames: FrameSelection::Output,
                    progress: false,
                    look: FrameLook::default(),
                },
                &mut writer,
                &AtomicBool::new(false),
            )
            .expect("render 60 frames")
        },
    );
    let written = writer.finish().expect("write 60 frames");
    assert_eq!(summary.frames, 60);
    assert_eq!(written.pngs, 60);
    assert!(out.join("frame_00059.png").exists());
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// `render` on the shared walk's files, with the CLI's defaults.
fn render_command(data: &Path) -> std::process::Command {
    common::render_command(&spec(data, Retarget::Seed))
}

#[test]
fn gif_decodes_to_the_right_number_of_frames_at_the_right_delay() {
    use image::AnimationDecoder;
    let data = require_shared_data!();
    let dir = scratch("gif");
    let gif = dir.join("walk.gif");
    // AMC frames 1..41 at 120 -> 30 fps: source frames 1, 5, ..., 37: 10 output frames.
    let output = render_command(&data)
        .args([
            "--frames",
            "1..41",
            "--size",
            "256x256",
            "--quiet",
            "--validate",
            "--out",
        ])
        .arg(&dir)
        .arg("--gif")
        .arg(&gif)
        .output()
        .expect("run render");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let file = std::io::BufReader::new(std::fs::File::open(&gif).expect("gif exists"));
    let frames = image::codecs::gif::GifDecoder::new(file)
        .expect("decode")
        .into_frames()
        .collect_frames()
        .expect("frames");
    assert_eq!(frames.len(), 10);
    for frame in &frames {
        // 30 fps is 3.33 cs; GIF stores whole centiseconds: 3 cs = 30 ms.
        let (num, den) = frame.delay().numer_denom_ms();
        assert_eq!(num as f64 / den as f64, 30.0);
    }
    let pngs = std::fs::read_dir(&dir)
        .expect("dir")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "png"))
        })
        .count();
    assert_eq!(pngs, 10);
}

/// Runs `render` with no Vulkan driver: an input error must win, proving no GPU work started.
/// The argument parser refuses `cmd` (exit status 2) with `expected` in its message.
fn rejected_by_the_command_line(mut cmd: std::process::Command, expected: &str) {
    let output = cmd.output().expect("run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(expected),
        "expected {expected:?} in: {stderr}"
    );
}

fn fails_before_gpu(mut cmd: std::process::Command, expected: &str) {
    let output = cmd
        .env("VK_DRIVER_FILES", "/nonexistent")
        .env("VK_ICD_FILENAMES", "/nonexistent")
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(expected),
        "expected {expected:?} in: {stderr}"
    );
    assert!(
        !stderr.contains("mesa-vulkan-drivers"),
        "the input error comes first: {stderr}"
    );
}

#[test]
fn weights_with_the_wrong_row_count_fail_before_gpu_work() {
    let data = require_shared_data!();
    let dir = scratch("bad_weights");
    let text = std::fs::read_to_string(data.join("pinocchio/cmu02_nothumbs/attachment.out"))
        .expect("read");
    let short: String = text.lines().take(7000).map(|l| format!("{l}\n")).collect();
    let bad = dir.join("attachment.out");
    std::fs::write(&bad, short).expect("write");
    let cmd = common::render_command(&CharacterSpec {
        weights: bad,
        ..spec(&data, Retarget::Seed)
    });
    fails_before_gpu(cmd, "7000");
}

#[test]
fn a_joint_map_that_disagrees_with_the_rig_fails_before_gpu_work() {
    let data = require_shared_data!();
    let dir = scratch("bad_map");
    let text = std::fs::read_to_string(data.join("pinocchio/cmu02_nothumbs/joint_names.txt"))
        .expect("read");
    // Drop the last joint: 28 joints in the map against 29 in skeleton.out.
    let lines: Vec<&str> = text.lines().collect();
    let bad = dir.join("joint_names.txt");
    std::fs::write(&bad, lines[..lines.len() - 1].join("\n") + "\n").expect("write");
    let mut cmd = render_command(&data);
    cmd.arg("--joint-map").arg(&bad);
    fails_before_gpu(cmd, "joint");
}

#[test]
fn an_amc_that_does_not_match_the_asf_fails_before_gpu_work() {
    let data = require_shared_data!();
    let dir = scratch("bad_amc");
    let text = std::fs::read_to_string(data.join("mocap/02_01.amc")).expect("read");
    let bad_text = text.replacen("lfemur", "lfemurr", 1);
    let bad = dir.join("bad.amc");
    std::fs::write(&bad, bad_text).expect("write");
    let cmd = common::render_command(&CharacterSpec {
        amc: bad,
        ..spec(&data, Retarget::Seed)
    });
    fails_before_gpu(cmd, "lfemurr");
}

#[test]
fn weight_views_match_their_references() {
    use marionette::render::views::{View, view_colors, view_legend};
    let data = require_shared_data!();
    let mut character = Character::load(&spec(&data, Retarget::Absolute)).expect("load");
    for (name, view) in [
        ("sveta_view_dominant_100", View::Dominant),
        (
            "sveta_view_weights_lfemur_100",
            View::Weights("lfemur".into()),
        ),
        ("sveta_view_truncation_100", View::Truncation),
    ] {
        character.colors = view_colors(&character, &view).expect("colours");
        let look = FrameLook {
            legend: view_legend(&view),
            ..FrameLook::default()
        };
        let (images, driver) =
            render_amc_frames_with(&character, &[100], CameraMode::Fixed, Validation::On, &look);
        assert_matches_reference(name, &images[0], &driver, Tolerance::default());
    }
    assert!(
        view_colors(&character, &View::Weights("lthumb".into())).is_err(),
        "a dropped bone has no column"
    );
}

fn with_overlay(overlay: Overlay) -> FrameLook {
    FrameLook {
        overlay,
        ..FrameLook::default()
    }
}

/// The look of `--compare lbs,dqs`.
fn lbs_dqs() -> FrameLook {
    FrameLook {
        compare: Some((Skinning::Dqs, ["LBS".into(), "DQS".into()])),
        ..FrameLook::default()
    }
}

#[test]
fn compare_lbs_dqs_frame_matches_its_reference() {
    let data = require_shared_data!();
    let character = Character::load(&spec(&data, Retarget::Absolute)).expect("load");
    let (images, driver) = render_amc_frames_with(
        &character,
        &[100],
        CameraMode::Fixed,
        Validation::On,
        &lbs_dqs(),
    );
    assert_eq!(images[0].dimensions(), (512, 256), "two 256x256 panels");
    assert_matches_reference(
        "sveta_compare_lbs_dqs_100",
        &images[0],
        &driver,
        Tolerance::default(),
    );
}

/// Pixels of `panel` (0 left, 1 right) of the 512x256 `compared` image that differ from
/// `single`, outside the HUD (the panel's label, within 40x24 pixels of its top left corner,
/// and the 2-pixel seam between the panels): how many differ at all, and how many by more than
/// 2/255 in some channel.
fn panel_differences(
    compared: &image::RgbaImage,
    panel: u32,
    single: &image::RgbaImage,
) -> (usize, usize) {
    let (mut differing, mut beyond) = (0, 0);
    for y in 0..256 {
        for x in 0..256 {
            let in_label = x < 40 && y < 24;
            let in_seam = (panel == 0 && x == 255) || (panel == 1 && x == 0);
            let a = compared.get_pixel(x + 256 * panel, y).0;
            let b = single.get_pixel(x, y).0;
            if in_label || in_seam || a == b {
                continue;
            }
            differing += 1;
            if a.iter().zip(&b).any(|(p, q)| p.abs_diff(*q) > 2) {
                beyond += 1;
            }
        }
    }
    (differing, beyond)
}

#[test]
fn each_compared_panel_is_the_frame_its_skinning_renders_alone() {
    let data = require_shared_data!();
    let character = Character::load(&spec(&data, Retarget::Absolute)).expect("load");
    let render = |look: &FrameLook| {
        render_amc_frames_with(&character, &[100], CameraMode::Fixed, Validation::On, look)
            .0
            .remove(0)
    };
    let compared = render(&lbs_dqs());
    let lbs = render(&FrameLook::default());
    let dqs = render(&FrameLook {
        skinning: Skinning::Dqs,
        ..FrameLook::default()
    });
    // Same frame, same camera. The left panel's viewport is the single frame's: pixel for pixel
    // the same.
    assert_eq!(panel_differences(&compared, 0, &lbs), (0, 0), "LBS panel");
    // The right panel's viewport starts 256 pixels in, and the viewport transform then rounds
    // window coordinates at a larger magnitude: a few edge pixels change coverage. Within the
    // reference tolerance (0.5% of pixels beyond 2/255); measured: 80 pixels differ (0.12%).
    let (differing, beyond) = panel_differences(&compared, 1, &dqs);
    assert!(
        beyond <= 256 * 256 / 200,
        "DQS panel: {beyond} pixels beyond 2/255 ({differing} differ at all)"
    );
    // And the two skinnings do differ on this frame (the elbows and knees bend).
    let (changed, _) = panel_differences(&compared, 1, &lbs);
    assert!(
        changed > 4 * differing.max(50),
        "DQS differs from LBS in only {changed} pixels"
    );
}

/// Runs `render` on the shared data for one output frame (AMC frames 1..5 at 120 -> 30 fps)
/// under validation, with `args`, into the scratch folder `name`; the run must succeed and the
/// frame is returned.
fn render_one_frame(data: &Path, name: &str, args: &[&str]) -> image::RgbaImage {
    let dir = scratch(name);
    let output = render_command(data)
        .args(["--frames", "1..5", "--quiet", "--validate"])
        .args(args)
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("run render");
    assert!(
        output.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    image::open(dir.join("frame_00000.png"))
        .expect("frame written")
        .to_rgba8()
}

#[test]
fn render_compare_writes_double_width_frames_and_stays_validation_clean() {
    let data = require_shared_data!();
    let frame = render_one_frame(
        &data,
        "compare_cli",
        &[
            "--size",
            "160x120",
            "--compare",
            "lbs,dqs",
            "--view",
            "weights",
            "--bone",
            "lfemur",
            "--overlay",
            "skeleton",
        ],
    );
    assert_eq!(frame.dimensions(), (320, 120));
}

#[test]
fn compare_rejects_a_pair_that_is_not_two_different_skinnings() {
    let data = require_shared_data!();
    for (value, expected) in [
        ("lbs,lbs", "two different skinnings"),
        ("lbs", "separated by a comma"),
        ("lbs,dq", "expected lbs or dqs"),
    ] {
        let mut cmd = render_command(&data);
        cmd.args(["--compare", value, "--out"])
            .arg(scratch("compare_bad"));
        rejected_by_the_command_line(cmd, expected);
    }
    let mut with_skinning = render_command(&data);
    with_skinning
        .args(["--compare", "lbs,dqs", "--skinning", "dqs", "--out"])
        .arg(scratch("compare_bad"));
    rejected_by_the_command_line(with_skinning, "--skinning");
    let mut with_upload = render_command(&data);
    with_upload
        .args(["--compare", "lbs,dqs", "--upload", "ssbo-dynamic", "--out"])
        .arg(scratch("compare_bad"));
    fails_before_gpu(with_upload, "--upload ssbo-dynamic");
}

/// Pixels of `image` whose colour is exactly `srgb` (the overlay's colours are flat and unlit).
fn pixels_of(image: &image::RgbaImage, srgb: [u8; 3]) -> usize {
    image.pixels().filter(|p| p.0[..3] == srgb).count()
}

#[test]
fn skeleton_overlay_frame_matches_its_reference() {
    let data = require_shared_data!();
    let character = Character::load(&spec(&data, Retarget::Absolute)).expect("load");
    let (images, driver) = render_amc_frames_with(
        &character,
        &[100],
        CameraMode::Fixed,
        Validation::On,
        &with_overlay(Overlay::Skeleton),
    );
    assert_matches_reference(
        "sveta_overlay_skeleton_100",
        &images[0],
        &driver,
        Tolerance::default(),
    );
}

#[test]
fn skeleton_overlay_draws_adapted_and_dropped_bones_in_their_colours() {
    let data = require_shared_data!();
    let character = Character::load(&spec(&data, Retarget::Absolute)).expect("load");
    let render = |overlay| {
        render_amc_frames_with(
            &character,
            &[100],
            CameraMode::Fixed,
            Validation::On,
            &with_overlay(overlay),
        )
        .0
        .remove(0)
    };
    let plain = render(Overlay::None);
    let through = render(Overlay::Skeleton);
    let depth = render(Overlay::SkeletonDepth);
    // Pure cyan and magenta appear nowhere in the clay mesh or the grey grid.
    assert_eq!(pixels_of(&plain, ADAPTED_COLOR), 0);
    assert_eq!(pixels_of(&plain, DROPPED_COLOR), 0);
    // The 28 fitted bones (skeleton.out has 29 joints) as lines, each joint a 7 px disc: even
    // where points overlap, far more than 100 pixels.
    let adapted = pixels_of(&through, ADAPTED_COLOR);
    assert!(adapted > 100, "{adapted} adapted-bone pixels");
    // lthumb and rthumb have no fitted joint on cmu02_nothumbs: each draws at least its point.
    let dropped = pixels_of(&through, DROPPED_COLOR);
    assert!(dropped >= 2, "{dropped} dropped-bone pixels");
    // With the depth test on, the mesh hides the bones inside it.
    let hidden = pixels_of(&depth, ADAPTED_COLOR);
    assert!(
        hidden < adapted,
        "depth-tested overlay shows {hidden} pixels, not fewer than {adapted}"
    );
}

#[test]
fn render_accepts_both_skeleton_overlays_and_stays_validation_clean() {
    let data = require_shared_data!();
    for overlay in ["skeleton", "skeleton-depth"] {
        let frame = render_one_frame(
            &data,
            &format!("overlay_{overlay}"),
            &["--size", "128x128", "--overlay", overlay],
        );
        assert!(pixels_of(&frame, ADAPTED_COLOR) > 0, "--overlay {overlay}");
    }
}

/// sveta on Pinocchio's rig driven by the community BVH of take 02_03 (docs/formats.md, "BVH"),
/// the default retarget (auto, which takes absolute here), against `sveta_bvh_02_03_{frame}.png`.
/// BVH frame 1 is a rest pose; 2, 81 and 161 are AMC frames 1, 80 and 160 of the same take.
#[test]
fn bvh_run_frames_match_their_references() {
    use marionette::formats::Bvh;
    use marionette::rig::bvh::acclaim_from_bvh;
    let data = require_shared_data!();
    let bvh_path = data.join("mocap/02_03.bvh");
    let bvh = Bvh::load(&bvh_path).expect("read the BVH");
    let (asf, amc) = acclaim_from_bvh(&bvh, None);
    let spec = CharacterSpec {
        asf: bvh_path.clone(),
        amc: bvh_path,
        ..spec(&data, Retarget::Auto)
    };
    let character = Character::load_with_capture(&spec, asf, amc).expect("load");
    assert_eq!(character.rig.retarget(), Some(Retarget::Absolute));
    let frames = [2, 81, 161];
    let (images, driver) =
        render_amc_frames(&character, &frames, CameraMode::Fixed, Validation::On);
    for (frame, image) in frames.iter().zip(&images) {
        assert_matches_reference(
            &format!("sveta_bvh_02_03_{frame:03}"),
            image,
            &driver,
            Tolerance::default(),
        );
    }
}
