//! Driving a rig of another skeleton (docs/math.md §11.3 and §11.4): a clip's source skeleton
//! runs its own forward kinematics, and each target bone whose two joints both correspond to
//! source joints ([`Correspondence`]) turns so that it points where the source's chord between
//! those joints points, twisting with the source bone that ends at its end; other target bones
//! keep their rest orientation relative to their parent. The root travels by the source's
//! root translation scaled by the legs' length ratio.

use glam::DQuat;

use crate::formats::pinocchio::FittedSkeleton;
use crate::rig::RigError;
use crate::rig::correspondence::{Correspondence, JointTree};
use crate::rig::fk::{Chord, CrossDrive, Rig};
use crate::rig::mapping::check_fitted;
use crate::rig::retarget::Retarget;
use crate::rig::skeleton::Skeleton;

impl Rig {
    /// A rig of the target skeleton `fitted` (joint names and correspondence in `target` and
    /// `correspondence`) driven by clips of `source` (docs/math.md §11.3). The mesh is bound
    /// to the fitted joints; [`Rig::pose`] takes the source's local pose.
    pub fn cross(
        source: &Skeleton,
        fitted: &FittedSkeleton,
        target: &JointTree,
        correspondence: &Correspondence,
    ) -> Result<Rig, RigError> {
        check_fitted(fitted)?;
        let source_tree = JointTree::from_skeleton(source);
        let (leg_target, leg_source) = (target.leg_length(), source_tree.leg_length());
        if !(leg_target > 0.0 && leg_source > 0.0) {
            return Err(RigError::TargetShape {
                path: fitted.path.clone(),
                detail: format!(
                    "the root must stand above the lowest joint in both skeletons (legs of length {leg_target} here and {leg_source} in {}) for the root's travel to scale by the legs",
                    source.path.display()
                ),
            });
        }
        let skeleton =
            Skeleton::from_joints(source, &target.names, &target.parents, &target.positions);
        let mut rig = Rig::bound_at(&skeleton, target.positions[0]);
        let chords = (0..target.len())
            .map(|j| chord(j, target, &source_tree, source, correspondence))
            .collect();
        rig.retarget = Some(Retarget::Absolute);
        rig.scale = leg_target / leg_source;
        rig.root_height = source.rest_root_height();
        rig.asf_root_position = source.root_position;
        rig.cross = Some(Box::new(CrossDrive {
            source: Rig::unadapted(source),
            chords,
            table: correspondence.to_joint_map(target, &source_tree),
            leg_length: leg_target,
            legs: crate::rig::plant::legs(target, correspondence),
            plan: None,
        }));
        Ok(rig)
    }
}

/// The chord target bone `j` follows: its end corresponds, and so does its start or, where the
/// start corresponds to nothing (a joint the source has no point for, Mixamo's `Spine2`), the
/// nearest ancestor that does; that source joint is a proper ancestor of the end's, and the
/// bone has a length. A chord of zero length takes the direction of the source's chain.
fn chord(
    j: usize,
    target: &JointTree,
    source_tree: &JointTree,
    source: &Skeleton,
    correspondence: &Correspondence,
) -> Option<Chord> {
    let p = target.parents.get(j).copied().flatten()?;
    let to = correspondence.source_of_target.get(j).copied().flatten()?;
    let source_of = |k: usize| correspondence.source_of_target.get(k).copied().flatten();
    let mut start = Some(p);
    let from = loop {
        let k = start?;
        if let Some(from) = source_of(k) {
            break from;
        }
        start = target.parents.get(k).copied().flatten().filter(|&q| q < k);
    };
    if from == to || !source.is_in_subtree(to, from) {
        return None;
    }
    // A chord of zero length (the community CMU BVH's thorax, `Spine1`, with no offset to the
    // neck) points where its chain would have gone on: it turns with the source bone ending
    // at `to`, as the absolute adaptation's zero-length bones do (docs/math.md §4.1).
    let rest = (source_tree.positions[to] - source_tree.positions[from])
        .try_normalize()
        .or_else(|| source.chain_direction(to))?;
    let bone = (target.positions[j] - target.positions[p]).try_normalize()?;
    Some(Chord {
        from,
        to,
        rest,
        align: DQuat::from_rotation_arc(bone, rest),
    })
}

