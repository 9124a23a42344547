//! The skeleton to embed: Pinocchio's joints (the root, then the end of every kept bone) at their
//! rest positions, with what the input file format cannot say derived from the skeleton itself:
//! symmetric pairs, feet, fat joints, and the short side branches placed after the search
//! (docs/rigging.md, "The skeleton to embed").

use glam::DVec3;

use crate::formats::pinocchio::{InputJoint, JointMap};
use crate::rig::export::pinocchio_input;
use crate::rig::skeleton::Skeleton;

/// The tolerance of the size of τ, the distance field's accuracy in the unit cube.
pub const TAU: f64 = 0.003;

/// A side branch whose longest rest path is shorter than this (unit frame) is too small for the
/// sphere graph to resolve (a thumb beside the fingers): it is left out of the search and placed
/// afterwards along its parent's fitted direction. 15 τ is about the radius of a wrist.
pub const SHORT_BRANCH: f64 = 15.0 * TAU;

/// The rest skeleton's joint height (highest joint above lowest) as a fraction of the mesh's
/// height, both in the unit frame. Joints sit inside the mesh: the head's end below its top, the
/// toes above the sole. The reference rigs measure 0.970 (sveta's Pinocchio rig) and 0.960 (the
/// demo's true skeleton); 0.92 starts the search a little short of them, and the refinement's
/// length term grows the chains back (docs/rigging.md, "The skeleton to embed", has what 0.965
/// gave instead).
pub const HEIGHT_RATIO: f64 = 0.92;

/// Two bones are mirror images when one's rest offset, mirrored in the sagittal plane, is
/// within this fraction of their length of the other's.
const MIRROR_TOLERANCE: f64 = 0.2;

/// An unpaired joint within this fraction of the skeleton's height of the root's sagittal
/// plane is central (spine, neck, head).
const CENTRAL_BAND: f64 = 0.03;

/// A leaf within this fraction of the skeleton's height above the lowest joint is a foot.
const FOOT_BAND: f64 = 0.1;

/// The skeleton in the unit frame, with its derived marks.
#[derive(Clone, Debug)]
pub struct FitSkeleton {
    /// Per joint: the ASF bone ending there (`root` for joint 0), or the input file's name.
    pub names: Vec<String>,
    /// Rest positions, scaled into the unit frame (only proportions and directions matter).
    pub rest: Vec<DVec3>,
    pub parents: Vec<Option<usize>>,
    pub children: Vec<Vec<usize>>,
    /// The symmetric partner of each joint (left and right of the same bone).
    pub mirror: Vec<Option<usize>>,
    /// Leaves at the bottom of the skeleton: the search wants them at the lowest sphere.
    pub foot: Vec<bool>,
    /// Joints in wide parts of the body: the root and the branch joints. The search only offers
    /// them the largest spheres.
    pub fat: Vec<bool>,
    /// Joints of short side branches: placed after the search, not by it.
    pub placed_after: Vec<bool>,
    /// Unpaired joints on the skeleton's own mid-plane (spine, neck, head, a tail): on a
    /// symmetric mesh they are held on its mirror plane.
    pub central: Vec<bool>,
    /// The factor from the source's units to the unit frame.
    pub scale: f64,
}

/// Why a skeleton cannot be embedded at all.
#[derive(Clone, Debug, PartialEq)]
pub enum SkeletonProblem {
    /// Every joint at the same height: no scale can be derived.
    Flat,
    /// No leaf near the bottom: nothing can stand on the ground.
    NoFeet,
}

impl FitSkeleton {
    /// The ASF rest pose without the dropped subtrees, numbered as `export-pinocchio` numbers its
    /// joints (so `joint_names.txt` from the same export describes it).
    pub fn from_asf(
        skeleton: &Skeleton,
        dropped: &[bool],
        mesh_height: f64,
    ) -> Result<FitSkeleton, SkeletonProblem> {
        let export = pinocchio_input(skeleton, dropped);
        let names = export
            .map
            .entries
            .iter()
            .map(|e| e.bone_name.clone())
            .collect();
        Self::new(&export.joints, Some(names), mesh_height)
    }

    /// A Pinocchio input skeleton. With a joint map, the joints take the map's bone names (and
    /// so the `l`/`r` pairing rule); without one, the file's own names.
    pub fn from_input(
        joints: &[InputJoint],
        map: Option<&JointMap>,
        mesh_height: f64,
    ) -> Result<FitSkeleton, SkeletonProblem> {
        let names = map
            .filter(|m| m.entries.len() == joints.len())
            .map(|m| m.entries.iter().map(|e| e.bone_name.clone()).collect());
        Self::new(joints, names, mesh_height)
    }

