//! `--up` past `rig`: a Z-up mesh and its rig, as `rig --up z` writes them (in the file's own
//! axes), animate, skin and render as the same character standing +Y up (docs/rigging.md,
//! "Orientation"). The reference is the +Y-up route on the same data, and the invariant is
//! that the turn is exact (it only swaps and negates coordinates), so the two agree to the
//! last bit or nearly.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::run_ok;

use glam::DVec3;
use marionette::fit::orient::{Axis, Up};
use marionette::formats::obj::{ObjMesh, write_obj};
use marionette::formats::pinocchio::FittedSkeleton;

fn marionette() -> Command {
    Command::new(env!("CARGO_BIN_EXE_marionette"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("render_up")
        .join(name);
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The posed OBJ `z` (written with `--up z`) is the posed OBJ `y` turned Z-up: every vertex
/// within 1e-9 of sveta's height (1.83 units).
fn assert_turned(y: &Path, z: &Path) {
    assert_turned_by(y, z, Up::Z);
}

/// The posed OBJ `z` is the posed OBJ `y` turned by `up` (into a file standing so).
fn assert_turned_by(y: &Path, z: &Path, up: Up) {
    let (a, b) = (common::obj_positions(y), common::obj_positions(z));
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(&b)
        .map(|(&p, &q)| (up.from_y_up(p) - q).length())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9 * 1.83, "{}: {worst}", z.display());
}

/// sveta and Pinocchio's rig of her, both turned Z-up (head along +Z, front along -Y) into
/// `dir`: the mesh, skeleton.out and the unchanged attachment.out.
fn z_up_files(data: &Path, dir: &Path) -> [PathBuf; 3] {
    turned_files(data, dir, Up::Z)
}

/// The same turned to stand as `up` says (`--up`, `--front`).
fn turned_files(data: &Path, dir: &Path, up: Up) -> [PathBuf; 3] {
    let dir = dir.join(up.flags().replace([' ', '-'], "_"));
    std::fs::create_dir_all(&dir).unwrap();
    let obj = ObjMesh::load(&data.join("mesh/sveta.obj")).unwrap();
    let turned: Vec<DVec3> = obj.positions.iter().map(|&p| up.from_y_up(p)).collect();
    let mesh = dir.join("sveta_turned.obj");
    std::fs::write(&mesh, write_obj(&turned, &obj.triangles)).unwrap();
    let rig_dir = data.join("pinocchio/cmu02_nothumbs");
    let fitted = FittedSkeleton::load(&rig_dir.join("skeleton.out")).unwrap();
    let text: String = fitted
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let p = up.from_y_up(j.position);
            let parent = j.parent.map_or(-1, |p| p as i64);
            format!("{i} {} {} {} {parent}\n", p.x, p.y, p.z)
        })
        .collect();
    let rig = dir.join("skeleton.out");
    std::fs::write(&rig, text).unwrap();
    [mesh, rig, rig_dir.join("attachment.out")]
}

/// `SUBCOMMAND --mesh --rig --weights --asf --amc` on `files` (mesh, rig, weights).
fn on(subcommand: &str, data: &Path, files: &[PathBuf; 3]) -> Command {
    let mut cmd = marionette();
    cmd.arg(subcommand)
        .arg("--mesh")
        .arg(&files[0])
        .arg("--rig")
        .arg(&files[1])
        .arg("--weights")
        .arg(&files[2])
        .arg("--asf")
        .arg(data.join("mocap/02.asf"))
        .arg("--amc")
        .arg(data.join("mocap/02_01.amc"));
    cmd
}

/// `skin --frame FRAME EXTRA --out OUT` on `files` (mesh, rig, weights), which must succeed.
fn skin_frame(data: &Path, files: &[PathBuf; 3], frame: &str, extra: &[&str], out: &Path) {
    run_ok(
        on("skin", data, files)
            .args(["--frame", frame])
            .args(extra)
            .arg("--out")
            .arg(out),
    );
}

fn standing(data: &Path) -> [PathBuf; 3] {
    let rig = data.join("pinocchio/cmu02_nothumbs");
    [
        data.join("mesh/sveta.obj"),
        rig.join("skeleton.out"),
        rig.join("attachment.out"),
    ]
}

