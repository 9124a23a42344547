//! `marionette batch` on the six-job acceptance manifest (sveta × 3 clips × 2 skinnings): the
//! same bytes in one process, in three shard processes and split by frames; a shard killed
//! with SIGKILL mid-job and rerun redoes only that job; done.json's hashes are `sha256sum`'s.
//! Every run is under the validation layer (any message fails it).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use common::batch::{
    SIX_JOBS, SIX_JOBS_FRAMES, assert_same_frames, batch_command, run_batch, scratch, six_jobs,
};

/// The six jobs rendered by one `marionette batch`, once per test binary: what every other
/// way of running them is compared with.
fn one_process(data: &Path) -> &'static Path {
    static OUT: OnceLock<PathBuf> = OnceLock::new();
    OUT.get_or_init(|| {
        let dir = scratch("one-process");
        let manifest = dir.join("jobs.toml");
        std::fs::write(&manifest, six_jobs(data, "out", "")).unwrap();
        run_batch(&manifest, &[]);
        dir.join("out")
    })
}

fn write_manifest(test: &str, data: &Path, extra: &str) -> PathBuf {
    let dir = scratch(test);
    let manifest = dir.join("jobs.toml");
    std::fs::write(&manifest, six_jobs(data, "out", extra)).unwrap();
    manifest
}

/// Starts one process per shard of `count`, all at once, and waits for each to succeed.
fn run_shards_at_once(manifest: &Path, count: usize) -> Vec<String> {
    let children: Vec<Child> = (0..count)
        .map(|k| {
            batch_command(manifest, &["--shard", &format!("{k}/{count}")])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("start marionette")
        })
        .collect();
    children
        .into_iter()
        .enumerate()
        .map(|(k, child)| {
            let output = child.wait_with_output().unwrap();
            let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
            assert!(
                output.status.success(),
                "shard {k}/{count} failed:\n{stderr}"
            );
            stderr
        })
        .collect()
}

#[test]
fn six_jobs_give_the_same_bytes_in_one_process_and_in_three_shards() {
    let data = require_shared_data!();
    let reference = one_process(&data);
    let manifest = write_manifest("three-shards", &data, "");
    let logs = run_shards_at_once(&manifest, 3);
    for (k, log) in logs.iter().enumerate() {
        // Shard k of 3 holds jobs k and k + 3.
        assert!(
            log.contains(&format!("batch: 2 of 6 job(s) for shard {k}/3")),
            "{log}"
        );
        assert!(
            log.contains(&format!("batch: run {k} {}: not rendered yet", SIX_JOBS[k])),
            "{log}"
        );
        assert!(
            log.contains(&format!("batch: run {} {}:", k + 3, SIX_JOBS[k + 3])),
            "{log}"
        );
    }
    assert_same_frames(
        reference,
        &manifest.parent().unwrap().join("out"),
        "--shard K/3",
    );
}

#[test]
fn jobs_split_by_frames_give_the_frames_of_the_whole_jobs() {
    let data = require_shared_data!();
    let reference = one_process(&data);
    // 8 frames in parts of 3: 0..3, 3..6, 6..8, so 18 units; two shards run parts of one job
    // into one folder at the same time.
    let manifest = write_manifest("split", &data, "frames_per_task = 3");
    let list = run_batch(&manifest, &["--list"]);
    let list = String::from_utf8_lossy(&list.stdout);
    assert_eq!(list.lines().count(), 18, "{list}");
    assert!(
        list.contains("   17  sveta_09_06_dqs[6..8]  output frames 6..8 of 8"),
        "{list}"
    );
    run_shards_at_once(&manifest, 2);
    let out = manifest.parent().unwrap().join("out");
    assert_same_frames(reference, &out, "frames_per_task = 3");
    let records: Vec<String> = std::fs::read_dir(out.join(SIX_JOBS[0]))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("done"))
        .collect();
    assert_eq!(records.len(), 3, "one record per part: {records:?}");
}

#[test]
fn done_json_holds_the_hashes_sha256sum_gives() {
    let data = require_shared_data!();
    let reference = one_process(&data);
    let Ok(probe) = std::process::Command::new("sha256sum")
        .arg("--version")
        .output()
    else {
        common::note("sha256sum not found: done.json's hashes not checked against it");
        return;
    };
    assert!(probe.status.success());
    for job in SIX_JOBS {
        let dir = reference.join(job);
        let record: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("done.json")).unwrap()).unwrap();
        assert_eq!(record["job"], job);
        assert_eq!(record["frame_count"], SIX_JOBS_FRAMES);
        let files = record["frame_files"].as_array().unwrap();
        assert_eq!(files.len(), SIX_JOBS_FRAMES);
        for file in files {
            let name = file["file"].as_str().unwrap();
            let output = std::process::Command::new("sha256sum")
                .arg(dir.join(name))
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&output.stdout);
            let theirs = text.split_whitespace().next().unwrap();
            assert_eq!(file["sha256"].as_str().unwrap(), theirs, "{job}/{name}");
        }
        for input in record["inputs"].as_array().unwrap() {
            let output = std::process::Command::new("sha256sum")
                .arg(input["path"].as_str().unwrap())
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&output.stdout);
            assert_eq!(
                input["sha256"].as_str().unwrap(),
                text.split_whitespace().next().unwrap()
            );
        }
    }
}

