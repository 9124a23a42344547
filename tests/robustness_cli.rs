//! The standing robustness suite: seeded mutations of every input format, driven through the
//! real binary (`marionette skin`, which reads and checks all six inputs exactly as `render`
//! does, then poses on the CPU, so no GPU is needed). Every run must end with status 0 or 1:
//! no panic, no signal, no hang, memory within a cap, and every error naming an input file.
//! A fixed seed makes every run the same; ROBUSTNESS_CLI_CASES and ROBUSTNESS_CLI_SEED explore
//! more (docs/formats.md, "Robustness test").

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::mutation::{Rng, mutate};

const CASES: usize = 300;
const SEED: u64 = 0x7265_6c69_6162_6c65; // "reliable"
/// A run that takes longer has hung: a clean run of the shared walk takes well under a second.
const HANG: Duration = Duration::from_secs(30);
/// The address-space cap each run gets (prlimit --as): a reader whose memory followed a count
/// in the file instead of its size would hit it and abort, which fails the case.
const MEMORY_CAP_BYTES: u64 = 4 << 30;

struct Input {
    flag: &'static str,
    path: PathBuf,
    bytes: Vec<u8>,
}

/// How a run ended, when it ended well.
enum Outcome {
    Success,
    /// A clean error (status 1) naming the mutated file.
    NamesTheMutatedFile,
    /// A clean error naming another input: the mutation made the files disagree, and the
    /// reader of the other file noticed (an AMC frame count that no longer matches, say).
    NamesAnotherInput,
}

#[derive(Default, Debug)]
struct Counts {
    runs: usize,
    exit_0: usize,
    clean_errors: usize,
    naming_the_mutated_file: usize,
    failures: Vec<String>,
}

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The arguments of one run before the inputs, given its scratch folder (where outputs go).
type Arguments = fn(&Path) -> Vec<std::ffi::OsString>;

/// `skin` poses one frame and writes it: every input is read and checked as `render` does.
fn skin_arguments(dir: &Path) -> Vec<std::ffi::OsString> {
    let mut args: Vec<std::ffi::OsString> = ["skin", "--frame", "1", "--frames", "1..9", "--out"]
        .iter()
        .map(Into::into)
        .collect();
    args.push(dir.join("posed.obj").into());
    args
}

/// `convert --bvh` reads the BVH and writes the ASF and AMC it converts to.
fn convert_arguments(dir: &Path) -> Vec<std::ffi::OsString> {
    vec![
        "convert".into(),
        "--out-asf".into(),
        dir.join("o.asf").into(),
        "--out-amc".into(),
        dir.join("o.amc").into(),
    ]
}

#[test]
fn mutated_inputs_through_the_cli_end_in_clean_errors_or_success() {
    let data =
        require_shared_data!("mutated_inputs_through_the_cli_end_in_clean_errors_or_success");
    let pinocchio = data.join("pinocchio/cmu02_nothumbs");
    let inputs = [
        ("--mesh", data.join("mesh/sveta.obj")),
        ("--weights", pinocchio.join("attachment.out")),
        ("--rig", pinocchio.join("skeleton.out")),
        ("--asf", data.join("mocap/02.asf")),
        ("--amc", data.join("mocap/02_01.amc")),
        ("--joint-map", pinocchio.join("joint_names.txt")),
    ];
    run_suite("robustness-cli", &inputs, skin_arguments, CASES);
}

/// The BVH reader through `convert`, the same mutations (docs/formats.md, "Robustness test").
#[test]
fn mutated_bvh_through_convert_ends_in_clean_errors_or_success() {
    let data = require_shared_data!();
    let inputs = [("--bvh", data.join("mocap/02_03.bvh"))];
    run_suite("robustness-cli-bvh", &inputs, convert_arguments, BVH_CASES);
}

/// `convert --onto` retargets 02_01 onto the (mutated) target BVH (docs/math.md §11.7).
fn onto_arguments(dir: &Path) -> Vec<std::ffi::OsString> {
    let mocap = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data/mocap"));
    let mut args: Vec<std::ffi::OsString> = vec!["convert".into()];
    for (flag, file) in [("--asf", "02.asf"), ("--amc", "02_01.amc")] {
        args.extend([flag.into(), mocap.join(file).into()]);
    }
    args.extend(["--out".into(), dir.join("o.bvh").into()]);
    args
}

