//! Which ASF bone ends at each joint of a Pinocchio-fitted skeleton: read from a
//! `joint_names.txt` map, or inferred from the hierarchy and the bone directions
//! (docs/math.md §4.1).

use std::path::Path;

use glam::DVec3;

use crate::formats::pinocchio::{FittedSkeleton, JointMap, JointMapEntry};
use crate::rig::RigError;
use crate::rig::skeleton::Skeleton;

/// Two complete matchings whose summed direction errors differ by less than this are
/// ambiguous (radians; 2°). A correct match of an exported skeleton beats the next candidate by
/// tens of degrees (CMU siblings point 45° or more apart).
pub const AMBIGUITY_MARGIN: f64 = 2.0 * std::f64::consts::PI / 180.0;

/// The largest angle between a fitted bone and the ASF bone it is matched to (90°, inclusive).
pub const MAX_MATCH_ANGLE: f64 = std::f64::consts::FRAC_PI_2;

/// Fitted joints ↔ skeleton bones. Joint 0 is the root (bone 0); joint `j > 0` sits at the end of
/// bone `bone_of_joint[j]`. Bones without a joint were dropped at export; they always form whole
/// subtrees.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JointMapping {
    /// Per fitted joint, the skeleton bone that ends there.
    pub bone_of_joint: Vec<usize>,
    /// Per skeleton bone, the fitted joint at its end; `None` for a dropped bone.
    pub joint_of_bone: Vec<Option<usize>>,
}

