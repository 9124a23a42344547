//! A bounding-volume hierarchy over triangles, and segment/ray–triangle intersection.
//!
//! Visibility asks, for every vertex, whether a short segment into the mesh crosses the
//! surface; a linear scan of 14k triangles per query would dominate the run time. The tree is
//! a plain binary BVH split at the median centroid of the widest axis, leaves of up to
//! [`LEAF_SIZE`] triangles. Intersection is Möller–Trumbore in f64, two-sided, and each hit
//! records whether the segment leaves or enters the surface (sign against the face normal).

use glam::DVec3;

/// Most triangles in a leaf.
const LEAF_SIZE: usize = 4;

/// Relative tolerance of the barycentric tests: a hit that lands on a shared edge is reported
/// by both triangles rather than by neither (the caller merges duplicates).
const BARYCENTRIC_SLACK: f64 = 1e-12;

#[derive(Debug, Clone, Copy)]
struct Aabb {
    min: DVec3,
    max: DVec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    fn grow(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// Slab test of the segment `origin + t dir`, `t in [0, t_max]`, inclusive of the faces
    /// (a segment running in the plane of a face touches the box).
    fn hit_by(&self, origin: DVec3, inv_dir: DVec3, t_max: f64) -> bool {
        let (mut near, mut far) = (0.0_f64, t_max);
        for k in 0..3 {
            if inv_dir[k].is_infinite() {
                // Parallel to this slab: inside it or not, whatever t.
                if origin[k] < self.min[k] || origin[k] > self.max[k] {
                    return false;
                }
                continue;
            }
            let t0 = (self.min[k] - origin[k]) * inv_dir[k];
            let t1 = (self.max[k] - origin[k]) * inv_dir[k];
            near = near.max(t0.min(t1));
            far = far.min(t0.max(t1));
        }
        // Relative slack: the box and the triangle in it may meet the segment at one point.
        near <= far + 1e-12 * (near.abs() + far.abs())
    }
}

#[derive(Debug, Clone)]
struct Node {
    bounds: Aabb,
    /// For a leaf: first triangle in `order`; for an inner node: index of the left child
    /// (the right child follows the whole left subtree, at `right`).
    start: u32,
    /// Number of triangles for a leaf, 0 for an inner node.
    count: u32,
    right: u32,
}

/// Whether a segment crosses the surface going out (along the face normal) or in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossing {
    /// The direction has a positive dot product with the face normal.
    Leaving,
    /// The direction has a negative dot product with the face normal.
    Entering,
}

/// One intersection of a segment with a triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Segment parameter in `[0, t_max]`.
    pub t: f64,
    pub triangle: u32,
    pub crossing: Crossing,
}

/// The tree. Holds its own copy of the triangles' corners.
#[derive(Debug, Clone)]
pub struct TriangleBvh {
    nodes: Vec<Node>,
    /// Triangle indices in leaf order.
    order: Vec<u32>,
    corners: Vec<[DVec3; 3]>,
}

impl TriangleBvh {
    /// Builds the tree (indices in `triangles` must be in range of `positions`).
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Self {
        let corners: Vec<[DVec3; 3]> = triangles
            .iter()
            .map(|t| t.map(|v| positions[v as usize]))
            .collect();
        let centroids: Vec<DVec3> = corners.iter().map(|c| (c[0] + c[1] + c[2]) / 3.0).collect();
        let mut bvh = TriangleBvh {
            nodes: Vec::with_capacity(2 * triangles.len() / LEAF_SIZE + 1),
            order: (0..triangles.len() as u32).collect(),
            corners,
        };
        if !triangles.is_empty() {
            bvh.build(0, triangles.len(), &centroids);
        }
        bvh
    }

    /// Appends the subtree over `order[start..end]` and returns its node index.
    fn build(&mut self, start: usize, end: usize, centroids: &[DVec3]) -> u32 {
        let mut bounds = Aabb::EMPTY;
        let mut centre_bounds = Aabb::EMPTY;
        for &t in &self.order[start..end] {
            for c in self.corners[t as usize] {
                bounds.grow(c);
            }
            centre_bounds.grow(centroids[t as usize]);
        }
        let index = self.nodes.len() as u32;
        self.nodes.push(Node {
            bounds,
            start: start as u32,
            count: (end - start) as u32,
            right: 0,
        });
        if end - start <= LEAF_SIZE {
            return index;
        }
        let extent = centre_bounds.max - centre_bounds.min;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = start + (end - start) / 2;
        self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
        });
        let left = self.build(start, mid, centroids);
        let right = self.build(mid, end, centroids);
        let node = &mut self.nodes[index as usize];
        node.count = 0;
        node.start = left;
        node.right = right;
        index
    }

    /// Every hit of the segment `origin + t dir`, `0 < t <= t_max` (use `f64::INFINITY` for a
    /// ray). Unsorted.
    pub fn hits(&self, origin: DVec3, dir: DVec3, t_max: f64) -> Vec<Hit> {
        let mut out = Vec::new();
        if self.nodes.is_empty() {
            return out;
        }
        let inv_dir = DVec3::ONE / dir;
        let mut stack = vec![0u32];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n as usize];
            if !node.bounds.hit_by(origin, inv_dir, t_max) {
                continue;
            }
            if node.count == 0 {
                stack.push(node.right);
                stack.push(node.start);
                continue;
            }
            for &t in &self.order[node.start as usize..(node.start + node.count) as usize] {
                if let Some((s, crossing)) = intersect(&self.corners[t as usize], origin, dir) {
                    if s > 0.0 && s <= t_max {
                        out.push(Hit {
                            t: s,
                            triangle: t,
                            crossing,
                        });
                    }
                }
            }
        }
        out
    }
}

