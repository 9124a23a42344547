//! Skinning weights and the CPU reference skinning. Pure CPU, no Vulkan.

pub mod batch;
pub mod influences;
pub mod lbs;

pub use influences::Influences;
