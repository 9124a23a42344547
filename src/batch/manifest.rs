//! The manifest as written: `jobs.toml`'s tables, parsed with `toml` + `serde`, every value
//! kept with its span so that an error later can name the line it came from (docs/batch.md,
//! "The manifest").
//!
//! Every table refuses keys it does not know, and the error names the nearest valid key.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

/// An error in a manifest, at a line of it: `jobs.toml:12: ...`.
#[derive(Debug, thiserror::Error)]
#[error("{}:{line}: {message}", file.display())]
pub struct ManifestError {
    pub file: PathBuf,
    /// 1-based.
    pub line: usize,
    pub message: String,
}

/// A value as written, with where it was written (a byte range of the manifest).
pub type Value<T> = Option<Spanned<T>>;

/// `skinning = "lbs"` in a job, `skinning = ["lbs", "dqs"]` in a sweep.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

/// One table of the manifest: `[defaults]`, a `[[job]]` or a `[[sweep]]`. They share their keys
/// (a key set in `[defaults]` means the same in a job); `Table::check_keys_for` refuses the
/// few that belong to one kind of table only.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// The job's name (a sweep: a prefix of the names it derives).
    pub name: Value<String>,
    /// The job's output folder; `{name}` is replaced by the job's name.
    pub out: Value<String>,
    // The character: an OBJ with its rig (a new input kind is a new group of keys here and a
    // new variant of `jobs::CharacterInput`).
    pub mesh: Value<String>,
    pub rig: Value<String>,
    pub weights: Value<String>,
    pub joint_map: Value<String>,
    /// The mesh axis that points up, and the one the character faces, as `render --up
    /// --front` take them.
    pub up: Value<String>,
    pub front: Value<String>,
    // The motion: Acclaim ASF/AMC (likewise `jobs::MotionInput`).
    pub asf: Value<String>,
    pub amc: Value<String>,
    // Render options, spelled as `marionette render`'s flags.
    pub size: Value<String>,
    pub frames: Value<String>,
    pub fps: Value<f64>,
    pub source_fps: Value<f64>,
    pub retarget: Value<String>,
    pub root_motion: Value<String>,
    pub camera: Value<String>,
    pub skinning: Value<OneOrMany>,
    pub overlay: Value<String>,
    pub shadows: Value<String>,
    pub upload: Value<String>,
    /// Split a job longer than this many output frames into parts (docs/batch.md, "Sharding").
    pub frames_per_task: Value<i64>,
    // Sweeps only: the factors of the cross product.
    pub characters: Value<Vec<CharacterTable>>,
    pub clips: Value<Vec<ClipTable>>,
}

/// One entry of a sweep's `characters`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CharacterTable {
    /// The name's part for this character; the mesh's file stem when absent.
    pub name: Value<String>,
    pub mesh: Value<String>,
    pub rig: Value<String>,
    pub weights: Value<String>,
    pub joint_map: Value<String>,
    pub up: Value<String>,
    pub front: Value<String>,
}

/// One entry of a sweep's `clips`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipTable {
    /// The name's part for this clip; the AMC's file stem when absent.
    pub name: Value<String>,
    pub asf: Value<String>,
    pub amc: Value<String>,
    pub frames: Value<String>,
}

/// The whole file.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    #[serde(default)]
    pub defaults: Table,
    #[serde(default)]
    pub job: Vec<Spanned<Table>>,
    #[serde(default)]
    pub sweep: Vec<Spanned<Table>>,
}

/// The manifest's text, its path and its folder (relative paths in it are relative to its
/// folder, so that a job finds its files whatever folder the task starts in).
#[derive(Clone, Debug)]
pub struct Source {
    pub path: PathBuf,
    pub text: String,
}

impl Source {
    pub fn read(path: &Path) -> Result<Source, ManifestError> {
        let text = std::fs::read_to_string(path).map_err(|e| ManifestError {
            file: path.to_path_buf(),
            line: 1,
            message: format!("cannot read the manifest: {e}"),
        })?;
        Ok(Source {
            path: path.to_path_buf(),
            text,
        })
    }

