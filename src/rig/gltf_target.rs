//! A glTF skin as the target of a clip of another skeleton (docs/math.md §11.7, docs/gltf.md
//! "Driven by a capture"): the skin's joints seen as a [`JointTree`], driven by the same
//! global-rotation rule as a fitted `skeleton.out` ([`Rig::cross`]), and turned back into the
//! world matrices of the file's nodes, from which the figure's joint matrices follow
//! (`G_node * IBM`).
//!
//! The target rests in the skin's bind pose (`M_mesh * IBM^-1` per joint), turned about y to
//! face +z ([`facing`]); the nodes' own rest transforms are often a frame of some clip. Two
//! things make a glTF skeleton other than a fitted one:
//! - its top joint may be a floor or rig root rather than the pelvis: the pelvis is the top
//!   joint, or while that lies in the lowest quarter of the skeleton's height, its child with
//!   the most joints below it ([`pelvis`]);
//! - joints may hang outside the pelvis' subtree (IK-style rigs: RobotExpressive's feet and
//!   pole targets hang from the floor root). Such a joint is attached, for the correspondence,
//!   to the nearest joint of the pelvis' subtree, unless its name calls it a helper (`pole`,
//!   `target`, `ik`) or it lies farther from that joint than the joint is from the pelvis
//!   along the bones; helpers are left out and keep their rest transforms. An attached joint
//!   that is matched gets a global pose, not a turn from the floor root its file parent is: its
//!   orientation the source's, its position the end of the chain it was attached to, so a
//!   robot's foot stays under its shin and the feet's planting holds it on the floor
//!   (docs/math.md §11.7.3).

use std::path::Path;

use glam::{DMat3, DMat4, DQuat, DVec3};

use crate::formats::gltf::{GltfAsset, Pose};
use crate::rig::RigError;
use crate::rig::correspondence::{Chain, Correspondence, JointTree, Naming};
use crate::rig::fk::{GlobalPose, Rig};
use crate::rig::names::{Side, role_of};
use crate::rig::skeleton::Skeleton;

/// Below this fraction of the skeleton's height above its lowest joint, the top joint is a
/// floor or rig root, not the pelvis (see [`pelvis`]).
pub const FLOOR_ROOT_FRACTION: f64 = 0.25;

/// Words (lower case) that mark a joint outside the pelvis' subtree as a rig helper.
const HELPER_WORDS: [&str; 3] = ["pole", "target", "ik"];

/// The skin's joints as the target skeleton of a clip.
#[derive(Clone, Debug)]
pub struct GltfTarget {
    /// The joints driven: joint 0 the pelvis, parents first, rest positions in world space.
    pub tree: JointTree,
    /// The glTF node of each tree joint.
    pub nodes: Vec<usize>,
    /// Per tree joint: it hangs outside the pelvis' subtree in the file and was attached to
    /// the nearest joint of it (the IK-style rule of §11.7).
    pub attached: Vec<bool>,
    /// Skin joints left out of the tree (a floor root above the pelvis, helpers): node indices.
    pub left_out: Vec<usize>,
    /// Every node's rest world matrix.
    rest: Vec<DMat4>,
    /// Every node's world matrix in the bind pose: a skin joint's `M_mesh * IBM^-1`, any other
    /// node's rest world matrix.
    bind: Vec<DMat4>,
    /// Per node, its tree joint.
    joint_of_node: Vec<Option<usize>>,
    /// The turn about y from the file's world to the tree's frame, where the character faces
    /// +z with its left at +x, as the correspondence expects ([`facing`]).
    pub facing: DQuat,
}

/// How a tree joint's node turns (see [`GltfDrive::node_globals`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Turn {
    /// With the source root (the pelvis).
    Root,
    /// With the target bone from this joint to that child joint.
    Child(usize),
    /// With the source bone starting at this joint's source joint.
    Source(usize),
    /// With the target bone ending at this joint.
    Own,
}

