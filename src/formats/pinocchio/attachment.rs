//! `attachment.out`: the bone weights Pinocchio writes, one row per referenced vertex.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::formats::error::{FormatError, Warning};
use crate::formats::obj::ObjMesh;
use crate::formats::text::{
    FileKind, hint_wrong_kind, numbered_lines, parse_finite, quote, read_text,
};

use super::fitted::FittedSkeleton;
use super::no_records;

/// Negative weights down to this are rounding noise and read as 0; below it they are an error.
/// Pinocchio rounds to 4 decimals, so its own noise is under 5e-5.
pub const NEGATIVE_WEIGHT_TOLERANCE: f64 = 1e-3;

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

/// Tiny negative weights read as 0, for the one summary warning.
#[derive(Default)]
struct Clamped {
    count: usize,
    first_line: usize,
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
    let mut clamped = Clamped::default();
    let mut blank_since: Option<usize> = None;
    let mut off_sums = OffSums::default();
    for (line, raw) in numbered_lines(text) {
        if raw.split_ascii_whitespace().next().is_none() {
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
        read_row(raw, bones, path, line, &mut weights, &mut clamped)?;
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
        return Err(no_records(text, path, "rows of weights"));
    }
    Ok(Attachment {
        path: path.to_path_buf(),
        bones,
        weights,
        warnings: summary_warnings(path, &clamped, &off_sums),
    })
}

/// Appends one row of exactly `bones` finite weights, tiny negatives read as 0.
fn read_row(
    raw: &str,
    bones: usize,
    path: &Path,
    line: usize,
    weights: &mut Vec<f64>,
    clamped: &mut Clamped,
) -> Result<(), FormatError> {
    let mut tokens = raw.split_ascii_whitespace();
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
            if clamped.count == 0 {
                clamped.first_line = line;
            }
            clamped.count += 1;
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
    Ok(())
}

/// One warning for the clamped negatives and one for the renormalised rows, each pointing at
/// the first such line.
fn summary_warnings(path: &Path, clamped: &Clamped, off_sums: &OffSums) -> Vec<Warning> {
    let mut warnings = Vec::new();
    if clamped.count > 0 {
        warnings.push(Warning::at(
            path,
            clamped.first_line,
            format!(
                "read {} tiny negative weights as 0 (the first on this line)",
                clamped.count
            ),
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
    warnings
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
