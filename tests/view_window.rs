//! `marionette view` under Xvfb: the window shows `render`'s pixels (read back from the
//! swapchain image), survives resizes, answers keys, and reports no validation message, plain
//! or with synchronization validation (docs/viewer.md, "Tests").
//!
//! Each test starts its own Xvfb server on a free display number and kills it at the end.
//! Xvfb does not pace presentation, so nothing here is timed: the tests wait for the viewer's
//! own lines on stdout ("key ...", "screenshot ..."). xdotool's `key --window` does not reach
//! winit; the window is focused first and the keys are then sent to the focus.
// The window is the `window` feature (on by default; docs/architecture.md, "Build").
#![cfg(feature = "window")]

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

use common::reference::{Tolerance, within_tolerance};

const BIN: &str = env!("CARGO_BIN_EXE_marionette");
/// Generous: every frame runs under the validation layer on a CPU driver.
const WAIT: Duration = Duration::from_secs(120);

/// A private X server; killed on drop.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        for tool in ["Xvfb", "xdotool"] {
            let found = Command::new("sh")
                .arg("-c")
                .arg(format!("command -v {tool}"))
                .output()
                .is_ok_and(|o| o.status.success());
            assert!(
                found,
                "{tool} is not installed (`make deps` installs xvfb and xdotool)"
            );
        }
        // A display number no other server holds: its lock file and socket are absent. The
        // tests of this file run in parallel threads of one process, so the choice and the
        // start are serialised, and a server only counts as ours once its lock file names it
        // (otherwise a second server that failed to start would see the first one's socket).
        static CHOOSING: std::sync::Mutex<()> = std::sync::Mutex::new(());
        let _choosing = CHOOSING.lock().unwrap_or_else(|p| p.into_inner());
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
                let owner = std::fs::read_to_string(format!("/tmp/.X{n}-lock"))
                    .ok()
                    .and_then(|pid| pid.trim().parse::<u32>().ok());
                if owner == Some(server.child.id())
                    && Path::new(&format!("/tmp/.X11-unix/X{n}")).exists()
                {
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

    fn xdotool(&self, args: &[&str]) -> String {
        let out = self
            .command("xdotool")
            .args(args)
            .output()
            .expect("xdotool");
        assert!(
            out.status.success(),
            "xdotool {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).trim().to_string()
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
    let (within, beyond) = within_tolerance(&presented, &offscreen, tolerance);
    assert!(
        within,
        "{beyond} pixels differ by more than {}",
        tolerance.channel
    );
}

#[test]
fn a_gltf_character_plays_its_clip_in_the_window() {
    let data = require_shared_data!();
    let cesium = data.join("gltf/CesiumMan_with_light.glb");
    let xvfb = Xvfb::start();
    let dir = out_dir("gltf");
    let (first, later) = (dir.join("shot_00.png"), dir.join("shot_15.png"));
    // Presented frame K shows output frame K of the clip at 30 fps (0.5 s for K = 15).
    let view = xvfb
        .command(BIN)
        .args(["view", "-v"])
        .arg("--gltf")
        .arg(&cesium)
        .args(["--size", "160x120", "--present-frames", "16", "--no-hud"])
        .arg("--screenshot-at")
        .arg(format!("0={}", first.display()))
        .arg("--screenshot-at")
        .arg(format!("15={}", later.display()))
        .args(["--validate", "--screenshot-dir"])
        .arg(&dir)
        .output()
        .expect("run view");
    let stdout = String::from_utf8_lossy(&view.stdout);
    let stderr = String::from_utf8_lossy(&view.stderr);
    assert!(view.status.success(), "view failed:\n{stdout}\n{stderr}");
    assert!(stdout.contains("view: 16 frames"), "{stdout}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    // -v times the base-colour texture (its JPEG, 1024x1024, and the mip chain to 1x1).
    assert!(
        stderr.contains("texture: Image_0 (1024x1024): decoded in")
            && stderr.contains("uploaded with 11 mip levels in"),
        "{stderr}"
    );
    let render = Command::new(BIN)
        .arg("render")
        .arg("--gltf")
        .arg(&cesium)
        .args(["--size", "160x120", "--frames", "0..16", "--quiet", "--out"])
        .arg(dir.join("render"))
        .output()
        .expect("run render");
    assert!(
        render.status.success(),
        "{}",
        String::from_utf8_lossy(&render.stderr)
    );
    let (shot_0, shot_15) = (load(&first), load(&later));
    assert_eq!(shot_15.dimensions(), (160, 120));
    // Not empty: the character, the ground and the clear colour make many colours, and the clip
    // plays (frame 15 is not frame 0).
    let colours: std::collections::HashSet<[u8; 4]> = shot_15.pixels().map(|p| p.0).collect();
    assert!(colours.len() > 50, "{} colours only", colours.len());
    assert!(shot_0 != shot_15, "frames 0 and 15 of the walk must differ");
    // The window shows `render --gltf`'s frame.
    let tolerance = Tolerance::default();
    let (within, beyond) = within_tolerance(
        &shot_15,
        &load(&dir.join("render/frame_00015.png")),
        tolerance,
    );
    assert!(within, "{beyond} pixels differ from render's frame 15");
}

/// The viewer's stdout, line by line, as it comes.
fn lines_of(child: &mut Child) -> Receiver<String> {
    let stdout = child.stdout.take().expect("piped stdout");
    let (send, receive) = channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if send.send(line).is_err() {
                break;
            }
        }
    });
    receive
}

