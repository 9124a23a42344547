//! Continuous refinement of the split embedding: gradient descent with a backtracking line
//! search on `15000·surface + 1·length + 2·angle + 1·symmetry`, first over all joints at
//! once, then joint by joint (docs/rigging.md, "Refinement"). A step is taken only when it
//! lowers the energy, so the energy never rises.

use glam::DVec3;

use crate::fit::field::SignedDistance;
use crate::fit::skeleton::TAU;

/// The weights of the energy's four terms: Baran and Popović's, except length (theirs is 0.25).
/// At 0.25 our relative shortfall term cannot move a joint against the medial term, and the
/// chains stay where the split put them, short of their extremities; at 1 the limbs reach their
/// rest lengths (docs/rigging.md, "Refinement", has the figures for 0.25, 1 and 2).
pub const SURFACE_WEIGHT: f64 = 15000.0;
pub const LENGTH_WEIGHT: f64 = 1.0;
pub const ANGLE_WEIGHT: f64 = 2.0;
pub const SYMMETRY_WEIGHT: f64 = 1.0;

/// Samples along each bone for the surface term, ends included.
const SAMPLES: usize = 8;

/// A bone should stay this deep inside the mesh (unit frame).
const MARGIN: f64 = 2.0 * TAU;

/// The share of the local medial radius a sample may stray from the chain's medial path
/// before it costs anything, and the weight of straying relative to leaving the mesh.
const MEDIAL_SLACK: f64 = 0.5;
const MEDIAL_SHARE: f64 = 0.25;

/// A reversal of a bone against its discrete direction costs this much more than a right angle.
const REVERSAL: f64 = 10.0;

/// Central differences step for the numeric gradient (unit frame).
const STEP: f64 = 1e-5;

/// One bone of the energy: from its parent joint to `joint`.
#[derive(Clone, Debug)]
pub struct RefinedBone {
    pub joint: usize,
    pub parent: usize,
    /// The length below which the bone is too short: its rest proportion at the embedding's scale.
    pub target_length: f64,
    /// Its direction in the discrete embedding (unit, or zero when it had none).
    pub direction: DVec3,
    /// The medial path of its chain: sphere centres and radii, in order.
    pub medial: Vec<(DVec3, f64)>,
}

/// The energy of a set of joint positions.
pub struct Energy<'a> {
    pub distance: &'a dyn SignedDistance,
    pub bones: Vec<RefinedBone>,
    /// Pairs of indices into `bones` that should have equal lengths.
    pub pairs: Vec<(usize, usize)>,
    /// On a symmetric mesh: joints that should lie at each other's mirror images.
    pub mirrored: Option<MirroredJoints>,
}

/// A soft mirror term, `weight · |mirror(x[a]) − x[b]|²` per pair `(a, b)` of joint indices:
/// soft, so that a mesh symmetric overall but posed a little asymmetrically (an arm held
/// higher) is followed where its surface insists (docs/rigging.md, "Symmetry").
#[derive(Clone, Debug)]
pub struct MirroredJoints {
    pub plane: f64,
    pub weight: f64,
    pub pairs: Vec<(usize, usize)>,
}

impl MirroredJoints {
    fn pair_value(&self, x: &[DVec3], a: usize, b: usize) -> f64 {
        let m = DVec3::new(2.0 * self.plane - x[a].x, x[a].y, x[a].z);
        self.weight * m.distance_squared(x[b])
    }

    fn value(&self, x: &[DVec3]) -> f64 {
        self.pairs
            .iter()
            .map(|&(a, b)| self.pair_value(x, a, b))
            .sum()
    }

    fn value_touching(&self, x: &[DVec3], joints: &[usize]) -> f64 {
        self.pairs
            .iter()
            .filter(|(a, b)| joints.contains(a) || joints.contains(b))
            .map(|&(a, b)| self.pair_value(x, a, b))
            .sum()
    }
}

/// The energy's terms, unweighted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Terms {
    pub surface: f64,
    pub length: f64,
    pub angle: f64,
    pub symmetry: f64,
}

impl Terms {
    pub fn total(&self) -> f64 {
        SURFACE_WEIGHT * self.surface
            + LENGTH_WEIGHT * self.length
            + ANGLE_WEIGHT * self.angle
            + SYMMETRY_WEIGHT * self.symmetry
    }
}

/// What the refinement did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineReport {
    pub start: f64,
    pub end: f64,
    pub evaluations: usize,
}

