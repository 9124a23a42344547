//! Which joint of a source skeleton (the clip's ASF or BVH) each joint of a target skeleton of
//! another kind corresponds to: other names, another bone count (docs/math.md §11.2).
//!
//! Both skeletons are seen as [`JointTree`]s: joints with parents and rest positions, joint 0
//! the root (the pelvis). Each tree is cut into five chains: the two legs (the chains from the
//! root to the lowest leaf on each side), the spine (from the root to the highest remaining
//! leaf: back, neck, head) and the two arms (from the spine to the leaf farthest out on each
//! side). Left is +x: the characters face +z. Target and source joints of the same chain are
//! aligned in order by a dynamic programme that minimises the summed distances between their
//! places on the chain ([`JointTree::chain_coordinates`]), a target joint farther than
//! [`SKIP_COST`] from every candidate staying unmatched (and leaving a joint out costs
//! [`LEAVE_OUT_COST`], more than any pair, so a joint with a candidate in reach is paired). Names come first: where both joints have a role from their names
//! ([`crate::rig::names`]), only joints at the same point may be paired (cost 0), so names
//! decide and geometry fills in the joints whose names say nothing (`Bone_12`).

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use crate::formats::pinocchio::{FittedJoint, FittedSkeleton};
use crate::rig::RigError;
use crate::rig::names::{Part, Role, Side, role_of};
use crate::rig::skeleton::Skeleton;

/// A target joint is left unmatched rather than paired with a source joint whose arc length
/// differs by more than this (a fraction of the leg, spine or arm length, §11.2).
pub const SKIP_COST: f64 = 0.2;

/// How a tree's names label its joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Naming {
    /// Joint k is named after the bone that ends there (ASF bones, `joint_names.txt`).
    BoneEnd,
    /// Joint k is named after the segment that starts there (BVH joints, Pinocchio input
    /// skeletons: `LeftUpLeg` is the hip).
    JointStart,
}

/// A skeleton as joints: names, parents (joint 0 the root, parents first) and rest positions.
#[derive(Clone, Debug)]
pub struct JointTree {
    pub names: Vec<String>,
    pub parents: Vec<Option<usize>>,
    pub positions: Vec<DVec3>,
    pub naming: Naming,
}

/// The five chains a humanoid is cut into.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Chain {
    LeftLeg,
    RightLeg,
    Spine,
    LeftArm,
    RightArm,
}

impl Chain {
    pub const ALL: [Chain; 5] = [
        Chain::LeftLeg,
        Chain::RightLeg,
        Chain::Spine,
        Chain::LeftArm,
        Chain::RightArm,
    ];

    pub fn describe(self) -> &'static str {
        match self {
            Chain::LeftLeg => "left leg",
            Chain::RightLeg => "right leg",
            Chain::Spine => "spine",
            Chain::LeftArm => "left arm",
            Chain::RightArm => "right arm",
        }
    }
}

/// A point of the body: where segment `part` starts, or (`tip`) where it ends with nothing
/// after it (the head top, the toe tip, the finger tips).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Point {
    side: Side,
    part: Part,
    tip: bool,
}

/// The part that starts where `part` ends, along its chain.
fn next_part(part: Part) -> Option<Part> {
    Some(match part {
        Part::HipJoint => Part::Thigh,
        Part::Thigh => Part::Shin,
        Part::Shin => Part::Foot,
        Part::Foot => Part::Toe,
        Part::LowerBack => Part::UpperBack,
        Part::UpperBack => Part::Thorax,
        Part::Thorax => Part::LowerNeck,
        Part::LowerNeck => Part::UpperNeck,
        Part::UpperNeck => Part::Head,
        Part::Clavicle => Part::UpperArm,
        Part::UpperArm => Part::Forearm,
        Part::Forearm => Part::Wrist,
        Part::Wrist => Part::Hand,
        Part::Hand => Part::Fingers,
        Part::Hips | Part::Toe | Part::Head | Part::Fingers | Part::Thumb => return None,
    })
}

/// The points every humanoid has: hip, knee, ankle, shoulder, elbow, wrist, the back, the
/// neck's base, the head's base and top. A geometric pairing with a source joint at another
/// point (the ball of the foot, the base of the hand) costs [`MINOR_POINT_COST`] more, so that a
/// target's ankle goes to the source's ankle rather than to its toes a few centimetres away.
fn is_major(point: Point) -> bool {
    match point.part {
        Part::Thigh | Part::Shin | Part::Foot | Part::UpperBack | Part::Thorax => !point.tip,
        Part::LowerNeck | Part::UpperArm | Part::Forearm | Part::Wrist => !point.tip,
        Part::Head => true,
        _ => false,
    }
}

