//! `marionette batch`: many render jobs from one manifest, split across the tasks of a job
//! array (docs/batch.md). Pure CPU and files: the command renders each unit through the same
//! path as `marionette render`.
//!
//! - [`manifest`]: `jobs.toml` as written, with the line of every value;
//! - [`jobs`]: the manifest resolved into jobs (defaults, sweeps, paths, checks);
//! - [`plan`]: the jobs as numbered units, and the shard `K/N` that selects them;
//! - [`done`]: `done.json`, the record that lets a rerun skip a finished unit;
//! - [`summary`]: what a run did.

pub mod done;
pub mod jobs;
pub mod manifest;
pub mod plan;
pub mod summary;
pub mod values;

pub use jobs::{CharacterInput, Job, JobOptions, MotionInput, RigFiles, resolve};
pub use manifest::{ManifestError, Source};
pub use plan::{Part, Shard, Unit, units};

/// Reads, parses and resolves a manifest into its jobs and units: everything `--list` shows,
/// and every check made before any rendering.
pub fn load(path: &std::path::Path) -> Result<(Source, Vec<Job>, Vec<Unit>), ManifestError> {
    let source = Source::read(path)?;
    let manifest = source.parse()?;
    let jobs = resolve(&source, &manifest)?;
    let units = units(&source, &jobs)?;
    Ok((source, jobs, units))
}
