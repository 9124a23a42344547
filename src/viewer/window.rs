//! The window loop: winit's events, the GPU objects made for the window, and one frame from
//! acquire to present (the steps of `viewer`'s module comment).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use ash::vk;
use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::Key;
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::{Window, WindowId};

use crate::character::Character;
use crate::gpu::present::{SWAPCHAIN_COPY_STAGES, SwapchainImage, record_copy_to_swapchain};
use crate::gpu::readback::Readback;
use crate::gpu::semaphore::Semaphore;
use crate::gpu::submit::Semaphores;
use crate::gpu::surface::WindowHandles;
use crate::gpu::swapchain::{Acquired, PresentMode, Swapchain};
use crate::gpu::{Context, ContextOptions, ValidationCounter};
use crate::render::framing::{CameraMode, Framing};
use crate::render::hud::{BACKING_COLOR, HudLayout, scale_for};
use crate::render::output::write_atomic;
use crate::render::overlay::{Overlay, skeleton_geometry, skeleton_vertex_capacity};
use crate::render::skinned::{
    FRAMES_IN_FLIGHT, RendererOptions, SkinnedMesh, SkinnedRenderer, UploadOptions,
};
use crate::render::views::view_colors;
use crate::render::{RenderError, RenderResult};

use super::controls::{Action, CONTROLS, key_action};
use super::state::{CameraOffset, Look, Playback};
use super::stats::{FrameStats, FrameTimes, Summary};

/// What `view` asks of the window loop.
#[derive(Clone, Debug)]
pub struct ViewerOptions {
    /// The window's initial inner size in pixels (the whole target: both panels when
    /// comparing).
    pub size: (u32, u32),
    pub camera: CameraMode,
    pub present: PresentMode,
    pub context: ContextOptions,
    /// Present this many frames, then exit; playback then moves one output frame per presented
    /// frame, so frame K shows output frame K (the tests). Without it, playback follows the
    /// clock and the window stays until closed.
    pub frames: Option<usize>,
    /// Presented frame K is read back from its swapchain image and saved to the path.
    pub screenshots: Vec<(usize, PathBuf)>,
    /// Where `P` saves (view_NNNNN.png).
    pub screenshot_dir: PathBuf,
    /// Draw the HUD's text lines (the look's legend and panel labels are drawn regardless, as
    /// `render` draws them).
    pub hud: bool,
}

/// What a run did.
pub struct ViewerSummary {
    pub presented: usize,
    pub seconds: f64,
    pub present_mode: PresentMode,
    /// Median CPU seconds per frame spent in vkAcquireNextImageKHR and in vkQueuePresentKHR.
    pub acquire: f64,
    pub present: f64,
    /// Median CPU frame time and GPU frame time over the whole run.
    pub cpu: f64,
    pub gpu: Option<f64>,
    /// Median GPU seconds of the copy (or blit) into the swapchain image, part of `gpu`.
    pub copy: Option<f64>,
    pub swapchains_created: usize,
    pub validation: Option<Arc<ValidationCounter>>,
}

/// Opens the window and runs until it is closed, `Esc` is pressed or `options.frames` frames
/// are presented.
pub fn run_viewer(
    character: Character,
    look: Look,
    options: ViewerOptions,
) -> RenderResult<ViewerSummary> {
    let event_loop = EventLoop::new().map_err(|e| {
        RenderError::Window(format!(
            "cannot open the display ({e}); marionette view needs an X11 server (or XWayland)"
        ))
    })?;
    let mut app = App::new(character, look, options);
    let run = event_loop.run_app(&mut app);
    // The GPU objects go before the window they present to.
    let summary = app.finish();
    run.map_err(|e| RenderError::Window(format!("the event loop failed: {e}")))?;
    if let Some(error) = app.error.take() {
        return Err(error);
    }
    Ok(summary)
}

