//! Where the rig and the skin meet the GPU: scenes, cameras, passes and output.

pub mod animation;
pub mod camera;
pub mod colors;
pub mod error;
pub mod first_scene;
pub mod framing;
pub mod gltf_animation;
pub mod gltf_character;
pub mod gltf_driven;
pub mod hud;
pub mod layout;
pub mod light;
pub mod output;
pub mod overlay;
pub mod scene;
pub mod silhouette;
pub mod sink;
pub mod skinned;
pub mod upload;
pub mod views;

pub use error::{RenderError, RenderResult};
