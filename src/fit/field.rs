//! The data the geometric stages hand to the search: a signed distance in the unit cube and the
//! medial spheres with their connections. Both sides of the fit are written against these types
//! alone, so the search can be tested on toy shapes with analytic distances.

use glam::DVec3;

/// A signed distance to the mesh surface in the normalised unit-cube frame: negative inside.
pub trait SignedDistance {
    fn signed_distance(&self, p: DVec3) -> f64;

    /// The gradient of the distance at `p` (unit length where the distance is smooth). The
    /// default is a central difference of step [`GRADIENT_STEP`]; fields that know their
    /// gradient (the octree's trilinear leaves) override it.
    fn gradient(&self, p: DVec3) -> DVec3 {
        let h = GRADIENT_STEP;
        let d = |e: DVec3| self.signed_distance(p + e * h) - self.signed_distance(p - e * h);
        DVec3::new(d(DVec3::X), d(DVec3::Y), d(DVec3::Z)) / (2.0 * h)
    }
}

/// Step of the default [`SignedDistance::gradient`], unit frame: well under τ = 0.003 and far
/// above rounding.
pub const GRADIENT_STEP: f64 = 1e-5;

/// A maximal ball inside the mesh, centred on the approximate medial surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub centre: DVec3,
    pub radius: f64,
}

/// The packed spheres, largest radius first, and the pairs of them the graph may connect:
/// spheres that intersect, or whose connecting segment stays well inside the mesh.
#[derive(Clone, Debug, Default)]
pub struct MedialSpheres {
    pub spheres: Vec<Sphere>,
    /// Index pairs `(a, b)` with `a < b`, each listed once.
    pub edges: Vec<(usize, usize)>,
}
