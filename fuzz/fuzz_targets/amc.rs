//! The AMC reader on arbitrary text, against a fixed small ASF (the reader needs one to know
//! each bone's degrees of freedom): a root, a bone with three rotations, one with two, one
//! with translations and a length, and one with none (which an AMC line may not name).
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use marionette::formats::{Amc, Asf};

/// The skeleton the seeds in fuzz/seeds/amc/ are written for (also a seed of the asf target).
const ASF: &str = include_str!("../seeds/asf/fuzz_skeleton.asf");

fuzz_target!(|text: &str| {
    // Parsed once: the skeleton is not what this target explores.
    static SKELETON: OnceLock<Asf> = OnceLock::new();
    let asf = SKELETON.get_or_init(|| {
        Asf::parse(ASF, std::path::Path::new("fuzz.asf")).expect("the fixed ASF parses")
    });
    let _ = Amc::parse(text, std::path::Path::new("fuzz.amc"), asf);
});
