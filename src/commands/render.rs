//! `marionette render`: a Pinocchio-rigged mesh animated by an AMC clip, skinned on the GPU,
//! written as PNG frames (and an animated GIF).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;

use marionette::gpu::Context;
use marionette::gpu::palette::UploadStrategy;
use marionette::render::RenderError;
use marionette::render::animation::{
    AnimationOptions, FrameLook, FrameSelection, default_render_dir, render_animation,
};
use marionette::render::character::{Character, CharacterSpec};
use marionette::render::framing::{CameraChoice, CameraMode};
use marionette::render::output::{FrameWriter, OutputPlan};
use marionette::render::overlay::Overlay;
use marionette::render::views::{View, view_colors, view_legend};
use marionette::rig::{FrameRange, Retarget, RootMotion, Timing};

use super::pose::{RetargetArg, RootMotionArg, report_adaptation};
use super::skin::SkinningArg;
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
    pub upload: UploadStrategy,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

/// What the frames show, shared by `render` and `demo`: `--view`, `--bone`, `--overlay`,
/// `--skinning` and `--compare`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct LookArgs {
    #[command(flatten)]
    pub view: ViewArgs,
    /// Draw over the mesh: none, skeleton (bones as lines and joints as discs, seen through
    /// the body) or skeleton-depth (the same, hidden where the mesh is in front).
    #[arg(long, value_enum, default_value_t)]
    pub overlay: OverlayArg,
    /// lbs: linear blend skinning; dqs: dual quaternion skinning (keeps volume under twist).
    #[arg(long, value_enum, default_value_t)]
    pub skinning: SkinningArg,
    /// Two skinnings side by side in one image, same frame and camera, e.g. lbs,dqs (each
    /// panel has the --size; the image is twice as wide).
    #[arg(long, value_name = "A,B", value_parser = parse_compare, conflicts_with = "skinning")]
    pub compare: Option<Compare>,
}

/// `--compare A,B`: the skinning of the left and of the right panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Compare(pub [SkinningArg; 2]);

/// Parses `lbs,dqs` or `dqs,lbs`.
pub fn parse_compare(text: &str) -> Result<Compare, String> {
    let parse = |name: &str| {
        <SkinningArg as clap::ValueEnum>::from_str(name.trim(), false)
            .map_err(|_| format!("expected lbs or dqs, found {:?}", name.trim()))
    };
    let Some((a, b)) = text.split_once(',') else {
        return Err(format!(
            "expected two skinnings separated by a comma (lbs,dqs), found {text:?}"
        ));
    };
    let pair = [parse(a)?, parse(b)?];
    if pair[0] == pair[1] {
        return Err(format!(
            "expected two different skinnings (lbs,dqs), found {text:?}"
        ));
    }
    Ok(Compare(pair))
}

impl SkinningArg {
    /// The palette strategy this skinning draws with, given the `--upload` choice for matrices.
    fn strategy(self, upload: UploadStrategy) -> anyhow::Result<UploadStrategy> {
        // Dual quaternion skinning has its own palette form (2 vec4 a bone); the upload
        // strategies compare ways of uploading matrices.
        match (self, upload) {
            (SkinningArg::Lbs, upload) => Ok(upload),
            (SkinningArg::Dqs, UploadStrategy::UboDynamic) => Ok(UploadStrategy::UboDualQuat),
            (SkinningArg::Dqs, other) => anyhow::bail!(
                "--skinning dqs uploads its own dual quaternion palette; it does not combine with --upload {other}"
            ),
        }
    }

    fn label(self) -> &'static str {
        match self {
            SkinningArg::Lbs => "LBS",
            SkinningArg::Dqs => "DQS",
        }
    }
}

/// The command-line spelling clap gives `value` (e.g. `skeleton-depth`).
fn value_name(value: impl clap::ValueEnum) -> String {
    value
        .to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default()
}

impl LookArgs {
    /// Colours `character` for the view and returns the frames' look, with the palette
    /// uploaded by `upload` (`render --upload`).
    pub fn apply(
        &self,
        character: &mut Character,
        upload: UploadStrategy,
    ) -> anyhow::Result<FrameLook> {
        let view = self.view.view()?;
        character.mesh.colors = view_colors(character, &view)?;
        let (upload, compare) = match self.compare {
            None => (self.skinning.strategy(upload)?, None),
            Some(Compare([left, right])) => {
                if upload != UploadStrategy::UboDynamic {
                    anyhow::bail!(
                        "--compare draws matrices with ubo-dynamic and dual quaternions with ubo-dualquat; it does not combine with --upload {upload}"
                    );
                }
                (
                    left.strategy(upload)?,
                    Some((
                        right.strategy(upload)?,
                        [left.label().to_string(), right.label().to_string()],
                    )),
                )
            }
        };
        Ok(FrameLook {
            upload,
            compare,
            overlay: self.overlay.overlay(),
            legend: view_legend(&view),
        })
    }

    /// The command-line flags that give this look (empty for the defaults).
    pub fn flags(&self) -> Vec<String> {
        let mut flags = Vec::new();
        let mut push = |flag: &str, value: &str| {
            flags.push(flag.to_string());
            flags.push(value.to_string());
        };
        // Defaults are left out, so the default look adds nothing.
        if self.view.view != ViewArg::default() {
            push("--view", &value_name(self.view.view));
        }
        if let Some(bone) = &self.view.bone {
            push("--bone", bone);
        }
        if self.overlay != OverlayArg::default() {
            push("--overlay", &value_name(self.overlay));
        }
        if self.skinning != SkinningArg::default() {
            push("--skinning", &value_name(self.skinning));
        }
        if let Some(Compare([a, b])) = self.compare {
            push("--compare", &format!("{},{}", value_name(a), value_name(b)));
        }
        flags
    }
}

