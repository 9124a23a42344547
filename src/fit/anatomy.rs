//! The mesh's own proportions (docs/rigging.md, "Anatomy"): where the legs branch from the body
//! decides how long the skeleton's legs are, instead of the one height ratio that scales the
//! whole rest skeleton. A character whose legs are 30 % of its height and a human whose legs
//! are 50 % both fit.
//!
//! The first embedding places the root somewhere in the pelvis or belly. Straight down from it,
//! on the mirror plane, the body ends at the **crotch**: the lowest point where the legs are
//! still one body. The hip joints sit a fixed fraction above it ([`CROTCH_OF_HIP`] of the hip's
//! height above the soles, measured on human builds); so the legs below the hips are scaled to
//! put the hips there, and the rest of the skeleton (spine, neck, head, arms) is scaled to fill
//! the height the legs leave. Within each part the skeleton's own proportions still place the
//! joints: knees and elbows land at their limb's fractions.

use glam::{DQuat, DVec3};

use crate::fit::field::SignedDistance;
use crate::fit::neck::{HEAD_OVER_NECK, NECK_TOP, Neck, find_neck};
use crate::fit::skeleton::{FitSkeleton, HEIGHT_RATIO};

/// The crotch's height above the soles as a fraction of the hip joints' height, the skeleton
/// taken at the height [`HEIGHT_RATIO`] gives it. Against true skeletons the crotch lies at 0.89
/// of the hips' height on the demo character (its variants 0.85 to 0.89) and 0.95 on sveta's
/// Pinocchio rig; the fit scales its rest skeleton to 0.92 / 0.96 of a true one's size (the
/// refinement grows the chains back), so 0.89 becomes 0.93 here and a human's legs keep their
/// rest length.
pub const CROTCH_OF_HIP: f64 = 0.93;

/// Scale factors within this fraction of 1 are the spread of human proportions the rest
/// skeleton already covers: the fit keeps the rest proportions (and its first embedding). The
/// demo family measures 0.96 to 1.01, sveta 1.05, the shared cesiumman 0.92, the knight 0.56.
pub const DEAD_BAND: f64 = 0.07;

/// The range a part's scale may take: beyond it the measurement (a skirt's hem taken for the
/// crotch, a root outside the body) is more likely wrong than the character.
pub const SCALE_RANGE: (f64, f64) = (0.4, 2.0);

/// The range of the neck-and-head chain's factor: the head's top is the mesh's, so a cartoon
/// head three times a human's is measured, not guessed.
const CHAIN_RANGE: (f64, f64) = (0.4, 4.0);

/// A leg's first bone is a pelvis bone (the hip lies at its end, not at the root) when it is
/// shorter than this fraction of the leg's rest length (CMU's `hipjoint`: 0.13).
const PELVIS_BONE: f64 = 0.25;

/// An arm is turned to its first embedding's direction before the second embedding when the
/// two differ by more than this many degrees: an arms-down or A-posed mesh fitted with a T-posed
/// skeleton (the search's angle term otherwise holds the arms to their rest direction, and the
/// shoulders sink into the chest to make the arms reach down).
const ARM_TURN: f64 = 30.0;

/// ... and when the first embedding's arm reaches less than this fraction of its rest length
/// from the shoulder: the angle term held it back (arms-down against a T-pose skeleton: 0.62).
/// An arm that turned but reached its hand is left as it is: sveta's, 57 to 59 degrees from CMU
/// 02's at 0.79 to 0.86 of its length, and cesiumman's A-pose, 40 degrees at 0.88 to 0.90,
/// fit as well or better unturned (sveta vs Pinocchio 1.25 % mean, 1.33 % turned).
const ARM_SHORT: f64 = 0.75;

/// The head base's fraction of its chain moves only when the mesh puts it this much (of the
/// chain's length) away from the skeleton's: a human head within the spread of heads keeps
/// the rest proportions (sveta's neck top lies 0.2 of her head chain below CMU's head base), a
/// cartoon head twice as big does not (the shared knight's and cesiumman's: 0.4).
const HEAD_DEAD_BAND: f64 = 0.25;

/// What the mesh says of the skeleton's proportions.
#[derive(Clone, Debug, PartialEq)]
pub struct Proportions {
    /// The crotch's height in the unit frame.
    pub crotch: f64,
    /// The crotch read as a hem ([`HEM_RATIO`]): how much wider the body is above it than the
    /// legs below. The legs and the rest then keep their rest proportions.
    pub hem: Option<f64>,
    /// The factor for the legs below the hips.
    pub legs: f64,
    /// The factor for everything above the hips: spine, neck, head, arms.
    pub upper: f64,
    /// The head: its chain, from the joint the neck leaves (the thorax) to the head's leaf, and
    /// where along that chain the mesh puts the head base (the leaf's parent), as a fraction of
    /// the chain's length; `None` when the skeleton has no head chain or the mesh no neck.
    pub head: Option<Head>,
    /// The spine up to the neck's base, when the skeleton's thorax would lie in the mesh's
    /// neck or head.
    pub torso: Option<Torso>,
}

/// The spine from the root to the joint the neck leaves (CMU's lowerback, upperback and
/// thorax) scaled to end at the mesh's neck base, and the neck-and-head chain above it scaled
/// to fill the span from there to the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Torso {
    /// The joints whose bones form the spine, root excluded.
    pub spine: Vec<usize>,
    pub factor: f64,
    /// The joints whose bones form the neck-and-head chain above it, and their factor.
    pub chain_joints: Vec<usize>,
    pub chain: f64,
}

/// What the fit did with the mesh's proportions, for the fit report (`fit_report.json`'s
/// `proportions`) and `rig`'s stderr.
#[derive(Clone, Debug, PartialEq)]
pub struct ProportionsUsed {
    /// The crotch's height above the mesh's lowest point, as a fraction of the mesh's height.
    pub crotch: f64,
    /// The crotch read as a hem: the body's width above it over the legs' below.
    pub hem: Option<f64>,
    pub legs: f64,
    pub upper: f64,
    /// The head base's fraction of its chain: rest and mesh.
    pub head_base: Option<(f64, f64)>,
    /// The spine's and the neck-and-head chain's factors, when the neck's base moved them.
    pub torso: Option<(f64, f64)>,
    /// Whether the second embedding, at these proportions, is the fit.
    pub applied: bool,
    /// Why it is or is not.
    pub detail: String,
}

impl ProportionsUsed {
    pub fn new(p: &Proportions, bottom: f64, height: f64, applied: bool, detail: String) -> Self {
        ProportionsUsed {
            crotch: (p.crotch - bottom) / height,
            legs: p.legs,
            upper: p.upper,
            head_base: p.head.as_ref().map(|h| (h.rest, h.mesh)),
            torso: p.torso.as_ref().map(|t| (t.factor, t.chain)),
            hem: p.hem,
            applied,
            detail,
        }
    }

    /// One line for stderr.
    pub fn line(&self) -> String {
        let head = match self.head_base {
            Some((rest, mesh)) => format!(
                ", head base at {:.2} of the neck-and-head chain (rest {:.2})",
                mesh, rest
            ),
            None => String::new(),
        };
        let torso = match self.torso {
            Some((spine, chain)) => {
                format!(" (the spine to the neck x{spine:.2}, the neck and head x{chain:.2})")
            }
            None => String::new(),
        };
        let hem = match self.hem {
            Some(r) => format!(
                " (a hem, the body above it {r:.2} times as wide as the legs below: the legs' length not read from it)"
            ),
            None => String::new(),
        };
        format!(
            "the mesh's proportions: crotch at {:.1} % of the height{hem}, legs x{:.2}, the rest x{:.2}{torso}{head}; {}",
            self.crotch * 100.0,
            self.legs,
            self.upper,
            self.detail
        )
    }
}

/// The head chain and the head base's place along it.
#[derive(Clone, Debug, PartialEq)]
pub struct Head {
    pub chain: Vec<usize>,
    /// The head base's fraction of the chain in the rest skeleton.
    pub rest: f64,
    /// The same fraction where the mesh's neck ends.
    pub mesh: f64,
}

impl Proportions {
    /// Whether the factors leave the rest proportions as they are.
    pub fn is_rest(&self) -> bool {
        (self.legs - 1.0).abs() <= DEAD_BAND
            && (self.upper - 1.0).abs() <= DEAD_BAND
            && self.head_moves().is_none()
            && self.torso.is_none()
    }

    /// The head, when its base moves: beyond the dead band, or always with a thorax moved to
    /// the neck's base, whose chain the mesh's neck measured anew.
    fn head_moves(&self) -> Option<&Head> {
        self.head
            .as_ref()
            .filter(|h| self.torso.is_some() || (h.mesh - h.rest).abs() > HEAD_DEAD_BAND)
    }
}