/// Everything made for the window, rebuilt when the window or the look changes.
struct Gfx {
    // Drop (after the wait in `Drop`): renderer, swapchain, semaphores, then the context.
    renderer: SkinnedRenderer,
    swapchain: Swapchain,
    /// Per frame slot: signalled by the acquire, waited on by the slot's submission.
    image_available: Vec<Semaphore>,
    framing: Framing,
    ctx: Arc<Context>,
}

impl Drop for Gfx {
    fn drop(&mut self) {
        // Presents and submissions may be pending; nothing may be destroyed under them.
        let _ = self.ctx.wait_idle();
    }
}

/// A frame between its acquire and its present.
struct FrameInFlight {
    /// Presented frames before this one.
    index: usize,
    slot: usize,
    image_index: u32,
    suboptimal: bool,
    image_available: vk::Semaphore,
    target: SwapchainImage,
    acquire_seconds: f64,
    /// After the acquire: the CPU time counts from here to the present.
    started: Instant,
}

struct App {
    character: Character,
    look: Look,
    options: ViewerOptions,
    playback: Playback,
    camera: CameraOffset,
    gfx: Option<Gfx>,
    window: Option<Arc<Window>>,
    error: Option<RenderError>,
    /// The swapchain (and the renderer with it) must be rebuilt before the next frame.
    stale: bool,
    /// The renderer must be rebuilt (the look changed).
    rebuild: bool,
    minimised: bool,
    help: bool,
    presented: usize,
    swapchains_created: usize,
    started: Instant,
    last_frame: Instant,
    stats: FrameStats,
    summary: Summary,
    /// What the HUD prints: `summary` as of its last refresh (four times a second).
    shown: Summary,
    /// The latest frames' numbers, for the closing summary (bounded).
    times: FrameTimes,
    hud_refreshed: Option<Instant>,
    shots_taken: usize,
    shot_requested: bool,
    last_saved: Option<String>,
    drag: Option<(MouseButton, PhysicalPosition<f64>)>,
    cursor: PhysicalPosition<f64>,
    counter: Option<Arc<ValidationCounter>>,
}

impl App {
    fn new(character: Character, look: Look, options: ViewerOptions) -> App {
        let playback = Playback::new(character.frame_count());
        let camera = CameraOffset::new(options.camera);
        App {
            character,
            look,
            playback,
            camera,
            options,
            gfx: None,
            window: None,
            error: None,
            stale: false,
            rebuild: false,
            minimised: false,
            help: false,
            presented: 0,
            swapchains_created: 0,
            started: Instant::now(),
            last_frame: Instant::now(),
            stats: FrameStats::default(),
            summary: Summary::default(),
            shown: Summary::default(),
            times: FrameTimes::default(),
            hud_refreshed: None,
            shots_taken: 0,
            shot_requested: false,
            last_saved: None,
            drag: None,
            cursor: PhysicalPosition::new(0.0, 0.0),
            counter: None,
        }
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, error: RenderError) {
        if self.error.is_none() {
            self.error = Some(error);
        }
        event_loop.exit();
    }

    fn finish(&mut self) -> ViewerSummary {
        let present_mode = self
            .gfx
            .as_ref()
            .map_or(self.options.present, |g| g.swapchain.mode());
        self.gfx = None;
        self.window = None;
        ViewerSummary {
            presented: self.presented,
            seconds: self.started.elapsed().as_secs_f64(),
            present_mode,
            acquire: self.times.acquire.median().unwrap_or(0.0),
            present: self.times.present.median().unwrap_or(0.0),
            cpu: self.times.cpu.median().unwrap_or(0.0),
            gpu: self.times.gpu.median(),
            copy: self.times.copy.median(),
            swapchains_created: self.swapchains_created,
            validation: self.counter.clone(),
        }
    }