impl GltfTarget {
    /// The skin joints of `asset` (every skin's, as one skeleton) as a tree rooted at the
    /// pelvis. A file without a skin, or whose skeleton has no height, is an error naming it.
    pub fn from_asset(asset: &GltfAsset) -> Result<GltfTarget, RigError> {
        let shape = |detail: String| RigError::TargetShape {
            path: asset.path.clone(),
            detail,
        };
        let n = asset.nodes.len();
        let forest = JointForest::of(asset);
        if !forest.is_joint.iter().any(|&j| j) {
            return Err(shape(
                "the file has no skin: expected a skin whose joints a clip can drive (a rigid figure has no skeleton to retarget onto)".into(),
            ));
        }
        let rest = asset.new_pose().global;
        let bind = bind_pose(asset, &rest);
        let position = |node: usize| bind[node].transform_point3(DVec3::ZERO);
        let (lowest, highest) = forest
            .joints
            .iter()
            .map(|&k| position(k).y)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
                (lo.min(y), hi.max(y))
            });
        let height = highest - lowest;
        if !(height > 0.0 && height.is_finite()) {
            return Err(shape(
                "the skin's joints have no height (all at one y in the bind pose)".into(),
            ));
        }
        let root = pelvis(
            &forest.tops,
            &forest.children,
            |k| position(k).y,
            lowest,
            height,
        );
        let mut tree = Building {
            nodes: Vec::new(),
            parents: Vec::new(),
            attached: Vec::new(),
            index_of: vec![None; n],
        };
        tree.add(root, None, false, &forest.children);
        let left_out = attach_outside(asset, &forest, &mut tree, root, position);
        let Building {
            nodes: tree_nodes,
            parents: tree_parents,
            attached,
            ..
        } = tree;
        let names: Vec<String> = tree_nodes
            .iter()
            .map(|&k| asset.nodes[k].name.clone())
            .collect();
        let world: Vec<DVec3> = tree_nodes.iter().map(|&k| position(k)).collect();
        let facing = facing(&names, &world, &tree_parents);
        let positions = world.iter().map(|&p| facing * p).collect();
        let mut joint_of_node = vec![None; n];
        for (j, &k) in tree_nodes.iter().enumerate() {
            joint_of_node[k] = Some(j);
        }
        Ok(GltfTarget {
            tree: JointTree {
                names,
                parents: tree_parents,
                positions,
                naming: Naming::JointStart,
            },
            nodes: tree_nodes,
            attached,
            left_out,
            rest,
            bind,
            joint_of_node,
            facing,
        })
    }

    /// Node `node`'s world matrix in the bind pose the tree rests in (a skin joint's
    /// `M_mesh * IBM^-1`; another node's rest world matrix).
    pub fn bind(&self, node: usize) -> Option<DMat4> {
        self.bind.get(node).copied()
    }
}

/// A foot's last segment counts as a toe pointing forward when its horizontal part is at least
/// this fraction of its length (CesiumMan's ankle-to-toe 0.45; RobotExpressive's knee-to-foot,
/// which hangs straight down, 0.15).
pub const TOE_SLOPE: f64 = 0.35;

/// The turn about y that makes the character face +z (left at +x), from the bind pose: where
/// the two lowest leaves end toe-like segments ([`TOE_SLOPE`]) that agree, the toes point
/// forward; else, where names give sides, the left joints' mean minus the right ones' is the
/// left; else the character faces +z already, as glTF 2.0 says an asset's front does.
pub fn facing(names: &[String], positions: &[DVec3], parents: &[Option<usize>]) -> DQuat {
    let horizontal = |v: DVec3| DVec3::new(v.x, 0.0, v.z);
    let mut leaves: Vec<usize> = (1..positions.len())
        .filter(|&j| !parents.contains(&Some(j)))
        .collect();
    leaves.sort_by(|&a, &b| positions[a].y.total_cmp(&positions[b].y));
    let toes: Vec<DVec3> = leaves
        .iter()
        .take(2)
        .filter_map(|&j| parents[j].map(|p| positions[j] - positions[p]))
        .filter(|v| horizontal(*v).length() >= TOE_SLOPE * v.length())
        .filter_map(|v| horizontal(v).try_normalize())
        .collect();
    let by_toes = match toes[..] {
        [a, b] if a.dot(b) > 0.5 => (a + b).try_normalize(),
        _ => None,
    };
    let by_names = || {
        let mut sides = [DVec3::ZERO; 2];
        let mut counts = [0usize; 2];
        for (name, p) in names.iter().zip(positions) {
            let side = match role_of(name).map(|r| r.side) {
                Some(Side::Left) => 0,
                Some(Side::Right) => 1,
                _ => continue,
            };
            sides[side] += *p;
            counts[side] += 1;
        }
        (counts[0] > 0 && counts[1] > 0)
            .then(|| sides[0] / counts[0] as f64 - sides[1] / counts[1] as f64)
            .and_then(|left| horizontal(left).try_normalize())
            .map(|left| left.cross(DVec3::Y))
    };
    let forward = by_toes.or_else(by_names).unwrap_or(DVec3::Z);
    // About y only: the shortest arc from -z to +z could turn about any horizontal axis.
    DQuat::from_rotation_y(-forward.x.atan2(forward.z))
}

