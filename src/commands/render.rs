//! `marionette render`: a Pinocchio-rigged mesh animated by an AMC clip, skinned on the GPU,
//! written as PNG frames (and an animated GIF).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;

use marionette::character::Character;
use marionette::files::is_same_file;
use marionette::formats::gltf::GltfAsset;
use marionette::gpu::Context;
use marionette::render::RenderError;
use marionette::render::animation::{
    AnimationOptions, FrameSelection, default_render_dir, render_animation,
};
use marionette::render::framing::{CameraChoice, CameraMode};
use marionette::render::output::{FrameWriter, OutputPlan, is_frame_file_name};
use marionette::render::skinned::UploadOptions;
use marionette::render::upload::UploadPath;

use marionette::render::gltf_animation::render_gltf_animation;
use marionette::render::gltf_character::{GltfCharacter, upload_for};

use super::args::{CharacterSource, GltfArgs, LookArgs, MotionArgs, Source, parse_upload};
use super::character::load_character;
use super::{Globals, GpuArgs, finish_validation, parse_size};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub source: CharacterSource,
    /// Output size in pixels.
    #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Folder for frame_NNNNN.png.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also write an animated GIF at the output frame rate.
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// Camera: fixed (frames the whole clip, the root's path included) or follow (tracks the
    /// root, the character at 70% of the frame's height). Default: fixed when the whole path
    /// fits with the character at 45% of the height or more, follow otherwise; the run says
    /// which it chose and why.
    #[arg(long, value_enum)]
    pub camera: Option<CameraArg>,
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

/// The `--camera` mode, or when absent the default for the character at `size`, said on
/// stderr with its reason.
pub fn camera_mode(arg: Option<CameraArg>, character: &Character, size: (u32, u32)) -> CameraMode {
    match arg {
        Some(CameraArg::Fixed) => CameraMode::Fixed,
        Some(CameraArg::Follow) => CameraMode::Follow,
        None => {
            let choice = CameraChoice::for_character(character, size.0, size.1);
            eprintln!("{choice}");
            choice.mode
        }
    }
}

