//! `--retarget auto`, the default (docs/math.md §4.4): seed when the adaptation's largest bone
//! turn is at most 15°, absolute otherwise, said in one stderr line; and the frames are then
//! exactly those of the method it names.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use marionette::demo::DemoCharacter;

fn marionette(args: &[&str]) -> Output {
    let output = Command::new(env!("CARGO_BIN_EXE_marionette"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "marionette {args:?}:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("retarget_auto")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `pose` on `rig` with the default retarget and with `expected`: the auto line names
/// `expected`, once, and the joint positions are the same to the last digit.
fn auto_takes(asf: &Path, amc: &Path, rig: &Path, map: Option<&Path>, expected: &str) {
    let mut args = vec![
        "pose",
        "--asf",
        s(asf),
        "--amc",
        s(amc),
        "--frames",
        "1..4",
        "--rig",
        s(rig),
    ];
    if let Some(map) = map {
        args.extend(["--joint-map", s(map)]);
    }
    let auto = marionette(&args);
    let stderr = String::from_utf8_lossy(&auto.stderr);
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("retarget: auto"))
        .collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(
        lines[0].starts_with(&format!(
            "retarget: auto took {expected}: the largest bone turn"
        )),
        "{stderr}"
    );
    common::note(lines[0]);
    args.extend(["--retarget", expected]);
    let explicit = marionette(&args);
    assert_eq!(auto.stdout, explicit.stdout);
}

#[test]
fn auto_takes_absolute_for_sveta_on_pinocchios_rig() {
    let data = require_shared_data!();
    let pinocchio = data.join("pinocchio/cmu02_nothumbs");
    auto_takes(
        &data.join("mocap/02.asf"),
        &data.join("mocap/02_01.amc"),
        &pinocchio.join("skeleton.out"),
        Some(&pinocchio.join("joint_names.txt")),
        "absolute",
    );
}

#[test]
fn auto_takes_absolute_for_sveta_on_the_rig_of_marionette_rig() {
    let data = require_shared_data!();
    let out = scratch("own_rig");
    let asf = data.join("mocap/02.asf");
    marionette(&[
        "rig",
        "--mesh",
        s(&data.join("mesh/sveta.obj")),
        "--asf",
        s(&asf),
        "--out",
        s(&out),
    ]);
    auto_takes(
        &asf,
        &data.join("mocap/02_01.amc"),
        &out.join("skeleton.out"),
        Some(&out.join("joint_names.txt")),
        "absolute",
    );
}

#[test]
fn auto_takes_seed_for_the_exported_demo_character() {
    // The demo's rig is fitted from its own rest pose (docs/demo.md): no bone turns.
    let dir = scratch("demo");
    DemoCharacter::build().unwrap().export(&dir).unwrap();
    auto_takes(
        &dir.join("demo.asf"),
        &dir.join("demo.amc"),
        &dir.join("skeleton.out"),
        Some(&dir.join("joint_names.txt")),
        "seed",
    );
}
