//! `marionette batch`'s manifest through the command line, without rendering: the expansion
//! `--list` shows, and the bad input refused before any work, each error naming the line.
//! The input files are empty stand-ins: nothing here reads them.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::batch::{batch_command, scratch};

/// A folder with `jobs.toml` holding `text`, and empty stand-ins for the inputs it names.
fn manifest(test: &str, text: &str) -> PathBuf {
    let dir = scratch(test);
    for name in [
        "a.obj",
        "b.obj",
        "s.asf",
        "walk.amc",
        "run.amc",
        "skeleton.out",
        "attachment.out",
    ] {
        std::fs::write(dir.join(name), b"").unwrap();
    }
    let path = dir.join("jobs.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn batch(manifest: &Path, args: &[&str]) -> Output {
    batch_command(manifest, args)
        .output()
        .expect("run marionette")
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

const GOOD_JOB: &str =
    "[[job]]\nname = \"one\"\nmesh = \"a.obj\"\nasf = \"s.asf\"\namc = \"walk.amc\"\n";

#[test]
fn a_sweep_expands_characters_then_clips_then_skinnings_in_index_order() {
    let path = manifest(
        "sweep",
        r#"[defaults]
asf = "s.asf"
rig = "skeleton.out"
weights = "attachment.out"

[[job]]
name = "first"
mesh = "a.obj"
amc = "walk.amc"

[[sweep]]
characters = [{ mesh = "a.obj" }, { name = "bee", mesh = "b.obj" }]
clips = [{ amc = "walk.amc" }, { name = "sprint", amc = "run.amc" }]
skinning = ["lbs", "dqs"]
out = "frames/{name}"
"#,
    );
    let output = batch(&path, &["--list"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let listed: Vec<String> = String::from_utf8_lossy(&output.stdout)
        .lines()
        .map(|l| l.split_whitespace().take(2).collect::<Vec<_>>().join(" "))
        .collect();
    // Written out by hand: the [[job]] first, then character × clip × skinning, the last
    // varying fastest; names from `name` or the file stem.
    let expected = [
        "0 first",
        "1 a_walk_lbs",
        "2 a_walk_dqs",
        "3 a_sprint_lbs",
        "4 a_sprint_dqs",
        "5 bee_walk_lbs",
        "6 bee_walk_dqs",
        "7 bee_sprint_lbs",
        "8 bee_sprint_dqs",
    ];
    assert_eq!(listed, expected);
    let dir = path.parent().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains(&format!(
            "-> {}",
            dir.join("frames/bee_sprint_dqs").display()
        )),
        "{stdout}"
    );
    assert!(
        stdout.contains(&format!("-> {}", dir.join("out/first").display())),
        "{stdout}"
    );
}

#[test]
fn an_unknown_key_names_its_line_and_the_nearest_valid_key() {
    let path = manifest(
        "unknown-key",
        &format!("[defaults]\nsize = \"64x64\"\nskining = \"dqs\"\n\n{GOOD_JOB}"),
    );
    let output = batch(&path, &["--list"]);
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(
        message.contains("jobs.toml:3: unknown key `skining`; did you mean `skinning`?"),
        "{message}"
    );
}

#[test]
fn an_unknown_key_in_a_clip_names_the_nearest_clip_key() {
    let path = manifest(
        "unknown-clip-key",
        "[[sweep]]\nmesh = \"a.obj\"\nasf = \"s.asf\"\nclips = [\n  { amc = \"walk.amc\", frame = \"1..9\" },\n]\n",
    );
    let message = stderr(&batch(&path, &["--list"]));
    assert!(
        message.contains("jobs.toml:5: unknown key `frame`; did you mean `frames`?"),
        "{message}"
    );
}

#[test]
fn a_missing_input_is_named_with_its_line_before_any_rendering() {
    let path = manifest(
        "missing-input",
        &format!(
            "{GOOD_JOB}\n[[job]]\nname = \"two\"\nmesh = \"a.obj\"\nasf = \"s.asf\"\namc = \"gone.amc\"\n"
        ),
    );
    let dir = path.parent().unwrap();
    // Not --list: a real run stops before it renders (or creates) anything.
    let output = batch(&path, &[]);
    assert!(!output.status.success());
    let message = stderr(&output);
    let expected = format!(
        "jobs.toml:11: amc = \"gone.amc\": {} does not exist",
        dir.join("gone.amc").display()
    );
    assert!(message.contains(&expected), "{message}");
    assert!(!dir.join("out").exists(), "nothing was written");
}

#[test]
fn two_jobs_writing_one_folder_are_refused_at_list() {
    let path = manifest(
        "same-folder",
        &format!(
            "{GOOD_JOB}out = \"frames\"\n\n[[job]]\nname = \"two\"\nmesh = \"b.obj\"\nasf = \"s.asf\"\namc = \"run.amc\"\nout = \"frames/../frames\"\n"
        ),
    );
    let output = batch(&path, &["--list"]);
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(
        message.contains("jobs.toml:8: job 1 (two) writes to")
            && message.contains("as job 0 (one, line 1) does"),
        "{message}"
    );
}

#[test]
fn a_sweep_without_name_in_its_out_puts_every_job_in_one_folder_and_is_refused() {
    let path = manifest(
        "sweep-one-folder",
        "[[sweep]]\nmesh = \"a.obj\"\nasf = \"s.asf\"\nclips = [{ amc = \"walk.amc\" }]\nskinning = [\"lbs\", \"dqs\"]\nout = \"frames\"\n",
    );
    let message = stderr(&batch(&path, &["--list"]));
    assert!(
        message.contains("job 1 (a_walk_dqs) writes to"),
        "{message}"
    );
}

#[test]
fn shard_three_of_three_is_out_of_range() {
    let path = manifest("shard-range", GOOD_JOB);
    let output = batch(&path, &["--shard", "3/3"]);
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(
        message.contains("K must be below N: shards are numbered 0 to 2 of 3"),
        "{message}"
    );
}

#[test]
fn a_slurm_task_beyond_its_array_is_refused() {
    let path = manifest("slurm-range", GOOD_JOB);
    let output = batch_command(&path, &[])
        .env("SLURM_ARRAY_TASK_ID", "4")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .output()
        .unwrap();
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(
        message.contains("SLURM_ARRAY_TASK_ID=4 of SLURM_ARRAY_TASK_COUNT=4: K must be below N"),
        "{message}"
    );
}

#[test]
fn bad_values_name_their_line_and_what_was_expected() {
    for (text, expected) in [
        (
            "size = \"big\"",
            "jobs.toml:6: size: expected WxH such as 512x512",
        ),
        (
            "skinning = \"lbx\"",
            "jobs.toml:6: skinning: expected one of lbs, dqs, found \"lbx\"",
        ),
        (
            "skinning = [\"lbs\", \"dqs\"]",
            "jobs.toml:6: a list of skinnings goes in a [[sweep]]",
        ),
        ("frames = \"9..3\"", "jobs.toml:6: frames:"),
        (
            "frames_per_task = 0",
            "jobs.toml:6: frames_per_task: expected a positive count",
        ),
        (
            "rig = \"skeleton.out\"",
            "jobs.toml:6: `rig` and `weights` go together",
        ),
        ("clips = []", "jobs.toml:6: `clips` goes in a [[sweep]]"),
    ] {
        let path = manifest("bad-values", &format!("{GOOD_JOB}{text}\n"));
        let message = stderr(&batch(&path, &["--list"]));
        assert!(message.contains(expected), "{text}: {message}");
    }
}

#[test]
fn status_before_any_run_counts_every_job_pending() {
    let path = manifest(
        "status",
        &format!(
            "{GOOD_JOB}\n[[job]]\nname = \"two\"\nmesh = \"b.obj\"\nasf = \"s.asf\"\namc = \"run.amc\"\n"
        ),
    );
    let output = batch(&path, &["--status"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.starts_with("2 job(s): 0 done, 2 pending, 0 failed\n"),
        "{stdout}"
    );
    assert!(
        stdout.contains("pending     1 two: not rendered yet"),
        "{stdout}"
    );
}

#[test]
fn failed_jobs_are_recorded_with_their_error_and_counted_by_status() {
    // The stand-in ASF is empty: each job fails when its character is read (the Vulkan
    // context is made first, so this runs on the validated device too).
    let path = manifest(
        "failed",
        &format!(
            "{GOOD_JOB}\n[[job]]\nname = \"two\"\nmesh = \"b.obj\"\nasf = \"s.asf\"\namc = \"run.amc\"\n"
        ),
    );
    let output = batch(&path, &[]);
    assert!(!output.status.success());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains("batch: 2 job(s): 0 rendered, 0 skipped (done), 2 failed"),
        "{stdout}"
    );
    assert!(
        stdout.contains("failed: 1 two: reading the skeleton (--asf):")
            && stdout.contains("s.asf:1: expected a `:root` section"),
        "{stdout}"
    );
    assert!(stderr(&output).contains("2 job(s) failed"));
    let status = batch(&path, &["--status"]);
    let status = String::from_utf8_lossy(&status.stdout);
    assert!(
        status.starts_with("2 job(s): 0 done, 0 pending, 2 failed\n"),
        "{status}"
    );
    let dir = path.parent().unwrap();
    assert!(dir.join("out/one/failed.json").is_file());
    assert!(!dir.join("out/one/done.json").exists());
    // The next run retries them, saying why.
    let again = stderr(&batch(&path, &[]));
    assert!(
        again.contains("batch: run 0 one: the last attempt failed: reading the skeleton"),
        "{again}"
    );
}

/// `up` (as `render --up`) is a character's: set in `[defaults]` or on one of a sweep's
/// characters, and recorded in `done.json`'s options only when it is not +Y (so folders done
/// before it existed stay done); a value it does not know names its line and the choices.
#[test]
fn up_is_taken_per_character_and_a_bad_axis_names_its_line() {
    use marionette::fit::orient::Up;
    let path = manifest(
        "up",
        r#"[defaults]
asf = "s.asf"
amc = "walk.amc"

[[job]]
name = "standing"
mesh = "a.obj"

[[sweep]]
characters = [{ mesh = "a.obj" }, { name = "lying", mesh = "b.obj", up = "z" }, { name = "side", mesh = "b.obj", up = "z", front = "x" }]
clips = [{ amc = "walk.amc" }]
out = "frames/{name}"
"#,
    );
    let (_, jobs, _) = marionette::batch::load(&path).unwrap();
    let ups: Vec<(&str, Up)> = jobs
        .iter()
        .map(|j| (j.name.as_str(), j.options.up))
        .collect();
    let side = Up::Z.facing(marionette::fit::orient::Axis::X).unwrap();
    assert_eq!(
        ups,
        [
            ("standing", Up::Y),
            ("a_walk_lbs", Up::Y),
            ("lying_walk_lbs", Up::Z),
            ("side_walk_lbs", side)
        ]
    );
    assert_eq!(jobs[3].options.describe()["front"], "x");
    assert!(jobs[0].options.describe().get("up").is_none());
    assert_eq!(jobs[2].options.describe()["up"], "z");

    let path = manifest(
        "bad-front",
        &format!("[defaults]\nup = \"z\"\nfront = \"-z\"\n\n{GOOD_JOB}"),
    );
    let message = stderr(&batch(&path, &["--list"]));
    assert!(
        message.contains("jobs.toml:3: front: --front -z lies along --up z"),
        "{message}"
    );
    let path = manifest("bad-up", &format!("[defaults]\nup = \"w\"\n\n{GOOD_JOB}"));
    let output = batch(&path, &["--list"]);
    assert!(!output.status.success());
    let message = stderr(&output);
    assert!(
        message.contains("jobs.toml:2: up: expected one of y, z, x, -y, -z, -x, found \"w\""),
        "{message}"
    );
}
