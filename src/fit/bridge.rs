//! Bridges across a cut inside (docs/rigging.md, "Several pieces and open meshes").
//!
//! The medial spheres of a character built of rigid pieces that only nearly touch (a robot's
//! head on its neck), or with limbs thinner than a sphere's least depth (2τ), fall into parts
//! that no sphere edge joins, and the search cannot place a skeleton across them. When the
//! body is cut so ([`body_is_cut`]), the parts are joined to the largest by one edge each:
//! between two spheres of two parts whose surfaces lie nearest each other, among the first
//! [`PAIRS_TRIED`] pairs so ordered whose segment runs outside the mesh for at most
//! [`MAX_OUTSIDE`] of the height in all (across a small gap, or through a thin limb), nearest
//! bridge first (Prim's order). Outside is where the octree's field and the exact distance to
//! the surface agree on it: the octree alone is too coarse in a thin limb. Parts that no such
//! edge reaches stay apart, and a failed search names them.

use glam::DVec3;

use crate::fit::field::SignedDistance;
use crate::fit::graph::SphereGraph;

/// A part of the graph beyond the largest that holds at least this share of the spheres'
/// volume (the sum of the radii cubed) means the body itself is cut, not an accessory apart.
pub const PART_SHARE: f64 = 0.05;

/// The longest stretch of a bridge outside the mesh, in all, as a share of the height.
const MAX_OUTSIDE: f64 = 0.02;

/// Samples per height along a bridge's segment.
const SAMPLES_PER_HEIGHT: f64 = 200.0;

/// Pairs tried per pair of parts, nearest surfaces first.
const PAIRS_TRIED: usize = 12;

/// The largest parts (by volume) that bridges may join; the crumbs beyond them (a mesh of many
/// loose bits) stay apart, so the pairs of parts tried stay few.
const MAX_PARTS: usize = 32;

/// The sum of the radii cubed of `part`'s spheres.
pub fn volume(graph: &SphereGraph, part: &[usize]) -> f64 {
    part.iter().map(|&v| graph.sphere(v).radius.powi(3)).sum()
}

/// Whether two or more of `parts` each hold [`PART_SHARE`] of the volume.
pub fn body_is_cut(graph: &SphereGraph, parts: &[Vec<usize>]) -> bool {
    let total: f64 = parts.iter().map(|p| volume(graph, p)).sum();
    parts
        .iter()
        .filter(|p| volume(graph, p) >= PART_SHARE * total)
        .count()
        >= 2
}

/// The edges that join the parts of a cut body to its largest part (none when it is not cut),
/// each `(a, b)` with `a < b`. `field` is the octree's signed distance, `surface` the exact one
/// (asked only where the octree says outside), and `height` the mesh's height, all in the
/// graph's frame.
pub fn bridges(
    graph: &SphereGraph,
    field: &dyn SignedDistance,
    surface: &dyn SignedDistance,
    height: f64,
) -> Vec<(usize, usize)> {
    let mut parts = graph.components();
    if !body_is_cut(graph, &parts) {
        return Vec::new();
    }
    parts.truncate(MAX_PARTS);
    let outside = |p: DVec3| field.signed_distance(p) > 0.0 && surface.signed_distance(p) > 0.0;
    // Per pair of parts, the allowed bridge with the smallest gap, if any (symmetric).
    let n = parts.len();
    let mut between = vec![None; n * n];
    for i in 0..n {
        for j in i + 1..n {
            between[i * n + j] = bridge(graph, &parts[i], &parts[j], &outside, height);
            between[j * n + i] = between[i * n + j];
        }
    }
    // Prim's order from the largest part: the part with the nearest bridge to the joined ones
    // next, until no bridge reaches one that is left.
    let mut joined = vec![false; n];
    joined[0] = true;
    let mut bridges = Vec::new();
    loop {
        let best = (0..n)
            .filter(|&i| joined[i])
            .flat_map(|i| (0..n).filter(|&j| !joined[j]).map(move |j| (i, j)))
            .filter_map(|(i, j)| between[i * n + j].map(|(gap, a, b)| (gap, j, a, b)))
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let Some((_, j, a, b)) = best else { break };
        joined[j] = true;
        bridges.push((a.min(b), a.max(b)));
    }
    bridges
}

/// The gap between the surfaces of spheres `a` and `b` (negative where they overlap).
fn gap(graph: &SphereGraph, a: usize, b: usize) -> f64 {
    graph.centre(a).distance(graph.centre(b)) - graph.sphere(a).radius - graph.sphere(b).radius
}

