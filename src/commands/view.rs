//! `marionette view`: the character in a window, through a real swapchain (docs/viewer.md).
//! The same inputs and look flags as `render`; with no input files, the demo character.

use std::path::PathBuf;

use marionette::render::upload::UploadPath;
use marionette::viewer::controls::controls_help;
use marionette::viewer::display_available;
use marionette::viewer::state::Look;

use super::args::{CharacterArgs, LookArgs, MotionArgs, parse_upload};
use super::capture::BvhArgs;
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

/// `render`'s inputs, each optional: all five files give that character, none the built-in
/// demo character (clap cannot make `CharacterArgs`' required files optional as a group).
#[derive(clap::Args, Clone)]
pub struct ViewFiles {
    /// The mesh (OBJ); with --weights, --rig, --asf and --amc. None of the five: the demo.
    #[arg(long, value_name = "M.obj")]
    pub mesh: Option<PathBuf>,
    /// Pinocchio's weights (attachment.out).
    #[arg(long, value_name = "attachment.out")]
    pub weights: Option<PathBuf>,
    /// Pinocchio's fitted skeleton (skeleton.out).
    #[arg(long, value_name = "skeleton.out")]
    pub rig: Option<PathBuf>,
    /// The ASF skeleton.
    #[arg(long, value_name = "S.asf")]
    pub asf: Option<PathBuf>,
    /// The AMC motion.
    #[arg(long, value_name = "M.amc")]
    pub amc: Option<PathBuf>,
    /// Which ASF bone ends at each fitted joint (joint_names.txt format); inferred when absent.
    #[arg(long, value_name = "FILE")]
    pub joint_map: Option<PathBuf>,
    #[command(flatten)]
    pub bvh: BvhArgs,
    #[command(flatten)]
    pub motion: MotionArgs,
}

impl ViewFiles {
    /// `render`'s inputs when all five files are named, `None` when none is; some but not all
    /// is an error naming the missing ones.
    pub fn character_args(&self) -> anyhow::Result<Option<CharacterArgs>> {
        // The rig files are optional, as for `render`: without them the mesh is rigged first.
        // A BVH holds the skeleton and the motion: it stands for --asf and --amc.
        let files = if self.bvh.bvh.is_some() {
            vec![("--mesh", &self.mesh), ("--bvh", &self.bvh.bvh)]
        } else {
            vec![
                ("--mesh", &self.mesh),
                ("--asf", &self.asf),
                ("--amc", &self.amc),
            ]
        };
        let missing: Vec<&str> = files
            .iter()
            .filter(|(_, f)| f.is_none())
            .map(|(name, _)| *name)
            .collect();
        if missing.len() == files.len() && self.rig.is_none() && self.weights.is_none() {
            return Ok(None);
        }
        if !missing.is_empty() {
            anyhow::bail!(
                "a character needs --mesh, and --asf and --amc or --bvh; missing {} (or name no file for the demo character)",
                missing.join(", ")
            );
        }
        let file = |f: &Option<PathBuf>| f.clone().unwrap_or_default();
        Ok(Some(CharacterArgs {
            mesh: file(&self.mesh),
            weights: self.weights.clone(),
            rig: self.rig.clone(),
            asf: self.asf.clone(),
            amc: self.amc.clone(),
            bvh: self.bvh.clone(),
            joint_map: self.joint_map.clone(),
            motion: self.motion.clone(),
        }))
    }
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