    fn new(
        joints: &[InputJoint],
        names: Option<Vec<String>>,
        mesh_height: f64,
    ) -> Result<FitSkeleton, SkeletonProblem> {
        let n = joints.len();
        let names = names.unwrap_or_else(|| joints.iter().map(|j| j.name.clone()).collect());
        let parents: Vec<Option<usize>> = joints.iter().map(|j| j.parent).collect();
        let mut children = vec![Vec::new(); n];
        for (j, parent) in parents.iter().enumerate() {
            if let Some(p) = *parent {
                children[p].push(j);
            }
        }
        let (lo, hi) = joints
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, j| {
                (a.0.min(j.position.y), a.1.max(j.position.y))
            });
        let height = hi - lo;
        if !(height > 1e-9 && height.is_finite()) {
            return Err(SkeletonProblem::Flat);
        }
        let scale = HEIGHT_RATIO * mesh_height / height;
        let origin = joints[0].position;
        let rest: Vec<DVec3> = joints
            .iter()
            .map(|j| (j.position - origin) * scale)
            .collect();
        let mut skeleton = FitSkeleton {
            names,
            rest,
            parents,
            children,
            mirror: vec![None; n],
            foot: vec![false; n],
            fat: vec![false; n],
            placed_after: vec![false; n],
            central: vec![false; n],
            scale,
        };
        skeleton.placed_after = skeleton.short_side_branches();
        skeleton.mirror = skeleton.symmetric_pairs();
        skeleton.foot = skeleton.feet();
        if !skeleton.foot.iter().any(|&f| f) {
            return Err(SkeletonProblem::NoFeet);
        }
        skeleton.fat = skeleton.fat_joints();
        skeleton.central = skeleton.central_joints();
        Ok(skeleton)
    }

    pub fn len(&self) -> usize {
        self.rest.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// The rest length of the bone ending at `j` (0 for the root).
    pub fn bone_length(&self, j: usize) -> f64 {
        self.parents[j].map_or(0.0, |p| self.rest[j].distance(self.rest[p]))
    }

    /// The children of `j` that take part in the search.
    /// The head: the highest central leaf at rest (the end of CMU's `head` bone, the top of the
    /// skull), the root excepted.
    pub fn head(&self) -> Option<usize> {
        (1..self.len())
            .filter(|&j| self.central[j] && self.children[j].is_empty())
            .max_by(|&a, &b| self.rest[a].y.total_cmp(&self.rest[b].y))
    }

    pub fn searched_children(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        self.children[j]
            .iter()
            .copied()
            .filter(|&c| !self.placed_after[c])
    }

    /// The longest rest path from `j` down to a leaf of its subtree, `j`'s own bone excluded.
    pub fn reach(&self, j: usize) -> f64 {
        self.children[j]
            .iter()
            .map(|&c| self.bone_length(c) + self.reach(c))
            .fold(0.0, f64::max)
    }

    /// Rule: at a joint with several children, a child whose subtree reaches less than
    /// [`SHORT_BRANCH`] from the joint, while a sibling reaches farther, is a short side branch
    /// (the thumbs beside the fingers). Its whole subtree is placed after the search. A joint
    /// with one child keeps it however short: a short end of a chain (hand, fingers, toes) costs
    /// the search nothing, it is split along the chain's path.
    fn short_side_branches(&self) -> Vec<bool> {
        let mut short = vec![false; self.len()];
        for j in 0..self.len() {
            if short[j] {
                for &c in &self.children[j] {
                    short[c] = true;
                }
                continue;
            }
            if self.children[j].len() < 2 {
                continue;
            }
            let reach: Vec<f64> = self.children[j]
                .iter()
                .map(|&c| self.bone_length(c) + self.reach(c))
                .collect();
            let longest = reach.iter().copied().fold(0.0, f64::max);
            for (&c, &r) in self.children[j].iter().zip(&reach) {
                if r < SHORT_BRANCH && r < longest {
                    short[c] = true;
                }
            }
        }
        short
    }

    /// Rules, in order:
    /// 1. names: `lX` and `rX` pair (CMU's prefixes) when their parents are the same joint or a
    ///    pair themselves;
    /// 2. otherwise, mirrored rest offsets: two joints whose parents are the same joint or a
    ///    pair, whose bone offsets are mirror images in the sagittal plane x = root.x within
    ///    [`MIRROR_TOLERANCE`] of their length, and (for children of the same joint) that point
    ///    to opposite sides.
    ///
    /// Parents come before children, so a pair's children are examined after the pair.
    fn symmetric_pairs(&self) -> Vec<Option<usize>> {
        let n = self.len();
        let mut mirror: Vec<Option<usize>> = vec![None; n];
        let parents_match =
            |mirror: &[Option<usize>], a: usize, b: usize| match (self.parents[a], self.parents[b])
            {
                (Some(pa), Some(pb)) => pa == pb || mirror[pa] == Some(pb),
                _ => false,
            };
        for a in 0..n {
            if mirror[a].is_some() || self.parents[a].is_none() {
                continue;
            }
            let by_name = self.names[a]
                .strip_prefix('l')
                .filter(|rest| !rest.is_empty())
                .and_then(|rest| {
                    let partner = format!("r{rest}");
                    self.names.iter().position(|name| *name == partner)
                })
                .filter(|&b| b != a && mirror[b].is_none() && parents_match(&mirror, a, b));
            let by_offset = || {
                let offset =
                    |j: usize| self.rest[j] - self.parents[j].map_or(DVec3::ZERO, |p| self.rest[p]);
                let oa = offset(a);
                ((a + 1)..n).find(|&b| {
                    if mirror[b].is_some() || !parents_match(&mirror, a, b) {
                        return false;
                    }
                    let ob = offset(b);
                    let size = oa.length().max(ob.length());
                    let mirrored = DVec3::new(-ob.x, ob.y, ob.z);
                    let same_parent = self.parents[a] == self.parents[b];
                    size > 0.0
                        && (oa - mirrored).length() <= MIRROR_TOLERANCE * size
                        && (!same_parent || oa.x * ob.x < 0.0 && oa.x.abs() > 0.1 * size)
                })
            };
            if let Some(b) = by_name.or_else(by_offset) {
                mirror[a] = Some(b);
                mirror[b] = Some(a);
            }
        }
        mirror
    }

    /// The lowest and the highest rest joint's height (y): the span the height bands of
    /// [`FitSkeleton::feet`] and [`FitSkeleton::central_joints`] are shares of.
    fn rest_heights(&self) -> (f64, f64) {
        self.rest
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
                (a.0.min(p.y), a.1.max(p.y))
            })
    }

    /// Rule: every searched leaf within [`FOOT_BAND`] of the skeleton's height above its lowest
    /// joint is a foot (for a biped, the lowest leaf of each leg chain: the toes).
    fn feet(&self) -> Vec<bool> {
        let (lo, hi) = self.rest_heights();
        let band = lo + FOOT_BAND * (hi - lo);
        (0..self.len())
            .map(|j| {
                !self.placed_after[j]
                    && self.parents[j].is_some()
                    && self.searched_children(j).next().is_none()
                    && self.rest[j].y <= band
            })
            .collect()
    }

    /// Rule: a joint without a mirror partner whose rest position lies within
    /// [`CENTRAL_BAND`] of the skeleton's height of the root's sagittal plane.
    fn central_joints(&self) -> Vec<bool> {
        let (lo, hi) = self.rest_heights();
        let band = CENTRAL_BAND * (hi - lo);
        let x0 = self.rest[0].x;
        (0..self.len())
            .map(|j| self.mirror[j].is_none() && (self.rest[j].x - x0).abs() <= band)
            .collect()
    }

    /// Rule: the root and every searched joint with two or more searched children (the
    /// thorax where neck and arms branch; a pelvis joint where the legs do). The head is a leaf
    /// and, like every leaf, goes to the end of a limb-like run of the graph: the end of CMU's
    /// `head` bone is the top of the skull, not the middle of the head's largest sphere.
    fn fat_joints(&self) -> Vec<bool> {
        let n = self.len();
        let mut fat = vec![false; n];
        fat[0] = true;
        for (j, fat) in fat.iter_mut().enumerate() {
            if !self.placed_after[j] && self.searched_children(j).count() >= 2 {
                *fat = true;
            }
        }
        fat
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A stick figure in a T-pose, height 10 from toe to head: root at (0, 5), legs down to
    /// feet at y = 0 with a short toe forward, spine up to a chest at (0, 8) where the neck (to
    /// a head at y = 10) and two arms branch; each hand has long fingers and a short thumb.
    fn input_joint(name: &str, p: [f64; 3], parent: Option<usize>) -> InputJoint {
        InputJoint {
            name: name.to_string(),
            position: DVec3::from_array(p),
            parent,
        }
    }

    pub(crate) fn stick_figure() -> Vec<InputJoint> {
        let mut joints = Vec::new();
        let mut add = |name: &str, p: [f64; 3], parent: Option<usize>| {
            joints.push(input_joint(name, p, parent));
            joints.len() - 1
        };
        let root = add("root", [0.0, 5.0, 0.0], None);
        for side in [1.0, -1.0] {
            let s = if side > 0.0 { "l" } else { "r" };
            let hip = add(&format!("{s}hip"), [side, 4.5, 0.0], Some(root));
            let knee = add(&format!("{s}knee"), [side, 2.5, 0.0], Some(hip));
            let ankle = add(&format!("{s}ankle"), [side, 0.3, 0.0], Some(knee));
            add(&format!("{s}toe"), [side, 0.0, 0.6], Some(ankle));
        }
        let chest = add("chest", [0.0, 8.0, 0.0], Some(root));
        add("head", [0.0, 10.0, 0.0], Some(chest));
        for side in [1.0, -1.0] {
            let s = if side > 0.0 { "l" } else { "r" };
            let shoulder = add(&format!("{s}shoulder"), [side, 8.0, 0.0], Some(chest));
            let elbow = add(&format!("{s}elbow"), [3.0 * side, 8.0, 0.0], Some(shoulder));
            let wrist = add(&format!("{s}wrist"), [5.0 * side, 8.0, 0.0], Some(elbow));
            add(&format!("{s}fingers"), [5.8 * side, 8.0, 0.0], Some(wrist));
            add(&format!("{s}thumb"), [5.3 * side, 8.0, 0.2], Some(wrist));
        }
        joints
    }

    /// The stick figure prepared for a mesh 0.9 units tall.
    fn stick() -> FitSkeleton {
        FitSkeleton::new(&stick_figure(), None, 0.9).unwrap()
    }

    fn index(skeleton: &FitSkeleton, name: &str) -> usize {
        skeleton.names.iter().position(|n| n == name).unwrap()
    }

    #[test]
    fn the_joint_height_becomes_the_ratio_of_the_mesh_height() {
        let skeleton = FitSkeleton::new(&stick_figure(), None, 0.8).unwrap();
        let (lo, hi) = skeleton
            .rest
            .iter()
            .fold((1e9, -1e9), |a: (f64, f64), p| (a.0.min(p.y), a.1.max(p.y)));
        assert!((hi - lo - HEIGHT_RATIO * 0.8).abs() < 1e-12);
        assert_eq!(skeleton.rest[0], DVec3::ZERO);
    }

    #[test]
    fn names_with_l_and_r_prefixes_pair_up() {
        let skeleton = stick();
        for (a, b) in [("lhip", "rhip"), ("lknee", "rknee"), ("lthumb", "rthumb")] {
            assert_eq!(
                skeleton.mirror[index(&skeleton, a)],
                Some(index(&skeleton, b))
            );
        }
        assert_eq!(skeleton.mirror[index(&skeleton, "head")], None);
        assert_eq!(skeleton.mirror[0], None);
    }

    #[test]
    fn mirrored_offsets_pair_up_without_names() {
        let mut joints = stick_figure();
        for (i, joint) in joints.iter_mut().enumerate() {
            joint.name = format!("j{i}");
        }
        let skeleton = FitSkeleton::new(&joints, None, 0.9).unwrap();
        let named = stick();
        assert_eq!(skeleton.mirror, named.mirror);
    }

    /// The names of the stick figure's joints whose entry in `flags` is set, in joint order.
    fn stick_names_where(flags: impl Fn(&FitSkeleton) -> &[bool]) -> Vec<String> {
        let skeleton = stick();
        let flags = flags(&skeleton);
        (0..skeleton.len())
            .filter(|&j| flags[j])
            .map(|j| skeleton.names[j].clone())
            .collect()
    }

    #[test]
    fn the_toes_are_the_feet() {
        assert_eq!(stick_names_where(|s| &s.foot), ["ltoe", "rtoe"]);
    }

    #[test]
    fn root_and_chest_are_fat() {
        assert_eq!(stick_names_where(|s| &s.fat), ["root", "chest"]);
    }

    #[test]
    fn the_thumbs_are_placed_after_the_search_and_the_fingers_are_not() {
        // The thumb reaches 0.36 of 10 height units: 0.03 at mesh height 0.9, under 15 τ = 0.045;
        // the fingers reach 0.8 (0.066).
        let after = stick_names_where(|s| &s.placed_after);
        assert_eq!(after, ["lthumb", "rthumb"]);
    }

    #[test]
    fn a_skeleton_without_legs_has_no_feet() {
        // Only the spine, head and arms: the lowest leaf (the head) is the top of the skeleton.
        let joints: Vec<InputJoint> = vec![
            input_joint("root", [0.0, 0.0, 0.0], None),
            input_joint("chest", [0.0, 3.0, 0.0], Some(0)),
            input_joint("head", [0.0, 5.0, 0.0], Some(1)),
            input_joint("larm", [3.0, 3.0, 0.0], Some(1)),
            input_joint("rarm", [-3.0, 3.0, 0.0], Some(1)),
        ];
        assert_eq!(
            FitSkeleton::new(&joints, None, 0.9).unwrap_err(),
            SkeletonProblem::NoFeet
        );
    }
}