pub fn run(args: Args, globals: &Globals) -> anyhow::Result<()> {
    let out = args.out.clone().unwrap_or_else(default_render_dir);
    let inputs = match args.source.source("--mesh/--rig/--weights/--asf/--amc")? {
        Source::Files(inputs) => *inputs,
        Source::Gltf(path) => return run_gltf(&args, path, false, &out, globals),
        Source::GltfCapture(path) => return run_gltf(&args, path, true, &out, globals),
    };
    refuse_clashing_outputs(&out, args.gif.as_deref(), &inputs.paths())?;
    // Every input is read and checked before any GPU work starts.
    let mut character = load_character(&inputs, globals)?;
    let look = args.look.apply(&mut character, args.upload)?;
    let options = AnimationOptions {
        width: args.size.0,
        height: args.size.1,
        camera: camera_mode(args.camera, &character, args.size),
        frames: FrameSelection::Output,
        progress: marionette::progress::drawn(args.quiet),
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

/// Refuses, before any work, outputs that would destroy something: a GIF named like one of
/// the frames (`--gif out/frame_00001.png`), and a GIF or frame folder that is an input file.
pub fn refuse_clashing_outputs(
    out: &Path,
    gif: Option<&Path>,
    inputs: &[&Path],
) -> anyhow::Result<()> {
    if let Some(gif) = gif {
        let in_out = gif.parent().is_some_and(|p| {
            is_same_file(p, out) || (p.as_os_str().is_empty() && is_same_file(Path::new("."), out))
        });
        let name = gif.file_name().map(|n| n.to_string_lossy().into_owned());
        if in_out && name.as_deref().is_some_and(is_frame_file_name) {
            anyhow::bail!(
                "--gif {}: that is the path of one of the frames in {}; name the GIF differently (walk.gif)",
                gif.display(),
                out.display()
            );
        }
        if let Some(input) = inputs.iter().find(|i| is_same_file(i, gif)) {
            anyhow::bail!(
                "--gif {}: that is an input file ({}); the GIF would overwrite it",
                gif.display(),
                input.display()
            );
        }
    }
    if let Some(input) = inputs.iter().find(|i| is_same_file(i, out)) {
        anyhow::bail!(
            "--out {}: that is an input file ({}); --out takes a folder for the frames",
            out.display(),
            input.display()
        );
    }
    Ok(())
}

/// `render --gltf`: the file's clip (`--animation`) at `--fps`, `--frames A..B` in output
/// frames, or with `driven` the capture of `--asf`/`--amc` (or `--bvh`) driving its skin,
/// through the same renderer, framing, writer and validation verdict.
fn run_gltf(
    args: &Args,
    path: &Path,
    driven: bool,
    out: &Path,
    globals: &Globals,
) -> anyhow::Result<()> {
    refuse_clashing_outputs(out, args.gif.as_deref(), &[path])?;
    let mut character = if driven {
        super::gltf_capture::load_driven(path, &args.source, globals, report_gltf)?
    } else {
        load_gltf(path, &args.source.gltf, &args.source.files.motion)?
    };
    let look = args.look.apply_gltf(&mut character, args.upload)?;
    let options = AnimationOptions {
        width: args.size.0,
        height: args.size.1,
        camera: match args.camera {
            Some(CameraArg::Follow) => CameraMode::Follow,
            _ => CameraMode::Fixed,
        },
        frames: FrameSelection::Output,
        progress: marionette::progress::drawn(args.quiet),
        look,
    };
    let fps = character.fps;
    write_frames(
        fps,
        &args.gpu,
        out,
        args.gif.as_deref(),
        args.quiet,
        |ctx, writer, interrupt| {
            // A rig larger than a uniform block falls back to a storage buffer, and says so.
            let mut options = options.clone();
            let (upload, note) = upload_for(ctx, character.mesh.bone_count, options.look.upload);
            if let Some(note) = note {
                eprintln!("note: {note}");
            }
            options.look.upload = upload;
            let path = UploadOptions {
                upload,
                skinning: options.look.skinning,
                ..UploadOptions::default()
            };
            if let Some(note) = character.influence_note(&path) {
                eprintln!("note: {note}");
            }
            let summary = render_gltf_animation(ctx, &character, &options, writer, interrupt)?;
            if globals.verbose > 0 {
                let (upload, levels) = summary.texture_upload;
                eprintln!("{}", character.texture_timing(upload, levels));
            }
            Ok(summary)
        },
    )
}

/// The glTF character of `--gltf` with its clip (`--animation`) at `--fps`, `--frames A..B` in
/// output frames; the file's warnings and notes, and the influences the GPU drops, on stderr.
/// `render` and `view` read it this way.
pub fn load_gltf(
    path: &Path,
    gltf: &GltfArgs,
    motion: &MotionArgs,
) -> anyhow::Result<GltfCharacter> {
    let mut character = GltfCharacter::load(path, gltf.animation.as_deref(), motion.fps)?;
    report_gltf(&character);
    if let Some(range) = motion.frames {
        character.select_frames(range.start, range.end)?;
    }
    Ok(character)
}

/// On stderr: the file's warnings and notes (`bench` reads its glTF mesh with these reports
/// too). The influences a strategy drops are its own note (`GltfCharacter::influence_note`).
pub fn report_gltf(character: &GltfCharacter) {
    report_asset(&character.asset);
}

/// The file's warnings and notes on stderr (`export-gltf --gltf` reads the file without the GPU
/// mesh, so without the truncation note).
pub fn report_asset(asset: &GltfAsset) {
    for warning in &asset.warnings {
        eprintln!("warning: {warning}");
    }
    for note in &asset.notes {
        eprintln!("note: {note}");
    }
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
    write_frames(
        character.timing.fps,
        gpu,
        out,
        gif,
        quiet,
        |ctx, writer, interrupt| render_animation(ctx, character, options, writer, interrupt),
    )
}

/// Context, frame writer, the frames `render` makes, the summary and the validation verdict.
fn write_frames(
    fps: f64,
    gpu: &GpuArgs,
    out: &std::path::Path,
    gif: Option<&std::path::Path>,
    quiet: bool,
    render: impl FnOnce(
        &Arc<Context>,
        &mut FrameWriter,
        &AtomicBool,
    ) -> Result<marionette::render::animation::AnimationSummary, RenderError>,
) -> anyhow::Result<()> {
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // Ctrl-C (SIGINT), SIGTERM and SIGHUP all land here (ctrlc's `termination` feature) and
        // stop the run between frames (README, "Signals"). A second handler cannot be installed
        // (demo then render in one process never happens); failing to install one only loses
        // the clean stop.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let ctx = Context::new(&gpu.options()).context("cannot set up Vulkan")?;
    let counter = ctx.validation_counter();
    // The output folder and the GIF file are made before the first frame: a bad path fails
    // before any GPU work.
    let mut writer = FrameWriter::spawn(OutputPlan {
        png_dir: Some(out.to_path_buf()),
        gif: gif.map(|g| (g.to_path_buf(), fps)),
    })?;
    let result = render(&ctx, &mut writer, &interrupt);
    drop(ctx);
    // The frames already handed over are written whether or not the run completed; the GIF is
    // published only by a complete run (README, "Signals").
    let interrupted = matches!(result, Err(RenderError::Interrupted { .. }));
    let written = if interrupted {
        writer.abandon()
    } else {
        writer.finish()
    };
    let summary = match result {
        Ok(summary) => summary,
        Err(RenderError::Interrupted { .. }) => {
            let frames = written.map(|s| s.pngs).unwrap_or(0);
            finish_validation(&counter, gpu)?;
            let gif_note = gif
                .map(|g| {
                    format!(
                        "; {} was not written (it would hold only part of the clip)",
                        g.display()
                    )
                })
                .unwrap_or_default();
            anyhow::bail!(
                "interrupted: {frames} complete frame(s) in {}{gif_note}; no partial file was left behind",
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