    /// Creates the context, the swapchain and the renderer for `window`.
    fn create_gfx(&mut self, window: &Window) -> RenderResult<Gfx> {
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
        let ctx = Context::for_window(&self.options.context, &handles)?;
        self.counter = Some(ctx.validation_counter());
        let image_available = (0..FRAMES_IN_FLIGHT)
            .map(|slot| Semaphore::new(&ctx, &format!("image available (frame slot {slot})")))
            .collect::<Result<Vec<_>, _>>()?;
        let swapchain = self.create_swapchain(&ctx, window, None)?;
        let (renderer, framing) = self.create_renderer(&ctx, swapchain.extent())?;
        Ok(Gfx {
            renderer,
            swapchain,
            image_available,
            framing,
            ctx,
        })
    }

    fn create_swapchain(
        &mut self,
        ctx: &Arc<Context>,
        window: &Window,
        old: Option<&Swapchain>,
    ) -> RenderResult<Swapchain> {
        let size = window.inner_size();
        let wanted = vk::Extent2D {
            width: size.width.max(1),
            height: size.height.max(1),
        };
        let (swapchain, fallback) = Swapchain::new(ctx, wanted, self.options.present, old)?;
        if let Some(message) = fallback {
            if self.swapchains_created == 0 {
                eprintln!("view: {message}");
            }
        }
        self.swapchains_created += 1;
        Ok(swapchain)
    }

    /// A renderer for the current look at `extent` (the whole window), and the framing of its
    /// panels, as `render --size` of one panel frames it.
    fn create_renderer(
        &mut self,
        ctx: &Arc<Context>,
        extent: vk::Extent2D,
    ) -> RenderResult<(SkinnedRenderer, Framing)> {
        let frame = &self.look.frame;
        // Two panels: each half the window (rounded up; the copy crops the odd column).
        let panel_width = if frame.compare.is_some() {
            extent.width.div_ceil(2)
        } else {
            extent.width
        };
        self.character.colors = view_colors(&self.character, &self.look.view)?;
        let mut renderer = SkinnedRenderer::with_upload(
            ctx,
            &SkinnedMesh::of(&self.character),
            RendererOptions {
                width: panel_width,
                height: extent.height,
                readback: false,
                shadows: frame.shadows,
            },
            UploadOptions {
                upload: frame.upload,
                skinning: frame.skinning,
                compare: frame.compare.as_ref().map(|(skinning, _)| *skinning),
                timestamps: ctx.info().timestamp_valid_bits > 0,
                ..UploadOptions::default()
            },
        )?;
        renderer.enable_overlay(
            frame.overlay,
            skeleton_vertex_capacity(self.character.rig.len()),
        )?;
        let framing = Framing::new(
            &self.character,
            panel_width,
            extent.height,
            self.camera.mode,
        );
        Ok((renderer, framing))
    }

    /// Rebuilds the swapchain (at the window's size) and the renderer, after a wait for idle.
    fn recreate(&mut self) -> RenderResult<()> {
        let Some(window) = self.window.clone() else {
            return Ok(());
        };
        let Some(mut gfx) = self.gfx.take() else {
            return Ok(());
        };
        gfx.ctx.wait_idle()?;
        let ctx = gfx.ctx.clone();
        let swapchain = self.create_swapchain(&ctx, &window, Some(&gfx.swapchain))?;
        // The old swapchain is retired by the new one's creation and destroyed here (idle).
        gfx.swapchain = swapchain;
        let (renderer, framing) = self.create_renderer(&ctx, gfx.swapchain.extent())?;
        gfx.renderer = renderer;
        gfx.framing = framing;
        self.gfx = Some(gfx);
        self.stale = false;
        self.rebuild = false;
        Ok(())
    }

    fn rebuild_renderer(&mut self) -> RenderResult<()> {
        let Some(mut gfx) = self.gfx.take() else {
            return Ok(());
        };
        let ctx = gfx.ctx.clone();
        // The old renderer waits for its frames in flight when it drops.
        let result = self.create_renderer(&ctx, gfx.swapchain.extent());
        match result {
            Ok((renderer, framing)) => {
                gfx.renderer = renderer;
                gfx.framing = framing;
                self.gfx = Some(gfx);
                self.rebuild = false;
                Ok(())
            }
            Err(e) => {
                self.gfx = Some(gfx);
                Err(e)
            }
        }
    }

