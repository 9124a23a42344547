//! Shared test harness. Each integration test file does `mod common;`.
#![allow(dead_code)]

pub mod batch;
pub mod bvh;
pub mod fit;
pub mod framing;
pub mod gpu;
pub mod mutation;
pub mod reference;
pub mod stills;

use std::io::Write;
use std::path::PathBuf;

/// `../shared/data`, beside the repository, when present.
///
/// Third-party data never lives in the repository. When the folder is absent (a fresh clone on a
/// user's machine) the calling test skips and says so on the terminal: the message is written to
/// stderr directly, so libtest's output capture does not hide it. Under CI (`CI` set) the data
/// is always laid out, so its absence fails the test instead of skipping it.
pub fn shared_data(test: &str) -> Option<PathBuf> {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data"));
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var_os("CI").is_some() {
        panic!("{test}: ../shared/data is missing, and CI must always have it");
    }
    let _ = writeln!(
        std::io::stderr().lock(),
        "SKIPPED {test}: ../shared/data not found (third-party data lives beside the repository)"
    );
    None
}

/// Writes `message` to stderr directly, past libtest's output capture, so that it shows in the
/// test run's output (a check weakened on this machine, and why).
pub fn note(message: &str) {
    let _ = writeln!(std::io::stderr().lock(), "NOTE {message}");
}

/// The `v x y z` positions of an OBJ file, in order.
pub fn obj_positions(path: &std::path::Path) -> Vec<glam::DVec3> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            glam::DVec3::new(v[0], v[1], v[2])
        })
        .collect()
}

/// `marionette SUBCOMMAND` on `spec`'s input files (the mesh, weights, rig, ASF, AMC and joint
/// map, if any, and `--up`/`--front` when they are not the default); every other choice is left to the caller's flags.
pub fn character_command(
    subcommand: &str,
    spec: &marionette::character::CharacterSpec,
) -> std::process::Command {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"));
    cmd.arg(subcommand)
        .arg("--mesh")
        .arg(&spec.mesh)
        .arg("--weights")
        .arg(&spec.weights)
        .arg("--rig")
        .arg(&spec.rig)
        .arg("--asf")
        .arg(&spec.asf)
        .arg("--amc")
        .arg(&spec.amc);
    if let Some(map) = &spec.joint_map {
        cmd.arg("--joint-map").arg(map);
    }
    cmd.args(spec.up.flags().split_whitespace());
    cmd
}

/// Runs `cmd`, failing the test with its stderr unless it succeeds.
pub fn run_ok(cmd: &mut std::process::Command) -> std::process::Output {
    let output = cmd.output().expect("marionette runs");
    assert!(
        output.status.success(),
        "{cmd:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// `marionette render` on `spec`'s input files.
pub fn render_command(spec: &marionette::character::CharacterSpec) -> std::process::Command {
    character_command("render", spec)
}

/// The name of the test function this is expanded in (the last path segment of a local
/// item's type name, past any `{{closure}}` segments the expansion sits in), so a test never
/// has to type its own name.
#[macro_export]
macro_rules! test_name {
    () => {{
        fn here() {}
        let path = std::any::type_name_of_val(&here);
        let path = path.strip_suffix("::here").unwrap_or(path);
        path.rsplit("::")
            .find(|segment| *segment != "{{closure}}")
            .unwrap_or(path)
    }};
}

/// Early-return from a test when the shared data is absent; the skip message names the test.
/// (The form with an explicit name is kept for tests written before the name was derived.)
#[macro_export]
macro_rules! require_shared_data {
    () => {
        match common::shared_data($crate::test_name!()) {
            Some(dir) => dir,
            None => return,
        }
    };
    ($test:expr) => {
        match common::shared_data($test) {
            Some(dir) => dir,
            None => return,
        }
    };
}