/// The head chain: from the highest central leaf up its parents to the first joint with
/// several searched children, when it has at least two bones.
fn head_chain(skeleton: &FitSkeleton) -> Option<Vec<usize>> {
    let leaf = skeleton.head()?;
    let mut chain = vec![leaf];
    let mut j = leaf;
    while let Some(p) = skeleton.parents[j] {
        chain.push(p);
        if skeleton.searched_children(p).count() >= 2 || skeleton.parents[p].is_none() {
            break;
        }
        j = p;
    }
    chain.reverse();
    (chain.len() >= 3).then_some(chain)
}

/// Cumulative lengths along a polyline, from 0 to its total.
fn cumulative(points: &[DVec3]) -> Vec<f64> {
    let mut out = vec![0.0];
    for w in points.windows(2) {
        out.push(out.last().copied().unwrap_or(0.0) + w[0].distance(w[1]));
    }
    out
}

/// Where the neck ends along the fitted head chain `points` (thorax first, the head's top
/// last), as a fraction of the chain's length: the radius (the field's depth) is sampled along
/// the chain, the head is its widest point, the neck the narrowest before it, and the neck ends
/// where the radius has risen [`NECK_TOP`] of the way from one to the other.
fn neck_top(field: &dyn SignedDistance, points: &[DVec3]) -> Option<f64> {
    const SAMPLES: usize = 200;
    let along = cumulative(points);
    let total = *along.last()?;
    if total <= 0.0 {
        return None;
    }
    let at = |s: f64| {
        let k = along.partition_point(|&a| a < s).clamp(1, points.len() - 1);
        let t = ((s - along[k - 1]) / (along[k] - along[k - 1]).max(1e-12)).clamp(0.0, 1.0);
        points[k - 1].lerp(points[k], t)
    };
    let radius: Vec<f64> = (0..=SAMPLES)
        .map(|i| -field.signed_distance(at(total * i as f64 / SAMPLES as f64)))
        .collect();
    let widest = (0..=SAMPLES).max_by(|&a, &b| radius[a].total_cmp(&radius[b]))?;
    let narrowest = (0..widest).min_by(|&a, &b| radius[a].total_cmp(&radius[b]))?;
    let (r_min, r_max) = (radius[narrowest], radius[widest]);
    if !(r_min > 0.0 && r_max >= HEAD_OVER_NECK * r_min) {
        return None;
    }
    let level = r_min + NECK_TOP * (r_max - r_min);
    let top = (narrowest..=widest).find(|&i| radius[i] >= level)?;
    Some(top as f64 / SAMPLES as f64)
}

/// The head chain and where the mesh's neck ends along it, from the first embedding `unit`:
/// the fallback where the mid-line shows no neck ([`find_neck`]).
fn measure_head(
    field: &dyn SignedDistance,
    skeleton: &FitSkeleton,
    unit: &[DVec3],
) -> Option<Head> {
    let chain = head_chain(skeleton)?;
    let points: Vec<DVec3> = chain.iter().filter_map(|&j| unit.get(j).copied()).collect();
    if points.len() != chain.len() {
        return None;
    }
    let mesh = neck_top(field, &points)?;
    let rest = head_base_fraction(skeleton, &chain)?;
    Some(Head { chain, rest, mesh })
}

/// The head base's fraction of the head chain's length in the rest skeleton.
fn head_base_fraction(skeleton: &FitSkeleton, chain: &[usize]) -> Option<f64> {
    let lengths: Vec<f64> = chain[1..]
        .iter()
        .map(|&j| skeleton.bone_length(j))
        .collect();
    let total: f64 = lengths.iter().sum();
    let last = *lengths.last()?;
    (total > 0.0).then(|| (total - last) / total)
}

/// The spine and the head chain when the skeleton, at the factors the rescaling will use
/// (`legs` and `upper`), would branch its arms and neck above the mesh's neck: its thorax above
/// the neck's narrowest point, in the neck or the head (a cartoon head twice a human's on a
/// short torso). The spine is then scaled to end at the neck's base and the neck-and-head chain
/// to fill the span above it, with the head base at the neck's top. `None` when the thorax lies
/// below the neck, where the rest proportions place it: the neck's base, read from the mesh,
/// lies anywhere from the thorax to the lower neck of human skeletons (CMU's thorax end lies
/// 0.03 to 0.56 of the way from the narrowest neck to the chest's thickness on the shared and
/// demo characters), so it only corrects a thorax that is plainly wrong.
///
/// Heights are above the skeleton's lowest joint, which stands on the mesh's `bottom`; the
/// skeleton spans `span`.
fn thorax_in_neck(
    skeleton: &FitSkeleton,
    legs: &Legs,
    neck: &Neck,
    (legs_factor, upper): (f64, f64),
    bottom: f64,
    span: f64,
) -> Option<(Torso, Option<Head>)> {
    let chain = head_chain(skeleton)?;
    let (thorax, leaf) = (chain[0], *chain.last()?);
    let hip_y = legs.hips.iter().map(|&h| skeleton.rest[h].y).sum::<f64>() / legs.hips.len() as f64;
    let root_y = skeleton.rest[0].y;
    let root = legs_factor * legs.hip_height + upper * (root_y - hip_y);
    let rest_spine = skeleton.rest[thorax].y - root_y;
    let rest_chain = skeleton.rest[leaf].y - skeleton.rest[thorax].y;
    if !(rest_spine > 0.0 && rest_chain > 0.0)
        || root + upper * rest_spine <= neck.narrowest - bottom
    {
        return None;
    }
    let target = neck.base - bottom;
    // A spine that would take a factor outside the range is a neck read where none can be (an
    // arm against the chest of a posed mesh): the head is measured along its chain instead.
    let factor = (target - root) / rest_spine;
    if !(SCALE_RANGE.0..=SCALE_RANGE.1).contains(&factor) {
        return None;
    }
    let mut spine = Vec::new();
    let mut j = thorax;
    while let Some(p) = skeleton.parents[j] {
        spine.push(j);
        j = p;
    }
    let torso = Torso {
        spine,
        factor,
        chain_joints: chain[1..].to_vec(),
        chain: ((span - target) / rest_chain).clamp(CHAIN_RANGE.0, CHAIN_RANGE.1),
    };
    // The head base's share of the chain between the thorax's new place and the top.
    let thorax_at = root + factor * rest_spine;
    let head = (span > thorax_at)
        .then(|| {
            let mesh = ((neck.top - bottom - thorax_at) / (span - thorax_at)).clamp(0.0, 1.0);
            head_base_fraction(skeleton, &chain).map(|rest| Head {
                chain: chain.clone(),
                rest,
                mesh,
            })
        })
        .flatten();
    Some((torso, head))
}

/// The legs of the skeleton: for each searched child of the root whose subtree holds a foot,
/// the joint where the leg leaves the pelvis (the hip) and the subtree's joints below it.
struct Legs {
    hips: Vec<usize>,
    /// Per joint: whether it lies below a hip, in a leg.
    below_hip: Vec<bool>,
    /// The hips' mean rest height above the legs' lowest joint.
    hip_height: f64,
}

fn legs(skeleton: &FitSkeleton) -> Option<Legs> {
    let n = skeleton.len();
    let mut below_hip = vec![false; n];
    let mut hips = Vec::new();
    let (mut hip_y, mut lowest) = (0.0, f64::INFINITY);
    for first in skeleton.searched_children(0) {
        let subtree = subtree(skeleton, first);
        if !subtree.iter().any(|&j| skeleton.foot[j]) {
            continue;
        }
        let leg_length = subtree
            .iter()
            .map(|&j| skeleton.bone_length(j))
            .fold(0.0, f64::max)
            .max(skeleton.reach(first) + skeleton.bone_length(first));
        let hip = if skeleton.bone_length(first) < PELVIS_BONE * leg_length {
            first
        } else {
            0
        };
        hips.push(hip);
        hip_y += skeleton.rest[hip].y;
        for &j in &subtree {
            lowest = lowest.min(skeleton.rest[j].y);
            if j != hip {
                below_hip[j] = true;
            }
        }
    }
    if hips.is_empty() {
        return None;
    }
    let hip_height = hip_y / hips.len() as f64 - lowest;
    (hip_height > 0.0).then_some(Legs {
        hips,
        below_hip,
        hip_height,
    })
}

/// Two hips closer together than this fraction of their rest distance apart were not told
/// apart by the mesh. Measured after the refinement: 0.56 between thighs pressed together, 0.77
/// to 1.02 on the other demo variants, 0.79 to 1.25 on sveta and cesiumman, 1.7 to 2.0 on the
/// knight and the robot; 0.002 in the skirt variant's solid balloon.
const HIPS_TOGETHER: f64 = 0.25;

