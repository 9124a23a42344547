//! Viewer memory soak (`cargo bench --bench view_soak`): `marionette view` presents 20,000
//! frames of the built-in demo under Xvfb (`xvfb-run`), and resident memory must stay flat:
//! within 2 MiB between presented frame 2,000 and the last (docs/viewer.md, "Soak").
//!
//! The viewer saves a small screenshot at each sampled frame (`--screenshot-at`) and prints a
//! line when it has; on each line this program reads the viewer's VmRSS from /proc. Every
//! sample costs the same (one readback, one PNG), so a difference between samples is growth
//! of the frame loop itself: a timing series or a per-frame allocation that is never freed.
//! `MARIONETTE_SOAK_FRAMES` changes the count (at least 4,000). Exits with status 1 when the
//! memory grows; says so and exits 0 when `xvfb-run` is absent.
//!
//! The window is small (64x64) and the shadow map is off because lavapipe's cost per frame is
//! what bounds the soak's length: the 1024x1024 shadow pass costs the same at any window size
//! and took the demo to about 22 frames/s on this 2-core machine, so 20,000 frames did not
//! fit in ten minutes; without it the frame is about three times cheaper. Everything the host
//! does per frame (fence wait, HUD rewrite, acquire, record, submit, present, timing series)
//! is the same, and that is what could grow.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

const WARM_UP_FRAMES: usize = 2_000;
const ALLOWED_GROWTH_BYTES: u64 = 2 << 20;
const SAMPLES: usize = 10;

/// The `key` field of /proc/PID/status in bytes (VmRSS, RssAnon, RssFile: kB there).
fn status_bytes(pid: u32, key: &str) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// VmRSS of process `pid` in bytes: what the soak bounds.
fn rss_bytes(pid: u32) -> Option<u64> {
    status_bytes(pid, "VmRSS:")
}

/// The process named `marionette` among the descendants of `root` (xvfb-run runs it).
fn marionette_below(root: u32) -> Option<u32> {
    let mut frontier = vec![root];
    while let Some(parent) = frontier.pop() {
        for entry in std::fs::read_dir("/proc").ok()?.flatten() {
            let Some(pid) = entry
                .file_name()
                .to_str()
                .and_then(|n| n.parse::<u32>().ok())
            else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
                continue;
            };
            // pid (comm) state ppid ...: comm may hold spaces, so split after its ')'.
            let Some((head, rest)) = stat.rsplit_once(')') else {
                continue;
            };
            let ppid = rest.split_whitespace().nth(1).and_then(|p| p.parse().ok());
            if ppid == Some(parent) {
                if head.ends_with("(marionette") {
                    return Some(pid);
                }
                frontier.push(pid);
            }
        }
    }
    None
}

fn main() {
    let has_xvfb = Command::new("sh")
        .args(["-c", "command -v xvfb-run"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_xvfb {
        eprintln!("view_soak: xvfb-run not found (`make deps` installs xvfb); skipped");
        return;
    }
    let frames: usize = std::env::var("MARIONETTE_SOAK_FRAMES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(20_000)
        .max(2 * WARM_UP_FRAMES);
    let dir = std::env::temp_dir().join(format!("marionette-view-soak-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    // Sampled frames: the end of the warm-up, then evenly to the last presented frame.
    let step = (frames - 1 - WARM_UP_FRAMES) / (SAMPLES - 1);
    let sampled: Vec<usize> = (0..SAMPLES).map(|i| WARM_UP_FRAMES + i * step).collect();
    let mut view = Command::new("xvfb-run");
    view.args(["-a", env!("CARGO_BIN_EXE_marionette"), "view"])
        .args([
            "--size",
            "64x64",
            "--shadows",
            "off",
            "--present",
            "immediate",
        ])
        .args(["--present-frames", &frames.to_string()])
        .arg("--screenshot-dir")
        .arg(&dir);
    for k in &sampled {
        view.arg("--screenshot-at").arg(format!(
            "{k}={}",
            dir.join(format!("shot_{k:05}.png")).display()
        ));
    }
    let started = Instant::now();
    let mut child = view
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start xvfb-run");
    let root = child.id();
    let stdout = child.stdout.take().expect("piped stdout");
    let mut pid = None;
    let mut rss: Vec<(usize, u64)> = Vec::new();
    for line in BufReader::new(stdout).lines().map_while(Result::ok) {
        if line.starts_with("screenshot ") {
            pid = pid.or_else(|| marionette_below(root));
            let k = sampled.get(rss.len()).copied().unwrap_or(0);
            if let Some(bytes) = pid.and_then(rss_bytes) {
                rss.push((k, bytes));
                // Of it, the heap and other anonymous memory (where a leak would show) and the
                // mapped files (the binary's and the drivers' code, paged in as it first runs).
                let part = |key| pid.and_then(|p| status_bytes(p, key)).unwrap_or(0) as f64;
                println!(
                    "  frame {k:>6}: RSS {:8.2} MiB (anonymous {:.2}, files {:.2})",
                    bytes as f64 / 1048576.0,
                    part("RssAnon:") / 1048576.0,
                    part("RssFile:") / 1048576.0
                );
            }
        } else if line.starts_with("view: ") {
            println!("{line}");
        }
    }
    let status = child.wait().expect("wait for view");
    // Wall time is reported, not asserted: it says how long the soak takes on this machine.
    println!(
        "view_soak: {frames} frames asked, {} RSS samples, {:.0} s",
        rss.len(),
        started.elapsed().as_secs_f64()
    );
    let _ = std::fs::remove_dir_all(&dir);
    if !status.success() || rss.len() < 2 {
        eprintln!("view_soak: the viewer failed ({status}) or no RSS was sampled");
        std::process::exit(1);
    }
    report(&rss, Path::new(env!("CARGO_BIN_EXE_marionette")));
}

/// Prints the growth from the first sample to the largest later one, and fails past the bound.
fn report(rss: &[(usize, u64)], bin: &Path) {
    let (first_frame, first) = rss[0];
    let (peak_frame, peak) = rss
        .iter()
        .copied()
        .max_by_key(|&(_, b)| b)
        .expect("two samples");
    let (last_frame, last) = rss[rss.len() - 1];
    let growth = peak.saturating_sub(first);
    println!(
        "{}: RSS at frame {first_frame} {:.2} MiB, at frame {last_frame} {:.2} MiB, largest {:.2} MiB (frame {peak_frame}); growth {:.2} MiB (allowed {:.0} MiB)",
        bin.display(),
        first as f64 / 1048576.0,
        last as f64 / 1048576.0,
        peak as f64 / 1048576.0,
        growth as f64 / 1048576.0,
        ALLOWED_GROWTH_BYTES as f64 / 1048576.0
    );
    if growth > ALLOWED_GROWTH_BYTES {
        eprintln!("view_soak: resident memory grew");
        std::process::exit(1);
    }
}
