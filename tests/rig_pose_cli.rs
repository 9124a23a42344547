//! `marionette pose` through the built binary.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn marionette(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_marionette"))
        .args(args)
        .output()
        .unwrap()
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// (frame, joint, x, y, z) rows after checking the header.
fn rows(output: &Output) -> Vec<(String, String, [f64; 3])> {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8(output.stdout.clone()).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("frame,joint,x,y,z"));
    lines
        .map(|line| {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), 5, "{line}");
            let xyz = [fields[2], fields[3], fields[4]].map(|v| v.parse::<f64>().unwrap());
            (fields[0].to_string(), fields[1].to_string(), xyz)
        })
        .collect()
}

fn significant_digits(text: &str) -> usize {
    let mantissa = text.split(['e', 'E']).next().unwrap();
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    digits.trim_start_matches('0').len()
}

#[test]
fn pose_without_amc_prints_the_rest_pose_as_frame_0() {
    let dir = require_shared_data!();
    let rows = rows(&marionette(&[
        "pose",
        "--asf",
        s(&dir.join("mocap/07.asf")),
    ]));
    assert_eq!(rows.len(), 31);
    assert_eq!(rows[0].1, "root");
    assert_eq!(rows[1].1, "lhipjoint");
    assert!(rows.iter().all(|r| r.0 == "0"));
    let y = |name: &str| rows.iter().find(|r| r.1 == name).unwrap().2[1];
    assert!((y("head") - y("ltoes").min(y("rtoes")) - 26.78).abs() < 0.01);
}

#[test]
fn pose_prints_each_selected_frame_with_at_least_7_significant_digits() {
    let dir = require_shared_data!();
    let output = marionette(&[
        "pose",
        "--asf",
        s(&dir.join("mocap/07.asf")),
        "--amc",
        s(&dir.join("mocap/07_05.amc")),
        "--frames",
        "1..3",
    ]);
    let text = String::from_utf8(output.stdout.clone()).unwrap();
    let rows = rows(&output);
    assert_eq!(rows.len(), 2 * 31);
    assert_eq!((rows[0].0.as_str(), rows[0].1.as_str()), ("1", "root"));
    assert_eq!(rows[31].0, "2");
    for (got, want) in rows[0].2.iter().zip([7.466, 15.994, -36.732]) {
        assert!((got - want).abs() < 0.001);
    }
    for line in text.lines().skip(1) {
        for value in line.split(',').skip(2) {
            assert!(
                value == "0" || significant_digits(value) >= 7,
                "{value} in {line}"
            );
        }
    }
}

#[test]
fn pose_at_an_output_rate_samples_every_4th_frame_or_interpolates() {
    let dir = require_shared_data!();
    let (asf, amc) = (dir.join("mocap/07.asf"), dir.join("mocap/07_05.amc"));
    let frames_of = |fps: &str| -> Vec<String> {
        let rows = rows(&marionette(&[
            "pose",
            "--asf",
            s(&asf),
            "--amc",
            s(&amc),
            "--frames",
            "1..11",
            "--fps",
            fps,
        ]));
        rows.iter()
            .filter(|r| r.1 == "root")
            .map(|r| r.0.clone())
            .collect()
    };
    // 120 → 30 fps over frames 1..=10: every 4th frame.
    assert_eq!(frames_of("30"), ["1", "5", "9"]);
    // 120 → 80 fps: a step of 1.5 source frames.
    let frames: Vec<f64> = frames_of("80").iter().map(|f| f.parse().unwrap()).collect();
    assert_eq!(frames, [1.0, 2.5, 4.0, 5.5, 7.0, 8.5, 10.0]);
    // The interpolated root lies between its neighbours' (root translation is lerped).
    let rows = rows(&marionette(&[
        "pose",
        "--asf",
        s(&asf),
        "--amc",
        s(&amc),
        "--frames",
        "1..3",
        "--fps",
        "240",
    ]));
    let roots: Vec<[f64; 3]> = rows.iter().filter(|r| r.1 == "root").map(|r| r.2).collect();
    assert_eq!(roots.len(), 3);
    for ((a, mid), b) in roots[0].iter().zip(&roots[1]).zip(&roots[2]) {
        assert!((mid - (a + b) / 2.0).abs() < 1e-6);
    }
}

