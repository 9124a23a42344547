//! The window loop: winit's events, and one frame from acquire to save (the steps of
//! `viewer`'s module comment). `App` holds the parts: the scene (`state.rs`), the window with
//! its GPU objects (`gfx.rs`), the HUD (`hud.rs`), the run's statistics (`stats.rs`), the
//! screenshots (`screenshots.rs`) and the mouse (`input.rs`).

use std::path::PathBuf;
use std::sync::Arc;

use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::Key;
use winit::window::{Window, WindowId};

use crate::gpu::readback::Readback;
use crate::gpu::swapchain::PresentMode;
use crate::gpu::{ContextOptions, ValidationCounter};
use crate::render::framing::CameraMode;
use crate::render::{RenderError, RenderResult};

use super::controls::{Action, key_action};
use super::gfx::{FrameInFlight, Gfx, Outdated};
use super::hud::Hud;
use super::input::Mouse;
use super::screenshots::{Screenshots, Shot};
use super::state::{Look, Scene, Subject};
use super::stats::{FrameTimes, RunStats, Series};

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
    /// `-v`: a glTF character's base-colour texture line (decoding and upload, as `render -v`
    /// prints it) once the first renderer is made.
    pub verbose: bool,
}

/// What a run did.
pub struct ViewerSummary {
    pub presented: usize,
    pub seconds: f64,
    pub present_mode: PresentMode,
    /// The medians of the run's frame times (`None` for a span no frame timed).
    pub times: FrameTimes<Option<f64>>,
    pub swapchains_created: usize,
    pub validation: Option<Arc<ValidationCounter>>,
}

/// Opens the window and runs until it is closed, `Esc` is pressed or `options.frames` frames
/// are presented.
pub fn run_viewer(
    subject: Subject,
    look: Look,
    options: ViewerOptions,
) -> RenderResult<ViewerSummary> {
    let event_loop = EventLoop::new().map_err(|e| {
        RenderError::Window(format!(
            "cannot open the display ({e}); marionette view needs an X11 server (or XWayland)"
        ))
    })?;
    let mut app = App::new(subject, look, options);
    let run = event_loop.run_app(&mut app);
    // The GPU objects go before the window they present to.
    let summary = app.finish();
    run.map_err(|e| RenderError::Window(format!("the event loop failed: {e}")))?;
    if let Some(error) = app.error.take() {
        return Err(error);
    }
    Ok(summary)
}

/// The window loop's state: what is shown, the window with its GPU objects, and what the HUD,
/// the run's statistics, the screenshots and the mouse keep between frames.
struct App {
    scene: Scene,
    options: ViewerOptions,
    /// `None` until `resumed` has made the window, and again once it is closing.
    gfx: Option<Gfx>,
    hud: Hud,
    run: RunStats,
    shots: Screenshots,
    mouse: Mouse,
    error: Option<RenderError>,
}

impl App {
    fn new(subject: Subject, look: Look, mut options: ViewerOptions) -> App {
        let shots = Screenshots::new(
            std::mem::take(&mut options.screenshots),
            options.screenshot_dir.clone(),
        );
        App {
            scene: Scene::new(subject, look, options.camera),
            hud: Hud::new(options.hud),
            options,
            gfx: None,
            run: RunStats::default(),
            shots,
            mouse: Mouse::default(),
            error: None,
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
        // The GPU objects go before the window (`Gfx`'s fields), and before the validation
        // count is read, so that their destruction is counted too.
        self.gfx = None;
        ViewerSummary {
            presented: self.run.presented,
            seconds: self.run.seconds(),
            present_mode,
            times: self.run.times.map(Series::median),
            swapchains_created: self.run.swapchains_created,
            validation: self.run.validation.clone(),
        }
    }

    /// One presented frame in four steps: acquire, record, present, save (the steps of the
    /// module comment).
    fn draw(&mut self) -> RenderResult<()> {
        // After a failure the loop is exiting; nothing more is drawn.
        if self.error.is_some() {
            return Ok(());
        }
        let Some(gfx) = self.gfx.as_mut() else {
            return Ok(());
        };
        if gfx.minimised {
            return Ok(());
        }
        gfx.bring_up_to_date(self.options.present, &mut self.scene, &mut self.run)?;
        self.hud.refresh(&self.run);
        let index = self.run.presented;
        let shot = self.shots.for_frame(index);
        let hud = self.hud.layout(&self.scene, gfx);
        let Some(frame) = gfx.acquire(index, &hud, &mut self.run.times)? else {
            return Ok(());
        };
        let screenshot = match &shot {
            Some(_) => Some(frame.target.readback(&gfx.ctx)?),
            None => None,
        };
        gfx.record(&frame, &self.scene, screenshot.as_ref())?;
        let present_seconds = gfx.present(&frame)?;
        let cpu = frame.started.elapsed().as_secs_f64();
        self.run
            .push_frame(frame.acquire_seconds, present_seconds, cpu);
        if let (Some(shot), Some(readback)) = (shot, screenshot) {
            self.save(&frame, &shot, readback)?;
        }
        let elapsed = self.run.count_presented();
        // Test runs step one output frame per presented frame; otherwise the clock leads.
        let frames = match self.options.frames {
            Some(_) => 1.0,
            None => elapsed * self.scene.subject.fps(),
        };
        self.scene.playback.advance(frames);
        Ok(())
    }

    /// Step 4: saves the frame's screenshot once its copy is done, and says so on stdout (the
    /// tests wait for that line).
    fn save(
        &mut self,
        frame: &FrameInFlight,
        shot: &Shot,
        mut readback: Readback,
    ) -> RenderResult<()> {
        let gfx = self
            .gfx
            .as_mut()
            .ok_or_else(|| RenderError::Window("the window has no renderer".into()))?;
        gfx.renderer.wait_slot(frame.slot)?;
        let image = readback.to_image()?;
        self.shots.save(shot, &image)?;
        let look = &self.scene.look;
        println!(
            "screenshot {} {}x{} frame {} upload {} skinning {} overlay {:?}",
            shot.path.display(),
            image.width(),
            image.height(),
            self.scene.playback.frame(),
            gfx.renderer.upload(),
            look.skinning_name(),
            look.frame.overlay
        );
        self.hud.last_saved = shot
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned());
        Ok(())
    }

