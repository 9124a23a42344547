//! `marionette pose --gltf` (issue 23, docs/gltf.md "Import"): the joint positions of a
//! synthetic two-joint chain, built with `gltf-json`, through the CLI, against positions worked
//! out by hand; the frame selection; the errors; and invariants on the shared CesiumMan.

mod common;
#[path = "common/gltf_build.rs"]
mod gltf_build;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use gltf_build::{Builder, Interpolation, Property, at};
use gltf_json as json;

const EPS: f64 = 1e-6;
const SQRT_HALF: f32 = std::f32::consts::FRAC_1_SQRT_2;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf_pose");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A scene root `root` at (10, 0, 0) scaled by 2; its child `hip, left` at (0, 1, 0) whose
/// rotation goes LINEAR from the identity (t = 0) to 90° about z (t = 1); its child `knee` at
/// (1, 0, 0). A triangle skinned to both. So the hip is at (10, 2, 0) throughout and the knee
/// at (10, 2, 0) + 2 (cos θ, sin θ, 0), θ = 90° t.
fn chain() -> PathBuf {
    let mut b = Builder::new();
    let influences = b.rigid_influences(&[0, 1, 1]);
    let mesh = b.mesh(
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        &[influences],
    );
    let root = b.node(json::Node {
        name: Some("root".into()),
        translation: Some([10.0, 0.0, 0.0]),
        scale: Some([2.0, 2.0, 2.0]),
        ..Default::default()
    });
    let hip = b.node(json::Node {
        name: Some("hip, left".into()),
        ..at([0.0, 1.0, 0.0])
    });
    let knee = b.node(json::Node {
        name: Some("knee".into()),
        ..at([1.0, 0.0, 0.0])
    });
    b.set_children(root, &[hip]);
    b.set_children(hip, &[knee]);
    let skin = b.skin(&[hip, knee], None, None);
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    b.clip(
        "bend",
        &[(
            hip,
            Property::Rotation,
            Interpolation::Linear,
            &[0.0, 1.0],
            &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, SQRT_HALF, SQRT_HALF],
        )],
    );
    // One file per call: the tests run in parallel, and one rewriting a shared file while
    // another reads it gave the reader a half-written file.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = scratch(&format!("chain-{call}.glb"));
    std::fs::write(&path, b.glb()).unwrap();
    path
}

fn pose(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_marionette"))
        .arg("pose")
        .args(args)
        .output()
        .unwrap()
}

fn stdout_of(args: &[&str]) -> String {
    let output = pose(args);
    assert!(
        output.status.success(),
        "pose {args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).unwrap()
}

fn stderr_of_failure(args: &[&str]) -> String {
    let output = pose(args);
    assert!(!output.status.success(), "pose {args:?} succeeded");
    String::from_utf8(output.stderr).unwrap()
}

/// CSV rows as (frame label, joint, position); joint names may be quoted.
fn csv_rows(text: &str) -> Vec<(String, String, [f64; 3])> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("frame,joint,x,y,z"));
    lines
        .map(|line| {
            let (label, rest) = line.split_once(',').unwrap();
            let (name, rest) = if let Some(quoted) = rest.strip_prefix('"') {
                let (name, rest) = quoted.split_once("\",").unwrap();
                (name.replace("\"\"", "\""), rest)
            } else {
                let (name, rest) = rest.split_once(',').unwrap();
                (name.to_string(), rest)
            };
            let v: Vec<f64> = rest.split(',').map(|x| x.parse().unwrap()).collect();
            (label.to_string(), name, [v[0], v[1], v[2]])
        })
        .collect()
}

fn assert_near(found: [f64; 3], expected: [f64; 3]) {
    let d = (0..3)
        .map(|k| (found[k] - expected[k]).abs())
        .fold(0.0, f64::max);
    assert!(d < EPS, "found {found:?}, expected {expected:?}");
}

/// The knee at θ = 90° t.
fn knee(t: f64) -> [f64; 3] {
    let theta = std::f64::consts::FRAC_PI_2 * t;
    [10.0 + 2.0 * theta.cos(), 2.0 + 2.0 * theta.sin(), 0.0]
}