/// What leaving a target joint out costs the alignment: more than any pair it could have had
/// (at most [`SKIP_COST`]), so that a joint with a candidate in reach is paired whenever the
/// order allows. At [`SKIP_COST`] itself the alignment could trade a near joint for a slightly
/// nearer pair further down the chain: CesiumMan's ankle, 0.08 from the capture's, was left
/// out for its toe at 0.03 from it (0.234 against 0.237 in all), and the shin followed the
/// thigh.
pub const LEAVE_OUT_COST: f64 = 2.0 * SKIP_COST;

/// See [`is_major`]: half of [`SKIP_COST`].
pub const MINOR_POINT_COST: f64 = 0.03;

/// The point a joint's name puts it at, if the name says anything.
fn point_of(name: &str, naming: Naming) -> Option<Point> {
    let Role { side, part } = role_of(name)?;
    let start = |part| Point {
        side,
        part,
        tip: false,
    };
    Some(match naming {
        Naming::JointStart => start(part),
        Naming::BoneEnd => match next_part(part) {
            Some(next) => start(next),
            None => Point {
                side,
                part,
                tip: true,
            },
        },
    })
}

impl JointTree {
    /// An ASF (or BVH-converted) skeleton: joint k is the end of bone k.
    pub fn from_skeleton(skeleton: &Skeleton) -> JointTree {
        JointTree {
            names: skeleton.bones.iter().map(|b| b.name.clone()).collect(),
            parents: skeleton.bones.iter().map(|b| b.parent).collect(),
            positions: skeleton.rest_joints(),
            naming: Naming::BoneEnd,
        }
    }

    /// The tree as a fitted skeleton (what [`crate::rig::Rig::cross`] binds to), named after
    /// `path`: the inverse of [`JointTree::from_fitted`] for a tree read from another format
    /// (a glTF skin, a BVH's rest pose).
    pub fn to_fitted(&self, path: &Path) -> FittedSkeleton {
        FittedSkeleton {
            path: path.to_path_buf(),
            joints: self
                .positions
                .iter()
                .zip(&self.parents)
                .map(|(&position, &parent)| FittedJoint { position, parent })
                .collect(),
        }
    }

