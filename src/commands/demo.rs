//! `marionette demo`: the built-in, project-authored character walking, rendered through
//! exactly the path `render` takes with real data. No input files.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context as _;

use marionette::character::{Character, CharacterParts, CharacterSpec};
use marionette::demo::DemoCharacter;
use marionette::render::animation::{AnimationOptions, FrameSelection};
use marionette::render::upload::UploadPath;
use marionette::rig::{FrameRange, Retarget, RootMotion, Timing};
use marionette::viewer::state::{Look, Subject};

use super::args::LookArgs;
use super::render::{camera_mode, render_with_gpu};
use super::window::{WindowArgs, view_window};
use super::{Globals, GpuArgs, parse_size};

/// The demo's output rate; its walk is authored at 120 fps like CMU's captures.
pub const DEMO_FPS: f64 = 30.0;

#[derive(clap::Args)]
pub struct Args {
    /// Folder for frame_NNNNN.png.
    #[arg(long, value_name = "DIR", default_value = "out/demo")]
    pub out: PathBuf,
    /// Render only the first N output frames (default: the whole walk cycle).
    #[arg(long, value_name = "N")]
    pub frames: Option<usize>,
    /// Output size in pixels.
    #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_size)]
    pub size: (u32, u32),
    /// The animated GIF (default: demo.gif in the output folder).
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// Also write the character's files (demo.obj, demo.asf, demo.amc, skeleton_in.txt,
    /// skeleton.out, attachment.out, joint_names.txt) here, for `marionette render`, and the
    /// rendered walk as demo.glb (glTF 2.0, docs/gltf.md).
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
    #[command(flatten)]
    pub look: LookArgs,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// Show the walk in a window instead of writing frames (the same as `marionette view`
    /// with no input files; docs/viewer.md).
    #[arg(long)]
    pub window: bool,
    #[command(flatten)]
    pub window_args: WindowArgs,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

/// The spec `render` would get from the exported files with default options: the demo is
/// rendered with exactly these, so `render` on the export reproduces its frames.
pub fn demo_spec(
    dir: &Path,
    demo: &DemoCharacter,
    frames: FrameRange,
) -> anyhow::Result<CharacterSpec> {
    let files = demo.files();
    let path = |i: usize| dir.join(files[i].0);
    Ok(CharacterSpec {
        mesh: path(0),
        asf: path(1),
        amc: path(2),
        rig: path(4),
        weights: path(5),
        joint_map: Some(path(6)),
        retarget: Retarget::Seed,
        root_motion: RootMotion::Full,
        frames,
        timing: Timing::new(demo.source_fps, DEMO_FPS)?,
        up: Default::default(),
    })
}

pub fn run(args: Args, globals: &Globals) -> anyhow::Result<()> {
    let started = Instant::now();
    let demo = DemoCharacter::build().context("building the demo character")?;
    let generated = started.elapsed().as_secs_f64();
    if let marionette::demo::character::WeightsSource::Falloff(reason) = &demo.weights_source {
        eprintln!(
            "warning: bone heat weights failed ({reason}); the demo uses the distance falloff"
        );
    }
    if let Some(dir) = &args.export {
        demo.export(dir)
            .with_context(|| format!("exporting the demo to {}", dir.display()))?;
    }
    let export_dir = args.export.clone().unwrap_or_else(|| PathBuf::from("demo"));
    let (mut character, spec) = demo_parts(&demo, &export_dir, args.frames)?;
    if let Some(dir) = &args.export {
        // The same character, frames and rate the PNGs show, for Blender and other tools.
        marionette::export::write_gltf(&character, &dir.join("demo.glb"))
            .context("exporting the demo as glTF")?;
    }
    let look = args.look.apply(&mut character, UploadPath::default())?;
    if args.window {
        let camera = camera_mode(None, &character, args.size);
        let subject = Subject::Rig(Box::new(character));
        let look = Look::new(args.look.view.view()?, look, &subject);
        return view_window(
            subject,
            look,
            camera,
            args.size,
            &args.window_args,
            &args.gpu,
            globals.verbose > 0,
        );
    }
    let prepared = started.elapsed().as_secs_f64();
    let gif = args
        .gif
        .clone()
        .unwrap_or_else(|| args.out.join("demo.gif"));
    let options = AnimationOptions {
        width: args.size.0,
        height: args.size.1,
        // The default of `render`: the demo is what `render` makes of its files.
        camera: camera_mode(None, &character, args.size),
        frames: FrameSelection::Output,
        progress: marionette::progress::drawn(args.quiet),
        look,
    };
    render_with_gpu(
        &character,
        &options,
        &args.gpu,
        &args.out,
        Some(&gif),
        args.quiet,
    )?;
    if !args.quiet {
        println!(
            "demo: character generated in {:.2} s (skeleton, walk, mesh, weights), prepared in {:.2} s, total {:.2} s",
            generated,
            prepared - generated,
            started.elapsed().as_secs_f64()
        );
        if let Some(dir) = &args.export {
            println!(
                "exported to {}; `marionette render` on those files reproduces these frames:\n  {}",
                dir.display(),
                render_command_line(dir, &demo, spec.frames, args.size, &args.look)
            );
        }
    }
    Ok(())
}

/// The demo character over its first `frames` output frames (default: the whole walk cycle)
/// and the spec `render` gets from its files exported to `export_dir`.
pub fn demo_parts(
    demo: &DemoCharacter,
    export_dir: &Path,
    frames: Option<usize>,
) -> anyhow::Result<(Character, CharacterSpec)> {
    let all = demo_spec(export_dir, demo, FrameRange::ALL)?;
    let step = all.timing.step();
    let first = demo.amc.frames.first().map(|f| f.number).unwrap_or(1);
    // The clip's last frame is its first moved forward by one loop: leaving it out makes the
    // animation (and the GIF) loop without showing the seam pose twice.
    let seam = first + demo.loop_frames as u64;
    let available = ((demo.loop_frames.saturating_sub(1)) as f64 / step).floor() as usize + 1;
    let n = frames.unwrap_or(available);
    if !(1..=available).contains(&n) {
        anyhow::bail!("--frames {n}: the demo walk has 1 to {available} output frames");
    }
    // Output frame n-1 samples AMC frame first + step (n-1); the range is half-open.
    let end = (first + (step * (n - 1) as f64).ceil() as u64 + 1).min(seam);
    let frames = FrameRange {
        start: Some(first),
        end: Some(end),
    };
    let spec = CharacterSpec { frames, ..all };
    let character = Character::from_parts(
        CharacterParts {
            obj: demo.obj.clone(),
            attachment: demo.attachment.clone(),
            fitted: demo.fitted.clone(),
            asf: demo.asf.clone(),
            amc: demo.amc.clone(),
            joint_map: Some((
                demo.joint_map.clone(),
                spec.joint_map.clone().unwrap_or_default(),
            )),
        },
        &spec,
    )
    .context("preparing the demo character")?;
    Ok((character, spec))
}

/// The whole demo walk, as `marionette view` with no input files shows it.
pub fn demo_character() -> anyhow::Result<Character> {
    let demo = DemoCharacter::build().context("building the demo character")?;
    Ok(demo_parts(&demo, Path::new("demo"), None)?.0)
}

/// The `render` command that reproduces the demo from its exported files. It names no
/// `--camera`: `render`'s default, a function of the clip, the frame range and the size, is the
/// camera the demo was rendered with.
pub fn render_command_line(
    dir: &Path,
    demo: &DemoCharacter,
    frames: FrameRange,
    size: (u32, u32),
    look: &LookArgs,
) -> String {
    let files = demo.files();
    let path = |i: usize| dir.join(files[i].0).display().to_string();
    let look_flags: String = look.flags().iter().map(|f| format!(" {f}")).collect();
    format!(
        "marionette render --mesh {} --weights {} --rig {} --joint-map {} --asf {} --amc {} \
         --frames {frames} --size {}x{}{look_flags} --out out/render",
        path(0),
        path(5),
        path(4),
        path(6),
        path(1),
        path(2),
        size.0,
        size.1
    )
}