#[test]
fn pose_json_lists_joints_and_frames() {
    let dir = require_shared_data!();
    let output = marionette(&[
        "pose",
        "--asf",
        s(&dir.join("mocap/07.asf")),
        "--amc",
        s(&dir.join("mocap/07_05.amc")),
        "--frames",
        "10..12",
        "--format",
        "json",
    ]);
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).unwrap();
    assert!(text.trim_start().starts_with('{') && text.trim_end().ends_with('}'));
    assert!(text.contains("\"joints\": [\"root\", \"lhipjoint\""));
    assert!(text.contains("{\"frame\": 10, \"positions\": [["));
    assert!(text.contains("{\"frame\": 11, "));
    assert!(!text.contains("{\"frame\": 12, "));
    assert!(text.contains("\"units\": \"asf\""));
}

#[test]
fn pose_in_metres_scales_by_the_cmu_factor() {
    let dir = require_shared_data!();
    let rows = rows(&marionette(&[
        "pose",
        "--asf",
        s(&dir.join("mocap/07.asf")),
        "--meters",
    ]));
    let y = |name: &str| rows.iter().find(|r| r.1 == name).unwrap().2[1];
    // docs/formats.md, "CMU's skeletons": subject 07 is 1.512 m from toes to head joint.
    assert!((y("head") - y("ltoes").min(y("rtoes")) - 1.512).abs() < 0.001);
}

#[test]
fn pose_on_the_rig_reports_mapping_dropped_bones_and_suggests_absolute() {
    let dir = require_shared_data!();
    let rig = dir.join("pinocchio/cmu02_nothumbs/skeleton.out");
    let asf = dir.join("mocap/02.asf");
    let output = marionette(&[
        "-v",
        "pose",
        "--asf",
        s(&asf),
        "--rig",
        s(&rig),
        "--retarget",
        "seed",
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr).to_string();
    let rows = rows(&output);
    assert_eq!(rows.len(), 31);
    assert!(stderr.contains("dropped bones: lthumb, rthumb"), "{stderr}");
    assert!(stderr.contains("18 = lhumerus"), "{stderr}");
    assert!(stderr.contains("--retarget absolute"), "{stderr}");
    // The rest pose in mesh coordinates is skeleton.out: joint 16 is the head.
    let head = rows.iter().find(|r| r.1 == "head").unwrap().2;
    for (got, want) in head.iter().zip([0.0244973, 0.815849, -0.066423]) {
        assert!((got - want).abs() < 1e-6);
    }
    // In absolute mode the angle is still reported but nothing is suggested.
    let output = marionette(&[
        "pose",
        "--asf",
        s(&asf),
        "--rig",
        s(&rig),
        "--retarget",
        "absolute",
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr).to_string();
    assert!(output.status.success());
    assert!(stderr.contains("largest bone turn"), "{stderr}");
    assert!(!stderr.contains("try --retarget absolute"), "{stderr}");
}

#[test]
fn pose_with_the_joint_map_matches_the_inferred_mapping() {
    let dir = require_shared_data!();
    let base = dir.join("pinocchio/cmu02_nothumbs");
    let (asf, amc, rig) = (
        dir.join("mocap/02.asf"),
        dir.join("mocap/02_01.amc"),
        base.join("skeleton.out"),
    );
    let common = [
        "pose",
        "--asf",
        s(&asf),
        "--amc",
        s(&amc),
        "--rig",
        s(&rig),
        "--frames",
        "100..104",
    ];
    let inferred = marionette(&common);
    let mut with_map: Vec<&str> = common.to_vec();
    let map = base.join("joint_names.txt");
    with_map.extend(["--joint-map", s(&map)]);
    let mapped = marionette(&with_map);
    assert!(inferred.status.success() && mapped.status.success());
    assert_eq!(inferred.stdout, mapped.stdout);
}

#[test]
fn pose_with_an_unmatchable_rig_fails_suggesting_joint_map() {
    let dir = require_shared_data!();
    let scratch = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("pose_unmatchable");
    std::fs::create_dir_all(&scratch).unwrap();
    let stub = scratch.join("skeleton.out");
    // A single bone pointing back and down, (0, -0.3, -1): more than 90° from both hip
    // joints and the lower back, the only bones under the CMU root.
    std::fs::write(&stub, "0 0 0 0 -1\n1 0 -0.3 -1 0\n").unwrap();
    let output = marionette(&[
        "pose",
        "--asf",
        s(&dir.join("mocap/02.asf")),
        "--rig",
        s(&stub),
    ]);
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("--joint-map"), "{stderr}");
}
