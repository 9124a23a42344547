//! The ASF rest pose as a Pinocchio input skeleton, with the joint map that ties Pinocchio's
//! joints back to ASF bones (`export-pinocchio`, docs/math.md §7).

use glam::DVec3;

use crate::formats::pinocchio::{InputJoint, JointMap, JointMapEntry};
use crate::rig::RigError;
use crate::rig::fk::Bounds;
use crate::rig::skeleton::Skeleton;

/// The bones dropped by default: Pinocchio's embedding search explodes on the full CMU skeleton,
/// and the thumbs are enough to make it finish (docs/formats.md, "Pinocchio's input skeleton").
pub const DEFAULT_DROPS: [&str; 2] = ["lthumb", "rthumb"];

/// An exported skeleton: the joints, the joint map, and which bones were dropped.
#[derive(Clone, Debug)]
pub struct PinocchioExport {
    pub joints: Vec<InputJoint>,
    pub map: JointMap,
    /// Per skeleton bone, whether it was dropped (always false for the root).
    pub dropped: Vec<bool>,
}

/// The default drop list: those of [`DEFAULT_DROPS`] the skeleton has.
pub fn default_drops(skeleton: &Skeleton) -> Vec<String> {
    DEFAULT_DROPS
        .iter()
        .filter(|name| skeleton.bone_index(name).is_some())
        .map(|name| name.to_string())
        .collect()
}

/// Marks the subtrees rooted at the named bones. Unknown names and `root` are errors.
pub fn drop_subtrees(skeleton: &Skeleton, names: &[String]) -> Result<Vec<bool>, RigError> {
    let mut dropped = vec![false; skeleton.len()];
    for name in names {
        let error = |detail: &str| RigError::Drop {
            path: skeleton.path.clone(),
            name: name.clone(),
            detail: detail.to_string(),
        };
        match skeleton.bone_index(name) {
            None => return Err(error("the ASF has no bone of that name")),
            Some(0) => return Err(error("the root cannot be dropped")),
            Some(bone) => dropped[bone] = true,
        }
    }
    // Parents come first, so one pass spreads a drop down its subtree.
    for k in 1..skeleton.len() {
        if let Some(p) = skeleton.bones[k].parent
            && dropped[p]
        {
            dropped[k] = true;
        }
    }
    Ok(dropped)
}

/// The ASF rest pose without the dropped bones as a Pinocchio input skeleton: joint 0 at the
/// root, then the end of every kept bone, parents before children, each named by its index,
/// scaled uniformly so the
/// bounding box's largest side is 1 and its centre is (0.5, 0.5, 0.5):
/// `p' = 0.5 + (p - centre) / extent` (docs/math.md eq. (12)).
pub fn pinocchio_input(skeleton: &Skeleton, dropped: &[bool]) -> PinocchioExport {
    let rest = skeleton.rest_joints();
    let is_dropped = |k: usize| k != 0 && dropped.get(k).copied().unwrap_or(false);
    let mut joint_of_bone: Vec<Option<usize>> = vec![None; skeleton.len()];
    let mut kept = Vec::new();
    for (k, joint) in joint_of_bone.iter_mut().enumerate() {
        if !is_dropped(k) {
            *joint = Some(kept.len());
            kept.push(k);
        }
    }
    let mut bounds = Bounds::EMPTY;
    for &k in &kept {
        bounds.include(rest[k]);
    }
    let extent = bounds.size().max_element();
    let extent = if extent > 0.0 && extent.is_finite() {
        extent
    } else {
        1.0
    };
    let centre = bounds.centre();
    let mut joints = Vec::with_capacity(kept.len());
    let mut entries = Vec::with_capacity(kept.len());
    for (j, &k) in kept.iter().enumerate() {
        let bone = &skeleton.bones[k];
        let parent = bone.parent.and_then(|p| joint_of_bone[p]);
        joints.push(InputJoint {
            // Joints are named by index, as in the input that produced the shared rig; the
            // joint map carries the bone names.
            name: j.to_string(),
            position: DVec3::splat(0.5) + (rest[k] - centre) / extent,
            parent,
        });
        entries.push(JointMapEntry {
            joint: j,
            bone_name: bone.name.clone(),
            bone_id: bone.id,
            parent,
        });
    }
    PinocchioExport {
        joints,
        map: JointMap::new(entries),
        dropped: (0..skeleton.len()).map(is_dropped).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::testing::small_humanoid;

    fn skeleton() -> Skeleton {
        Skeleton::from_asf(&small_humanoid()).unwrap()
    }

    #[test]
    fn dropping_a_bone_drops_its_subtree() {
        let skeleton = skeleton();
        let dropped = drop_subtrees(&skeleton, &["larm".to_string()]).unwrap();
        let names: Vec<&str> = (0..skeleton.len())
            .filter(|&k| dropped[k])
            .map(|k| skeleton.bones[k].name.as_str())
            .collect();
        assert_eq!(names, ["larm", "lhand"]);
    }

    #[test]
    fn dropping_an_unknown_bone_or_the_root_is_an_error() {
        let skeleton = skeleton();
        assert!(drop_subtrees(&skeleton, &["tail".to_string()]).is_err());
        assert!(drop_subtrees(&skeleton, &["root".to_string()]).is_err());
    }

    #[test]
    fn the_default_drops_are_the_thumbs_that_exist() {
        assert!(default_drops(&skeleton()).is_empty());
    }

    #[test]
    fn joints_are_scaled_into_the_unit_cube_around_its_centre() {
        // Only spine (3 up) and head kept: joints (0,0,0), (0,3,0), (0,4,0.1 * 1/|(0,1,0.1)|).
        let skeleton = skeleton();
        let drop: Vec<String> = ["lfemur", "rfemur", "larm", "rarm"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let export = pinocchio_input(&skeleton, &drop_subtrees(&skeleton, &drop).unwrap());
        assert_eq!(export.joints.len(), 3);
        let head = DVec3::new(0.0, 3.0, 0.0) + DVec3::new(0.0, 1.0, 0.1).normalize();
        // Extent = head.y; centre = (0, head.y / 2, head.z / 2).
        let extent = head.y;
        let expect = |p: DVec3| {
            DVec3::splat(0.5) + (p - DVec3::new(0.0, head.y / 2.0, head.z / 2.0)) / extent
        };
        assert!((export.joints[0].position - expect(DVec3::ZERO)).length() < 1e-15);
        assert!((export.joints[0].position.y - 0.0).abs() < 1e-15);
        assert!((export.joints[2].position.y - 1.0).abs() < 1e-15);
        assert!((export.joints[1].position - expect(DVec3::new(0.0, 3.0, 0.0))).length() < 1e-15);
        assert_eq!(export.joints[2].parent, Some(1));
        assert_eq!(export.map.entries[2].bone_name, "head");
        assert_eq!(export.map.entries[0].bone_name, "root");
        assert_eq!(export.map.entries[0].parent, None);
    }
}
