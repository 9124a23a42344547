//! The penalty terms of the discrete embedding, each a function of what it compares, and the
//! weights Baran and Popović learned for them (docs/rigging.md, "The graph and the search" and
//! "Where the penalties depart from the paper, and why"). A term returns its unweighted value,
//! or `None` for a hard rejection; the search multiplies by [`Weights`].
//!
//! Every term is scaled so that the violation a real character shows (arms 45° below the rest
//! pose's T, a chain a quarter longer than its rest length) costs a few units, and a clearly
//! wrong embedding (a foot at the hand's height, a leg through the other leg) tens: weighted,
//! the first is a few hundredths and the second passes the search's limit of 1.

use glam::DVec3;

use crate::fit::graph::SphereGraph;

/// The learned weights, in the paper's order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    pub length: f64,
    pub direction: f64,
    pub symmetry: f64,
    pub double_use: f64,
    pub foot: f64,
    pub duplicate: f64,
    pub bone_direction: f64,
    pub extremity: f64,
    pub disjoint: f64,
}

/// Baran and Popović's weights, learned on about 400 embeddings.
pub const WEIGHTS: Weights = Weights {
    length: 0.027,
    direction: 0.023,
    symmetry: 0.007,
    double_use: 0.046,
    foot: 0.014,
    duplicate: 0.012,
    bone_direction: 0.072,
    extremity: 0.005,
    disjoint: 0.033,
};

/// A chain whose graph distance is under this fraction of its rest length is rejected.
pub const SHORTEST_FRACTION: f64 = 0.5;

/// A chain turned more than this from its rest direction (radians) is rejected: 150°, so that
/// arms hanging straight down still fit a T-pose skeleton.
pub const MAX_TURN: f64 = 150.0 * std::f64::consts::PI / 180.0;

/// Length: the graph distance `graph` of a chain against its rest length `rest` (both in the
/// unit frame, the rest skeleton scaled to the mesh's height). Too short costs twenty times as
/// much as too long: a shortest path through sphere centres zigzags and characters' necks and
/// limbs vary in proportion, so a long path is common, while a chain that is too short has been
/// put into the wrong, smaller part.
/// Below [`SHORTEST_FRACTION`] of the rest length the chain is rejected.
pub fn length(rest: f64, graph: f64) -> Option<f64> {
    if !(graph >= SHORTEST_FRACTION * rest) {
        return None;
    }
    let relative = (graph - rest) / rest;
    Some(if relative < 0.0 {
        20.0 * relative * relative
    } else {
        relative * relative
    })
}

/// Global direction: the angle between the embedded chain and its rest direction, `3(1 - cos)`
/// (0 aligned, 3 at right angles); rejected beyond [`MAX_TURN`]. A chain of zero length has no
/// direction and costs nothing here (the duplicate term sees it).
pub fn direction(rest: DVec3, embedded: DVec3) -> Option<f64> {
    let cos = cosine(rest, embedded)?;
    if cos < MAX_TURN.cos() {
        return None;
    }
    Some(3.0 * (1.0 - cos))
}

/// Sibling direction: two chains leaving the same joint should spread as they do at rest
/// (the arms on either side of the neck). `4 (cos_embedded - cos_rest)²`.
pub fn sibling_direction(rest: (DVec3, DVec3), embedded: (DVec3, DVec3)) -> f64 {
    match (cosine(rest.0, rest.1), cosine(embedded.0, embedded.1)) {
        (Some(r), Some(e)) => 4.0 * (e - r) * (e - r),
        _ => 0.0,
    }
}

/// Symmetry: a left/right pair of chains with unequal graph lengths, `50 δ²` with `δ` the
/// difference relative to the longer (10 % unequal costs 0.5).
pub fn symmetry(a: f64, b: f64) -> f64 {
    let longer = a.max(b);
    if longer <= 0.0 {
        return 0.0;
    }
    let delta = (a - b) / longer;
    50.0 * delta * delta
}

/// Double use: two chains whose shortest paths share graph vertices (a leg running down the
/// other leg). The vertices each path starts from (where the chain leaves its parent, shared
/// by siblings by construction) do not count. `10 × shared / shorter path's vertex count`;
/// rejected when more than [`MAX_SHARED`] of the shorter path is shared: a limb that hangs
/// from the thorax does not run up the neck first (the cartoon ear taking an arm's place).
pub fn double_use(a: &[usize], b: &[usize]) -> Option<f64> {
    if a.len() < 2 || b.len() < 2 {
        return Some(0.0);
    }
    let (start_a, start_b) = (a[0], b[0]);
    let shared = a[1..]
        .iter()
        .filter(|&&v| v != start_a && v != start_b && b[1..].contains(&v))
        .count();
    let fraction = shared as f64 / (a.len().min(b.len()) - 1) as f64;
    if fraction > MAX_SHARED {
        return None;
    }
    Some(10.0 * fraction)
}

