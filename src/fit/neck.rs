//! The neck, read from the body's thickness up its mid-line (docs/rigging.md, "Anatomy").
//!
//! Up the mirror plane from the crotch to the top, the depth of the deepest point of each
//! horizontal line (the field's distance to the surface, maximised over z) is the body's
//! half-thickness there: the torso's, then the neck's, then the head's. The **neck** is the
//! narrowest waist of that profile with a head at least [`HEAD_OVER_NECK`] times as thick above
//! it and a torso at least [`TORSO_OVER_NECK`] times as thick below. Its ends are where the
//! thickness, leaving the narrowest point, has gained a share of the way to the head's widest
//! ([`NECK_TOP`]: the head base) and to the torso's ([`NECK_BASE`]: the neck's base, where CMU's
//! thorax ends and the clavicles and the neck leave the spine).
//!
//! The profile follows the mesh, not an embedding: a first embedding at the wrong proportions
//! (a cartoon head twice a human's, its thorax in the neck) does not hide the neck from it.

use glam::DVec3;

use crate::fit::field::SignedDistance;

/// A head is only read when its widest thickness is at least this many times the neck's.
pub const HEAD_OVER_NECK: f64 = 1.5;

/// ... and the torso's widest below the neck at least this many times: a waist between two
/// thick parts, not the tapering top of a cone.
const TORSO_OVER_NECK: f64 = 1.25;

/// The head base lies where the thickness, rising from the neck's narrowest into the head, has
/// gained this share of the way to the head's widest: within 1 % of the height of the artists'
/// head joints on the shared knight and cesiumman.
pub const NECK_TOP: f64 = 0.1;

/// The neck's base lies where the thickness, falling from the neck into the chest, has gained
/// this share of the way to the torso's widest. The artists' neck-base joints lie at 0.03
/// (cesiumman), 0.04 (alien) and 0.26 (knight) of that way.
const NECK_BASE: f64 = 0.1;

/// The neck, as heights in the unit frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neck {
    /// Where the neck is thinnest.
    pub narrowest: f64,
    /// Where it meets the head (the head base).
    pub top: f64,
    /// Where it meets the chest (the neck's base).
    pub base: f64,
}

/// Heights sampled between the crotch and the top.
const HEIGHTS: usize = 240;

/// Depths sampled across the unit cube on each line, before the deepest is refined.
const DEPTHS: usize = 100;

/// The body's half-thickness at `HEIGHTS + 1` heights from `from` to `to` on the plane
/// `x = plane_x`: per height, the largest depth inside the mesh over z, and the z where it
/// lies.
fn mid_line(field: &dyn SignedDistance, plane_x: f64, from: f64, to: f64) -> Vec<(f64, f64)> {
    let depth = |y: f64, z: f64| -field.signed_distance(DVec3::new(plane_x, y, z));
    (0..=HEIGHTS)
        .map(|i| {
            let y = from + (to - from) * i as f64 / HEIGHTS as f64;
            let step = 1.0 / DEPTHS as f64;
            let (mut best, mut at) = (f64::NEG_INFINITY, 0.5);
            for k in 0..=DEPTHS {
                let z = k as f64 * step;
                let d = depth(y, z);
                if d > best {
                    (best, at) = (d, z);
                }
            }
            // The coarse step may straddle a thin part's deepest point: refine about it.
            let coarse = at;
            for k in -10..=10 {
                let z = coarse + step * k as f64 / 10.0;
                let d = depth(y, z);
                if d > best {
                    (best, at) = (d, z);
                }
            }
            (best, at)
        })
        .collect()
}

/// The neck in a thickness profile sampled at heights `from + i * step`.
fn neck_in(profile: &[f64], from: f64, step: f64) -> Option<Neck> {
    let n = profile.len();
    if n < 3 {
        return None;
    }
    // The widest below each sample and above it.
    let mut below = vec![f64::NEG_INFINITY; n];
    for i in 1..n {
        below[i] = below[i - 1].max(profile[i - 1]);
    }
    let mut above = vec![f64::NEG_INFINITY; n];
    for i in (0..n - 1).rev() {
        above[i] = above[i + 1].max(profile[i + 1]);
    }
    // The waist: thinnest against the thinner of the parts it joins.
    let narrowest = (1..n - 1)
        .filter(|&i| {
            let r = profile[i];
            r > 0.0 && above[i] >= HEAD_OVER_NECK * r && below[i] >= TORSO_OVER_NECK * r
        })
        .max_by(|&a, &b| {
            let score = |i: usize| above[i].min(below[i]) / profile[i];
            score(a).total_cmp(&score(b))
        })?;
    let r = profile[narrowest];
    let head = above[narrowest];
    let torso = below[narrowest];
    let head_level = r + NECK_TOP * (head - r);
    let top = (narrowest..n).find(|&i| profile[i] >= head_level)?;
    let base_level = r + NECK_BASE * (torso - r);
    let base = (0..=narrowest).rev().find(|&i| profile[i] >= base_level)?;
    let y = |i: usize| from + step * i as f64;
    Some(Neck {
        narrowest: y(narrowest),
        top: y(top),
        base: y(base),
    })
}

