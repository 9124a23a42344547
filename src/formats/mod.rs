//! File formats: ASF, AMC, BVH, Pinocchio files, OBJ and glTF 2.0 (read in, `formats::gltf`). Pure CPU, no Vulkan.
//!
//! Every reader returns a [`FormatError`] that prints as `path:line: expected ..., found ...`
//! (plus a hint where one helps) and collects [`Warning`]s for what it accepted but changed.
//! `docs/formats.md` describes each format as read here.

pub mod amc;
pub mod asf;
pub mod bvh;
pub mod error;
pub mod gltf;
pub mod obj;
pub mod pinocchio;
pub mod text;

pub use amc::{Amc, AmcFrame, write_amc};
pub use asf::{AngleUnit, Asf, AsfBone, AsfRoot, Axis, Dof, Units, write_asf};
pub use bvh::{Bvh, BvhJoint, Channel, write_bvh};
pub use error::{FormatError, Warning};
pub use obj::{ObjMesh, ObjVertex, write_obj};
pub use pinocchio::{
    Attachment, FittedJoint, FittedSkeleton, InputJoint, JointMap, JointMapEntry,
    parse_input_skeleton, write_attachment, write_fitted_skeleton, write_input_skeleton,
};