/// Hips the mesh did not tell apart, put at the rest skeleton's offsets from the root: a skirt
/// or a robe modelled as one closed piece over the legs makes the pelvis one solid mass, the
/// medial path to each knee runs down its middle, and the split puts both hips there, on the
/// mid-line (docs/rigging.md, "Anatomy"). Pinned hips stay at their pins. Returns whether any
/// moved.
pub fn part_hips(skeleton: &FitSkeleton, unit: &mut [DVec3], pins: &[Option<DVec3>]) -> bool {
    let mut parted = false;
    for (h, m) in pelvis_pairs(skeleton) {
        let rest = skeleton.rest[h].distance(skeleton.rest[m]);
        if !(rest > 0.0 && unit[h].distance(unit[m]) < HIPS_TOGETHER * rest) {
            continue;
        }
        for j in [h, m] {
            if pins[j].is_none() {
                unit[j] = unit[0] + (skeleton.rest[j] - skeleton.rest[0]);
                parted = true;
            }
        }
    }
    parted
}

/// The hips at the ends of pelvis bones (a leg's short first bone from the root,
/// [`PELVIS_BONE`]), in pairs of mirror partners, each pair once (lower index first).
fn pelvis_pairs(skeleton: &FitSkeleton) -> Vec<(usize, usize)> {
    let Some(legs) = legs(skeleton) else {
        return Vec::new();
    };
    let hips: Vec<usize> = legs.hips.into_iter().filter(|&h| h != 0).collect();
    hips.iter()
        .filter_map(|&h| {
            skeleton.mirror[h]
                .filter(|&m| m > h && hips.contains(&m))
                .map(|m| (h, m))
        })
        .collect()
}

/// The two hips at the ends of pelvis bones, when the skeleton has exactly two and they are
/// each other's mirror partners (a biped's).
pub fn pelvis_pair(skeleton: &FitSkeleton) -> Option<(usize, usize)> {
    let legs = legs(skeleton)?;
    if legs.hips.iter().filter(|&&h| h != 0).count() != 2 {
        return None;
    }
    pelvis_pairs(skeleton).first().copied()
}

/// Where each limb starts: per arm its shoulder and the arm's first joint below it, per leg its
/// hip and the leg's first joint below it (the root and the leg's first joint, for a leg with
/// no pelvis bone).
pub fn limb_starts(skeleton: &FitSkeleton) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for arm in arms(skeleton) {
        if let Some(first) = arm
            .joints
            .iter()
            .copied()
            .find(|&j| skeleton.parents[j] == Some(arm.pivot))
        {
            out.push((arm.pivot, first));
        }
    }
    if let Some(legs) = legs(skeleton) {
        for first in skeleton.searched_children(0) {
            let leg = subtree(skeleton, first);
            let Some(&hip) = legs.hips.iter().find(|&&h| h == 0 || leg.contains(&h)) else {
                continue;
            };
            if hip == 0 {
                if leg.iter().any(|&j| skeleton.foot[j]) {
                    out.push((0, first));
                }
            } else if let Some(&below) = skeleton.children[hip]
                .iter()
                .find(|&&c| !skeleton.placed_after[c])
            {
                out.push((hip, below));
            }
        }
    }
    out
}

/// `j` and every joint below it.
fn subtree(skeleton: &FitSkeleton, j: usize) -> Vec<usize> {
    let mut out = vec![j];
    let mut k = 0;
    while k < out.len() {
        out.extend(skeleton.children[out[k]].iter().copied());
        k += 1;
    }
    out
}

/// An arm whose first embedding lies turned from its rest direction: posed arms-down or in an
/// A-pose against a T-posed skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmTurn {
    /// The joint the arm turns about (the shoulder: the end of the short bones the arm starts
    /// with, such as a clavicle, or the joint the arm leaves).
    pub pivot: usize,
    /// The joints that turn: the arm below the pivot.
    pub joints: Vec<usize>,
    /// The rotation from the rest arm (pivot to its farthest leaf) to the fitted one.
    pub rotation: DQuat,
    pub degrees: f64,
}

/// One arm of the skeleton: where it turns or stretches, what moves, and its farthest leaf.
struct Arm {
    /// The arm's first joint, a child of the fat joint it leaves: the girdle and the arm below
    /// are its subtree.
    start: usize,
    /// The shoulder: the end of the short bones the arm starts with (CMU's clavicle), or the
    /// joint the arm leaves.
    pivot: usize,
    /// The arm below the pivot.
    joints: Vec<usize>,
    leaf: usize,
}

/// The arms of `skeleton`: the searched children of its fat joints other than the root (CMU's
/// thorax) whose subtrees hold no foot and leave the mirror plane.
fn arms(skeleton: &FitSkeleton) -> Vec<Arm> {
    let mut out = Vec::new();
    for fat in (1..skeleton.len()).filter(|&j| skeleton.fat[j]) {
        for first in skeleton.searched_children(fat) {
            let subtree = subtree(skeleton, first);
            if skeleton.central[first] || subtree.iter().any(|&j| skeleton.foot[j]) {
                continue;
            }
            // The shoulder: past the short bones the arm starts with (CMU's clavicle; a BVH's
            // Spine1-to-LeftShoulder offset and its clavicle), where the first long one starts.
            let arm = skeleton.bone_length(first) + skeleton.reach(first);
            let mut pivot = fat;
            let mut next = Some(first);
            while let Some(j) = next.filter(|&j| skeleton.bone_length(j) < PELVIS_BONE * arm) {
                pivot = j;
                next = skeleton
                    .searched_children(j)
                    .next()
                    .filter(|_| skeleton.searched_children(j).count() == 1);
            }
            let Some(leaf) = farthest_leaf(skeleton, pivot) else {
                continue;
            };
            // Below the shoulder: the short bones before it (a clavicle) keep their direction.
            let below = if subtree.contains(&pivot) {
                self::subtree(skeleton, pivot)
            } else {
                subtree
            };
            let joints = below.into_iter().filter(|&j| j != pivot).collect();
            out.push(Arm {
                start: first,
                pivot,
                joints,
                leaf,
            });
        }
    }
    out
}

/// The arms whose first embedding `unit` lies turned from their rest direction (shoulder to
/// farthest leaf) by more than [`ARM_TURN`] degrees while stopping short ([`ARM_SHORT`]); each
/// with the turn that takes its rest direction onto the embedded one.
pub fn arm_turns(skeleton: &FitSkeleton, unit: &[DVec3]) -> Vec<ArmTurn> {
    let mut out = Vec::new();
    for Arm {
        pivot,
        joints,
        leaf,
        ..
    } in arms(skeleton)
    {
        let (Some(&p), Some(&l)) = (unit.get(pivot), unit.get(leaf)) else {
            continue;
        };
        let rest = (skeleton.rest[leaf] - skeleton.rest[pivot]).normalize_or_zero();
        let fitted = (l - p).normalize_or_zero();
        if rest == DVec3::ZERO || fitted == DVec3::ZERO {
            continue;
        }
        let degrees = rest.dot(fitted).clamp(-1.0, 1.0).acos().to_degrees();
        let reach = (l - p).length() / (skeleton.rest[leaf] - skeleton.rest[pivot]).length();
        if degrees <= ARM_TURN || reach >= ARM_SHORT {
            continue;
        }
        out.push(ArmTurn {
            pivot,
            joints,
            rotation: DQuat::from_rotation_arc(rest, fitted),
            degrees,
        });
    }
    out
}

/// An embedded arm whose leaf stopped short of the extremity it stands for, and the factor
/// about its pivot that takes the leaf there.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmStretch {
    /// The joint the arm stretches from, and the joints that move: the joint the arm leaves
    /// (CMU's thorax) and the whole arm when its girdle lies in line with it
    /// ([`GIRDLE_IN_LINE`]), the shoulder and the arm below it otherwise.
    pub pivot: usize,
    pub joints: Vec<usize>,
    /// The factor on every embedded joint's offset from the pivot.
    pub factor: f64,
}

/// An arm's leaf that stops more than this fraction of the height short of the mesh's
/// extremity (past its local radius) is stretched to it: well under the fit report's
/// `EXTREMITY_LIMIT` (6 %), well over what a good fit leaves (the demo family's arms leave 0 to
/// 0.6 %).
pub const ARM_SHORTFALL: f64 = 0.02;

/// The most an arm stretches: further, the shortfall more likely measures another part (a
/// hand resting on a thigh) than the arm.
const ARM_FACTOR_MAX: f64 = 1.5;

/// A girdle (the short bones an arm starts with: CMU's clavicle) whose direction, from the
/// joint the arm leaves to the shoulder, lies within this many degrees of the arm's (shoulder
/// to leaf) stretches with the arm: a T-posed arm and its clavicle were split along one path,
/// which stopped short for both. The short, wide variant's girdles lie 12° from its arms,
/// sveta's 80° (her arms hang at her sides, and her clavicles keep their length).
const GIRDLE_IN_LINE: f64 = 45.0;

