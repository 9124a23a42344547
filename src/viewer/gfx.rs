//! The window and everything made for it: the context with its surface, the swapchain, the
//! "image available" semaphores and the renderer; how they are rebuilt when the window or the
//! look changes; and the GPU side of one frame: acquire, record, present (the steps of
//! `viewer`'s module comment, docs/viewer.md, "One frame").

use std::sync::Arc;
use std::time::Instant;

use ash::vk;
use glam::DMat4;
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::Window;

use crate::formats::gltf::Pose;
use crate::gpu::present::{SWAPCHAIN_COPY_STAGES, SwapchainImage, record_copy_to_swapchain};
use crate::gpu::readback::Readback;
use crate::gpu::semaphore::Semaphore;
use crate::gpu::submit::Semaphores;
use crate::gpu::surface::WindowHandles;
use crate::gpu::swapchain::{Acquired, PresentMode, Swapchain};
use crate::gpu::{Context, ContextOptions};
use crate::render::framing::Framing;
use crate::render::gltf_animation::GltfFraming;
use crate::render::gltf_character::upload_for;
use crate::render::hud::HudLayout;
use crate::render::overlay::{Overlay, skeleton_geometry, skeleton_vertex_capacity};
use crate::render::skinned::{
    FRAMES_IN_FLIGHT, RendererOptions, SkinnedMesh, SkinnedRenderer, UploadOptions,
};
use crate::render::views::view_colors;
use crate::render::{RenderError, RenderResult};

use super::state::{Scene, Subject};
use super::stats::{FrameTimes, RunStats, Series};

/// What must be rebuilt before the next frame; a later need includes the earlier ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Outdated {
    Nothing,
    /// The look changed: pipelines and palette source.
    Renderer,
    /// The window's size changed, or the swapchain is out of date or suboptimal: the
    /// swapchain, and the renderer at its new size.
    Swapchain,
}

/// The window and the GPU objects that present to it.
pub struct Gfx {
    // Drop (after the wait in `Drop`): renderer, swapchain, semaphores, the context (and its
    // surface), then the window they presented to.
    pub renderer: SkinnedRenderer,
    pub swapchain: Swapchain,
    /// Per frame slot: signalled by the acquire, waited on by the slot's submission.
    image_available: Vec<Semaphore>,
    framing: SubjectFraming,
    pub ctx: Arc<Context>,
    pub window: Arc<Window>,
    pub outdated: Outdated,
    /// Size 0: nothing is presented and no redraw requested.
    pub minimised: bool,
}

impl Drop for Gfx {
    fn drop(&mut self) {
        // Presents and submissions may be pending; nothing may be destroyed under them.
        let _ = self.ctx.wait_idle();
    }
}

/// The framing of the panels: a rigged character's, or a glTF character's with the scratch its
/// frames are posed in.
enum SubjectFraming {
    Rig(Framing),
    Gltf {
        framing: GltfFraming,
        pose: Pose,
        wide: Vec<DMat4>,
    },
}

/// A frame between its acquire and its present.
pub struct FrameInFlight {
    /// Presented frames before this one.
    pub index: usize,
    pub slot: usize,
    image_index: u32,
    suboptimal: bool,
    image_available: vk::Semaphore,
    pub target: SwapchainImage,
    pub acquire_seconds: f64,
    /// After the acquire: the CPU time counts from here to the present.
    pub started: Instant,
}

impl Gfx {
    /// Creates the context, the swapchain and the renderer for `window`.
    pub fn new(
        window: Arc<Window>,
        context: &ContextOptions,
        present: PresentMode,
        scene: &mut Scene,
        run: &mut RunStats,
    ) -> RenderResult<Gfx> {
        let display = window
            .display_handle()
            .map_err(|e| RenderError::Window(format!("no display handle: {e}")))?
            .as_raw();
        let handle = window
            .window_handle()
            .map_err(|e| RenderError::Window(format!("no window handle: {e}")))?
            .as_raw();
        let handles = WindowHandles {
            display,
            window: handle,
        };
        let ctx = Context::for_window(context, &handles)?;
        run.validation = Some(ctx.validation_counter());
        let image_available = (0..FRAMES_IN_FLIGHT)
            .map(|slot| Semaphore::new(&ctx, &format!("image available (frame slot {slot})")))
            .collect::<Result<Vec<_>, _>>()?;
        let swapchain = create_swapchain(&ctx, &window, present, None, run)?;
        let (renderer, framing) = create_renderer(&ctx, swapchain.extent(), scene)?;
        Ok(Gfx {
            renderer,
            swapchain,
            image_available,
            framing,
            ctx,
            window,
            outdated: Outdated::Nothing,
            minimised: false,
        })
    }

