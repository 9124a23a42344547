//! The window's HUD: the look's legend and panel labels (as `render` draws them), then the
//! viewer's lines bottom left and the controls after `H` (docs/viewer.md, "The HUD").

use std::time::Instant;

use ash::vk;

use crate::render::framing::CameraMode;
use crate::render::hud::{BACKING_COLOR, HudLayout, scale_for};

use super::controls::CONTROLS;
use super::gfx::Gfx;
use super::state::{Scene, Subject};
use super::stats::{RunStats, Summary};

/// How often the HUD's timings change, so that they can be read.
const REFRESH_SECONDS: f64 = 0.25;

const TEXT_COLOR: [u8; 3] = [224, 226, 230];

/// What the HUD shows beyond the scene: its switches and the figures as of its last refresh.
#[derive(Debug)]
pub struct Hud {
    /// `--no-hud` leaves the viewer's lines out (the look's legend and labels stay).
    lines: bool,
    /// `H`: the controls table under the lines.
    pub help: bool,
    /// The latest screenshot's file name.
    pub last_saved: Option<String>,
    shown: Summary,
    refreshed: Option<Instant>,
}

impl Hud {
    pub fn new(lines: bool) -> Hud {
        Hud {
            lines,
            help: false,
            last_saved: None,
            shown: Summary::default(),
            refreshed: None,
        }
    }

    /// Takes the run's figures (fps, frame times) when the last refresh is a quarter of a
    /// second old; the frame number and everything else follow every frame.
    pub fn refresh(&mut self, run: &RunStats) {
        let now = Instant::now();
        if self
            .refreshed
            .is_none_or(|at| now.duration_since(at).as_secs_f64() >= REFRESH_SECONDS)
        {
            self.shown = run.recent();
            self.refreshed = Some(now);
        }
    }

    /// The HUD of the current state for `gfx`'s swapchain and renderer.
    pub fn layout(&self, scene: &Scene, gfx: &Gfx) -> HudLayout {
        let extent = gfx.swapchain.extent();
        let panel_width = gfx.renderer.panel_extent().width;
        let mut hud = scene.look.frame.hud(panel_width, extent.height);
        let mut lines: Vec<String> = Vec::new();
        if self.lines {
            lines = self.status_lines(scene, gfx);
        }
        if self.help {
            lines.push(String::new());
            for control in CONTROLS {
                lines.push(format!("{:<10} {}", control.input, control.description));
            }
        }
        if !lines.is_empty() {
            draw_lines(&mut hud, &lines, extent, panel_width);
        }
        hud
    }

    /// The AMC frame and time, the timings, the upload path, skinning, present mode and camera.
    fn status_lines(&self, scene: &Scene, gfx: &Gfx) -> Vec<String> {
        let frame = scene.playback.frame();
        let where_ = match &scene.subject {
            Subject::Rig(character) => {
                let timing = &character.timing;
                // Output frame `frame` samples the capture at index `frame * step`
                // (docs/math.md): the HUD names the AMC frame nearest to it, as numbered in the
                // file.
                let index = (frame as f64 * timing.step()).round() as usize;
                let numbers = character.motion.frame_numbers();
                let amc = numbers
                    .get(index.min(numbers.len().saturating_sub(1)))
                    .copied()
                    .unwrap_or(index as u64);
                format!(
                    "AMC frame {amc} ({:.2} s)",
                    frame as f64 / timing.fps.max(1e-9)
                )
            }
            Subject::Gltf(character) => {
                let clip = character
                    .clip
                    .map_or("rest pose", |c| character.asset.clips[c].name.as_str());
                let start = character
                    .clip
                    .map_or(0.0, |c| character.asset.clips[c].start);
                format!(
                    "{clip} frame {frame} ({:.2} s)",
                    character.frame_time(frame) - start
                )
            }
        };
        let s = &self.shown;
        let mut lines = vec![
            format!(
                "{where_}{}  x{}",
                if scene.playback.paused {
                    "  paused"
                } else {
                    ""
                },
                scene.playback.speed
            ),
            format!(
                "{:.0} fps  cpu {:.2} ms  gpu {}",
                s.fps,
                s.cpu * 1e3,
                s.gpu
                    .map_or("-".to_string(), |g| format!("{:.2} ms", g * 1e3))
            ),
            format!(
                "{}  {} B/frame",
                gfx.renderer.upload(),
                gfx.renderer.bytes_per_frame(1)
            ),
            format!(
                "{}  {}  {}",
                scene.look.skinning_name(),
                gfx.swapchain.mode().name(),
                match scene.camera.mode {
                    CameraMode::Fixed => "fixed",
                    CameraMode::Follow => "follow",
                }
            ),
        ];
        if let Some(saved) = &self.last_saved {
            lines.push(format!("saved {saved}"));
        }
        lines.push("H: help".to_string());
        lines
    }
}

/// `lines` on a backing rectangle, bottom left, clear of the look's labels (top left) and
/// legend (top right), at the HUD's scale for one panel.
fn draw_lines(hud: &mut HudLayout, lines: &[String], extent: vk::Extent2D, panel_width: u32) {
    let scale = scale_for(panel_width, extent.height).max(1);
    let glyph = 8.0 * scale as f32;
    let line = glyph + 2.0 * scale as f32;
    let widest = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    let margin = 8.0 * scale as f32;
    let height = lines.len() as f32 * line + margin;
    let top = (extent.height as f32 - height - margin).max(0.0);
    hud.rect(
        [margin * 0.5, top],
        [margin * 1.5 + widest as f32 * glyph, top + height],
        BACKING_COLOR,
    );
    for (i, l) in lines.iter().enumerate() {
        hud.text(
            margin,
            top + margin * 0.5 + i as f32 * line,
            scale,
            l,
            TEXT_COLOR,
        );
    }
}
