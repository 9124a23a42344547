//! The mesh's mirror plane (docs/rigging.md, "Symmetry"): Pinocchio's convention is a character
//! standing along +Y and facing +Z, so its sagittal plane is `x = c`. The plane starts at the
//! bounding box's centre and is refined against the mesh's own surface: each sampled vertex is
//! mirrored in the plane and its distance to the surface measured in the signed distance field.
//! A mirror-symmetric mesh sends every mirrored vertex back onto its surface.

use glam::DVec3;

use crate::fit::field::SignedDistance;

/// At most this many vertices are mirrored (evenly spread over the vertex list).
const SAMPLES: usize = 3000;

/// A mirrored vertex farther from the surface than this fraction of the height counts only
/// this much: a sword or a raised arm must not drag the plane towards itself.
const CAP: f64 = 0.05;

/// The plane is searched within this fraction of the mesh's width around the box's centre.
const SEARCH_WIDTH: f64 = 0.15;

/// A mesh is symmetric when 90 % of its mirrored vertices lie within this fraction of its
/// height of its surface ...
pub const SYMMETRIC_P90: f64 = 0.02;
/// ... and half of them within this fraction.
pub const SYMMETRIC_MEDIAN: f64 = 0.006;

/// The mirror plane `x = x` (unit frame) and how well the mesh matches its mirror image there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MirrorPlane {
    /// The plane's x in the unit frame.
    pub x: f64,
    /// Median and 90th percentile of the mirrored vertices' distance to the surface, as
    /// fractions of the mesh's height.
    pub median: f64,
    pub p90: f64,
    /// Both under their thresholds: the fit holds the spine on the plane and pairs mirrored.
    pub symmetric: bool,
}

impl MirrorPlane {
    /// `p` mirrored in the plane.
    pub fn mirror(&self, p: DVec3) -> DVec3 {
        DVec3::new(2.0 * self.x - p.x, p.y, p.z)
    }
}

/// Finds the plane for the vertices `positions` (unit frame) of a mesh of unit-frame `height`
/// whose signed distance is `field`. Deterministic.
pub fn find_mirror_plane(
    field: &dyn SignedDistance,
    positions: &[DVec3],
    height: f64,
) -> MirrorPlane {
    let step = positions.len().div_ceil(SAMPLES).max(1);
    let samples: Vec<DVec3> = positions.iter().step_by(step).copied().collect();
    let (lo, hi) = samples
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
            (a.0.min(p.x), a.1.max(p.x))
        });
    if samples.is_empty() || height <= 0.0 {
        return MirrorPlane {
            x: 0.5,
            median: f64::INFINITY,
            p90: f64::INFINITY,
            symmetric: false,
        };
    }
    let centre = 0.5 * (lo + hi);
    let cap = CAP * height;
    let cost = |x: f64| -> f64 {
        samples
            .iter()
            .map(|p| {
                let m = DVec3::new(2.0 * x - p.x, p.y, p.z);
                field.signed_distance(m).abs().min(cap)
            })
            .sum::<f64>()
    };
    // A coarse scan, then golden-section refinement around the best step: the cost of a
    // symmetric mesh has one clear valley at its plane.
    let half = SEARCH_WIDTH * (hi - lo) * 0.5;
    let steps = 24;
    let h = 2.0 * half / steps as f64;
    let mut best = (cost(centre), centre);
    for i in 0..=steps {
        let x = centre - half + h * i as f64;
        let c = cost(x);
        if c < best.0 {
            best = (c, x);
        }
    }
    let (mut a, mut b) = (best.1 - h, best.1 + h);
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - ratio * (b - a);
    let mut x2 = a + ratio * (b - a);
    let (mut c1, mut c2) = (cost(x1), cost(x2));
    for _ in 0..24 {
        if c1 <= c2 {
            b = x2;
            x2 = x1;
            c2 = c1;
            x1 = b - ratio * (b - a);
            c1 = cost(x1);
        } else {
            a = x1;
            x1 = x2;
            c1 = c2;
            x2 = a + ratio * (b - a);
            c2 = cost(x2);
        }
    }
    let x = if c1.min(c2) < best.0 {
        if c1 <= c2 { x1 } else { x2 }
    } else {
        best.1
    };
    let mut gaps: Vec<f64> = samples
        .iter()
        .map(|p| {
            field
                .signed_distance(DVec3::new(2.0 * x - p.x, p.y, p.z))
                .abs()
                / height
        })
        .collect();
    gaps.sort_by(f64::total_cmp);
    let at = |q: f64| gaps[((gaps.len() - 1) as f64 * q).round() as usize];
    let (median, p90) = (at(0.5), at(0.9));
    MirrorPlane {
        x,
        median,
        p90,
        symmetric: median <= SYMMETRIC_MEDIAN && p90 <= SYMMETRIC_P90,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::testing::Capsules;

    /// Two legs at x = 0.45 and 0.55 and a body between, symmetric about x = 0.5.
    fn legs_and_body() -> Vec<(DVec3, DVec3, f64)> {
        vec![
            (DVec3::new(0.45, 0.1, 0.5), DVec3::new(0.45, 0.4, 0.5), 0.04),
            (DVec3::new(0.55, 0.1, 0.5), DVec3::new(0.55, 0.4, 0.5), 0.04),
            (DVec3::new(0.5, 0.45, 0.5), DVec3::new(0.5, 0.8, 0.5), 0.08),
        ]
    }

    fn vertices_of(capsules: &Capsules) -> Vec<DVec3> {
        // Points on each capsule's surface, in rings along its axis.
        let mut out = Vec::new();
        for &(a, b, r) in &capsules.0 {
            let axis = (b - a).normalize();
            let side = axis.any_orthonormal_vector();
            let up = axis.cross(side);
            for i in 0..=10 {
                let c = a.lerp(b, i as f64 / 10.0);
                for k in 0..16 {
                    let t = k as f64 / 16.0 * std::f64::consts::TAU;
                    out.push(c + (side * t.cos() + up * t.sin()) * r);
                }
            }
        }
        out
    }

    /// Two legs at x = 0.45 and 0.55 and a body between: the plane is x = 0.5.
    #[test]
    fn a_symmetric_figure_s_plane_is_found_and_called_symmetric() {
        let figure = Capsules(legs_and_body());
        // Shift the whole figure by 0.013 in x: the plane follows.
        let shift = DVec3::new(0.013, 0.0, 0.0);
        let moved = Capsules(
            figure
                .0
                .iter()
                .map(|&(a, b, r)| (a + shift, b + shift, r))
                .collect(),
        );
        let plane = find_mirror_plane(&moved, &vertices_of(&moved), 0.78);
        assert!((plane.x - 0.513).abs() < 1e-3, "{plane:?}");
        assert!(plane.symmetric, "{plane:?}");
    }

    /// The same figure with a long sword held out to one side: not symmetric.
    #[test]
    fn a_figure_holding_a_sword_to_one_side_is_not_symmetric() {
        let mut parts = legs_and_body();
        parts.push((DVec3::new(0.58, 0.6, 0.5), DVec3::new(0.9, 0.7, 0.5), 0.03));
        let figure = Capsules(parts);
        let plane = find_mirror_plane(&figure, &vertices_of(&figure), 0.78);
        assert!(!plane.symmetric, "{plane:?}");
    }
}