/// Parses an upload strategy name (`ubo-dynamic`, ..., `cpu-skinning`).
pub fn parse_upload(text: &str) -> Result<UploadStrategy, String> {
    UploadStrategy::from_name(text).ok_or_else(|| {
        let names: Vec<&str> = UploadStrategy::ALL.iter().map(|s| s.name()).collect();
        format!("expected one of {}, found {text:?}", names.join(", "))
    })
}

/// The inputs and animation choices `render` and `skin` share.
#[derive(clap::Args, Clone)]
pub struct CharacterArgs {
    /// The mesh (OBJ).
    #[arg(long, value_name = "M.obj")]
    pub mesh: PathBuf,
    /// Pinocchio's weights (attachment.out).
    #[arg(long, value_name = "attachment.out")]
    pub weights: PathBuf,
    /// Pinocchio's fitted skeleton (skeleton.out).
    #[arg(long, value_name = "skeleton.out")]
    pub rig: PathBuf,
    /// The ASF skeleton.
    #[arg(long, value_name = "S.asf")]
    pub asf: PathBuf,
    /// The AMC motion.
    #[arg(long, value_name = "M.amc")]
    pub amc: PathBuf,
    /// Which ASF bone ends at each fitted joint (joint_names.txt format); inferred when absent.
    #[arg(long, value_name = "FILE")]
    pub joint_map: Option<PathBuf>,
    /// seed: the fitted rest pose with the capture's local rotations; absolute: the capture's
    /// absolute bone orientations.
    #[arg(long, value_enum, default_value_t)]
    pub retarget: RetargetArg,
    /// full: the root travels as captured; in-place: x and z stay put.
    #[arg(long, value_enum, default_value_t)]
    pub root_motion: RootMotionArg,
    /// AMC frame numbers A..B (half-open), A.. or ..B.
    #[arg(long, value_name = "A..B")]
    pub frames: Option<FrameRange>,
    /// Output frames per second.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Frames per second of the capture.
    #[arg(long, default_value_t = 120.0)]
    pub source_fps: f64,
}

/// `--view` and `--bone`: what the mesh is coloured by.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ViewArgs {
    /// shaded (clay), dominant (the bone with the largest weight), weights (one bone's weight,
    /// with --bone) or truncation (the weight mass the 4-largest rule drops).
    #[arg(long, value_enum, default_value_t)]
    pub view: ViewArg,
    /// The bone whose weight `--view weights` shows (an ASF bone name, e.g. lfemur).
    #[arg(long, value_name = "NAME")]
    pub bone: Option<String>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ViewArg {
    #[default]
    Shaded,
    Dominant,
    Weights,
    Truncation,
}

impl ViewArgs {
    pub fn view(&self) -> anyhow::Result<View> {
        Ok(match (self.view, &self.bone) {
            (ViewArg::Weights, Some(bone)) => View::Weights(bone.clone()),
            (ViewArg::Weights, None) => anyhow::bail!("--view weights needs --bone NAME"),
            (_, Some(_)) => anyhow::bail!("--bone goes with --view weights"),
            (ViewArg::Shaded, None) => View::Shaded,
            (ViewArg::Dominant, None) => View::Dominant,
            (ViewArg::Truncation, None) => View::Truncation,
        })
    }
}

/// `--overlay`: what is drawn over the shaded mesh.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OverlayArg {
    #[default]
    None,
    Skeleton,
    SkeletonDepth,
}

impl OverlayArg {
    pub fn overlay(self) -> Overlay {
        match self {
            OverlayArg::None => Overlay::None,
            OverlayArg::Skeleton => Overlay::Skeleton,
            OverlayArg::SkeletonDepth => Overlay::SkeletonDepth,
        }
    }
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

impl CharacterArgs {
    pub fn spec(&self) -> anyhow::Result<CharacterSpec> {
        Ok(CharacterSpec {
            mesh: self.mesh.clone(),
            weights: self.weights.clone(),
            rig: self.rig.clone(),
            asf: self.asf.clone(),
            amc: self.amc.clone(),
            joint_map: self.joint_map.clone(),
            retarget: match self.retarget {
                RetargetArg::Seed => Retarget::Seed,
                RetargetArg::Absolute => Retarget::Absolute,
            },
            root_motion: match self.root_motion {
                RootMotionArg::Full => RootMotion::Full,
                RootMotionArg::InPlace => RootMotion::InPlace,
            },
            frames: self.frames.unwrap_or(FrameRange::ALL),
            timing: Timing::new(self.source_fps, self.fps)?,
        })
    }
}

/// Loads the character and reports what the user should know (warnings, the retarget advice).
pub fn load_character(args: &CharacterArgs, globals: &Globals) -> anyhow::Result<Character> {
    let spec = args.spec()?;
    let character = Character::load(&spec)?;
    for warning in &character.warnings {
        eprintln!("warning: {warning}");
    }
    report_adaptation(&character.rig, globals);
    Ok(character)
}

pub fn run(args: Args, globals: &Globals) -> anyhow::Result<()> {
    // Every input is read and checked before any GPU work starts.
    let mut character = load_character(&args.inputs, globals)?;
    let look = args.look.apply(&mut character, args.upload)?;
    let out = args.out.clone().unwrap_or_else(default_render_dir);
    let options = AnimationOptions {
        width: args.size.0,
        height: args.size.1,
        camera: camera_mode(args.camera, &character, args.size),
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
