//! The absolute retarget method on the shared rig with the 02_01 walk, and the crossing that
//! the seed method shows on the same data (the reason `--retarget absolute` exists).

mod common;

use std::path::Path;

use marionette::formats::pinocchio::FittedSkeleton;
use marionette::formats::{amc::Amc, asf::Asf};
use marionette::rig::{
    FrameRange, GlobalPose, JointMapping, Motion, Retarget, Rig, RootMotion, RootPlacement,
    Skeleton,
};

struct Setup {
    skeleton: Skeleton,
    fitted: FittedSkeleton,
    mapping: JointMapping,
    motion: Motion,
}

fn setup(dir: &Path) -> Setup {
    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let amc = Amc::load(&dir.join("mocap/02_01.amc"), &asf).unwrap();
    let skeleton = Skeleton::from_asf(&asf).unwrap();
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL).unwrap();
    let fitted = FittedSkeleton::load(&dir.join("pinocchio/cmu02_nothumbs/skeleton.out")).unwrap();
    let mapping = JointMapping::infer(&skeleton, &fitted).unwrap();
    Setup {
        skeleton,
        fitted,
        mapping,
        motion,
    }
}

/// Calls `check(frame number, pose)` for every frame of the walk on `rig`.
fn each_frame(setup: &Setup, rig: &Rig, mut check: impl FnMut(f64, &GlobalPose)) {
    let root = RootPlacement::new(rig, &setup.motion, RootMotion::Full);
    let mut local = setup.motion.new_local_pose();
    let mut pose = rig.new_pose();
    for i in 0..setup.motion.len() {
        setup.motion.frame(i, &mut local);
        rig.pose(&local, &root, &mut pose);
        check(local.frame, &pose);
    }
}

#[test]
fn absolute_bones_point_as_the_capture_with_the_fitted_lengths() {
    let dir = require_shared_data!();
    let setup = setup(&dir);
    let absolute = Rig::adapt(
        &setup.skeleton,
        &setup.fitted,
        &setup.mapping,
        Retarget::Absolute,
    )
    .unwrap();
    let plain = Rig::unadapted(&setup.skeleton);
    // The unadapted directions, frame by frame.
    let mut capture = Vec::new();
    each_frame(&setup, &plain, |_, pose| {
        capture.push(
            pose.ends
                .iter()
                .zip(&pose.starts)
                .map(|(e, s)| (*e - *s).normalize_or_zero())
                .collect::<Vec<_>>(),
        );
    });
    let mut frame = 0;
    each_frame(&setup, &absolute, |number, pose| {
        for (j, joint) in setup.fitted.joints.iter().enumerate().skip(1) {
            let k = setup.mapping.bone_of_joint[j];
            let bone = pose.ends[k] - pose.starts[k];
            let fitted_length =
                (joint.position - setup.fitted.joints[joint.parent.unwrap()].position).length();
            assert!(
                (bone.length() - fitted_length).abs() < 1e-9,
                "frame {number} joint {j}"
            );
            assert!(
                (bone.normalize() - capture[frame][k]).length() < 1e-9,
                "frame {number} joint {j}"
            );
        }
        frame += 1;
    });
    assert_eq!(frame, 343);
}

fn left_minus_right_x(
    setup: &Setup,
    retarget: Retarget,
    left: &str,
    right: &str,
) -> Vec<(f64, f64)> {
    let rig = Rig::adapt(&setup.skeleton, &setup.fitted, &setup.mapping, retarget).unwrap();
    let l = setup.skeleton.bone_index(left).unwrap();
    let r = setup.skeleton.bone_index(right).unwrap();
    let mut out = Vec::new();
    each_frame(setup, &rig, |number, pose| {
        out.push((number, pose.ends[l].x - pose.ends[r].x))
    });
    out
}

#[test]
fn absolute_keeps_left_knee_and_wrist_left_of_the_right_ones_on_every_frame() {
    let dir = require_shared_data!();
    let setup = setup(&dir);
    for (left, right) in [("lfemur", "rfemur"), ("lradius", "rradius")] {
        for (frame, dx) in left_minus_right_x(&setup, Retarget::Absolute, left, right) {
            assert!(
                dx > 0.0,
                "frame {frame}: {left} end is {dx} right of {right} end"
            );
        }
    }
}

#[test]
fn seed_crosses_knees_and_wrists_on_every_frame_of_the_walk() {
    // The A-pose mesh fitted from the T-pose capture: seed keeps the rest-pose difference in
    // every frame, so the arms cross over the chest and the legs at the knees.
    let dir = require_shared_data!();
    let setup = setup(&dir);
    for (left, right) in [("lfemur", "rfemur"), ("lradius", "rradius")] {
        for (frame, dx) in left_minus_right_x(&setup, Retarget::Seed, left, right) {
            assert!(
                dx < 0.0,
                "frame {frame}: {left} end is {dx} left of {right} end"
            );
        }
    }
}

#[test]
fn the_shared_rig_turns_some_bone_more_than_15_degrees() {
    // Why `pose` and `render` suggest `--retarget absolute` here: the humeri go from T to A.
    let dir = require_shared_data!();
    let setup = setup(&dir);
    let rig = Rig::adapt(
        &setup.skeleton,
        &setup.fitted,
        &setup.mapping,
        Retarget::Seed,
    )
    .unwrap();
    let (_, angle) = rig.largest_adaptation().unwrap();
    assert!(angle.to_degrees() > 15.0);
}
