//! `--bvh` through the built binary: the same take read from the BVH and from the ASF/AMC
//! lands in the same place (`pose`), the BVH's Frame Time sets the source rate, `rig --bvh`
//! fits the BVH's rest pose and `skin --bvh` poses on it, and bad BVH input is an error naming
//! the file and the line (docs/formats.md, "BVH").

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use marionette::rig::names::{Part, role_of};

fn marionette(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_marionette"))
        .args(args)
        .output()
        .unwrap()
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// (frame, joint, position) rows of `pose`'s CSV.
fn rows(output: &Output) -> Vec<(u64, String, [f64; 3])> {
    assert!(output.status.success(), "{}", stderr(output));
    let text = String::from_utf8(output.stdout.clone()).unwrap();
    text.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let xyz = [f[2], f[3], f[4]].map(|v| v.parse::<f64>().unwrap());
            (f[0].parse().unwrap(), f[1].to_string(), xyz)
        })
        .collect()
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("target/test-scratch")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn pose_from_the_bvh_puts_the_legs_where_the_amc_does() {
    let dir = require_shared_data!();
    let mocap = dir.join("mocap");
    // BVH frame k + 1 (its first frame is a rest pose) is AMC frame k: numbers 11..13 and 10..12.
    let bvh = rows(&marionette(&[
        "pose",
        "--bvh",
        s(&mocap.join("02_03.bvh")),
        "--frames",
        "11..13",
    ]));
    let amc = rows(&marionette(&[
        "pose",
        "--asf",
        s(&mocap.join("02.asf")),
        "--amc",
        s(&mocap.join("02_03.amc")),
        "--frames",
        "10..12",
    ]));
    let legs = |name: &str| {
        role_of(name).is_some_and(|r| {
            matches!(
                r.part,
                Part::Hips | Part::HipJoint | Part::Thigh | Part::Shin | Part::Foot | Part::Toe
            )
        })
    };
    let mut compared = 0;
    for (frame, name, p) in amc.iter().filter(|r| legs(&r.1)) {
        let role = role_of(name);
        let (_, _, q) = bvh
            .iter()
            .find(|r| r.0 == frame + 1 && role_of(&r.1) == role)
            .unwrap_or_else(|| panic!("no BVH joint for {name}"));
        let gap = (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt();
        // 1e-4 of the 27.3-unit height (docs/formats.md, "The community conversion of CMU 02_03").
        assert!(gap < 2.7e-3, "{name} frame {frame}: {gap}");
        compared += 1;
    }
    assert_eq!(compared, 2 * 11);
}

#[test]
fn the_frame_time_sets_the_source_rate() {
    let dir = require_shared_data!();
    let bvh = dir.join("mocap/02_03.bvh");
    // 174 frames at 120 fps sampled at 30: every 4th, 44 samples (173 / 4 = 43.25).
    let frames = |extra: &[&str]| {
        let mut args = vec!["pose", "--bvh", s(&bvh), "--fps", "30"];
        args.extend(extra);
        let rows = rows(&marionette(&args));
        let mut numbers: Vec<u64> = rows.iter().map(|r| r.0).collect();
        numbers.dedup();
        numbers.len()
    };
    assert_eq!(frames(&[]), 44);
    // Told the capture runs at 60 fps, every 2nd frame: 87 samples.
    assert_eq!(frames(&["--source-fps", "60"]), 87);
}

#[test]
fn rig_and_skin_take_the_bvh() {
    let dir = require_shared_data!();
    let out = scratch("bvh-cli-rig");
    let bvh = dir.join("mocap/02_03.bvh");
    let mesh = dir.join("mesh/sveta.obj");
    let fit = marionette(&[
        "rig",
        "--mesh",
        s(&mesh),
        "--bvh",
        s(&bvh),
        "--out",
        s(&out),
    ]);
    assert!(fit.status.success(), "{}", stderr(&fit));
    // The fitted joints are named after the BVH's joints.
    let names = std::fs::read_to_string(out.join("joint_names.txt")).unwrap();
    assert!(names.contains(" LeftUpLeg "), "{names}");
    let posed = out.join("posed.obj");
    let skin = marionette(&[
        "skin",
        "--mesh",
        s(&mesh),
        "--rig",
        s(&out.join("skeleton.out")),
        "--weights",
        s(&out.join("attachment.out")),
        "--joint-map",
        s(&out.join("joint_names.txt")),
        "--bvh",
        s(&bvh),
        "--frame",
        "81",
        "--out",
        s(&posed),
    ]);
    assert!(skin.status.success(), "{}", stderr(&skin));
    let text = std::fs::read_to_string(&posed).unwrap();
    assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), 7201);
}

#[test]
fn a_broken_bvh_is_an_error_naming_the_file_and_line() {
    let dir = require_shared_data!();
    let out = scratch("bvh-cli-broken");
    let text = std::fs::read_to_string(dir.join("mocap/02_03.bvh")).unwrap();
    // The frame lines start after line 188 (`Frame Time:`); drop the last value of the first.
    let mut lines: Vec<String> = text.split('\n').map(str::to_string).collect();
    let first = lines[187].trim_end().to_string();
    lines[187] = first[..first.rfind(' ').unwrap()].to_string();
    let broken = out.join("short.bvh");
    std::fs::write(&broken, lines.join("\n")).unwrap();
    let pose = marionette(&["pose", "--bvh", s(&broken)]);
    assert_eq!(pose.status.code(), Some(1));
    let message = stderr(&pose);
    assert!(
        message.contains(&format!("{}:188: expected 96 values", broken.display())),
        "{message}"
    );
    assert!(message.contains("found 95"), "{message}");
    let scale = marionette(&["pose", "--bvh", s(&broken), "--bvh-scale=-1"]);
    assert!(stderr(&scale).contains("--bvh-scale"), "{}", stderr(&scale));
}
