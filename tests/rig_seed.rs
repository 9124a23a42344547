//! The seed adaptation (docs/math.md §4.2) on the shared Pinocchio rig: subject 02 fitted to sveta.

mod common;

use std::path::Path;

use glam::{DMat4, DVec3};
use marionette::formats::pinocchio::{FittedJoint, FittedSkeleton, JointMap};
use marionette::formats::{amc::Amc, asf::Asf};
use marionette::rig::{
    FrameRange, JointMapping, Motion, Retarget, Rig, RootMotion, RootPlacement, Skeleton,
};

fn skeleton_02(dir: &Path) -> (Asf, Skeleton) {
    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let skeleton = Skeleton::from_asf(&asf).unwrap();
    (asf, skeleton)
}

fn fitted(dir: &Path) -> FittedSkeleton {
    FittedSkeleton::load(&dir.join("pinocchio/cmu02_nothumbs/skeleton.out")).unwrap()
}

fn size(fitted: &FittedSkeleton) -> f64 {
    let (mut min, mut max) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for joint in &fitted.joints {
        min = min.min(joint.position);
        max = max.max(joint.position);
    }
    (max - min).length()
}

fn assert_rest_reproduces_fitted(rig: &Rig, mapping: &JointMapping, fitted: &FittedSkeleton) {
    let tolerance = 1e-6 * size(fitted);
    for (j, joint) in fitted.joints.iter().enumerate() {
        let got = rig.rest_pose().ends[mapping.bone_of_joint[j]];
        assert!(
            (got - joint.position).length() < tolerance,
            "joint {j}: {got:?} vs {:?}",
            joint.position
        );
    }
}

#[test]
fn seed_rest_pose_reproduces_skeleton_out_with_an_inferred_mapping() {
    let dir = require_shared_data!();
    let (_, skeleton) = skeleton_02(&dir);
    let fitted = fitted(&dir);
    let mapping = JointMapping::infer(&skeleton, &fitted).unwrap();
    let rig = Rig::adapt(&skeleton, &fitted, &mapping, Retarget::Seed).unwrap();
    assert_rest_reproduces_fitted(&rig, &mapping, &fitted);
}

#[test]
fn seed_rest_pose_reproduces_skeleton_out_with_the_joint_map() {
    let dir = require_shared_data!();
    let (_, skeleton) = skeleton_02(&dir);
    let fitted = fitted(&dir);
    let map_path = dir.join("pinocchio/cmu02_nothumbs/joint_names.txt");
    let map = JointMap::load(&map_path).unwrap();
    let mapping = JointMapping::from_joint_map(&skeleton, &fitted, &map, &map_path).unwrap();
    let rig = Rig::adapt(&skeleton, &fitted, &mapping, Retarget::Seed).unwrap();
    assert_rest_reproduces_fitted(&rig, &mapping, &fitted);
}

#[test]
fn the_inferred_mapping_is_the_one_in_joint_names_txt() {
    let dir = require_shared_data!();
    let (_, skeleton) = skeleton_02(&dir);
    let fitted = fitted(&dir);
    let map = JointMap::load(&dir.join("pinocchio/cmu02_nothumbs/joint_names.txt")).unwrap();
    let inferred = JointMapping::infer(&skeleton, &fitted).unwrap();
    let names: Vec<&str> = inferred
        .bone_of_joint
        .iter()
        .map(|&k| skeleton.bones[k].name.as_str())
        .collect();
    let expected: Vec<&str> = map.entries.iter().map(|e| e.bone_name.as_str()).collect();
    assert_eq!(names, expected);
    let dropped: Vec<&str> = inferred
        .dropped_bones()
        .iter()
        .map(|&k| skeleton.bones[k].name.as_str())
        .collect();
    assert_eq!(dropped, ["lthumb", "rthumb"]);
}

#[test]
fn seed_keeps_each_bone_direction_in_its_local_frame() {
    // C_new^T d_new = C_old^T d_old (docs/math.md §4.2), so the motion's local rotations keep
    // their meaning.
    let dir = require_shared_data!();
    let (_, skeleton) = skeleton_02(&dir);
    let fitted = fitted(&dir);
    let mapping = JointMapping::infer(&skeleton, &fitted).unwrap();
    let rig = Rig::adapt(&skeleton, &fitted, &mapping, Retarget::Seed).unwrap();
    for (k, old) in skeleton.bones.iter().enumerate().skip(1) {
        if mapping.joint_of_bone[k].is_none() {
            continue;
        }
        let new = &rig.skeleton().bones[k];
        let local_old = old.axis.conjugate() * old.direction;
        let local_new = new.axis.conjugate() * new.direction;
        assert!((local_old - local_new).length() < 1e-12, "{}", old.name);
        // And the new direction is the fitted one.
        let j = mapping.joint_of_bone[k].unwrap();
        let p = fitted.joints[fitted.joints[j].parent.unwrap()].position;
        let fitted_direction = (fitted.joints[j].position - p).normalize();
        assert!(
            (new.direction - fitted_direction).length() < 1e-12,
            "{}",
            old.name
        );
    }
}

