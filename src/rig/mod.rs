//! The rig: skeleton, motion, forward kinematics and the adaptation to a fitted skeleton.
//! Pure CPU, no Vulkan; f64 throughout. `docs/math.md` derives every formula used here.
//!
//! The data flow, per clip and then per frame:
//!
//! ```text
//! Asf ──Skeleton::from_asf──▶ Skeleton ──Rig::unadapted / Rig::adapt(fitted, mapping, method)──▶ Rig
//! Amc ──Motion::from_amc(skeleton, amc, frames)──▶ Motion          RootPlacement::new(rig, motion, mode)
//! per frame:  motion.sample(i, timing, &mut LocalPose) ─▶ rig.pose(&local, &root, &mut GlobalPose)
//!             ─▶ rig.skinning_matrices(&pose, &mut [DMat4]) or rig.attachment_palette(&pose, &mut [Mat4])
//! ```
//!
//! Bone 0 of a [`Skeleton`] is always the ASF root (length 0); bone `k > 0` is an ASF bone,
//! parents before children. So "joint k" (the end point of bone k) numbers the joints the same
//! way Pinocchio's input skeleton does when nothing is dropped, and a CMU skeleton has 31 bones.

pub mod adapt;
pub mod bvh;
pub mod contact;
pub mod correspondence;
pub mod cross;
pub mod error;
pub mod export;
pub mod fk;
pub mod foot_ik;
pub mod gltf_target;
pub mod ik;
pub mod mapping;
pub mod motion;
pub mod names;
pub mod onto_bvh;
pub mod plant;
pub mod retarget;
pub mod skeleton;

pub use error::RigError;
pub use fk::{Bounds, GlobalPose, Rig};
pub use mapping::JointMapping;
pub use motion::{FrameRange, LocalPose, Motion, Timing};
pub use retarget::{AUTO_SEED_MAX_DEGREES, Retarget, RootMotion, RootPlacement};
pub use skeleton::{Bone, Skeleton};

#[cfg(test)]
pub(crate) mod testing;
