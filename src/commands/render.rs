//! `marionette render`: a Pinocchio-rigged mesh animated by an AMC clip, skinned on the GPU,
//! written as PNG frames (and an animated GIF).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;

use marionette::gpu::Context;
use marionette::render::RenderError;
use marionette::render::animation::{
    AnimationOptions, CameraMode, FrameSelection, default_render_dir, render_animation,
};
use marionette::render::character::Character;
use marionette::render::output::{FrameWriter, OutputPlan};
use marionette::render::upload::UploadPath;

use super::args::{CharacterArgs, LookArgs, parse_upload};
use super::character::load_character;
use super::{Globals, GpuArgs, finish_validation, parse_size};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub inputs: CharacterArgs,
    /// Output size in pixels.
    #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Folder for frame_NNNNN.png.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also write an animated GIF at the output frame rate.
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// Camera: fixed (framed on all joints of the clip) or follow (tracks the root horizontally).
    #[arg(long, value_enum, default_value = "fixed")]
    pub camera: CameraArg,
    #[command(flatten)]
    pub look: LookArgs,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// How the bone palette reaches the GPU each frame (docs/profiling.md); every strategy
    /// renders the same pixels.
    #[arg(long, value_name = "STRATEGY", default_value = "ubo-dynamic", value_parser = parse_upload)]
    pub upload: UploadPath,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum CameraArg {
    Fixed,
    Follow,
}

pub fn run(args: Args, globals: &Globals) -> anyhow::Result<()> {
    // Every input is read and checked before any GPU work starts.
    let mut character = load_character(&args.inputs, globals)?;
    let look = args.look.apply(&mut character, args.upload)?;
    let out = args.out.clone().unwrap_or_else(default_render_dir);
    let options = AnimationOptions {
        width: args.size.0,
        height: args.size.1,
        camera: match args.camera {
            CameraArg::Fixed => CameraMode::Fixed,
            CameraArg::Follow => CameraMode::Follow,
        },
        frames: FrameSelection::Output,
        progress: !args.quiet && std::io::stderr().is_terminal(),
        look,
    };
    render_with_gpu(
        &character,
        &options,
        &args.gpu,
        &out,
        args.gif.as_deref(),
        args.quiet,
    )
}

/// The GPU half shared by `render` and `demo`: context, frames (PNGs in `out`, and the GIF at
/// the character's output rate), summary, validation verdict.
pub fn render_with_gpu(
    character: &Character,
    options: &AnimationOptions,
    gpu: &GpuArgs,
    out: &std::path::Path,
    gif: Option<&std::path::Path>,
    quiet: bool,
) -> anyhow::Result<()> {
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second handler cannot be installed (demo then render in one process never happens);
        // failing to install one only loses the clean stop on Ctrl-C.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let ctx = Context::new(&gpu.options()).context("cannot set up Vulkan")?;
    let counter = ctx.validation_counter();
    // The output folder and the GIF file are made before the first frame: a bad path fails
    // before any GPU work.
    let mut writer = FrameWriter::spawn(OutputPlan {
        png_dir: Some(out.to_path_buf()),
        gif: gif.map(|g| (g.to_path_buf(), character.timing.fps)),
    })?;
    let result = render_animation(&ctx, character, options, &mut writer, &interrupt);
    drop(ctx);
    // The frames already handed over are written whether or not the run completed.
    let written = writer.finish();
    let summary = match result {
        Ok(summary) => summary,
        Err(RenderError::Interrupted { .. }) => {
            let frames = written.map(|s| s.pngs.max(s.gif_frames)).unwrap_or(0);
            finish_validation(&counter, gpu)?;
            anyhow::bail!(
                "interrupted: {frames} complete frame(s) in {}; no partial file was left behind",
                out.display()
            );
        }
        Err(e) => return Err(e.into()),
    };
    let writer = written?;
    if !quiet {
        println!(
            "{} frames in {:.2} s ({:.1} frames/s) -> {}{}",
            summary.frames,
            summary.seconds,
            summary.frames_per_second(),
            out.display(),
            gif.map(|g| format!(" and {}", g.display()))
                .unwrap_or_default()
        );
        println!(
            "encoding: {:.2} s on the writer thread ({} PNG, {} GIF frames), overlapping rendering",
            writer.encode_seconds, writer.pngs, writer.gif_frames
        );
    }
    finish_validation(&counter, gpu)
}
