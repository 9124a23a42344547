//! ASF reading: the real CMU skeletons, line endings, and the writer's round trip.
//! Facts come from docs/formats.md ("ASF", "CMU's skeletons") and ../shared/data/README.md.

mod common;

use std::path::Path;

use glam::DVec3;
use marionette::formats::{AngleUnit, Asf, AsfBone, Axis, Dof, write_asf};

fn load(dir: &Path, name: &str) -> Asf {
    let path = dir.join("mocap").join(name);
    Asf::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_real_asf_parses() {
    let dir = require_shared_data!();
    for name in ["02.asf", "07.asf", "09.asf", "131.asf"] {
        let asf = load(&dir, name);
        assert_eq!(asf.bones.len(), 30, "{name}: CMU skeletons have 30 bones");
        assert!(asf.warnings.is_empty(), "{name}: {:?}", asf.warnings);
    }
}

#[test]
fn cmu_02_has_30_bones_plus_the_root_in_bonedata_order() {
    let dir = require_shared_data!();
    let asf = load(&dir, "02.asf");
    assert_eq!(asf.bones.len(), 30);
    assert_eq!(asf.bones[0].name, "lhipjoint");
    assert_eq!(asf.bones[29].name, "rthumb");
    assert_eq!(asf.bones[0].id, Some(1));
    assert_eq!(asf.units.angle, AngleUnit::Degrees);
    assert_eq!(asf.units.length, 0.45);
    assert_eq!(
        asf.root.order,
        vec![Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz]
    );
    assert_eq!(asf.root.axis, [Axis::X, Axis::Y, Axis::Z]);
}

#[test]
fn cmu_02_lfemur_direction_axis_and_dofs() {
    let dir = require_shared_data!();
    let asf = load(&dir, "02.asf");
    let lfemur = &asf.bones[asf.bone_index("lfemur").unwrap()];
    assert!((lfemur.direction - DVec3::new(0.34202, -0.939693, 0.0)).length() < 1e-5);
    assert_eq!(lfemur.dofs, vec![Dof::Rx, Dof::Ry, Dof::Rz]);
    assert_eq!(lfemur.length, 7.59371);
    // `axis 0 0 20 XYZ`: 20 degrees about z.
    assert!((lfemur.axis - DVec3::new(0.0, 0.0, 20f64.to_radians())).length() < 1e-12);
    assert_eq!(lfemur.axis_order, [Axis::X, Axis::Y, Axis::Z]);
    // `limits (-160.0 20.0) (-70.0 70.0) (-60.0 70.0)`, in radians.
    let expected = [(-160.0, 20.0), (-70.0, 70.0), (-60.0, 70.0)];
    assert_eq!(lfemur.limits.len(), 3);
    for ((lo, hi), (elo, ehi)) in lfemur.limits.iter().zip(expected) {
        assert!((lo - f64::to_radians(elo)).abs() < 1e-12);
        assert!((hi - f64::to_radians(ehi)).abs() < 1e-12);
    }
}

#[test]
fn cmu_02_lfoot_has_rx_rz_and_lhipjoint_no_dof() {
    let dir = require_shared_data!();
    let asf = load(&dir, "02.asf");
    let lfoot = &asf.bones[asf.bone_index("lfoot").unwrap()];
    assert_eq!(lfoot.dofs, vec![Dof::Rx, Dof::Rz]);
    let lhipjoint = &asf.bones[asf.bone_index("lhipjoint").unwrap()];
    assert!(lhipjoint.dofs.is_empty());
    assert!(lhipjoint.limits.is_empty());
    assert_eq!(lhipjoint.length, 2.52691);
}

#[test]
fn cmu_02_hierarchy_keeps_children_in_file_order() {
    let dir = require_shared_data!();
    let asf = load(&dir, "02.asf");
    let names = |list: &[usize]| -> Vec<String> {
        list.iter().map(|&i| asf.bones[i].name.clone()).collect()
    };
    assert_eq!(
        names(&asf.root_children),
        ["lhipjoint", "rhipjoint", "lowerback"]
    );
    let thorax = &asf.bones[asf.bone_index("thorax").unwrap()];
    assert_eq!(
        names(&thorax.children),
        ["lowerneck", "lclavicle", "rclavicle"]
    );
    let lwrist = &asf.bones[asf.bone_index("lwrist").unwrap()];
    assert_eq!(names(&lwrist.children), ["lhand", "lthumb"]);
    let lfemur = asf.bone_index("lfemur").unwrap();
    assert_eq!(asf.bones[lfemur].parent, asf.bone_index("lhipjoint"));
    assert_eq!(asf.bones[asf.bone_index("lhipjoint").unwrap()].parent, None);
    // CMU lists parents before children, so the topological order is bonedata order.
    assert_eq!(asf.topological_order(), (0..30).collect::<Vec<_>>());
}

#[test]
fn crlf_and_lf_parse_to_identical_values() {
    let dir = require_shared_data!();
    let path = dir.join("mocap/02.asf");
    let crlf = std::fs::read_to_string(&path).unwrap();
    assert!(crlf.contains("\r\n"), "the data README says 02.asf is CRLF");
    let lf = crlf.replace("\r\n", "\n");
    let a = Asf::parse(&crlf, &path).unwrap();
    let b = Asf::parse(&lf, &path).unwrap();
    assert_eq!(a, b);
}

#[test]
fn written_asf_gives_angles_as_the_file_did() {
    let dir = require_shared_data!();
    let asf = load(&dir, "02.asf");
    let written = write_asf(&asf);
    // 02.asf's lowerback: `limits (-20.0 45.0)` then `(-30.0 30.0)` and `(-30.0 30.0)`; the
    // round trip through radians must not print them as -19.999999999999996 and the like.
    assert!(written.contains("limits (-20 45)"), "{written}");
    assert!(!written.contains("99999999"), "{written}");
    assert!(!written.contains("00000000"), "{written}");
}

#[test]
fn written_asf_reads_back_to_the_same_skeleton() {
    let dir = require_shared_data!();
    let asf = load(&dir, "02.asf");
    let again = Asf::parse(&write_asf(&asf), &asf.path).unwrap();
    assert_eq!(again.bones.len(), asf.bones.len());
    assert_eq!(again.root_children, asf.root_children);
    for (a, b) in asf.bones.iter().zip(&again.bones) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.id, b.id);
        assert_eq!(a.dofs, b.dofs);
        assert_eq!(a.parent, b.parent);
        assert_eq!(a.children, b.children);
        assert!((a.direction - b.direction).length() < 1e-15);
        assert!((a.axis - b.axis).length() < 1e-12);
        assert_eq!(a.length, b.length);
        for (x, y) in a.limits.iter().zip(&b.limits) {
            assert!((x.0 - y.0).abs() < 1e-12 && (x.1 - y.1).abs() < 1e-12);
        }
    }
}

#[test]
fn topological_order_puts_parents_first_when_bonedata_does_not() {
    // `knee` is defined before its parent `hip`.
    let text = "\
:units
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
:bonedata
  begin
    name knee
    direction 0 -1 0
    length 3
    axis 0 0 0 XYZ
    dof rx
  end
  begin
    name hip
    direction 0 -1 0
    length 2
    axis 0 0 0 XYZ
  end
:hierarchy
  begin
    root hip
    hip knee
  end
";
    let asf = Asf::parse(text, Path::new("t.asf")).unwrap();
    assert_eq!(asf.bones[0].parent, Some(1));
    assert_eq!(asf.topological_order(), vec![1, 0]);
    let again = Asf::parse(&write_asf(&asf), Path::new("t.asf")).unwrap();
    let without_lines = |asf: &Asf| -> Vec<_> {
        asf.bones
            .iter()
            .cloned()
            .map(|b| AsfBone { line: 0, ..b })
            .collect()
    };
    assert_eq!(without_lines(&again), without_lines(&asf));
}
