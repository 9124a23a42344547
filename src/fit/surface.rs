//! The exact signed distance to the mesh: the nearest point on its triangles through the BVH,
//! the sign from the winding number (docs/rigging.md, "Distance field").

use glam::DVec3;

use super::field::SignedDistance;
use super::mesh::FitMesh;
use crate::mesh::bvh::TriangleBvh;
use crate::mesh::winding::WindingNumber;

/// A point whose signed distance is already known. The distance is 1-Lipschitz, so it bounds
/// the search for a point near it, and when the point lies inside the known point's empty ball
/// it has the same sign (no surface can come between them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Known {
    pub point: DVec3,
    pub value: f64,
    /// The triangle nearest to `point`.
    pub triangle: u32,
}

/// Relative slack on bounds derived from a [`Known`] point, far above rounding.
const BOUND_SLACK: f64 = 1e-9;

/// One evaluation and what it cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    pub value: f64,
    /// The triangle holding the nearest point (`u32::MAX` for an empty mesh).
    pub triangle: u32,
    /// The sign needed a winding number (no known neighbour decided it).
    pub winding: bool,
}

/// The mesh's triangles, a BVH over them and the winding number's moments.
#[derive(Clone, Debug)]
pub struct SurfaceDistance {
    bvh: TriangleBvh,
    winding: WindingNumber,
}

impl SurfaceDistance {
    pub fn new(mesh: &FitMesh) -> SurfaceDistance {
        SurfaceDistance::from_triangles(&mesh.positions, &mesh.surface_triangles)
    }

    /// Any triangles, unchecked (counter-clockwise seen from outside; indices in range): for
    /// surfaces a [`FitMesh`] refuses, such as nested shells in tests.
    pub fn from_triangles(positions: &[DVec3], triangles: &[[u32; 3]]) -> SurfaceDistance {
        let bvh = TriangleBvh::new(positions, triangles);
        let winding = WindingNumber::new(&bvh);
        SurfaceDistance { bvh, winding }
    }

    /// Distance to the nearest point of the surface (unsigned).
    pub fn unsigned_distance(&self, p: DVec3) -> f64 {
        self.bvh
            .nearest(p, f64::INFINITY)
            .map_or(f64::INFINITY, |n| n.distance_squared.sqrt())
    }

    /// Whether `p` is inside (winding number above 1/2).
    pub fn is_inside(&self, p: DVec3) -> bool {
        self.winding.at(&self.bvh, p) > 0.5
    }

    /// The signed distance at `p`, using `known` (nearby points already evaluated) to bound
    /// the nearest-point search and, when one of them can, to settle the sign. The nearest
    /// triangle of the known point closest to `p` is tried first: it is usually `p`'s own.
    pub fn evaluate(&self, p: DVec3, known: &[Known]) -> Evaluation {
        let mut bound = f64::INFINITY;
        let mut sign = None;
        let mut hint = None;
        let mut closest_gap = f64::INFINITY;
        for k in known {
            let gap = (p - k.point).length();
            bound = bound.min(k.value.abs() + gap);
            if sign.is_none() && gap < k.value.abs() * (1.0 - BOUND_SLACK) {
                sign = Some(k.value.signum());
            }
            if gap < closest_gap {
                closest_gap = gap;
                hint = Some(k.triangle);
            }
        }
        let bound = bound * (1.0 + BOUND_SLACK) + f64::MIN_POSITIVE;
        let nearest = self
            .bvh
            .nearest_from(p, hint, bound)
            .or_else(|| self.bvh.nearest(p, f64::INFINITY));
        let (distance, triangle) = nearest.map_or((f64::INFINITY, u32::MAX), |n| {
            (n.distance_squared.sqrt(), n.triangle)
        });
        let (value, winding) = match sign {
            Some(s) => (s * distance, false),
            None if self.is_inside(p) => (-distance, true),
            None => (distance, true),
        };
        Evaluation {
            value,
            triangle,
            winding,
        }
    }

    pub fn bvh(&self) -> &TriangleBvh {
        &self.bvh
    }
}

impl SignedDistance for SurfaceDistance {
    fn signed_distance(&self, p: DVec3) -> f64 {
        self.evaluate(p, &[]).value
    }
}
