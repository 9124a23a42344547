//! Inferring which ASF bone ends at each fitted joint, for every way of dropping whole
//! subtrees from subject 02's skeleton.

mod common;

use glam::{DQuat, DVec3};
use marionette::formats::asf::Asf;
use marionette::formats::pinocchio::{FittedJoint, FittedSkeleton};
use marionette::rig::export::pinocchio_input;
use marionette::rig::{JointMapping, Skeleton};

/// Every set of kept bones that is closed under "parent of": one per way of dropping whole
/// subtrees. `kept_below(k)` lists the kept sets of k's subtree given that k is kept.
fn kept_sets(skeleton: &Skeleton, k: usize) -> Vec<Vec<usize>> {
    let mut sets = vec![vec![k]];
    for &child in &skeleton.bones[k].children {
        let options = kept_sets(skeleton, child);
        let mut next = Vec::with_capacity(sets.len() * (options.len() + 1));
        for set in &sets {
            next.push(set.clone()); // child's subtree dropped
            for option in &options {
                let mut with = set.clone();
                with.extend(option);
                next.push(with);
            }
        }
        sets = next;
    }
    sets
}

/// The exported rest pose without the dropped bones, turned and scaled as a mesh might be,
/// as a fitted skeleton; and the bone at each joint.
fn fitted_from(skeleton: &Skeleton, kept: &[usize], turn: DQuat) -> (FittedSkeleton, Vec<usize>) {
    let mut dropped = vec![true; skeleton.len()];
    for &k in kept {
        dropped[k] = false;
    }
    let export = pinocchio_input(skeleton, &dropped);
    let bones = export
        .map
        .entries
        .iter()
        .map(|e| skeleton.bone_index(&e.bone_name).unwrap())
        .collect();
    let fitted = FittedSkeleton {
        path: "exported.out".into(),
        joints: export
            .joints
            .iter()
            .map(|j| FittedJoint {
                position: turn * (j.position * 1.7) + DVec3::new(0.3, -0.2, 0.1),
                parent: j.parent,
            })
            .collect(),
    };
    (fitted, bones)
}

#[test]
fn every_drop_set_of_whole_subtrees_is_inferred() {
    let dir = require_shared_data!();
    let skeleton = Skeleton::from_asf(&Asf::load(&dir.join("mocap/02.asf")).unwrap()).unwrap();
    let sets = kept_sets(&skeleton, 0);
    // Legs 6 x 6 ways, the spine 3 + 4 x 10 x 10 ways (neck 4, each arm 10): 14508.
    assert_eq!(sets.len(), 6 * 6 * (3 + 4 * 10 * 10));
    // A mesh slightly turned (20° about y, 10° about x) and rescaled, like a fitted one.
    let turn =
        DQuat::from_rotation_y(20f64.to_radians()) * DQuat::from_rotation_x(10f64.to_radians());
    let mut checked = 0;
    for kept in sets.iter().filter(|set| set.len() > 1) {
        let (fitted, truth) = fitted_from(&skeleton, kept, turn);
        let mapping = JointMapping::infer(&skeleton, &fitted).unwrap_or_else(|e| {
            panic!(
                "kept {:?}: {e}",
                kept.iter()
                    .map(|&k| &skeleton.bones[k].name)
                    .collect::<Vec<_>>()
            )
        });
        assert_eq!(mapping.bone_of_joint, truth);
        checked += 1;
    }
    assert_eq!(checked, sets.len() - 1);
}