#[test]
fn dropped_thumbs_keep_direction_and_follow_their_wrists_scaled_by_s() {
    let dir = require_shared_data!();
    let (_, skeleton) = skeleton_02(&dir);
    let fitted = fitted(&dir);
    let mapping = JointMapping::infer(&skeleton, &fitted).unwrap();
    let rig = Rig::adapt(&skeleton, &fitted, &mapping, Retarget::Seed).unwrap();
    // s by hand: summed fitted bone lengths over summed ASF lengths of the 28 mapped bones
    // (eq. (10)), which the dropped thumbs scale by; the root travels by the same sum over the
    // two legs' bones alone (eq. (10a)).
    let legs = ["hipjoint", "femur", "tibia", "foot", "toes"];
    let (mut fit, mut asf, mut fit_legs, mut asf_legs) = (0.0, 0.0, 0.0, 0.0);
    for (j, joint) in fitted.joints.iter().enumerate().skip(1) {
        let parent = fitted.joints[joint.parent.unwrap()].position;
        let bone = &skeleton.bones[mapping.bone_of_joint[j]];
        fit += (joint.position - parent).length();
        asf += bone.length;
        if legs
            .iter()
            .any(|l| bone.name == format!("l{l}") || bone.name == format!("r{l}"))
        {
            fit_legs += (joint.position - parent).length();
            asf_legs += bone.length;
        }
    }
    assert!((rig.scale() - fit_legs / asf_legs).abs() < 1e-12);
    assert!(
        (fit_legs / asf_legs - fit / asf).abs() > 1e-4,
        "the two sums agree here"
    );
    for (thumb, wrist) in [("lthumb", "lwrist"), ("rthumb", "rwrist")] {
        let k = skeleton.bone_index(thumb).unwrap();
        let bone = &rig.skeleton().bones[k];
        assert_eq!(bone.direction, skeleton.bones[k].direction);
        assert_eq!(bone.axis, skeleton.bones[k].axis);
        assert!((bone.length - skeleton.bones[k].length * fit / asf).abs() < 1e-12);
        let w = skeleton.bone_index(wrist).unwrap();
        assert_eq!(rig.rest_pose().starts[k], rig.rest_pose().ends[w]);
    }
}

#[test]
fn adapting_to_the_asf_own_rest_joints_changes_nothing() {
    // Fitted = the ASF's own rest joints: A = I for every bone and s = 1, so every frame of
    // 02_01 must pose exactly as the unadapted skeleton (same root placement).
    let dir = require_shared_data!();
    let (asf, skeleton) = skeleton_02(&dir);
    let amc = Amc::load(&dir.join("mocap/02_01.amc"), &asf).unwrap();
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL).unwrap();
    let own = FittedSkeleton {
        path: "own_rest.out".into(),
        joints: skeleton
            .rest_joints()
            .iter()
            .zip(&skeleton.bones)
            .map(|(p, bone)| FittedJoint {
                position: *p,
                parent: bone.parent,
            })
            .collect(),
    };
    let adapted = Rig::adapt(
        &skeleton,
        &own,
        &JointMapping::identity(skeleton.len()),
        Retarget::Seed,
    )
    .unwrap();
    let plain = Rig::unadapted(&skeleton);
    assert!((adapted.scale() - 1.0).abs() < 1e-12);
    let root = RootPlacement::new(&plain, &motion, RootMotion::Full);
    let extent = size(&own);
    let (mut local, mut a, mut b) = (motion.new_local_pose(), plain.new_pose(), plain.new_pose());
    let mut sa = vec![DMat4::ZERO; skeleton.len()];
    let mut sb = sa.clone();
    assert_eq!(motion.len(), 343);
    for i in 0..motion.len() {
        motion.frame(i, &mut local);
        adapted.pose(&local, &root, &mut a);
        plain.pose(&local, &root, &mut b);
        for k in 0..skeleton.len() {
            assert!(
                (a.ends[k] - b.ends[k]).length() <= 1e-9 * extent,
                "frame {} bone {k}",
                local.frame
            );
        }
        adapted.skinning_matrices(&a, &mut sa);
        plain.skinning_matrices(&b, &mut sb);
        for (x, y) in sa.iter().zip(&sb) {
            assert!(x.abs_diff_eq(*y, 1e-9 * extent), "frame {}", local.frame);
        }
    }
}

#[test]
fn the_adapted_root_starts_on_the_mesh_and_the_capture_floor_meets_the_feet() {
    let dir = require_shared_data!();
    let (asf, skeleton) = skeleton_02(&dir);
    let amc = Amc::load(&dir.join("mocap/02_01.amc"), &asf).unwrap();
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL).unwrap();
    let fitted = fitted(&dir);
    let mapping = JointMapping::infer(&skeleton, &fitted).unwrap();
    let rig = Rig::adapt(&skeleton, &fitted, &mapping, Retarget::Seed).unwrap();
    let root = RootPlacement::new(&rig, &motion, RootMotion::Full);
    let mut local = motion.new_local_pose();
    let mut pose = rig.new_pose();
    motion.frame(0, &mut local);
    rig.pose(&local, &root, &mut pose);
    let p0 = fitted.joints[0].position;
    // x and z start at P[0]; the height is P[0].y + s (r_y(first) - h).
    assert!((pose.ends[0].x - p0.x).abs() < 1e-12 && (pose.ends[0].z - p0.z).abs() < 1e-12);
    let rest = skeleton.rest_joints();
    let h = -rest.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    let r_y = amc.frames[0].root[1];
    assert!((pose.ends[0].y - (p0.y + rig.scale() * (r_y - h))).abs() < 1e-12);
    assert!((root.floor_height() - (p0.y - rig.scale() * h)).abs() < 1e-12);
    // In place: x and z stay at P[0] on every frame.
    let in_place = RootPlacement::new(&rig, &motion, RootMotion::InPlace);
    motion.frame(motion.len() - 1, &mut local);
    rig.pose(&local, &in_place, &mut pose);
    assert!((pose.ends[0].x - p0.x).abs() < 1e-12 && (pose.ends[0].z - p0.z).abs() < 1e-12);
}
