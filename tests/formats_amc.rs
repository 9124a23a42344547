//! AMC reading against the real CMU files, line endings, and the writer's round trip.
//! Facts come from docs/formats.md ("AMC") and ../shared/data/README.md.

mod common;

use marionette::formats::{Amc, AngleUnit, Asf, write_amc};

#[test]
fn every_real_amc_parses_against_its_asf() {
    let dir = require_shared_data!();
    let pairs = [
        ("02.asf", "02_01.amc", 343),
        ("02.asf", "02_03.amc", 173),
        ("02.asf", "02_04.amc", 483),
        ("07.asf", "07_05.amc", 517),
        ("09.asf", "09_06.amc", 0),
        ("131.asf", "131_04.amc", 0),
    ];
    for (asf_name, amc_name, frames) in pairs {
        let asf = Asf::load(&dir.join("mocap").join(asf_name)).unwrap();
        let amc =
            Amc::load(&dir.join("mocap").join(amc_name), &asf).unwrap_or_else(|e| panic!("{e}"));
        if frames > 0 {
            assert_eq!(amc.frames.len(), frames, "{amc_name} (data README)");
        }
        assert!(amc.warnings.is_empty(), "{amc_name}: {:?}", amc.warnings);
        assert_eq!(amc.angle, AngleUnit::Degrees);
    }
}

#[test]
fn cmu_02_01_has_343_frames_of_root_plus_28_bones() {
    let dir = require_shared_data!();
    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let amc = Amc::load(&dir.join("mocap/02_01.amc"), &asf).unwrap();
    assert_eq!(amc.frames.len(), 343);
    // 30 bones, of which lhipjoint and rhipjoint have no dof: 28 carry values.
    let with_values = asf.bones.iter().filter(|b| !b.dofs.is_empty()).count();
    assert_eq!(with_values, 28);
    for (i, frame) in amc.frames.iter().enumerate() {
        assert_eq!(frame.number, i as u64 + 1, "CMU numbers frames from 1");
        assert_eq!(frame.bones.len(), 30);
        for (bone, values) in asf.bones.iter().zip(&frame.bones) {
            assert_eq!(values.len(), bone.dofs.len());
        }
    }
}

#[test]
fn cmu_02_01_first_frame_values_in_radians() {
    let dir = require_shared_data!();
    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let amc = Amc::load(&dir.join("mocap/02_01.amc"), &asf).unwrap();
    let first = &amc.frames[0];
    assert_eq!(first.line, 4);
    // Line 5: `root 10.4194 16.7048 -30.1003 -2.48972 -9.82194 -3.00914` (TX TY TZ RX RY RZ).
    let expected = [
        10.4194,
        16.7048,
        -30.1003,
        f64::to_radians(-2.48972),
        f64::to_radians(-9.82194),
        f64::to_radians(-3.00914),
    ];
    for (a, b) in first.root.iter().zip(expected) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    // `lfoot -12.1104 13.478` (dof rx rz).
    let lfoot = &first.bones[asf.bone_index("lfoot").unwrap()];
    assert!((lfoot[0] - f64::to_radians(-12.1104)).abs() < 1e-12);
    assert!((lfoot[1] - f64::to_radians(13.478)).abs() < 1e-12);
    assert!(first.bones[asf.bone_index("lhipjoint").unwrap()].is_empty());
}

#[test]
fn crlf_and_lf_parse_to_identical_values() {
    let dir = require_shared_data!();
    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let path = dir.join("mocap/02_01.amc");
    let crlf = std::fs::read_to_string(&path).unwrap();
    assert!(
        crlf.contains("\r\n"),
        "the data README says 02_01.amc is CRLF"
    );
    let lf = crlf.replace("\r\n", "\n");
    assert_eq!(
        Amc::parse(&crlf, &path, &asf).unwrap(),
        Amc::parse(&lf, &path, &asf).unwrap()
    );
}

#[test]
fn written_amc_reads_back_to_the_same_motion() {
    let dir = require_shared_data!();
    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let amc = Amc::load(&dir.join("mocap/02_01.amc"), &asf).unwrap();
    let again = Amc::parse(&write_amc(&amc, &asf), &amc.path, &asf).unwrap();
    assert_eq!(again.frames.len(), amc.frames.len());
    for (a, b) in amc.frames.iter().zip(&again.frames) {
        assert_eq!(a.number, b.number);
        for (x, y) in a.root.iter().zip(&b.root) {
            assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0));
        }
        for (va, vb) in a.bones.iter().zip(&b.bones) {
            assert_eq!(va.len(), vb.len());
            for (x, y) in va.iter().zip(vb) {
                assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0));
            }
        }
    }
}
