//! Pinocchio's files: the input skeleton it is given (`name x y z parentName`), the fitted
//! skeleton it writes (`skeleton.out`), the bone weights it writes (`attachment.out`), and our
//! joint map (`joint_names.txt`: which ASF bone ends at each Pinocchio joint).
//! See `docs/formats.md`.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::error::{FormatError, Warning};
use super::obj::ObjMesh;
use super::text::{
    FileKind, hint_wrong_kind, last_line, number, numbered_lines, parse_finite, parse_integer,
    parse_magnitude, quote, read_text, strip_comment,
};

/// Negative weights down to this are rounding noise and read as 0; below it they are an error.
/// Pinocchio rounds to 4 decimals, so its own noise is under 5e-5.
pub const NEGATIVE_WEIGHT_TOLERANCE: f64 = 1e-3;

/// Lines of a Pinocchio-style text file that hold something: `#` comments and blank lines
/// are skipped.
fn content_lines(text: &str) -> impl Iterator<Item = (usize, Vec<&str>)> {
    numbered_lines(text).filter_map(|(line, raw)| {
        let tokens: Vec<&str> = strip_comment(raw).split_ascii_whitespace().collect();
        (!tokens.is_empty()).then_some((line, tokens))
    })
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

// ---------------------------------------------------------------------------------------------
// skeleton.out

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

impl FittedSkeleton {
    pub fn load(path: &Path) -> Result<Self, FormatError> {
        let text = read_text(path)?;
        Self::parse(&text, path)
    }

    /// `index x y z parent` per line; indices 0..n-1 in order, joint 0 the only root (-1),
    /// every parent earlier than its child, finite coordinates.
    pub fn parse(text: &str, path: &Path) -> Result<Self, FormatError> {
        parse_fitted(text, path).map_err(|e| hint_wrong_kind(e, text, FileKind::FittedSkeleton))
    }
}

fn parse_fitted(text: &str, path: &Path) -> Result<FittedSkeleton, FormatError> {
    let mut joints = Vec::new();
    for (line, tokens) in content_lines(text) {
        if tokens.len() != 5 {
            return Err(FormatError::at(
                path,
                line,
                format!(
                    "expected 5 values `index x y z parent`, found {}",
                    tokens.len()
                ),
            ));
        }
        index_in_order(tokens[0], joints.len(), path, line)?;
        let position = position(&tokens[1..4], path, line)?;
        let parent = parent_index(tokens[4], joints.len(), path, line)?;
        joints.push(FittedJoint { position, parent });
    }
    if joints.is_empty() {
        return Err(FormatError::at(
            path,
            last_line(text),
            "expected joints (`index x y z parent` lines), found none",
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

// ---------------------------------------------------------------------------------------------
// The input skeleton (`-skel FILE`)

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
    for (line, tokens) in content_lines(text) {
        if tokens.len() != 5 {
            return Err(FormatError::at(
                path,
                line,
                format!(
                    "expected 5 values `name x y z parentName`, found {}",
                    tokens.len()
                ),
            ));
        }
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
        return Err(FormatError::at(
            path,
            last_line(text),
            "expected joints (`name x y z parentName` lines), found none",
        ));
    }
    Ok(joints)
}

// ---------------------------------------------------------------------------------------------
// The joint map (`joint_names.txt`)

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

/// Two maps are equal when they map the same joints; where they were read from does not count.
impl PartialEq for JointMap {
    fn eq(&self, other: &Self) -> bool {
        self.entries == other.entries
    }
}

impl JointMap {
    pub fn load(path: &Path) -> Result<Self, FormatError> {
        let text = read_text(path)?;
        Self::parse(&text, path)
    }

    /// `joint bone_name bone_id parent` lines, `#` comments.
    pub fn parse(text: &str, path: &Path) -> Result<Self, FormatError> {
        parse_joint_map(text, path).map_err(|e| hint_wrong_kind(e, text, FileKind::JointMap))
    }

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
    for (line, tokens) in content_lines(text) {
        if tokens.len() != 4 {
            return Err(FormatError::at(
                path,
                line,
                format!(
                    "expected 4 values `joint bone_name bone_id parent`, found {}",
                    tokens.len()
                ),
            ));
        }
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
        return Err(FormatError::at(
            path,
            last_line(text),
            "expected joint map lines (`joint bone_name bone_id parent`), found none",
        ));
    }
    Ok(JointMap { entries, lines })
}

// ---------------------------------------------------------------------------------------------
// attachment.out

/// Pinocchio's bone weights: one row per *referenced* mesh vertex (Pinocchio drops vertices no
/// face uses and renumbers the rest), `bones` = fitted joints - 1 columns; column j belongs to
/// the bone that ends at joint j+1.
#[derive(Debug, Clone, PartialEq)]
pub struct Attachment {
    pub path: PathBuf,
    /// Columns per row.
    pub bones: usize,
    /// `rows * bones`, row-major.
    pub weights: Vec<f64>,
    /// E.g. the count of tiny negative weights read as 0.
    pub warnings: Vec<Warning>,
}

impl Attachment {
    pub fn load(path: &Path, joints: usize) -> Result<Self, FormatError> {
        let text = read_text(path)?;
        Self::parse(&text, path, joints)
    }

    /// Reads the weights for `rig`. When every row has one width that does not fit the rig,
    /// the error names `skeleton.out` with the joint count found and the count the weights
    /// expect: the skeleton is then what changed, not the weights.
    pub fn load_for(path: &Path, rig: &FittedSkeleton) -> Result<Self, FormatError> {
        let text = read_text(path)?;
        let joints = rig.joints.len();
        Self::parse(&text, path, joints).map_err(|error| match Self::uniform_row_width(&text) {
            Some(width) if width + 1 != joints => FormatError::whole_file(
                &rig.path,
                format!(
                    "expected {} joints (every row of {} has {width} weights, one per bone = joints - 1), found {joints}",
                    width + 1,
                    path.display()
                ),
            )
            .with_hint("was the skeleton refitted or edited after the weights were computed?"),
            _ => error,
        })
    }

    /// Every row has exactly `joints - 1` finite, non-negative values (negatives down to
    /// [`NEGATIVE_WEIGHT_TOLERANCE`] are rounding noise and read as 0). Blank lines are
    /// accepted only at the end of the file.
    pub fn parse(text: &str, path: &Path, joints: usize) -> Result<Self, FormatError> {
        parse_attachment(text, path, joints)
            .map_err(|e| hint_wrong_kind(e, text, FileKind::Attachment))
    }

    pub fn rows(&self) -> usize {
        self.weights.len().checked_div(self.bones).unwrap_or(0)
    }

    /// Row `r` (the r-th referenced vertex). Panics if `r >= rows()`, like slice indexing.
    pub fn row(&self, r: usize) -> &[f64] {
        &self.weights[r * self.bones..(r + 1) * self.bones]
    }

    /// The number of weights every row of `text` has, when all rows agree: a file whose rows
    /// are all one width other than `joints - 1` was written for a skeleton of another size,
    /// which makes the skeleton, not the weights, the suspect.
    pub fn uniform_row_width(text: &str) -> Option<usize> {
        let mut width = None;
        for (_, raw) in numbered_lines(text) {
            let n = raw.split_ascii_whitespace().count();
            if n == 0 {
                continue;
            }
            match width {
                None => width = Some(n),
                Some(w) if w != n => return None,
                Some(_) => {}
            }
        }
        width
    }

    /// Checks the row count against the mesh: one row per referenced vertex (docs/formats.md,
    /// "Rows follow the referenced vertices").
    pub fn check_against(&self, mesh: &ObjMesh) -> Result<(), FormatError> {
        let rows = self.rows();
        let referenced = mesh.referenced.len();
        if rows == referenced {
            return Ok(());
        }
        let vertices = mesh.positions.len();
        let mut message = format!(
            "expected {referenced} weight rows (one per vertex that a face of {} uses), found {rows}",
            mesh.path.display()
        );
        let unreferenced = vertices - referenced.min(vertices);
        if unreferenced > 0 {
            let _ = write!(
                message,
                "; the mesh has {vertices} `v` lines but faces use only {referenced}, \
                 and Pinocchio drops unused vertices and renumbers the rest"
            );
        }
        let mut error = FormatError::whole_file(&self.path, message);
        if rows == vertices && unreferenced > 0 {
            error = error.with_hint(
                "the rows match the `v` lines, not the referenced vertices: was this file written by another tool, or for a mesh without unused vertices?",
            );
        } else if rows < referenced {
            error = error.with_hint(format!(
                "the file holds {rows} rows and {referenced} were expected: it may have been cut short \
                 (its last row is row {rows}), or computed for another mesh; rerun Pinocchio on this OBJ"
            ));
        } else {
            error = error.with_hint(format!(
                "the file holds {rows} rows and {referenced} were expected: were the weights computed for another mesh? \
                 Rerun Pinocchio on this OBJ"
            ));
        }
        Err(error)
    }

    /// The weight row of an OBJ position index (`None` for a vertex no face uses, or one past
    /// the rows).
    pub fn row_for_position(&self, mesh: &ObjMesh, position_index: usize) -> Option<&[f64]> {
        let index = u32::try_from(position_index).ok()?;
        let r = mesh.referenced.binary_search(&index).ok()?;
        self.weights.get(r * self.bones..(r + 1) * self.bones)
    }
}

/// How far a row's sum may be from 1 before it is renormalised and counted in the warning.
/// Pinocchio rounds each weight to 4 decimals, so 30 bones can drift by 30 * 0.00005 = 0.0015.
pub const ROW_SUM_TOLERANCE: f64 = 0.01;

/// The rows whose sums were far from 1, for the one summary warning.
#[derive(Default)]
struct OffSums {
    rows: usize,
    first_line: usize,
    min: f64,
    max: f64,
}

impl OffSums {
    fn note(&mut self, line: usize, sum: f64) {
        if self.rows == 0 {
            self.first_line = line;
            self.min = sum;
            self.max = sum;
        }
        self.rows += 1;
        self.min = self.min.min(sum);
        self.max = self.max.max(sum);
    }
}

fn parse_attachment(text: &str, path: &Path, joints: usize) -> Result<Attachment, FormatError> {
    if joints < 2 {
        return Err(FormatError::whole_file(
            path,
            format!(
                "expected a skeleton of at least 2 joints (weights are per bone = joints - 1), was given {joints}"
            ),
        ));
    }
    let bones = joints - 1;
    // Grows with the input, never with the declared joint count.
    let mut weights = Vec::new();
    let mut clamped = 0usize;
    let mut first_clamped = 0usize;
    let mut blank_since: Option<usize> = None;
    let mut off_sums = OffSums::default();
    for (line, raw) in numbered_lines(text) {
        let mut tokens = raw.split_ascii_whitespace().peekable();
        if tokens.peek().is_none() {
            blank_since.get_or_insert(line);
            continue;
        }
        if let Some(blank) = blank_since {
            return Err(FormatError::at(
                path,
                blank,
                "expected a row of weights, found a blank line (rows are vertices: a blank line would shift them)",
            ));
        }
        let start = weights.len();
        let mut count = 0usize;
        for token in tokens.by_ref() {
            count += 1;
            if count > bones {
                break;
            }
            // The message is only formatted on failure: this loop runs once per weight.
            let mut w = match token.parse::<f64>() {
                Ok(w) if w.is_finite() => w,
                _ => parse_finite(token, path, line, &format!("weight {count}"))?,
            };
            if w < 0.0 {
                if w < -NEGATIVE_WEIGHT_TOLERANCE {
                    return Err(FormatError::at(
                        path,
                        line,
                        format!(
                            "expected weight {count} to be 0 or more, found {}",
                            quote(token)
                        ),
                    ));
                }
                if clamped == 0 {
                    first_clamped = line;
                }
                clamped += 1;
                w = 0.0;
            }
            weights.push(w);
        }
        if count != bones {
            // Only on failure: count the rest, so the message gives the row's real width.
            let found = count + tokens.count();
            return Err(FormatError::at(
                path,
                line,
                format!("expected {bones} weights (joints - 1) in each row, found {found}"),
            ));
        }
        // Plausibility (docs/formats.md, "Plausibility"): a row's sum must be finite, or
        // skinning divides by infinity and the vertex collapses to the origin. An all-zero row
        // is Pinocchio's "no bone visible" and is bound to the nearest bone later
        // (docs/weights.md); any other sum far from 1 is renormalised, with one summary warning.
        let sum: f64 = weights[start..].iter().sum();
        if !sum.is_finite() {
            return Err(FormatError::at(
                path,
                line,
                format!("expected the row's weights to have a finite sum (about 1), found {sum:e}"),
            ));
        }
        if sum > 0.0 && (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
            off_sums.note(line, sum);
            for w in &mut weights[start..] {
                *w /= sum;
            }
        }
    }
    if weights.is_empty() {
        return Err(FormatError::at(
            path,
            last_line(text),
            "expected rows of weights, found none",
        ));
    }
    let mut warnings = Vec::new();
    if clamped > 0 {
        warnings.push(Warning::at(
            path,
            first_clamped,
            format!("read {clamped} tiny negative weights as 0 (the first on this line)"),
        ));
    }
    if off_sums.rows > 0 {
        let name = path
            .file_name()
            .unwrap_or(path.as_os_str())
            .to_string_lossy();
        warnings.push(Warning::at(
            path,
            off_sums.first_line,
            format!(
                "{} rows of {name} do not sum to 1 (min {}, max {}; the first on this line); renormalised",
                off_sums.rows, off_sums.min, off_sums.max
            ),
        ));
    }
    Ok(Attachment {
        path: path.to_path_buf(),
        bones,
        weights,
        warnings,
    })
}

/// Pinocchio's exact format: each weight rounded to 4 decimals, printed like C++'s default
/// stream format (`0.9682`, `0`, `1`), each followed by a space, one row per line.
pub fn write_attachment(weights: &[f64], bones: usize) -> String {
    let mut out = String::with_capacity(weights.len() * 3);
    if bones == 0 {
        return out;
    }
    for row in weights.chunks(bones) {
        for &w in row {
            // Pinocchio: floor(0.5 + w * 10000) / 10000; + 0.0 turns -0 into 0.
            let rounded = (0.5 + w * 10000.0).floor() / 10000.0 + 0.0;
            let _ = write!(out, "{rounded} ");
        }
        out.push('\n');
    }
    out
}
