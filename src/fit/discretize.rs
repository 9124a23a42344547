//! The geometric half of the fit in one call: the exact distance, the octree field, the medial
//! spheres and their graph, with the figures and timings of each stage (docs/rigging.md,
//! "Distance field" and "Medial spheres and graph").

use std::time::{Duration, Instant};

use super::error::FitError;
use super::field::MedialSpheres;
use super::medial::{MedialFigures, MedialOptions, connect_spheres, medial_samples, pack_spheres};
use super::mesh::{FitMesh, Normalisation};
use super::octree::{OctreeField, OctreeFigures, OctreeOptions};
use super::surface::SurfaceDistance;

/// τ, the field's tolerance in the unit frame (Baran and Popović 2007, §3.1).
pub const TOLERANCE: f64 = 0.003;

/// The parameters of every geometric stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscretizeOptions {
    pub octree: OctreeOptions,
    pub medial: MedialOptions,
}

impl Default for DiscretizeOptions {
    fn default() -> Self {
        DiscretizeOptions::with_threads(default_threads())
    }
}

impl DiscretizeOptions {
    /// The defaults on `threads` threads. The result does not depend on the number.
    pub fn with_threads(threads: usize) -> DiscretizeOptions {
        DiscretizeOptions {
            octree: OctreeOptions {
                tolerance: TOLERANCE,
                threads,
                ..OctreeOptions::default()
            },
            medial: MedialOptions {
                min_depth: 2.0 * TOLERANCE,
                threads,
                ..MedialOptions::default()
            },
        }
    }
}

/// As many threads as the machine offers, at most 8.
fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(8))
}

/// Wall-clock time of each stage.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscretizeTimings {
    /// BVH and winding-number moments.
    pub surface: Duration,
    /// The octree field, exact distances included.
    pub field: Duration,
    /// Finding the medial samples.
    pub samples: Duration,
    /// Packing the spheres.
    pub spheres: Duration,
    /// Connecting them.
    pub edges: Duration,
}

impl DiscretizeTimings {
    pub fn total(&self) -> Duration {
        self.surface + self.field + self.samples + self.spheres + self.edges
    }
}

/// Everything the search needs from the geometry, in the unit frame.
#[derive(Clone, Debug)]
pub struct Discretization {
    /// Exact distances, for whoever needs them beyond the field (a handful of queries).
    pub surface: SurfaceDistance,
    /// The adaptive field: cheap queries, accurate to τ.
    pub field: OctreeField,
    pub medial: MedialSpheres,
    pub normalisation: Normalisation,
    pub octree_figures: OctreeFigures,
    pub medial_figures: MedialFigures,
    pub timings: DiscretizeTimings,
}

/// Builds the field and the medial graph of `mesh`.
pub fn discretize(mesh: &FitMesh, options: &DiscretizeOptions) -> Result<Discretization, FitError> {
    let mut timings = DiscretizeTimings::default();
    let clock = Instant::now();
    let surface = SurfaceDistance::new(mesh);
    timings.surface = clock.elapsed();

    let clock = Instant::now();
    let field = OctreeField::build(&surface, &options.octree);
    timings.field = clock.elapsed();

    let clock = Instant::now();
    let (samples, candidates) = medial_samples(&field, &options.medial);
    timings.samples = clock.elapsed();
    if samples.is_empty() {
        return Err(FitError::NoMedialSamples {
            depth: options.medial.min_depth,
        });
    }

    let clock = Instant::now();
    let spheres = pack_spheres(&samples, options.medial.max_spheres);
    timings.spheres = clock.elapsed();

    let clock = Instant::now();
    let (edges, intersecting_edges, segment_edges) =
        connect_spheres(&spheres, &field, &options.medial);
    timings.edges = clock.elapsed();

    let medial_figures = MedialFigures {
        candidates,
        samples: samples.len(),
        spheres: spheres.len(),
        intersecting_edges,
        segment_edges,
    };
    Ok(Discretization {
        surface,
        octree_figures: field.figures(),
        field,
        medial: MedialSpheres { spheres, edges },
        normalisation: mesh.normalisation,
        medial_figures,
        timings,
    })
}