/// The share of a chain's path another chain may run along before the pair is rejected.
pub const MAX_SHARED: f64 = 1.0 / 3.0;

/// Foot: a foot above the lowest sphere centre, `(Δy / 10τ)²` in the unit frame (a foot 3 cm
/// up a 1.8 m character's ankle costs about 1).
pub fn foot(y: f64, lowest: f64) -> f64 {
    let rise = (y - lowest).max(0.0) / 0.03;
    rise * rise
}

/// Duplicate: a joint on its parent's vertex, 1.
pub fn duplicate(vertex: usize, parent_vertex: usize) -> f64 {
    if vertex == parent_vertex { 1.0 } else { 0.0 }
}

/// Per-bone direction: each bone of the split chain against its rest direction, weighted by
/// its share of the chain's rest length, `3 Σ (ℓ_i / L)(1 - cos θ_i)`. `rest` holds the rest
/// bone vectors in chain order, `points` the chain's start and its split joints.
pub fn bone_direction(rest: &[DVec3], points: &[DVec3]) -> f64 {
    let total: f64 = rest.iter().map(|b| b.length()).sum();
    if total <= 0.0 || points.len() != rest.len() + 1 {
        return 0.0;
    }
    rest.iter()
        .zip(points.windows(2))
        .map(|(r, w)| {
            let share = r.length() / total;
            cosine(*r, w[1] - w[0]).map_or(0.0, |cos| share * (1.0 - cos))
        })
        .sum::<f64>()
        * 3.0
}

/// Extremity: how far the graph continues beyond a leaf, away from the body centre: the
/// largest gain of centre distance `from_centre` among the vertices two edges away, in units
/// of the leaf's sphere radius (0 at the tip of a limb).
pub fn extremity(graph: &SphereGraph, vertex: usize, from_centre: &[f64]) -> f64 {
    let here = from_centre[vertex];
    let mut gain: f64 = 0.0;
    for &(a, _) in graph.neighbours(vertex) {
        gain = gain.max(from_centre[a] - here);
        for &(b, _) in graph.neighbours(a) {
            gain = gain.max(from_centre[b] - here);
        }
    }
    let radius = graph.sphere(vertex).radius.max(1e-6);
    (gain / radius).max(0.0)
}

/// Disjoint: two joints whose embedded path through their common ancestor (`via`, the sum of
/// the chains' graph lengths) is much longer than the graph distance between them (`direct`):
/// limbs that meet where the skeleton says they are far apart (both feet on one foot).
/// `max(0, via / direct - 3)`, at most 30.
pub fn disjoint(via: f64, direct: f64) -> f64 {
    if via <= 0.0 {
        return 0.0;
    }
    if direct <= 1e-9 {
        return 30.0;
    }
    (via / direct - 3.0).clamp(0.0, 30.0)
}

