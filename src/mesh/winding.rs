//! The generalised winding number of a closed triangle mesh (Jacobson et al. 2013): the signed
//! solid angle of the surface seen from a point, over 4π. It is 1 inside and 0 outside a closed,
//! outward-oriented surface, and it degrades gracefully where the surface is imperfect, which
//! ray parity does not. Summed over the triangle BVH, a node far from the point counts as one
//! dipole: its area-weighted normal at its area-weighted centroid (Barill et al. 2018, first
//! order), so a query costs about the logarithm of the triangle count
//! (docs/rigging.md, "Distance field").

use std::f64::consts::PI;

use glam::DVec3;

use super::bvh::{NodeView, TriangleBvh};

/// A node is summed as a dipole when the point is farther from its centroid than this many
/// times the node's radius. Barill et al. use 2; the sign only needs the value on the right side
/// of 1/2.
const FAR_FIELD_RATIO: f64 = 2.0;

/// Per BVH node: the dipole standing in for its triangles.
#[derive(Clone, Copy, Debug)]
struct Dipole {
    /// Area-weighted centroid of the node's triangles.
    centre: DVec3,
    /// Sum of the triangles' vector areas (half the cross product of two edges).
    area: DVec3,
    /// Largest distance from `centre` to a corner of the node's box.
    radius: f64,
}

/// The far-field moments of every node of a [`TriangleBvh`].
#[derive(Clone, Debug)]
pub struct WindingNumber {
    dipoles: Vec<Dipole>,
}

impl WindingNumber {
    pub fn new(bvh: &TriangleBvh) -> WindingNumber {
        let n = bvh.node_count();
        let mut sums = vec![(DVec3::ZERO, DVec3::ZERO, 0.0); n];
        // Children come after their parents, so a reverse sweep sees them first.
        for i in (0..n).rev() {
            sums[i] = match bvh.node(i) {
                NodeView::Leaf { triangles } => {
                    let mut s = (DVec3::ZERO, DVec3::ZERO, 0.0);
                    for &t in triangles {
                        let c = bvh.corners(t);
                        let vector_area = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]);
                        let a = vector_area.length();
                        s.0 += a * (c[0] + c[1] + c[2]) / 3.0;
                        s.1 += vector_area;
                        s.2 += a;
                    }
                    s
                }
                NodeView::Inner { left, right } => (
                    sums[left].0 + sums[right].0,
                    sums[left].1 + sums[right].1,
                    sums[left].2 + sums[right].2,
                ),
            };
        }
        let dipoles = (0..n)
            .map(|i| {
                let (weighted, area, total) = sums[i];
                let (lo, hi) = bvh.node_bounds(i);
                let centre = if total > 0.0 {
                    weighted / total
                } else {
                    (lo + hi) * 0.5
                };
                let radius = (centre - lo).abs().max((hi - centre).abs()).length();
                Dipole {
                    centre,
                    area,
                    radius,
                }
            })
            .collect();
        WindingNumber { dipoles }
    }

    /// The winding number of the surface at `p` (about 1 inside, 0 outside).
    pub fn at(&self, bvh: &TriangleBvh, p: DVec3) -> f64 {
        if self.dipoles.is_empty() {
            return 0.0;
        }
        let mut solid_angle = 0.0;
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let d = &self.dipoles[i];
            let r = d.centre - p;
            let distance = r.length();
            if distance > FAR_FIELD_RATIO * d.radius {
                solid_angle += r.dot(d.area) / (distance * distance * distance);
                continue;
            }
            match bvh.node(i) {
                NodeView::Inner { left, right } => {
                    stack.push(right);
                    stack.push(left);
                }
                NodeView::Leaf { triangles } => {
                    for &t in triangles {
                        solid_angle += triangle_solid_angle(bvh.corners(t), p);
                    }
                }
            }
        }
        solid_angle / (4.0 * PI)
    }
}

/// Signed solid angle of triangle `c` seen from `p` (Van Oosterom and Strackee 1983): positive
/// when `p` is behind the counter-clockwise face.
pub fn triangle_solid_angle(c: &[DVec3; 3], p: DVec3) -> f64 {
    let a = c[0] - p;
    let b = c[1] - p;
    let d = c[2] - p;
    let (la, lb, ld) = (a.length(), b.length(), d.length());
    let numerator = a.dot(b.cross(d));
    let denominator = la * lb * ld + a.dot(b) * ld + b.dot(d) * la + d.dot(a) * lb;
    2.0 * numerator.atan2(denominator)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octant_triangle_subtends_an_eighth_of_the_sphere() {
        // The triangle (X, Y, Z) cuts the first octant: from the origin it covers 4 pi / 8,
        // and its counter-clockwise normal points away from the origin.
        let c = [DVec3::X, DVec3::Y, DVec3::Z];
        assert!((triangle_solid_angle(&c, DVec3::ZERO) - PI / 2.0).abs() < 1e-12);
        assert!((triangle_solid_angle(&[c[0], c[2], c[1]], DVec3::ZERO) + PI / 2.0).abs() < 1e-12);
    }

    /// A closed surface of many small triangles: the faces of the unit cube, each split into
    /// an n x n grid of quads, outward.
    fn tessellated_cube(n: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for axis in 0..3 {
            for side in [0.0, 1.0] {
                let first = positions.len() as u32;
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                for j in 0..=n {
                    for i in 0..=n {
                        let mut p = DVec3::ZERO;
                        p[axis] = side;
                        p[u] = i as f64 / n as f64;
                        p[v] = j as f64 / n as f64;
                        positions.push(p);
                    }
                }
                let at = |i: usize, j: usize| first + (i + (n + 1) * j) as u32;
                for j in 0..n {
                    for i in 0..n {
                        // (u, v, axis) is right-handed, so u then v winds about +axis.
                        let mut quad = [
                            [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                            [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
                        ];
                        if side == 0.0 {
                            for t in &mut quad {
                                t.swap(1, 2);
                            }
                        }
                        triangles.extend(quad);
                    }
                }
            }
        }
        (positions, triangles)
    }

    /// Exactly 1 and 0 when every triangle is summed; the dipoles of far nodes cost a few
    /// hundredths, while the sign only needs the right side of 1/2.
    #[test]
    fn winding_number_is_one_inside_a_closed_surface_and_zero_outside() {
        let (positions, triangles) = tessellated_cube(12);
        let bvh = TriangleBvh::new(&positions, &triangles);
        let w = WindingNumber::new(&bvh);
        for p in [
            DVec3::splat(0.5),
            DVec3::new(0.01, 0.5, 0.99),
            DVec3::new(0.3, 0.999, 0.2),
        ] {
            assert!((w.at(&bvh, p) - 1.0).abs() < 0.05, "{p}: {}", w.at(&bvh, p));
        }
        for p in [
            DVec3::splat(1.5),
            DVec3::new(-0.001, 0.5, 0.5),
            DVec3::new(20.0, -3.0, 0.5),
        ] {
            assert!(w.at(&bvh, p).abs() < 0.05, "{p}: {}", w.at(&bvh, p));
        }
    }
}
