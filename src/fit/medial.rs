//! Medial samples, the spheres packed on them and the graph between their centres
//! (docs/rigging.md, "Medial spheres and graph").
//!
//! A point lies on the approximate medial surface where the distance field's gradient is
//! discontinuous: there, gradients taken a tiny step apart point in very different directions.
//! The field's gradient is the derivative of each leaf's trilinear interpolant, so it can only
//! jump across a leaf boundary; the samples are therefore the lattice points of the octree (the
//! points where exact distances were evaluated), with the 8 gradients taken diagonally around
//! each, one in every cell that meets there. The octree is finest exactly along the medial
//! surface (where interpolating a crease fails), so the samples are densest there too.

use glam::DVec3;

use super::field::{SignedDistance, Sphere};
use super::octree::{OctreeField, parallel_map};

/// How samples are chosen, spheres packed and edges allowed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MedialOptions {
    /// A sample must lie deeper than this inside the mesh (2τ).
    pub min_depth: f64,
    /// Two of the 8 unit gradients around a sample must have a dot product at most this: 0 is
    /// 90° apart (the known implementation), -0.5 the paper's 120°.
    pub max_gradient_dot: f64,
    /// Offset of the 8 gradient probes from the sample, along each axis; far below the finest
    /// cell, far above rounding.
    pub probe_offset: f64,
    /// Most spheres kept.
    pub max_spheres: usize,
    /// Samples along a non-intersecting edge's segment, each of which must lie deeper than
    /// `segment_depth_ratio` times the smaller radius.
    pub segment_samples: usize,
    pub segment_depth_ratio: f64,
    /// Threads for the sample and edge tests.
    pub threads: usize,
}

impl Default for MedialOptions {
    fn default() -> Self {
        MedialOptions {
            min_depth: 2.0 * 0.003,
            max_gradient_dot: 0.0,
            probe_offset: 1e-6,
            max_spheres: 1000,
            segment_samples: 100,
            segment_depth_ratio: 0.5,
            threads: 2,
        }
    }
}

/// What the medial stage found, for `-v` and the benchmark.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MedialFigures {
    /// Lattice points deep enough to be tested.
    pub candidates: usize,
    /// Of those, the ones on the approximate medial surface.
    pub samples: usize,
    pub spheres: usize,
    /// Edges between intersecting spheres.
    pub intersecting_edges: usize,
    /// Edges that passed the Gabriel and segment tests.
    pub segment_edges: usize,
}

/// The medial samples of `field`, as spheres of radius their depth, deepest first (ties in
/// lattice order).
pub fn medial_samples(field: &OctreeField, options: &MedialOptions) -> (Vec<Sphere>, usize) {
    let candidates: Vec<(DVec3, f64)> = field
        .exact_points()
        .iter()
        .copied()
        .filter(|&(_, v)| v < -options.min_depth)
        .collect();
    let offset = options.probe_offset;
    let on_medial = parallel_map(&candidates, options.threads, |&(p, _)| {
        let gradients: [DVec3; 8] = std::array::from_fn(|c| {
            let corner = DVec3::new(
                if c & 1 == 0 { -1.0 } else { 1.0 },
                if c & 2 == 0 { -1.0 } else { 1.0 },
                if c & 4 == 0 { -1.0 } else { 1.0 },
            );
            field.gradient(p + corner * offset).normalize_or_zero()
        });
        (0..8).any(|a| {
            (a + 1..8).any(|b| {
                gradients[a] != DVec3::ZERO
                    && gradients[b] != DVec3::ZERO
                    && gradients[a].dot(gradients[b]) <= options.max_gradient_dot
            })
        })
    });
    let mut samples: Vec<Sphere> = candidates
        .iter()
        .zip(&on_medial)
        .filter(|(_, on)| **on)
        .map(|(&(centre, v), _)| Sphere { centre, radius: -v })
        .collect();
    // Deepest first. Radii are compared on a grid of 2^-32 (about 2e-10) and ties keep lattice
    // order (the sort is stable): a symmetric mesh has exactly equal radii on both sides, and a
    // copy of it scaled and moved must break those ties the same way despite rounding.
    samples.sort_by_key(|s| std::cmp::Reverse(radius_key(s.radius)));
    (samples, candidates.len())
}

/// The radius on a grid of 2^-32 unit-frame lengths, for ordering.
fn radius_key(radius: f64) -> i64 {
    (radius * RADIUS_QUANTUM_INVERSE).round() as i64
}

const RADIUS_QUANTUM_INVERSE: f64 = (1u64 << 32) as f64;

