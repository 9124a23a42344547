//! Rendering a character's animation to frames: the path shared by `render` and `demo`.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::gpu::Context;
use crate::progress::Progress;

use super::colors::Legend;
use super::error::{RenderError, RenderResult};
use super::framing::{CameraMode, Framing};
use super::hud::{HudLayout, frame_hud};
use super::overlay::{Overlay, skeleton_geometry, skeleton_vertex_capacity};
use super::sink::FrameSink;
use super::skinned::{FrameInput, RendererOptions, SkinnedMesh, SkinnedRenderer, UploadOptions};
use super::upload::{Skinning, UploadPath};
use crate::character::Character;

#[derive(Clone, Debug)]
pub struct AnimationOptions {
    /// The size of one panel (the whole frame unless `look.compare` adds a second).
    pub width: u32,
    pub height: u32,
    pub camera: CameraMode,
    pub frames: FrameSelection,
    /// Draw a progress bar on stderr (`progress::drawn`: a terminal, no `--quiet`).
    pub progress: bool,
    pub look: FrameLook,
}

/// Which frames a run renders. Either way the camera is framed on the character's whole clip
/// (every frame its `--frames` range selects), so a frame looks the same whichever frames are
/// rendered beside it.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum FrameSelection {
    /// Every output frame, sampled at the character's timing (`render`, `demo`).
    #[default]
    Output,
    /// These AMC frames, by frame number, exactly as captured (no resampling), in this order:
    /// the stills the reference images are made of.
    Amc(Vec<u64>),
    /// Output frames `start..end` of the clip, sampled as `Output` samples them: one part of a
    /// job that `batch` splits by frames (docs/batch.md, "Sharding"). The sink receives them
    /// numbered from 0, as every run numbers its frames.
    OutputRange(std::ops::Range<usize>),
}

/// What a frame shows besides the shaded mesh, and how its palettes reach the GPU.
#[derive(Clone, Debug, Default)]
pub struct FrameLook {
    /// `render --upload`.
    pub upload: UploadPath,
    /// `--skinning`, or the left panel's of `--compare`.
    pub skinning: Skinning,
    /// `--compare`: a second panel, right of the first, drawn from the same palettes with this
    /// skinning; and the labels of the two panels (e.g. "LBS", "DQS").
    pub compare: Option<(Skinning, [String; 2])>,
    pub overlay: Overlay,
    /// The colour bar of a continuous weight view.
    pub legend: Option<Legend>,
    /// `--shadows`: the directional light's shadow on the character and the ground
    /// (`RendererOptions::shadows`). Off by default here, so that a library caller gets the
    /// frames of the references; the commands turn it on.
    pub shadows: bool,
}

