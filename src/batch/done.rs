//! `done.json`: what a finished unit records (the marionette version, its options, its inputs'
//! and its frames' SHA-256), and the check that lets a rerun skip it (docs/batch.md, "Resume
//! and integrity").
//!
//! The record is written last, atomically, after every frame is on disk, and it is removed
//! before a unit is redone: a task killed at any point leaves either the old complete job with
//! its record, or no record, never a record over half a job.

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::files;
use crate::render::output::frame_file_name;

use super::jobs::Job;
use super::plan::{Part, Unit};

/// The version every record carries; a record from another version is redone.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// A finished unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DoneRecord {
    pub marionette: String,
    pub job: String,
    /// The output frames written, `[first, end)`.
    pub frames: [usize; 2],
    pub frame_count: usize,
    pub options: serde_json::Value,
    pub inputs: Vec<InputHash>,
    pub frame_files: Vec<FrameHash>,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputHash {
    /// `mesh`, `rig`, `weights`, `joint_map`, `asf`, `amc`.
    pub role: String,
    pub path: PathBuf,
    pub sha256: String,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameHash {
    pub file: String,
    pub sha256: String,
}

/// A failed unit's record: the error, for `--status`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FailedRecord {
    pub marionette: String,
    pub error: String,
}

/// Where a unit stands.
#[derive(Clone, Debug, PartialEq)]
pub enum UnitState {
    /// Its `done.json` matches the job as the manifest gives it now, and so do its frames.
    Done(DoneRecord),
    /// To be rendered, and why (no record yet, or what no longer matches).
    Pending(String),
    /// The last attempt failed with this error.
    Failed(String),
}