/// The arms of `skeleton` whose embedding `unit` leaves the mesh going on beyond their leaf:
/// `shortfall(leaves)` gives, per leaf, how far (unit frame, past the leaf's radius). Each
/// such arm is scaled so that its reach becomes the embedded reach plus the shortfall: a
/// chain that the distance field held back (a hand thinner than the sphere graph resolves)
/// reaches its extremity, with its joints at their fractions of the limb. An arm in line
/// with its girdle ([`GIRDLE_IN_LINE`]) scales about the joint it leaves, girdle included:
/// the split spread the clavicle along the same path that stopped short (scaled about the
/// shoulder instead, the short, wide variant's shoulders stayed 2 % of the height inside the
/// true ones and its elbows 2.8 %); any other about its shoulder.
pub fn arm_stretches(
    skeleton: &FitSkeleton,
    unit: &[DVec3],
    height: f64,
    shortfall: impl FnOnce(&[usize]) -> Vec<f64>,
) -> Vec<ArmStretch> {
    let arms = arms(skeleton);
    let leaves: Vec<usize> = arms.iter().map(|a| a.leaf).collect();
    let short = shortfall(&leaves);
    arms.into_iter()
        .zip(short)
        .filter_map(|(arm, short)| {
            let (Some(&shoulder), Some(&l)) = (unit.get(arm.pivot), unit.get(arm.leaf)) else {
                return None;
            };
            // A girdle in line with its arm (a T-pose) was spread along the same path as the
            // arm and stretches with it; one the arm turns away from (arms at the sides) keeps
            // its length, the arm stretching about the shoulder.
            let fat = skeleton.parents[arm.start]?;
            let girdle = (shoulder - *unit.get(fat)?).normalize_or_zero();
            let along = (l - shoulder).normalize_or_zero();
            let in_line =
                girdle != DVec3::ZERO && girdle.dot(along) >= GIRDLE_IN_LINE.to_radians().cos();
            let (pivot, joints) = if in_line {
                (fat, subtree(skeleton, arm.start))
            } else {
                (arm.pivot, arm.joints)
            };
            let reach = l.distance(unit[pivot]);
            (short > ARM_SHORTFALL * height && reach > 0.0).then(|| ArmStretch {
                pivot,
                joints,
                factor: ((reach + short) / reach).min(ARM_FACTOR_MAX),
            })
        })
        .collect()
}

/// The embedding `unit` with each arm in `stretches` scaled about its pivot.
pub fn stretch(unit: &mut [DVec3], stretches: &[ArmStretch]) {
    for s in stretches {
        let pivot = unit[s.pivot];
        for &j in &s.joints {
            unit[j] = pivot + s.factor * (unit[j] - pivot);
        }
    }
}

/// The embedded trunk lifted along the height: the root, the spine, the neck and the head move
/// up together; the legs and the arms stay where they were embedded, and the bones that join
/// them to the trunk (CMU's hip joints and clavicles) take up the difference.
#[derive(Clone, Debug, PartialEq)]
pub struct SpineLift {
    /// The lift, unit frame.
    pub lift: f64,
    /// The joints that move, each by its share of the lift: the trunk's by all of it, a leg's
    /// by its height between the leg's lowest joint and the root.
    pub joints: Vec<(usize, f64)>,
}

/// The head's leaf stopping short of the top of the head by more than this fraction of the
/// height (past its local radius) is the trunk sunk as a whole: the search gave the root and
/// the thorax the largest spheres, which a big belly or arms hanging at the sides hold lower
/// than a human's pelvis and chest. The demo family's T-posed heads leave 0.1 to 0.8 % (a
/// short neck or a big head the most), arms-down and big-belly 1.8 %, sveta 1.1 %.
pub const SPINE_SHORTFALL: f64 = 0.01;

/// The lift of the trunk that takes the head's leaf to the extremity it stopped short of
/// (`shortfall(leaves)` as for [`arm_stretches`]) when it stopped short by more than
/// [`SPINE_SHORTFALL`] of the height: by the shortfall, straight up, and at most as far as
/// puts the root above the legs' lowest joint where the rest skeleton at the mesh's full height
/// has it (the search's rest skeleton is [`HEIGHT_RATIO`] of that). Only a trunk that sank
/// lifts: its hips must lie below `hip_target`, the height the mesh's crotch puts them at
/// ([`CROTCH_OF_HIP`]); a head short of a hat, a crest or ears above it, over hips where they
/// belong, stays. `None` with no head, no legs, no crotch measured or nothing to lift.
pub fn spine_lift(
    skeleton: &FitSkeleton,
    unit: &[DVec3],
    height: f64,
    hip_target: Option<f64>,
    shortfall: impl FnOnce(&[usize]) -> Vec<f64>,
) -> Option<SpineLift> {
    let n = skeleton.len();
    let head = skeleton.head()?;
    if unit.len() != n {
        return None;
    }
    let hips = legs(skeleton)?.hips;
    let hip_y = hips.iter().map(|&h| unit[h].y).sum::<f64>() / hips.len() as f64;
    if !(hip_y < hip_target?) {
        return None;
    }
    let short = *shortfall(&[head]).first()?;
    if !(short > SPINE_SHORTFALL * height) {
        return None;
    }
    let mut share = vec![Some(1.0); n];
    let mut lowest = (f64::INFINITY, f64::INFINITY);
    for first in skeleton.searched_children(0) {
        let leg = subtree(skeleton, first);
        if !leg.iter().any(|&j| skeleton.foot[j]) {
            continue;
        }
        let floor = leg.iter().map(|&j| unit[j].y).fold(f64::INFINITY, f64::min);
        let span = unit[0].y - floor;
        for j in leg {
            // The leg stretches between its lowest joint, which stays, and the root.
            share[j] = (span > 0.0).then(|| ((unit[j].y - floor) / span).clamp(0.0, 1.0));
            lowest = (lowest.0.min(unit[j].y), lowest.1.min(skeleton.rest[j].y));
        }
    }
    if !lowest.0.is_finite() {
        return None;
    }
    for arm in arms(skeleton) {
        for j in subtree(skeleton, arm.start) {
            share[j] = None;
        }
    }
    let fitted = unit[0].y - lowest.0;
    let full = (skeleton.rest[0].y - lowest.1) / HEIGHT_RATIO;
    let lift = short.min(full - fitted);
    if !(lift > 0.0) {
        return None;
    }
    let joints = (0..n)
        .filter_map(|j| share[j].filter(|&w| w > 0.0).map(|w| (j, w)))
        .collect();
    Some(SpineLift { lift, joints })
}

/// The embedding `unit` with the trunk lifted by `lift`.
pub fn lift_spine(unit: &mut [DVec3], lift: &SpineLift) {
    for &(j, share) in &lift.joints {
        unit[j].y += share * lift.lift;
    }
}

/// The short bones each arm starts with (CMU's clavicle; a BVH's collar offset and clavicle),
/// from the fat joint the arm leaves to its shoulder, in order outwards: the joints at their
/// ends. Empty for an arm that starts with its long bones.
pub fn shoulder_girdles(skeleton: &FitSkeleton) -> Vec<Vec<usize>> {
    arms(skeleton)
        .into_iter()
        .filter_map(|arm| {
            let mut chain = vec![arm.pivot];
            let mut j = arm.pivot;
            while let Some(p) = skeleton.parents[j] {
                if skeleton.fat[p] {
                    chain.reverse();
                    return Some(chain);
                }
                chain.push(p);
                j = p;
            }
            None
        })
        .filter(|chain| !chain.is_empty() && !skeleton.fat[chain[chain.len() - 1]])
        .collect()
}

/// The embedding `unit` with each shoulder girdle's bones turned back to their rest directions
/// at their embedded lengths: the joints the arm hangs from do not drop with the arm.
pub fn hold_girdles(skeleton: &FitSkeleton, unit: &mut [DVec3], girdles: &[Vec<usize>]) {
    for chain in girdles {
        for &j in chain {
            let Some(p) = skeleton.parents[j] else {
                continue;
            };
            let rest = (skeleton.rest[j] - skeleton.rest[p]).normalize_or_zero();
            let length = unit[j].distance(unit[p]);
            unit[j] = unit[p] + rest * length;
        }
    }
}

/// The searched leaf below `j` farthest from it along the rest bones.
fn farthest_leaf(skeleton: &FitSkeleton, j: usize) -> Option<usize> {
    skeleton.children[j]
        .iter()
        .filter(|&&c| !skeleton.placed_after[c])
        .max_by(|&&a, &&b| {
            (skeleton.bone_length(a) + skeleton.reach(a))
                .total_cmp(&(skeleton.bone_length(b) + skeleton.reach(b)))
        })
        .map(|&c| farthest_leaf(skeleton, c).unwrap_or(c))
}

/// The rest skeleton with each arm in `turns` turned about its pivot.
pub fn repose(skeleton: &FitSkeleton, turns: &[ArmTurn]) -> FitSkeleton {
    let mut out = skeleton.clone();
    for turn in turns {
        let pivot = skeleton.rest[turn.pivot];
        for &j in &turn.joints {
            out.rest[j] = pivot + turn.rotation * (skeleton.rest[j] - pivot);
        }
    }
    out
}