/// Waits until `ready` holds, at most two minutes.
fn wait_for(what: &str, ready: impl Fn() -> bool) {
    let started = Instant::now();
    while !ready() {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn has_frames(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries
            .flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with("frame_"))
    })
}

#[test]
fn a_shard_killed_mid_job_is_rerun_and_redoes_only_that_job() {
    let data = require_shared_data!();
    let reference = one_process(&data);
    let manifest = write_manifest("resume", &data, "");
    let out = manifest.parent().unwrap().join("out");
    // Shard 0/3 runs jobs 0 and 3: kill it once job 0 is done and job 3 has frames on disk.
    let (first, killed) = (SIX_JOBS[0], SIX_JOBS[3]);
    let mut child = batch_command(&manifest, &["--shard", "0/3"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for("job 3's first frame", || {
        out.join(first).join("done.json").is_file() && has_frames(&out.join(killed))
    });
    child.kill().expect("SIGKILL");
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert!(
        !out.join(killed).join("done.json").exists(),
        "the kill came after job 3 finished: the test needs it mid-job"
    );

    let status = run_batch(&manifest, &["--status"]);
    let status = String::from_utf8_lossy(&status.stdout);
    assert!(
        status.starts_with("6 job(s): 1 done, 5 pending, 0 failed"),
        "{status}"
    );

    let rerun = run_batch(&manifest, &["--shard", "0/3"]);
    let log = String::from_utf8_lossy(&rerun.stderr);
    assert!(
        log.contains(&format!("batch: skip 0 {first}: done.json matches")),
        "{log}"
    );
    assert!(
        log.contains(&format!("batch: run 3 {killed}: not rendered yet")),
        "{log}"
    );
    assert!(!log.contains("batch: run 0"), "{log}");
    common::note(&format!(
        "resume: after SIGKILL of shard 0/3 during job 3 ({killed}), the rerun skipped job 0 and redid job 3"
    ));
    run_shards_at_once(&manifest, 3);
    assert_same_frames(reference, &out, "killed and rerun");
    for job in SIX_JOBS {
        let leftovers: Vec<String> = std::fs::read_dir(out.join(job))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect();
        assert!(leftovers.is_empty(), "{job}: {leftovers:?}");
    }

    // A frame changed on disk no longer matches its record: only its job is redone.
    let damaged = out.join(SIX_JOBS[1]).join("frame_00003.png");
    std::fs::write(&damaged, b"not a png").unwrap();
    let status = run_batch(&manifest, &["--status"]);
    let status = String::from_utf8_lossy(&status.stdout);
    assert!(
        status.contains(&format!(
            "pending     1 {}: frame_00003.png differs from its hash in done.json",
            SIX_JOBS[1]
        )),
        "{status}"
    );
    let rerun = run_batch(&manifest, &[]);
    let log = String::from_utf8_lossy(&rerun.stderr);
    assert_eq!(log.matches("batch: run ").count(), 1, "{log}");
    assert_eq!(log.matches("batch: skip ").count(), 5, "{log}");
    assert_same_frames(reference, &out, "repaired");
}

#[test]
fn a_batch_job_writes_the_bytes_render_writes_with_the_same_flags() {
    let data = require_shared_data!();
    let reference = one_process(&data);
    let out = scratch("render").join("out");
    let rig = data.join("pinocchio/cmu02_nothumbs");
    // Job 3 of the manifest, as render flags.
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
        .arg("render")
        .arg("--mesh")
        .arg(data.join("mesh/sveta.obj"))
        .arg("--rig")
        .arg(rig.join("skeleton.out"))
        .arg("--weights")
        .arg(rig.join("attachment.out"))
        .arg("--asf")
        .arg(data.join("mocap/07.asf"))
        .arg("--amc")
        .arg(data.join("mocap/07_05.amc"))
        .args(["--frames", "0..32", "--size", "96x96", "--camera", "fixed"])
        .args(["--skinning", "dqs", "--quiet", "--out"])
        .arg(&out)
        .env("MARIONETTE_VALIDATION", "1")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for i in 0..SIX_JOBS_FRAMES {
        let name = format!("frame_{i:05}.png");
        let ours = std::fs::read(reference.join(SIX_JOBS[3]).join(&name)).unwrap();
        let render = std::fs::read(out.join(&name)).unwrap();
        assert!(ours == render, "{name} differs from render's");
    }
}