    /// Marks what must be rebuilt before the next frame.
    pub fn mark(&mut self, outdated: Outdated) {
        self.outdated = self.outdated.max(outdated);
    }

    /// `Resized`: a size of 0 is minimised; any other than the swapchain's makes it stale.
    pub fn resized(&mut self, width: u32, height: u32) {
        self.minimised = width == 0 || height == 0;
        let extent = self.swapchain.extent();
        if extent.width != width || extent.height != height {
            self.mark(Outdated::Swapchain);
        }
    }

    /// Rebuilds what [`Gfx::outdated`] names: the swapchain at the window's size (after a wait
    /// for idle) and the renderer, or the renderer alone.
    pub fn bring_up_to_date(
        &mut self,
        present: PresentMode,
        scene: &mut Scene,
        run: &mut RunStats,
    ) -> RenderResult<()> {
        if self.outdated == Outdated::Swapchain {
            self.ctx.wait_idle()?;
            let swapchain =
                create_swapchain(&self.ctx, &self.window, present, Some(&self.swapchain), run)?;
            // The old swapchain is retired by the new one's creation and destroyed here (idle).
            self.swapchain = swapchain;
        }
        if self.outdated != Outdated::Nothing {
            // The old renderer waits for its frames in flight when it drops.
            let (renderer, framing) = create_renderer(&self.ctx, self.swapchain.extent(), scene)?;
            self.renderer = renderer;
            self.framing = framing;
            self.outdated = Outdated::Nothing;
        }
        Ok(())
    }

    /// Step 1: waits for the slot's previous frame (its semaphore, target and slices are then
    /// free), writes the slot's HUD and acquires a swapchain image; `None` when the swapchain
    /// is out of date (rebuilt before the next redraw).
    pub fn acquire(
        &mut self,
        index: usize,
        hud: &HudLayout,
        times: &mut FrameTimes<Series>,
    ) -> RenderResult<Option<FrameInFlight>> {
        let slot = index % FRAMES_IN_FLIGHT;
        self.renderer.wait_slot(slot)?;
        if let Some(gpu) = self.renderer.slot_gpu_times(slot)? {
            times.gpu.push(gpu.total);
            times.copy.push(gpu.copy_out);
        }
        // The slot's own HUD buffer is free too: no other frame in flight is waited for.
        self.renderer.update_hud(slot, hud)?;
        let acquiring = Instant::now();
        let image_available = self.image_available[slot].raw();
        let (image_index, suboptimal) = match self.swapchain.acquire(image_available)? {
            Acquired::Image { index, suboptimal } => (index, suboptimal),
            Acquired::OutOfDate => {
                // Nothing was acquired and the semaphore stays unsignalled: rebuild and try
                // again on the next redraw.
                self.mark(Outdated::Swapchain);
                return Ok(None);
            }
        };
        Ok(Some(FrameInFlight {
            index,
            slot,
            image_index,
            suboptimal,
            image_available,
            target: SwapchainImage {
                image: self.swapchain.image(image_index),
                format: self.swapchain.format(),
                extent: self.swapchain.extent(),
            },
            acquire_seconds: acquiring.elapsed().as_secs_f64(),
            started: Instant::now(),
        }))
    }

    /// Step 2: records and submits the frame, waiting for the image before its copy and
    /// signalling the image's "render finished" when done; with `screenshot`, the image is
    /// also copied into it.
    pub fn record(
        &mut self,
        frame: &FrameInFlight,
        scene: &Scene,
        screenshot: Option<&Readback>,
    ) -> RenderResult<()> {
        let output_frame = scene.playback.frame();
        let overlay = scene.look.frame.overlay;
        let (subject, camera) = (&scene.subject, scene.camera);
        let waits = [(frame.image_available, SWAPCHAIN_COPY_STAGES)];
        let signals = [self.swapchain.render_finished(frame.image_index)];
        let semaphores = Semaphores {
            wait: &waits,
            signal: &signals,
        };
        let framing = &mut self.framing;
        let target = &frame.target;
        self.renderer.render_to(
            frame.slot,
            frame.index,
            |input| {
                match (subject, framing) {
                    (Subject::Rig(character), SubjectFraming::Rig(framing)) => {
                        let mut animator = character.animator();
                        animator.pose(output_frame);
                        animator.current_palette_f32(input.palette);
                        if overlay != Overlay::None {
                            skeleton_geometry(
                                &character.rig,
                                animator.current_pose(),
                                input.overlay,
                            );
                        }
                        let root = animator.root_position();
                        let view = camera.apply(framing.camera_for(root));
                        input.view_proj = view.view_proj(framing.aspect());
                        input.ground = framing.ground_for(root);
                        input.light = framing.light.view(animator.current_pose().joints());
                    }
                    (
                        Subject::Gltf(character),
                        SubjectFraming::Gltf {
                            framing,
                            pose,
                            wide,
                        },
                    ) => {
                        framing.write_frame(character, output_frame, pose, wide, input, |c| {
                            camera.apply(c)
                        });
                    }
                    _ => {
                        return Err(RenderError::Window(
                            "the framing was made for another character".into(),
                        ));
                    }
                }
                Ok(())
            },
            &|rec, rendered| {
                rec.begin_label("copy to the swapchain image");
                record_copy_to_swapchain(rec, rendered, target, screenshot);
                rec.end_label();
            },
            &semaphores,
        )?;
        Ok(())
    }

