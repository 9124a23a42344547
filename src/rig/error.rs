//! Errors of the rig layer. Every message names what was expected and what was found; the
//! mapping errors end with a hint to pass `--joint-map`.

use std::path::PathBuf;

/// The hint appended to every mapping error that `--joint-map` can resolve.
pub const JOINT_MAP_HINT: &str = "pass --joint-map FILE (the joint_names.txt format: `joint bone_name bone_id parent_joint`) to give the mapping explicitly";

#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// The ASF's hierarchy is not a tree rooted at `root` (a parent index out of range or a cycle).
    #[error("{path}: bone `{bone}` has an invalid parent: {detail}")]
    InvalidHierarchy {
        path: PathBuf,
        bone: String,
        detail: String,
    },

    /// `--frames` could not be parsed.
    #[error(
        "invalid frame range `{text}`: expected A..B (AMC frame numbers, half-open), A.. or ..B"
    )]
    FrameRangeSyntax { text: String },

    /// `--frames` selects nothing of the clip.
    #[error("{path}: frame range {range} selects no frame (the clip has frames {first}..={last})")]
    EmptyFrameRange {
        path: PathBuf,
        range: String,
        first: u64,
        last: u64,
    },

    /// The AMC holds no frame at all.
    #[error("{path}: the motion has no frames")]
    NoFrames { path: PathBuf },

    /// A frame rate that is not a positive finite number.
    #[error(
        "invalid frame rate {value:?} for {what}: expected a positive number of at most {max} frames per second, and --fps at most {up} times --source-fps",
        max = crate::rig::motion::MAX_FPS,
        up = crate::rig::motion::MAX_UPSAMPLING
    )]
    InvalidFrameRate { what: &'static str, value: f64 },

    /// The fitted skeleton is not a tree whose parents come before their children.
    #[error("{path}: fitted joint {joint}: {detail}")]
    FittedStructure {
        path: PathBuf,
        joint: usize,
        detail: String,
    },

    /// The joint map names a bone the ASF does not have, or disagrees with the fitted skeleton.
    #[error(
        "{}: joint map entry for joint {joint}: {detail}\n  hint: the joint map must name, for every joint of skeleton.out in order, the ASF bone that ends there (`joint bone_name bone_id parent_joint`); `marionette export-pinocchio` writes one that matches its skeleton_in.txt",
        location(.path, *.line)
    )]
    JointMap {
        path: PathBuf,
        /// The line of the joint's entry, when known.
        line: Option<usize>,
        joint: usize,
        detail: String,
    },

    /// A mapped bone whose parent bone is not mapped: only whole subtrees can be dropped.
    #[error(
        "bone `{bone}` ends at fitted joint {joint} but its parent bone `{parent}` has no fitted joint: \
         only whole subtrees may be dropped, not a bone in the middle of a chain\n  hint: {JOINT_MAP_HINT}"
    )]
    DroppedMidChain {
        bone: String,
        parent: String,
        joint: usize,
    },

    /// No assignment of the fitted joints to ASF bones fits the hierarchy and the 90° check.
    #[error(
        "cannot infer which ASF bone ends at each joint of {path}: {detail}\n  hint: {JOINT_MAP_HINT}"
    )]
    MappingImpossible { path: PathBuf, detail: String },

    /// Two assignments fit about equally well.
    #[error(
        "the mapping of {path} to ASF bones is ambiguous: fitted joint {joint} could be the end of `{first}` or of `{second}` \
         (their summed direction errors differ by {margin_degrees:.2}°)\n  hint: {JOINT_MAP_HINT}"
    )]
    MappingAmbiguous {
        path: PathBuf,
        joint: usize,
        first: String,
        second: String,
        margin_degrees: f64,
    },

    /// Nothing to compute the scale factor from.
    #[error(
        "{path}: no mapped bone has a non-zero length in both the ASF and the fitted skeleton, so the scale is undefined"
    )]
    NoScale { path: PathBuf },

    /// A fitted joint position that is not finite.
    #[error("{path}: fitted joint {joint} has a non-finite position")]
    NonFinite { path: PathBuf, joint: usize },

    /// A `--joint-map` line of a cross-skeleton correspondence that cannot be used.
    #[error("{}: {detail}", location(.path, Some(*.line)))]
    CorrespondenceMap {
        path: PathBuf,
        line: usize,
        detail: String,
    },

    /// A target skeleton the clip cannot drive: no legs to walk on, no height.
    #[error("{path}: {detail}")]
    TargetShape { path: PathBuf, detail: String },

    /// A target BVH joint whose channels cannot carry the rotations a retarget writes.
    #[error("{}: {detail}", location(.path, Some(*.line)))]
    TargetChannels {
        path: PathBuf,
        line: usize,
        detail: String,
    },

    /// `--drop` names a bone the ASF does not have, or the root.
    #[error("{path}: cannot drop `{name}`: {detail}")]
    Drop {
        path: PathBuf,
        name: String,
        detail: String,
    },
}

/// `path:line`, or `path` when the line is not known.
fn location(path: &std::path::Path, line: Option<usize>) -> String {
    match line {
        Some(line) => format!("{}:{line}", path.display()),
        None => path.display().to_string(),
    }
}
