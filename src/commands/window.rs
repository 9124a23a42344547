//! The window flags and the window half that `view` and `demo --window` share
//! (docs/viewer.md).

use std::path::PathBuf;

#[cfg(feature = "window")]
use anyhow::Context as _;

use marionette::render::framing::CameraMode;
use marionette::viewer::display_available;
use marionette::viewer::state::{Look, Subject};
#[cfg(feature = "window")]
use marionette::viewer::{ViewerOptions, run_viewer};

use super::GpuArgs;
#[cfg(feature = "window")]
use super::finish_validation;

/// The window's own flags, shared with `demo --window`.
#[derive(clap::Args, Clone, Debug)]
pub struct WindowArgs {
    /// fifo waits for the display's refresh; mailbox replaces a queued image; immediate may
    /// tear. A mode the surface does not offer falls back to fifo, with a message.
    #[arg(long, value_enum, default_value = "fifo")]
    pub present: PresentArg,
    /// For tests: present N frames, then exit. Playback then moves one output frame per
    /// presented frame, so presented frame K shows output frame K (named --present-frames
    /// because `--frames A..B` is the AMC range, as for `render`).
    #[arg(long, value_name = "N")]
    pub present_frames: Option<usize>,
    /// For tests: read presented frame K back from its swapchain image and save it (repeatable).
    #[arg(long, value_name = "K=PATH.png", value_parser = parse_screenshot)]
    pub screenshot_at: Vec<(usize, PathBuf)>,
    /// Where P saves view_NNNNN.png.
    #[arg(long, value_name = "DIR", default_value = "out/view")]
    pub screenshot_dir: PathBuf,
    /// Leave out the HUD's text (frame, timings, strategy); the legend and panel labels stay,
    /// as `render` draws them.
    #[arg(long)]
    pub no_hud: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PresentArg {
    #[default]
    Fifo,
    Mailbox,
    Immediate,
}

/// Parses `K=path.png`.
fn parse_screenshot(text: &str) -> Result<(usize, PathBuf), String> {
    let (k, path) = text
        .split_once('=')
        .ok_or_else(|| format!("expected K=PATH.png such as 10=shot.png, found {text:?}"))?;
    let k = k
        .trim()
        .parse::<usize>()
        .map_err(|_| format!("expected a frame number before '=', found {k:?}"))?;
    if path.is_empty() {
        return Err(format!("expected a path after '=', found {text:?}"));
    }
    Ok((k, PathBuf::from(path)))
}

/// The error without a display, with the two ways forward.
pub const NO_DISPLAY: &str = "no display: marionette view opens a window, and neither DISPLAY nor WAYLAND_DISPLAY is set\n  hint: write the frames to PNG files with `marionette render` (or `marionette demo`), or run the window on a virtual display: `xvfb-run marionette view`";

/// The error of a build without the `window` feature.
#[cfg(not(feature = "window"))]
pub const NO_WINDOW: &str = "this marionette was built without its window (cargo's `--no-default-features` leaves out the `window` feature and winit)\n  hint: write the frames to PNG files with `marionette render`, or rebuild with the default features: `cargo build --release`";

/// The window half shared by `view` and `demo --window`: runs it, then prints the summary and
/// the validation verdict. Without the `window` feature: the clear error, after the same
/// display check.
pub fn view_window(
    subject: Subject,
    look: Look,
    camera: CameraMode,
    size: (u32, u32),
    window: &WindowArgs,
    gpu: &GpuArgs,
    verbose: bool,
) -> anyhow::Result<()> {
    if !display_available() {
        anyhow::bail!(NO_DISPLAY);
    }
    #[cfg(not(feature = "window"))]
    let outcome = {
        let _ = (subject, look, camera, size, window, gpu, verbose);
        Err(anyhow::anyhow!(NO_WINDOW))
    };
    #[cfg(feature = "window")]
    let outcome = {
        let options = ViewerOptions {
            size,
            camera,
            present: window.present.mode(),
            context: gpu.options(),
            frames: window.present_frames,
            screenshots: window.screenshot_at.clone(),
            screenshot_dir: window.screenshot_dir.clone(),
            hud: !window.no_hud,
            verbose,
        };
        if !window.screenshot_at.is_empty() || window.present_frames.is_none() {
            std::fs::create_dir_all(&window.screenshot_dir)
                .with_context(|| format!("cannot create {}", window.screenshot_dir.display()))?;
        }
        let summary = run_viewer(subject, look, options)?;
        println!(
            "view: {} frames in {:.2} s ({:.1} frames/s), present mode {}, {} swapchain(s); per frame (median): cpu {:.3} ms, acquire {:.3} ms, present {:.3} ms, gpu {} (copy to the swapchain image {})",
            summary.presented,
            summary.seconds,
            summary.presented as f64 / summary.seconds.max(1e-9),
            summary.present_mode.name(),
            summary.swapchains_created,
            summary.times.cpu.unwrap_or(0.0) * 1e3,
            summary.times.acquire.unwrap_or(0.0) * 1e3,
            summary.times.present.unwrap_or(0.0) * 1e3,
            milliseconds(summary.times.gpu),
            milliseconds(summary.times.copy),
        );
        match summary.validation {
            Some(counter) => finish_validation(&counter, gpu),
            None => Ok(()),
        }
    };
    outcome
}

#[cfg(feature = "window")]
fn milliseconds(seconds: Option<f64>) -> String {
    seconds.map_or("-".to_string(), |s| format!("{:.3} ms", s * 1e3))
}

#[cfg(feature = "window")]
impl PresentArg {
    pub fn mode(self) -> marionette::gpu::swapchain::PresentMode {
        use marionette::gpu::swapchain::PresentMode;
        match self {
            PresentArg::Fifo => PresentMode::Fifo,
            PresentArg::Mailbox => PresentMode::Mailbox,
            PresentArg::Immediate => PresentMode::Immediate,
        }
    }
}
