//! Dual quaternion skinning against LBS: the candy wrapper (measured from `skin` output), rigid
//! poses where the two must agree, and single-bone transforms against the matrix.

mod common;

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::{DMat4, DQuat, DVec3};
use marionette::skin::Influences;
use marionette::skin::{dqs, lbs};

const RADIUS: f64 = 0.25;
const RINGS: usize = 41; // x = 0, 0.05, ..., 2
const SEGMENTS: usize = 32;

/// A closed cylinder along +X from 0 to 2 (rings every 0.05, capped at both ends).
fn cylinder_obj() -> String {
    let mut obj = String::from("# two-bone test cylinder\n");
    for r in 0..RINGS {
        let x = r as f64 * 0.05;
        for s in 0..SEGMENTS {
            let a = 2.0 * PI * s as f64 / SEGMENTS as f64;
            writeln!(obj, "v {x} {} {}", RADIUS * a.cos(), RADIUS * a.sin()).unwrap();
        }
    }
    let (c0, c1) = (RINGS * SEGMENTS + 1, RINGS * SEGMENTS + 2);
    writeln!(obj, "v 0 0 0\nv 2 0 0").unwrap();
    let v = |r: usize, s: usize| r * SEGMENTS + s % SEGMENTS + 1;
    for r in 0..RINGS - 1 {
        for s in 0..SEGMENTS {
            // Outward, counter-clockwise seen from outside.
            writeln!(obj, "f {} {} {}", v(r, s), v(r, s + 1), v(r + 1, s + 1)).unwrap();
            writeln!(obj, "f {} {} {}", v(r, s), v(r + 1, s + 1), v(r + 1, s)).unwrap();
        }
    }
    for s in 0..SEGMENTS {
        writeln!(obj, "f {c0} {} {}", v(0, s + 1), v(0, s)).unwrap();
        writeln!(obj, "f {c1} {} {}", v(RINGS - 1, s), v(RINGS - 1, s + 1)).unwrap();
    }
    obj
}

/// Bone `upper` from x = 0 to 1, `lower` from 1 to 2; weights ramp from upper to lower between
/// x = 0.8 and 1.2, half and half at x = 1.
fn attachment(obj: &str) -> String {
    let mut out = String::new();
    for line in obj.lines().filter(|l| l.starts_with("v ")) {
        let x: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        let lower = ((x - 0.8) / 0.4).clamp(0.0, 1.0);
        writeln!(out, "{:.4} {:.4} ", 1.0 - lower, lower).unwrap();
    }
    out
}

const ASF: &str = "\
:version 1.10
:name cylinder
:units
  mass 1.0
  length 1.0
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name upper
     direction 1 0 0
     length 1
     axis 0 0 0 XYZ
     dof rx ry rz
  end
  begin
     id 2
     name lower
     direction 1 0 0
     length 1
     axis 0 0 0 XYZ
     dof rx ry rz
  end
:hierarchy
  begin
    root upper
    upper lower
  end
";

/// Frame 1 is the rest pose; frame 2 twists `lower` 180° about its own axis (x); frame 3 is
/// frame 2 stood upright (the root turned 90° about z), for the picture.
const AMC: &str = "\
:FULLY-SPECIFIED
:DEGREES
1
root 0 0 0 0 0 0
upper 0 0 0
lower 0 0 0
2
root 0 0 0 0 0 0
upper 0 0 0
lower 180 0 0
3
root 0 0 0 0 0 90
upper 0 0 0
lower 180 0 0
";

const SKELETON_OUT: &str = "0 0 0 0 -1\n1 1 0 0 0\n2 2 0 0 1\n";

fn write_rig(dir: &Path) {
    let obj = cylinder_obj();
    std::fs::write(dir.join("cylinder.obj"), &obj).unwrap();
    std::fs::write(dir.join("attachment.out"), attachment(&obj)).unwrap();
    std::fs::write(dir.join("cylinder.asf"), ASF).unwrap();
    std::fs::write(dir.join("twist.amc"), AMC).unwrap();
    std::fs::write(dir.join("skeleton.out"), SKELETON_OUT).unwrap();
}

/// Runs `marionette skin` and returns the posed `v` lines.
fn skin(dir: &Path, frame: u32, method: &str) -> Vec<DVec3> {
    let out = dir.join(format!("posed_{method}_{frame}.obj"));
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
        .arg("skin")
        .arg("--mesh")
        .arg(dir.join("cylinder.obj"))
        .arg("--weights")
        .arg(dir.join("attachment.out"))
        .arg("--rig")
        .arg(dir.join("skeleton.out"))
        .arg("--asf")
        .arg(dir.join("cylinder.asf"))
        .arg("--amc")
        .arg(dir.join("twist.amc"))
        .args(["--frame", &frame.to_string(), "--skinning", method, "--out"])
        .arg(&out)
        .output()
        .expect("run skin");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("v "))
        .map(|l| {
            let c: Vec<f64> = l
                .split_whitespace()
                .skip(1)
                .map(|t| t.parse().unwrap())
                .collect();
            DVec3::new(c[0], c[1], c[2])
        })
        .collect()
}

