//! `marionette weights` end to end: the file it writes, and its errors.

mod common;

use glam::DVec3;
use marionette::formats::{Attachment, FittedSkeleton, ObjMesh, write_obj};
use std::path::PathBuf;
use std::process::Command;

/// A scratch folder of this test process, removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("marionette-weights-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn weights_command_writes_pinocchio_format_for_sveta() {
    let dir = require_shared_data!();
    let mesh = ObjMesh::load(&dir.join("mesh/sveta.obj")).unwrap();
    let rig = FittedSkeleton::load(&dir.join("pinocchio/cmu02_nothumbs/skeleton.out")).unwrap();
    let scratch = Scratch::new("sveta");
    let out = scratch.0.join("attachment.out");
    let run = Command::new(env!("CARGO_BIN_EXE_marionette"))
        .arg("-v")
        .arg("weights")
        .arg("--mesh")
        .arg(dir.join("mesh/sveta.obj"))
        .arg("--rig")
        .arg(dir.join("pinocchio/cmu02_nothumbs/skeleton.out"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    for phase in ["laplacian", "visibility", "factorisation", "solves"] {
        assert!(stderr.contains(phase), "-v should time {phase}: {stderr}");
    }
    let text = std::fs::read_to_string(&out).unwrap();
    // docs/formats.md, `attachment.out`: one line per vertex, 28 weights each, every line ending in
    // a space.
    assert_eq!(text.lines().count(), 7201);
    for line in text.lines() {
        assert!(line.ends_with(' '));
        assert_eq!(line.split_whitespace().count(), 28);
    }
    let read_back = Attachment::load(&out, rig.joints.len()).unwrap();
    read_back.check_against(&mesh).unwrap();
    // Pinocchio's own weights for the same rig: the dominant bone mostly agrees (issue 8).
    let reference = Attachment::load(
        &dir.join("pinocchio/cmu02_nothumbs/attachment.out"),
        rig.joints.len(),
    )
    .unwrap();
    let dominant = |row: &[f64]| (0..row.len()).fold(0, |m, b| if row[b] > row[m] { b } else { m });
    let agree = (0..reference.rows())
        .filter(|&r| dominant(read_back.row(r)) == dominant(reference.row(r)))
        .count();
    assert!(agree as f64 >= 0.9 * reference.rows() as f64);
}

#[test]
fn weights_command_names_the_mesh_when_it_is_open() {
    let scratch = Scratch::new("open");
    // A tetrahedron without its last face, and a two-joint rig inside it.
    let positions = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
    let mesh = scratch.0.join("open.obj");
    std::fs::write(
        &mesh,
        write_obj(&positions, &[[0, 2, 1], [0, 1, 3], [1, 2, 3]]),
    )
    .unwrap();
    let rig = scratch.0.join("skeleton.out");
    std::fs::write(&rig, "0 0.1 0.1 0.1 -1\n1 0.2 0.2 0.2 0\n").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_marionette"))
        .arg("weights")
        .arg("--mesh")
        .arg(&mesh)
        .arg("--rig")
        .arg(&rig)
        .arg("--out")
        .arg(scratch.0.join("attachment.out"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(stderr.contains("open.obj"), "{stderr}");
    assert!(stderr.contains("the mesh is open"), "{stderr}");
    assert!(!scratch.0.join("attachment.out").exists());
}