/// The neck of the body standing on the plane `x = plane_x`, between the crotch and the top
/// (unit frame heights); `None` when the profile shows no waist between a head and a torso.
pub fn find_neck(field: &dyn SignedDistance, plane_x: f64, crotch: f64, top: f64) -> Option<Neck> {
    if !(top > crotch) {
        return None;
    }
    let profile: Vec<f64> = mid_line(field, plane_x, crotch, top)
        .iter()
        .map(|&(depth, _)| depth)
        .collect();
    neck_in(&profile, crotch, (top - crotch) / HEIGHTS as f64)
}

/// The middle of the head above the neck: on the plane `x = plane_x`, between the neck's
/// top and the mesh's `top` (unit frame heights), the deepest point inside the mesh, and its
/// depth. `None` when nothing there lies inside.
pub fn head_middle(
    field: &dyn SignedDistance,
    plane_x: f64,
    neck: &Neck,
    top: f64,
) -> Option<(DVec3, f64)> {
    if !(top > neck.top) {
        return None;
    }
    let profile = mid_line(field, plane_x, neck.top, top);
    let step = (top - neck.top) / HEIGHTS as f64;
    let (i, &(depth, z)) = profile
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.0.total_cmp(&b.1.0))?;
    (depth > 0.0).then(|| (DVec3::new(plane_x, neck.top + step * i as f64, z), depth))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A snowman on the plane x = 0.5: a torso ball, a head ball, and a neck cylinder from the
    /// torso's centre to the head's.
    struct Snowman;

    impl SignedDistance for Snowman {
        fn signed_distance(&self, p: DVec3) -> f64 {
            let ball = |c: DVec3, r: f64| p.distance(c) - r;
            let torso = ball(DVec3::new(0.5, 0.35, 0.5), 0.15);
            let head = ball(DVec3::new(0.5, 0.8, 0.5), 0.1);
            let q = DVec3::new(p.x - 0.5, 0.0, p.z - 0.5);
            let neck = (q.length() - 0.04).max((p.y - 0.575).abs() - 0.225);
            torso.min(head).min(neck)
        }
    }

    #[test]
    fn the_neck_of_a_snowman_lies_between_its_balls() {
        let neck = find_neck(&Snowman, 0.5, 0.2, 0.9).unwrap();
        // The neck cylinder (radius 0.04) is the thickest part between the depths of the
        // balls, which fall to 0.04 at 0.46 (torso) and 0.74 (head).
        assert!((0.45..0.75).contains(&neck.narrowest), "{neck:?}");
        // Up into the head: depth 0.04 + 0.1 * (0.1 - 0.04) = 0.046 where the head ball's
        // depth 0.1 - (0.8 - y) reaches it, y = 0.746.
        assert!((neck.top - 0.746).abs() < 0.01, "{neck:?}");
        // Down into the torso: depth 0.04 + 0.1 * (0.15 - 0.04) = 0.051 where the torso
        // ball's depth 0.15 - (y - 0.35) reaches it, y = 0.449.
        assert!((neck.base - 0.449).abs() < 0.01, "{neck:?}");
    }

    #[test]
    fn the_middle_of_a_snowmans_head_is_its_head_ball_s_centre() {
        let neck = find_neck(&Snowman, 0.5, 0.2, 0.9).unwrap();
        let (middle, depth) = head_middle(&Snowman, 0.5, &neck, 0.9).unwrap();
        // The head ball (centre (0.5, 0.8, 0.5), radius 0.1) is deepest at its centre, 0.1 deep;
        // heights are sampled (0.9 - 0.746) / 240 apart, depths 0.001 apart in z.
        assert!(
            middle.distance(DVec3::new(0.5, 0.8, 0.5)) < 0.002,
            "{middle}"
        );
        assert!((depth - 0.1).abs() < 0.002, "{depth}");
        // Nothing inside above the top: no middle.
        assert_eq!(
            head_middle(
                &Snowman,
                0.5,
                &Neck {
                    narrowest: 0.95,
                    top: 0.96,
                    base: 0.94
                },
                0.99
            ),
            None
        );
    }

    #[test]
    fn a_cone_has_no_neck() {
        // Thickness falling steadily to the top: no head above a waist.
        let profile: Vec<f64> = (0..50).map(|i| 0.2 - 0.003 * i as f64).collect();
        assert_eq!(neck_in(&profile, 0.0, 0.01), None);
    }
}