/// Mean distance from the x axis of the ring at x = 1 (the middle of the 50/50 band).
fn band_radius(points: &[DVec3]) -> f64 {
    let ring = 20; // x = 1.0
    let slice = &points[ring * SEGMENTS..(ring + 1) * SEGMENTS];
    slice
        .iter()
        .map(|p| (p.y * p.y + p.z * p.z).sqrt())
        .sum::<f64>()
        / SEGMENTS as f64
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn candy_wrapper_lbs_collapses_the_band_and_dqs_keeps_its_radius() {
    let dir = scratch("candy_wrapper");
    write_rig(&dir);
    let rest = skin(&dir, 1, "lbs");
    assert!(
        (band_radius(&rest) - RADIUS).abs() < 1e-5,
        "the rest pose leaves the band alone"
    );
    // LBS: half of p plus half of p turned 180° about x cancels y and z: radius ~ 0.
    let lbs_radius = band_radius(&skin(&dir, 2, "lbs"));
    assert!(
        lbs_radius < 0.01 * RADIUS,
        "LBS collapses the band: radius {lbs_radius}"
    );
    // DQS: the blend of two rigid motions is a rigid motion (a 90° turn at the band): radius kept.
    let dqs_radius = band_radius(&skin(&dir, 2, "dqs"));
    eprintln!("band radius at 180° twist: rest {RADIUS}, LBS {lbs_radius:.6}, DQS {dqs_radius:.6}");
    assert!(
        (dqs_radius - RADIUS).abs() <= 0.02 * RADIUS,
        "DQS keeps the band within 2% of the rest radius: {dqs_radius}"
    );
}

fn rigid(angle: f64, axis: DVec3, t: DVec3) -> DMat4 {
    DMat4::from_rotation_translation(DQuat::from_axis_angle(axis.normalize(), angle), t)
}

#[test]
fn for_a_rigid_pose_lbs_and_dqs_agree() {
    // Every bone with the same transform: both methods must give that transform, to 1e-6.
    let m = rigid(2.1, DVec3::new(0.3, -1.0, 0.5), DVec3::new(0.4, -2.0, 1.5));
    let palette = vec![m; 6];
    let dual = dqs::palette(&palette);
    let weights = [
        [0.4, 0.3, 0.2, 0.1],
        [0.25; 4],
        [0.7, 0.3, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ];
    for (i, w) in weights.iter().enumerate() {
        let inf = Influences {
            bones: [i as u16, 5, 2, 3],
            weights: *w,
        };
        for p in [
            DVec3::new(1.0, 2.0, 3.0),
            DVec3::new(-0.5, 0.1, 4.0),
            DVec3::ZERO,
        ] {
            let (a, b) = (
                lbs::skin_point(p, &inf, &palette),
                dqs::skin_point(p, &inf, &dual),
            );
            assert!(a.distance(b) < 1e-6, "{p}: LBS {a}, DQS {b}");
            assert!(a.distance(m.transform_point3(p)) < 1e-9);
        }
    }
}

#[test]
fn dqs_flips_antipodal_influences() {
    // q and -q are the same rotation; a palette entry on the other hemisphere must not cancel.
    let m = rigid(0.8, DVec3::Y, DVec3::new(0.0, 1.0, 0.0));
    let mut flipped = dqs::DualQuat::from_rigid(&m);
    flipped.real = -flipped.real;
    flipped.dual = -flipped.dual;
    let palette = [dqs::DualQuat::from_rigid(&m), flipped];
    let inf = Influences {
        bones: [0, 1, 0, 0],
        weights: [0.5, 0.5, 0.0, 0.0],
    };
    let p = DVec3::new(1.0, 0.0, 0.0);
    assert!(dqs::skin_point(p, &inf, &palette).distance(m.transform_point3(p)) < 1e-12);
}

#[test]
fn candy_wrapper_side_by_side_matches_its_reference() {
    // docs/math.md §9 shows this image: `render --compare lbs,dqs` of the upright twist.
    let dir = scratch("candy_wrapper_compare");
    write_rig(&dir);
    let out = dir.join("frames");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
        .current_dir(&dir)
        .args([
            "render",
            "--mesh",
            "cylinder.obj",
            "--weights",
            "attachment.out",
            "--rig",
            "skeleton.out",
            "--asf",
            "cylinder.asf",
            "--amc",
            "twist.amc",
            "--frames",
            "3..4",
            "--compare",
            "lbs,dqs",
            // The reference predates the shadow pass.
            "--shadows",
            "off",
            "--size",
            "256x256",
            "--quiet",
            "--validate",
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("run render");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let frame = image::open(out.join("frame_00000.png"))
        .expect("frame written")
        .to_rgba8();
    let driver = common::gpu::with_validated_context(
        marionette::gpu::Validation::On,
        "the driver string",
        |ctx| common::reference::driver_string(ctx.info()),
    );
    common::reference::assert_matches_reference(
        "candy_wrapper_lbs_dqs",
        &frame,
        &driver,
        common::reference::Tolerance::default(),
    );
}