/// Every node's world matrix in the bind pose: each skin joint at `M * IBM^-1` of the first skin
/// that has it, `M` the rest world matrix of the first mesh node that skin draws (the
/// identity when none does), so that the skinned meshes stand where the file's bind pose puts
/// them; every other node at its rest world matrix from `rest`.
fn bind_pose(asset: &GltfAsset, rest: &[DMat4]) -> Vec<DMat4> {
    let mut bind = rest.to_vec();
    let mut done = vec![false; rest.len()];
    for (s, skin) in asset.skins.iter().enumerate() {
        let mesh = asset
            .meshes
            .iter()
            .find(|m| m.skin == Some(s))
            .and_then(|m| rest.get(m.node))
            .copied()
            .unwrap_or(DMat4::IDENTITY);
        for (&node, ibm) in skin.joints.iter().zip(&skin.inverse_bind) {
            let world = mesh * ibm.inverse();
            if node < bind.len() && !done[node] && world.is_finite() {
                bind[node] = world;
                done[node] = true;
            }
        }
    }
    bind
}

/// Whether node `k` is an ancestor of node `root` (the floor root above the pelvis).
fn is_above(asset: &GltfAsset, k: usize, root: usize) -> bool {
    let mut p = asset.nodes.get(root).and_then(|n| n.parent);
    while let Some(q) = p {
        if q == k {
            return true;
        }
        p = asset.nodes[q].parent;
    }
    false
}

/// The skin joints of a file as a forest: each joint hangs from its nearest ancestor that is a
/// joint.
struct JointForest {
    /// Per node, whether some skin lists it as a joint.
    is_joint: Vec<bool>,
    /// The joint nodes, parents first.
    joints: Vec<usize>,
    /// Per node, its joint children.
    children: Vec<Vec<usize>>,
    /// The joints without a joint ancestor.
    tops: Vec<usize>,
}

impl JointForest {
    /// The joints of every skin of `asset`, as one forest.
    fn of(asset: &GltfAsset) -> JointForest {
        let n = asset.nodes.len();
        let mut is_joint = vec![false; n];
        for skin in &asset.skins {
            for &node in &skin.joints {
                if let Some(j) = is_joint.get_mut(node) {
                    *j = true;
                }
            }
        }
        let joints: Vec<usize> = asset
            .order
            .iter()
            .copied()
            .filter(|&k| is_joint[k])
            .collect();
        let mut forest = JointForest {
            is_joint,
            joints,
            children: vec![Vec::new(); n],
            tops: Vec::new(),
        };
        for &k in &forest.joints {
            match forest.joint_parent(asset, k) {
                Some(p) => forest.children[p].push(k),
                None => forest.tops.push(k),
            }
        }
        forest
    }

    /// The nearest ancestor of `node` that is a joint.
    fn joint_parent(&self, asset: &GltfAsset, node: usize) -> Option<usize> {
        let mut p = asset.nodes[node].parent;
        while let Some(q) = p {
            if self.is_joint[q] {
                return Some(q);
            }
            p = asset.nodes[q].parent;
        }
        None
    }
}