#[test]
fn csv_gives_every_skin_joint_at_every_output_frame() {
    let file = chain();
    let text = stdout_of(&["--gltf", file.to_str().unwrap(), "--fps", "4"]);
    let rows = csv_rows(&text);
    // The clip spans 0..1 s: output frames 0..=4 at 4 fps, two joints each.
    assert_eq!(rows.len(), 10, "{text}");
    for (i, pair) in rows.chunks(2).enumerate() {
        assert_eq!(pair[0].0, i.to_string());
        assert_eq!(pair[0].1, "hip, left");
        assert_eq!(pair[1].1, "knee");
        assert_near(pair[0].2, [10.0, 2.0, 0.0]);
        assert_near(pair[1].2, knee(i as f64 / 4.0));
    }
    // Frame 2 (t = 0.5, 45°): (10 + √2, 2 + √2, 0).
    assert_near(rows[5].2, [11.414_213_562, 3.414_213_562, 0.0]);
    assert_near(rows[9].2, [10.0, 4.0, 0.0]);
}

#[test]
fn json_gives_the_same_positions_with_the_joint_names() {
    let file = chain();
    let text = stdout_of(&[
        "--gltf",
        file.to_str().unwrap(),
        "--fps",
        "4",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["units"], "metres");
    assert_eq!(v["joints"], serde_json::json!(["hip, left", "knee"]));
    // The lowest joint: the hip and the knee at frame 0, y = 2.
    assert!((v["floor_y"].as_f64().unwrap() - 2.0).abs() < EPS);
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 5);
    for (i, frame) in frames.iter().enumerate() {
        assert_eq!(frame["frame"].as_u64(), Some(i as u64));
        let p = |j: usize| -> [f64; 3] {
            let a = frame["positions"][j].as_array().unwrap();
            [0, 1, 2].map(|k| a[k].as_f64().unwrap())
        };
        assert_near(p(0), [10.0, 2.0, 0.0]);
        assert_near(p(1), knee(i as f64 / 4.0));
    }
}

#[test]
fn time_gives_one_pose_and_frames_a_range_of_output_frames() {
    let file = chain();
    let file = file.to_str().unwrap();
    // --time 0.3 at the default 30 fps: θ = 27°, labelled output frame 9.
    let rows = csv_rows(&stdout_of(&["--gltf", file, "--time", "0.3"]));
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1].0, "9");
    let a = 27f64.to_radians();
    assert_near(rows[1].2, [10.0 + 2.0 * a.cos(), 2.0 + 2.0 * a.sin(), 0.0]);
    // --frames 1..3 at 4 fps: output frames 1 and 2 (t = 0.25 and 0.5).
    let rows = csv_rows(&stdout_of(&[
        "--gltf", file, "--fps", "4", "--frames", "1..3",
    ]));
    let labels: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(labels, ["1", "1", "2", "2"]);
    assert_near(rows[1].2, knee(0.25));
    assert_near(rows[3].2, knee(0.5));
    // --animation by name and by index.
    for clip in ["bend", "0"] {
        let rows = csv_rows(&stdout_of(&[
            "--gltf",
            file,
            "--animation",
            clip,
            "--time",
            "1",
        ]));
        assert_near(rows[1].2, [10.0, 4.0, 0.0]);
    }
}

