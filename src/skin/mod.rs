//! Skinning weights and the CPU reference skinning. Pure CPU, no Vulkan.

pub mod batch;
pub mod dqs;
pub mod heat;
pub mod influences;
pub mod lbs;

pub use influences::Influences;
