//! Rendering a glTF character's clip to frames (docs/gltf.md, "Import"): the glTF side of
//! `render`'s frame loop. The renderer, the HUD, the shadows and the framing are the ones OBJ
//! characters get; only where a frame's palette and the clip's silhouettes come from differs.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::{DMat4, DVec3};

use crate::formats::gltf::Pose;
use crate::gpu::Context;
use crate::rig::Bounds;

use super::animation::{AnimationOptions, AnimationSummary, play_frames, renderer_for};
use super::camera::Camera;
use super::error::RenderResult;
use super::framing::{CameraMode, Framing};
use super::gltf_character::GltfCharacter;
use super::silhouette::{SampledFrame, Silhouettes};
use super::sink::FrameSink;
use super::skinned::FrameInput;

/// At most this many frames of the clip are skinned to frame it (as `render::silhouette`).
const SAMPLED_FRAMES: usize = 64;

/// The palette nodes' positions at the last posed frame: the "joints" the light is fitted to.
fn node_positions(character: &GltfCharacter, pose: &Pose) -> Vec<DVec3> {
    character
        .figure
        .palette
        .iter()
        .map(|e| pose.global[e.node].transform_point3(DVec3::ZERO))
        .collect()
}

/// The skin at up to 64 frames spread over the whole clip (so a frame looks the same whichever
/// frames a run renders), the box of every sampled point (the ground and the light are fitted
/// to it) and the floor (the lowest point).
fn samples(character: &GltfCharacter) -> (Silhouettes, Bounds, f64) {
    let n = character.clip_frames();
    let count = n.min(SAMPLED_FRAMES);
    let mut pose = character.asset.new_pose();
    let mut palette = vec![DMat4::IDENTITY; character.figure.palette.len()];
    let mut bounds = Bounds::EMPTY;
    let frames = (0..count)
        .map(|k| {
            let i = if count > 1 {
                k * (n - 1) / (count - 1)
            } else {
                0
            };
            character.palette_at(character.clip_time(i), &mut pose, &mut palette);
            let mut points = character.figure.skin_cpu(&palette);
            points.extend(node_positions(character, &pose));
            for &p in &points {
                bounds.include(p);
            }
            let sum: DVec3 = points.iter().copied().sum();
            let centre = sum / points.len().max(1) as f64;
            SampledFrame {
                root: DVec3::new(centre.x, 0.0, centre.z),
                points,
            }
        })
        .collect();
    let floor = if bounds.is_empty() { 0.0 } else { bounds.min.y };
    (Silhouettes { frames }, bounds, floor)
}

/// The camera, ground and light of a glTF character's clip, framed once on the whole clip, and
/// how one output frame's palette and view are written: shared by `render --gltf` and
/// `view --gltf`, so the window shows the frames `render` writes.
pub struct GltfFraming {
    pub framing: Framing,
    /// The middle of the clip's box on the floor: the fixed camera's root.
    centre: DVec3,
}

impl GltfFraming {
    /// Frames `character`'s whole clip for `size` pixels.
    pub fn new(character: &GltfCharacter, size: (u32, u32), mode: CameraMode) -> GltfFraming {
        let (silhouettes, bounds, floor) = samples(character);
        let centre = DVec3::new(
            0.5 * (bounds.min.x + bounds.max.x),
            0.0,
            0.5 * (bounds.min.z + bounds.max.z),
        );
        GltfFraming {
            framing: Framing::from_samples(silhouettes, bounds, floor, size, mode),
            centre,
        }
    }

    /// Writes selected frame `i`'s palette, camera (through `adjust`: the viewer's orbit and
    /// zoom), ground and light into `input`; `pose` and `wide` are scratch.
    pub fn write_frame(
        &self,
        character: &GltfCharacter,
        i: usize,
        pose: &mut Pose,
        wide: &mut [DMat4],
        input: &mut FrameInput<'_>,
        adjust: impl FnOnce(Camera) -> Camera,
    ) {
        character.palette_at(character.frame_time(i), pose, wide);
        for (out, m) in input.palette.iter_mut().zip(wide.iter()) {
            *out = m.as_mat4();
        }
        let camera = adjust(self.framing.camera_for(self.centre));
        input.view_proj = camera.view_proj(self.framing.aspect());
        input.ground = self.framing.ground_for(self.centre);
        input.light = self.framing.light.view(&node_positions(character, pose));
    }
}

/// Renders the selected frames of `character`'s clip and hands each to `sink`, as
/// `render_animation` does for OBJ characters.
pub fn render_gltf_animation(
    ctx: &Arc<Context>,
    character: &GltfCharacter,
    options: &AnimationOptions,
    sink: &mut dyn FrameSink,
    interrupt: &AtomicBool,
) -> RenderResult<AnimationSummary> {
    let size = (options.width, options.height);
    let framing = GltfFraming::new(character, size, options.camera);
    let renderer = renderer_for(ctx, &character.mesh, options)?;
    let frames = character.frame_count();
    let mut pose = character.asset.new_pose();
    let mut wide = vec![DMat4::IDENTITY; character.figure.palette.len()];
    play_frames(renderer, frames, options, sink, interrupt, |i, input| {
        framing.write_frame(character, i, &mut pose, &mut wide, input, |c| c);
        Ok(())
    })
}
