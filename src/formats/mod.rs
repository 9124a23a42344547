//! File formats: ASF, AMC, BVH, Pinocchio files, OBJ and glTF 2.0 (read in, `formats::gltf`). Pure CPU, no Vulkan.
//!
//! Every reader returns a [`FormatError`] that prints as `path:line: expected ..., found ...`
//! (plus a hint where one helps) and collects [`Warning`]s for what it accepted but changed.
//! `docs/formats.md` describes each format as read here.

/// The two entry points of a text format read in one go: `load` (read the file, then parse)
/// and `parse` (the format's reader `$read`, its error given a hint when the text looks like
/// another kind of file). The doc comment before the type says what `parse` accepts; `path`
/// only names the source in messages unless it says otherwise.
macro_rules! text_format {
    ($(#[doc = $parse_doc:literal])* $type:ident, $kind:expr, $read:expr) => {
        impl $type {
            /// Reads `path` as UTF-8 text and parses it.
            pub fn load(path: &std::path::Path) -> Result<$type, $crate::formats::FormatError> {
                let text = $crate::formats::text::read_text(path)?;
                $type::parse(&text, path)
            }

            $(#[doc = $parse_doc])*
            pub fn parse(
                text: &str,
                path: &std::path::Path,
            ) -> Result<$type, $crate::formats::FormatError> {
                $read(text, path)
                    .map_err(|error| $crate::formats::text::hint_wrong_kind(error, text, $kind))
            }
        }
    };
}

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
