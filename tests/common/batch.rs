//! The acceptance manifest of `marionette batch` (issue 26) and the helpers its tests share:
//! running the command under validation and reading every frame a run wrote.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The six jobs: sveta × {02_01, 07_05, 09_06} × {lbs, dqs}, 8 output frames each (AMC
/// frames 1 to 31 at 120 → 30 fps) at 96x96, written to `OUT/{name}`. Small, since CI renders
/// it several times. `extra` goes into `[defaults]` (e.g. `frames_per_task = 3`).
pub fn six_jobs(data: &Path, out: &str, extra: &str) -> String {
    let d = data.display();
    format!(
        r#"# Issue 26's acceptance manifest (tests/common/batch.rs): 3 clips x 2 skinnings.
[defaults]
size = "96x96"
frames = "0..32"
camera = "fixed"
{extra}

[[sweep]]
characters = [
  {{ name = "sveta", mesh = "{d}/mesh/sveta.obj", rig = "{d}/pinocchio/cmu02_nothumbs/skeleton.out", weights = "{d}/pinocchio/cmu02_nothumbs/attachment.out" }},
]
clips = [
  {{ asf = "{d}/mocap/02.asf", amc = "{d}/mocap/02_01.amc" }},
  {{ asf = "{d}/mocap/07.asf", amc = "{d}/mocap/07_05.amc" }},
  {{ asf = "{d}/mocap/09.asf", amc = "{d}/mocap/09_06.amc" }},
]
skinning = ["lbs", "dqs"]
out = "{out}/{{name}}"
"#
    )
}

/// The job names of [`six_jobs`], in index order.
pub const SIX_JOBS: [&str; 6] = [
    "sveta_02_01_lbs",
    "sveta_02_01_dqs",
    "sveta_07_05_lbs",
    "sveta_07_05_dqs",
    "sveta_09_06_lbs",
    "sveta_09_06_dqs",
];

/// Frames per job in [`six_jobs`]: AMC frames 1..=31 are 31 source frames, a span of 30 at a
/// step of 4 is 7 steps, so 8 output frames (docs/math.md §3).
pub const SIX_JOBS_FRAMES: usize = 8;

/// A fresh folder for one test under target/test-scratch.
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch"))
        .join(format!("batch-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// `marionette batch MANIFEST ARGS...` under the validation layer: any message fails the run.
pub fn batch_command(manifest: &Path, args: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_marionette"));
    cmd.arg("batch")
        .arg(manifest)
        .args(args)
        .env("MARIONETTE_VALIDATION", "1")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX");
    cmd
}

/// Runs it to the end; panics with its output when it fails.
pub fn run_batch(manifest: &Path, args: &[&str]) -> Output {
    let output = batch_command(manifest, args)
        .output()
        .expect("run marionette");
    assert!(
        output.status.success(),
        "marionette batch {} {args:?} failed:\n{}",
        manifest.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// Every frame file under `root`, by `JOB/frame_NNNNN.png`, with its bytes.
pub fn frames_under(root: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut frames = BTreeMap::new();
    for job in std::fs::read_dir(root).expect("read the output root") {
        let job = job.unwrap().path();
        if !job.is_dir() {
            continue;
        }
        for file in std::fs::read_dir(&job).unwrap() {
            let file = file.unwrap().path();
            let name = file.file_name().unwrap().to_string_lossy().into_owned();
            if name.starts_with("frame_") && name.ends_with(".png") {
                let job_name = job.file_name().unwrap().to_string_lossy();
                frames.insert(format!("{job_name}/{name}"), std::fs::read(&file).unwrap());
            }
        }
    }
    frames
}

/// Asserts two runs wrote the same frame files with the same bytes, and the expected count.
pub fn assert_same_frames(expected: &Path, actual: &Path, what: &str) {
    let a = frames_under(expected);
    let b = frames_under(actual);
    assert_eq!(
        a.len(),
        SIX_JOBS.len() * SIX_JOBS_FRAMES,
        "{}: frames",
        expected.display()
    );
    let names_a: Vec<&String> = a.keys().collect();
    let names_b: Vec<&String> = b.keys().collect();
    assert_eq!(names_a, names_b, "{what}: the same frame files");
    for (name, bytes) in &a {
        assert!(b[name] == *bytes, "{what}: {name} differs");
    }
}
