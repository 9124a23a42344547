//! The batch manifest on arbitrary text: the TOML parse and the resolution into jobs (defaults,
//! sweeps, paths, every check `batch --list` makes). Its input files must exist, so the
//! manifest sits in a folder holding empty files under the names the seeds use; the units
//! (which read a job's clip to count its frames) are not made, since a fuzzed path could name
//! any file on the machine.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use marionette::batch::{Source, resolve};

/// The names the seed manifests give their inputs (fuzz/seeds/manifest/).
const INPUTS: &[&str] = &[
    "a.obj",
    "b.obj",
    "s.asf",
    "walk.amc",
    "run.amc",
    "skeleton.out",
    "attachment.out",
    "joint_names.txt",
    "walk.bvh",
];

fn folder() -> &'static PathBuf {
    static FOLDER: OnceLock<PathBuf> = OnceLock::new();
    FOLDER.get_or_init(|| {
        let dir = std::env::temp_dir().join("marionette-fuzz-manifest");
        std::fs::create_dir_all(&dir).expect("a folder for the fuzzed manifest's inputs");
        for name in INPUTS {
            std::fs::write(dir.join(name), b"").expect("an empty input file");
        }
        dir
    })
}

fuzz_target!(|text: &str| {
    let source = Source {
        path: folder().join("jobs.toml"),
        text: text.to_string(),
    };
    if let Ok(manifest) = source.parse() {
        let _ = resolve(&source, &manifest);
    }
});
