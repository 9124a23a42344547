//! `export-pinocchio` against the input skeleton and joint map that produced the shared rig
//! (`../shared/data/pinocchio/cmu02_nothumbs`).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use marionette::formats::asf::Asf;
use marionette::formats::pinocchio::{InputJoint, JointMap, parse_input_skeleton};
use marionette::rig::Skeleton;
use marionette::rig::export::{default_drops, drop_subtrees, pinocchio_input};

fn reference_input(dir: &Path) -> Vec<InputJoint> {
    let path = dir.join("pinocchio/cmu02_nothumbs/skeleton_in.txt");
    parse_input_skeleton(&std::fs::read_to_string(&path).unwrap(), &path).unwrap()
}

fn reference_map(dir: &Path) -> JointMap {
    JointMap::load(&dir.join("pinocchio/cmu02_nothumbs/joint_names.txt")).unwrap()
}

fn assert_same_joints(got: &[InputJoint], want: &[InputJoint]) {
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert_eq!(g.name, w.name);
        assert_eq!(g.parent, w.parent, "{}", g.name);
        assert!(
            (g.position - w.position).abs().max_element() < 1e-5,
            "{}: {:?} vs {:?}",
            g.name,
            g.position,
            w.position
        );
    }
}

/// A fresh scratch folder under cargo's per-target temporary directory.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn marionette(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_marionette"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn export_of_02_without_thumbs_reproduces_skeleton_in_txt() {
    let dir = require_shared_data!();
    let skeleton = Skeleton::from_asf(&Asf::load(&dir.join("mocap/02.asf")).unwrap()).unwrap();
    assert_eq!(default_drops(&skeleton), ["lthumb", "rthumb"]);
    let export = pinocchio_input(
        &skeleton,
        &drop_subtrees(&skeleton, &default_drops(&skeleton)).unwrap(),
    );
    assert_same_joints(&export.joints, &reference_input(&dir));
    assert_eq!(export.map, reference_map(&dir));
}

#[test]
fn export_command_writes_the_skeleton_and_the_joint_map_beside_it() {
    let dir = require_shared_data!();
    let out = scratch("export_default");
    let skel = out.join("skeleton_in.txt");
    let asf = dir.join("mocap/02.asf");
    let result = marionette(&[
        "export-pinocchio",
        "--asf",
        asf.to_str().unwrap(),
        "--out",
        skel.to_str().unwrap(),
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let text = std::fs::read_to_string(&skel).unwrap();
    assert_same_joints(
        &parse_input_skeleton(&text, &skel).unwrap(),
        &reference_input(&dir),
    );
    let map = JointMap::load(&out.join("joint_names.txt")).unwrap();
    assert_eq!(map, reference_map(&dir));
    assert!(String::from_utf8_lossy(&result.stderr).contains("dropped bones: lthumb, rthumb"));
}

#[test]
fn export_with_drop_none_keeps_all_31_joints_and_honours_map() {
    let dir = require_shared_data!();
    let out = scratch("export_none");
    let skel = out.join("full.txt");
    let map_path = out.join("full_map.txt");
    let asf = dir.join("mocap/02.asf");
    let result = marionette(&[
        "export-pinocchio",
        "--asf",
        asf.to_str().unwrap(),
        "--drop",
        "none",
        "--out",
        skel.to_str().unwrap(),
        "--map",
        map_path.to_str().unwrap(),
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let joints = parse_input_skeleton(&std::fs::read_to_string(&skel).unwrap(), &skel).unwrap();
    assert_eq!(joints.len(), 31);
    let map = JointMap::load(&map_path).unwrap();
    assert_eq!(map.entries.len(), 31);
    assert_eq!(map.entries[23].bone_name, "lthumb");
    // The largest side of the box is 1 (fingertip to fingertip), centred on 0.5.
    let (lo, hi) = joints
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), j| {
            (lo.min(j.position.x), hi.max(j.position.x))
        });
    assert!((hi - lo - 1.0).abs() < 1e-9 && ((hi + lo) / 2.0 - 0.5).abs() < 1e-9);
}

#[test]
fn export_dropping_an_unknown_bone_fails_naming_it() {
    let dir = require_shared_data!();
    let out = scratch("export_unknown");
    let asf = dir.join("mocap/02.asf");
    let skel = out.join("s.txt");
    let result = marionette(&[
        "export-pinocchio",
        "--asf",
        asf.to_str().unwrap(),
        "--drop",
        "tail",
        "--out",
        skel.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&result.stderr).contains("`tail`"));
    assert!(!skel.exists());
}
