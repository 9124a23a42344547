//! Skinning weights and the CPU reference skinning. Pure CPU, no Vulkan.

pub mod heat;