/// The cosine of the angle between two vectors; `None` when either is zero.
fn cosine(a: DVec3, b: DVec3) -> Option<f64> {
    let la = a.length();
    let lb = b.length();
    if la <= 1e-12 || lb <= 1e-12 {
        return None;
    }
    Some((a.dot(b) / (la * lb)).clamp(-1.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::field::{MedialSpheres, Sphere};

    #[test]
    fn length_costs_nothing_at_rest_length_and_rejects_below_half() {
        assert_eq!(length(0.4, 0.4), Some(0.0));
        assert_eq!(length(0.4, 0.19), None);
        // 25 % short: 20 × 0.0625 = 1.25; 25 % long: 0.0625.
        assert!((length(0.4, 0.3).unwrap() - 1.25).abs() < 1e-12);
        assert!((length(0.4, 0.5).unwrap() - 0.0625).abs() < 1e-12);
    }

    #[test]
    fn direction_grows_with_the_angle_and_rejects_a_reversal() {
        assert!(direction(DVec3::X, DVec3::X * 3.0).unwrap().abs() < 1e-12);
        // 90°: 3 (1 - 0).
        assert!((direction(DVec3::X, DVec3::Y).unwrap() - 3.0).abs() < 1e-12);
        // 45° down (an A-pose arm against a T-pose): 3 (1 - 1/√2).
        let a = direction(DVec3::X, DVec3::new(1.0, -1.0, 0.0)).unwrap();
        assert!((a - 3.0 * (1.0 - 0.5f64.sqrt())).abs() < 1e-12);
        assert_eq!(direction(DVec3::X, -DVec3::X), None);
    }

    #[test]
    fn siblings_spread_as_at_rest_cost_nothing() {
        let rest = (DVec3::X, -DVec3::X);
        assert!(
            sibling_direction(
                rest,
                (DVec3::new(1.0, -1.0, 0.0), DVec3::new(-1.0, -1.0, 0.0))
            ) > 0.0
        );
        assert_eq!(sibling_direction(rest, (DVec3::X * 2.0, -DVec3::X)), 0.0);
        // Both arms on the same side: cos 1 against -1: 4 × 4.
        assert!((sibling_direction(rest, (DVec3::X, DVec3::X)) - 16.0).abs() < 1e-12);
    }

    #[test]
    fn symmetry_is_zero_for_equal_lengths_and_half_at_ten_percent() {
        assert_eq!(symmetry(0.3, 0.3), 0.0);
        assert!((symmetry(1.0, 0.9) - 0.5).abs() < 1e-12);
        assert!((symmetry(0.9, 1.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn double_use_counts_shared_vertices_past_the_start() {
        // Siblings from vertex 0 that part at once share nothing.
        assert_eq!(double_use(&[0, 1, 2], &[0, 3, 4]), Some(0.0));
        // One vertex of the shorter path's 4 steps shared: 10 / 4.
        assert_eq!(double_use(&[0, 1, 2, 3, 4], &[0, 1, 5, 6, 7, 8]), Some(2.5));
        // Running down the same limb: all of the shorter path shared, rejected.
        assert_eq!(double_use(&[0, 1, 2], &[0, 1, 2, 5]), None);
        // A child's path leaving its parent's end shares only that start.
        assert_eq!(double_use(&[0, 1, 2], &[2, 6, 7]), Some(0.0));
    }

    #[test]
    fn a_foot_on_the_ground_costs_nothing_and_one_at_the_knee_is_rejected() {
        assert_eq!(foot(0.05, 0.05), 0.0);
        assert!((foot(0.08, 0.05) - 1.0).abs() < 1e-12);
        // A knee 0.25 above the ground: (0.25 / 0.03)² ≈ 69, × 0.014 ≈ 0.97; higher passes 1.
        assert!(foot(0.35, 0.05) * WEIGHTS.foot > 1.0);
    }

    #[test]
    fn duplicate_is_one_on_the_parents_vertex() {
        assert_eq!(duplicate(4, 4), 1.0);
        assert_eq!(duplicate(4, 5), 0.0);
    }

    #[test]
    fn bone_direction_weights_each_bone_by_its_share_of_the_chain() {
        // A chain of two bones 1 and 3 long along x; the split bends the long one to y.
        let rest = [DVec3::X, DVec3::X * 3.0];
        let straight = [DVec3::ZERO, DVec3::X, DVec3::X * 4.0];
        assert!(bone_direction(&rest, &straight).abs() < 1e-12);
        let bent = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 3.0, 0.0)];
        assert!((bone_direction(&rest, &bent) - 3.0 * 0.75).abs() < 1e-12);
    }

    #[test]
    fn extremity_is_zero_at_a_tip_and_positive_inside_a_limb() {
        // A path 0-1-2-3-4 along x, radius 0.1; distances from vertex 0.
        let spheres = (0..5)
            .map(|i| Sphere {
                centre: DVec3::new(i as f64 * 0.1, 0.0, 0.0),
                radius: 0.1,
            })
            .collect();
        let graph = SphereGraph::new(&MedialSpheres {
            spheres,
            edges: vec![(0, 1), (1, 2), (2, 3), (3, 4)],
        });
        let from_centre: Vec<f64> = (0..5).map(|v| graph.distance(0, v)).collect();
        assert_eq!(extremity(&graph, 4, &from_centre), 0.0);
        // Two edges on from vertex 2 the graph goes 0.2 farther: 2 radii.
        assert!((extremity(&graph, 2, &from_centre) - 2.0).abs() < 1e-9);
    }

    #[test]
    fn disjoint_is_zero_for_limbs_apart_and_large_for_joints_together() {
        assert_eq!(disjoint(1.0, 0.9), 0.0);
        assert_eq!(disjoint(1.0, 0.0), 30.0);
        assert!((disjoint(1.0, 0.2) - 2.0).abs() < 1e-12);
    }
}