    /// A fitted `skeleton.out` with the names of its joints, when known (`joint_k` otherwise,
    /// which says nothing).
    pub fn from_fitted(
        fitted: &FittedSkeleton,
        names: Option<&[String]>,
        naming: Naming,
    ) -> JointTree {
        let n = fitted.joints.len();
        JointTree {
            names: (0..n)
                .map(|j| {
                    names
                        .and_then(|names| names.get(j).cloned())
                        .unwrap_or_else(|| format!("joint_{j}"))
                })
                .collect(),
            parents: fitted.joints.iter().map(|j| j.parent).collect(),
            positions: fitted.joints.iter().map(|j| j.position).collect(),
            naming,
        }
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The joints from the root (excluded) down to `joint` (included).
    fn path_to(&self, joint: usize) -> Vec<usize> {
        let mut path = Vec::new();
        let mut j = Some(joint);
        while let Some(k) = j.filter(|&k| k != 0) {
            path.push(k);
            j = self.parents.get(k).copied().flatten();
        }
        path.reverse();
        path
    }

    /// `top - bottom` of the rest joints.
    pub fn height(&self) -> f64 {
        let (lo, hi) = self
            .positions
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.y), hi.max(p.y))
            });
        hi - lo
    }

    /// The root's rest height above the lowest joint: the leg length the root translation is
    /// scaled by (docs/math.md §11.4).
    pub fn leg_length(&self) -> f64 {
        let lowest = self
            .positions
            .iter()
            .map(|p| p.y)
            .fold(f64::INFINITY, f64::min);
        self.positions.first().map_or(0.0, |root| root.y - lowest)
    }

    /// The joints of each chain, root side first (empty where the tree has none).
    pub fn chains(&self) -> Vec<(Chain, Vec<usize>)> {
        let n = self.len();
        let Some(&root) = self.positions.first() else {
            return Vec::new();
        };
        let mut is_parent = vec![false; n];
        for p in self.parents.iter().flatten() {
            if *p < n {
                is_parent[*p] = true;
            }
        }
        let leaves: Vec<usize> = (1..n).filter(|&j| !is_parent[j]).collect();
        let mut claimed = vec![false; n];
        claimed[0] = true;
        let mut out = Vec::new();
        // The unclaimed part of the path to `leaf` (the claimed joints are its prefix).
        let claim = |leaf: usize, claimed: &mut Vec<bool>| {
            let path: Vec<usize> = self
                .path_to(leaf)
                .into_iter()
                .filter(|&j| !claimed[j])
                .collect();
            for &j in &path {
                claimed[j] = true;
            }
            path
        };
        let y = |j: usize| self.positions[j].y;
        let x = |j: usize| self.positions[j].x - root.x;
        for (chain, left) in [(Chain::LeftLeg, true), (Chain::RightLeg, false)] {
            let foot = leaves
                .iter()
                .copied()
                .filter(|&j| y(j) < root.y && (x(j) > 0.0) == left && x(j) != 0.0)
                .min_by(|&a, &b| y(a).total_cmp(&y(b)));
            if let Some(foot) = foot {
                out.push((chain, claim(foot, &mut claimed)));
            }
        }
        let head = leaves
            .iter()
            .copied()
            .filter(|&j| !claimed[j] && y(j) > root.y)
            .max_by(|&a, &b| y(a).total_cmp(&y(b)));
        let Some(head) = head else {
            return out;
        };
        let spine = claim(head, &mut claimed);
        let on_spine = |j: usize| spine.contains(&j);
        for (chain, left) in [(Chain::LeftArm, true), (Chain::RightArm, false)] {
            let hand = leaves
                .iter()
                .copied()
                .filter(|&j| {
                    !claimed[j]
                        && (x(j) > 0.0) == left
                        && x(j) != 0.0
                        && self.path_to(j).iter().any(|&k| on_spine(k))
                })
                .max_by(|&a, &b| x(a).abs().total_cmp(&x(b).abs()));
            if let Some(hand) = hand {
                out.push((chain, claim(hand, &mut claimed)));
            }
        }
        out.push((Chain::Spine, spine));
        out
    }

    /// The last joints of the two leg chains (left, right), if the tree has both.
    pub fn feet(&self) -> Option<[usize; 2]> {
        let chains = self.chains();
        let end = |leg: Chain| {
            chains
                .iter()
                .find(|(c, _)| *c == leg)
                .and_then(|(_, joints)| joints.last().copied())
        };
        Some([end(Chain::LeftLeg)?, end(Chain::RightLeg)?])
    }

    /// Where each joint of `chain` sits, as a point comparable across skeletons of other
    /// proportions and rest poses:
    /// - legs: height and forward offset (y, z) relative to the root over the leg length (x is
    ///   left out: CMU's rest legs are spread by 20°, other skeletons' are not);
    /// - spine: the position relative to the root over the spine's height;
    /// - arms, which may rest in a T or an A pose: the arc length from the chain's start (its
    ///   first joint's parent) over the arm's length, as the x of a point. The arm's length
    ///   runs to the wrist where names place one, else to the chain's last joint.
    fn chain_coordinates(&self, kind: Chain, chain: &[usize]) -> Vec<DVec3> {
        let root = self.positions[0];
        let leg = self.leg_length().max(f64::MIN_POSITIVE);
        let spine = chain
            .iter()
            .map(|&j| self.positions[j].y - root.y)
            .fold(f64::MIN_POSITIVE, f64::max);
        let mut s = 0.0;
        let arcs: Vec<f64> = chain
            .iter()
            .map(|&j| {
                let p = self.parents[j].unwrap_or(0);
                s += (self.positions[j] - self.positions[p]).length();
                s
            })
            .collect();
        let wrist = chain.iter().position(|&j| {
            point_of(&self.names[j], self.naming).is_some_and(|p| p.part == Part::Wrist && !p.tip)
        });
        let arm = wrist
            .or(chain.len().checked_sub(1))
            .map_or(1.0, |i| arcs[i])
            .max(f64::MIN_POSITIVE);
        chain
            .iter()
            .zip(&arcs)
            .map(|(&j, &arc)| {
                let d = self.positions[j] - root;
                match kind {
                    Chain::LeftArm | Chain::RightArm => DVec3::new(arc / arm, 0.0, 0.0),
                    Chain::Spine => d / spine,
                    Chain::LeftLeg | Chain::RightLeg => DVec3::new(0.0, d.y, d.z) / leg,
                }
            })
            .collect()
    }
}

/// How a pair was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Found {
    /// Both joints' names put them at the same point of the body.
    Names,
    /// Arc length along the same chain.
    Geometry,
    /// `--joint-map`.
    JointMap,
}