/// The SHA-256 of a file, in hex.
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    let mut file = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buffer)?;
        if n == 0 {
            break;
        }
        hasher.update(&buffer[..n]);
    }
    Ok(hex(&hasher.finalize()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Input hashes, each file read once per run however many jobs share it (a sweep's mesh).
#[derive(Default)]
pub struct InputHashes {
    known: HashMap<PathBuf, String>,
}

impl InputHashes {
    /// The job's inputs with their hashes.
    pub fn of(&mut self, job: &Job) -> Result<Vec<InputHash>, String> {
        job.inputs()
            .into_iter()
            .map(|(role, path)| {
                let sha256 = match self.known.get(path) {
                    Some(hash) => hash.clone(),
                    None => {
                        let hash = sha256_file(path)
                            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                        self.known.insert(path.to_path_buf(), hash.clone());
                        hash
                    }
                };
                Ok(InputHash {
                    role: role.to_string(),
                    path: path.to_path_buf(),
                    sha256,
                })
            })
            .collect()
    }
}

/// The hashes of frames `frames` in the job's folder.
pub fn frame_hashes(job: &Job, frames: std::ops::Range<usize>) -> Result<Vec<FrameHash>, String> {
    frames
        .map(|i| {
            let file = frame_file_name(i);
            let path = job.out.join(&file);
            let sha256 = sha256_file(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            Ok(FrameHash { file, sha256 })
        })
        .collect()
}

/// Where `unit` stands: done when its record matches the job's version, options, inputs and
/// frame range, and every frame file it lists still has its hash.
pub fn check(unit: &Unit, job: &Job, inputs: &mut InputHashes) -> UnitState {
    let done_path = unit.done_file(job);
    let text = match std::fs::read_to_string(&done_path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return match read_failed(unit, job) {
                Some(error) => UnitState::Failed(error),
                None => UnitState::Pending("not rendered yet".into()),
            };
        }
        Err(e) => return UnitState::Pending(format!("{} unreadable: {e}", done_path.display())),
    };
    let record: DoneRecord = match serde_json::from_str(&text) {
        Ok(record) => record,
        Err(e) => return UnitState::Pending(format!("{} unreadable: {e}", done_path.display())),
    };
    match mismatch(&record, unit, job, inputs) {
        Some(reason) => UnitState::Pending(reason),
        None => UnitState::Done(record),
    }
}

/// What in `record` no longer matches the unit, if anything.
fn mismatch(
    record: &DoneRecord,
    unit: &Unit,
    job: &Job,
    inputs: &mut InputHashes,
) -> Option<String> {
    if record.marionette != VERSION {
        return Some(format!(
            "done.json was written by marionette {}, this is {VERSION}",
            record.marionette
        ));
    }
    let options = job.options.describe();
    if record.options != options {
        let changed = changed_keys(&record.options, &options);
        return Some(format!("options changed ({changed})"));
    }
    match inputs.of(job) {
        Err(e) => return Some(e),
        Ok(now) => {
            if let Some(input) = now.iter().find(|i| !record.inputs.contains(i)) {
                return Some(format!(
                    "input {} ({}) changed",
                    input.role,
                    input.path.display()
                ));
            }
            if now.len() != record.inputs.len() {
                return Some("the set of inputs changed".into());
            }
        }
    }
    if let Part::Frames { range, .. } = &unit.part
        && record.frames != [range.start, range.end]
    {
        return Some(format!(
            "done.json holds frames {}..{}, this part is {}..{}",
            record.frames[0], record.frames[1], range.start, range.end
        ));
    }
    for frame in &record.frame_files {
        let path = job.out.join(&frame.file);
        match sha256_file(&path) {
            Err(_) => return Some(format!("{} is missing", frame.file)),
            Ok(hash) if hash != frame.sha256 => {
                return Some(format!("{} differs from its hash in done.json", frame.file));
            }
            Ok(_) => {}
        }
    }
    None
}

/// The option names whose values differ, `size` or `size, skinning`.
fn changed_keys(was: &serde_json::Value, now: &serde_json::Value) -> String {
    let (Some(was), Some(now)) = (was.as_object(), now.as_object()) else {
        return "unreadable options".into();
    };
    let keys: Vec<&str> = now
        .iter()
        .filter(|(k, v)| was.get(k.as_str()) != Some(v))
        .map(|(k, _)| k.as_str())
        .collect();
    keys.join(", ")
}

fn read_failed(unit: &Unit, job: &Job) -> Option<String> {
    let text = std::fs::read_to_string(unit.failed_file(job)).ok()?;
    let record: FailedRecord = serde_json::from_str(&text).ok()?;
    Some(record.error)
}

/// Writes `record` as the unit's `done.json` (atomically) and removes its failure record.
pub fn write_done(unit: &Unit, job: &Job, record: &DoneRecord) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(record).map_err(std::io::Error::other)?;
    files::write_atomic(&unit.done_file(job), format!("{text}\n").as_bytes())?;
    remove_if_present(&unit.failed_file(job))
}

/// Records that the unit failed with `error`.
pub fn write_failed(unit: &Unit, job: &Job, error: &str) -> std::io::Result<()> {
    let record = FailedRecord {
        marionette: VERSION.to_string(),
        error: error.to_string(),
    };
    let text = serde_json::to_string_pretty(&record).map_err(std::io::Error::other)?;
    files::write_atomic_creating_folder(&unit.failed_file(job), format!("{text}\n").as_bytes())
}

/// Removes the unit's records before it is rendered again, so that a task killed while
/// rendering it leaves no record that says it is done.
pub fn forget(unit: &Unit, job: &Job) -> std::io::Result<()> {
    remove_if_present(&unit.done_file(job))?;
    remove_if_present(&unit.failed_file(job))
}

fn remove_if_present(path: &Path) -> std::io::Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::sha256_file;

    #[test]
    fn the_hash_of_abc_is_the_fips_180_example() {
        // FIPS 180-2, appendix B.1: SHA-256("abc").
        let path = std::env::temp_dir().join(format!("marionette-sha-{}", std::process::id()));
        std::fs::write(&path, b"abc").unwrap();
        assert_eq!(
            sha256_file(&path).unwrap(),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        let _ = std::fs::remove_file(&path);
    }
}
