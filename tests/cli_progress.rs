//! What a long command shows while it works (README, "Progress"): on a terminal an `indicatif`
//! bar with frames done, rate and time left, cleared before the summary; piped (a log, CI)
//! no bar and no carriage return, only the summary line; `--quiet` nothing of either. The
//! terminal is a real pty, from util-linux's `script`; src/progress.rs tests the bar's
//! contents on an in-memory terminal.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const MARIONETTE: &str = env!("CARGO_BIN_EXE_marionette");

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// `demo` for a few small frames into `out`, with `extra` flags.
fn demo_args(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = ["demo", "--frames", "6", "--size", "64x48", "--validate"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.push("--out".into());
    args.push(out.display().to_string());
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

fn summary_lines(text: &str) -> usize {
    text.lines().filter(|l| l.contains(" frames in ")).count()
}

/// stdout and stderr of `demo`, both piped.
fn piped(out: &Path, extra: &[&str]) -> (String, String) {
    let output = Command::new(MARIONETTE)
        .args(demo_args(out, extra))
        .stdin(Stdio::null())
        .output()
        .expect("run marionette demo");
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    (stdout, stderr)
}

/// What a terminal shows of `demo` run on a pty (stdout and stderr both on it), or `None`
/// when `script` is not installed.
fn on_a_terminal(out: &Path, extra: &[&str]) -> Option<String> {
    let screen = run_on_a_terminal(&demo_args(out, extra))?;
    assert!(screen.contains("validation: 0 message(s)"), "{screen}");
    Some(screen)
}

/// What a terminal shows of `marionette ARGS` run on a pty, or `None` without `script`.
fn run_on_a_terminal(args: &[String]) -> Option<String> {
    // `script` runs its command through `sh -c`: every argument is quoted for it.
    let command = std::iter::once(MARIONETTE.to_string())
        .chain(args.iter().cloned())
        .map(|a| format!("'{}'", a.replace('\'', r"'\''")))
        .collect::<Vec<_>>()
        .join(" ");
    // A terminal that can erase a line: with TERM unset or `dumb` (some CI runners) indicatif
    // draws nothing, as it should there.
    let output = match Command::new("script")
        .args(["-qec", &command, "/dev/null"])
        .env("TERM", "xterm")
        .stdin(Stdio::null())
        .output()
    {
        Ok(output) => output,
        Err(e) => {
            eprintln!("SKIPPED the terminal half: no `script` (util-linux) to make a pty: {e}");
            return None;
        }
    };
    let screen = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(output.status.success(), "{screen}");
    Some(screen)
}

#[test]
fn piped_output_has_no_bar_and_one_summary_line() {
    let out = scratch("progress_piped");
    let (stdout, stderr) = piped(&out, &[]);
    for (name, text) in [("stdout", &stdout), ("stderr", &stderr)] {
        assert!(
            !text.contains('\r'),
            "a carriage return in {name}: {text:?}"
        );
        assert!(
            !text.contains('\x1b'),
            "a terminal escape in {name}: {text:?}"
        );
        assert!(!text.contains("frames  "), "a bar in {name}: {text:?}");
    }
    assert_eq!(summary_lines(&stdout), 1, "{stdout}");
    assert!(stdout.contains("6 frames in "), "{stdout}");
}

#[test]
fn quiet_piped_output_has_neither_bar_nor_summary() {
    let out = scratch("progress_quiet_piped");
    let (stdout, stderr) = piped(&out, &["--quiet"]);
    assert!(
        !stderr.contains('\r') && !stdout.contains('\r'),
        "{stderr:?} {stdout:?}"
    );
    assert_eq!(summary_lines(&stdout), 0, "{stdout}");
}

#[test]
fn a_terminal_gets_a_bar_that_is_cleared_before_the_summary() {
    let out = scratch("progress_terminal");
    let Some(screen) = on_a_terminal(&out, &[]) else {
        return;
    };
    // The bar: done/total, the rate and the time left, redrawn in place.
    assert!(screen.contains("/6 frames  "), "no bar: {screen:?}");
    assert!(screen.contains("/s  "), "no rate: {screen:?}");
    assert!(screen.contains(" left"), "no time left: {screen:?}");
    // Cleared (carriage return, erase line) before the summary, which stands on its own line.
    let summary = screen.find("6 frames in ").expect("the summary line");
    let cleared = screen[..summary]
        .rfind("\r\x1b[2K")
        .expect("the bar cleared");
    assert_eq!(cleared + "\r\x1b[2K".len(), summary, "{screen:?}");
    assert_eq!(summary_lines(&screen), 1, "{screen}");
}

#[test]
fn quiet_on_a_terminal_draws_no_bar() {
    let out = scratch("progress_quiet_terminal");
    let Some(screen) = on_a_terminal(&out, &["--quiet"]) else {
        return;
    };
    assert!(
        !screen.contains("frames  "),
        "a bar under --quiet: {screen:?}"
    );
    assert!(
        !screen.contains('\x1b'),
        "a terminal escape under --quiet: {screen:?}"
    );
    assert_eq!(summary_lines(&screen), 0, "{screen}");
}

/// `rig` on the demo's exported mesh and skeleton: its stage lines either way, and on a
/// terminal a spinner naming the stage under way, cleared before the closing lines.
#[test]
fn rig_spins_on_a_terminal_and_only_logs_when_piped() {
    let dir = scratch("progress_rig");
    let export = dir.join("export");
    let made = Command::new(MARIONETTE)
        .args([
            "demo", "--frames", "1", "--size", "32x32", "--quiet", "--out",
        ])
        .arg(dir.join("frames"))
        .arg("--export")
        .arg(&export)
        .output()
        .expect("run marionette demo --export");
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let rig = |out: &str| -> Vec<String> {
        [
            "rig".to_string(),
            "--mesh".into(),
            export.join("demo.obj").display().to_string(),
            "--asf".into(),
            export.join("demo.asf").display().to_string(),
            "--out".into(),
            dir.join(out).display().to_string(),
        ]
        .to_vec()
    };

    let output = Command::new(MARIONETTE)
        .args(rig("piped"))
        .stdin(Stdio::null())
        .output()
        .expect("run marionette rig");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        !stderr.contains('\r') && !stderr.contains('\x1b'),
        "{stderr:?}"
    );
    assert!(
        !stderr.contains("rig ["),
        "a spinner when piped: {stderr:?}"
    );
    assert_eq!(
        stderr
            .lines()
            .filter(|l| l.starts_with("rig: fitted "))
            .count(),
        1
    );

    let Some(screen) = run_on_a_terminal(&rig("terminal")) else {
        return;
    };
    assert!(screen.contains("rig [0/5]"), "no spinner: {screen:?}");
    assert!(
        screen.contains("embedding search"),
        "no stage named: {screen:?}"
    );
    let summary = screen.find("rig: fitted ").expect("the summary line");
    assert!(screen[..summary].ends_with("\r\x1b[2K"), "{screen:?}");
}
