//! `marionette view`: the character in a window, through a real swapchain (docs/viewer.md).
//! The same inputs and look flags as `render` (`--gltf FILE` too); with no input files, the demo
//! character.

use std::path::Path;

use marionette::render::framing::CameraMode;
use marionette::render::upload::UploadPath;
use marionette::render::views::View;
use marionette::viewer::controls::controls_help;
use marionette::viewer::display_available;
use marionette::viewer::state::{Look, Subject};

use super::args::{CharacterSource, LookArgs, parse_upload};
use super::character::load_character;
use super::render::{CameraArg, load_gltf};
use super::window::{NO_DISPLAY, WindowArgs, view_window};
use super::{Globals, GpuArgs, parse_size};

#[derive(clap::Args)]
#[command(after_help = controls_help())]
pub struct Args {
    /// The character's files, none of them for the demo, or `--gltf FILE`.
    #[command(flatten)]
    pub source: CharacterSource,
    /// The window's initial size in pixels.
    #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Camera: fixed (framed on all joints of the clip) or follow (tracks the root
    /// horizontally). Default: fixed for input files (as `render`), follow for the demo (as
    /// `demo`).
    #[arg(long, value_enum)]
    pub camera: Option<CameraArg>,
    #[command(flatten)]
    pub look: LookArgs,
    /// How the bone palette reaches the GPU each frame (docs/profiling.md); U cycles it live.
    #[arg(long, value_name = "STRATEGY", default_value = "ubo-dynamic", value_parser = parse_upload)]
    pub upload: UploadPath,
    #[command(flatten)]
    pub window: WindowArgs,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

pub fn run(args: Args, globals: &Globals) -> anyhow::Result<()> {
    // Before anything else: without a display nothing below can work.
    if !display_available() {
        anyhow::bail!(NO_DISPLAY);
    }
    let f = &args.source.files;
    if let Some(path) = &args.source.gltf.gltf
        && f.mesh.is_none()
        && (f.asf.is_some() || f.amc.is_some() || f.bvh.bvh.is_some())
    {
        anyhow::bail!(
            "{}: view --gltf does not take a capture yet; `render --gltf` and `skin --gltf` with --asf/--amc (or --bvh) drive its skin (docs/gltf.md, \"Driven by a capture\")",
            path.display()
        );
    }
    let files = args.source.files.character_args()?;
    if let Some(path) = &args.source.gltf.gltf {
        if files.is_some() {
            anyhow::bail!(
                "--gltf takes the place of --mesh/--rig/--weights/--asf/--amc; give one or the other"
            );
        }
        args.source.files.refuse_with_gltf()?;
        return view_gltf(&args, path, globals);
    }
    let mut character = match &files {
        Some(inputs) => load_character(inputs, globals)?,
        None => super::demo::demo_character()?,
    };
    // The same choice as `render` (and `demo`): an explicit --camera, or the default for the
    // clip at this size, said on stderr.
    let camera = super::render::camera_mode(args.camera, &character, args.size);
    let look = args.look.apply(&mut character, args.upload)?;
    let view = args.look.view.view()?;
    let subject = Subject::Rig(Box::new(character));
    let look = Look::new(view, look, &subject);
    open_window(&args, globals, subject, look, camera)
}

/// The window on `subject`, with `args`' size, window and GPU options and `-v`.
fn open_window(
    args: &Args,
    globals: &Globals,
    subject: Subject,
    look: Look,
    camera: CameraMode,
) -> anyhow::Result<()> {
    let verbose = globals.verbose > 0;
    view_window(
        subject,
        look,
        camera,
        args.size,
        &args.window,
        &args.gpu,
        verbose,
    )
}

/// `view --gltf`: the file's clip (`--animation`) looping at `--fps`, shaded in its materials'
/// base colours and base-colour texture, framed as `render --gltf` frames it (fixed unless `--camera follow`).
fn view_gltf(args: &Args, path: &Path, globals: &Globals) -> anyhow::Result<()> {
    if args.look.view.view()? != View::Shaded {
        anyhow::bail!(
            "view --gltf draws the shaded view only; `render --gltf --view truncation` draws the weights the 4-influence strategies drop"
        );
    }
    let mut character = load_gltf(path, &args.source.gltf, &args.source.files.motion)?;
    let look = args.look.apply_gltf(&mut character, args.upload)?;
    let camera = match args.camera {
        Some(CameraArg::Follow) => CameraMode::Follow,
        _ => CameraMode::Fixed,
    };
    let subject = Subject::Gltf(Box::new(character));
    let look = Look::new(View::Shaded, look, &subject);
    open_window(args, globals, subject, look, camera)
}
