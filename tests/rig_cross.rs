//! 02_01 (CMU's walk) onto a 17-joint skeleton of other proportions, names that say nothing
//! and another bone count (docs/math.md §11.3–§11.5): every matched bone points where the
//! source's chord between the corresponding joints points (checked against the source's own
//! forward kinematics), and the stance foot stays on the floor without sliding far.

mod common;

use std::path::PathBuf;

use glam::DVec3;
use marionette::formats::pinocchio::{FittedJoint, FittedSkeleton};
use marionette::formats::{amc::Amc, asf::Asf};
use marionette::rig::contact::own_foot_report;
use marionette::rig::correspondence::{Correspondence, JointTree, Naming};
use marionette::rig::mapping::angle_between;
use marionette::rig::plant::Feet;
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

struct Clip {
    skeleton: Skeleton,
    motion: Motion,
}

fn clip(dir: &std::path::Path, subject: &str, take: &str) -> Clip {
    let asf = Asf::load(&dir.join(format!("mocap/{subject}.asf"))).unwrap();
    let amc = Amc::load(&dir.join(format!("mocap/{take}.amc")), &asf).unwrap();
    let skeleton = Skeleton::from_asf(&asf).unwrap();
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL).unwrap();
    Clip { skeleton, motion }
}

/// The capture's ankles: the ends of `ltibia` and `rtibia`.
fn ankles(skeleton: &Skeleton) -> [usize; 2] {
    ["ltibia", "rtibia"].map(|name| skeleton.bones.iter().position(|b| b.name == name).unwrap())
}

/// The 17-joint rig driven by `clip`, its feet planned at 120 fps (CMU's rate).
fn seventeen(clip: &Clip, feet: Feet) -> (Rig, JointTree) {
    let fitted = fitted();
    let target = JointTree::from_fitted(&fitted, None, Naming::JointStart);
    let source = JointTree::from_skeleton(&clip.skeleton);
    let c = Correspondence::infer(&target, &source, &fitted.path).unwrap();
    let mut rig = Rig::cross(&clip.skeleton, &fitted, &target, &c).unwrap();
    rig.plan_feet(&clip.motion, 120.0, feet, None);
    (rig, target)
}

