//! `marionette view` under Xvfb: the window shows `render`'s pixels (read back from the
//! swapchain image) with no validation message, and without a display it says what to do
//! instead (docs/viewer.md, "Test-only flags").
//!
//! Each test starts its own Xvfb server on a free display number and kills it at the end.
//! Xvfb does not pace presentation, so nothing here is timed: frames are counted.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use common::reference::Tolerance;

const BIN: &str = env!("CARGO_BIN_EXE_marionette");

/// A private X server; killed on drop.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        for tool in ["Xvfb"] {
            let found = Command::new("sh")
                .arg("-c")
                .arg(format!("command -v {tool}"))
                .output()
                .is_ok_and(|o| o.status.success());
            assert!(found, "{tool} is not installed (`make deps` installs xvfb)");
        }
        // A display number no other server holds: its lock file and socket are absent.
        let base = 70 + std::process::id() % 200;
        for n in (base..base + 100).map(|n| n % 300 + 20) {
            if Path::new(&format!("/tmp/.X{n}-lock")).exists()
                || Path::new(&format!("/tmp/.X11-unix/X{n}")).exists()
            {
                continue;
            }
            let child = Command::new("Xvfb")
                .arg(format!(":{n}"))
                .args(["-screen", "0", "1024x768x24", "-nolisten", "tcp"])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("start Xvfb");
            let mut server = Xvfb {
                child,
                display: format!(":{n}"),
            };
            for _ in 0..200 {
                if Path::new(&format!("/tmp/.X11-unix/X{n}")).exists() {
                    return server;
                }
                if let Ok(Some(_)) = server.child.try_wait() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(25));
            }
            let _ = server.child.kill();
            let _ = server.child.wait();
        }
        panic!("no free X display number for Xvfb");
    }

    fn command(&self, program: &str) -> Command {
        let mut cmd = Command::new(program);
        cmd.env("DISPLAY", &self.display);
        cmd
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn out_dir(test: &str) -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-view")).join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn load(path: &Path) -> image::RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

#[test]
fn without_a_display_view_says_to_render_or_use_xvfb() {
    let out = Command::new(BIN)
        .arg("view")
        .env_clear()
        .output()
        .expect("run marionette");
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no display"), "{stderr}");
    assert!(stderr.contains("marionette render"), "{stderr}");
    assert!(stderr.contains("xvfb-run marionette view"), "{stderr}");
}

#[test]
fn a_presented_frame_is_renders_frame() {
    let xvfb = Xvfb::start();
    let dir = out_dir("presented");
    let shot = dir.join("shot.png");
    // Presented frame 5 shows output frame 5 of the demo walk (--present-frames steps one
    // output frame per presented frame), framed as `demo` frames it.
    let view = xvfb
        .command(BIN)
        .args([
            "view",
            "--size",
            "160x120",
            "--present-frames",
            "8",
            "--no-hud",
        ])
        .arg("--screenshot-at")
        .arg(format!("5={}", shot.display()))
        .args(["--validate", "--screenshot-dir"])
        .arg(&dir)
        .output()
        .expect("run view");
    let stdout = String::from_utf8_lossy(&view.stdout);
    assert!(
        view.status.success(),
        "view failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&view.stderr)
    );
    assert!(stdout.contains("view: 8 frames"), "{stdout}");
    let render = Command::new(BIN)
        .args(["demo", "--size", "160x120", "--quiet", "--out"])
        .arg(dir.join("render"))
        .output()
        .expect("run demo");
    assert!(
        render.status.success(),
        "{}",
        String::from_utf8_lossy(&render.stderr)
    );
    let presented = load(&shot);
    let offscreen = load(&dir.join("render/frame_00005.png"));
    assert_eq!(presented.dimensions(), (160, 120));
    let differing = presented
        .pixels()
        .zip(offscreen.pixels())
        .filter(|(a, b)| a != b)
        .count();
    // The reference tolerance (2/255 per channel on at most 0.5% of the pixels) as a bound;
    // a plain copy is byte for byte, and the count is reported for the docs.
    eprintln!(
        "presented vs offscreen: {differing} of {} pixels differ",
        160 * 120
    );
    let tolerance = Tolerance::default();
    let beyond = presented
        .pixels()
        .zip(offscreen.pixels())
        .filter(|(a, b)| {
            a.0.iter()
                .zip(b.0.iter())
                .any(|(x, y)| x.abs_diff(*y) > tolerance.channel)
        })
        .count();
    assert!(
        beyond as f64 <= tolerance.pixel_budget * (160.0 * 120.0),
        "{beyond} pixels differ by more than {}",
        tolerance.channel
    );
}
