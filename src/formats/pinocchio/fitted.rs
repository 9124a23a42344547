//! `skeleton.out`: the fitted skeleton Pinocchio writes (`index x y z parent`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::formats::error::FormatError;
use crate::formats::text::{FileKind, number};

use super::{index_in_order, no_records, parent_index, position, records};

#[derive(Debug, Clone, PartialEq)]
pub struct FittedJoint {
    pub position: DVec3,
    pub parent: Option<usize>,
}

/// Pinocchio's fitted skeleton: joint positions in the mesh's coordinates. Joint 0 is the root.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedSkeleton {
    pub path: PathBuf,
    pub joints: Vec<FittedJoint>,
}

text_format! {
    /// `index x y z parent` per line; indices 0..n-1 in order, joint 0 the only root (-1), every
    /// parent earlier than its child, finite coordinates.
    FittedSkeleton, FileKind::FittedSkeleton, parse_fitted
}

impl FittedSkeleton {}

fn parse_fitted(text: &str, path: &Path) -> Result<FittedSkeleton, FormatError> {
    let mut joints = Vec::new();
    for record in records(text, path, "index x y z parent") {
        let (line, tokens) = record?;
        index_in_order(tokens[0], joints.len(), path, line)?;
        let position = position(&tokens[1..4], path, line)?;
        let parent = parent_index(tokens[4], joints.len(), path, line)?;
        joints.push(FittedJoint { position, parent });
    }
    if joints.is_empty() {
        return Err(no_records(
            text,
            path,
            "joints (`index x y z parent` lines)",
        ));
    }
    Ok(FittedSkeleton {
        path: path.to_path_buf(),
        joints,
    })
}

/// `index x y z parent` lines, root parent `-1`, as Pinocchio writes `skeleton.out`.
pub fn write_fitted_skeleton(joints: &[FittedJoint]) -> String {
    let mut out = String::new();
    for (i, joint) in joints.iter().enumerate() {
        let p = joint.position;
        let parent = joint.parent.map_or(-1, |p| p as i64);
        let _ = writeln!(
            out,
            "{i} {} {} {} {parent}",
            number(p.x),
            number(p.y),
            number(p.z)
        );
    }
    out
}
