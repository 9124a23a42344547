//! Our joint map (`joint_names.txt`): which ASF bone ends at each Pinocchio joint.

use std::fmt::Write as _;
use std::path::Path;

use crate::formats::error::FormatError;
use crate::formats::text::{FileKind, parse_integer, quote};

use super::{index_in_order, no_records, parent_index, records};

#[derive(Debug, Clone, PartialEq)]
pub struct JointMapEntry {
    /// The Pinocchio joint index (entries are in this order, 0..n-1).
    pub joint: usize,
    /// The ASF bone that ends at this joint; `root` for joint 0.
    pub bone_name: String,
    /// The ASF bone id (`-` in the file when the ASF bone has none).
    pub bone_id: Option<i64>,
    pub parent: Option<usize>,
}

/// Which ASF bone ends at each Pinocchio joint. Entry 0 is `0 root 0 -1`; weight column i-1 of
/// `attachment.out` belongs to the bone of entry i.
#[derive(Debug, Clone)]
pub struct JointMap {
    pub entries: Vec<JointMapEntry>,
    /// The file line (1-based) each entry was read from, for error messages about what the
    /// entry says; empty for a map made in memory.
    pub lines: Vec<usize>,
}

text_format! {
    /// `joint bone_name bone_id parent` lines, `#` comments.
    JointMap, FileKind::JointMap, parse_joint_map
}

/// Two maps are equal when they map the same joints; where they were read from does not count.
impl PartialEq for JointMap {
    fn eq(&self, other: &Self) -> bool {
        self.entries == other.entries
    }
}

impl JointMap {
    /// The format of `../shared/data/.../joint_names.txt`, with its header comment.
    pub fn write(&self) -> String {
        let mut out = String::new();
        out.push_str("# pinocchio_joint_index asf_bone_name asf_bone_id parent_index\n");
        out.push_str("# joint i (i>0) sits at the END of ASF bone <name>; weight column i-1 in attachment.out = bone ending at joint i\n");
        for entry in &self.entries {
            let id = entry
                .bone_id
                .map_or_else(|| "-".to_string(), |id| id.to_string());
            let parent = entry.parent.map_or(-1, |p| p as i64);
            let _ = writeln!(out, "{} {} {id} {parent}", entry.joint, entry.bone_name);
        }
        out
    }

    /// A map made in memory (no file lines).
    pub fn new(entries: Vec<JointMapEntry>) -> Self {
        JointMap {
            entries,
            lines: Vec::new(),
        }
    }

    /// The entry whose bone is `name`.
    pub fn by_bone(&self, name: &str) -> Option<&JointMapEntry> {
        self.entries.iter().find(|entry| entry.bone_name == name)
    }

    /// The file line of the entry for `joint`, when the map was read from a file.
    pub fn line_of(&self, joint: usize) -> Option<usize> {
        let index = self.entries.iter().position(|e| e.joint == joint)?;
        self.lines.get(index).copied()
    }
}

fn parse_joint_map(text: &str, path: &Path) -> Result<JointMap, FormatError> {
    let mut entries: Vec<JointMapEntry> = Vec::new();
    let mut lines = Vec::new();
    for record in records(text, path, "joint bone_name bone_id parent") {
        let (line, tokens) = record?;
        let joint = entries.len();
        index_in_order(tokens[0], joint, path, line)?;
        let bone_name = tokens[1];
        if joint == 0 && bone_name != "root" {
            return Err(FormatError::at(
                path,
                line,
                format!("expected joint 0 to be `root`, found {}", quote(bone_name)),
            ));
        }
        if let Some(other) = entries.iter().find(|e| e.bone_name == bone_name) {
            return Err(FormatError::at(
                path,
                line,
                format!(
                    "expected each bone once, found {} again (joint {} has it)",
                    quote(bone_name),
                    other.joint
                ),
            ));
        }
        let bone_id = match tokens[2] {
            "-" => None,
            token => Some(parse_integer(token, path, line, "a bone id or `-`")?),
        };
        let parent = parent_index(tokens[3], joint, path, line)?;
        entries.push(JointMapEntry {
            joint,
            bone_name: bone_name.to_string(),
            bone_id,
            parent,
        });
        lines.push(line);
    }
    if entries.is_empty() {
        return Err(no_records(
            text,
            path,
            "joint map lines (`joint bone_name bone_id parent`)",
        ));
    }
    Ok(JointMap { entries, lines })
}