impl FrameLook {
    /// The HUD of `width` x `height` panels: the panel labels and the legend.
    pub fn hud(&self, width: u32, height: u32) -> HudLayout {
        let labels: Vec<&str> = match &self.compare {
            Some((_, labels)) => labels.iter().map(String::as_str).collect(),
            None => Vec::new(),
        };
        frame_hud(width, height, &labels, self.legend.as_ref())
    }
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct AnimationSummary {
    pub frames: usize,
    pub seconds: f64,
    /// Seconds the renderer's base-colour texture upload took (staging, copy, mip chain on
    /// the GPU, waited for), and the mip levels it made (`-v` prints them for `render --gltf`).
    pub texture_upload: (f64, u32),
}

impl AnimationSummary {
    pub fn frames_per_second(&self) -> f64 {
        if self.seconds > 0.0 {
            self.frames as f64 / self.seconds
        } else {
            0.0
        }
    }
}

/// Renders the selected frames of `character` and hands each to `sink`: the frame loop of
/// `render` and `demo` (whose sink is the PNG/GIF writer) and of the reference tests (whose
/// sink is memory).
///
/// `interrupt` is polled between frames; when set, the frames already submitted are finished
/// and handed over, and the call returns `RenderError::Interrupted` with the count handed over.
pub fn render_animation(
    ctx: &Arc<Context>,
    character: &Character,
    options: &AnimationOptions,
    sink: &mut dyn FrameSink,
    interrupt: &AtomicBool,
) -> RenderResult<AnimationSummary> {
    let look = &options.look;
    let overlay = look.overlay;
    let frames = selected_frames(character, &options.frames)?;
    let framing = Framing::new(character, options.width, options.height, options.camera);
    let mut renderer = renderer_for(ctx, &SkinnedMesh::of(character), options)?;
    renderer.enable_overlay(overlay, skeleton_vertex_capacity(character.rig.len()))?;
    let mut animator = character.animator();
    play_frames(renderer, frames, options, sink, interrupt, |i, input| {
        match &options.frames {
            FrameSelection::Output => {
                animator.pose(i);
            }
            FrameSelection::OutputRange(range) => {
                animator.pose(range.start + i);
            }
            FrameSelection::Amc(numbers) => {
                // Checked by `selected_frames` before any GPU work.
                let _ = animator.pose_amc_frame(numbers[i]);
            }
        }
        animator.current_palette_f32(input.palette);
        if overlay != Overlay::None {
            skeleton_geometry(&character.rig, animator.current_pose(), input.overlay);
        }
        let camera = framing.camera_for(animator.root_position());
        input.view_proj = camera.view_proj(framing.aspect());
        input.ground = framing.ground_for(animator.root_position());
        input.light = framing.light.view(animator.current_pose().joints());
        Ok(())
    })
}

/// The renderer a frame loop draws `mesh` with: `options`' size, shadows, upload path,
/// skinning, compared panel and HUD, reading every frame back (`render --gltf` shares it).
pub fn renderer_for(
    ctx: &Arc<Context>,
    mesh: &SkinnedMesh,
    options: &AnimationOptions,
) -> RenderResult<SkinnedRenderer> {
    let look = &options.look;
    let mut renderer = SkinnedRenderer::with_upload(
        ctx,
        mesh,
        RendererOptions {
            width: options.width,
            height: options.height,
            readback: true,
            shadows: look.shadows,
        },
        UploadOptions {
            upload: look.upload,
            skinning: look.skinning,
            compare: look.compare.as_ref().map(|(skinning, _)| *skinning),
            ..UploadOptions::default()
        },
    )?;
    renderer.set_hud(&look.hud(options.width, options.height))?;
    Ok(renderer)
}

/// The frame loop `render_animation` and `render_gltf_animation` share: `pose` fills each of
/// the `frames` frames' input, every image goes to `sink` as the progress line counts it, and
/// `interrupt` is polled before each frame. The outcome is the summary, or the interruption
/// carrying the count of frames handed to the sink.
pub fn play_frames(
    mut renderer: SkinnedRenderer,
    frames: usize,
    options: &AnimationOptions,
    sink: &mut dyn FrameSink,
    interrupt: &AtomicBool,
    mut pose: impl FnMut(usize, &mut FrameInput<'_>) -> RenderResult<()>,
) -> RenderResult<AnimationSummary> {
    let started = Instant::now();
    let texture_upload = (
        renderer.texture_upload_seconds(),
        renderer.texture_levels().1,
    );
    let progress = Progress::counting(frames as u64, "frames", options.progress);
    let mut delivered = 0;
    let result = renderer.render_frames(
        frames,
        |i, input| {
            if interrupt.load(Ordering::SeqCst) {
                // The count of delivered frames is filled in below.
                return Err(RenderError::Interrupted { frames: 0 });
            }
            pose(i, input)
        },
        |i, image| {
            sink.take(i, image)?;
            delivered += 1;
            progress.step();
            Ok(())
        },
    );
    drop(progress);
    match result {
        Err(RenderError::Interrupted { .. }) => Err(RenderError::Interrupted { frames: delivered }),
        Err(e) => Err(e),
        Ok(()) => Ok(AnimationSummary {
            frames,
            seconds: started.elapsed().as_secs_f64(),
            texture_upload,
        }),
    }
}

/// How many frames `selection` renders; an AMC frame outside the character's clip is an error,
/// found before any GPU work.
fn selected_frames(character: &Character, selection: &FrameSelection) -> RenderResult<usize> {
    match selection {
        FrameSelection::Output => Ok(character.frame_count()),
        FrameSelection::OutputRange(range) => {
            let count = character.frame_count();
            if range.start < range.end && range.end <= count {
                Ok(range.len())
            } else {
                Err(RenderError::Input(format!(
                    "output frames {}..{} are not within the clip's {count} frames",
                    range.start, range.end
                )))
            }
        }
        FrameSelection::Amc(numbers) => {
            let clip = character.motion.frame_numbers();
            match numbers.iter().find(|n| !clip.contains(n)) {
                None => Ok(numbers.len()),
                Some(missing) => Err(RenderError::Input(format!(
                    "AMC frame {missing} is not in the clip (frames {} to {})",
                    clip.first().copied().unwrap_or(0),
                    clip.last().copied().unwrap_or(0)
                ))),
            }
        }
    }
}

/// The default output folder of `render`.
pub fn default_render_dir() -> PathBuf {
    PathBuf::from("out/render")
}

/// Parses `WxH` (e.g. `512x512`): every command's `--size`, and `size` in a batch manifest.
pub fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WxH such as 512x512, found {text:?}"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<u32>()
            .ok()
            .filter(|&v| (1..=16384).contains(&v))
            .ok_or_else(|| format!("expected a size of 1 to 16384 pixels, found {s:?} in {text:?}"))
    };
    Ok((parse(w)?, parse(h)?))
}
