//! The built-in demo character, all project-authored: a CMU-style skeleton, a walk cycle, a mesh
//! around the rest skeleton and its skinning weights. `docs/demo.md` describes the character.

pub mod body_plan;
pub mod body_shape;
pub mod character;
pub mod mesh;
pub mod rig;
pub mod skeleton;
pub mod surface_nets;
pub mod variant_shapes;
pub mod variants;
pub mod walk;
pub mod weights;

pub use character::DemoCharacter;
pub use variants::{Variant, variants};

use crate::formats::FormatError;
use crate::rig::RigError;

/// What can go wrong while building or exporting the demo. None of it depends on user input
/// except the export folder; the rest would be a defect in the generator, reported, not panicked.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    #[error("demo plan: {0}")]
    Plan(String),
    #[error("demo mesh: {0}")]
    Mesh(#[from] surface_nets::PolygoniseError),
    #[error("the demo's own file does not read back: {0}")]
    Format(#[from] FormatError),
    #[error("demo rig: {0}")]
    Rig(#[from] RigError),
    #[error("{path}")]
    Io {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
}
