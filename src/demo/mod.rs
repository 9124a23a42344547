//! The built-in demo character, all project-authored: a CMU-style skeleton, a walk cycle, a mesh
//! around the rest skeleton and its skinning weights. `docs/demo.md` describes the character.

pub mod body_plan;
pub mod body_shape;
pub mod mesh;
pub mod surface_nets;
