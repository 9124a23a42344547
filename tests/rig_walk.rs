//! Forward kinematics of the 07_05 walk against facts about the capture: where the root is on
//! frame 1, how high the head rides above the root, and where the floor is.

mod common;

use marionette::formats::{amc::Amc, asf::Asf};
use marionette::rig::{FrameRange, Motion, Rig, RootMotion, RootPlacement, Skeleton};

struct Walk {
    skeleton: Skeleton,
    rig: Rig,
    motion: Motion,
    root: RootPlacement,
}

fn walk_07_05(dir: &std::path::Path) -> Walk {
    let asf = Asf::load(&dir.join("mocap/07.asf")).unwrap();
    let amc = Amc::load(&dir.join("mocap/07_05.amc"), &asf).unwrap();
    let skeleton = Skeleton::from_asf(&asf).unwrap();
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL).unwrap();
    let rig = Rig::unadapted(&skeleton);
    let root = RootPlacement::new(&rig, &motion, RootMotion::Full);
    Walk {
        skeleton,
        rig,
        motion,
        root,
    }
}

#[test]
fn frame_1_root_is_where_the_amc_puts_it() {
    let dir = require_shared_data!();
    let walk = walk_07_05(&dir);
    assert_eq!(walk.motion.frame_numbers()[0], 1);
    let mut local = walk.motion.new_local_pose();
    walk.motion.frame(0, &mut local);
    let mut pose = walk.rig.new_pose();
    walk.rig.pose(&local, &walk.root, &mut pose);
    let root = pose.ends[0];
    for (got, want) in root.to_array().iter().zip([7.466, 15.994, -36.732]) {
        assert!((got - want).abs() < 0.001, "root {root:?}");
    }
}

#[test]
fn head_rides_10_to_12_units_above_the_root_on_every_frame() {
    let dir = require_shared_data!();
    let walk = walk_07_05(&dir);
    let head = walk.skeleton.bone_index("head").unwrap();
    let mut local = walk.motion.new_local_pose();
    let mut pose = walk.rig.new_pose();
    assert_eq!(walk.motion.len(), 517);
    for i in 0..walk.motion.len() {
        walk.motion.frame(i, &mut local);
        walk.rig.pose(&local, &walk.root, &mut pose);
        let above = pose.ends[head].y - pose.ends[0].y;
        assert!(
            (10.0..=12.0).contains(&above),
            "frame {}: head {above} above root",
            local.frame
        );
    }
}

#[test]
fn the_feet_walk_on_y_zero() {
    let dir = require_shared_data!();
    let walk = walk_07_05(&dir);
    let feet: Vec<usize> = ["lfoot", "ltoes", "rfoot", "rtoes"]
        .iter()
        .map(|name| walk.skeleton.bone_index(name).unwrap())
        .collect();
    let mut local = walk.motion.new_local_pose();
    let mut pose = walk.rig.new_pose();
    let mut lowest: Vec<f64> = (0..walk.motion.len())
        .map(|i| {
            walk.motion.frame(i, &mut local);
            walk.rig.pose(&local, &walk.root, &mut pose);
            feet.iter()
                .map(|&k| pose.ends[k].y)
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    lowest.sort_by(f64::total_cmp);
    let median = lowest[lowest.len() / 2];
    assert!(
        median.abs() < 1.0,
        "median lowest foot joint at y = {median}"
    );
    assert_eq!(walk.root.floor_height(), 0.0);
}
