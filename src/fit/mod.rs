//! Skeleton fitting (`marionette rig`): embedding an ASF skeleton into a closed character mesh,
//! after Baran and Popović, "Automatic Rigging and Animation of 3D Characters" (SIGGRAPH 2007),
//! §3. Pure CPU; `docs/rigging.md` walks through the method and where it departs from the paper.
//!
//! The stages, in the order the pipeline runs them:
//! 1. the mesh is checked and normalised into the unit cube;
//! 2. a signed distance field is built over the cube (an adaptive octree);
//! 3. medial spheres are packed and connected into a graph;
//! 4. the reduced skeleton is embedded into that graph by a bounded best-first search;
//! 5. the embedding is refined continuously.

pub mod anatomy;
pub mod bridge;
pub mod discretize;
pub mod embed;
pub mod error;
pub mod field;
pub mod graph;
pub mod medial;
pub mod mesh;
pub mod narrowing;
pub mod neck;
pub mod octree;
pub mod orient;
pub mod penalty;
pub mod picture;
pub mod pieces;
pub mod reduce;
pub mod refine;
pub mod report;
pub mod search;
pub mod skeleton;
pub mod split;
pub mod surface;
pub mod symmetry;

pub use discretize::{Discretization, DiscretizeOptions, discretize};
pub use error::FitError;
pub use mesh::{FitMesh, Normalisation};

#[cfg(test)]
pub(crate) mod testing;