/// The BVH target of a retarget, the same mutations: the skeleton reader, the correspondence
/// and the channel layout all meet bad input.
#[test]
fn mutated_target_bvh_through_convert_onto_ends_in_clean_errors_or_success() {
    let data = require_shared_data!();
    let inputs = [("--onto", data.join("mocap/02_03.bvh"))];
    run_suite("robustness-cli-onto", &inputs, onto_arguments, BVH_CASES);
}

/// BVH cases: one input, so fewer cases cover it as densely as the six inputs of the walk.
const BVH_CASES: usize = 100;

fn run_suite(name: &str, inputs: &[(&'static str, PathBuf)], arguments: Arguments, cases: usize) {
    let scratch =
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch")).join(name);
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch).expect("scratch");
    let inputs: Vec<Input> = inputs
        .iter()
        .cloned()
        .map(|(flag, path)| Input {
            flag,
            bytes: std::fs::read(&path).expect("shared input"),
            path,
        })
        .collect();

    let cases = env_number("ROBUSTNESS_CLI_CASES", cases as u64) as usize;
    let seed = env_number("ROBUSTNESS_CLI_SEED", SEED);
    let mut rng = Rng(seed);
    // The cases are generated up front (deterministic), then run two at a time.
    let plans: Vec<(usize, Vec<u8>, String)> = (0..cases)
        .map(|_| {
            let which = rng.below(inputs.len());
            let mut bytes = inputs[which].bytes.clone();
            let steps = 1 + rng.below(3);
            let how: Vec<String> = (0..steps).map(|_| mutate(&mut rng, &mut bytes)).collect();
            (which, bytes, how.join("; "))
        })
        .collect();
    let started = Instant::now();
    let results: Vec<(usize, Result<Outcome, String>)> = std::thread::scope(|scope| {
        let chunks: Vec<&[(usize, Vec<u8>, String)]> =
            plans.chunks(cases.div_ceil(2).max(1)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .enumerate()
            .map(|(worker, chunk)| {
                let inputs = &inputs;
                let scratch = &scratch;
                scope.spawn(move || {
                    chunk
                        .iter()
                        .enumerate()
                        .map(|(k, (which, bytes, how))| {
                            let dir = scratch.join(format!("w{worker}-{k}"));
                            (
                                *which,
                                run_case(inputs, *which, bytes, &dir, arguments)
                                    .map_err(|e| format!("{} ({how}): {e}", inputs[*which].flag)),
                            )
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("worker"))
            .collect()
    });
    let mut counts = Counts::default();
    for (_, result) in results {
        counts.runs += 1;
        match result {
            Ok(Outcome::Success) => counts.exit_0 += 1,
            Ok(Outcome::NamesAnotherInput) => counts.clean_errors += 1,
            Ok(Outcome::NamesTheMutatedFile) => {
                counts.clean_errors += 1;
                counts.naming_the_mutated_file += 1;
            }
            Err(e) => counts.failures.push(e),
        }
    }
    eprintln!(
        "{name} (seed {seed:#x}): {} runs in {:.1} s: {} clean errors ({} naming the mutated file), {} exit 0, {} failures (panics, signals, hangs, unnamed errors)",
        counts.runs,
        started.elapsed().as_secs_f64(),
        counts.clean_errors,
        counts.naming_the_mutated_file,
        counts.exit_0,
        counts.failures.len()
    );
    assert!(counts.failures.is_empty(), "{:#?}", counts.failures);
    let _ = std::fs::remove_dir_all(&scratch);
}

/// Runs `skin` with input `which` replaced by `bytes`; an Err is a failure, described.
fn run_case(
    inputs: &[Input],
    which: usize,
    bytes: &[u8],
    dir: &Path,
    arguments: Arguments,
) -> Result<Outcome, String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let mutated = dir.join(inputs[which].path.file_name().expect("name"));
    std::fs::write(&mutated, bytes).map_err(|e| e.to_string())?;
    let mut cmd = Command::new("prlimit");
    cmd.arg(format!("--as={MEMORY_CAP_BYTES}"))
        .arg(env!("CARGO_BIN_EXE_marionette"))
        .args(arguments(dir));
    let mut paths = Vec::new();
    for (k, input) in inputs.iter().enumerate() {
        let path = if k == which {
            mutated.clone()
        } else {
            input.path.clone()
        };
        cmd.arg(input.flag).arg(&path);
        paths.push(path);
    }
    classify(cmd, &mutated, &paths, dir)
}

/// Runs `cmd` (which read the mutated file `mutated` and the inputs `paths`) and says how it
/// ended; an Err is a failure, described.
fn classify(
    mut cmd: Command,
    mutated: &Path,
    paths: &[PathBuf],
    dir: &Path,
) -> Result<Outcome, String> {
    let mut child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("spawn: {e}"))?;
    let deadline = Instant::now() + HANG;
    let status = loop {
        if let Some(status) = child.try_wait().map_err(|e| e.to_string())? {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("hung for over {} s", HANG.as_secs()));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let mut stderr = String::new();
    if let Some(mut pipe) = child.stderr.take() {
        use std::io::Read;
        let _ = pipe.read_to_string(&mut stderr);
    }
    let _ = std::fs::remove_dir_all(dir);
    if stderr.contains("panicked") {
        return Err(format!("panicked: {stderr}"));
    }
    match status.code() {
        Some(0) => Ok(Outcome::Success),
        Some(1) => {
            let names = |p: &Path| stderr.contains(&p.display().to_string());
            if names(mutated) {
                Ok(Outcome::NamesTheMutatedFile)
            } else if paths.iter().any(|p| names(p)) {
                Ok(Outcome::NamesAnotherInput)
            } else {
                Err(format!("an error naming no input file: {stderr}"))
            }
        }
        Some(code) => Err(format!("exit status {code}: {stderr}")),
        None => Err(format!("killed by a signal ({status:?}): {stderr}")),
    }
}

/// The glTF reader in the same suite: seeded mutations of the shared `.glb` files (the binary
/// container: truncations, byte changes and insertions land in the header, the chunk lengths,
/// the JSON and the buffer alike) and of a `.gltf` JSON file, through `skin --gltf` (docs/gltf.md,
/// "Bad input"), plus a truncated file and a bad chunk length made on purpose.
#[test]
fn mutated_gltf_files_through_the_cli_end_in_clean_errors_or_success() {
    let data =
        require_shared_data!("mutated_gltf_files_through_the_cli_end_in_clean_errors_or_success");
    let scratch = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/target/test-scratch/robustness-cli-gltf"
    ));
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch).expect("scratch");
    let models = [
        "CesiumMan_with_light.glb",
        "kenney_character.glb",
        "RobotExpressive.glb",
    ];
    let originals: Vec<Vec<u8>> = models
        .iter()
        .map(|m| std::fs::read(data.join("gltf").join(m)).expect("shared model"))
        .collect();
    let mut plans: Vec<(&str, Vec<u8>, String)> = Vec::new();
    let cesium = &originals[0];
    plans.push((
        models[0],
        cesium[..cesium.len() / 2].to_vec(),
        "truncated to half".into(),
    ));
    let mut chunk = cesium.clone();
    chunk[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    plans.push((models[0], chunk, "JSON chunk length 2^32 - 1".into()));
    let cases = env_number("ROBUSTNESS_CLI_CASES", 300) as usize;
    let mut rng = Rng(env_number("ROBUSTNESS_CLI_SEED", SEED) ^ 0x676c_7466);
    for _ in 0..cases {
        let which = rng.below(models.len());
        let mut bytes = originals[which].clone();
        let steps = 1 + rng.below(3);
        let how: Vec<String> = (0..steps).map(|_| mutate(&mut rng, &mut bytes)).collect();
        plans.push((models[which], bytes, how.join("; ")));
    }
    let mut failures = Vec::new();
    let mut clean = 0;
    for (k, (name, bytes, how)) in plans.iter().enumerate() {
        let dir = scratch.join(format!("case-{k}"));
        std::fs::create_dir_all(&dir).expect("case dir");
        let mutated = dir.join(name);
        std::fs::write(&mutated, bytes).expect("write case");
        let mut cmd = Command::new("prlimit");
        cmd.arg(format!("--as={MEMORY_CAP_BYTES}"))
            .arg(env!("CARGO_BIN_EXE_marionette"))
            .args(["skin", "--time", "0.1", "--gltf"])
            .arg(&mutated)
            .arg("--out")
            .arg(dir.join("posed.obj"));
        match classify(cmd, &mutated, std::slice::from_ref(&mutated), &dir) {
            Ok(Outcome::Success) => {}
            Ok(_) => clean += 1,
            Err(e) => failures.push(format!("{name} ({how}): {e}")),
        }
    }
    eprintln!(
        "robustness_cli glTF: {} runs, {clean} clean errors naming the file, {} failures",
        plans.len(),
        failures.len()
    );
    assert!(failures.is_empty(), "{failures:#?}");
    let _ = std::fs::remove_dir_all(&scratch);
}