    /// Step 3: presents once the frame is done; returns the CPU seconds the present took.
    pub fn present(&mut self, frame: &FrameInFlight) -> RenderResult<f64> {
        let presenting = Instant::now();
        let present_stale = self.swapchain.present(frame.image_index)?;
        let seconds = presenting.elapsed().as_secs_f64();
        if frame.suboptimal || present_stale {
            self.mark(Outdated::Swapchain);
        }
        Ok(seconds)
    }
}

/// A swapchain at the window's size (at least 1x1), retiring `old`; the present mode's
/// fallback message is printed for the first swapchain only.
fn create_swapchain(
    ctx: &Arc<Context>,
    window: &Window,
    present: PresentMode,
    old: Option<&Swapchain>,
    run: &mut RunStats,
) -> RenderResult<Swapchain> {
    let size = window.inner_size();
    let wanted = vk::Extent2D {
        width: size.width.max(1),
        height: size.height.max(1),
    };
    let (swapchain, fallback) = Swapchain::new(ctx, wanted, present, old)?;
    if let Some(message) = fallback
        && run.swapchains_created == 0
    {
        eprintln!("view: {message}");
    }
    run.swapchains_created += 1;
    Ok(swapchain)
}

/// A renderer for the scene's look at `extent` (the whole window), and the framing of its
/// panels, as `render --size` of one panel frames it.
fn create_renderer(
    ctx: &Arc<Context>,
    extent: vk::Extent2D,
    scene: &mut Scene,
) -> RenderResult<(SkinnedRenderer, SubjectFraming)> {
    let frame = &scene.look.frame;
    // Two panels: each half the window (rounded up; the copy crops the odd column).
    let panel_width = if frame.compare.is_some() {
        extent.width.div_ceil(2)
    } else {
        extent.width
    };
    let (mesh, upload, overlay_joints) = match &mut scene.subject {
        Subject::Rig(character) => {
            character.colors = view_colors(character, &scene.look.view)?;
            (
                SkinnedMesh::of(character),
                frame.upload,
                Some(character.rig.len()),
            )
        }
        Subject::Gltf(character) => {
            // A rig larger than a uniform block falls back to a storage buffer, as in `render`.
            let (upload, note) = upload_for(ctx, character.mesh.bone_count, frame.upload);
            if let Some(note) = note {
                eprintln!("note: {note}");
            }
            (character.mesh.clone(), upload, None)
        }
    };
    let mut renderer = SkinnedRenderer::with_upload(
        ctx,
        &mesh,
        RendererOptions {
            width: panel_width,
            height: extent.height,
            readback: false,
            shadows: frame.shadows,
        },
        UploadOptions {
            upload,
            skinning: frame.skinning,
            compare: frame.compare.as_ref().map(|(skinning, _)| *skinning),
            timestamps: ctx.info().timestamp_valid_bits > 0,
            ..UploadOptions::default()
        },
    )?;
    let size = (panel_width, extent.height);
    let framing = match &scene.subject {
        Subject::Rig(character) => {
            SubjectFraming::Rig(Framing::new(character, size.0, size.1, scene.camera.mode))
        }
        Subject::Gltf(character) => SubjectFraming::Gltf {
            framing: GltfFraming::new(character, size, scene.camera.mode),
            pose: character.asset.new_pose(),
            wide: vec![DMat4::IDENTITY; character.figure.palette.len()],
        },
    };
    if let Some(joints) = overlay_joints {
        renderer.enable_overlay(frame.overlay, skeleton_vertex_capacity(joints))?;
    }
    Ok((renderer, framing))
}
