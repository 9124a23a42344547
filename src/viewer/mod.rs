//! `marionette view`: the character in a window, presented through a real swapchain
//! (docs/viewer.md).
//!
//! Each frame is drawn by the same `SkinnedRenderer` recording as `render`'s, into the same
//! kind of offscreen target; only where the target's colour goes differs: a copy (or blit) into
//! the acquired swapchain image instead of a readback buffer. So the window shows the bytes
//! `render` writes, and `--screenshot-at` (read back from the swapchain image) checks it.
//!
//! Per frame, in slot `i % 2` (two frames in flight):
//! 1. wait for the slot's fence: frame `i - 2` is done, so its target, its ring slices and its
//!    "image available" semaphore are free again;
//! 2. acquire a swapchain image, which signals the slot's "image available" semaphore;
//! 3. write and record the frame; the submission waits on "image available" before its copy
//!    into the image and signals the image's "render finished" semaphore;
//! 4. present the image once "render finished" signals.
//!
//! Out of date or suboptimal (a resize): the swapchain and the renderer are rebuilt at the new
//! size before the next frame. A minimised window (size 0) presents nothing and requests no
//! redraw, so the event loop sleeps until the next event.

//!
//! The window itself (winit) is the cargo feature `window`, on by default; without it
//! (`--no-default-features`) the rest of marionette builds without winit's crates
//! (docs/architecture.md, "Build"), and `view` says how to get it.

pub mod controls;
#[cfg(feature = "window")]
mod gfx;
#[cfg(feature = "window")]
mod hud;
#[cfg(feature = "window")]
mod input;
#[cfg(feature = "window")]
mod screenshots;
pub mod state;
pub mod stats;
#[cfg(feature = "window")]
mod window;

#[cfg(feature = "window")]
pub use window::{ViewerOptions, ViewerSummary, run_viewer};

/// Whether a display server is named in the environment (X11 or Wayland).
pub fn display_available() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|name| std::env::var_os(name).is_some_and(|v| !v.is_empty()))
}