    /// The folder relative paths start from.
    pub fn folder(&self) -> PathBuf {
        match self.path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        }
    }

    /// The 1-based line of byte offset `at`.
    pub fn line_of(&self, at: usize) -> usize {
        let at = at.min(self.text.len());
        1 + self.text.as_bytes()[..at]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
    }

    /// An error at the start of `span`.
    pub fn error(&self, span: std::ops::Range<usize>, message: impl Into<String>) -> ManifestError {
        ManifestError {
            file: self.path.clone(),
            line: self.line_of(span.start),
            message: message.into(),
        }
    }

    /// Parses the text; a syntax error or an unknown key names its line.
    pub fn parse(&self) -> Result<Manifest, ManifestError> {
        toml::from_str(&self.text).map_err(|e| {
            let line = e.span().map_or(1, |s| self.line_of(s.start));
            ManifestError {
                file: self.path.clone(),
                line,
                message: explain(e.message()),
            }
        })
    }
}

/// serde's unknown-key message (``unknown field `sise`, expected one of `a`, `b` ``) turned
/// into ours, with the nearest valid key; other messages pass through.
fn explain(message: &str) -> String {
    let names = backticked(message);
    if let (true, Some((unknown, valid))) =
        (message.starts_with("unknown field"), names.split_first())
    {
        let nearest = nearest_key(unknown, valid.iter().map(String::as_str));
        let hint = match nearest {
            Some(key) => format!("; did you mean `{key}`?"),
            None => String::new(),
        };
        return format!(
            "unknown key `{unknown}`{hint} (valid keys here: {})",
            valid.join(", ")
        );
    }
    message.trim().to_string()
}

/// The words between backticks, in order.
fn backticked(text: &str) -> Vec<String> {
    text.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// The valid key closest to `unknown` by edit distance, when it is close enough to be a typo
/// (at most a third of the longer name's letters, and at least one).
pub fn nearest_key<'a>(unknown: &str, valid: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let unknown_lower = unknown.to_ascii_lowercase().replace('-', "_");
    valid
        .map(|key| (edit_distance(&unknown_lower, key), key))
        .filter(|&(d, key)| d <= (unknown.len().max(key.len()) / 3).max(1))
        .min_by_key(|&(d, _)| d)
        .map(|(_, key)| key)
}

/// Levenshtein distance over characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (diagonal + usize::from(ca != cb))
                .min(row[j] + 1)
                .min(above + 1);
            diagonal = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::{Source, edit_distance, nearest_key};
    use std::path::PathBuf;

    fn source(text: &str) -> Source {
        Source {
            path: PathBuf::from("jobs.toml"),
            text: text.to_string(),
        }
    }

    #[test]
    fn edit_distances_match_hand_counts() {
        assert_eq!(edit_distance("sise", "size"), 1);
        assert_eq!(edit_distance("skining", "skinning"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn a_far_name_has_no_nearest_key() {
        let keys = ["size", "frames", "mesh"];
        assert_eq!(nearest_key("sise", keys.iter().copied()), Some("size"));
        assert_eq!(nearest_key("resolution", keys.iter().copied()), None);
        assert_eq!(
            nearest_key("source-fps", ["source_fps"].into_iter()),
            Some("source_fps")
        );
    }

    #[test]
    fn an_unknown_key_names_its_line_and_the_nearest_key() {
        let error =
            source("[defaults]\nsize = \"64x64\"\n\n[[job]]\nname = \"a\"\nskining = \"dqs\"\n")
                .parse()
                .unwrap_err();
        assert_eq!(error.line, 6);
        assert!(
            error
                .message
                .starts_with("unknown key `skining`; did you mean `skinning`?"),
            "{}",
            error.message
        );
    }

    #[test]
    fn a_syntax_error_names_its_line() {
        let error = source("[defaults]\nsize = \"64x64\nfps = 30\n")
            .parse()
            .unwrap_err();
        assert_eq!(error.line, 2);
    }

    #[test]
    fn lines_count_from_one() {
        let s = source("a\nb\nc");
        assert_eq!(s.line_of(0), 1);
        assert_eq!(s.line_of(2), 2);
        assert_eq!(s.line_of(4), 3);
    }
}