impl Energy<'_> {
    pub fn terms(&self, x: &[DVec3]) -> Terms {
        let mut terms = Terms::default();
        for bone in &self.bones {
            terms.surface += self.bone_surface(bone, x);
            terms.length += bone_length(bone, x);
            terms.angle += bone_angle(bone, x);
        }
        for &(a, b) in &self.pairs {
            let la = x[self.bones[a].joint].distance(x[self.bones[a].parent]);
            let lb = x[self.bones[b].joint].distance(x[self.bones[b].parent]);
            if la + lb > 0.0 {
                let d = (la - lb) / (la + lb);
                terms.symmetry += d * d;
            }
        }
        terms
    }

    pub fn value(&self, x: &[DVec3]) -> f64 {
        self.terms(x).total() + self.mirrored.as_ref().map_or(0.0, |m| m.value(x))
    }

    /// The energy of the bones touching `joint` (the rest does not change when it moves).
    fn local_value(&self, x: &[DVec3], joint: usize) -> f64 {
        self.local_value_of(x, &[joint])
    }

    /// The energy of the bones touching any of `joints`, each bone and pair counted once.
    fn local_value_of(&self, x: &[DVec3], joints: &[usize]) -> f64 {
        let touches =
            |bone: &RefinedBone| joints.iter().any(|&j| bone.joint == j || bone.parent == j);
        let mut e = 0.0;
        for bone in self.bones.iter().filter(|b| touches(b)) {
            e += SURFACE_WEIGHT * self.bone_surface(bone, x)
                + LENGTH_WEIGHT * bone_length(bone, x)
                + ANGLE_WEIGHT * bone_angle(bone, x);
        }
        for &(a, b) in &self.pairs {
            if touches(&self.bones[a]) || touches(&self.bones[b]) {
                let la = x[self.bones[a].joint].distance(x[self.bones[a].parent]);
                let lb = x[self.bones[b].joint].distance(x[self.bones[b].parent]);
                if la + lb > 0.0 {
                    let d = (la - lb) / (la + lb);
                    e += SYMMETRY_WEIGHT * d * d;
                }
            }
        }
        if let Some(m) = &self.mirrored {
            e += m.value_touching(x, joints);
        }
        e
    }

    /// Surface: the mean over samples along the bone of the squared depth missing to
    /// [`MARGIN`] inside the mesh, plus (at [`MEDIAL_SHARE`]) the squared distance beyond the
    /// slack from the chain's medial path.
    fn bone_surface(&self, bone: &RefinedBone, x: &[DVec3]) -> f64 {
        let (a, b) = (x[bone.parent], x[bone.joint]);
        let mut sum = 0.0;
        for i in 0..SAMPLES {
            let p = a.lerp(b, i as f64 / (SAMPLES - 1) as f64);
            let out = (self.distance.signed_distance(p) + MARGIN).max(0.0);
            sum += out * out;
            if let Some((gap, radius)) = distance_to_path(p, &bone.medial) {
                let stray = (gap - MEDIAL_SLACK * radius).max(0.0);
                sum += MEDIAL_SHARE * stray * stray;
            }
        }
        sum / SAMPLES as f64
    }
}

/// Length: `((target - length) / target)²` when the bone is shorter than its target.
fn bone_length(bone: &RefinedBone, x: &[DVec3]) -> f64 {
    if bone.target_length <= 0.0 {
        return 0.0;
    }
    let length = x[bone.joint].distance(x[bone.parent]);
    let short = ((bone.target_length - length) / bone.target_length).max(0.0);
    short * short
}

/// Angle: `1 - cos` against the discrete direction, plus [`REVERSAL`]`·cos²` when reversed.
fn bone_angle(bone: &RefinedBone, x: &[DVec3]) -> f64 {
    let v = x[bone.joint] - x[bone.parent];
    let length = v.length();
    if length <= 1e-12 || bone.direction == DVec3::ZERO {
        return 0.0;
    }
    let cos = (v.dot(bone.direction) / length).clamp(-1.0, 1.0);
    let reversed = if cos < 0.0 { REVERSAL * cos * cos } else { 0.0 };
    1.0 - cos + reversed
}

/// The distance from `p` to the polyline and the radius interpolated at its nearest point.
fn distance_to_path(p: DVec3, path: &[(DVec3, f64)]) -> Option<(f64, f64)> {
    if path.len() == 1 {
        return Some((p.distance(path[0].0), path[0].1));
    }
    path.windows(2)
        .map(|w| {
            let (a, ra) = w[0];
            let (b, rb) = w[1];
            let ab = b - a;
            let t = if ab.length_squared() > 0.0 {
                ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p.distance(a + ab * t), ra + (rb - ra) * t)
        })
        .min_by(|x, y| x.0.total_cmp(&y.0))
}

