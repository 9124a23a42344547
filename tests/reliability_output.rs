//! How runs end: signals, interruption with a GIF, stale partial files, two runs into one
//! folder, and outputs that would overwrite an input (README, "Signals"; docs/formats.md,
//! "Output files").

mod common;

use std::path::{Path, PathBuf};

use marionette::character::CharacterSpec;
use marionette::files::FolderLock;
use marionette::rig::{Retarget, RootMotion};

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch"))
        .join(format!("reliability-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn spec(data: &Path) -> CharacterSpec {
    CharacterSpec::shared_walk(data, Retarget::Seed, RootMotion::Full)
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Starts a full-clip render into `dir` (with `extra` flags), waits for its fourth frame, sends
/// `signal`, and returns the exit code and stderr.
fn interrupt_render(
    data: &Path,
    dir: &Path,
    extra: &[&str],
    signal: &str,
) -> (Option<i32>, String) {
    let child = common::render_command(&spec(data))
        // 512x512 keeps the run long enough (about 3 s) for the signal to land mid-way.
        .args(["--size", "512x512", "--quiet"])
        .args(extra)
        .arg("--out")
        .arg(dir)
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("spawn render");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while !dir.join("frame_00003.png").exists() {
        assert!(
            std::time::Instant::now() < deadline,
            "render made no frames"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let status = std::process::Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let output = child.wait_with_output().expect("wait");
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// Asserts that `dir` holds only complete frames, and returns how many.
fn assert_only_complete_frames(dir: &Path) -> usize {
    let names = names_in(dir);
    for name in &names {
        assert!(
            name.starts_with("frame_") && name.ends_with(".png"),
            "only frames remain, found {name}"
        );
        image::open(dir.join(name)).unwrap_or_else(|e| panic!("{name} is a complete PNG: {e}"));
    }
    names.len()
}

#[test]
fn ctrl_c_sigterm_and_sighup_each_stop_a_render_cleanly() {
    let data = require_shared_data!("ctrl_c_sigterm_and_sighup_each_stop_a_render_cleanly");
    for signal in ["INT", "TERM", "HUP"] {
        let dir = scratch(&format!("sig{signal}"));
        let (code, stderr) = interrupt_render(&data, &dir, &[], signal);
        // Killed by the signal, the process would have no exit code and print nothing.
        assert_eq!(code, Some(1), "SIG{signal}: exit status 1: {stderr}");
        assert!(
            stderr.contains("interrupted:") && stderr.contains("no partial file was left behind"),
            "SIG{signal}: the Ctrl-C message: {stderr}"
        );
        let count = assert_only_complete_frames(&dir);
        // The clip has 86 output frames; the signal came after the fourth.
        assert!(
            (4..86).contains(&count),
            "SIG{signal}: stopped part-way ({count} frames)"
        );
    }
}

#[test]
fn an_interrupted_render_does_not_publish_its_gif_and_says_so() {
    let data = require_shared_data!("an_interrupted_render_does_not_publish_its_gif_and_says_so");
    let dir = scratch("gif-interrupt");
    let gif_dir = scratch("gif-interrupt-gif");
    let gif = gif_dir.join("walk.gif");
    let (code, stderr) = interrupt_render(
        &data,
        &dir,
        &["--gif", gif.to_str().expect("utf-8 path")],
        "INT",
    );
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("{} was not written", gif.display())),
        "the message names the GIF it did not write: {stderr}"
    );
    assert_eq!(
        names_in(&gif_dir),
        Vec::<String>::new(),
        "no GIF, no partial"
    );
    assert_only_complete_frames(&dir);
}

#[test]
fn a_render_removes_partial_files_a_killed_run_left_and_says_so() {
    let data = require_shared_data!("a_render_removes_partial_files_a_killed_run_left_and_says_so");
    let dir = scratch("stale");
    // What SIGKILL leaves: the older pid-less form, and one whose writer (pid 4294967295, beyond
    // any Linux pid) is gone. A file of someone else's is not ours to remove.
    for name in [
        ".frame_00007.png.partial",
        ".frame_00008.png.4294967295.partial",
        ".walk.gif.4294967295.partial",
        "notes.txt",
    ] {
        std::fs::write(dir.join(name), b"half").expect("write");
    }
    let output = common::render_command(&spec(&data))
        .args(["--frames", "1..9", "--size", "64x64", "--quiet", "--out"])
        .arg(&dir)
        .arg("--gif")
        .arg(dir.join("walk.gif"))
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("removed 3 partial file(s)") || stderr.contains("partial file(s)"),
        "says what it removed: {stderr}"
    );
    for stale in [
        ".frame_00007.png.partial",
        ".frame_00008.png.4294967295.partial",
        ".walk.gif.4294967295.partial",
    ] {
        assert!(stderr.contains(stale), "names {stale}: {stderr}");
    }
    // 1..9 at 120 -> 30 fps: source frames 1 and 5, two output frames.
    assert_eq!(
        names_in(&dir),
        vec![
            "frame_00000.png",
            "frame_00001.png",
            "notes.txt",
            "walk.gif"
        ]
    );
}

#[test]
fn a_second_run_into_a_locked_folder_is_refused_with_the_owner_pid() {
    let data =
        require_shared_data!("a_second_run_into_a_locked_folder_is_refused_with_the_owner_pid");
    let dir = scratch("locked");
    // This test process holds the lock, as a first run would.
    let lock = FolderLock::acquire(&dir).expect("lock");
    let output = common::render_command(&spec(&data))
        .args(["--frames", "1..9", "--size", "64x64", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    let expected = format!(
        "{} is in use by another marionette run (pid {})",
        dir.display(),
        std::process::id()
    );
    assert!(
        stderr.contains(&expected),
        "expected {expected:?} in: {stderr}"
    );
    assert_eq!(names_in(&dir), vec![".marionette.lock"], "nothing written");
    drop(lock);
    assert_eq!(names_in(&dir), Vec::<String>::new());
}

#[test]
fn two_renders_into_one_folder_never_both_write() {
    let data = require_shared_data!("two_renders_into_one_folder_never_both_write");
    let dir = scratch("two-runs");
    let run = || {
        common::render_command(&spec(&data))
            .args(["--frames", "1..81", "--size", "128x128", "--quiet", "--out"])
            .arg(&dir)
            .stderr(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .spawn()
            .expect("spawn")
    };
    let (a, b) = (run(), run());
    let (a, b) = (
        a.wait_with_output().expect("a"),
        b.wait_with_output().expect("b"),
    );
    let failures: Vec<String> = [&a, &b]
        .iter()
        .filter(|o| !o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stderr).into_owned())
        .collect();
    // Either one ran after the other (both succeed) or the second was refused clearly.
    for stderr in &failures {
        assert!(
            stderr.contains("is in use by another marionette run (pid "),
            "a clear refusal: {stderr}"
        );
    }
    assert!(failures.len() < 2, "one of them ran: {failures:?}");
    // 1..81 at 120 -> 30 fps: 20 output frames, all complete.
    let names = names_in(&dir);
    assert_eq!(names.len(), 20, "{names:?}");
    assert_only_complete_frames(&dir);
}

fn marionette(args: &[&std::ffi::OsStr]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
        .args(args)
        // Every refusal below comes before any GPU work: no driver is needed.
        .env("VK_DRIVER_FILES", "/nonexistent")
        .env("VK_ICD_FILENAMES", "/nonexistent")
        .output()
        .expect("run")
}

fn character_flags(spec: &CharacterSpec) -> Vec<std::ffi::OsString> {
    let mut flags = Vec::new();
    for (flag, path) in [
        ("--mesh", &spec.mesh),
        ("--weights", &spec.weights),
        ("--rig", &spec.rig),
        ("--asf", &spec.asf),
        ("--amc", &spec.amc),
    ] {
        flags.push(flag.into());
        flags.push(path.into());
    }
    flags
}

fn refused(args: Vec<std::ffi::OsString>, expected: &str) {
    let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
    let output = marionette(&args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(expected),
        "expected {expected:?} in: {stderr}"
    );
}

#[test]
fn a_gif_named_like_a_frame_is_refused_before_any_work() {
    let data = require_shared_data!("a_gif_named_like_a_frame_is_refused_before_any_work");
    let dir = scratch("gif-frame");
    let mut args: Vec<std::ffi::OsString> = vec!["render".into()];
    args.extend(character_flags(&spec(&data)));
    args.extend(["--out".into(), dir.clone().into_os_string()]);
    args.extend(["--gif".into(), dir.join("frame_00001.png").into_os_string()]);
    refused(args, "that is the path of one of the frames");
}

#[test]
fn skin_and_weights_refuse_to_overwrite_an_input() {
    let data = require_shared_data!("skin_and_weights_refuse_to_overwrite_an_input");
    let spec = spec(&data);
    let before = std::fs::metadata(&spec.mesh).expect("mesh").len();
    let mut skin: Vec<std::ffi::OsString> = vec!["skin".into()];
    skin.extend(character_flags(&spec));
    skin.extend([
        "--frame".into(),
        "1".into(),
        "--out".into(),
        spec.mesh.clone().into(),
    ]);
    refused(skin, "that is an input file");
    let weights: Vec<std::ffi::OsString> = vec![
        "weights".into(),
        "--mesh".into(),
        spec.mesh.clone().into(),
        "--rig".into(),
        spec.rig.clone().into(),
        "--out".into(),
        spec.rig.clone().into(),
    ];
    refused(weights, "that is an input file");
    assert_eq!(std::fs::metadata(&spec.mesh).expect("mesh").len(), before);
}

#[test]
fn an_out_that_is_a_file_is_called_a_file() {
    let data = require_shared_data!("an_out_that_is_a_file_is_called_a_file");
    let dir = scratch("out-file");
    let file = dir.join("walk");
    std::fs::write(&file, b"not a folder").expect("write");
    let output = common::render_command(&spec(&data))
        .args(["--frames", "1..9", "--size", "64x64", "--quiet", "--out"])
        .arg(&file)
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("is a file, not a folder"), "{stderr}");
    assert!(!stderr.contains("os error 17"), "{stderr}");
}

#[test]
fn skin_creates_its_output_folder_like_render() {
    let data = require_shared_data!("skin_creates_its_output_folder_like_render");
    let dir = scratch("skin-folder");
    let out = dir.join("new/posed.obj");
    let mut args: Vec<std::ffi::OsString> = vec!["skin".into()];
    args.extend(character_flags(&spec(&data)));
    args.extend([
        "--frame".into(),
        "1".into(),
        "--out".into(),
        out.clone().into(),
    ]);
    let args: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
    let output = marionette(&args);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(out.is_file());
    assert_eq!(
        names_in(&dir.join("new")),
        vec!["posed.obj"],
        "no partial left"
    );
}

#[test]
fn after_sigkill_the_next_run_leaves_only_frames() {
    let data = require_shared_data!("after_sigkill_the_next_run_leaves_only_frames");
    let dir = scratch("sigkill");
    let (code, _) = interrupt_render(&data, &dir, &[], "KILL");
    assert_eq!(code, None, "SIGKILL cannot be caught");
    // Whatever it left (a partial frame, the unlocked lock file) never looks like a frame.
    for name in names_in(&dir) {
        let frame = name.starts_with("frame_") && name.ends_with(".png");
        assert!(frame || name.starts_with('.'), "{name}");
    }
    let output = common::render_command(&spec(&data))
        .args(["--frames", "1..9", "--size", "64x64", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .expect("run");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    // 1..9 at 120 -> 30 fps: two frames; the killed run's frames and partials are gone.
    assert_eq!(names_in(&dir), vec!["frame_00000.png", "frame_00001.png"]);
}
