//! `render` and `skin` without `--rig`/`--weights`: the mesh is rigged by marionette first, and
//! the posed mesh stays near the same clip on Pinocchio's rig (issue 14's render test).

mod common;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("rig_auto")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[OsString]) -> Output {
    let output = Command::new(env!("CARGO_BIN_EXE_marionette"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "marionette {:?} failed:\n{}",
        args,
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// The `v` lines of an OBJ.
fn positions(path: &Path) -> Vec<[f64; 3]> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|rest| {
            let v: Vec<f64> = rest
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

fn diagonal(points: &[[f64; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    (0..3).map(|c| (hi[c] - lo[c]).powi(2)).sum::<f64>().sqrt()
}

#[test]
fn skin_rigs_the_mesh_itself_and_poses_it_near_pinocchio_s_rig() {
    let data = require_shared_data!();
    let out = scratch("skin");
    let mesh = data.join("mesh/sveta.obj");
    let rest_diagonal = diagonal(&positions(&mesh));
    let pinocchio = data.join("pinocchio/cmu02_nothumbs");
    for frame in ["100", "200"] {
        let ours = out.join(format!("ours_{frame}.obj"));
        let theirs = out.join(format!("pinocchio_{frame}.obj"));
        let mut common: Vec<OsString> = ["skin", "--gpu", "--validate", "--retarget", "absolute"]
            .map(OsString::from)
            .to_vec();
        common.extend([
            "--mesh".into(),
            mesh.clone().into(),
            "--asf".into(),
            data.join("mocap/02.asf").into(),
            "--amc".into(),
            data.join("mocap/02_01.amc").into(),
            "--frame".into(),
            frame.into(),
        ]);
        let mut mine = common.clone();
        mine.extend(["--out".into(), ours.clone().into()]);
        let said = run(&mine);
        let stderr = String::from_utf8_lossy(&said.stderr);
        assert!(
            stderr.contains("rig: no --rig/--weights given")
                && stderr.contains("rig: fitted 31 joints"),
            "skin says that it rigged the mesh and how:\n{stderr}"
        );
        let mut pin = common.clone();
        pin.extend([
            "--rig".into(),
            pinocchio.join("skeleton.out").into(),
            "--weights".into(),
            pinocchio.join("attachment.out").into(),
            "--joint-map".into(),
            pinocchio.join("joint_names.txt").into(),
            "--out".into(),
            theirs.clone().into(),
        ]);
        run(&pin);
        let (a, b) = (positions(&ours), positions(&theirs));
        assert_eq!(
            a.len(),
            b.len(),
            "both posed meshes have the mesh's vertices"
        );
        let mut distances: Vec<f64> = a
            .iter()
            .zip(&b)
            .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).powi(2)).sum::<f64>().sqrt())
            .collect();
        distances.sort_by(f64::total_cmp);
        let median = distances[distances.len() / 2];
        eprintln!(
            "frame {frame}: median vertex distance {median:.5} ({:.3}% of the {rest_diagonal:.3} diagonal)",
            100.0 * median / rest_diagonal
        );
        // Issue 14's bound: under 1.5% of the bounding-box diagonal at both frames.
        let bound = 0.015;
        assert!(
            median < bound * rest_diagonal,
            "frame {frame}: median {median} against {rest_diagonal}"
        );
    }
}

#[test]
fn render_rigs_the_mesh_itself_and_writes_every_frame() {
    let data = require_shared_data!();
    let out = scratch("render");
    let mut args: Vec<OsString> = ["render", "--validate", "--quiet", "--size", "256x256"]
        .map(OsString::from)
        .to_vec();
    args.extend([
        "--mesh".into(),
        data.join("mesh/sveta.obj").into(),
        "--asf".into(),
        data.join("mocap/02.asf").into(),
        "--amc".into(),
        data.join("mocap/02_01.amc").into(),
        "--frames".into(),
        "1..41".into(),
        "--out".into(),
        out.clone().into(),
    ]);
    let output = run(&args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("rig: fitted 31 joints"), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    // 40 capture frames at 120 fps make 10 frames at 30 fps.
    let frames = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("frame_")
        })
        .count();
    assert_eq!(frames, 10);
}

#[test]
fn a_rig_without_its_weights_is_refused() {
    let data = require_shared_data!();
    let output = Command::new(env!("CARGO_BIN_EXE_marionette"))
        .args(["skin", "--frame", "1", "--out", "x.obj", "--mesh"])
        .arg(data.join("mesh/sveta.obj"))
        .arg("--asf")
        .arg(data.join("mocap/02.asf"))
        .arg("--amc")
        .arg(data.join("mocap/02_01.amc"))
        .arg("--rig")
        .arg(data.join("pinocchio/cmu02_nothumbs/skeleton.out"))
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("--weights"), "{stderr}");
}