#[test]
fn a_walk_drives_seventeen_joints_within_5_degrees_with_planted_feet() {
    let dir = require_shared_data!();
    let Clip { skeleton, motion } = clip(&dir, "02", "02_01");
    let fitted = fitted();
    let target = JointTree::from_fitted(&fitted, None, Naming::JointStart);
    let source = JointTree::from_skeleton(&skeleton);
    let c = Correspondence::infer(&target, &source, &fitted.path).unwrap();
    eprint!("{}", c.to_joint_map(&target, &source));
    let mut rig = Rig::cross(&skeleton, &fitted, &target, &c).unwrap();
    rig.plan_feet(&motion, 120.0, Feet::Plant, None);
    let chords = rig.cross_chords().unwrap();
    let matched = chords.iter().filter(|c| c.is_some()).count();
    // Legs (3 + 3), spine (4) and arms (shoulder to elbow, elbow to wrist: 2 + 2); the
    // shoulders' first bones start on the chest, which corresponds to a spine joint.
    assert!(matched >= 14, "{matched} matched bones: {chords:?}");

    // Every matched bone follows its source chord, except the thigh and shin of a foot being
    // planted (its weight above 0): there the IK bends the leg by design, measured apart.
    // Joints 1-3 are the left leg, 4-6 the right.
    let leg_of = |j: usize| match j {
        1..=3 => Some(0),
        4..=6 => Some(1),
        _ => None,
    };
    let plain = Rig::unadapted(&skeleton);
    let plain_root = RootPlacement::new(&plain, &motion, RootMotion::Full);
    let root = RootPlacement::new(&rig, &motion, RootMotion::Full);
    let mut local = motion.new_local_pose();
    let (mut source_pose, mut pose) = (plain.new_pose(), rig.new_pose());
    let mut worst: f64 = 0.0;
    let mut planted_angles = Vec::new();
    let mut planted_frames = 0;
    for i in 0..motion.len() {
        motion.frame(i, &mut local);
        plain.pose(&local, &plain_root, &mut source_pose);
        rig.pose(&local, &root, &mut pose);
        let weights = [0, 1].map(|f| rig.planting_weight(f, local.frame));
        planted_frames += usize::from(weights.iter().any(|&w| w > 0.0));
        for (j, chord) in chords.iter().enumerate() {
            if let Some((from, to)) = chord {
                let want = source_pose.ends[*to] - source_pose.ends[*from];
                let got = pose.ends[j] - pose.starts[j];
                let angle = angle_between(want, got).to_degrees();
                match leg_of(j) {
                    Some(f) if weights[f] > 0.0 => planted_angles.push(angle),
                    _ => worst = worst.max(angle),
                }
            }
        }
    }
    planted_angles.sort_by(f64::total_cmp);
    let n = planted_angles.len();
    let [median, p90, worst_planted] = [n / 2, n * 9 / 10, n.saturating_sub(1)]
        .map(|i| planted_angles.get(i).copied().unwrap_or(0.0));
    eprintln!(
        "worst direction error over {} frames: {worst:.2e} degrees outside planting; a planted leg's thigh and shin: median {median:.2}, 90 % within {p90:.2}, at most {worst_planted:.2} degrees ({planted_frames} frames with a foot planted)",
        motion.len()
    );
    assert!(worst < 5.0, "{worst}°");
    assert!(planted_frames > 0);
    // A foot planted alone is reached by moving the body, so its leg keeps the capture's
    // directions (median 0); with the places chained, only where both feet weigh and stand at
    // other heights than the level floor allows does the IK bend a leg, most at the clip's
    // first frames, where the capture starts in double support; there the body moves to where
    // the larger of the two legs' turns is least and a foot may stand up to 1 % of the leg off
    // its place to keep the turn within 4.5° (docs/math.md §11.5; measured 0.00°, 0.94°,
    // 4.50°: issue 24's 5° for every matched bone).
    assert!(median < 0.01, "{median}°");
    assert!(p90 < 1.0, "{p90}°");
    assert!(worst_planted < 5.0, "{worst_planted}°");

    // The capture's own ankles against their own contacts, and the target's ankles, free and
    // planted, against the capture's contacts and the target's floor (docs/math.md §11.5).
    let own = own_foot_report(
        &plain,
        &motion,
        &plain_root,
        ankles(&skeleton),
        source.leg_length(),
        120.0,
    );
    let report = rig.cross_foot_report(&motion, &root).unwrap();
    let leg_length = target.leg_length();
    let (free_rig, _) = seventeen(
        &Clip {
            skeleton: skeleton.clone(),
            motion: motion.clone(),
        },
        Feet::Free,
    );
    let free = free_rig.cross_foot_report(&motion, &root).unwrap();
    for (what, r) in [("capture", &own), ("free", &free), ("planted", &report)] {
        eprintln!(
            "{what}: {} contacts, height {:.2} % of the leg, sliding {:.2} % of the stride {:.4}",
            r.contacts,
            100.0 * r.height_fraction(),
            100.0 * r.sliding_fraction(),
            r.stride
        );
    }
    assert!(report.contacts >= 4, "{report:?}");
    assert!(report.height_fraction() <= 0.02, "{report:?}");
    assert!(report.sliding_fraction() <= 0.05, "{report:?}");

    // No pop: the planted ankles' largest step from one frame to the next is about the free
    // ankles' (a swinging foot's), not a jump where a contact or its blend begins or ends.
    let ankles_of = |rig: &Rig| {
        marionette::rig::contact::foot_paths(rig, &motion, &root, rig.ankles().unwrap())
    };
    let largest_step = |paths: &[Vec<DVec3>; 2]| {
        paths
            .iter()
            .flat_map(|p| p.windows(2).map(|w| (w[1] - w[0]).length()))
            .fold(0.0, f64::max)
    };
    let (planted_step, free_step) = (
        largest_step(&ankles_of(&rig)),
        largest_step(&ankles_of(&free_rig)),
    );
    eprintln!(
        "largest ankle step between frames: planted {:.4}, free {:.4} ({:.2} % and {:.2} % of the leg)",
        planted_step,
        free_step,
        100.0 * planted_step / leg_length,
        100.0 * free_step / leg_length
    );
    assert!(
        planted_step <= 1.25 * free_step,
        "{planted_step} against {free_step}"
    );

    // The price of chaining the places (docs/math.md §11.5): the body walks at its own legs'
    // pace, away from the root's scaled travel by the feet's accumulated slide.
    let (mut planted_pose, mut free_pose) = (rig.new_pose(), free_rig.new_pose());
    let mut away: f64 = 0.0;
    for i in 0..motion.len() {
        motion.frame(i, &mut local);
        rig.pose(&local, &root, &mut planted_pose);
        free_rig.pose(&local, &root, &mut free_pose);
        let d = planted_pose.ends[0] - free_pose.ends[0];
        away = away.max(DVec3::new(d.x, 0.0, d.z).length());
    }
    eprintln!(
        "the planted body's largest horizontal distance from the free one's: {:.2} % of the leg",
        100.0 * away / leg_length
    );
}

/// Walks and a run of other subjects: the contacts found on the capture's own ankles
/// alternate between the feet like a gait, and the 17-joint rig driven by each keeps its
/// planted feet within the bounds.
#[test]
fn contacts_of_other_walks_and_runs() {
    let dir = require_shared_data!();
    for (subject, take) in [("02", "02_01"), ("07", "07_05"), ("09", "09_06")] {
        let clip = clip(&dir, subject, take);
        let (rig, _) = seventeen(&clip, Feet::Plant);
        let runs = rig.foot_contacts().unwrap().clone();
        let root = RootPlacement::new(&rig, &clip.motion, RootMotion::Full);
        let report = rig.cross_foot_report(&clip.motion, &root).unwrap();
        let mut all: Vec<(usize, usize, usize)> = (0..2)
            .flat_map(|f| runs[f].iter().map(move |r| (*r.start(), *r.end(), f)))
            .collect();
        all.sort();
        eprintln!(
            "{take}: {} frames, contacts (first..=last frame, foot) {all:?}; planted: height {:.2} % of the leg, sliding {:.2} % of the stride {:.4}",
            clip.motion.len(),
            100.0 * report.height_fraction(),
            100.0 * report.sliding_fraction(),
            report.stride
        );
        // Gait: the feet take turns (a foot's contacts are separated by one of the other's).
        for w in all.windows(2) {
            assert_ne!(
                w[0].2, w[1].2,
                "{take}: two contacts of one foot in a row: {all:?}"
            );
        }
        assert!(all.len() >= 2, "{take}: {all:?}");
        assert!(report.height_fraction() <= 0.02, "{take}: {report:?}");
        assert!(report.sliding_fraction() <= 0.05, "{take}: {report:?}");
    }
}