    /// The HUD of the current state: the look's (legend, panel labels, as `render` draws
    /// them), then the viewer's lines and the help.
    fn hud_layout(&self, extent: vk::Extent2D, panel_width: u32) -> HudLayout {
        let mut hud = self.look.frame.hud(panel_width, extent.height);
        let scale = scale_for(panel_width, extent.height).max(1);
        let glyph = 8.0 * scale as f32;
        let line = glyph + 2.0 * scale as f32;
        let text = [224, 226, 230];
        let mut lines: Vec<String> = Vec::new();
        if self.options.hud {
            let Some(gfx) = &self.gfx else {
                return hud;
            };
            let frame = self.playback.frame();
            let fps = self.character.timing.fps;
            // Output frame `frame` samples the capture at index `frame * step` (docs/math.md):
            // the HUD names the AMC frame nearest to it, as numbered in the file.
            let index = (frame as f64 * self.character.timing.step()).round() as usize;
            let numbers = self.character.motion.frame_numbers();
            let amc = numbers
                .get(index.min(numbers.len().saturating_sub(1)))
                .copied()
                .unwrap_or(index as u64);
            lines.push(format!(
                "AMC frame {amc} ({:.2} s){}  x{}",
                frame as f64 / fps.max(1e-9),
                if self.playback.paused { "  paused" } else { "" },
                self.playback.speed
            ));
            let s = &self.shown;
            lines.push(format!(
                "{:.0} fps  cpu {:.2} ms  gpu {}",
                s.fps,
                s.cpu * 1e3,
                s.gpu
                    .map_or("-".to_string(), |g| format!("{:.2} ms", g * 1e3))
            ));
            lines.push(format!(
                "{}  {} B/frame",
                gfx.renderer.upload(),
                gfx.renderer.bytes_per_frame(1)
            ));
            lines.push(format!(
                "{}  {}  {}",
                self.look.skinning_name(),
                gfx.swapchain.mode().name(),
                match self.camera.mode {
                    CameraMode::Fixed => "fixed",
                    CameraMode::Follow => "follow",
                }
            ));
            if let Some(saved) = &self.last_saved {
                lines.push(format!("saved {saved}"));
            }
            lines.push("H: help".to_string());
        }
        if self.help {
            lines.push(String::new());
            for control in CONTROLS {
                lines.push(format!("{:<10} {}", control.input, control.description));
            }
        }
        if !lines.is_empty() {
            let widest = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0);
            let margin = 8.0 * scale as f32;
            // Bottom left, clear of the look's labels (top left) and legend (top right).
            let height = lines.len() as f32 * line + margin;
            let top = (extent.height as f32 - height - margin).max(0.0);
            hud.rect(
                [margin * 0.5, top],
                [margin * 1.5 + widest as f32 * glyph, top + height],
                BACKING_COLOR,
            );
            for (i, l) in lines.iter().enumerate() {
                hud.text(margin, top + margin * 0.5 + i as f32 * line, scale, l, text);
            }
        }
        hud
    }

    /// Draws and presents one frame (the steps of the module comment).
    /// One presented frame in four steps: acquire, record, present, save.
    fn draw(&mut self) -> RenderResult<()> {
        if self.minimised || self.gfx.is_none() {
            return Ok(());
        }
        if self.stale {
            self.recreate()?;
        } else if self.rebuild {
            self.rebuild_renderer()?;
        }
        // The HUD's figures (fps, frame times) change four times a second, so they can be
        // read; the frame number and everything else follow every frame.
        let now = Instant::now();
        if self
            .hud_refreshed
            .is_none_or(|at| now.duration_since(at).as_secs_f64() >= 0.25)
        {
            self.shown = self.summary;
            self.hud_refreshed = Some(now);
        }
        let index = self.presented;
        let (shot_path, by_key) = match self.screenshot_path(index) {
            Some((path, by_key)) => (Some(path), by_key),
            None => (None, false),
        };
        let Some(frame) = self.acquire(index)? else {
            return Ok(());
        };
        let screenshot = match &shot_path {
            Some(_) => Some(frame.target.readback(&self.gfx()?.ctx)?),
            None => None,
        };
        self.record(&frame, screenshot.as_ref())?;
        self.present(&frame)?;
        if let (Some(path), Some(readback)) = (shot_path, screenshot) {
            self.save(&frame, &path, readback, by_key)?;
        }
        self.presented += 1;
        let elapsed = self.last_frame.elapsed().as_secs_f64();
        self.last_frame = Instant::now();
        // Test runs step one output frame per presented frame; otherwise the clock leads.
        let frames = match self.options.frames {
            Some(_) => 1.0,
            None => elapsed * self.character.timing.fps,
        };
        self.playback.advance(frames);
        Ok(())
    }

    fn gfx(&mut self) -> RenderResult<&mut Gfx> {
        self.gfx
            .as_mut()
            .ok_or_else(|| RenderError::Window("the window has no renderer".into()))
    }

    /// Step 1: waits for the slot's previous frame (its semaphore, target and slices are then
    /// free), updates the slot's HUD and acquires a swapchain image; `None` when the swapchain
    /// is out of date (rebuilt before the next redraw).
    fn acquire(&mut self, index: usize) -> RenderResult<Option<FrameInFlight>> {
        let slot = index % FRAMES_IN_FLIGHT;
        let hud = {
            let gfx = self.gfx()?;
            let (extent, panel) = (gfx.swapchain.extent(), gfx.renderer.panel_extent().width);
            self.hud_layout(extent, panel)
        };
        let gfx = self.gfx.as_mut().expect("gfx() checked it");
        gfx.renderer.wait_slot(slot)?;
        if let Some(gpu) = gfx.renderer.slot_gpu_times(slot)? {
            self.times.gpu.push(gpu.total);
            self.times.copy.push(gpu.copy_out);
        }
        // The slot's own HUD buffer is free too: no other frame in flight is waited for.
        gfx.renderer.update_hud(slot, &hud)?;
        let acquiring = Instant::now();
        let image_available = gfx.image_available[slot].raw();
        let (image_index, suboptimal) = match gfx.swapchain.acquire(image_available)? {
            Acquired::Image { index, suboptimal } => (index, suboptimal),
            Acquired::OutOfDate => {
                // Nothing was acquired and the semaphore stays unsignalled: rebuild and try
                // again on the next redraw.
                self.stale = true;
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
                image: gfx.swapchain.image(image_index),
                format: gfx.swapchain.format(),
                extent: gfx.swapchain.extent(),
            },
            acquire_seconds: acquiring.elapsed().as_secs_f64(),
            started: Instant::now(),
        }))
    }

    /// Step 2: records and submits the frame, waiting for the image before its copy and
    /// signalling the image's "render finished" when done; with `screenshot`, the image is
    /// also copied into it.
    fn record(&mut self, frame: &FrameInFlight, screenshot: Option<&Readback>) -> RenderResult<()> {
        let output_frame = self.playback.frame();
        let camera = self.camera;
        let overlay = self.look.frame.overlay;
        let character = &self.character;
        let gfx = self
            .gfx
            .as_mut()
            .ok_or_else(|| RenderError::Window("the window has no renderer".into()))?;
        let waits = [(frame.image_available, SWAPCHAIN_COPY_STAGES)];
        let signals = [gfx.swapchain.render_finished(frame.image_index)];
        let semaphores = Semaphores {
            wait: &waits,
            signal: &signals,
        };
        let framing = &gfx.framing;
        let target = &frame.target;
        gfx.renderer.render_to(
            frame.slot,
            frame.index,
            |input| {
                let mut animator = character.animator();
                animator.pose(output_frame);
                animator.current_palette_f32(input.palette);
                if overlay != Overlay::None {
                    skeleton_geometry(&character.rig, animator.current_pose(), input.overlay);
                }
                let root = animator.root_position();
                let view = camera.apply(framing.camera_for(root));
                input.view_proj = view.view_proj(framing.aspect());
                input.ground = framing.ground_for(root);
                input.light = framing.light.view(animator.current_pose().joints());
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

    /// Step 3: presents once the frame is done, and keeps the frame's timings.
    fn present(&mut self, frame: &FrameInFlight) -> RenderResult<()> {
        let presenting = Instant::now();
        let present_stale = self.gfx()?.swapchain.present(frame.image_index)?;
        let present_seconds = presenting.elapsed().as_secs_f64();
        if frame.suboptimal || present_stale {
            self.stale = true;
        }
        let cpu = frame.started.elapsed().as_secs_f64();
        self.times.acquire.push(frame.acquire_seconds);
        self.times.present.push(present_seconds);
        self.times.cpu.push(cpu);
        self.stats.push(Instant::now(), cpu, self.times.gpu.last());
        self.summary = self.stats.summary();
        Ok(())
    }

    /// Step 4: saves the frame's screenshot once its copy is done.
    fn save(
        &mut self,
        frame: &FrameInFlight,
        path: &std::path::Path,
        mut readback: Readback,
        by_key: bool,
    ) -> RenderResult<()> {
        let output_frame = self.playback.frame();
        let gfx = self.gfx()?;
        gfx.renderer.wait_slot(frame.slot)?;
        let upload = gfx.renderer.upload();
        let image = readback.to_image()?;
        save_screenshot(path, &image)?;
        println!(
            "screenshot {} {}x{} frame {} upload {} skinning {} overlay {:?}",
            path.display(),
            image.width(),
            image.height(),
            output_frame,
            upload,
            self.look.skinning_name(),
            self.look.frame.overlay
        );
        self.last_saved = path.file_name().map(|n| n.to_string_lossy().into_owned());
        if by_key {
            self.shot_requested = false;
            self.shots_taken += 1;
        }
        Ok(())
    }

    /// Where presented frame `index` is saved: a `--screenshot-at` path, or (true) the next
    /// view_NNNNN.png after `P`, which counts as taken once it is saved.
    fn screenshot_path(&self, index: usize) -> Option<(PathBuf, bool)> {
        if let Some((_, path)) = self.options.screenshots.iter().find(|(k, _)| *k == index) {
            return Some((path.clone(), false));
        }
        self.shot_requested.then(|| {
            let name = format!("view_{:05}.png", self.shots_taken + 1);
            (self.options.screenshot_dir.join(name), true)
        })
    }

    fn act(&mut self, event_loop: &ActiveEventLoop, action: Action) {
        let mut rebuild = false;
        match action {
            Action::Quit => event_loop.exit(),
            Action::PlayPause => self.playback.paused = !self.playback.paused,
            Action::StepBack => self.playback.step(-1),
            Action::StepForward => self.playback.step(1),
            Action::Slower => self.playback.scale_speed(0.5),
            Action::Faster => self.playback.scale_speed(2.0),
            Action::Restart => self.playback.position = 0.0,
            Action::ToggleFollow => {
                self.camera.mode = match self.camera.mode {
                    CameraMode::Fixed => CameraMode::Follow,
                    CameraMode::Follow => CameraMode::Fixed,
                };
                rebuild = true;
            }
            Action::CycleOverlay => {
                self.look.next_overlay();
                rebuild = true;
            }
            Action::CycleView => {
                self.look.next_view();
                rebuild = true;
            }
            Action::NextBone => {
                self.look.next_bone(&self.character);
                rebuild = true;
            }
            Action::ToggleSkinning => {
                if let Some(message) = self.look.toggle_skinning() {
                    println!("view: {message}");
                }
                rebuild = true;
            }
            Action::ToggleCompare => {
                self.look.toggle_compare();
                rebuild = true;
            }
            Action::CycleUpload => {
                let ctx = self.gfx.as_ref().map(|g| g.ctx.clone());
                self.look.next_upload(|path| {
                    ctx.as_ref()
                        .is_some_and(|ctx| path.unsupported_reason(ctx).is_none())
                });
                rebuild = true;
            }
            Action::Screenshot => self.shot_requested = true,
            Action::ToggleHelp => self.help = !self.help,
            Action::Orbit | Action::Zoom | Action::Pan => {}
        }
        self.rebuild |= rebuild;
        println!(
            "key {action:?}: upload {} skinning {} overlay {:?} view {:?} paused {}",
            self.look.frame.upload,
            self.look.skinning_name(),
            self.look.frame.overlay,
            self.look.view,
            self.playback.paused
        );
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let (width, height) = self.options.size;
        let attributes = Window::default_attributes()
            .with_title("marionette view")
            .with_inner_size(PhysicalSize::new(width, height));
        let window = match event_loop.create_window(attributes) {
            Ok(window) => Arc::new(window),
            Err(e) => {
                return self.fail(
                    event_loop,
                    RenderError::Window(format!("cannot create the window: {e}")),
                );
            }
        };
        match self.create_gfx(&window) {
            Ok(gfx) => self.gfx = Some(gfx),
            Err(e) => return self.fail(event_loop, e),
        }
        self.started = Instant::now();
        self.last_frame = Instant::now();
        window.request_redraw();
        self.window = Some(window);
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                self.minimised = size.width == 0 || size.height == 0;
                let current = self.gfx.as_ref().map(|g| g.swapchain.extent());
                if current.is_some_and(|e| e.width != size.width || e.height != size.height) {
                    self.stale = true;
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.draw() {
                    return self.fail(event_loop, e);
                }
                if self.options.frames.is_some_and(|n| self.presented >= n) {
                    event_loop.exit();
                }
            }
            // Synthetic presses (keys already held when the window gains focus) and auto-repeat
            // are not presses: a toggle must flip once per key press.
            WindowEvent::KeyboardInput {
                event,
                is_synthetic: false,
                ..
            } if event.state == ElementState::Pressed && !event.repeat => {
                let action = match &event.logical_key {
                    Key::Named(named) => key_action(Some(&format!("{named:?}")), None),
                    Key::Character(c) => key_action(None, Some(c.as_str())),
                    _ => None,
                };
                if let Some(action) = action {
                    self.act(event_loop, action);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                self.drag = (state == ElementState::Pressed
                    && matches!(button, MouseButton::Left | MouseButton::Right))
                .then_some((button, self.cursor));
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor = position;
                if let Some((button, from)) = self.drag {
                    let height = self.options.size.1.max(1) as f32;
                    let (dx, dy) = ((position.x - from.x) as f32, (position.y - from.y) as f32);
                    match button {
                        MouseButton::Left => {
                            self.camera.yaw -= dx * 0.01;
                            self.camera.pitch += dy * 0.01;
                        }
                        _ => {
                            self.camera.pan[0] -= dx / height;
                            self.camera.pan[1] += dy / height;
                        }
                    }
                    self.drag = Some((button, position));
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 50.0) as f32,
                };
                self.camera.zoom = (self.camera.zoom * 0.9f32.powf(lines)).clamp(0.05, 20.0);
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        // Continuous redraw while visible; minimised, nothing is requested and the loop sleeps
        // until the next event (no spinning).
        if !self.minimised {
            if let Some(window) = &self.window {
                window.request_redraw();
            }
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        // The GPU objects go before the window (`Gfx`'s drop waits for the device).
        self.gfx = None;
    }
}

/// Encodes a screenshot in the format its extension names (as `image::save` would) and writes
/// it through the atomic-write helper, so an interrupted run never leaves half a file.
fn save_screenshot(path: &std::path::Path, image: &image::RgbaImage) -> RenderResult<()> {
    let encode = |e: image::ImageError| RenderError::Encode {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let format = image::ImageFormat::from_path(path).map_err(encode)?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.write_to(&mut bytes, format).map_err(encode)?;
    write_atomic(path, bytes.get_ref())
}
