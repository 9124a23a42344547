//! marionette: a low-level Vulkan renderer for skeletal animation.
//!
//! The modules follow the data flow, and the layers do not leak into each other:
//!
//! - [`formats`]: readers and writers for ASF, AMC, Pinocchio's files and OBJ (pure CPU);
//! - [`rig`]: the skeleton, the motion, forward kinematics and the adaptation to a fitted skeleton (pure CPU);
//! - [`skin`]: skinning weights and the CPU reference skinning (pure CPU);
//! - [`mesh`]: the mesh geometry fitting, bone heat and the loaders share (pure CPU);
//! - [`character`]: the rigged, animated character every consumer loads: mesh, rig, motion,
//!   weights and the animator (pure CPU);
//! - [`fit`]: skeleton fitting, embedding an ASF skeleton into a closed mesh (pure CPU);
//! - [`gpu`]: the Vulkan layer on ash; it knows nothing of skeletons;
//! - [`render`]: the one place where rig and skin meet the GPU;
//! - [`viewer`]: `marionette view`, the character in a window through a swapchain;
//! - [`export`]: the rigged, animated character as glTF 2.0 for other tools (pure CPU);
//! - [`files`]: atomic writes and the output-folder lock, below every layer (pure std);
//! - [`progress`]: the progress bar of the long commands, on a terminal only (indicatif);
//! - [`batch`]: many render jobs from one manifest, split across tasks (pure CPU and files).
//!
//! `docs/architecture.md` walks through the layers.

// `!(value <= limit)` is how the checks here say "fails unless a number within the limit": a
// NaN fails it, where `value > limit` would let it through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod batch;
pub mod character;
pub mod demo;
pub mod export;
pub mod files;
pub mod fit;
pub mod formats;
pub mod gpu;
pub mod mesh;
pub mod profiling;
pub mod progress;
pub mod render;
pub mod rig;
pub mod skin;
pub mod viewer;