/// Mirror symmetry held exactly through the refinement (docs/rigging.md, "Symmetry"): central
/// joints on the plane `x = plane`, paired joints at each other's mirror images. Joints marked
/// `fixed` (pins) are never moved; a pair with one fixed side follows that side.
#[derive(Clone, Debug, Default)]
pub struct Mirror {
    pub plane: f64,
    pub central: Vec<usize>,
    /// Joint index pairs `(a, b)`, each once.
    pub pairs: Vec<(usize, usize)>,
    pub fixed: Vec<bool>,
}

impl Mirror {
    fn reflect(&self, p: DVec3) -> DVec3 {
        DVec3::new(2.0 * self.plane - p.x, p.y, p.z)
    }

    fn is_fixed(&self, j: usize) -> bool {
        self.fixed.get(j).copied().unwrap_or(false)
    }

    /// Projects `x` onto the symmetric positions: central joints onto the plane, each pair to
    /// the mean of one side and the other's mirror image.
    pub fn apply(&self, x: &mut [DVec3]) {
        for &j in &self.central {
            if !self.is_fixed(j) {
                x[j].x = self.plane;
            }
        }
        for &(a, b) in &self.pairs {
            match (self.is_fixed(a), self.is_fixed(b)) {
                (false, false) => {
                    let m = 0.5 * (x[a] + self.reflect(x[b]));
                    x[a] = m;
                    x[b] = self.reflect(m);
                }
                (true, false) => x[b] = self.reflect(x[a]),
                (false, true) => x[a] = self.reflect(x[b]),
                (true, true) => {}
            }
        }
    }

    /// The joint that moves with `j`.
    fn partner(&self, j: usize) -> Option<usize> {
        self.pairs.iter().find_map(|&(a, b)| {
            if a == j {
                Some(b)
            } else if b == j {
                Some(a)
            } else {
                None
            }
        })
    }
}

/// Minimises the energy over the positions of the joints in `free`, in `passes` rounds of one
/// step on all of them together and then one on each alone.
pub fn refine(energy: &Energy, x: &mut [DVec3], free: &[usize], passes: usize) -> RefineReport {
    refine_within(energy, x, free, passes, None)
}

/// [`refine`], every trial position first projected by `mirror` when there is one (projected
/// gradient descent): the result is exactly symmetric, and the energy never rises from the
/// projected start.
pub fn refine_within(
    energy: &Energy,
    x: &mut [DVec3],
    free: &[usize],
    passes: usize,
    mirror: Option<&Mirror>,
) -> RefineReport {
    let project = |y: &mut [DVec3]| {
        if let Some(m) = mirror {
            m.apply(y);
        }
    };
    project(x);
    let mut evaluations = 1;
    let start = energy.value(x);
    let mut current = start;
    for _ in 0..passes {
        let before = current;
        // All joints together.
        let mut gradient = vec![DVec3::ZERO; x.len()];
        for &j in free {
            gradient[j] = numeric_gradient(|y| energy.local_value(y, j), x, j);
            evaluations += 6;
        }
        let (value, used) = line_search(x, &gradient, current, |y| energy.value(y), &project);
        current = value;
        evaluations += used;
        // Joint by joint (with its mirror partner, which follows it).
        for &j in free {
            let mut moving = vec![j];
            moving.extend(mirror.and_then(|m| m.partner(j)));
            let local = energy.local_value_of(x, &moving);
            let mut g = vec![DVec3::ZERO; x.len()];
            g[j] = numeric_gradient(|y| energy.local_value(y, j), x, j);
            let (value, used) = line_search(
                x,
                &g,
                local,
                |y| energy.local_value_of(y, &moving),
                &project,
            );
            evaluations += used + 7;
            current += value - local;
        }
        if before - current <= 1e-9 * before.abs().max(1e-12) {
            break;
        }
    }
    // The per-joint bookkeeping sums differences; report the energy itself.
    let end = energy.value(x);
    RefineReport {
        start,
        end,
        evaluations: evaluations + 1,
    }
}

/// The gradient of `f` with respect to joint `j`, by central differences.
fn numeric_gradient(f: impl Fn(&[DVec3]) -> f64, x: &mut [DVec3], j: usize) -> DVec3 {
    let mut g = DVec3::ZERO;
    let keep = x[j];
    for axis in 0..3 {
        let mut d = DVec3::ZERO;
        d[axis] = STEP;
        x[j] = keep + d;
        let plus = f(x);
        x[j] = keep - d;
        let minus = f(x);
        g[axis] = (plus - minus) / (2.0 * STEP);
    }
    x[j] = keep;
    g
}