/// Waits for the next line that starts with `prefix`.
fn expect_line(lines: &Receiver<String>, prefix: &str) -> String {
    loop {
        match lines.recv_timeout(WAIT) {
            Ok(line) if line.starts_with(prefix) => return line,
            Ok(_) => continue,
            Err(e) => panic!("no line starting with {prefix:?} from the viewer: {e}"),
        }
    }
}

struct Session<'a> {
    xvfb: &'a Xvfb,
    lines: Receiver<String>,
}

impl Session<'_> {
    /// Presses `key` and waits for the viewer to report the action.
    fn key(&self, key: &str, action: &str) -> String {
        self.xvfb.xdotool(&["key", key]);
        expect_line(&self.lines, &format!("key {action}:"))
    }

    /// P, and the saved image with its line.
    fn shot(&self) -> (image::RgbaImage, String) {
        self.xvfb.xdotool(&["key", "p"]);
        let line = expect_line(&self.lines, "screenshot ");
        let path = line.split_whitespace().nth(1).expect("a path").to_string();
        (load(Path::new(&path)), line)
    }
}

#[test]
fn resizes_and_keys_under_synchronization_validation() {
    let xvfb = Xvfb::start();
    let dir = out_dir("keys");
    let mut child = xvfb
        .command(BIN)
        .args(["view", "--size", "200x150", "--no-hud", "--validate-sync"])
        .arg("--screenshot-dir")
        .arg(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start view");
    let lines = lines_of(&mut child);
    let wid = xvfb.xdotool(&["search", "--sync", "--name", "marionette view"]);
    let wid = wid.lines().next().expect("a window id").to_string();
    xvfb.xdotool(&["windowfocus", "--sync", &wid]);
    let s = Session { xvfb: &xvfb, lines };

    // Space pauses: two screenshots some frames apart are equal.
    assert!(s.key("space", "PlayPause").contains("paused true"));
    let (a, _) = s.shot();
    let (b, _) = s.shot();
    assert_eq!(a.dimensions(), (200, 150));
    assert!(a == b, "paused, two screenshots must be equal");

    // V, S change the image; U keeps it and names another strategy; D changes it.
    s.key("v", "CycleView");
    let (viewed, _) = s.shot();
    assert!(viewed != b, "V (dominant view) must change the image");
    s.key("s", "CycleOverlay");
    let (overlaid, before_u) = s.shot();
    assert!(
        overlaid != viewed,
        "S (skeleton overlay) must change the image"
    );
    let line = s.key("u", "CycleUpload");
    let (uploaded, after_u) = s.shot();
    let upload = |l: &str| {
        l.split_whitespace()
            .skip_while(|w| *w != "upload")
            .nth(1)
            .unwrap_or_default()
            .to_string()
    };
    assert_ne!(upload(&before_u), upload(&after_u), "{line}");
    assert!(uploaded == overlaid, "U must keep the image byte-identical");
    s.key("d", "ToggleSkinning");
    let (dqs, _) = s.shot();
    assert!(dqs != uploaded, "D (DQS) must change the image");

    // Three resizes: each next screenshot has the new size.
    for (w, h) in [(240, 180), (130, 170), (320, 200)] {
        xvfb.xdotool(&["windowsize", "--sync", &wid, &w.to_string(), &h.to_string()]);
        let (resized, line) = s.shot();
        assert_eq!(resized.dimensions(), (w, h), "{line}");
    }

    xvfb.xdotool(&["key", "Escape"]);
    let summary = expect_line(&s.lines, "view:");
    let words: Vec<&str> = summary.split_whitespace().collect();
    let at = words
        .iter()
        .position(|w| w.starts_with("swapchain(s)"))
        .unwrap_or_else(|| panic!("no swapchain count in {summary:?}"));
    let swapchains: usize = words[at - 1].parse().expect("a count");
    assert!(
        swapchains >= 4,
        "one swapchain and one per resize: {summary}"
    );
    let status = child.wait().expect("view exits");
    let mut stderr = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut stderr);
    }
    assert!(status.success(), "view failed: {stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
}