/// Per target joint, the source joint it corresponds to (joint 0 ↔ joint 0 always).
#[derive(Clone, Debug, PartialEq)]
pub struct Correspondence {
    pub source_of_target: Vec<Option<usize>>,
    pub found: Vec<Option<Found>>,
    /// The chain of each target joint, if it lies on one.
    pub chain_of_target: Vec<Option<Chain>>,
}

impl Correspondence {
    /// The correspondence inferred from names and geometry, overridden by a `--joint-map` file
    /// (`map`: its text and path, docs/math.md §11.2) where one is given: what every target of
    /// a cross-skeleton drive (a `skeleton.out`, a glTF skin, a BVH) is paired by.
    pub fn infer_with_map(
        target: &JointTree,
        source: &JointTree,
        target_path: &Path,
        map: Option<(&str, &Path)>,
    ) -> Result<Correspondence, RigError> {
        let mut correspondence = Correspondence::infer(target, source, target_path)?;
        if let Some((text, map_path)) = map {
            correspondence.apply_joint_map(text, map_path, target, source)?;
        }
        Ok(correspondence)
    }

    /// Infers the correspondence (module docs). A target without both legs cannot walk and is
    /// an error naming `target_path`.
    pub fn infer(
        target: &JointTree,
        source: &JointTree,
        target_path: &Path,
    ) -> Result<Correspondence, RigError> {
        let shape = |detail: String| RigError::TargetShape {
            path: target_path.to_path_buf(),
            detail,
        };
        let (th, sh) = (target.height(), source.height());
        if !(th > 0.0 && th.is_finite() && sh > 0.0 && sh.is_finite()) {
            return Err(shape(
                "the skeleton has no height (all joints at one y)".into(),
            ));
        }
        let target_chains = target.chains();
        let source_chains = source.chains();
        for leg in [Chain::LeftLeg, Chain::RightLeg] {
            if !target_chains.iter().any(|(c, _)| *c == leg) {
                return Err(shape(format!(
                    "no {} found: expected a chain from the root (joint 0) down to a leaf below it on the {} side (x {} 0); a clip cannot walk on this skeleton",
                    leg.describe(),
                    if leg == Chain::LeftLeg {
                        "left"
                    } else {
                        "right"
                    },
                    if leg == Chain::LeftLeg { ">" } else { "<" },
                )));
            }
        }
        let n = target.len();
        let mut out = Correspondence {
            source_of_target: vec![None; n],
            found: vec![None; n],
            chain_of_target: vec![None; n],
        };
        if n > 0 && !source.is_empty() {
            out.source_of_target[0] = Some(0);
            out.found[0] = Some(Found::Geometry);
        }
        for (chain, t_joints) in &target_chains {
            for &j in t_joints {
                out.chain_of_target[j] = Some(*chain);
            }
            let Some((_, s_joints)) = source_chains.iter().find(|(c, _)| c == chain) else {
                continue;
            };
            let t_points: Vec<Option<Point>> = t_joints
                .iter()
                .map(|&j| point_of(&target.names[j], target.naming))
                .collect();
            let s_points: Vec<Option<Point>> = s_joints
                .iter()
                .map(|&j| point_of(&source.names[j], source.naming))
                .collect();
            let t_u = target.chain_coordinates(*chain, t_joints);
            let s_u = source.chain_coordinates(*chain, s_joints);
            let cost = |i: usize, k: usize| match (t_points[i], s_points[k]) {
                (Some(a), Some(b)) => (a == b).then_some((0.0, Found::Names)),
                (_, b) => {
                    let minor = b.is_some_and(|b| !is_major(b));
                    let d = (t_u[i] - s_u[k]).length() + if minor { MINOR_POINT_COST } else { 0.0 };
                    (d <= SKIP_COST).then_some((d, Found::Geometry))
                }
            };
            for (i, k, how) in align(t_joints.len(), s_joints.len(), cost) {
                out.source_of_target[t_joints[i]] = Some(s_joints[k]);
                out.found[t_joints[i]] = Some(how);
            }
        }
        Ok(out)
    }

    /// The table `--print-joint-map` writes and `-v` prints: one line per target joint,
    /// `target_joint source_bone` (`-` where unmatched), with the chain and how it was found
    /// as a comment.
    pub fn to_joint_map(&self, target: &JointTree, source: &JointTree) -> String {
        let mut text = String::from(
            "# target_joint source_bone: the source (ASF or BVH) bone ending at the target joint; - for none\n",
        );
        for (j, name) in target.names.iter().enumerate() {
            let bone = self.source_of_target[j]
                .and_then(|k| source.names.get(k))
                .map_or("-", String::as_str);
            let chain = self.chain_of_target[j].map_or("", Chain::describe);
            let how = match self.found[j] {
                Some(Found::Names) => "names",
                Some(Found::Geometry) => "geometry",
                Some(Found::JointMap) => "joint map",
                None => "unmatched",
            };
            let _ = writeln!(text, "{name} {bone} # joint {j}, {chain}, {how}");
        }
        text
    }

