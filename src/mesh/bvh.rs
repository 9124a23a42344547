//! A bounding-volume hierarchy over triangles, and segment/ray–triangle intersection.
//!
//! Visibility asks, for every vertex, whether a short segment into the mesh crosses the
//! surface; a linear scan of 14k triangles per query would dominate the run time. The tree is
//! a plain binary BVH split at the median centroid of the widest axis, leaves of up to
//! [`LEAF_SIZE`] triangles. Intersection is Möller–Trumbore in f64, two-sided, and each hit
//! records whether the segment leaves or enters the surface (sign against the face normal).
//!
//! The skeleton fit (`fit`) asks the same tree for the nearest point on the surface
//! ([`TriangleBvh::nearest`]) and walks its nodes ([`TriangleBvh::node`]) to sum winding numbers
//! hierarchically, so both layers share one tree (docs/rigging.md, "Distance field").

use glam::DVec3;

/// Most triangles in a leaf.
const LEAF_SIZE: usize = 4;

/// Entries of the nearest-point query's stack (see [`TriangleBvh::nearest_from`]).
const NEAREST_STACK: usize = 96;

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

    /// Squared distance from `p` to the box (0 inside).
    fn distance_squared(&self, p: DVec3) -> f64 {
        let d = (self.min - p).max(p - self.max).max(DVec3::ZERO);
        d.length_squared()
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

/// The point of the surface nearest to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    pub point: DVec3,
    pub distance_squared: f64,
    pub triangle: u32,
}

/// A node of the tree, as [`TriangleBvh::node`] shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NodeView<'a> {
    /// Two children, by node index.
    Inner { left: usize, right: usize },
    /// Triangle indices (into the `triangles` the tree was built from).
    Leaf { triangles: &'a [u32] },
}

/// The tree. Holds its own copy of the triangles' corners.
#[derive(Debug, Clone)]
pub struct TriangleBvh {
    nodes: Vec<Node>,
    /// Triangle indices in leaf order.
    order: Vec<u32>,
    corners: Vec<[DVec3; 3]>,
    /// Unit normal of each triangle (zero when degenerate), for a quick lower bound on the
    /// distance in nearest-point queries.
    normals: Vec<DVec3>,
}

impl TriangleBvh {
    /// Builds the tree (indices in `triangles` must be in range of `positions`).
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Self {
        let corners: Vec<[DVec3; 3]> = triangles
            .iter()
            .map(|t| t.map(|v| positions[v as usize]))
            .collect();
        let centroids: Vec<DVec3> = corners.iter().map(|c| (c[0] + c[1] + c[2]) / 3.0).collect();
        let normals = corners
            .iter()
            .map(|c| (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero())
            .collect();
        let mut bvh = TriangleBvh {
            nodes: Vec::with_capacity(2 * triangles.len() / LEAF_SIZE + 1),
            order: (0..triangles.len() as u32).collect(),
            corners,
            normals,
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
                if let Some((s, crossing)) = intersect(&self.corners[t as usize], origin, dir)
                    && s > 0.0
                    && s <= t_max
                {
                    out.push(Hit {
                        t: s,
                        triangle: t,
                        crossing,
                    });
                }
            }
        }
        out
    }
}

impl TriangleBvh {
    /// The nearest point of the triangles to `p` among those closer than `max_distance` (use
    /// `f64::INFINITY` for no bound), or `None` when there is none. Children are visited nearer
    /// box first and boxes no nearer than the best so far are skipped, so a good bound (say the
    /// distance of a neighbouring point plus the way to it) prunes most of the tree. Ties go to
    /// the triangle met first, which makes the answer deterministic.
    pub fn nearest(&self, p: DVec3, max_distance: f64) -> Option<Nearest> {
        self.nearest_from(p, None, max_distance)
    }

