//! Pinocchio's files: the input skeleton it is given (`name x y z parentName`), the fitted
//! skeleton it writes (`skeleton.out`), the bone weights it writes (`attachment.out`), and our
//! joint map (`joint_names.txt`: which ASF bone ends at each Pinocchio joint).
//! See `docs/formats.md`. One file per format: [`fitted`], [`input`], [`attachment`],
//! [`joint_map`]; this file holds the line helpers they share.

mod attachment;
mod fitted;
mod input;
mod joint_map;

pub use attachment::{Attachment, NEGATIVE_WEIGHT_TOLERANCE, ROW_SUM_TOLERANCE, write_attachment};
pub use fitted::{FittedJoint, FittedSkeleton, write_fitted_skeleton};
pub use input::{InputJoint, parse_input_skeleton, write_input_skeleton};
pub use joint_map::{JointMap, JointMapEntry};

use std::path::Path;

use glam::DVec3;

use super::error::FormatError;
use super::text::{
    last_line, numbered_lines, parse_integer, parse_magnitude, quote, strip_comment,
};

/// Lines of a Pinocchio-style text file that hold something: `#` comments and blank lines
/// are skipped.
fn content_lines(text: &str) -> impl Iterator<Item = (usize, Vec<&str>)> {
    numbered_lines(text).filter_map(|(line, raw)| {
        let tokens: Vec<&str> = strip_comment(raw).split_ascii_whitespace().collect();
        (!tokens.is_empty()).then_some((line, tokens))
    })
}

/// The content lines of a file of one record per line laid out as `layout` (e.g. `index x y
/// z parent`): each must hold as many values as `layout` names.
fn records<'t>(
    text: &'t str,
    path: &'t Path,
    layout: &'t str,
) -> impl Iterator<Item = Result<(usize, Vec<&'t str>), FormatError>> + 't {
    let width = layout.split_ascii_whitespace().count();
    content_lines(text).map(move |(line, tokens)| {
        if tokens.len() == width {
            Ok((line, tokens))
        } else {
            Err(FormatError::at(
                path,
                line,
                format!("expected {width} values `{layout}`, found {}", tokens.len()),
            ))
        }
    })
}

/// The error of a file that holds no records, at its last line: "expected `what`, found none".
fn no_records(text: &str, path: &Path, what: &str) -> FormatError {
    FormatError::at(
        path,
        last_line(text),
        format!("expected {what}, found none"),
    )
}

/// A parent index: `-1` (none) or an earlier joint.
fn parent_index(
    token: &str,
    index: usize,
    path: &Path,
    line: usize,
) -> Result<Option<usize>, FormatError> {
    let parent = parse_integer(token, path, line, "a parent index")?;
    match (index, parent) {
        (0, -1) => Ok(None),
        (0, _) => Err(FormatError::at(
            path,
            line,
            format!(
                "expected parent -1 for joint 0 (the root), found {}",
                quote(token)
            ),
        )),
        (_, -1) => Err(FormatError::at(
            path,
            line,
            format!("expected one root (parent -1, joint 0), found a second root at joint {index}"),
        )),
        (_, p) if p >= 0 && (p as u64) < index as u64 => Ok(Some(p as usize)),
        _ => Err(FormatError::at(
            path,
            line,
            format!(
                "expected a parent from 0 to {} (an earlier joint), found {}",
                index - 1,
                quote(token)
            ),
        )),
    }
}

fn index_in_order(
    token: &str,
    expected: usize,
    path: &Path,
    line: usize,
) -> Result<(), FormatError> {
    let index = parse_integer(token, path, line, "a joint index")?;
    if index >= 0 && index as u64 == expected as u64 {
        Ok(())
    } else {
        Err(FormatError::at(
            path,
            line,
            format!(
                "expected joint index {expected} (joints are numbered 0, 1, 2, ... in order), found {}",
                quote(token)
            ),
        ))
    }
}

fn position(tokens: &[&str], path: &Path, line: usize) -> Result<DVec3, FormatError> {
    let mut v = [0.0; 3];
    for (slot, (token, axis)) in v.iter_mut().zip(tokens.iter().zip(["x", "y", "z"])) {
        *slot = parse_magnitude(token, path, line, &format!("the {axis} coordinate"))?;
    }
    Ok(DVec3::from_array(v))
}
