//! `marionette demo`: validation-clean and deterministic, its frames match references, and
//! `render` on its exported files reproduces them byte for byte.

mod common;

use std::path::{Path, PathBuf};

use common::reference::{Tolerance, assert_matches_reference};

fn marionette() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn run_ok(cmd: &mut std::process::Command) -> String {
    let output = cmd.output().expect("run marionette");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{stderr}");
    stderr
}

fn frames_in(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut frames: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .expect("read dir")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).expect("read frame"))
        })
        .collect();
    frames.sort();
    frames
}

fn demo(out: &Path, extra: &[&str]) -> String {
    run_ok(
        marionette()
            .arg("demo")
            .arg("--out")
            .arg(out)
            .args(["--size", "256x256", "--quiet", "--validate"])
            .args(extra),
    )
}

#[test]
fn demo_runs_validation_clean_and_gives_identical_frames_twice() {
    let (a, b) = (scratch("demo_a"), scratch("demo_b"));
    let log = demo(&a, &["--frames", "12"]);
    assert!(log.contains("validation: 0 message(s)"), "{log}");
    demo(&b, &["--frames", "12"]);
    let (fa, fb) = (frames_in(&a), frames_in(&b));
    assert_eq!(fa.len(), 12);
    assert!(fa == fb, "two runs of the demo give byte-identical frames");
    assert!(
        a.join("demo.gif").exists(),
        "the GIF is written beside the frames"
    );
}

#[test]
fn demo_frames_match_their_references() {
    let out = scratch("demo_reference");
    // The references predate the shadow pass (tests/render_shadows.rs has the shadowed ones).
    demo(&out, &["--shadows", "off"]);
    let driver = common::gpu::with_validated_context(
        marionette::gpu::Validation::On,
        "the driver's name",
        |ctx| common::reference::driver_string(ctx.info()),
    );
    for index in [0usize, 22, 44] {
        let path = out.join(format!("frame_{index:05}.png"));
        let image = image::open(&path).expect("frame").to_rgba8();
        assert_matches_reference(
            &format!("demo_{index:03}"),
            &image,
            &driver,
            Tolerance::default(),
        );
    }
}

#[test]
fn render_on_the_exported_files_reproduces_the_demo_byte_for_byte() {
    let (out, export, rendered) = (
        scratch("demo_export_out"),
        scratch("demo_export"),
        scratch("demo_export_render"),
    );
    demo(&out, &["--export", export.to_str().expect("utf-8 path")]);
    for name in [
        "demo.obj",
        "demo.asf",
        "demo.amc",
        "skeleton_in.txt",
        "skeleton.out",
        "attachment.out",
        "joint_names.txt",
    ] {
        assert!(export.join(name).is_file(), "{name} exported");
    }
    run_ok(
        marionette()
            .arg("render")
            .arg("--mesh")
            .arg(export.join("demo.obj"))
            .arg("--weights")
            .arg(export.join("attachment.out"))
            .arg("--rig")
            .arg(export.join("skeleton.out"))
            .arg("--joint-map")
            .arg(export.join("joint_names.txt"))
            .arg("--asf")
            .arg(export.join("demo.asf"))
            .arg("--amc")
            .arg(export.join("demo.amc"))
            // The demo leaves out the clip's last frame (the first, one loop on): 1..262 at
            // 120 -> 30 fps. No --camera: render's default choice is the demo's.
            .args([
                "--frames",
                "1..262",
                "--size",
                "256x256",
                "--quiet",
                "--validate",
                "--out",
            ])
            .arg(&rendered),
    );
    let (demo_frames, render_frames) = (frames_in(&out), frames_in(&rendered));
    assert!(
        demo_frames.len() >= 60,
        "2 to 4 s at 30 fps ({} frames)",
        demo_frames.len()
    );
    assert!(
        demo_frames.len() <= 120,
        "2 to 4 s at 30 fps ({} frames)",
        demo_frames.len()
    );
    assert!(
        demo_frames == render_frames,
        "render reproduces every demo frame byte for byte"
    );
}

#[test]
fn demo_takes_the_weight_views() {
    let (shaded, view) = (scratch("demo_shaded_view"), scratch("demo_weights_view"));
    demo(&shaded, &["--frames", "2"]);
    let log = demo(
        &view,
        &["--frames", "2", "--view", "weights", "--bone", "lfemur"],
    );
    assert!(log.contains("validation: 0 message(s)"), "{log}");
    let (a, b) = (frames_in(&shaded), frames_in(&view));
    assert_eq!(a.len(), b.len());
    assert!(a[0].1 != b[0].1, "the weights view colours the mesh");
}

/// The first frame of `dir` as an image.
fn first_frame(dir: &Path) -> image::RgbaImage {
    image::open(dir.join("frame_00000.png"))
        .expect("frame written")
        .to_rgba8()
}

fn assert_near(actual: [u8; 4], srgb: [u8; 3], within: u8, what: &str) {
    for c in 0..3 {
        assert!(
            actual[c].abs_diff(srgb[c]) <= within,
            "{what}: {actual:?}, expected within {within} of {srgb:?}"
        );
    }
}

#[test]
fn the_weights_legend_runs_through_viridis_from_0_at_the_bottom_to_1_at_the_top() {
    let dir = scratch("demo_legend");
    demo(
        &dir,
        &["--frames", "1", "--view", "weights", "--bone", "lfemur"],
    );
    let frame = first_frame(&dir);
    // The layout of docs/views.md at 256 rows (8-pixel glyphs): the bar's right edge 12 pixels
    // from the image's (8 margin + 4 padding), 8 wide, so x 236..244; its top under the title
    // row at 8 + 4 + 8 + 2 * 4 = 28, and 0.3 * 256 = 77 rows high, down to 105.
    // Viridis's ends (matplotlib): (253, 231, 37) at 1, (68, 1, 84) at 0; the end rows sit half
    // a row inside them, and the colour passes through 8-bit linear on its way to the sRGB
    // target, so allow 6 levels.
    assert_near(frame.get_pixel(240, 28).0, [253, 231, 37], 6, "top row");
    assert_near(frame.get_pixel(240, 104).0, [68, 1, 84], 6, "bottom row");
    // Viridis's middle, (33, 144, 141), halfway down.
    assert_near(frame.get_pixel(240, 66).0, [33, 144, 141], 6, "middle row");
    // The title is drawn: pixels of the text colour in its row.
    let text = (0..256)
        .flat_map(|x| (12..20).map(move |y| (x, y)))
        .filter(|&(x, y)| {
            frame.get_pixel(x, y).0[..3]
                .iter()
                .all(|&c| c.abs_diff(235) <= 1)
        })
        .count();
    assert!(text > 50, "{text} title pixels");
}

#[test]
fn demo_compare_renders_two_panels_and_prints_the_reproducing_flags() {
    let (out, export) = (scratch("demo_compare"), scratch("demo_compare_export"));
    let output = marionette()
        .arg("demo")
        .arg("--out")
        .arg(&out)
        .arg("--export")
        .arg(&export)
        .args([
            "--size",
            "128x96",
            "--frames",
            "1",
            "--validate",
            "--compare",
            "dqs,lbs",
            "--overlay",
            "skeleton-depth",
        ])
        .output()
        .expect("run demo");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    assert_eq!(
        first_frame(&out).dimensions(),
        (256, 96),
        "two 128x96 panels"
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains("--overlay skeleton-depth --compare dqs,lbs"),
        "the printed render command carries the look: {stdout}"
    );
}