    /// [`TriangleBvh::nearest`], starting from triangle `hint` (say, the nearest triangle of a
    /// neighbouring point): its distance bounds the search from the first node on. The answer
    /// is the same with or without a hint, up to ties.
    pub fn nearest_from(&self, p: DVec3, hint: Option<u32>, max_distance: f64) -> Option<Nearest> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best: Option<Nearest> = None;
        let mut best_d2 = max_distance * max_distance;
        let consider = |t: u32, best: &mut Option<Nearest>, best_d2: &mut f64| {
            let c = &self.corners[t as usize];
            // The distance to the triangle's plane bounds the distance to the triangle.
            let plane = self.normals[t as usize].dot(p - c[0]);
            if plane * plane >= *best_d2 {
                return;
            }
            let q = closest_point_on_triangle(c, p);
            let d2 = (q - p).length_squared();
            if d2 < *best_d2 {
                *best_d2 = d2;
                *best = Some(Nearest {
                    point: q,
                    distance_squared: d2,
                    triangle: t,
                });
            }
        };
        if let Some(t) = hint.filter(|&t| (t as usize) < self.corners.len()) {
            consider(t, &mut best, &mut best_d2);
        }
        // A fixed stack, no allocation per query: the median split keeps the depth within
        // log2 of the triangle count plus one (at most 33 for u32 indices), and the walk holds
        // at most one entry per level plus one.
        let mut stack = [(0u32, 0.0f64); NEAREST_STACK];
        stack[0] = (0, self.nodes[0].bounds.distance_squared(p));
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let (n, box_d2) = stack[len];
            if box_d2 >= best_d2 {
                continue;
            }
            let node = &self.nodes[n as usize];
            if node.count == 0 {
                let (a, b) = (node.start, node.right);
                let da = self.nodes[a as usize].bounds.distance_squared(p);
                let db = self.nodes[b as usize].bounds.distance_squared(p);
                // The nearer child goes on top so that it tightens the bound first.
                let (near, far) = if da <= db {
                    ((a, da), (b, db))
                } else {
                    ((b, db), (a, da))
                };
                stack[len] = far;
                stack[len + 1] = near;
                len += 2;
                continue;
            }
            for &t in &self.order[node.start as usize..(node.start + node.count) as usize] {
                consider(t, &mut best, &mut best_d2);
            }
        }
        best
    }

    /// Number of nodes; node 0 is the root, and every node comes before its children.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The box of node `n` as `(min, max)`.
    pub fn node_bounds(&self, n: usize) -> (DVec3, DVec3) {
        let b = self.nodes[n].bounds;
        (b.min, b.max)
    }

    /// What node `n` holds.
    pub fn node(&self, n: usize) -> NodeView<'_> {
        let node = &self.nodes[n];
        if node.count == 0 {
            NodeView::Inner {
                left: node.start as usize,
                right: node.right as usize,
            }
        } else {
            NodeView::Leaf {
                triangles: &self.order[node.start as usize..(node.start + node.count) as usize],
            }
        }
    }

    /// The corners of triangle `t` (an index into the `triangles` the tree was built from).
    pub fn corners(&self, t: u32) -> &[DVec3; 3] {
        &self.corners[t as usize]
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.corners.len()
    }
}

/// The point of triangle `c` nearest to `p`, by the Voronoi regions of its corners, edges and
/// face (Ericson, "Real-Time Collision Detection", §5.1.5). A degenerate triangle gives the
/// nearest point of its corners and edges.
pub fn closest_point_on_triangle(c: &[DVec3; 3], p: DVec3) -> DVec3 {
    let (a, b, cc) = (c[0], c[1], c[2]);
    let ab = b - a;
    let ac = cc - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + ab * v;
    }
    let cp = p - cc;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return cc;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + ac * w;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + (cc - b) * w;
    }
    let denom = va + vb + vc;
    if denom <= 0.0 || !denom.is_finite() {
        // Degenerate (collinear corners): the nearest point of the three edges.
        return [(a, b), (b, cc), (cc, a)]
            .iter()
            .map(|&(s, e)| closest_point_on_segment(s, e, p))
            .min_by(|x, y| {
                (*x - p)
                    .length_squared()
                    .total_cmp(&(*y - p).length_squared())
            })
            .unwrap_or(a);
    }
    let v = vb / denom;
    let w = vc / denom;
    a + ab * v + ac * w
}

fn closest_point_on_segment(a: DVec3, b: DVec3, p: DVec3) -> DVec3 {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 == 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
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

    /// `count` random unit-sized triangles scattered over a 10-unit cube.
    fn triangle_soup(s: &mut u64, count: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for i in 0..count {
            let centre = DVec3::new(lcg(s), lcg(s), lcg(s)) * 10.0;
            for _ in 0..3 {
                positions.push(centre + DVec3::new(lcg(s), lcg(s), lcg(s)));
            }
            triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        (positions, triangles)
    }

    #[test]
    fn tree_query_finds_exactly_what_a_linear_scan_finds() {
        let mut s = 7u64;
        let (positions, triangles) = triangle_soup(&mut s, 300);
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
    fn nearest_point_matches_a_linear_scan_and_respects_the_bound() {
        let mut s = 11u64;
        let (positions, triangles) = triangle_soup(&mut s, 200);
        let bvh = TriangleBvh::new(&positions, &triangles);
        for _ in 0..200 {
            let p = DVec3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)) * 12.0 - DVec3::ONE;
            let want = (0..triangles.len())
                .map(|t| {
                    let c = triangles[t].map(|v| positions[v as usize]);
                    (closest_point_on_triangle(&c, p) - p).length_squared()
                })
                .fold(f64::INFINITY, f64::min);
            let got = bvh.nearest(p, f64::INFINITY).unwrap();
            assert_eq!(got.distance_squared, want);
            assert!(bvh.nearest(p, want.sqrt() * 0.999).is_none());
        }
    }

    #[test]
    fn closest_point_lands_in_each_voronoi_region_of_the_triangle() {
        // The unit right triangle in z = 0: above the face, beyond an edge, beyond a corner.
        let near = |p: DVec3| closest_point_on_triangle(&TRI, p);
        assert_eq!(
            near(DVec3::new(0.25, 0.25, 3.0)),
            DVec3::new(0.25, 0.25, 0.0)
        );
        assert_eq!(near(DVec3::new(0.5, -2.0, 1.0)), DVec3::new(0.5, 0.0, 0.0));
        assert_eq!(near(DVec3::new(-1.0, -1.0, 0.0)), DVec3::ZERO);
        assert_eq!(near(DVec3::new(2.0, 2.0, 0.0)), DVec3::new(0.5, 0.5, 0.0));
        assert_eq!(near(DVec3::new(3.0, -0.5, 0.0)), DVec3::X);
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