/// The rig of `fitted`, a skeleton of another kind than `source` (no joint names), driven
/// across skeletons with the inferred correspondence, overridden by a `--joint-map` file
/// (`map`: its text and path) in the format of docs/math.md §11.2.
pub fn across(
    source: &Skeleton,
    fitted: &FittedSkeleton,
    map: Option<(&str, &std::path::Path)>,
) -> Result<Rig, RigError> {
    let target =
        JointTree::from_fitted(fitted, None, crate::rig::correspondence::Naming::JointStart);
    let source_tree = JointTree::from_skeleton(source);
    let correspondence = Correspondence::infer_with_map(&target, &source_tree, &fitted.path, map)?;
    Rig::cross(source, fitted, &target, &correspondence)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::correspondence::Naming;
    use crate::rig::motion::LocalPose;
    use crate::rig::retarget::{RootMotion, RootPlacement};
    use crate::rig::testing::{fitted, small_humanoid};
    use glam::DVec3;

    /// The small humanoid's joints with one more in the middle of its spine, which corresponds
    /// to nothing: the bone after it measures from the root, the nearest joint that does.
    #[test]
    fn a_bone_after_an_unmatched_joint_follows_the_chord_from_its_nearest_matched_ancestor() {
        let source = Skeleton::from_asf(&small_humanoid()).unwrap();
        let rest = source.rest_joints();
        let spine = source.bone_index("spine").unwrap();
        let mut joints: Vec<([f64; 3], Option<usize>)> = Vec::new();
        let mut source_of_target = Vec::new();
        // Target joint of each source joint, parents first; the extra one before the spine's end.
        let mut target_of = vec![0; source.len()];
        for (k, bone) in source.bones.iter().enumerate() {
            let mut parent = bone.parent.map(|p| target_of[p]);
            if k == spine {
                let mid = (rest[0] + rest[spine]) * 0.5;
                joints.push((mid.to_array(), parent));
                source_of_target.push(None);
                parent = Some(joints.len() - 1);
            }
            target_of[k] = joints.len();
            joints.push((rest[k].to_array(), parent));
            source_of_target.push(Some(k));
        }
        let fitted = fitted(&joints);
        let target = JointTree::from_fitted(&fitted, None, Naming::JointStart);
        let n = joints.len();
        let correspondence = Correspondence {
            source_of_target,
            found: vec![None; n],
            chain_of_target: vec![None; n],
        };
        let rig = Rig::cross(&source, &fitted, &target, &correspondence).unwrap();
        let chords = rig.cross_chords().unwrap();
        let (mid, end) = (target_of[spine] - 1, target_of[spine]);
        assert_eq!(chords[mid], None);
        assert_eq!(chords[end], Some((0, spine)));
        // Posed, the bone from the extra joint points along the source's root-to-spine chord.
        let mut local = LocalPose::rest(source.len());
        local.rotations[0] = DQuat::from_rotation_z(0.4);
        local.rotations[spine] = DQuat::from_rotation_x(-0.7);
        let plain = Rig::unadapted(&source);
        let mut source_pose = plain.new_pose();
        plain.pose_with_root(&local, source.root_position, &mut source_pose);
        let mut pose = rig.new_pose();
        let root = RootPlacement::with_first_root(&rig, source.root_position, RootMotion::Full);
        rig.pose(&local, &root, &mut pose);
        let bone = pose.ends[end] - pose.ends[mid];
        let chord = source_pose.ends[spine] - source_pose.ends[0];
        let angle = bone.cross(chord).length().atan2(bone.dot(chord));
        assert!(angle < 1e-12, "{angle}");
    }

    /// The small humanoid posed through a target fitted at its rest joints, with the left
    /// hand's end moved to `hand` (the target has a hand where the source may have none).
    fn posed_hand(source: &Skeleton, hand: DVec3, local: &LocalPose) -> DVec3 {
        let lhand = source.bone_index("lhand").unwrap();
        let mut joints: Vec<([f64; 3], Option<usize>)> = source
            .rest_joints()
            .iter()
            .zip(&source.bones)
            .map(|(p, b)| (p.to_array(), b.parent))
            .collect();
        joints[lhand].0 = hand.to_array();
        let fitted = fitted(&joints);
        let target = JointTree::from_fitted(&fitted, None, Naming::JointStart);
        let n = joints.len();
        let correspondence = Correspondence {
            source_of_target: (0..n).map(Some).collect(),
            found: vec![None; n],
            chain_of_target: vec![None; n],
        };
        let rig = Rig::cross(source, &fitted, &target, &correspondence).unwrap();
        assert!(rig.cross_chords().unwrap()[lhand].is_some());
        let mut pose = rig.new_pose();
        let root = RootPlacement::with_first_root(&rig, source.root_position, RootMotion::Full);
        rig.pose(local, &root, &mut pose);
        (pose.ends[lhand] - pose.starts[lhand]).normalize()
    }

    /// A source bone of zero length (a BVH wrist or thorax) still turns the target bone its
    /// chord maps to: as a bone of its chain's direction would, not frozen to its parent.
    #[test]
    fn a_zero_length_source_bone_turns_its_target_bone_as_its_chain_would() {
        let with_hand = Skeleton::from_asf(&small_humanoid()).unwrap();
        let mut without = small_humanoid();
        let lhand = with_hand.bone_index("lhand").unwrap();
        let at = without
            .bones
            .iter()
            .position(|b| b.name == "lhand")
            .unwrap();
        without.bones[at].length = 0.0;
        let without = Skeleton::from_asf(&without).unwrap();
        assert_eq!(without.bones[lhand].length, 0.0);
        let mut local = LocalPose::rest(with_hand.len());
        local.rotations[with_hand.bone_index("larm").unwrap()] = DQuat::from_rotation_y(0.5);
        local.rotations[lhand] = DQuat::from_rotation_z(0.8);
        let larm_end = with_hand.rest_joints()[with_hand.bone_index("larm").unwrap()];
        let hand = larm_end + DVec3::new(0.8, -0.6, 0.0);
        let expected = posed_hand(&with_hand, hand, &local);
        let got = posed_hand(&without, hand, &local);
        assert!(
            (got - expected).length() < 1e-12,
            "{got} against {expected}"
        );
        // The hand did turn away from the forearm's direction.
        assert!(got.dot(DVec3::new(0.8, -0.6, 0.0)) < 0.99);
    }
}
