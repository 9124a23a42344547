//! The data the geometric stages hand to the search: a signed distance in the unit cube and the
//! medial spheres with their connections. Both sides of the fit are written against these types
//! alone, so the search can be tested on toy shapes with analytic distances.

use glam::DVec3;

/// A signed distance to the mesh surface in the normalised unit-cube frame: negative inside.
pub trait SignedDistance {
    fn signed_distance(&self, p: DVec3) -> f64;
}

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
