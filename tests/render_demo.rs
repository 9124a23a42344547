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
    demo(&out, &[]);
    let driver = {
        let (ctx, _) = common::gpu::validated_context(marionette::gpu::Validation::On);
        common::reference::driver_string(ctx.info())
    };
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
            // 120 -> 30 fps.
            .args([
                "--frames",
                "1..262",
                "--camera",
                "follow",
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
