//! Skinning weights and the CPU reference skinning. Pure CPU, no Vulkan.

pub mod batch;
pub mod dqs;
pub mod heat;
pub mod influences;
pub mod lbs;

pub use influences::Influences;

/// How vertices follow their bones.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Skinning {
    /// Linear blend skinning (docs/math.md §8).
    #[default]
    Lbs,
    /// Dual quaternion skinning (docs/math.md §9).
    Dqs,
}