#[test]
fn bad_combinations_and_times_are_clear_errors() {
    let file = chain();
    let file = file.to_str().unwrap();
    for (extra, expected) in [
        (
            &["--asf", "a.asf"][..],
            "--gltf takes the place of --asf/--amc/--bvh/--rig",
        ),
        (&["--bvh", "a.bvh"], "--gltf takes the place of"),
        (&["--rig", "skeleton.out"], "--gltf takes the place of"),
        (&["--meters"], "glTF coordinates are already metres"),
        (&["--source-fps", "120"], "--source-fps"),
        (
            &["--time", "1.5"],
            "--time 1.5 is outside the clip (0 to 1.000 s)",
        ),
        (&["--time=-1"], "--time -1 is outside the clip"),
        (
            &["--fps", "4", "--frames", "7.."],
            "--frames selects no output frame",
        ),
        (
            &["--fps", "0"],
            "--fps 0: expected an output frame rate above 0",
        ),
        (&["--animation", "run"], "run"),
        (
            &["--time", "0.5", "--frames", "0..2"],
            "cannot be used with",
        ),
    ] {
        let mut args = vec!["--gltf", file];
        args.extend_from_slice(extra);
        let stderr = stderr_of_failure(&args);
        assert!(stderr.contains(expected), "pose {args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    // --time without --gltf is refused by the argument parser.
    let stderr = stderr_of_failure(&["--asf", "a.asf", "--time", "0.5"]);
    assert!(stderr.contains("--gltf"), "{stderr}");
}

#[test]
fn without_a_skin_the_animated_nodes_are_printed_and_without_a_clip_it_is_an_error() {
    // The kenney case: rigid parts on nodes; `part` moves from (0, 0, 3) to (0, 0, 5) over
    // 0..2 s, `still` does not move.
    let triangle = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let build = |animated: bool| {
        let mut b = Builder::new();
        let mesh = b.mesh(&triangle, &[]);
        b.node(json::Node {
            name: Some("still".into()),
            mesh: Some(mesh),
            ..Default::default()
        });
        let part = b.node(json::Node {
            name: Some("part".into()),
            mesh: Some(mesh),
            ..at([0.0, 0.0, 3.0])
        });
        if animated {
            b.clip(
                "slide",
                &[(
                    part,
                    Property::Translation,
                    Interpolation::Linear,
                    &[0.0, 2.0],
                    &[0.0, 0.0, 3.0, 0.0, 0.0, 5.0],
                )],
            );
        }
        b.glb()
    };
    let file = scratch("rigid.glb");
    std::fs::write(&file, build(true)).unwrap();
    let output = pose(&["--gltf", file.to_str().unwrap(), "--time", "1"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("has no skin; printing the 1 nodes clip \"slide\" animates"),
        "{stderr}"
    );
    let rows = csv_rows(&String::from_utf8(output.stdout).unwrap());
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].1, "part");
    assert_near(rows[0].2, [0.0, 0.0, 4.0]);

    let file = scratch("rigid_still.glb");
    std::fs::write(&file, build(false)).unwrap();
    let stderr = stderr_of_failure(&["--gltf", file.to_str().unwrap()]);
    assert!(
        stderr.contains("rigid_still.glb: no skin and no animation"),
        "{stderr}"
    );
}

#[test]
fn cesium_man_keeps_its_nineteen_bone_lengths_over_the_clip() {
    let data = require_shared_data!();
    let file = data.join("gltf/CesiumMan_with_light.glb");
    let text = stdout_of(&["--gltf", file.to_str().unwrap(), "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let names: Vec<&str> = v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 19);
    // The clip's length from the loader; its output frames at 30 fps, both ends included.
    let asset = marionette::formats::gltf::GltfAsset::load(&file).unwrap();
    let duration = asset.clips[0].duration();
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), (duration * 30.0 + 1e-9).floor() as usize + 1);
    let positions: Vec<Vec<[f64; 3]>> = frames
        .iter()
        .map(|f| {
            f["positions"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| [0, 1, 2].map(|k| p[k].as_f64().unwrap()))
                .collect()
        })
        .collect();
    let ys = positions[0].iter().map(|p| p[1]);
    let height = ys.clone().fold(f64::MIN, f64::max) - ys.fold(f64::MAX, f64::min);
    // Every joint whose parent node is a joint too: one bone.
    let index = |name: &str| asset.nodes.iter().position(|n| n.name == name).unwrap();
    let bones: Vec<(usize, usize)> = names
        .iter()
        .enumerate()
        .filter_map(|(j, name)| {
            let parent = asset.nodes[index(name)].parent?;
            let p = names.iter().position(|n| index(n) == parent)?;
            Some((p, j))
        })
        .collect();
    assert_eq!(bones.len(), 18, "one root joint, 18 bones");
    let length = |f: usize, (a, b): (usize, usize)| {
        let (p, q) = (positions[f][a], positions[f][b]);
        (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt()
    };
    let mut worst = 0.0f64;
    for f in 0..positions.len() {
        for &bone in &bones {
            worst = worst.max((length(f, bone) - length(0, bone)).abs());
        }
    }
    eprintln!(
        "CesiumMan: {} frames over {duration} s, height {height:.4}, largest bone-length change {worst:.2e}",
        frames.len()
    );
    assert!(worst <= 1e-6 * height, "{worst} (height {height})");
}
