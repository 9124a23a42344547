//! Writing a rigged, animated character for other tools (pure CPU).
//!
//! - [`joints`]: marionette's skinning matrices as a glTF joint hierarchy, inverse bind
//!   matrices and node-local animation (docs/math.md §10);
//! - [`gltf`]: the glTF 2.0 document (mesh, skin, animation) and its binary buffer, written as
//!   `.glb` or as `.gltf` with a `.bin` beside it (docs/gltf.md);
//! - [`figure`]: a glTF character read by marionette, written back through the same document
//!   builder (`export-gltf --gltf`);
//! - [`glb`]: the GLB container's chunks and their alignment;
//! - [`error`]: what can go wrong writing one.
//!
//! It reads a [`crate::character::Character`] and writes through [`crate::files`]; it never
//! touches the GPU, and takes only the clay albedo constant from `render::scene`.

pub mod error;
pub mod figure;
pub mod glb;
pub mod gltf;
pub mod joints;

pub use error::{ExportError, ExportResult};
pub use gltf::{GltfSummary, write_gltf};
