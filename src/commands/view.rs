//! `marionette view`: the character in a window, through a real swapchain (docs/viewer.md).
//! The same inputs and look flags as `render`; with no input files, the demo character.

use marionette::render::upload::UploadPath;
use marionette::viewer::controls::controls_help;
use marionette::viewer::display_available;
use marionette::viewer::state::Look;

use super::args::{LookArgs, ViewFiles, parse_upload};
use super::character::load_character;
use super::render::CameraArg;
use super::window::{NO_DISPLAY, WindowArgs, view_window};
use super::{Globals, GpuArgs, parse_size};

#[derive(clap::Args)]
#[command(after_help = controls_help())]
pub struct Args {
    #[command(flatten)]
    pub inputs: ViewFiles,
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
    let mut character = match &args.inputs.character_args()? {
        Some(inputs) => load_character(inputs, globals)?,
        None => super::demo::demo_character()?,
    };
    // The same choice as `render` (and `demo`): an explicit --camera, or the default for the
    // clip at this size, said on stderr.
    let camera = super::render::camera_mode(args.camera, &character, args.size);
    let look = args.look.apply(&mut character, args.upload)?;
    let view = args.look.view.view()?;
    let look = Look::new(view, look, &character);
    view_window(character, look, camera, args.size, &args.window, &args.gpu)
}
