//! Rendering a character's animation to frames: the path shared by `render` and `demo`.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use glam::{DVec3, Vec3};

use crate::gpu::Context;

use super::camera::Camera;
use super::character::Character;
use super::colors::Legend;
use super::error::{RenderError, RenderResult};
use super::hud::{HudLayout, frame_hud};
use super::overlay::{Overlay, skeleton_geometry, skeleton_vertex_capacity};
use super::sink::FrameSink;
use super::skinned::{GroundPush, RendererOptions, SkinnedRenderer, UploadOptions};
use super::upload::{Skinning, UploadPath};

/// How the camera moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CameraMode {
    /// Framed once on every joint over the selected frames.
    #[default]
    Fixed,
    /// The fixed framing's distance and angle, tracking the root horizontally.
    Follow,
}

#[derive(Clone, Debug)]
pub struct AnimationOptions {
    /// The size of one panel (the whole frame unless `look.compare` adds a second).
    pub width: u32,
    pub height: u32,
    pub camera: CameraMode,
    pub frames: FrameSelection,
    /// Draw a progress line on stderr.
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

/// The framing of a character: the camera and the ground it stands on.
pub struct Framing {
    pub camera: Camera,
    pub ground: GroundPush,
    aspect: f32,
    mode: CameraMode,
    rest_center: Vec3,
}

impl Framing {
    /// Frames the box of every joint over the selected frames, 3/4 front view; the ground is a
    /// grid at the mapped floor, centred under the box and large enough to hold it.
    pub fn new(character: &Character, width: u32, height: u32, mode: CameraMode) -> Framing {
        let aspect = width as f32 / height as f32;
        let bounds = character.joint_bounds();
        let floor = character.floor_height() as f32;
        let (min, max) = if bounds.is_empty() {
            (DVec3::splat(-1.0), DVec3::splat(1.0))
        } else {
            (bounds.min, bounds.max)
        };
        let (mut min, mut max) = (min.as_vec3(), max.as_vec3());
        // The floor is part of the picture: include it in the framed box.
        min.y = min.y.min(floor);
        // The skin reaches past the joints (the top of the head, the toes, the hands): pad
        // the box by a tenth of its height on every side.
        let pad = Vec3::splat(0.1 * (max.y - min.y).max(1e-3));
        min -= pad;
        max += pad;
        let size = max - min;
        let height_span = size.y.max(1e-3);
        let (min_view, max_view) = match mode {
            CameraMode::Fixed => (min, max),
            // Following, only one body's width around the root needs to fit.
            CameraMode::Follow => {
                let c = (min + max) * 0.5;
                let half = Vec3::new(height_span * 0.4, height_span * 0.5, height_span * 0.4);
                (
                    Vec3::new(c.x, min.y, c.z) - Vec3::new(half.x, 0.0, half.z),
                    Vec3::new(c.x, max.y, c.z) + Vec3::new(half.x, 0.0, half.z),
                )
            }
        };
        let camera = Camera::three_quarter(min_view, max_view, aspect);
        let center = (min + max) * 0.5;
        let extent = 0.5 * size.x.max(size.z).max(height_span) + height_span;
        let spacing = grid_spacing(height_span);
        Framing {
            camera,
            ground: GroundPush::new(center, floor, extent, spacing),
            aspect,
            mode,
            rest_center: camera.target,
        }
    }

    /// The camera of a frame whose root is at `root`.
    pub fn camera_for(&self, root: DVec3) -> Camera {
        match self.mode {
            CameraMode::Fixed => self.camera,
            CameraMode::Follow => {
                let target = Vec3::new(root.x as f32, self.rest_center.y, root.z as f32);
                self.camera.looking_at(target)
            }
        }
    }

    /// The ground of a frame whose root is at `root`: following, the grid quad moves with the
    /// root (its lines stay fixed in the world, so the motion over the floor still shows).
    pub fn ground_for(&self, root: DVec3) -> GroundPush {
        match self.mode {
            CameraMode::Fixed => self.ground,
            CameraMode::Follow => {
                let mut ground = self.ground;
                ground.center_floor_extent.x = root.x as f32;
                ground.center_floor_extent.z = root.z as f32;
                ground
            }
        }
    }

    pub fn aspect(&self) -> f32 {
        self.aspect
    }
}

/// A grid line spacing of about a tenth of the body height, rounded to 1, 2 or 5 times a power of ten.
pub fn grid_spacing(body_height: f32) -> f32 {
    let raw = (body_height / 10.0).max(1e-6);
    let decade = 10f32.powf(raw.log10().floor());
    let mantissa = raw / decade;
    let nice = if mantissa < 1.5 {
        1.0
    } else if mantissa < 3.5 {
        2.0
    } else if mantissa < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * decade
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
    let mut renderer = SkinnedRenderer::with_upload(
        ctx,
        &character.mesh,
        RendererOptions {
            width: options.width,
            height: options.height,
            readback: true,
        },
        UploadOptions {
            upload: look.upload,
            skinning: look.skinning,
            compare: look.compare.as_ref().map(|(skinning, _)| *skinning),
            ..UploadOptions::default()
        },
    )?;
    renderer.enable_overlay(overlay, skeleton_vertex_capacity(character.rig.len()))?;
    renderer.set_hud(&look.hud(options.width, options.height))?;
    let mut animator = character.animator();
    let started = Instant::now();
    let progress = options.progress;
    let mut delivered = 0;
    let result = renderer.render_frames(
        frames,
        |i, input| {
            if interrupt.load(Ordering::SeqCst) {
                // The count of delivered frames is filled in below.
                return Err(RenderError::Interrupted { frames: 0 });
            }
            match &options.frames {
                FrameSelection::Output => {
                    animator.pose(i);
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
            Ok(())
        },
        |i, image| {
            sink.take(i, image)?;
            delivered += 1;
            if progress {
                let elapsed = started.elapsed().as_secs_f64().max(1e-9);
                eprint!(
                    "\rframe {:>5}/{frames}  {:6.1} frames/s",
                    i + 1,
                    (i + 1) as f64 / elapsed
                );
            }
            Ok(())
        },
    );
    if progress {
        eprintln!();
    }
    match result {
        Err(RenderError::Interrupted { .. }) => Err(RenderError::Interrupted { frames: delivered }),
        Err(e) => Err(e),
        Ok(()) => Ok(AnimationSummary {
            frames,
            seconds: started.elapsed().as_secs_f64(),
        }),
    }
}

/// How many frames `selection` renders; an AMC frame outside the character's clip is an error,
/// found before any GPU work.
fn selected_frames(character: &Character, selection: &FrameSelection) -> RenderResult<usize> {
    match selection {
        FrameSelection::Output => Ok(character.frame_count()),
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