/// Checks the fitted skeleton is a tree with joint 0 as the root, parents before children,
/// and finite positions.
pub fn check_fitted(fitted: &FittedSkeleton) -> Result<(), RigError> {
    let structure = |joint: usize, detail: String| RigError::FittedStructure {
        path: fitted.path.clone(),
        joint,
        detail,
    };
    if fitted.joints.is_empty() {
        return Err(structure(0, "the fitted skeleton has no joints".into()));
    }
    for (j, joint) in fitted.joints.iter().enumerate() {
        if !joint.position.is_finite() {
            return Err(RigError::NonFinite {
                path: fitted.path.clone(),
                joint: j,
            });
        }
        match (j, joint.parent) {
            (0, None) => {}
            (0, Some(p)) => {
                return Err(structure(
                    0,
                    format!("expected the root (parent -1), found parent {p}"),
                ));
            }
            (_, None) => {
                return Err(structure(
                    j,
                    "expected a parent joint, found -1 (only joint 0 is the root)".into(),
                ));
            }
            (_, Some(p)) if p >= j => {
                return Err(structure(
                    j,
                    format!("expected a parent listed before it, found parent {p}"),
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// The diagonal of the bounding box of the fitted joints: the skeleton's size.
pub fn fitted_size(fitted: &FittedSkeleton) -> f64 {
    let mut min = DVec3::splat(f64::INFINITY);
    let mut max = DVec3::splat(f64::NEG_INFINITY);
    for joint in &fitted.joints {
        min = min.min(joint.position);
        max = max.max(joint.position);
    }
    if fitted.joints.is_empty() {
        0.0
    } else {
        (max - min).length()
    }
}

/// Fitted bones shorter than this fraction of the skeleton's size count as zero-length.
pub const ZERO_LENGTH_FRACTION: f64 = 1e-9;

/// The vector of the fitted bone ending at joint `j` (zero for the root).
pub(crate) fn fitted_bone(fitted: &FittedSkeleton, j: usize) -> DVec3 {
    match fitted.joints.get(j).and_then(|joint| joint.parent) {
        Some(p) => match (fitted.joints.get(j), fitted.joints.get(p)) {
            (Some(end), Some(start)) => end.position - start.position,
            _ => DVec3::ZERO,
        },
        None => DVec3::ZERO,
    }
}

/// The angle between `a` and `b`, robust near 0 and 180° (no `acos` of a rounded dot product).
pub fn angle_between(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b))
}

impl JointMapping {
    /// The identity mapping of a fitted skeleton exported with nothing dropped.
    pub fn identity(bones: usize) -> JointMapping {
        JointMapping {
            bone_of_joint: (0..bones).collect(),
            joint_of_bone: (0..bones).map(Some).collect(),
        }
    }

    /// Bones with no fitted joint, in skeleton order.
    pub fn dropped_bones(&self) -> Vec<usize> {
        self.joint_of_bone
            .iter()
            .enumerate()
            .filter_map(|(bone, joint)| joint.is_none().then_some(bone))
            .collect()
    }

    /// The mapping given by a `joint_names.txt` file. Every fitted joint must be named once,
    /// joint 0 must be `root`, the map's parents and bone ids must agree with the fitted
    /// skeleton and the ASF, and the dropped bones must form whole subtrees.
    pub fn from_joint_map(
        skeleton: &Skeleton,
        fitted: &FittedSkeleton,
        map: &JointMap,
        map_path: &Path,
    ) -> Result<JointMapping, RigError> {
        check_fitted(fitted)?;
        let error = |joint: usize, detail: String| RigError::JointMap {
            path: map_path.to_path_buf(),
            line: map.line_of(joint),
            joint,
            detail,
        };
        let joints = fitted.joints.len();
        let mut bone_of_joint: Vec<Option<usize>> = vec![None; joints];
        let mut joint_of_bone: Vec<Option<usize>> = vec![None; skeleton.len()];
        for entry in &map.entries {
            let j = entry.joint;
            let bone = entry_bone(skeleton, fitted, entry).map_err(|detail| error(j, detail))?;
            if bone_of_joint[j].is_some() {
                return Err(error(j, "the joint is listed twice".into()));
            }
            if let Some(other) = joint_of_bone[bone] {
                return Err(error(
                    j,
                    format!("bone `{}` already ends at joint {other}", entry.bone_name),
                ));
            }
            bone_of_joint[j] = Some(bone);
            joint_of_bone[bone] = Some(j);
        }
        let mut complete = Vec::with_capacity(joints);
        for (j, bone) in bone_of_joint.iter().enumerate() {
            match bone {
                Some(bone) => complete.push(*bone),
                None => {
                    return Err(error(
                        j,
                        "expected an entry for every fitted joint, found none for this one".into(),
                    ));
                }
            }
        }
        let mapping = JointMapping {
            bone_of_joint: complete,
            joint_of_bone,
        };
        mapping
            .check_hierarchy(skeleton, fitted, Some(map_path))
            .map_err(|e| match e {
                RigError::JointMap {
                    path,
                    line: None,
                    joint,
                    detail,
                } => RigError::JointMap {
                    path,
                    line: map.line_of(joint),
                    joint,
                    detail,
                },
                // The map chose that bone for that joint: point at the entry.
                RigError::DroppedMidChain {
                    bone,
                    parent,
                    joint,
                } => RigError::JointMap {
                    path: map_path.to_path_buf(),
                    line: map.line_of(joint),
                    joint,
                    detail: format!(
                        "bone `{bone}` ends here but its parent bone `{parent}` has no fitted joint: only whole subtrees may be dropped, not a bone in the middle of a chain"
                    ),
                },
                other => other,
            })?;
        Ok(mapping)
    }

    /// Checks that every mapped bone's parent bone is mapped to the fitted parent joint, so the
    /// dropped bones form whole subtrees and the fitted hierarchy is the ASF's.
    pub fn check_hierarchy(
        &self,
        skeleton: &Skeleton,
        fitted: &FittedSkeleton,
        map_path: Option<&Path>,
    ) -> Result<(), RigError> {
        for (j, &bone) in self.bone_of_joint.iter().enumerate().skip(1) {
            let Some(parent_bone) = skeleton.bones.get(bone).and_then(|b| b.parent) else {
                continue;
            };
            let parent_joint = self.joint_of_bone.get(parent_bone).copied().flatten();
            let fitted_parent = fitted.joints.get(j).and_then(|joint| joint.parent);
            match parent_joint {
                None => {
                    return Err(RigError::DroppedMidChain {
                        bone: skeleton.bones[bone].name.clone(),
                        parent: skeleton.bones[parent_bone].name.clone(),
                        joint: j,
                    });
                }
                Some(pj) if Some(pj) != fitted_parent => {
                    let detail = format!(
                        "bone `{}` is a child of `{}` (joint {pj}) in the ASF, but its fitted joint {j} has parent {}",
                        skeleton.bones[bone].name,
                        skeleton.bones[parent_bone].name,
                        show_parent(fitted_parent)
                    );
                    return Err(match map_path {
                        Some(path) => RigError::JointMap {
                            path: path.to_path_buf(),
                            line: None,
                            joint: j,
                            detail,
                        },
                        None => RigError::MappingImpossible {
                            path: fitted.path.clone(),
                            detail,
                        },
                    });
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// Infers the mapping (docs/math.md §4.1). The fitted skeleton must be the ASF skeleton
    /// with whole subtrees removed, siblings kept in bonedata order, as `export-pinocchio`
    /// writes it. Each fitted joint is matched to an ASF bone so that fitted parents match ASF
    /// parents and every fitted bone points within 90° of its ASF bone; among the matchings
    /// that satisfy this, the one with the smallest summed angle wins, and a runner-up within
    /// [`AMBIGUITY_MARGIN`] is an error. The search is a dynamic programme over (bone, joint)
    /// pairs, so it is exact for any drop set.
    pub fn infer(skeleton: &Skeleton, fitted: &FittedSkeleton) -> Result<JointMapping, RigError> {
        check_fitted(fitted)?;
        let matcher = Matcher::new(skeleton, fitted);
        let root = matcher.embed(0, 0);
        if !root.best.is_finite() {
            return Err(RigError::MappingImpossible {
                path: fitted.path.clone(),
                detail: matcher.explain_failure(),
            });
        }
        let mut best = Vec::new();
        matcher.collect(0, 0, Rank::Best, &mut best);
        if root.second.is_finite() && root.second - root.best < AMBIGUITY_MARGIN {
            let mut second = Vec::new();
            matcher.collect(0, 0, Rank::Second, &mut second);
            best.sort_unstable();
            second.sort_unstable();
            if let Some(((joint, a), (_, b))) = best.iter().zip(&second).find(|(x, y)| x != y) {
                return Err(RigError::MappingAmbiguous {
                    path: fitted.path.clone(),
                    joint: *joint,
                    first: skeleton.bones[*a].name.clone(),
                    second: skeleton.bones[*b].name.clone(),
                    margin_degrees: (root.second - root.best).to_degrees(),
                });
            }
        }
        let mut bone_of_joint = vec![0; fitted.joints.len()];
        let mut joint_of_bone = vec![None; skeleton.len()];
        for (joint, bone) in best {
            bone_of_joint[joint] = bone;
            joint_of_bone[bone] = Some(joint);
        }
        let mapping = JointMapping {
            bone_of_joint,
            joint_of_bone,
        };
        mapping.check_hierarchy(skeleton, fitted, None)?;
        Ok(mapping)
    }
}
/// The skeleton bone a joint map entry names, once the entry agrees with the fitted skeleton
/// and the ASF; otherwise what disagrees.
fn entry_bone(
    skeleton: &Skeleton,
    fitted: &FittedSkeleton,
    entry: &JointMapEntry,
) -> Result<usize, String> {
    let j = entry.joint;
    let joints = fitted.joints.len();
    if j >= joints {
        return Err(format!(
            "expected a joint index below {joints} (the joints of {}), found {j}",
            fitted.path.display()
        ));
    }
    let Some(bone) = skeleton.bone_index(&entry.bone_name) else {
        return Err(format!(
            "expected a bone of {}, found `{}`",
            skeleton.path.display(),
            entry.bone_name
        ));
    };
    if (j == 0) != (bone == 0) {
        return Err(format!(
            "joint 0 and only joint 0 is `root`, found `{}`",
            entry.bone_name
        ));
    }
    if let (Some(map_id), Some(asf_id)) = (entry.bone_id, skeleton.bones[bone].id)
        && map_id != asf_id
    {
        return Err(format!(
            "bone `{}` has id {asf_id} in the ASF, the map says {map_id}",
            entry.bone_name
        ));
    }
    if entry.parent != fitted.joints[j].parent {
        return Err(format!(
            "the map gives parent {}, {} gives parent {}: one of the two files changed \
                 since they were written together",
            show_parent(entry.parent),
            fitted.path.display(),
            show_parent(fitted.joints[j].parent)
        ));
    }
    Ok(bone)
}

fn show_parent(parent: Option<usize>) -> String {
    match parent {
        Some(p) => p.to_string(),
        None => "-1".to_string(),
    }
}

#[derive(Clone, Copy)]
enum Rank {
    Best,
    Second,
}

/// Where the second-best matching of a cell comes from.
#[derive(Clone, Copy)]
enum SecondSource {
    /// The best matching of another child assignment.
    Assignment(usize),
    /// The best assignment with one child (by position) taking its own second-best matching.
    Child(usize, usize),
}

/// The two numbers a parent cell needs of a child cell.
#[derive(Clone, Copy)]
struct Summary {
    best: f64,
    second: f64,
}

struct Cell {
    best: f64,
    best_assignment: usize,
    second: f64,
    second_source: SecondSource,
    /// Order-preserving assignments of the fitted children to ASF children (ASF bone per
    /// fitted child, in the fitted children's order).
    assignments: Vec<Vec<usize>>,
}

impl Cell {
    fn infeasible() -> Cell {
        Cell {
            best: f64::INFINITY,
            best_assignment: 0,
            second: f64::INFINITY,
            second_source: SecondSource::Assignment(0),
            assignments: Vec::new(),
        }
    }
}

/// The dynamic programme of [`JointMapping::infer`]: `embed(a, f)` is the best and second-best
/// summed angle of matching the fitted subtree of joint `f` into the ASF subtree of bone `a`
/// with `f` ↔ `a`.
struct Matcher<'a> {
    skeleton: &'a Skeleton,
    fitted: &'a FittedSkeleton,
    fitted_children: Vec<Vec<usize>>,
    zero: f64,
    cells: std::cell::RefCell<Vec<Option<Cell>>>,
}

impl<'a> Matcher<'a> {
    fn new(skeleton: &'a Skeleton, fitted: &'a FittedSkeleton) -> Self {
        let mut fitted_children = vec![Vec::new(); fitted.joints.len()];
        for (j, joint) in fitted.joints.iter().enumerate() {
            if let Some(p) = joint.parent
                && let Some(children) = fitted_children.get_mut(p)
            {
                children.push(j);
            }
        }
        Matcher {
            skeleton,
            fitted,
            fitted_children,
            zero: ZERO_LENGTH_FRACTION * fitted_size(fitted),
            cells: std::cell::RefCell::new(
                (0..skeleton.len() * fitted.joints.len())
                    .map(|_| None)
                    .collect(),
            ),
        }
    }

    /// The angle cost of `f` ↔ `a` alone, or `None` when the pair is not allowed.
    fn pair_cost(&self, a: usize, f: usize) -> Option<f64> {
        if (a == 0) != (f == 0) {
            return None;
        }
        if a == 0 {
            return Some(0.0);
        }
        let bone = &self.skeleton.bones[a];
        let v = fitted_bone(self.fitted, f);
        if v.length() <= self.zero || bone.length <= 0.0 || bone.direction.length() < 0.5 {
            return Some(0.0);
        }
        let angle = angle_between(bone.direction, v);
        (angle <= MAX_MATCH_ANGLE + 1e-12).then_some(angle)
    }

    fn embed(&self, a: usize, f: usize) -> Summary {
        let index = a * self.fitted.joints.len() + f;
        if let Some(Some(cell)) = self.cells.borrow().get(index) {
            return Summary {
                best: cell.best,
                second: cell.second,
            };
        }
        let cell = self.compute(a, f);
        let summary = Summary {
            best: cell.best,
            second: cell.second,
        };
        if let Some(slot) = self.cells.borrow_mut().get_mut(index) {
            *slot = Some(cell);
        }
        summary
    }

    fn compute(&self, a: usize, f: usize) -> Cell {
        let Some(cost) = self.pair_cost(a, f) else {
            return Cell::infeasible();
        };
        let fc = &self.fitted_children[f];
        let ac = &self.skeleton.bones[a].children;
        let mut assignments = Vec::new();
        let mut current = Vec::with_capacity(fc.len());
        enumerate_injections(fc.len(), ac, 0, &mut current, &mut assignments);

        let mut cell = Cell::infeasible();
        for (index, assignment) in assignments.iter().enumerate() {
            let mut total = cost;
            let mut best_step = f64::INFINITY;
            let mut best_step_child = 0;
            for (position, (&child_f, &child_a)) in fc.iter().zip(assignment).enumerate() {
                let child = self.embed(child_a, child_f);
                total += child.best;
                let step = child.second - child.best;
                if step < best_step {
                    best_step = step;
                    best_step_child = position;
                }
            }
            if !total.is_finite() {
                continue;
            }
            let runner_up = total + best_step;
            // Merge this assignment's best and second-best into the cell's top two.
            if total < cell.best {
                // The old best becomes a candidate second, as does this assignment's runner-up.
                let (second, source) = if cell.best <= runner_up {
                    (cell.best, SecondSource::Assignment(cell.best_assignment))
                } else {
                    (runner_up, SecondSource::Child(index, best_step_child))
                };
                cell.second = second;
                cell.second_source = source;
                cell.best = total;
                cell.best_assignment = index;
            } else if total < cell.second {
                cell.second = total;
                cell.second_source = SecondSource::Assignment(index);
            }
        }
        cell.assignments = assignments;
        cell
    }

    /// The (joint, bone) pairs of the best or second-best matching of `f` ↔ `a`.
    fn collect(&self, a: usize, f: usize, rank: Rank, out: &mut Vec<(usize, usize)>) {
        out.push((f, a));
        self.embed(a, f);
        let index = a * self.fitted.joints.len() + f;
        let (children, second_child) = {
            let cells = self.cells.borrow();
            let Some(Some(cell)) = cells.get(index) else {
                return;
            };
            let (assignment, second_child) = match rank {
                Rank::Best => (cell.best_assignment, None),
                Rank::Second => match cell.second_source {
                    SecondSource::Assignment(index) => (index, None),
                    SecondSource::Child(index, position) => (index, Some(position)),
                },
            };
            let Some(children) = cell.assignments.get(assignment) else {
                return;
            };
            (children.clone(), second_child)
        };
        for (position, (&child_f, &child_a)) in
            self.fitted_children[f].iter().zip(&children).enumerate()
        {
            let rank = if second_child == Some(position) {
                Rank::Second
            } else {
                Rank::Best
            };
            self.collect(child_a, child_f, rank, out);
        }
    }

    /// Names the first fitted joint that fits no ASF bone at all, or says that the joints fit
    /// individually but not together.
    fn explain_failure(&self) -> String {
        let joints = self.fitted.joints.len();
        let bones = self.skeleton.len();
        if joints > bones {
            return format!(
                "the fitted skeleton has {joints} joints, the ASF only {bones} (root included)"
            );
        }
        // Top down: the bones each joint could be, given what its parent could be.
        let mut candidates: Vec<Vec<usize>> = vec![Vec::new(); joints];
        candidates[0].push(0);
        for f in 1..joints {
            let Some(parent) = self.fitted.joints[f].parent else {
                continue;
            };
            let parents = candidates[parent].clone();
            for &pa in &parents {
                for &a in &self.skeleton.bones[pa].children {
                    if self.embed(a, f).best.is_finite() && !candidates[f].contains(&a) {
                        candidates[f].push(a);
                    }
                }
            }
            if candidates[f].is_empty() {
                let parent_names: Vec<&str> = parents
                    .iter()
                    .map(|&a| self.skeleton.bones[a].name.as_str())
                    .collect();
                return format!(
                    "fitted joint {f} (parent {parent}) matches no child of the ASF bones its parent could be ({}): \
                     none points within 90° of it with a subtree that holds the joint's subtree \
                     (a bone dropped in the middle of a chain leaves such a joint)",
                    if parent_names.is_empty() {
                        "none".to_string()
                    } else {
                        parent_names.join(", ")
                    }
                );
            }
        }
        for (f, children) in self.fitted_children.iter().enumerate() {
            if children.len() > 1
                && candidates[f]
                    .iter()
                    .all(|&a| !self.embed(a, f).best.is_finite())
            {
                return format!(
                    "the {} children of fitted joint {f} cannot be given distinct ASF bones in bonedata order",
                    children.len()
                );
            }
        }
        "every fitted joint fits some ASF bone, but no single assignment fits them all".to_string()
    }
}

/// All order-preserving injections of `count` fitted children into the ASF children `ac`
/// (starting at `from`).
fn enumerate_injections(
    count: usize,
    ac: &[usize],
    from: usize,
    current: &mut Vec<usize>,
    out: &mut Vec<Vec<usize>>,
) {
    if current.len() == count {
        out.push(current.clone());
        return;
    }
    let remaining = count - current.len();
    if ac.len() < from + remaining {
        return;
    }
    for position in from..=(ac.len() - remaining) {
        current.push(ac[position]);
        enumerate_injections(count, ac, position + 1, current, out);
        current.pop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::asf::Dof;
    use crate::formats::pinocchio::{FittedJoint, JointMapEntry};
    use crate::rig::export::{drop_subtrees, pinocchio_input};
    use crate::rig::testing::{Spec, asf, fitted, small_humanoid};

    fn skeleton() -> Skeleton {
        Skeleton::from_asf(&small_humanoid()).unwrap()
    }

    /// The rest pose without the named subtrees, as a fitted skeleton (what Pinocchio would
    /// return for a mesh in the capture's rest pose).
    fn exported(skeleton: &Skeleton, drop: &[&str]) -> (FittedSkeleton, Vec<usize>) {
        let names: Vec<String> = drop.iter().map(|s| s.to_string()).collect();
        let export = pinocchio_input(skeleton, &drop_subtrees(skeleton, &names).unwrap());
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
                    position: j.position,
                    parent: j.parent,
                })
                .collect(),
        };
        (fitted, bones)
    }

    #[test]
    fn nothing_dropped_infers_the_identity() {
        let skeleton = skeleton();
        let (fitted, _) = exported(&skeleton, &[]);
        assert_eq!(
            JointMapping::infer(&skeleton, &fitted).unwrap(),
            JointMapping::identity(skeleton.len())
        );
    }

    #[test]
    fn dropped_leaf_subtrees_are_inferred() {
        let skeleton = skeleton();
        let (fitted, truth) = exported(&skeleton, &["lhand", "rarm", "ltibia"]);
        let mapping = JointMapping::infer(&skeleton, &fitted).unwrap();
        assert_eq!(mapping.bone_of_joint, truth);
        let dropped: Vec<&str> = mapping
            .dropped_bones()
            .iter()
            .map(|&k| skeleton.bones[k].name.as_str())
            .collect();
        assert_eq!(dropped, ["ltibia", "lhand", "rarm", "rhand"]);
    }

    /// Removes joint `j`, hanging its children on its parent (a bone dropped mid-chain).
    fn remove_joint(fitted: &FittedSkeleton, j: usize) -> FittedSkeleton {
        let parent_of_j = fitted.joints[j].parent;
        let renumber = |p: usize| if p > j { p - 1 } else { p };
        FittedSkeleton {
            path: fitted.path.clone(),
            joints: fitted
                .joints
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != j)
                .map(|(_, joint)| FittedJoint {
                    position: joint.position,
                    parent: match joint.parent {
                        Some(p) if p == j => parent_of_j,
                        other => other.map(renumber),
                    },
                })
                .collect(),
        }
    }

    #[test]
    fn a_bone_dropped_mid_chain_cannot_be_inferred() {
        // Without the spine, head and arms hang off the root: five children where the ASF
        // root has three.
        let skeleton = skeleton();
        let (fitted, _) = exported(&skeleton, &[]);
        let fitted = remove_joint(&fitted, 5);
        let error = JointMapping::infer(&skeleton, &fitted).unwrap_err();
        assert!(
            matches!(error, RigError::MappingImpossible { .. }),
            "{error}"
        );
        assert!(error.to_string().contains("--joint-map"), "{error}");
    }

    fn map_of(skeleton: &Skeleton, fitted: &FittedSkeleton, bones: &[usize]) -> JointMap {
        JointMap::new(
            bones
                .iter()
                .enumerate()
                .map(|(j, &k)| JointMapEntry {
                    joint: j,
                    bone_name: skeleton.bones[k].name.clone(),
                    bone_id: skeleton.bones[k].id,
                    parent: fitted.joints[j].parent,
                })
                .collect(),
        )
    }

    #[test]
    fn a_joint_map_with_a_bone_dropped_mid_chain_is_an_error() {
        // Keep lhand but drop larm: lhand's fitted parent is the spine's joint.
        let skeleton = skeleton();
        let (fitted, bones) = exported(&skeleton, &["larm"]);
        let mut fitted = fitted;
        let mut bones = bones;
        fitted.joints.push(FittedJoint {
            position: DVec3::new(4.0, 3.0, 0.0),
            parent: Some(5),
        });
        bones.push(8); // lhand
        let map = map_of(&skeleton, &fitted, &bones);
        let error = read_back_error(&skeleton, &fitted, &map);
        // The last entry gives lhand without larm: joint `last`, on line last + 3 (after the
        // two comment lines that write() puts first).
        let last = bones.len() - 1;
        assert!(
            matches!(&error, RigError::JointMap { line: Some(l), joint, .. } if *joint == last && *l == last + 3),
            "{error}"
        );
        assert!(error.to_string().contains("whole subtrees"), "{error}");
    }

    #[test]
    fn a_joint_map_with_a_leaf_subtree_dropped_is_accepted() {
        let skeleton = skeleton();
        let (fitted, bones) = exported(&skeleton, &["larm"]);
        let map = map_of(&skeleton, &fitted, &bones);
        let mapping =
            JointMapping::from_joint_map(&skeleton, &fitted, &map, Path::new("map.txt")).unwrap();
        assert_eq!(mapping.bone_of_joint, bones);
        assert_eq!(mapping.joint_of_bone[7], None);
        assert_eq!(mapping.joint_of_bone[8], None);
    }

    #[test]
    fn a_joint_map_naming_an_unknown_bone_is_an_error() {
        let (skeleton, fitted, map) = edited_map(|map| map.entries[3].bone_name = "tail".into());
        let error = map_error(&skeleton, &fitted, &map);
        assert!(error.to_string().contains("`tail`"), "{error}");
    }

    #[test]
    fn a_joint_map_disagreeing_with_the_fitted_parents_is_an_error() {
        let (skeleton, fitted, map) = edited_map(|map| map.entries[2].parent = Some(0));
        let error = map_error(&skeleton, &fitted, &map);
        assert!(
            matches!(error, RigError::JointMap { joint: 2, .. }),
            "{error}"
        );
    }

    /// The skeleton, exported with nothing dropped, its fitted skeleton and its own joint map
    /// after `edit`.
    fn edited_map(edit: impl FnOnce(&mut JointMap)) -> (Skeleton, FittedSkeleton, JointMap) {
        let skeleton = skeleton();
        let (fitted, bones) = exported(&skeleton, &[]);
        let mut map = map_of(&skeleton, &fitted, &bones);
        edit(&mut map);
        (skeleton, fitted, map)
    }

    /// `map` as a file would hold it (two comment lines first), read back: entry i on line i + 3.
    fn read_back(map: &JointMap) -> JointMap {
        JointMap::parse(&map.write(), Path::new("map.txt")).unwrap()
    }

    /// The error of mapping through `map`.
    fn map_error(skeleton: &Skeleton, fitted: &FittedSkeleton, map: &JointMap) -> RigError {
        JointMapping::from_joint_map(skeleton, fitted, map, Path::new("map.txt")).unwrap_err()
    }

    /// The error of mapping through `map` read back from its file.
    fn read_back_error(skeleton: &Skeleton, fitted: &FittedSkeleton, map: &JointMap) -> RigError {
        map_error(skeleton, fitted, &read_back(map))
    }

    #[test]
    fn a_joint_map_error_names_the_line_of_the_entry() {
        let (skeleton, fitted, map) = edited_map(|map| map.entries[3].bone_name = "tail".into());
        let error = read_back_error(&skeleton, &fitted, &map);
        // write() puts two comment lines first: entry 3 is on line 6.
        assert!(
            error
                .to_string()
                .starts_with("map.txt:6: joint map entry for joint 3"),
            "{error}"
        );
    }

    #[test]
    fn a_hierarchy_error_of_a_joint_map_names_the_line_of_the_entry() {
        let skeleton = skeleton();
        let (fitted, mut bones) = exported(&skeleton, &[]);
        // Joints 1 and 2 swap bones: each then sits under the other's parent.
        bones.swap(1, 2);
        let map = map_of(&skeleton, &fitted, &bones);
        let error = read_back_error(&skeleton, &fitted, &map);
        let RigError::JointMap { line, joint, .. } = &error else {
            panic!("expected a joint map error, got {error}");
        };
        assert_eq!(*line, Some(joint + 3), "{error}");
    }

    #[test]
    fn identical_siblings_are_ambiguous() {
        let asf = asf(&[
            Spec::bone("left", "root", [1.0, 0.0, 0.0]).dofs(&[Dof::Rz]),
            Spec::bone("right", "root", [1.0, 0.0, 0.0]).dofs(&[Dof::Rz]),
        ]);
        let skeleton = Skeleton::from_asf(&asf).unwrap();
        let fitted = fitted(&[([0.0; 3], None), ([1.0, 0.0, 0.0], Some(0))]);
        let error = JointMapping::infer(&skeleton, &fitted).unwrap_err();
        match &error {
            RigError::MappingAmbiguous {
                joint,
                first,
                second,
                ..
            } => {
                assert_eq!(*joint, 1);
                let mut names = [first.as_str(), second.as_str()];
                names.sort();
                assert_eq!(names, ["left", "right"]);
            }
            other => panic!("expected ambiguity, found {other}"),
        }
        assert!(error.to_string().contains("--joint-map"));
    }

    #[test]
    fn the_sibling_pointing_the_fitted_way_wins() {
        // One fitted child pointing down-left: it is `left` (45° off), not `right` (135°).
        let asf = asf(&[
            Spec::bone("left", "root", [1.0, 0.0, 0.0]).dofs(&[Dof::Rz]),
            Spec::bone("right", "root", [-1.0, 0.0, 0.0]).dofs(&[Dof::Rz]),
        ]);
        let skeleton = Skeleton::from_asf(&asf).unwrap();
        let fitted = fitted(&[([0.0; 3], None), ([1.0, -1.0, 0.0], Some(0))]);
        let mapping = JointMapping::infer(&skeleton, &fitted).unwrap();
        assert_eq!(mapping.bone_of_joint, [0, 1]);
    }

    #[test]
    fn a_fitted_bone_more_than_90_degrees_off_does_not_match() {
        let asf = asf(&[Spec::bone("only", "root", [1.0, 0.0, 0.0]).dofs(&[Dof::Rz])]);
        let skeleton = Skeleton::from_asf(&asf).unwrap();
        let fitted = fitted(&[([0.0; 3], None), ([-1.0, 0.1, 0.0], Some(0))]);
        let error = JointMapping::infer(&skeleton, &fitted).unwrap_err();
        assert!(
            matches!(error, RigError::MappingImpossible { .. }),
            "{error}"
        );
    }

    #[test]
    fn a_fitted_parent_after_its_child_is_an_error() {
        let skeleton = skeleton();
        let fitted = fitted(&[
            ([0.0; 3], None),
            ([1.0, 0.0, 0.0], Some(2)),
            ([2.0, 0.0, 0.0], Some(0)),
        ]);
        let error = JointMapping::infer(&skeleton, &fitted).unwrap_err();
        assert!(
            matches!(error, RigError::FittedStructure { joint: 1, .. }),
            "{error}"
        );
    }
}
