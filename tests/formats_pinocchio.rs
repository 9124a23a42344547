//! Pinocchio's files: the real fitted skeleton, weights and joint map, and the writers.
//! Facts come from docs/formats.md (the Pinocchio sections) and ../shared/data/README.md.

mod common;

use std::path::Path;

use glam::DVec3;
use marionette::formats::{
    Attachment, FittedSkeleton, InputJoint, JointMap, parse_input_skeleton, write_attachment,
    write_fitted_skeleton, write_input_skeleton,
};

#[test]
fn real_skeleton_out_has_29_joints_rooted_at_0() {
    let dir = require_shared_data!();
    let skeleton =
        FittedSkeleton::load(&dir.join("pinocchio/cmu02_nothumbs/skeleton.out")).unwrap();
    assert_eq!(skeleton.joints.len(), 29);
    assert_eq!(skeleton.joints[0].parent, None);
    // Line 1: `0 0.0169375 0.0238948 0.00568293 -1`; line 18: `17 0.151525 0.461434 -0.0132802 13`.
    assert_eq!(
        skeleton.joints[0].position,
        DVec3::new(0.0169375, 0.0238948, 0.00568293)
    );
    assert_eq!(skeleton.joints[17].parent, Some(13));
    for (i, joint) in skeleton.joints.iter().enumerate().skip(1) {
        assert!(joint.parent.unwrap() < i);
    }
}

#[test]
fn real_attachment_has_7201_rows_of_28_weights() {
    let dir = require_shared_data!();
    let weights =
        Attachment::load(&dir.join("pinocchio/cmu02_nothumbs/attachment.out"), 29).unwrap();
    assert_eq!(weights.bones, 28);
    assert_eq!(weights.rows(), 7201);
    // Line 1: `0 0 0.9682 0.0314 0.0005 0 ...`.
    assert_eq!(&weights.row(0)[..5], &[0.0, 0.0, 0.9682, 0.0314, 0.0005]);
    // docs/formats.md, `attachment.out`: rows sum to 1 +- 0.0005, or are all zero.
    for r in 0..weights.rows() {
        let sum: f64 = weights.row(r).iter().sum();
        assert!(
            sum == 0.0 || (sum - 1.0).abs() <= 0.0005 + 1e-9,
            "row {r}: {sum}"
        );
    }
}

#[test]
fn written_attachment_is_byte_identical_to_pinocchios() {
    let dir = require_shared_data!();
    let path = dir.join("pinocchio/cmu02_nothumbs/attachment.out");
    let weights = Attachment::load(&path, 29).unwrap();
    let original = std::fs::read_to_string(&path).unwrap();
    assert!(write_attachment(&weights.weights, weights.bones) == original);
}

#[test]
fn real_joint_map_starts_at_root_and_follows_the_asf_ids() {
    let dir = require_shared_data!();
    let map = JointMap::load(&dir.join("pinocchio/cmu02_nothumbs/joint_names.txt")).unwrap();
    assert_eq!(map.entries.len(), 29);
    let root = &map.entries[0];
    assert_eq!(
        (
            root.joint,
            root.bone_name.as_str(),
            root.bone_id,
            root.parent
        ),
        (0, "root", Some(0), None)
    );
    // `23 rclavicle 24 13`: the thumb (id 23) was dropped.
    let e = &map.entries[23];
    assert_eq!(
        (e.bone_name.as_str(), e.bone_id, e.parent),
        ("rclavicle", Some(24), Some(13))
    );
    let again = JointMap::parse(&map.write(), Path::new("written")).unwrap();
    assert_eq!(again, map);
}

#[test]
fn real_input_skeleton_reads_and_writes_back() {
    let dir = require_shared_data!();
    let path = dir.join("pinocchio/cmu02_nothumbs/skeleton_in.txt");
    let text = std::fs::read_to_string(&path).unwrap();
    let joints = parse_input_skeleton(&text, &path).unwrap();
    assert_eq!(
        joints.len(),
        29,
        "data README: 29 joints without the thumbs"
    );
    assert_eq!(joints[0].parent, None);
    let again = parse_input_skeleton(&write_input_skeleton(&joints), &path).unwrap();
    assert_eq!(again, joints);
}

#[test]
fn input_skeleton_writer_names_parents_and_marks_the_root() {
    let joints = vec![
        InputJoint {
            name: "hips".into(),
            position: DVec3::new(0.5, 0.5, 0.5),
            parent: None,
        },
        InputJoint {
            name: "knee".into(),
            position: DVec3::new(0.5, 0.25, 0.5),
            parent: Some(0),
        },
    ];
    assert_eq!(
        write_input_skeleton(&joints),
        "hips 0.5 0.5 0.5 -1\nknee 0.5 0.25 0.5 hips\n"
    );
}

#[test]
fn fitted_skeleton_writer_reads_back() {
    let dir = require_shared_data!();
    let path = dir.join("pinocchio/cmu02_nothumbs/skeleton.out");
    let skeleton = FittedSkeleton::load(&path).unwrap();
    let again = FittedSkeleton::parse(&write_fitted_skeleton(&skeleton.joints), &path).unwrap();
    assert_eq!(again, skeleton);
}