/// The crotch below `root` (unit frame): walking down from the root at `x`, the height where
/// the field first says outside, or, where the thighs press together below the crotch (a
/// realistic mesh standing feet together: its mid-line stays inside), where the mid-line's
/// depth stops falling once the slice across has split into two legs ([`two_legs`]): above
/// the crotch the depth falls as fast as the walk goes down, between pressed thighs barely.
/// `height` is the mesh's. `None` when the root is not inside the body.
pub fn crotch_below(
    field: &dyn SignedDistance,
    root: DVec3,
    x: f64,
    bottom: f64,
    height: f64,
) -> Option<f64> {
    const STEP: f64 = 0.001;
    let depth = |p: DVec3| -field.signed_distance(p);
    let mut p = DVec3::new(x, root.y, root.z);
    if depth(p) <= 0.0 {
        return None;
    }
    let mut split = false;
    // The depths of the last FALL_WINDOW steps, newest last.
    let mut recent = std::collections::VecDeque::with_capacity(FALL_WINDOW + 1);
    while p.y > bottom {
        let next = p - DVec3::Y * STEP;
        let d = depth(next);
        if d <= 0.0 {
            return Some(p.y);
        }
        split = split || two_legs(field, next, d, height);
        recent.push_back(d);
        if recent.len() > FALL_WINDOW {
            let oldest = recent.pop_front().unwrap_or(d);
            if split && oldest - d < FALL_RATE * STEP * FALL_WINDOW as f64 {
                return Some(next.y + STEP * FALL_WINDOW as f64);
            }
        }
        p = next;
    }
    Some(bottom)
}

/// Where the first point of `path` at height `y` lies, walking it from its start; its start
/// while `y` is above it (the root's sphere may lie below the refined root).
fn path_at(path: &[DVec3], y: f64) -> Option<DVec3> {
    let start = *path.first()?;
    if y >= start.y {
        return Some(start);
    }
    path.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        let (lo, hi) = (a.y.min(b.y), a.y.max(b.y));
        (lo <= y && y <= hi && hi > lo).then(|| a.lerp(b, (y - a.y) / (b.y - a.y)))
    })
}

/// The crotch between the legs: walking down from the root's height `top`, the first height
/// where the point halfway between the two legs' medial paths (the first embedding's, root
/// first) is outside the body. Where the legs stand side by side it is the line below the
/// root's crotch; in a stride, a leg forward and a leg back, that line runs down one thigh
/// and this one down the gap between them (docs/rigging.md, "Anatomy"). `None` where a path
/// does not reach down that far.
fn crotch_between(
    field: &dyn SignedDistance,
    [a, b]: &[Vec<DVec3>; 2],
    top: f64,
    bottom: f64,
) -> Option<f64> {
    const STEP: f64 = 0.001;
    let mut y = top;
    while y > bottom {
        let (p, q) = (path_at(a, y)?, path_at(b, y)?);
        if field.signed_distance(p.lerp(q, 0.5)) >= 0.0 {
            return Some(y + STEP);
        }
        y -= STEP;
    }
    None
}

/// How much wider the body is over the band above `crotch` (the widest run across x through
/// the mid-line `x`, at depth `z`, from 1 to 12 % of the `height` above it) than the two legs
/// just below it (3 % of the height below: from the outer edge of the first inside run on one
/// side of the mid-line to that on the other). A crotch reads about 1 (the pelvis over its
/// thighs); a skirt's hem, the body as wide as the skirt over legs that are not, more.
pub fn hem_ratio(
    field: &dyn SignedDistance,
    (x, z): (f64, f64),
    crotch: f64,
    height: f64,
) -> Option<f64> {
    const STEP: f64 = 0.001;
    let reach = 0.4 * height;
    let inside = |dx: f64, y: f64| field.signed_distance(DVec3::new(x + dx, y, z)) < 0.0;
    let out = |side: f64, y: f64, from: f64| {
        let mut d = from;
        while d < reach && inside(side * (d + STEP), y) {
            d += STEP;
        }
        d
    };
    let wide = (1..=12)
        .map(|k| crotch + 0.01 * f64::from(k) * height)
        .filter(|&y| inside(0.0, y))
        .map(|y| out(-1.0, y, 0.0) + out(1.0, y, 0.0))
        .fold(0.0, f64::max);
    let below = crotch - 0.03 * height;
    let leg = |side: f64| {
        let mut d = 0.0;
        while d < reach && !inside(side * d, below) {
            d += STEP;
        }
        let edge = out(side, below, d);
        (edge < reach).then_some(edge)
    };
    let legs = leg(-1.0)? + leg(1.0)?;
    (legs > 0.0).then(|| wide / legs)
}

/// A crotch whose [`hem_ratio`] is at least this is a hem (a skirt's, a robe's): the legs'
/// scale it gives is not taken. The crotches here read 0.87 to 1.16 (1.42 between thighs
/// pressed together, whose legs the rule leaves alone: they measure within the dead band); a
/// balloon skirt to mid-thigh 1.68.
pub const HEM_RATIO: f64 = 1.5;

/// Over this many steps of [`crotch_below`]'s walk, the mid-line's depth falling by less than
/// [`FALL_RATE`] of the way walked is the thighs pressed together, not the crotch's bottom
/// (which the depth falls towards as fast as the walk).
const FALL_WINDOW: usize = 5;
const FALL_RATE: f64 = 0.5;

/// How far across (fraction of the height, each side of the mid-line) [`two_legs`] looks for
/// the legs: past a human's thighs (their middles 4 to 6 % out), short of arms hanging beside
/// them.
const LEGS_ACROSS: f64 = 0.08;

/// The slice across `p` (depth `d`, on the mid-line) has split into two legs when, within
/// [`LEGS_ACROSS`] on each side, the body lies more than twice as deep as on the mid-line.
fn two_legs(field: &dyn SignedDistance, p: DVec3, d: f64, height: f64) -> bool {
    const SAMPLES: usize = 24;
    let deepest = |side: f64| {
        (1..=SAMPLES)
            .map(|k| {
                let dx = side * LEGS_ACROSS * height * k as f64 / SAMPLES as f64;
                -field.signed_distance(p + DVec3::X * dx)
            })
            .fold(f64::NEG_INFINITY, f64::max)
    };
    deepest(-1.0) > 2.0 * d && deepest(1.0) > 2.0 * d
}

/// The proportions the mesh asks of `skeleton`, given the first embedding `unit` (unit frame)
/// and its two legs' medial paths, the mirror plane's `x` (or the root's own), the mesh's
/// lowest point and its height.
pub fn measure(
    field: &dyn SignedDistance,
    skeleton: &FitSkeleton,
    (unit, leg_paths): (&[DVec3], Option<&[Vec<DVec3>; 2]>),
    plane_x: f64,
    bottom: f64,
    height: f64,
) -> Option<Proportions> {
    let legs = legs(skeleton)?;
    // Straight down from the root, or between the legs where that is higher: on a mesh caught
    // mid-stride the line below the root runs down one thigh.
    let mut crotch = crotch_below(field, *unit.first()?, plane_x, bottom, height)?;
    if let Some(between) = leg_paths.and_then(|p| crotch_between(field, p, unit[0].y, bottom)) {
        crotch = crotch.max(between);
    }
    let hip_target = (crotch - bottom) / CROTCH_OF_HIP;
    // The whole leg below the hips, feet included, takes one scale: a short-legged
    // character's feet follow its legs (the shared knight's do).
    let mut legs_scale = (hip_target / legs.hip_height).clamp(SCALE_RANGE.0, SCALE_RANGE.1);
    // Legs that would shorten beyond the dead band below a body much wider than them: the
    // crotch is a hem, and what it says of the legs is not taken.
    let root = *unit.first()?;
    let hem = (legs_scale < 1.0 - DEAD_BAND)
        .then(|| hem_ratio(field, (plane_x, root.z), crotch, height))
        .flatten()
        .filter(|&r| r >= HEM_RATIO);
    if hem.is_some() {
        legs_scale = 1.0;
    }
    // The rest skeleton spans HEIGHT_RATIO of the mesh's height; with the legs scaled, the
    // part above the hips fills what is left of that span.
    let (lowest, highest) = skeleton
        .rest
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
            (a.0.min(p.y), a.1.max(p.y))
        });
    let hip_y = legs.hips.iter().map(|&h| skeleton.rest[h].y).sum::<f64>() / legs.hips.len() as f64;
    let above = highest - hip_y;
    let span = HEIGHT_RATIO * height;
    let upper = if above > 0.0 {
        ((span - legs_scale * (hip_y - lowest)) / above).clamp(SCALE_RANGE.0, SCALE_RANGE.1)
    } else {
        1.0
    };
    // A thorax the mesh's neck shows to be in the neck or the head moves to the neck's base,
    // the head base to the neck's top; otherwise the head base is read along the first
    // embedding's head chain.
    let moves = (legs_scale - 1.0).abs() > DEAD_BAND;
    let used = if moves {
        (legs_scale, upper)
    } else {
        (1.0, 1.0)
    };
    let parts = find_neck(field, plane_x, crotch, bottom + height)
        .and_then(|neck| thorax_in_neck(skeleton, &legs, &neck, used, bottom, span));
    let (torso, head) = match parts {
        Some((torso, head)) => (Some(torso), head),
        None => (None, measure_head(field, skeleton, unit)),
    };
    let p = Proportions {
        crotch,
        legs: legs_scale,
        upper,
        head,
        torso,
        hem,
    };
    Some(p)
}

