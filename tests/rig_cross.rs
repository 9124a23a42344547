//! 02_01 (CMU's walk) onto a 17-joint skeleton of other proportions, names that say nothing
//! and another bone count (docs/math.md §11.3–§11.5): every matched bone points where the
//! source's chord between the corresponding joints points (checked against the source's own
//! forward kinematics), and the stance foot stays on the floor without sliding far.

mod common;

use std::path::PathBuf;

use glam::DVec3;
use marionette::formats::pinocchio::{FittedJoint, FittedSkeleton};
use marionette::formats::{amc::Amc, asf::Asf};
use marionette::rig::contact::foot_report;
use marionette::rig::correspondence::{Correspondence, JointTree, Naming};
use marionette::rig::mapping::angle_between;
use marionette::rig::{FrameRange, Motion, Rig, RootMotion, RootPlacement, Skeleton};

/// A Human3.6M-like 17-joint skeleton, 2 units tall, a broad chest and short legs (the
/// knight's build): (position, parent).
pub const SEVENTEEN: [([f64; 3], Option<usize>); 17] = [
    ([0.0, 0.9, 0.0], None),
    ([0.16, 0.85, 0.0], Some(0)),
    ([0.17, 0.47, 0.03], Some(1)),
    ([0.17, 0.08, 0.0], Some(2)),
    ([-0.16, 0.85, 0.0], Some(0)),
    ([-0.17, 0.47, 0.03], Some(4)),
    ([-0.17, 0.08, 0.0], Some(5)),
    ([0.0, 1.15, 0.0], Some(0)),
    ([0.0, 1.5, 0.0], Some(7)),
    ([0.0, 1.72, 0.0], Some(8)),
    ([0.0, 2.0, 0.0], Some(9)),
    ([0.3, 1.55, 0.0], Some(8)),
    ([0.62, 1.4, 0.0], Some(11)),
    ([0.9, 1.28, 0.0], Some(12)),
    ([-0.3, 1.55, 0.0], Some(8)),
    ([-0.62, 1.4, 0.0], Some(14)),
    ([-0.9, 1.28, 0.0], Some(15)),
];

fn fitted() -> FittedSkeleton {
    FittedSkeleton {
        path: PathBuf::from("seventeen.out"),
        joints: SEVENTEEN
            .iter()
            .map(|(p, parent)| FittedJoint {
                position: DVec3::from_array(*p),
                parent: *parent,
            })
            .collect(),
    }
}

#[test]
fn a_walk_drives_seventeen_joints_within_5_degrees_with_planted_feet() {
    let dir = require_shared_data!();
    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let amc = Amc::load(&dir.join("mocap/02_01.amc"), &asf).unwrap();
    let skeleton = Skeleton::from_asf(&asf).unwrap();
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL).unwrap();
    let fitted = fitted();
    let target = JointTree::from_fitted(&fitted, None, Naming::JointStart);
    let source = JointTree::from_skeleton(&skeleton);
    let c = Correspondence::infer(&target, &source, &fitted.path).unwrap();
    eprint!("{}", c.to_joint_map(&target, &source));
    let rig = Rig::cross(&skeleton, &fitted, &target, &c).unwrap();
    let chords = rig.cross_chords().unwrap();
    let matched = chords.iter().filter(|c| c.is_some()).count();
    // Legs (3 + 3), spine (4) and arms (shoulder to elbow, elbow to wrist: 2 + 2); the
    // shoulders' first bones start on the chest, which corresponds to a spine joint.
    assert!(matched >= 14, "{matched} matched bones: {chords:?}");

    let plain = Rig::unadapted(&skeleton);
    let plain_root = RootPlacement::new(&plain, &motion, RootMotion::Full);
    let root = RootPlacement::new(&rig, &motion, RootMotion::Full);
    let mut local = motion.new_local_pose();
    let (mut source_pose, mut pose) = (plain.new_pose(), rig.new_pose());
    let mut worst: f64 = 0.0;
    for i in 0..motion.len() {
        motion.frame(i, &mut local);
        plain.pose(&local, &plain_root, &mut source_pose);
        rig.pose(&local, &root, &mut pose);
        for (j, chord) in chords.iter().enumerate() {
            if let Some((from, to)) = chord {
                let want = source_pose.ends[*to] - source_pose.ends[*from];
                let got = pose.ends[j] - pose.starts[j];
                worst = worst.max(angle_between(want, got).to_degrees());
            }
        }
    }
    eprintln!(
        "worst direction error over {} frames: {worst:.2e} degrees",
        motion.len()
    );
    assert!(worst < 5.0, "{worst}°");

    // The capture's own ankles, measured the same way, are what the target's are held to:
    // the figures of docs/math.md §11.5 include the heel's rise and roll of the capture.
    let source_leg = source.leg_length();
    let own = foot_report(&plain, &motion, &plain_root, [3, 8], source_leg);
    let own_height = own.contact_height / source_leg;
    let own_sliding = own.sliding / own.stride;
    let leg = target.leg_length();
    let report = foot_report(&rig, &motion, &root, target.feet().unwrap(), leg);
    let height = report.contact_height / leg;
    let sliding = report.sliding / report.stride;
    eprintln!(
        "target ankles: contact height {:.2} % of the leg {leg:.3} (the capture's {:.2} %), sliding {:.2} % of the stride {:.4} (the capture's {:.2} %), {} contacts",
        100.0 * height,
        100.0 * own_height,
        100.0 * sliding,
        report.stride,
        100.0 * own_sliding,
        report.contacts
    );
    assert!(height <= own_height + 0.01, "{height} against {own_height}");
    assert!(
        sliding <= own_sliding + 0.02,
        "{sliding} against {own_sliding}"
    );
}