    fn act(&mut self, event_loop: &ActiveEventLoop, action: Action) {
        let mut rebuild = false;
        let scene = &mut self.scene;
        let needs_rig = matches!(
            action,
            Action::CycleOverlay
                | Action::CycleView
                | Action::NextBone
                | Action::ToggleSkinning
                | Action::ToggleCompare
        );
        if needs_rig && scene.subject.rig().is_none() {
            // A glTF character has no weight views, skeleton overlay or DQS yet (docs/gltf.md).
            println!("key {action:?}: a glTF character is drawn shaded with LBS only");
            return;
        }
        match action {
            Action::Quit => event_loop.exit(),
            Action::PlayPause => scene.playback.paused = !scene.playback.paused,
            Action::StepBack => scene.playback.step(-1),
            Action::StepForward => scene.playback.step(1),
            Action::Slower => scene.playback.scale_speed(0.5),
            Action::Faster => scene.playback.scale_speed(2.0),
            Action::Restart => scene.playback.position = 0.0,
            Action::ToggleFollow => {
                scene.camera.mode = match scene.camera.mode {
                    CameraMode::Fixed => CameraMode::Follow,
                    CameraMode::Follow => CameraMode::Fixed,
                };
                rebuild = true;
            }
            Action::CycleOverlay => {
                scene.look.next_overlay();
                rebuild = true;
            }
            Action::CycleView => {
                scene.look.next_view();
                rebuild = true;
            }
            Action::NextBone => {
                scene.look.next_bone(&scene.subject);
                rebuild = true;
            }
            Action::ToggleSkinning => {
                if let Some(message) = scene.look.toggle_skinning() {
                    println!("view: {message}");
                }
                rebuild = true;
            }
            Action::ToggleCompare => {
                scene.look.toggle_compare();
                rebuild = true;
            }
            Action::CycleUpload => {
                let ctx = self.gfx.as_ref().map(|g| &g.ctx);
                scene.look.next_upload(|path| {
                    ctx.is_some_and(|ctx| path.unsupported_reason(ctx).is_none())
                });
                rebuild = true;
            }
            Action::Screenshot => self.shots.request(),
            Action::ToggleHelp => self.hud.help = !self.hud.help,
            Action::Orbit | Action::Zoom | Action::Pan => {}
        }
        if let (true, Some(gfx)) = (rebuild, self.gfx.as_mut()) {
            gfx.mark(Outdated::Renderer);
        }
        println!(
            "key {action:?}: upload {} skinning {} overlay {:?} view {:?} paused {}",
            scene.look.frame.upload,
            scene.look.skinning_name(),
            scene.look.frame.overlay,
            scene.look.view,
            scene.playback.paused
        );
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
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
        let options = &self.options;
        let gfx = Gfx::new(
            window,
            &options.context,
            options.present,
            &mut self.scene,
            &mut self.run,
        );
        match gfx {
            Ok(gfx) => {
                if let (true, Subject::Gltf(character)) = (options.verbose, &self.scene.subject) {
                    let (_, levels) = gfx.renderer.texture_levels();
                    let upload = gfx.renderer.texture_upload_seconds();
                    eprintln!("{}", character.texture_timing(upload, levels));
                }
                self.run.start_clock();
                gfx.window.request_redraw();
                self.gfx = Some(gfx);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(gfx) = self.gfx.as_mut() {
                    gfx.resized(size.width, size.height);
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.draw() {
                    return self.fail(event_loop, e);
                }
                if self.options.frames.is_some_and(|n| self.run.presented >= n) {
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
            WindowEvent::MouseInput { state, button, .. } => self.mouse.button(state, button),
            WindowEvent::CursorMoved { position, .. } => {
                let height = self.options.size.1.max(1) as f32;
                self.mouse.moved(position, &mut self.scene.camera, height);
            }
            WindowEvent::MouseWheel { delta, .. } => Mouse::wheel(delta, &mut self.scene.camera),
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        // Continuous redraw while visible; minimised, nothing is requested and the loop sleeps
        // until the next event (no spinning).
        if let Some(gfx) = self.gfx.as_ref().filter(|g| !g.minimised) {
            gfx.window.request_redraw();
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        // The GPU objects go before the window (`Gfx`'s drop waits for the device).
        self.gfx = None;
    }
}