/// The rest skeleton with its legs below the hips scaled by `legs` about their hips and
/// everything else by `upper` about the hips' mean point, the root kept where it is relative to
/// the hips. Marks (pairs, feet, fat and central joints) stay those of `skeleton`.
pub fn rescale(skeleton: &FitSkeleton, proportions: &Proportions) -> FitSkeleton {
    let Some(legs) = legs(skeleton) else {
        return skeleton.clone();
    };
    let mut out = skeleton.clone();
    let legs_move = (proportions.legs - 1.0).abs() > DEAD_BAND;
    // A head that moves: the chain keeps its length, the head bone (the last) takes the share
    // the mesh gives it and the neck's bones the rest, each in its rest proportion.
    let head_factor = |j: usize| -> f64 {
        let Some(head) = proportions.head_moves() else {
            return 1.0;
        };
        let Some(k) = head.chain[1..].iter().position(|&c| c == j) else {
            return 1.0;
        };
        if k + 2 == head.chain.len() {
            (1.0 - head.mesh) / (1.0 - head.rest).max(1e-9)
        } else {
            head.mesh / head.rest.max(1e-9)
        }
    };
    // Offsets are scaled bone by bone, parents first (joints are numbered parents first), so
    // each bone keeps its direction and takes its part's factor.
    for j in 1..skeleton.len() {
        let Some(p) = skeleton.parents[j] else {
            continue;
        };
        let offset = skeleton.rest[j] - skeleton.rest[p];
        let (legs_factor, upper) = if legs_move {
            (proportions.legs, proportions.upper)
        } else {
            (1.0, 1.0)
        };
        let factor = match &proportions.torso {
            _ if legs.below_hip[j] => legs_factor,
            Some(t) if t.spine.contains(&j) => t.factor,
            Some(t) if t.chain_joints.contains(&j) => t.chain,
            _ => upper,
        };
        out.rest[j] = out.rest[p] + offset * factor * head_factor(j);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::skeleton::tests::stick_figure;

    /// Every joint of `unit` within 1e-12 of the rest skeleton's.
    fn assert_at_rest(unit: &[DVec3], skeleton: &FitSkeleton) {
        for (j, (a, b)) in unit.iter().zip(&skeleton.rest).enumerate() {
            assert!(
                a.distance(*b) < 1e-12,
                "{}: {a} against {b}",
                skeleton.names[j]
            );
        }
    }

    /// A box-shaped field: inside where |p - centre| < half on every axis.
    struct Block {
        lo: DVec3,
        hi: DVec3,
    }

    impl SignedDistance for Block {
        fn signed_distance(&self, p: DVec3) -> f64 {
            let d = (self.lo - p).max(p - self.hi);
            d.max_element()
        }
    }

    #[test]
    fn the_crotch_is_where_the_body_ends_below_the_root() {
        let torso = Block {
            lo: DVec3::new(0.4, 0.3, 0.4),
            hi: DVec3::new(0.6, 0.8, 0.6),
        };
        let y = crotch_below(&torso, DVec3::new(0.5, 0.5, 0.5), 0.5, 0.05, 0.9).unwrap();
        assert!((y - 0.3).abs() <= 0.001, "{y}");
        // A root outside the body says nothing.
        assert_eq!(
            crotch_below(&torso, DVec3::new(0.5, 0.9, 0.5), 0.5, 0.05, 0.9),
            None
        );
    }

    /// A pelvis (a capsule across, its bottom at y 0.47) on two legs 0.04 thick whose middles
    /// lie `apart` each side of the mid-line x = 0.5.
    fn pelvis_on_legs(apart: f64) -> crate::fit::testing::Capsules {
        let leg = |x: f64| (DVec3::new(x, 0.1, 0.5), DVec3::new(x, 0.5, 0.5), 0.04);
        crate::fit::testing::Capsules(vec![
            (
                DVec3::new(0.42, 0.55, 0.5),
                DVec3::new(0.58, 0.55, 0.5),
                0.08,
            ),
            leg(0.5 - apart),
            leg(0.5 + apart),
        ])
    }

    /// A stride: a pelvis (as [`pelvis_on_legs`]'s) on two legs 0.04 thick from (0.5, 0.5, 0.5)
    /// down to y 0.1, one forward to z 0.62, one back to 0.38; the root above the front thigh.
    #[test]
    fn in_a_stride_the_crotch_is_between_the_legs_not_down_the_front_thigh() {
        let foot = |z: f64| DVec3::new(0.5, 0.1, z);
        let top = DVec3::new(0.5, 0.5, 0.5);
        let body = crate::fit::testing::Capsules(vec![
            (
                DVec3::new(0.42, 0.55, 0.5),
                DVec3::new(0.58, 0.55, 0.5),
                0.08,
            ),
            (top, foot(0.62), 0.04),
            (top, foot(0.38), 0.04),
        ]);
        let root = DVec3::new(0.5, 0.58, 0.53);
        // Straight down from the root the walk stays in the front thigh to y 0.26.
        let line = crotch_below(&body, root, 0.5, 0.05, 0.9).unwrap();
        assert!(line < 0.3, "{line}");
        // Halfway between the legs' paths the body ends where the thighs part: each axis 0.3
        // (0.5 - y) off the middle in z, at 0.958 of that across it (the legs lean 16.7°), is
        // a thigh's radius 0.04 away at y = 0.5 - 0.04 / (0.3 * 0.958) = 0.3608, by hand.
        let paths = [vec![root, top, foot(0.62)], vec![root, top, foot(0.38)]];
        let between = crotch_between(&body, &paths, root.y, 0.05).unwrap();
        assert!((between - 0.3608).abs() <= 0.002, "{between}");
        // Walked from above the paths' start (the refined root above its sphere): the same,
        // within a step.
        let from_above = crotch_between(&body, &paths, root.y + 0.05, 0.05).unwrap();
        assert!((from_above - between).abs() <= 0.0011, "{from_above}");
    }

    #[test]
    fn thighs_pressed_together_put_the_crotch_where_the_legs_meet_not_at_the_feet() {
        let root = DVec3::new(0.5, 0.55, 0.5);
        // Apart: the mid-line leaves the body at the pelvis's bottom.
        let apart = crotch_below(&pelvis_on_legs(0.06), root, 0.5, 0.05, 0.9).unwrap();
        assert!((apart - 0.47).abs() <= 0.002, "{apart}");
        // Pressed together (their middles 0.85 of a thickness apart): the mid-line stays
        // 0.006 inside all the way down, and the crotch is where the pelvis's depth falls to
        // the thighs' (y 0.476), not at the feet.
        let pressed = crotch_below(&pelvis_on_legs(0.034), root, 0.5, 0.05, 0.9).unwrap();
        assert!((0.47..0.49).contains(&pressed), "{pressed}");
    }

    #[test]
    fn short_legs_scale_the_legs_down_and_the_upper_body_up() {
        let height = 0.9;
        let skeleton = FitSkeleton::from_input(&stick_figure(), None, height).unwrap();
        let legs = legs(&skeleton).unwrap();
        let bottom = 0.05;
        // A body whose crotch lies at CROTCH_OF_HIP of half the rest hip height: legs half as
        // long as the rest skeleton's.
        let half = 0.5 * legs.hip_height;
        let crotch = bottom + CROTCH_OF_HIP * half;
        let body = Block {
            lo: DVec3::new(0.3, crotch, 0.3),
            hi: DVec3::new(0.7, 0.95, 0.7),
        };
        let root = DVec3::new(0.5, crotch + 0.05, 0.5);
        let p = measure(&body, &skeleton, (&[root], None), 0.5, bottom, height).unwrap();
        assert!((p.legs - 0.5).abs() < 0.01, "{p:?}");
        let scaled = rescale(&skeleton, &p);
        let (lo, hi) = scaled
            .rest
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, q| {
                (a.0.min(q.y), a.1.max(q.y))
            });
        // The whole span is still HEIGHT_RATIO of the height, the legs half as tall.
        assert!(
            (hi - lo - HEIGHT_RATIO * height).abs() < 1e-9,
            "{}",
            hi - lo
        );
        let hip = legs.hips[0];
        let new_hip_height = scaled.rest[hip].y - lo;
        assert!(
            (new_hip_height - p.legs * legs.hip_height).abs() < 1e-9,
            "{new_hip_height} {half}"
        );
        assert!(p.upper > 1.0);
    }
    /// The stick figure with a neck: root, back, chest (where the arms and the neck leave),
    /// neck, head base and the head's top.
    fn stick_figure_with_a_neck() -> FitSkeleton {
        let mut joints = stick_figure();
        let chest = joints.iter().position(|j| j.name == "chest").unwrap();
        let head = joints.iter().position(|j| j.name == "head").unwrap();
        joints[head].position = DVec3::new(0.0, 9.0, 0.0);
        joints[head].name = "neck".into();
        joints.push(crate::formats::pinocchio::InputJoint {
            name: "head".into(),
            position: DVec3::new(0.0, 10.5, 0.0),
            parent: Some(head),
        });
        assert_eq!(joints[head].parent, Some(chest));
        FitSkeleton::from_input(&joints, None, 0.9).unwrap()
    }

    #[test]
    fn a_thorax_the_mesh_shows_in_the_neck_moves_to_the_necks_base() {
        let skeleton = stick_figure_with_a_neck();
        let index = |n: &str| skeleton.names.iter().position(|m| m == n).unwrap();
        let legs = legs(&skeleton).unwrap();
        let (bottom, span) = (0.05, HEIGHT_RATIO * 0.9);
        let lowest = skeleton
            .rest
            .iter()
            .map(|p| p.y)
            .fold(f64::INFINITY, f64::min);
        let above = |j: usize| skeleton.rest[j].y - lowest;
        let chest = index("chest");
        // A neck above the chest, as the rest skeleton has it: nothing moves.
        let high = Neck {
            narrowest: bottom + above(chest) + 0.05,
            top: bottom + above(chest) + 0.08,
            base: bottom + above(chest) + 0.02,
        };
        assert!(thorax_in_neck(&skeleton, &legs, &high, (1.0, 1.0), bottom, span).is_none());
        // A neck below the chest: the chest moves down to the neck's base, the head's top
        // stays at the span's, and the head base goes to the neck's top.
        let low = Neck {
            narrowest: bottom + above(chest) - 0.10,
            top: bottom + above(chest) - 0.07,
            base: bottom + above(chest) - 0.13,
        };
        // A "neck" so low that the spine would shrink below SCALE_RANGE's 0.4 (an arm held
        // against the chest of a posed mesh read as one): not taken.
        let root_above = above(0);
        let chest_above = above(chest);
        let far = bottom + root_above + 0.3 * (chest_above - root_above);
        let misread = Neck {
            narrowest: far + 0.03,
            top: far + 0.06,
            base: far,
        };
        assert!(thorax_in_neck(&skeleton, &legs, &misread, (1.0, 1.0), bottom, span).is_none());
        let (torso, head) =
            thorax_in_neck(&skeleton, &legs, &low, (1.0, 1.0), bottom, span).unwrap();
        let proportions = Proportions {
            crotch: 0.3,
            legs: 1.0,
            upper: 1.0,
            head,
            torso: Some(torso),
            hem: None,
        };
        assert!(!proportions.is_rest());
        let scaled = rescale(&skeleton, &proportions);
        let lowest_after = scaled
            .rest
            .iter()
            .map(|p| p.y)
            .fold(f64::INFINITY, f64::min);
        let at = |j: usize| scaled.rest[j].y - lowest_after + bottom;
        assert!(
            (at(chest) - low.base).abs() < 1e-9,
            "{} {}",
            at(chest),
            low.base
        );
        assert!(
            (at(index("neck")) - low.top).abs() < 1e-9,
            "{}",
            at(index("neck"))
        );
        assert!((at(index("head")) - bottom - span).abs() < 1e-9);
        // The legs keep their length; the arms, outside the spine, keep theirs.
        for j in ["lknee", "lankle", "lelbow", "lwrist"].map(index) {
            assert!((scaled.bone_length(j) - skeleton.bone_length(j)).abs() < 1e-9);
        }
    }

    #[test]
    fn arms_that_hang_short_of_a_t_pose_are_turned_down_at_full_length() {
        let skeleton = FitSkeleton::from_input(&stick_figure(), None, 0.9).unwrap();
        let index = |n: &str| skeleton.names.iter().position(|m| m == n).unwrap();
        // The first embedding as the rest skeleton: nothing turns.
        assert!(arm_turns(&skeleton, &skeleton.rest).is_empty());
        // Both arms hanging straight down from the shoulders, at 0.6 of their length.
        let mut unit = skeleton.rest.clone();
        for side in ["l", "r"] {
            let shoulder = skeleton.rest[index(&format!("{side}shoulder"))];
            for joint in ["elbow", "wrist", "fingers", "thumb"] {
                let j = index(&format!("{side}{joint}"));
                let d = skeleton.rest[j].distance(shoulder);
                unit[j] = shoulder - DVec3::Y * 0.6 * d;
            }
        }
        let turns = arm_turns(&skeleton, &unit);
        assert_eq!(turns.len(), 2, "{turns:?}");
        let posed = repose(&skeleton, &turns);
        for side in ["l", "r"] {
            let turn = turns
                .iter()
                .find(|t| t.pivot == index(&format!("{side}shoulder")))
                .unwrap();
            assert!((turn.degrees - 90.0).abs() < 1e-6, "{turn:?}");
            let shoulder = posed.rest[turn.pivot];
            let fingers = posed.rest[index(&format!("{side}fingers"))];
            let rest_reach = skeleton.rest[index(&format!("{side}fingers"))].distance(shoulder);
            // Straight down, at the rest length; every bone keeps its length.
            assert!((fingers - (shoulder - DVec3::Y * rest_reach)).length() < 1e-9);
            for j in 1..posed.len() {
                assert!((posed.bone_length(j) - skeleton.bone_length(j)).abs() < 1e-9);
            }
        }
    }
    #[test]
    fn an_arm_turns_about_its_shoulder_past_the_short_bones_it_starts_with() {
        // The stick figure with each arm as a BVH has it: the chest, a short offset to a
        // collar joint, a short clavicle to the shoulder, then the long bones. Rebuilt by
        // name, parents first.
        let figure = stick_figure();
        let mut joints: Vec<crate::formats::pinocchio::InputJoint> = Vec::new();
        let position_of = |joints: &[crate::formats::pinocchio::InputJoint], name: &str| {
            joints.iter().position(|j| j.name == name)
        };
        for j in &figure {
            let parent_name = j.parent.map(|p| figure[p].name.clone());
            let mut parent = parent_name.as_deref().and_then(|n| position_of(&joints, n));
            if j.name.ends_with("shoulder") {
                joints.push(crate::formats::pinocchio::InputJoint {
                    name: j.name.replace("shoulder", "collar"),
                    position: DVec3::new(0.2 * j.position.x, 8.0, 0.0),
                    parent,
                });
                parent = Some(joints.len() - 1);
            }
            joints.push(crate::formats::pinocchio::InputJoint {
                name: j.name.clone(),
                position: j.position,
                parent,
            });
        }
        let skeleton = FitSkeleton::from_input(&joints, None, 0.9).unwrap();
        let index = |n: &str| skeleton.names.iter().position(|m| m == n).unwrap();
        let mut unit = skeleton.rest.clone();
        for side in ["l", "r"] {
            let shoulder = skeleton.rest[index(&format!("{side}shoulder"))];
            for joint in ["elbow", "wrist", "fingers", "thumb"] {
                let j = index(&format!("{side}{joint}"));
                unit[j] = shoulder - DVec3::Y * 0.6 * skeleton.rest[j].distance(shoulder);
            }
        }
        let turns = arm_turns(&skeleton, &unit);
        assert_eq!(turns.len(), 2, "{turns:?}");
        for turn in &turns {
            let name = &skeleton.names[turn.pivot];
            assert!(name.ends_with("shoulder"), "turned about {name}");
            let turned: Vec<&str> = turn
                .joints
                .iter()
                .map(|&j| skeleton.names[j].as_str())
                .collect();
            assert!(!turned.iter().any(|n| n.ends_with("collar")), "{turned:?}");
        }
    }

    #[test]
    fn an_arm_that_stopped_short_of_its_hand_stretches_about_the_joint_it_leaves_to_it() {
        let height = 0.9;
        let skeleton = FitSkeleton::from_input(&stick_figure(), None, height).unwrap();
        let index = |n: &str| skeleton.names.iter().position(|m| m == n).unwrap();
        // Both arms, shoulders included, embedded at 0.8 of their rest reach from the chest;
        // the mesh goes on a quarter of the embedded reach beyond the finger tips (by hand:
        // 0.8 R + 0.25 * 0.8 R = R).
        let mut unit = skeleton.rest.clone();
        let mut reach = 0.0;
        let chest = skeleton.rest[index("chest")];
        for side in ["l", "r"] {
            reach = skeleton.rest[index(&format!("{side}fingers"))].distance(chest);
            for joint in ["shoulder", "elbow", "wrist", "fingers", "thumb"] {
                let j = index(&format!("{side}{joint}"));
                unit[j] = chest + 0.8 * (skeleton.rest[j] - chest);
            }
        }
        let short = 0.25 * 0.8 * reach;
        assert!(short > ARM_SHORTFALL * height);
        let stretches = arm_stretches(&skeleton, &unit, height, |leaves| {
            assert_eq!(leaves.len(), 2);
            vec![short; leaves.len()]
        });
        assert_eq!(stretches.len(), 2, "{stretches:?}");
        for s in &stretches {
            assert!((s.factor - 1.25).abs() < 1e-12, "{s:?}");
            assert_eq!(s.pivot, index("chest"));
        }
        stretch(&mut unit, &stretches);
        assert_at_rest(&unit, &skeleton);
        // A leaf within the shortfall's threshold of its extremity stays.
        let close = 0.5 * ARM_SHORTFALL * height;
        assert!(arm_stretches(&skeleton, &unit, height, |l| vec![close; l.len()]).is_empty());
        // Arms hanging straight down from their shoulders, 90 degrees from the girdle (chest
        // to shoulder, along x): they stretch about the shoulder, which stays.
        for side in ["l", "r"] {
            let shoulder = skeleton.rest[index(&format!("{side}shoulder"))];
            for joint in ["elbow", "wrist", "fingers", "thumb"] {
                let j = index(&format!("{side}{joint}"));
                unit[j] = shoulder - DVec3::Y * skeleton.rest[j].distance(shoulder);
            }
        }
        let hanging = arm_stretches(&skeleton, &unit, height, |l| vec![short; l.len()]);
        assert_eq!(hanging.len(), 2, "{hanging:?}");
        for s in &hanging {
            assert!(skeleton.names[s.pivot].ends_with("shoulder"), "{s:?}");
            assert!(!s.joints.contains(&s.pivot));
        }
    }

    #[test]
    fn a_trunk_sunk_below_the_heads_top_lifts_to_it_and_the_legs_stretch_after_it() {
        let height = 0.9;
        let skeleton = FitSkeleton::from_input(&stick_figure(), None, height).unwrap();
        let index = |n: &str| skeleton.names.iter().position(|m| m == n).unwrap();
        // The trunk (root, chest, head) embedded 3 % of the height below its rest place, the
        // legs and the arms where they rest; the mesh goes on that far past the head's leaf.
        let sunk = 0.03 * height;
        let trunk = [index("root"), index("chest"), index("head")];
        let mut unit = skeleton.rest.clone();
        for &j in &trunk {
            unit[j].y -= sunk;
        }
        // The crotch puts the hips a little above where the legs hold them: the trunk sank.
        let hips = skeleton.rest[index("lhip")].y;
        let sank = Some(hips + 0.01 * height);
        let lift = spine_lift(&skeleton, &unit, height, sank, |leaves| {
            assert_eq!(leaves, [index("head")]);
            vec![sunk]
        })
        .unwrap();
        assert!((lift.lift - sunk).abs() < 1e-15, "{lift:?}");
        // By hand, the stick figure's legs stand 5 units from the toes to the root (hip 4.5,
        // knee 2.5, ankle 0.3, toe 0), scaled by `unit` = the rest's toe-to-root span over 5;
        // the sunk root is `sunk` lower, so a leg joint k units above the toes rises by
        // sunk * k * unit / (5 * unit - sunk), the toes not at all. The trunk rises by all of
        // it, the arms not at all.
        let rest = skeleton.rest.clone();
        let toe = rest[index("ltoe")].y;
        let scale = (rest[0].y - toe) / 5.0;
        let leg_rise = |k: f64| sunk * k * scale / (5.0 * scale - sunk);
        let rise = |name: &str| match name {
            "lhip" | "rhip" => leg_rise(4.5),
            "lknee" | "rknee" => leg_rise(2.5),
            "lankle" | "rankle" => leg_rise(0.3),
            // The trunk back at rest; the toes and the arms where they were.
            _ => 0.0,
        };
        lift_spine(&mut unit, &lift);
        for (j, name) in skeleton.names.iter().enumerate() {
            let want = rest[j] + DVec3::new(0.0, rise(name), 0.0);
            assert!(
                unit[j].distance(want) < 1e-12,
                "{name}: {} against {want}",
                unit[j]
            );
        }
        // From the rest pose: a shortfall far beyond what the legs allow lifts the root only as
        // high above the toes as the rest skeleton at the full height holds it: by hand, the
        // rest root stands
        // 5 units of the stick figure's 10 above its toes, and 10 units span HEIGHT_RATIO of
        // the height, so the full-height root stands 0.5 * height above them.
        let unit = rest;
        let lift = spine_lift(&skeleton, &unit, height, sank, |_| vec![height]).unwrap();
        let toes = skeleton.rest[index("ltoe")].y;
        assert!(
            (unit[0].y + lift.lift - toes - 0.5 * height).abs() < 1e-12,
            "{lift:?}"
        );
        // A head within the threshold of its top stays.
        let close = 0.5 * SPINE_SHORTFALL * height;
        assert!(spine_lift(&skeleton, &unit, height, sank, |_| vec![close]).is_none());
        // Hips at or above where the crotch puts them: the head's shortfall is something above
        // it (a hat, ears), not a sunk trunk, and nothing lifts; nor without a crotch.
        let level = Some(hips);
        assert!(spine_lift(&skeleton, &unit, height, level, |_| vec![sunk]).is_none());
        assert!(spine_lift(&skeleton, &unit, height, None, |_| vec![sunk]).is_none());
    }

    #[test]
    fn a_sunk_shoulder_turns_back_to_its_rest_direction_at_its_embedded_length() {
        let skeleton = FitSkeleton::from_input(&stick_figure(), None, 0.9).unwrap();
        let index = |n: &str| skeleton.names.iter().position(|m| m == n).unwrap();
        let girdles = shoulder_girdles(&skeleton);
        // The stick figure's arms start with a short shoulder bone off the chest.
        assert_eq!(girdles.len(), 2, "{girdles:?}");
        for chain in &girdles {
            assert_eq!(chain.len(), 1);
            assert!(skeleton.names[chain[0]].ends_with("shoulder"));
        }
        // The left shoulder sunk 0.05 below the chest, 0.1 out: back to the rest direction
        // (+x) at its embedded length, by hand sqrt(0.1² + 0.05²); the elbow stays.
        let (chest, shoulder, elbow) = (index("chest"), index("lshoulder"), index("lelbow"));
        let mut unit = skeleton.rest.clone();
        unit[shoulder] = unit[chest] + DVec3::new(0.1, -0.05, 0.0);
        let elbow_before = unit[elbow];
        hold_girdles(&skeleton, &mut unit, &girdles);
        let want = unit[chest] + DVec3::X * (0.1f64.powi(2) + 0.05f64.powi(2)).sqrt();
        assert!(unit[shoulder].distance(want) < 1e-12, "{}", unit[shoulder]);
        assert_eq!(unit[elbow], elbow_before);
    }

    #[test]
    fn hips_on_one_point_are_parted_at_their_rest_offsets_and_hips_apart_stay() {
        let skeleton = FitSkeleton::from_input(&stick_figure(), None, 0.9).unwrap();
        let index = |n: &str| skeleton.names.iter().position(|m| m == n).unwrap();
        let (l, r) = (index("lhip"), index("rhip"));
        let free = vec![None; skeleton.len()];
        // The embedding moved 0.1 up from the rest, both hips on one point below the root (a
        // skirt's): each goes to the root plus its rest offset, by hand (±s, -0.5 s, 0) with
        // s the skeleton's scale (the rest hip is one unit out of the stick figure's 2 apart).
        let up = DVec3::new(0.0, 0.1, 0.0);
        let mut unit: Vec<DVec3> = skeleton.rest.iter().map(|&p| p + up).collect();
        let below = unit[0] - DVec3::new(0.0, 0.05, 0.0);
        (unit[l], unit[r]) = (below, below);
        let s = skeleton.rest[l].distance(skeleton.rest[r]) / 2.0;
        assert!(part_hips(&skeleton, &mut unit, &free));
        for (j, side) in [(l, 1.0), (r, -1.0)] {
            let want = unit[0] + DVec3::new(side * s, -0.5 * s, 0.0);
            assert!(unit[j].distance(want) < 1e-12, "{} {want}", unit[j]);
        }
        // Hips apart by more than a quarter of their rest distance stay where they are.
        let mut apart: Vec<DVec3> = skeleton.rest.iter().map(|&p| p + up).collect();
        apart[l].x = apart[0].x + 0.3 * s;
        apart[r].x = apart[0].x - 0.3 * s;
        let before = apart.clone();
        assert!(!part_hips(&skeleton, &mut apart, &free));
        assert_eq!(apart, before);
        // A pinned hip stays at its pin; its partner is parted.
        let mut pinned: Vec<DVec3> = skeleton.rest.clone();
        (pinned[l], pinned[r]) = (below, below);
        let mut pins = free.clone();
        pins[l] = Some(below);
        assert!(part_hips(&skeleton, &mut pinned, &pins));
        assert_eq!(pinned[l], below);
        assert!(pinned[r].distance(pinned[0] + DVec3::new(-s, -0.5 * s, 0.0)) < 1e-12);
    }
}
