//! Shared test harness. Each integration test file does `mod common;`.
#![allow(dead_code)]

pub mod gpu;
pub mod reference;

use std::io::Write;
use std::path::PathBuf;

/// `../shared/data`, beside the repository, when present.
///
/// Third-party data never lives in the repository. When the folder is absent (a fresh clone on a
/// user's machine) the calling test skips and says so on the terminal: the message is written to
/// stderr directly, so libtest's output capture does not hide it. Under CI (`CI` set) the data
/// is always laid out, so its absence fails the test instead of skipping it.
pub fn shared_data(test: &str) -> Option<PathBuf> {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data"));
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var_os("CI").is_some() {
        panic!("{test}: ../shared/data is missing, and CI must always have it");
    }
    let _ = writeln!(
        std::io::stderr().lock(),
        "SKIPPED {test}: ../shared/data not found (third-party data lives beside the repository)"
    );
    None
}

/// Early-return from a test when the shared data is absent.
#[macro_export]
macro_rules! require_shared_data {
    ($test:expr) => {
        match common::shared_data($test) {
            Some(dir) => dir,
            None => return,
        }
    };
}