/// Adds to `tree` (the pelvis' subtree, rooted at node `root`) the joints outside it that are
/// attached (module docs), each with its subtree, and returns the joint nodes left out (the
/// floor root above the pelvis, helpers, joints too far from the body), sorted. `position` is a
/// node's bind-pose position.
fn attach_outside(
    asset: &GltfAsset,
    forest: &JointForest,
    tree: &mut Building,
    root: usize,
    position: impl Fn(usize) -> DVec3,
) -> Vec<usize> {
    let body = tree.nodes.clone();
    // Arc length from the pelvis along the bones, per joint of its subtree.
    let mut reach = vec![0.0; asset.nodes.len()];
    for &k in &body {
        if let Some(p) = forest.joint_parent(asset, k).filter(|_| k != root) {
            reach[k] = reach[p] + (position(k) - position(p)).length();
        }
    }
    // The joints outside the pelvis' subtree, parents first: the floor root above it is
    // left out, and each other one is attached with its subtree or left out (module docs).
    let mut left_out = Vec::new();
    for &k in &forest.joints {
        if tree.index_of[k].is_some() {
            continue;
        }
        let name = asset.nodes[k].name.to_ascii_lowercase();
        let helper = HELPER_WORDS.iter().any(|w| name.contains(w));
        let distance = |b: usize| (position(b) - position(k)).length();
        let nearest = body
            .iter()
            .copied()
            .min_by(|&a, &b| distance(a).total_cmp(&distance(b)));
        match nearest {
            Some(b) if !helper && !is_above(asset, k, root) && distance(b) <= reach[b] => {
                tree.add(k, tree.index_of[b], true, &forest.children);
            }
            _ => left_out.push(k),
        }
    }
    left_out.sort_unstable();
    left_out
}

/// The tree as it is built: tree joint → node, parents, attached flags, node → tree joint.
struct Building {
    nodes: Vec<usize>,
    parents: Vec<Option<usize>>,
    attached: Vec<bool>,
    index_of: Vec<Option<usize>>,
}

impl Building {
    /// Adds joint node `node` under tree joint `parent`, and its joint subtree (`children`)
    /// below it, parents first.
    fn add(&mut self, node: usize, parent: Option<usize>, attached: bool, children: &[Vec<usize>]) {
        let mut stack = vec![(node, parent, attached)];
        while let Some((k, p, a)) = stack.pop() {
            let me = self.nodes.len();
            self.index_of[k] = Some(me);
            self.nodes.push(k);
            self.parents.push(p);
            self.attached.push(a);
            for &c in children[k].iter().rev() {
                stack.push((c, Some(me), false));
            }
        }
    }
}

/// The pelvis: the top joint (the one with the most joints below it, if the skin has several),
/// or while that lies in the lowest [`FLOOR_ROOT_FRACTION`] of the height (a floor or rig
/// root), its child with the most joints below it.
pub fn pelvis(
    tops: &[usize],
    children: &[Vec<usize>],
    y: impl Fn(usize) -> f64,
    lowest: f64,
    height: f64,
) -> usize {
    let size = |k: usize| {
        let mut count = 0;
        let mut stack = vec![k];
        while let Some(j) = stack.pop() {
            count += 1;
            stack.extend(children[j].iter().copied());
        }
        count
    };
    let largest = |among: &[usize]| among.iter().copied().max_by_key(|&k| size(k));
    let Some(mut root) = largest(tops) else {
        return 0;
    };
    while y(root) - lowest < FLOOR_ROOT_FRACTION * height {
        match largest(&children[root]) {
            Some(child) => root = child,
            None => break,
        }
    }
    root
}

/// A glTF skin driven by a clip: the target, the rig of its tree and how each node turns.
#[derive(Clone, Debug)]
pub struct GltfDrive {
    pub target: GltfTarget,
    pub rig: Rig,
    pub correspondence: Correspondence,
    turns: Vec<Turn>,
}

impl GltfDrive {
    /// Drives `target` (read from `path`) by clips of `source`, with the inferred
    /// correspondence overridden by a `--joint-map` file (`map`: its text and path). A target
    /// without two legs is an error naming `path`.
    pub fn new(
        source: &Skeleton,
        target: GltfTarget,
        path: &Path,
        map: Option<(&str, &Path)>,
    ) -> Result<GltfDrive, RigError> {
        let source_tree = JointTree::from_skeleton(source);
        let mut source_chains = vec![None; source_tree.len()];
        for (chain, joints) in source_tree.chains() {
            for j in joints {
                source_chains[j] = Some(chain);
            }
        }
        let correspondence = Correspondence::infer_with_map(&target.tree, &source_tree, path, map)?;
        let rig = Rig::cross(
            source,
            &target.tree.to_fitted(path),
            &target.tree,
            &correspondence,
        )?;
        let chords = rig.cross_chords().unwrap_or_default();
        let turns = (0..target.tree.len())
            .map(|j| {
                turn(
                    j,
                    &target.tree,
                    &chords,
                    &correspondence,
                    source,
                    &source_chains,
                )
            })
            .collect();
        Ok(GltfDrive {
            target,
            rig,
            correspondence,
            turns,
        })
    }

