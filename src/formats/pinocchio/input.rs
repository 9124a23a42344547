//! The input skeleton Pinocchio is given (`-skel FILE`: `name x y z parentName`).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use crate::formats::error::FormatError;
use crate::formats::text::{FileKind, hint_wrong_kind, number, quote};

use super::{no_records, position, records};

#[derive(Debug, Clone, PartialEq)]
pub struct InputJoint {
    pub name: String,
    pub position: DVec3,
    pub parent: Option<usize>,
}

/// `name x y z parentName` lines, root first with parent `-1`, parents before children.
/// Names are single tokens (whitespace in a name is written as `_`).
pub fn write_input_skeleton(joints: &[InputJoint]) -> String {
    let clean = |name: &str| -> String {
        name.chars()
            .map(|c| if c.is_whitespace() { '_' } else { c })
            .collect()
    };
    let mut out = String::new();
    for joint in joints {
        let p = joint.position;
        let parent = joint
            .parent
            .and_then(|p| joints.get(p))
            .map_or_else(|| "-1".to_string(), |parent| clean(&parent.name));
        let _ = writeln!(
            out,
            "{} {} {} {} {parent}",
            clean(&joint.name),
            number(p.x),
            number(p.y),
            number(p.z)
        );
    }
    out
}

/// Reads an input skeleton. Pinocchio silently attaches a joint with an unknown parent to
/// joint 0; this reader rejects it instead.
pub fn parse_input_skeleton(text: &str, path: &Path) -> Result<Vec<InputJoint>, FormatError> {
    parse_input(text, path).map_err(|e| hint_wrong_kind(e, text, FileKind::InputSkeleton))
}

fn parse_input(text: &str, path: &Path) -> Result<Vec<InputJoint>, FormatError> {
    let mut joints: Vec<InputJoint> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    for record in records(text, path, "name x y z parentName") {
        let (line, tokens) = record?;
        let name = tokens[0];
        let position = position(&tokens[1..4], path, line)?;
        let parent_name = tokens[4];
        let parent = if parent_name == "-1" {
            if !joints.is_empty() {
                return Err(FormatError::at(
                    path,
                    line,
                    format!(
                        "expected one root (parent -1, the first joint), found a second root {}",
                        quote(name)
                    ),
                ));
            }
            None
        } else {
            if joints.is_empty() {
                return Err(FormatError::at(
                    path,
                    line,
                    format!(
                        "expected the root first (parent -1), found parent {}",
                        quote(parent_name)
                    ),
                ));
            }
            match index.get(parent_name) {
                Some(&p) => Some(p),
                None => {
                    return Err(FormatError::at(
                        path,
                        line,
                        format!(
                            "expected the parent to be an earlier joint, found the unknown parent {}",
                            quote(parent_name)
                        ),
                    ));
                }
            }
        };
        if index.insert(name.to_string(), joints.len()).is_some() {
            return Err(FormatError::at(
                path,
                line,
                format!("expected a new joint name, found {} again", quote(name)),
            ));
        }
        joints.push(InputJoint {
            name: name.to_string(),
            position,
            parent,
        });
    }
    if joints.is_empty() {
        return Err(no_records(
            text,
            path,
            "joints (`name x y z parentName` lines)",
        ));
    }
    Ok(joints)
}
