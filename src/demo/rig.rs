//! The demo's rig in Pinocchio's terms: the rest skeleton itself is the fitted skeleton (no
//! embedding is needed, the mesh was built around it), written as `skeleton.out`, with the joint
//! map and the input skeleton that `export-pinocchio` makes of the same ASF.

use glam::DVec3;

use super::DemoError;
use crate::formats::{Asf, FittedJoint, InputJoint, JointMap};
use crate::rig::Skeleton;
use crate::rig::export::{default_drops, drop_subtrees, pinocchio_input};

/// The rest skeleton as Pinocchio's files. Joint 0 is the root; joint j > 0 sits at the end of
/// skeleton bone `bones[j - 1]` (bonedata order, without the thumbs, which `export-pinocchio`
/// drops by default), which is also the bone of weight column j - 1.
#[derive(Clone, Debug, PartialEq)]
pub struct RestRig {
    pub joints: Vec<FittedJoint>,
    pub joint_map: JointMap,
    /// The input skeleton (`skeleton_in.txt`): the same joints scaled into the unit cube.
    pub input: Vec<InputJoint>,
    /// Per weight column, the `crate::rig::Skeleton` bone ending at joint column + 1.
    pub bones: Vec<usize>,
    /// Rest start and end of each column's bone, ASF units.
    pub segments: Vec<(DVec3, DVec3)>,
    /// Per weight column, the group it competes in for the four kept influences: bones without
    /// dofs whose parent is the root (CMU's hip joints) are rigid with the root whatever the
    /// motion, so they form one group; every other bone is its own group.
    pub weight_groups: Vec<usize>,
}

pub fn rest_rig(asf: &Asf) -> Result<RestRig, DemoError> {
    let skeleton = Skeleton::from_asf(asf)?;
    let dropped = drop_subtrees(&skeleton, &default_drops(&skeleton))?;
    let export = pinocchio_input(&skeleton, &dropped);
    let rest = skeleton.rest_joints();
    let kept: Vec<usize> = (0..skeleton.len())
        .filter(|&k| !export.dropped[k])
        .collect();
    let joints = kept
        .iter()
        .zip(&export.map.entries)
        .map(|(&k, entry)| FittedJoint {
            position: rest[k],
            parent: entry.parent,
        })
        .collect();
    let bones: Vec<usize> = kept.iter().copied().filter(|&k| k != 0).collect();
    let start = |k: usize| skeleton.bones[k].parent.map_or(rest[0], |p| rest[p]);
    let segments = bones.iter().map(|&k| (start(k), rest[k])).collect();
    let rigid_with_root = |k: usize| {
        let bone = &skeleton.bones[k];
        bone.parent == Some(0) && bone.rotation_channels.is_empty()
    };
    let first_rigid = bones.iter().position(|&k| rigid_with_root(k));
    let weight_groups = bones
        .iter()
        .enumerate()
        .map(|(j, &k)| match first_rigid {
            Some(first) if rigid_with_root(k) => first,
            _ => j,
        })
        .collect();
    Ok(RestRig {
        joints,
        joint_map: export.map,
        input: export.joints,
        bones,
        segments,
        weight_groups,
    })
}