    /// Applies a `--joint-map` file (docs/math.md §11.2): each line `target_joint source_bone`,
    /// the target joint by name or index, the source bone by name, `-` to leave the joint
    /// unmatched; `#` starts a comment. Joints the file does not list keep the inferred match.
    pub fn apply_joint_map(
        &mut self,
        text: &str,
        path: &Path,
        target: &JointTree,
        source: &JointTree,
    ) -> Result<(), RigError> {
        for (index, raw) in text.lines().enumerate() {
            let line = index + 1;
            let error = |detail: String| RigError::CorrespondenceMap {
                path: path.to_path_buf(),
                line,
                detail,
            };
            let content = raw.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let tokens: Vec<&str> = content.split_whitespace().collect();
            let [joint, bone] = tokens[..] else {
                return Err(error(format!(
                    "expected `target_joint source_bone`, found {} fields in `{content}`",
                    tokens.len()
                )));
            };
            let j = target
                .names
                .iter()
                .position(|n| n == joint)
                .or_else(|| joint.parse::<usize>().ok().filter(|&j| j < target.len()))
                .ok_or_else(|| {
                    error(format!(
                        "the target skeleton has no joint `{joint}` (a name or an index below {})",
                        target.len()
                    ))
                })?;
            let k = if bone == "-" {
                None
            } else {
                Some(source.names.iter().position(|n| n == bone).ok_or_else(|| {
                    error(format!(
                        "the source skeleton has no bone `{bone}` (its bones: {})",
                        source.names.join(", ")
                    ))
                })?)
            };
            if j == 0 && k != Some(0) {
                return Err(error(
                    "the target root (joint 0) always corresponds to the source root".into(),
                ));
            }
            self.source_of_target[j] = k;
            self.found[j] = k.map(|_| Found::JointMap);
        }
        for (j, k) in self.source_of_target.iter().enumerate() {
            if let Some(k) = k
                && let Some(other) = self.source_of_target[..j]
                    .iter()
                    .position(|o| o == &Some(*k))
            {
                return Err(RigError::CorrespondenceMap {
                    path: path.to_path_buf(),
                    line: 0,
                    detail: format!(
                        "target joints `{}` and `{}` both correspond to source bone `{}`",
                        target.names[other], target.names[j], source.names[*k]
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Whether `text` is in the `--joint-map` format of this module (two fields a line) rather than
/// `joint_names.txt`'s four, so one flag can take either.
pub fn is_correspondence_map(text: &str) -> bool {
    let mut lines = text
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .peekable();
    lines.peek().is_some() && lines.all(|l| l.split_whitespace().count() == 2)
}

/// The order-keeping pairing of `n` target with `m` source joints of least cost: a target joint
/// left out costs [`LEAVE_OUT_COST`], a source joint left out nothing, a pair `cost(i, k)`
/// (`None`: not allowed).
fn align(
    n: usize,
    m: usize,
    cost: impl Fn(usize, usize) -> Option<(f64, Found)>,
) -> Vec<(usize, usize, Found)> {
    // best[i][k]: least cost of the first i target and first k source joints.
    let mut best = vec![vec![f64::INFINITY; m + 1]; n + 1];
    best[0].fill(0.0);
    for i in 1..=n {
        best[i][0] = best[i - 1][0] + LEAVE_OUT_COST;
        for k in 1..=m {
            let mut b = (best[i - 1][k] + LEAVE_OUT_COST).min(best[i][k - 1]);
            if let Some((c, _)) = cost(i - 1, k - 1) {
                b = b.min(best[i - 1][k - 1] + c);
            }
            best[i][k] = b;
        }
    }
    let mut pairs = Vec::new();
    let (mut i, mut k) = (n, m);
    while i > 0 {
        if k > 0
            && let Some((c, how)) = cost(i - 1, k - 1)
            && best[i][k] == best[i - 1][k - 1] + c
        {
            pairs.push((i - 1, k - 1, how));
            i -= 1;
            k -= 1;
        } else if k > 0 && best[i][k] == best[i][k - 1] {
            k -= 1;
        } else {
            i -= 1;
        }
    }
    pairs.reverse();
    pairs
}

#[cfg(test)]
mod tests;
