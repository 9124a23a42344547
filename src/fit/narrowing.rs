//! Knees and elbows where the mesh narrows (docs/rigging.md, "Anatomy", "Knees and elbows at
//! a narrowing"). The search and the split place a limb's middle joint at the skeleton's own
//! fraction of the limb: CMU's elbow at 59 % of the way from the shoulder to the wrist. A
//! cartoon's limb need not keep that fraction (a robot's upper arm a third of its forearm), but
//! where its mesh shows the joint (a thin elbow between a thick upper arm and forearm, a knee
//! between thigh and calf), the mesh's narrowing decides. A human limb narrows too little at
//! the joint to say anything ([`NARROWING`]) and keeps the skeleton's fraction.

use glam::DVec3;

use crate::fit::field::SignedDistance;
use crate::fit::skeleton::FitSkeleton;
use crate::fit::split::points_along;

/// A limb, by joint index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limb {
    /// Where it starts: the shoulder, the hip.
    pub start: usize,
    /// The elbow, the knee.
    pub middle: usize,
    /// The wrist, the ankle.
    pub end: usize,
}

/// The narrowest point of a limb is its joint when the limb's radius there is at most this
/// fraction of the widest point on each side of it (the upper arm's or thigh's, the forearm's or
/// calf's).
pub const NARROWING: f64 = 0.7;

/// The part of a limb (as a fraction of its length from its first joint) where a narrowing is
/// looked for: the ends lie in the torso and at the wrist or ankle.
const SPAN: (f64, f64) = (0.2, 0.8);

/// A limb's first long bone (upper arm, thigh) is the first bone of its chain at least the
/// first of these fractions of the chain's rest length; its next bone (forearm, shin) must be
/// at least the second. A chain split otherwise (twist bones halving the upper arm) is left as
/// it is.
const LONG_BONES: (f64, f64) = (0.3, 0.2);

/// A middle joint moved to its limb's narrowing.
#[derive(Clone, Debug, PartialEq)]
pub struct Bend {
    pub limb: Limb,
    /// Where the middle joint lay and where it goes, as fractions of the limb from its start.
    pub from: f64,
    pub to: f64,
    /// The middle joint's new place (unit frame).
    pub at: DVec3,
}

/// The limbs below each of `starts` (a shoulder or hip the anatomy finds, and the limb's first
/// joint below it): down the chain of single children to its first branch or leaf, the first
/// long bone and the next.
pub fn limbs(skeleton: &FitSkeleton, starts: &[(usize, usize)]) -> Vec<Limb> {
    let single = |j: usize| {
        let mut children = skeleton.searched_children(j);
        match (children.next(), children.next()) {
            (Some(c), None) => Some(c),
            _ => None,
        }
    };
    let mut out = Vec::new();
    for &(start, first) in starts {
        let mut chain = vec![start, first];
        while let Some(c) = single(*chain.last().unwrap_or(&first)) {
            chain.push(c);
        }
        let total: f64 = chain[1..].iter().map(|&j| skeleton.bone_length(j)).sum();
        if !(total > 0.0) {
            continue;
        }
        let first = chain[1..]
            .iter()
            .position(|&j| skeleton.bone_length(j) >= LONG_BONES.0 * total);
        let Some(k) = first.map(|k| k + 1) else {
            continue;
        };
        let Some(&end) = chain.get(k + 1) else {
            continue;
        };
        if skeleton.bone_length(end) < LONG_BONES.1 * total
            || skeleton.children[chain[k]].len() != 1
        {
            continue;
        }
        out.push(Limb {
            start: chain[k - 1],
            middle: chain[k],
            end,
        });
    }
    out
}

/// A narrowing that moves the middle joint by less than this fraction of the limb leaves it.
const MIN_MOVE: f64 = 0.05;

/// How many points along the limb the depth is read at.
const SAMPLES: usize = 60;

/// The limb's middle joint moved to where the mesh narrows along the embedded limb `unit`
/// (the path start, middle, end), when it narrows clearly ([`NARROWING`]) within [`SPAN`] and
/// that moves the joint by [`MIN_MOVE`] of the limb or more.
pub fn narrowing(field: &dyn SignedDistance, unit: &[DVec3], limb: Limb) -> Option<Bend> {
    let (a, b, c) = (
        *unit.get(limb.start)?,
        *unit.get(limb.middle)?,
        *unit.get(limb.end)?,
    );
    let (l1, l2) = (a.distance(b), b.distance(c));
    let length = l1 + l2;
    if !(l1 > 0.0 && l2 > 0.0) {
        return None;
    }
    let t = |k: usize| k as f64 / SAMPLES as f64;
    let path = [a, b, c];
    let fractions: Vec<f64> = (0..=SAMPLES).map(t).collect();
    let raw: Vec<f64> = points_along(&path, &fractions)
        .into_iter()
        .zip(&fractions)
        .map(|(p, &f)| {
            let along = if f * length <= l1 { b - a } else { c - b };
            depth_across(field, p, along.normalize())
        })
        .collect();
    // A three-point mean: the path is not the limb's medial line, and a facet's corner is not
    // a narrowing.
    let radius: Vec<f64> = (0..raw.len())
        .map(|k| {
            let w = &raw[k.saturating_sub(1)..(k + 2).min(raw.len())];
            w.iter().sum::<f64>() / w.len() as f64
        })
        .collect();
    let span: Vec<usize> = (0..radius.len())
        .filter(|&k| (SPAN.0..=SPAN.1).contains(&t(k)))
        .collect();
    let (&first, &last) = (span.first()?, span.last()?);
    let k = span
        .iter()
        .copied()
        .min_by(|&x, &y| radius[x].total_cmp(&radius[y]))?;
    // At the span's edge the limb only thins (a rod of an upper arm below a thick shoulder,
    // a leg tapering to its ankle): no joint between two thicker parts.
    if k == first || k == last {
        return None;
    }
    let narrow = radius[k];
    let before = radius[..k]
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let after = radius[k + 1..]
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let from = l1 / length;
    if !(narrow <= NARROWING * before.min(after)) || (t(k) - from).abs() < MIN_MOVE {
        return None;
    }
    Some(Bend {
        limb,
        from,
        to: t(k),
        at: points_along(&path, &[t(k)])[0],
    })
}