    /// Every node's world matrix at the tree's `pose` (from [`Rig::pose`] of this drive's rig)
    /// into `out.global`: a tree joint's node `T(p_j) R(Q_j) L_j`, with `p_j` its posed
    /// position, `Q_j` the rotation from rest of the bone it turns with and `L_j` the linear
    /// part of its rest world matrix; a node below a tree joint `G_parent * L_local` at its
    /// rest local transform; every other node (helpers, the floor root, scene props) at rest.
    pub fn node_globals(&self, asset: &GltfAsset, pose: &GlobalPose, out: &mut Pose) {
        let (rest, bind) = (&self.target.rest, &self.target.bind);
        out.global.resize(rest.len(), DMat4::IDENTITY);
        let mut driven = vec![false; rest.len()];
        for &node in &asset.order {
            let parent = asset.nodes[node].parent;
            out.global[node] = match self.target.joint_of_node[node] {
                Some(j) => {
                    // In the tree's frame, then back into the file's.
                    let back = self.target.facing.conjugate();
                    let q = back * self.rotation(j, pose) * self.target.facing;
                    let linear = DMat3::from_quat(q) * DMat3::from_mat4(bind[node]);
                    driven[node] = true;
                    DMat4::from_cols(
                        linear.x_axis.extend(0.0),
                        linear.y_axis.extend(0.0),
                        linear.z_axis.extend(0.0),
                        (back * pose.ends[j]).extend(1.0),
                    )
                }
                None => match parent.filter(|&p| driven[p]) {
                    Some(p) => {
                        driven[node] = true;
                        out.global[p] * asset.nodes[node].rest.matrix()
                    }
                    None => rest[node],
                },
            };
        }
    }

    /// `Q_j` of tree joint `j`'s node.
    fn rotation(&self, j: usize, pose: &GlobalPose) -> DQuat {
        match self.turns[j] {
            Turn::Root => pose.rotations[0],
            Turn::Child(c) => pose.rotations[c],
            Turn::Source(s) => pose
                .source
                .as_ref()
                .map_or(pose.rotations[j], |source| source.rotations[s]),
            Turn::Own => pose.rotations[j],
        }
    }
}

/// How tree joint `j`'s node turns: the pelvis with the source root; a glTF joint's frame
/// carries the segment that starts at it, so any other joint turns with the target bone to a child that follows a chord (the one on `j`'s chain
/// first); without one, with the source bone starting at `j`'s source joint (the one on the
/// same chain, or the only one); else with the bone ending at `j`.
fn turn(
    j: usize,
    tree: &JointTree,
    chords: &[Option<(usize, usize)>],
    correspondence: &Correspondence,
    source: &Skeleton,
    source_chains: &[Option<Chain>],
) -> Turn {
    if j == 0 {
        return Turn::Root;
    }
    let chain = correspondence.chain_of_target.get(j).copied().flatten();
    let followed: Vec<usize> = (0..tree.len())
        .filter(|&c| tree.parents[c] == Some(j) && chords.get(c).is_some_and(Option::is_some))
        .collect();
    let same_chain = |c: &&usize| correspondence.chain_of_target[**c] == chain && chain.is_some();
    if let Some(&c) = followed.iter().find(same_chain).or(followed.first()) {
        return Turn::Child(c);
    }
    let Some(s) = correspondence.source_of_target.get(j).copied().flatten() else {
        return Turn::Own;
    };
    let source_children: Vec<usize> = (0..source.len())
        .filter(|&b| source.bones[b].parent == Some(s))
        .collect();
    let onward = match source_children.as_slice() {
        [only] => Some(*only),
        several => several
            .iter()
            .copied()
            .find(|&b| source_chains[b].is_some() && source_chains[b] == source_chains[s])
            .or(several.first().copied()),
    };
    onward.map_or(Turn::Own, Turn::Source)
}

#[cfg(test)]
mod tests;