/// Greedy packing, largest first: a sample whose centre lies inside an accepted sphere is
/// rejected. At most `max_spheres`.
pub fn pack_spheres(samples: &[Sphere], max_spheres: usize) -> Vec<Sphere> {
    let mut grid = SphereGrid::new(SPHERE_GRID_CELLS);
    let mut accepted: Vec<Sphere> = Vec::new();
    for s in samples {
        if accepted.len() >= max_spheres {
            break;
        }
        let covered = grid.candidates(s.centre).iter().any(|&i| {
            let a = &accepted[i as usize];
            (s.centre - a.centre).length_squared() < a.radius * a.radius
        });
        if !covered {
            grid.insert(accepted.len() as u32, s);
            accepted.push(*s);
        }
    }
    accepted
}

/// The graph: an edge between spheres that intersect, and otherwise between two centres whose
/// segment passes the Gabriel test (no other centre inside the ball it is a diameter of) and
/// stays deep inside the mesh all along.
pub fn connect_spheres<F: SignedDistance + Sync>(
    spheres: &[Sphere],
    field: &F,
    options: &MedialOptions,
) -> (Vec<(usize, usize)>, usize, usize) {
    let indices: Vec<usize> = (0..spheres.len()).collect();
    let per_sphere = parallel_map(&indices, options.threads, |&a| {
        let mut edges = Vec::new();
        for b in a + 1..spheres.len() {
            let (sa, sb) = (&spheres[a], &spheres[b]);
            let gap = (sa.centre - sb.centre).length();
            if gap < sa.radius + sb.radius {
                edges.push((b, true));
            } else if deep_segment(sa, sb, field, options) && gabriel(spheres, a, b) {
                edges.push((b, false));
            }
        }
        edges
    });
    let mut edges = Vec::new();
    let (mut intersecting, mut segment) = (0, 0);
    for (a, list) in per_sphere.into_iter().enumerate() {
        for (b, meets) in list {
            if meets {
                intersecting += 1;
            } else {
                segment += 1;
            }
            edges.push((a, b));
        }
    }
    (edges, intersecting, segment)
}

/// Whether every sample along the open segment between the centres lies deeper than the
/// depth ratio times the smaller radius. The midpoint goes first: it fails for most pairs.
fn deep_segment(
    a: &Sphere,
    b: &Sphere,
    field: &impl SignedDistance,
    options: &MedialOptions,
) -> bool {
    let depth = options.segment_depth_ratio * a.radius.min(b.radius);
    let n = options.segment_samples.max(1);
    let at = |t: f64| field.signed_distance(a.centre.lerp(b.centre, t)) < -depth;
    at(0.5) && (1..=n).all(|s| at(s as f64 / (n + 1) as f64))
}

/// No centre other than `a`'s and `b`'s lies strictly inside the ball with the segment between
/// them as its diameter.
fn gabriel(spheres: &[Sphere], a: usize, b: usize) -> bool {
    let (ca, cb) = (spheres[a].centre, spheres[b].centre);
    let mid = (ca + cb) * 0.5;
    let r2 = (ca - cb).length_squared() * 0.25;
    spheres
        .iter()
        .enumerate()
        .all(|(k, s)| k == a || k == b || (s.centre - mid).length_squared() >= r2)
}

/// Cells per axis of the unit cube in the packing's acceleration grid.
const SPHERE_GRID_CELLS: usize = 64;

/// Each accepted sphere listed in every grid cell its ball overlaps, so a point only checks
/// the spheres that might cover it.
struct SphereGrid {
    cells: usize,
    lists: Vec<Vec<u32>>,
}

impl SphereGrid {
    fn new(cells: usize) -> SphereGrid {
        SphereGrid {
            cells,
            lists: vec![Vec::new(); cells * cells * cells],
        }
    }

    fn cell_of(&self, x: f64) -> usize {
        ((x * self.cells as f64).floor().max(0.0) as usize).min(self.cells - 1)
    }

    fn candidates(&self, p: DVec3) -> &[u32] {
        let [i, j, k] = [p.x, p.y, p.z].map(|x| self.cell_of(x));
        &self.lists[i + self.cells * (j + self.cells * k)]
    }

    fn insert(&mut self, index: u32, s: &Sphere) {
        let lo = (s.centre - DVec3::splat(s.radius))
            .to_array()
            .map(|x| self.cell_of(x));
        let hi = (s.centre + DVec3::splat(s.radius))
            .to_array()
            .map(|x| self.cell_of(x));
        for k in lo[2]..=hi[2] {
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    self.lists[i + self.cells * (j + self.cells * k)].push(index);
                }
            }
        }
    }
}