/// `skin --up z` on the Z-up files writes, in the file's own axes, the +Y-up skin turned:
/// every vertex within 1e-9 of the height, at the rest frame and mid-walk.
#[test]
fn skin_with_up_z_is_the_standing_skin_turned() {
    let data = require_shared_data!();
    let dir = scratch("skin");
    let lying = z_up_files(&data, &dir);
    for frame in ["1", "60"] {
        let (a, b) = (
            dir.join(format!("y{frame}.obj")),
            dir.join(format!("z{frame}.obj")),
        );
        skin_frame(&data, &standing(&data), frame, &[], &a);
        skin_frame(&data, &lying, frame, &["--up", "z"], &b);
        assert_turned(&a, &b);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `skin --front` (with and without `--up`) on sveta turned to face -Z, or Z-up facing +X,
/// or +X-up facing +Y: the standing skin turned, as for `--up` alone; `--front` along the up
/// axis is refused naming both.
#[test]
fn skin_with_front_is_the_standing_skin_turned() {
    let data = require_shared_data!();
    let dir = scratch("front");
    let a = dir.join("standing.obj");
    skin_frame(&data, &standing(&data), "60", &[], &a);
    for up in [
        Up::Y.facing(Axis::NegZ).unwrap(),
        Up::Z.facing(Axis::X).unwrap(),
        Up::X.facing(Axis::Y).unwrap(),
    ] {
        let files = turned_files(&data, &dir, up);
        let b = files[0].with_extension("posed.obj");
        let flags = up.flags();
        let flags: Vec<&str> = flags.split_whitespace().collect();
        skin_frame(&data, &files, "60", &flags, &b);
        assert_turned_by(&a, &b, up);
    }
    let output = on("skin", &data, &standing(&data))
        .args(["--frame", "60", "--up", "z", "--front", "-z", "--out"])
        .arg(dir.join("refused.obj"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(stderr.contains("--front -z lies along --up z"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `render --up z` on the Z-up files draws the +Y-up frames under validation; without `--up`
/// the same files draw and warn that the mesh stands along z, naming the flag.
#[test]
fn render_with_up_z_draws_the_standing_frames() {
    let data = require_shared_data!();
    let dir = scratch("render");
    let lying = z_up_files(&data, &dir);
    let render = |files: &[PathBuf; 3], out: &str, extra: &[&str]| {
        let output = run_ok(
            on("render", &data, files)
                .args(["--frames", "40..48", "--size", "160x120", "--validate"])
                .arg("--out")
                .arg(dir.join(out))
                .args(extra),
        );
        String::from_utf8_lossy(&output.stderr).into_owned()
    };
    let log = render(&standing(&data), "y", &[]);
    assert!(log.contains("validation: 0 message(s)"), "{log}");
    let log = render(&lying, "z", &["--up", "z"]);
    assert!(log.contains("validation: 0 message(s)"), "{log}");
    assert!(!log.contains("seems to stand along"), "{log}");
    for k in 0..2 {
        let name = format!("frame_{k:05}.png");
        let a = image::open(dir.join("y").join(&name)).unwrap().to_rgba8();
        let b = image::open(dir.join("z").join(&name)).unwrap().to_rgba8();
        assert_eq!(a.dimensions(), b.dimensions());
        // Smooth normals summed in another order may round apart in their last bit.
        let differing = a
            .pixels()
            .zip(b.pixels())
            .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 2))
            .count();
        assert!(
            differing * 1000 <= a.len() / 4,
            "{name}: {differing} pixels differ"
        );
    }
    let log = render(&lying, "lying", &[]);
    assert!(
        log.contains("the mesh seems to stand along z, not +Y") && log.contains("--up z"),
        "{log}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Without rig files, `skin --up z` rigs the Z-up mesh as `rig --up z` would and gives the
/// standing mesh's auto-rigged skin, turned; the hint to run `rig` carries `--up z`.
#[test]
fn the_auto_rig_path_takes_up_too() {
    let data = require_shared_data!();
    let dir = scratch("auto");
    let lying = z_up_files(&data, &dir);
    let skin = |mesh: &Path, out: &Path, extra: &[&str]| {
        let output = run_ok(
            marionette()
                .arg("skin")
                .arg("--mesh")
                .arg(mesh)
                .arg("--asf")
                .arg(data.join("mocap/02.asf"))
                .arg("--amc")
                .arg(data.join("mocap/02_01.amc"))
                .args(["--frame", "60"])
                .arg("--out")
                .arg(out)
                .args(extra),
        );
        String::from_utf8_lossy(&output.stderr).into_owned()
    };
    let (a, b) = (dir.join("y.obj"), dir.join("z.obj"));
    skin(&standing(&data)[0], &a, &[]);
    let log = skin(&lying[0], &b, &["--up", "z"]);
    assert!(log.contains("--up z --out DIR"), "{log}");
    assert_turned(&a, &b);
    std::fs::remove_dir_all(&dir).ok();
}

/// `pose --rig --up z` prints the standing rig's joints (in the turned, +Y-up frame); `--up`
/// with `--gltf` is refused, glTF being +Y up by its specification.
#[test]
fn pose_takes_up_and_gltf_refuses_it() {
    let data = require_shared_data!();
    let dir = scratch("pose");
    let lying = z_up_files(&data, &dir);
    let pose = |rig: &Path, extra: &[&str]| {
        let output = run_ok(
            marionette()
                .arg("pose")
                .arg("--asf")
                .arg(data.join("mocap/02.asf"))
                .arg("--amc")
                .arg(data.join("mocap/02_01.amc"))
                .args(["--frames", "30..32"])
                .arg("--rig")
                .arg(rig)
                .args(extra),
        );
        output.stdout
    };
    assert_eq!(
        pose(&standing(&data)[1], &[]),
        pose(&lying[1], &["--up", "z"])
    );
    let output = marionette()
        .arg("render")
        .arg("--gltf")
        .arg(data.join("gltf/CesiumMan_with_light.glb"))
        .args(["--up", "z", "--out"])
        .arg(dir.join("gltf"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(
        stderr.contains("--up/--front") && stderr.contains("glTF"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