/// Backtracking along `-gradient`: the first step length (from τ over the largest gradient
/// component, halving) that lowers `f` is taken; none leaves `x` unchanged. Returns the new
/// value and the evaluations used.
fn line_search(
    x: &mut [DVec3],
    gradient: &[DVec3],
    current: f64,
    f: impl Fn(&[DVec3]) -> f64,
    project: &dyn Fn(&mut [DVec3]),
) -> (f64, usize) {
    let largest = gradient
        .iter()
        .map(|g| g.abs().max_element())
        .fold(0.0, f64::max);
    if !(largest > 0.0 && largest.is_finite()) {
        return (current, 0);
    }
    let mut step = 4.0 * TAU / largest;
    let keep = x.to_vec();
    let mut used = 0;
    for _ in 0..12 {
        for (p, (k, g)) in x.iter_mut().zip(keep.iter().zip(gradient)) {
            *p = *k - *g * step;
        }
        project(x);
        let value = f(x);
        used += 1;
        if value < current {
            return (value, used);
        }
        step *= 0.5;
    }
    x.copy_from_slice(&keep);
    (current, used)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::testing::Capsules;

    /// A straight tube along y from 0.2 to 0.8, radius 0.05.
    fn tube() -> Capsules {
        Capsules(vec![(
            DVec3::new(0.5, 0.2, 0.5),
            DVec3::new(0.5, 0.8, 0.5),
            0.05,
        )])
    }

    /// A straight tube along y from 0.2 to 0.8, radius 0.05, and a two-bone chain bent out of
    /// it: the refinement must lower the energy and pull the middle joint back inside.
    #[test]
    fn refinement_lowers_the_energy_and_pulls_a_joint_back_inside() {
        let tube = tube();
        let medial: Vec<(DVec3, f64)> = (0..=6)
            .map(|i| (DVec3::new(0.5, 0.2 + 0.1 * i as f64, 0.5), 0.05))
            .collect();
        let bone = |joint, parent| RefinedBone {
            joint,
            parent,
            target_length: 0.25,
            direction: DVec3::Y,
            medial: medial.clone(),
        };
        let energy = Energy {
            distance: &tube,
            bones: vec![bone(1, 0), bone(2, 1)],
            pairs: vec![(0, 1)],
            mirrored: None,
        };
        let mut x = vec![
            DVec3::new(0.5, 0.25, 0.5),
            DVec3::new(0.58, 0.5, 0.5),
            DVec3::new(0.5, 0.75, 0.5),
        ];
        assert!(tube.signed_distance(x[1]) > 0.0);
        let report = refine(&energy, &mut x, &[0, 1, 2], 10);
        assert!(report.end < report.start, "{report:?}");
        assert!((energy.value(&x) - report.end).abs() < 1e-9);
        assert!(tube.signed_distance(x[1]) < 0.0, "{:?}", x[1]);
    }

    #[test]
    fn refinement_never_raises_the_energy_of_an_optimum() {
        let tube = tube();
        let energy = Energy {
            distance: &tube,
            bones: vec![RefinedBone {
                joint: 1,
                parent: 0,
                target_length: 0.2,
                direction: DVec3::Y,
                medial: vec![
                    (DVec3::new(0.5, 0.2, 0.5), 0.05),
                    (DVec3::new(0.5, 0.8, 0.5), 0.05),
                ],
            }],
            pairs: Vec::new(),
            mirrored: None,
        };
        let mut x = vec![DVec3::new(0.5, 0.3, 0.5), DVec3::new(0.5, 0.6, 0.5)];
        let report = refine(&energy, &mut x, &[0, 1], 5);
        assert!(report.end <= report.start);
        assert_eq!(report.start, 0.0);
    }

    #[test]
    fn a_reversed_bone_costs_more_than_a_right_angle() {
        let bone = RefinedBone {
            joint: 1,
            parent: 0,
            target_length: 0.0,
            direction: DVec3::Y,
            medial: Vec::new(),
        };
        let right = bone_angle(&bone, &[DVec3::ZERO, DVec3::X]);
        let reversed = bone_angle(&bone, &[DVec3::ZERO, -DVec3::Y]);
        assert!((right - 1.0).abs() < 1e-12);
        assert!((reversed - (2.0 + REVERSAL)).abs() < 1e-12);
    }
}