/// Möller–Trumbore: the line parameter where `origin + t dir` meets the triangle, if it does,
/// and on which side. Edges count as inside (within [`BARYCENTRIC_SLACK`]); a line in the
/// triangle's plane is no hit.
pub fn intersect(c: &[DVec3; 3], origin: DVec3, dir: DVec3) -> Option<(f64, Crossing)> {
    let e1 = c[1] - c[0];
    let e2 = c[2] - c[0];
    let p = dir.cross(e2);
    let det = e1.dot(p);
    // Scale-free parallel test: |det| = |dir| |e1 x e2| |cos(angle to the normal)|.
    let normal = e1.cross(e2);
    if det.abs() <= 1e-14 * dir.length() * normal.length() || det == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - c[0];
    let u = s.dot(p) * inv;
    if !(-BARYCENTRIC_SLACK..=1.0 + BARYCENTRIC_SLACK).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < -BARYCENTRIC_SLACK || u + v > 1.0 + BARYCENTRIC_SLACK {
        return None;
    }
    let t = e2.dot(q) * inv;
    let crossing = if dir.dot(normal) > 0.0 {
        Crossing::Leaving
    } else {
        Crossing::Entering
    };
    Some((t, crossing))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRI: [DVec3; 3] = [DVec3::ZERO, DVec3::X, DVec3::Y];

    #[test]
    fn segment_through_the_interior_hits_at_the_plane() {
        let (t, c) = intersect(&TRI, DVec3::new(0.25, 0.25, -1.0), DVec3::Z * 4.0).unwrap();
        assert!((t - 0.25).abs() < 1e-15);
        // The normal of (0, X, Y) is +Z: moving along +Z leaves.
        assert_eq!(c, Crossing::Leaving);
        let (_, c) = intersect(&TRI, DVec3::new(0.25, 0.25, 1.0), -DVec3::Z).unwrap();
        assert_eq!(c, Crossing::Entering);
    }

    #[test]
    fn line_outside_the_triangle_misses() {
        assert!(intersect(&TRI, DVec3::new(0.75, 0.75, -1.0), DVec3::Z).is_none());
        assert!(intersect(&TRI, DVec3::new(-0.1, 0.5, -1.0), DVec3::Z).is_none());
    }

    #[test]
    fn line_in_the_plane_is_no_hit() {
        assert!(intersect(&TRI, DVec3::new(-1.0, 0.25, 0.0), DVec3::X).is_none());
    }

    /// A deterministic pseudo-random sequence (an LCG), so the test needs no extra crate.
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn tree_query_finds_exactly_what_a_linear_scan_finds() {
        let mut s = 7u64;
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for i in 0..300u32 {
            let centre = DVec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 10.0;
            for _ in 0..3 {
                positions.push(centre + DVec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)));
            }
            triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        let bvh = TriangleBvh::new(&positions, &triangles);
        for _ in 0..200 {
            let a = DVec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 11.0;
            let b = DVec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 11.0;
            let mut got: Vec<u32> = bvh.hits(a, b - a, 1.0).iter().map(|h| h.triangle).collect();
            got.sort_unstable();
            let want: Vec<u32> = (0..triangles.len() as u32)
                .filter(|&t| {
                    let c = triangles[t as usize].map(|v| positions[v as usize]);
                    intersect(&c, a, b - a).is_some_and(|(t, _)| t > 0.0 && t <= 1.0)
                })
                .collect();
            assert_eq!(got, want);
        }
    }

    #[test]
    fn hits_beyond_the_end_of_the_segment_are_left_out() {
        let positions = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let bvh = TriangleBvh::new(&positions, &[[0, 1, 2]]);
        let origin = DVec3::new(0.25, 0.25, -1.0);
        assert_eq!(bvh.hits(origin, DVec3::Z, 2.0).len(), 1);
        assert_eq!(bvh.hits(origin, DVec3::Z, f64::INFINITY).len(), 1);
        assert!(bvh.hits(origin, DVec3::Z, 0.5).is_empty());
        assert!(bvh.hits(origin, -DVec3::Z, f64::INFINITY).is_empty());
    }

    #[test]
    fn segment_in_the_plane_of_a_flat_box_still_reaches_the_triangle() {
        // The triangle lies in y = 0, so its box is flat in y; the segment runs in that plane
        // (dir.y = 0), where 0 * inf in a naive slab test would cull the box.
        let positions = [DVec3::ZERO, DVec3::X, DVec3::Z];
        let bvh = TriangleBvh::new(&positions, &[[0, 1, 2]]);
        let inv_dir = DVec3::ONE / DVec3::Z;
        assert!(
            bvh.nodes[0]
                .bounds
                .hit_by(DVec3::new(0.2, 0.0, -1.0), inv_dir, 2.0)
        );
        assert!(
            !bvh.nodes[0]
                .bounds
                .hit_by(DVec3::new(0.2, 0.1, -1.0), inv_dir, 2.0)
        );
    }
}