/// The allowed bridge between parts `from` and `to` with the smallest gap: the gap and its
/// ends (in `from`, in `to`).
fn bridge(
    graph: &SphereGraph,
    from: &[usize],
    to: &[usize],
    outside: &dyn Fn(DVec3) -> bool,
    height: f64,
) -> Option<(f64, usize, usize)> {
    let mut pairs: Vec<(f64, usize, usize)> = from
        .iter()
        .flat_map(|&a| to.iter().map(move |&b| (gap(graph, a, b), a, b)))
        .collect();
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    pairs.into_iter().take(PAIRS_TRIED).find(|&(_, a, b)| {
        outside_length(graph.centre(a), graph.centre(b), outside, height) <= MAX_OUTSIDE * height
    })
}

/// How much of the segment from `a` to `b` lies outside the mesh, sampled
/// [`SAMPLES_PER_HEIGHT`] times per height (at least 8 times).
fn outside_length(a: DVec3, b: DVec3, outside: &dyn Fn(DVec3) -> bool, height: f64) -> f64 {
    let length = a.distance(b);
    let n = ((length / height * SAMPLES_PER_HEIGHT).ceil() as usize).max(8);
    let count = (0..n)
        .filter(|&s| outside(a.lerp(b, (s as f64 + 0.5) / n as f64)))
        .count();
    length * count as f64 / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::testing::Capsules;

    /// Two capsules of radius 0.05 end to end along y, `gap` apart between their tips, and a
    /// crumb (a tiny ball) far to the side; the mesh is 1 high.
    fn two_pieces(gap: f64) -> (Capsules, SphereGraph) {
        let lower = (DVec3::ZERO, DVec3::new(0.0, 0.45, 0.0), 0.05);
        let start = 0.45 + 0.1 + gap;
        let upper = (
            DVec3::new(0.0, start, 0.0),
            DVec3::new(0.0, start + 0.4, 0.0),
            0.05,
        );
        let crumb = (DVec3::new(0.5, 0.5, 0.0), DVec3::new(0.5, 0.5, 0.0), 0.01);
        let body = Capsules(vec![lower, upper, crumb]);
        let graph = SphereGraph::new(&body.medial_spheres());
        (body, graph)
    }

    #[test]
    fn pieces_a_small_gap_apart_are_bridged_tip_to_tip_and_the_crumb_left_alone() {
        let (body, graph) = two_pieces(0.01);
        assert_eq!(graph.components().len(), 3);
        let bridges = bridges(&graph, &body, &body, 1.0);
        assert_eq!(bridges.len(), 1, "{bridges:?}");
        let (a, b) = bridges[0];
        // The spheres all have the capsules' radius, so the nearest surfaces are those of the
        // lower piece's highest sphere and the upper piece's lowest.
        let ys = |keep: &dyn Fn(f64) -> bool| -> Vec<f64> {
            (0..graph.len())
                .map(|v| graph.centre(v))
                .filter(|c| c.x == 0.0 && keep(c.y))
                .map(|c| c.y)
                .collect()
        };
        let top_of_lower = ys(&|y| y < 0.5).into_iter().fold(f64::MIN, f64::max);
        let bottom_of_upper = ys(&|y| y > 0.5).into_iter().fold(f64::MAX, f64::min);
        let mut ends = [graph.centre(a).y, graph.centre(b).y];
        ends.sort_by(f64::total_cmp);
        assert_eq!(ends, [top_of_lower, bottom_of_upper]);
        assert!(graph.centre(a).x == 0.0 && graph.centre(b).x == 0.0);
    }

    #[test]
    fn a_gap_wider_than_the_outside_limit_is_not_bridged() {
        // 3 % of the height outside, over the 2 % a bridge may cross.
        let (body, graph) = two_pieces(0.03);
        assert!(body_is_cut(&graph, &graph.components()));
        assert!(bridges(&graph, &body, &body, 1.0).is_empty());
    }

    #[test]
    fn a_body_with_only_a_crumb_apart_is_not_cut() {
        let lower = (DVec3::ZERO, DVec3::new(0.0, 0.9, 0.0), 0.05);
        let crumb = (DVec3::new(0.5, 0.5, 0.0), DVec3::new(0.5, 0.5, 0.0), 0.01);
        let body = Capsules(vec![lower, crumb]);
        let graph = SphereGraph::new(&body.medial_spheres());
        assert_eq!(graph.components().len(), 2);
        assert!(!body_is_cut(&graph, &graph.components()));
        assert!(bridges(&graph, &body, &body, 1.0).is_empty());
    }
}
