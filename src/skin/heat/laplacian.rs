//! The cotangent Laplacian of a triangle mesh, normalised by one-ring areas.
//!
//! The Laplace-Beltrami operator is `Δ = -M⁻¹ L` (docs/weights.md, eq. 2), where
//!
//! - `L` is the cotangent stiffness matrix, positive semi-definite: for an edge `ij` with
//!   opposite angles `α`, `β`, `L_ij = -½(cot α + cot β)`, and `L_ii = -Σ_j L_ij`; it is
//!   kept as the list of edge weights `½(cot α + cot β)`;
//! - `M` is diagonal: `M_ii` is the area of the triangles around vertex `i` (its one-ring).
//!   That is Pinocchio's normalisation; the barycentric cell often used instead is a third of
//!   it, which would triple `H` relative to `Δ` (docs/weights.md explains the choice).
//!
//! Cotangents blow up on slivers: an angle near 0 gives `cot → +∞`, one near π gives
//! `cot → -∞`. A sliver's three cotangents are scaled down together (see [`COT_CAP`]), and a
//! zero-area triangle gets a small fixed weight instead (see [`DEGENERATE_EDGE_WEIGHT`]).

use glam::DVec3;

/// Largest `|cot|` a triangle may contribute (angles within 0.06° of 0 or π exceed it). A
/// triangle whose largest `|cot|` is above the cap has all three of its cotangents scaled by
/// the same factor. Scaling them together, rather than clamping each angle, keeps the
/// triangle's stiffness matrix positive semi-definite: its cotangents satisfy
/// `cot A cot B + cot B cot C + cot C cot A = 1`, and clamping one sliver angle without the
/// others breaks that identity and makes the system indefinite.
pub const COT_CAP: f64 = 1e3;

/// A triangle whose doubled area is below this fraction of its longest edge squared is
/// degenerate (collinear corners): it has no angles to take cotangents of.
pub const DEGENERATE_RELATIVE_AREA: f64 = 1e-12;

/// The weight a degenerate triangle gives each of its edges instead of cotangents: small (the
/// cotangent of an 89.94° angle) but positive, so that a vertex surrounded by degenerate
/// triangles stays coupled to its neighbours and the system stays non-singular.
pub const DEGENERATE_EDGE_WEIGHT: f64 = 1e-3;

/// `L` as a list of edges, and `M` as a vector.
#[derive(Debug, Clone)]
pub struct CotangentLaplacian {
    /// `(i, j, w)` with `i < j`, one entry per edge, `w = ½(cot α + cot β)` (may be negative
    /// for a non-Delaunay edge).
    pub edges: Vec<(u32, u32, f64)>,
    /// One-ring area of each vertex: the summed area of its triangles.
    pub areas: Vec<f64>,
    /// Indices of the triangles treated as degenerate.
    pub degenerate_triangles: Vec<usize>,
}

impl CotangentLaplacian {
    /// Builds `L` and `M` for `triangles` over `positions` (indices must be in range).
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Self {
        let mut half: Vec<(u64, f64)> = Vec::with_capacity(triangles.len() * 3);
        let mut areas = vec![0.0; positions.len()];
        let mut degenerate_triangles = Vec::new();
        let key = |a: u32, b: u32| {
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            (u64::from(lo) << 32) | u64::from(hi)
        };
        for (index, t) in triangles.iter().enumerate() {
            let p = t.map(|v| positions[v as usize]);
            let doubled_area = (p[1] - p[0]).cross(p[2] - p[0]).length();
            let longest_sq = (0..3)
                .map(|k| (p[(k + 1) % 3] - p[k]).length_squared())
                .fold(0.0, f64::max);
            if doubled_area <= DEGENERATE_RELATIVE_AREA * longest_sq {
                degenerate_triangles.push(index);
                for k in 0..3 {
                    half.push((key(t[k], t[(k + 1) % 3]), DEGENERATE_EDGE_WEIGHT));
                }
                continue;
            }
            let mut cot = [0.0; 3];
            for (k, c) in cot.iter_mut().enumerate() {
                areas[t[k] as usize] += doubled_area / 2.0;
                // The angle at corner k; |a x b| is the doubled area for every corner.
                let (a, b) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
                *c = a.dot(b) / doubled_area;
            }
            let largest = cot.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
            let scale = if largest > COT_CAP {
                COT_CAP / largest
            } else {
                1.0
            };
            for (k, c) in cot.iter().enumerate() {
                // The angle at corner k is opposite the edge joining the other two corners.
                half.push((key(t[(k + 1) % 3], t[(k + 2) % 3]), 0.5 * scale * c));
            }
        }
        half.sort_unstable_by_key(|h| h.0);
        let edges = half
            .chunk_by(|x, y| x.0 == y.0)
            .map(|group| {
                let k = group[0].0;
                ((k >> 32) as u32, k as u32, group.iter().map(|h| h.1).sum())
            })
            .collect();
        CotangentLaplacian {
            edges,
            areas,
            degenerate_triangles,
        }
    }