/// How deep inside the mesh the limb is across `p`: from `p`, up the field's gradient across
/// the limb's direction `along` (the path is not the limb's medial line), to the deepest point
/// of that cross-section; its depth (negative outside).
fn depth_across(field: &dyn SignedDistance, p: DVec3, along: DVec3) -> f64 {
    let mut p = p;
    let mut depth = -field.signed_distance(p);
    for _ in 0..ACROSS_STEPS {
        let g = field.gradient(p);
        let across = g - along * g.dot(along);
        if across.length_squared() < 1e-12 {
            break;
        }
        let step = 0.5 * depth.abs().max(ACROSS_MIN_STEP);
        let next = p - across.normalize() * step;
        let d = -field.signed_distance(next);
        if d <= depth {
            break;
        }
        (p, depth) = (next, d);
    }
    depth
}

/// The steps of [`depth_across`], and its smallest (unit frame: a third of τ).
const ACROSS_STEPS: usize = 12;
const ACROSS_MIN_STEP: f64 = 0.001;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::anatomy::limb_starts;
    use crate::fit::skeleton::tests::stick_figure;
    use crate::fit::testing::Capsules;

    const LIMB: Limb = Limb {
        start: 0,
        middle: 1,
        end: 2,
    };

    /// A straight limb along x from 0 to 0.5, its middle joint at 60 % (the skeleton's
    /// fraction), in `field`.
    fn bent(field: &Capsules) -> Option<Bend> {
        let unit = [
            DVec3::ZERO,
            DVec3::new(0.3, 0.0, 0.0),
            DVec3::new(0.5, 0.0, 0.0),
        ];
        narrowing(field, &unit, LIMB)
    }

    /// Capsules along x, each `(from, to, radius)`.
    fn along_x(parts: &[(f64, f64, f64)]) -> Capsules {
        Capsules(
            parts
                .iter()
                .map(|&(a, b, r)| (DVec3::new(a, 0.0, 0.0), DVec3::new(b, 0.0, 0.0), r))
                .collect(),
        )
    }

    #[test]
    fn a_thin_elbow_between_a_thick_upper_arm_and_forearm_takes_the_joint() {
        // Thin from 0.12 to 0.20 of a limb 0.5 long: 24 % to 40 % of it.
        let robot = along_x(&[(0.0, 0.12, 0.04), (0.12, 0.2, 0.01), (0.2, 0.5, 0.04)]);
        let bend = bent(&robot).expect("a narrowing");
        assert_eq!(bend.limb, LIMB);
        assert!((bend.from - 0.6).abs() < 1e-12);
        assert!(bend.to > 0.24 && bend.to < 0.40, "{bend:?}");
        assert!((bend.at - DVec3::new(0.5 * bend.to, 0.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn a_limb_of_even_or_tapering_thickness_keeps_its_joint() {
        // One radius along the limb; a human arm whose forearm is a little thinner than the
        // upper arm (the union is thickest where the two meet); a leg tapering to its ankle.
        let even = along_x(&[(0.0, 0.5, 0.03)]);
        let human = along_x(&[(0.0, 0.3, 0.035), (0.3, 0.5, 0.03)]);
        let taper: Vec<(f64, f64, f64)> = (0..10)
            .map(|k| {
                (
                    0.05 * k as f64,
                    0.05 * (k + 1) as f64,
                    0.05 - 0.004 * k as f64,
                )
            })
            .collect();
        let taper = along_x(&taper);
        for field in [even, human, taper] {
            assert_eq!(bent(&field), None, "{field:?}");
        }
    }

    #[test]
    fn a_narrowing_at_the_skeletons_own_fraction_moves_nothing() {
        let at_sixty = along_x(&[(0.0, 0.28, 0.04), (0.28, 0.32, 0.01), (0.32, 0.5, 0.04)]);
        assert_eq!(bent(&at_sixty), None);
    }

    #[test]
    fn the_limbs_are_the_knees_and_elbows_between_the_long_bones() {
        let skeleton = FitSkeleton::from_input(&stick_figure(), None, 0.9).unwrap();
        let name = |j: usize| skeleton.names[j].as_str();
        let mut found: Vec<(&str, &str, &str)> = limbs(&skeleton, &limb_starts(&skeleton))
            .into_iter()
            .map(|l| (name(l.start), name(l.middle), name(l.end)))
            .collect();
        found.sort();
        assert_eq!(
            found,
            [
                ("lhip", "lknee", "lankle"),
                ("lshoulder", "lelbow", "lwrist"),
                ("rhip", "rknee", "rankle"),
                ("rshoulder", "relbow", "rwrist"),
            ]
        );
    }
}
