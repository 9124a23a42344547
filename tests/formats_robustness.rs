//! Robustness: random mutations of the real files never panic, and every reader ends in `Ok`
//! or in an error that names a line. A fixed-seed generator makes every run the same, and a
//! failure prints the seed and the mutations that caused it.

mod common;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::time::Instant;

use common::mutation::{Rng, mutate};
use marionette::formats::text::decode;
use marionette::formats::{
    Amc, Asf, Attachment, FittedSkeleton, FormatError, JointMap, ObjMesh, parse_input_skeleton,
};

/// Mutated inputs per sample file.
const ROUNDS: usize = 2000;
const SEED: u64 = 0x6d61_7269_6f6e_6574; // "marionet"

type Reader<'a> = Box<dyn Fn(&str, &Path) -> Result<(), FormatError> + 'a>;

struct Sample<'a> {
    name: &'static str,
    bytes: Vec<u8>,
    read: Reader<'a>,
}

/// The first `frames` frames of an AMC file (its header included).
fn first_frames(text: &str, frames: usize) -> String {
    let mut count = 0;
    let mut out = String::new();
    for line in text.split_inclusive('\n') {
        let t = line.trim();
        if !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()) {
            count += 1;
            if count > frames {
                break;
            }
        }
        out.push_str(line);
    }
    out
}

/// The header of an OBJ, its first `keep` vertices and the faces that use only them.
fn obj_subset(text: &str, keep: usize) -> String {
    let mut out = String::new();
    let mut vertices = 0;
    for line in text.split_inclusive('\n') {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                vertices += 1;
                if vertices <= keep {
                    out.push_str(line);
                }
            }
            Some("f") => {
                if words.all(|w| w.parse::<usize>().is_ok_and(|i| i <= keep)) {
                    out.push_str(line);
                }
            }
            _ => out.push_str(line),
        }
    }
    out
}

fn read(dir: &Path, path: &str) -> String {
    std::fs::read_to_string(dir.join(path)).unwrap()
}

#[test]
fn mutated_real_files_never_panic_and_errors_name_a_line() {
    let dir = require_shared_data!();
    let asf_02 = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let asf_131 = Asf::load(&dir.join("mocap/131.asf")).unwrap();
    let amc_02 = first_frames(&read(&dir, "mocap/02_01.amc"), 30);
    let amc_131 = first_frames(&read(&dir, "mocap/131_04.amc"), 30);
    let weights: String = read(&dir, "pinocchio/cmu02_nothumbs/attachment.out")
        .split_inclusive('\n')
        .take(300)
        .collect();
    let obj = obj_subset(&read(&dir, "mesh/sveta.obj"), 400);

    let asf_reader = |amc: String| -> Reader<'_> {
        // A mutated skeleton that still parses must also take (or reject) its motion cleanly.
        Box::new(move |text, path| {
            let asf = Asf::parse(text, path)?;
            match Amc::parse(&amc, Path::new("motion.amc"), &asf) {
                Err(e) if e.line.is_none() => Err(e),
                _ => Ok(()),
            }
        })
    };
    let samples = vec![
        Sample {
            name: "02.asf",
            bytes: read(&dir, "mocap/02.asf").into_bytes(),
            read: asf_reader(amc_02.clone()),
        },
        Sample {
            name: "131.asf",
            bytes: read(&dir, "mocap/131.asf").into_bytes(),
            read: asf_reader(amc_131.clone()),
        },
        Sample {
            name: "02_01.amc (30 frames)",
            bytes: amc_02.into_bytes(),
            read: Box::new(|text, path| Amc::parse(text, path, &asf_02).map(drop)),
        },
        Sample {
            name: "131_04.amc (30 frames)",
            bytes: amc_131.into_bytes(),
            read: Box::new(|text, path| Amc::parse(text, path, &asf_131).map(drop)),
        },
        Sample {
            name: "skeleton.out",
            bytes: read(&dir, "pinocchio/cmu02_nothumbs/skeleton.out").into_bytes(),
            read: Box::new(|text, path| FittedSkeleton::parse(text, path).map(drop)),
        },
        Sample {
            name: "skeleton_in.txt",
            bytes: read(&dir, "pinocchio/cmu02_nothumbs/skeleton_in.txt").into_bytes(),
            read: Box::new(|text, path| parse_input_skeleton(text, path).map(drop)),
        },
        Sample {
            name: "joint_names.txt",
            bytes: read(&dir, "pinocchio/cmu02_nothumbs/joint_names.txt").into_bytes(),
            read: Box::new(|text, path| JointMap::parse(text, path).map(drop)),
        },
        Sample {
            name: "attachment.out (300 rows)",
            bytes: weights.into_bytes(),
            read: Box::new(|text, path| Attachment::parse(text, path, 29).map(drop)),
        },
        Sample {
            name: "sveta.obj (400 vertices)",
            bytes: obj.into_bytes(),
            read: Box::new(|text, path| ObjMesh::parse(text, path).map(drop)),
        },
    ];

    let start = Instant::now();
    // Another seed explores further (`FORMATS_ROBUSTNESS_SEED=7 cargo test --release ...`).
    let seed = std::env::var("FORMATS_ROBUSTNESS_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SEED);
    let mut rng = Rng(seed);
    let mut failures = Vec::new();
    for sample in &samples {
        let path = Path::new(sample.name);
        let (mut ok, mut rejected) = (0, 0);
        // The unmutated sample must read.
        let text = std::str::from_utf8(&sample.bytes).unwrap();
        if let Err(e) = (sample.read)(text, path) {
            failures.push(format!("{}: the unmutated sample fails: {e}", sample.name));
        }
        for round in 0..ROUNDS {
            let state = rng.0;
            let mut bytes = sample.bytes.clone();
            let steps: Vec<String> = (0..1 + rng.below(3))
                .map(|_| mutate(&mut rng, &mut bytes))
                .collect();
            let outcome = catch_unwind(AssertUnwindSafe(|| {
                decode(&bytes, path).and_then(|text| (sample.read)(text, path))
            }));
            let problem = match outcome {
                Ok(Ok(())) => {
                    ok += 1;
                    None
                }
                Ok(Err(e)) if e.line.is_some() && e.to_string().starts_with(sample.name) => {
                    rejected += 1;
                    None
                }
                Ok(Err(e)) => Some(format!("an error without a line or file: {e}")),
                Err(_) => Some("a panic".to_string()),
            };
            if let Some(problem) = problem {
                failures.push(format!(
                    "{} round {round} (rng state {state:#x}): {problem}\n    after: {}",
                    sample.name,
                    steps.join("; ")
                ));
            }
        }
        eprintln!("{}: {ok} read, {rejected} rejected", sample.name);
    }
    eprintln!(
        "{} mutated inputs in {:?}",
        samples.len() * ROUNDS,
        start.elapsed()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