    /// The same operator with negative edge weights set to zero. Non-negative weights make
    /// `L + D` (D ≥ 0 diagonal, non-zero on every component) a symmetric M-matrix, hence
    /// positive definite: the fallback when the exact cotangent system fails to factor.
    pub fn without_negative_weights(&self) -> Self {
        let mut clamped = self.clone();
        for e in &mut clamped.edges {
            e.2 = e.2.max(0.0);
        }
        clamped
    }

    /// How many edges have a negative weight (non-Delaunay edges).
    pub fn negative_edges(&self) -> usize {
        self.edges.iter().filter(|e| e.2 < 0.0).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn weight(l: &CotangentLaplacian, i: u32, j: u32) -> f64 {
        l.edges
            .iter()
            .find(|e| (e.0, e.1) == (i, j))
            .map(|e| e.2)
            .unwrap()
    }

    #[test]
    fn right_isosceles_triangle_has_hand_computed_weights_and_areas() {
        // Right angle at vertex 0 (cot 90° = 0), 45° at the others (cot 45° = 1).
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let l = CotangentLaplacian::new(&p, &[[0, 1, 2]]);
        assert!((weight(&l, 1, 2) - 0.0).abs() < 1e-15);
        assert!((weight(&l, 0, 1) - 0.5).abs() < 1e-15);
        assert!((weight(&l, 0, 2) - 0.5).abs() < 1e-15);
        // Each corner's one-ring is the whole triangle, of area ½.
        for a in &l.areas {
            assert!((a - 0.5).abs() < 1e-15);
        }
    }

    #[test]
    fn shared_edge_sums_both_opposite_cotangents() {
        // A unit square split along 1-2: both opposite angles are 90°, the edge weight is 0;
        // each outer edge sees one 45° angle: weight ½.
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        let l = CotangentLaplacian::new(&p, &[[0, 1, 2], [1, 3, 2]]);
        assert!(weight(&l, 1, 2).abs() < 1e-15);
        assert!((weight(&l, 0, 1) - 0.5).abs() < 1e-15);
        assert!((weight(&l, 2, 3) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn collinear_triangle_is_degenerate_and_gets_the_small_fixed_weight() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::new(2.0, 0.0, 0.0)];
        let l = CotangentLaplacian::new(&p, &[[0, 1, 2]]);
        assert_eq!(l.degenerate_triangles, vec![0]);
        assert!(l.edges.iter().all(|e| e.2 == DEGENERATE_EDGE_WEIGHT));
        assert!(l.areas.iter().all(|&a| a == 0.0));
    }

    #[test]
    fn sliver_weights_are_capped_and_stay_positive_semidefinite() {
        // Corner 2 sits 1e-7 off the middle of edge 0-1: angles of about 2e-7 rad at 0 and 1
        // (cot 5e6) and nearly π at 2 (cot -2.5e6).
        let p = [DVec3::ZERO, DVec3::X, DVec3::new(0.5, 1e-7, 0.0)];
        let l = CotangentLaplacian::new(&p, &[[0, 1, 2]]);
        assert!(l.degenerate_triangles.is_empty());
        assert!(
            l.edges
                .iter()
                .all(|e| e.2.abs() <= 0.5 * COT_CAP * (1.0 + 1e-12))
        );
        // The energy Σ w_ij (f_i - f_j)² must not go negative, in particular for the linear
        // field f = x, which a per-angle clamp would make negative.
        for f in [
            [0.0_f64, 1.0, 0.5],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.3, -2.0, 0.7],
        ] {
            let energy: f64 = l
                .edges
                .iter()
                .map(|&(i, j, w)| w * (f[i as usize] - f[j as usize]).powi(2))
                .sum();
            assert!(energy >= -1e-9, "energy {energy} for {f:?}");
        }
    }

    #[test]
    fn clamping_removes_only_negative_weights() {
        // An obtuse pair: both angles opposite edge 0-1 are 120°, so the edge weight is
        // cot 120° = -1/sqrt(3).
        let h = 0.5 / 3f64.sqrt();
        let p = [
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, h, 0.0),
            DVec3::new(0.5, -h, 0.0),
        ];
        let l = CotangentLaplacian::new(&p, &[[0, 1, 2], [1, 0, 3]]);
        assert!((weight(&l, 0, 1) + 1.0 / 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(l.negative_edges(), 1);
        let c = l.without_negative_weights();
        assert_eq!(weight(&c, 0, 1), 0.0);
        assert_eq!(weight(&c, 0, 2), weight(&l, 0, 2));
    }
}
