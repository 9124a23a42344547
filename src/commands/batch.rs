//! `marionette batch`: the jobs of a manifest, or this task's share of them, rendered through
//! the path `marionette render` takes (docs/batch.md).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::Context as _;

use marionette::batch::done::{self, DoneRecord, InputHashes, UnitState};
use marionette::batch::summary::{Outcome, Summary};
use marionette::batch::{CharacterInput, Job, MotionInput, Part, Shard, Unit};
use marionette::gpu::Context;
use marionette::render::RenderError;
use marionette::render::animation::{AnimationOptions, FrameSelection, render_animation};
use marionette::render::framing::CameraMode;
use marionette::render::output::{FrameWriter, OutputPlan};
use marionette::render::overlay::Overlay;
use marionette::render::upload::Skinning;
use marionette::rig::{Retarget, RootMotion};

use super::args::{
    CharacterArgs, LookArgs, MotionArgs, OverlayArg, RetargetArg, RootMotionArg, ShadowsArg,
    SkinningArg, ViewArgs, ViewFiles,
};
use super::capture::BvhArgs;
use super::character::load_character;
use super::render::{CameraArg, camera_mode, refuse_clashing_outputs};
use super::{Globals, GpuArgs, finish_validation};

#[derive(clap::Args)]
pub struct Args {
    /// The manifest (docs/batch.md, "The manifest").
    #[arg(value_name = "jobs.toml")]
    pub manifest: PathBuf,
    /// Print the expanded jobs with their index, and render nothing.
    #[arg(long, conflicts_with = "status")]
    pub list: bool,
    /// Summarise which jobs are done, pending and failed, and render nothing.
    #[arg(long)]
    pub status: bool,
    /// Run shard K of N: the jobs whose index is K mod N. Without it, K and N come from a Slurm
    /// array (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT) or a Kubernetes Indexed Job
    /// (JOB_COMPLETION_INDEX with --shard-count); without those, every job runs.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// N for Kubernetes' JOB_COMPLETION_INDEX (the Job's `completions`).
    #[arg(long, value_name = "N")]
    pub shard_count: Option<usize>,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

pub fn run(args: Args, globals: &Globals) -> anyhow::Result<()> {
    let (_source, jobs, units) = marionette::batch::load(&args.manifest)?;
    for job in &jobs {
        let inputs: Vec<&Path> = job.inputs().into_iter().map(|(_, p)| p).collect();
        refuse_clashing_outputs(&job.out, None, &inputs)
            .with_context(|| format!("job {} ({})", job.index, job.name))?;
    }
    if args.list {
        print_list(&jobs, &units);
        return Ok(());
    }
    if args.status {
        return print_status(&jobs, &units);
    }
    let shard = match args.shard {
        Some(shard) => shard,
        None => match Shard::from_env(args.shard_count, |name| std::env::var(name).ok())
            .map_err(anyhow::Error::msg)?
        {
            Some((shard, how)) => {
                eprintln!("batch: shard {shard} (from {how})");
                shard
            }
            None => Shard::ALL,
        },
    };
    let mine: Vec<&Unit> = units.iter().filter(|u| shard.takes(u)).collect();
    eprintln!(
        "batch: {} of {} job(s) for shard {shard}",
        mine.len(),
        units.len()
    );
    run_units(&jobs, &mine, &args, globals)
}

/// `--list`: one line per unit, `INDEX  NAME  FRAMES  OUT`.
fn print_list(jobs: &[Job], units: &[Unit]) {
    for unit in units {
        let job = &jobs[unit.job];
        let frames = match &unit.part {
            Part::Whole => format!("frames {}", job.options.frames),
            Part::Frames { range, total } => {
                format!("output frames {}..{} of {total}", range.start, range.end)
            }
        };
        println!(
            "{:>5}  {}  {frames}  -> {}",
            unit.index,
            unit.label(jobs),
            job.out.display()
        );
    }
}

/// `--status`: counts of done, pending and failed, then every unit not done and why.
fn print_status(jobs: &[Job], units: &[Unit]) -> anyhow::Result<()> {
    let mut inputs = InputHashes::default();
    let (mut done, mut pending, mut failed) = (0, 0, 0);
    let mut lines = Vec::new();
    for unit in units {
        let label = unit.label(jobs);
        match done::check(unit, &jobs[unit.job], &mut inputs) {
            UnitState::Done(_) => done += 1,
            UnitState::Pending(why) => {
                pending += 1;
                lines.push(format!("pending {:>5} {label}: {why}", unit.index));
            }
            UnitState::Failed(error) => {
                failed += 1;
                lines.push(format!("failed  {:>5} {label}: {error}", unit.index));
            }
        }
    }
    println!(
        "{} job(s): {done} done, {pending} pending, {failed} failed",
        units.len()
    );
    for line in lines {
        println!("{line}");
    }
    Ok(())
}

/// Renders the units not already done, one Vulkan context for all of them; a failed unit is
/// recorded and the next one runs.
fn run_units(jobs: &[Job], units: &[&Unit], args: &Args, globals: &Globals) -> anyhow::Result<()> {
    let started = Instant::now();
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // As in `render`: SIGINT, SIGTERM (what Slurm sends at the time limit) and SIGHUP stop
        // the run between frames, and the unit in progress keeps no done.json.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let mut inputs = InputHashes::default();
    let mut summary = Summary::default();
    let mut todo = Vec::new();
    for unit in units {
        let label = unit.label(jobs);
        match done::check(unit, &jobs[unit.job], &mut inputs) {
            UnitState::Done(_) => {
                eprintln!("batch: skip {} {label}: done.json matches", unit.index);
                summary.outcomes.push((unit.index, label, Outcome::Skipped));
            }
            UnitState::Pending(why) => todo.push((*unit, label, why)),
            UnitState::Failed(error) => {
                todo.push((*unit, label, format!("the last attempt failed: {error}")))
            }
        }
    }
    let mut gpu = None;
    for (unit, label, why) in todo {
        let job = &jobs[unit.job];
        eprintln!("batch: run {} {label}: {why}", unit.index);
        let ctx = match &gpu {
            Some(ctx) => ctx,
            None => gpu.insert(Context::new(&args.gpu.options()).context("cannot set up Vulkan")?),
        };
        let clock = Instant::now();
        let outcome = match render_unit(ctx, unit, job, &mut inputs, args, globals, &interrupt) {
            Ok(frames) => Outcome::Rendered {
                frames,
                seconds: clock.elapsed().as_secs_f64(),
            },
            Err(error) => {
                let text = format!("{error:#}");
                if interrupt.load(Ordering::SeqCst) {
                    anyhow::bail!(
                        "interrupted during job {} ({label}): {text}; it has no done.json and is redone by the next run",
                        unit.index
                    );
                }
                eprintln!("batch: failed {} {label}: {text}", unit.index);
                if let Err(e) = done::write_failed(unit, job, &text) {
                    eprintln!(
                        "batch: cannot record the failure in {}: {e}",
                        job.out.display()
                    );
                }
                Outcome::Failed(text)
            }
        };
        summary.outcomes.push((unit.index, label, outcome));
    }
    summary.outcomes.sort_by_key(|(index, _, _)| *index);
    summary.seconds = started.elapsed().as_secs_f64();
    println!("{summary}");
    if let Some(ctx) = gpu {
        let counter = ctx.validation_counter();
        drop(ctx);
        finish_validation(&counter, &args.gpu)?;
    }
    match summary.failures() {
        0 => Ok(()),
        n => anyhow::bail!(
            "{n} job(s) failed; `marionette batch {} --status` lists them",
            args.manifest.display()
        ),
    }
}

/// Renders one unit and records it: its frames, then its done.json. Returns the frames written.
fn render_unit(
    ctx: &Arc<Context>,
    unit: &Unit,
    job: &Job,
    inputs: &mut InputHashes,
    args: &Args,
    globals: &Globals,
    interrupt: &AtomicBool,
) -> anyhow::Result<usize> {
    done::forget(unit, job)
        .with_context(|| format!("removing the old records in {}", job.out.display()))?;
    // The inputs are hashed before rendering: a file replaced during the run is not credited.
    let input_hashes = inputs.of(job).map_err(anyhow::Error::msg)?;
    let character_args = character_args(job);
    let mut character = load_character(&character_args, globals)?;
    let look = look_args(job).apply(&mut character, job.options.upload)?;
    let (width, height) = job.options.size;
    let total = character.frame_count();
    let (frames, mut writer) = match &unit.part {
        Part::Whole => (
            0..total,
            FrameWriter::spawn(OutputPlan {
                png_dir: Some(job.out.clone()),
                gif: None,
            })?,
        ),
        Part::Frames {
            range,
            total: planned,
        } => {
            if *planned != total {
                anyhow::bail!(
                    "the clip has {total} output frames now, {planned} when the parts were planned"
                );
            }
            (
                range.clone(),
                FrameWriter::spawn_part(&job.out, range.clone(), total)?,
            )
        }
    };
    let options = AnimationOptions {
        width,
        height,
        camera: camera_mode(camera_arg(job.options.camera), &character, job.options.size),
        frames: match &unit.part {
            Part::Whole => FrameSelection::Output,
            Part::Frames { range, .. } => FrameSelection::OutputRange(range.clone()),
        },
        progress: marionette::progress::drawn(args.quiet),
        look,
    };
    let result = render_animation(ctx, &character, &options, &mut writer, interrupt);
    if matches!(result, Err(RenderError::Interrupted { .. })) {
        let _ = writer.abandon();
        anyhow::bail!("interrupted");
    }
    let written = writer.finish();
    result?;
    written?;
    let record = DoneRecord {
        marionette: done::VERSION.to_string(),
        job: job.name.clone(),
        frames: [frames.start, frames.end],
        frame_count: frames.len(),
        options: job.options.describe(),
        inputs: input_hashes,
        frame_files: done::frame_hashes(job, frames.clone()).map_err(anyhow::Error::msg)?,
    };
    done::write_done(unit, job, &record)
        .with_context(|| format!("writing {}", unit.done_file(job).display()))?;
    Ok(frames.len())
}

/// The job as `render`'s flags: the same loading, rigging and reports.
fn character_args(job: &Job) -> CharacterArgs {
    let CharacterInput::Obj {
        mesh,
        rig,
        joint_map,
    } = &job.character;
    let MotionInput::Acclaim { asf, amc } = &job.motion;
    let o = &job.options;
    let files = ViewFiles {
        mesh: Some(mesh.clone()),
        weights: rig.as_ref().map(|r| r.weights.clone()),
        rig: rig.as_ref().map(|r| r.skeleton.clone()),
        asf: Some(asf.clone()),
        amc: Some(amc.clone()),
        bvh: BvhArgs::default(),
        joint_map: joint_map.clone(),
        up: o.up,
        front: None,
        cross: Default::default(),
        motion: MotionArgs {
            retarget: match o.retarget {
                Retarget::Seed => RetargetArg::Seed,
                Retarget::Absolute => RetargetArg::Absolute,
                Retarget::Auto => RetargetArg::Auto,
            },
            root_motion: match o.root_motion {
                RootMotion::Full => RootMotionArg::Full,
                RootMotion::InPlace => RootMotionArg::InPlace,
            },
            frames: Some(o.frames),
            fps: o.timing.fps,
            source_fps: Some(o.timing.source_fps),
        },
    };
    CharacterArgs {
        mesh: mesh.clone(),
        files,
    }
}

fn look_args(job: &Job) -> LookArgs {
    let o = &job.options;
    LookArgs {
        view: ViewArgs::default(),
        overlay: match o.overlay {
            Overlay::None => OverlayArg::None,
            Overlay::Skeleton => OverlayArg::Skeleton,
            Overlay::SkeletonDepth => OverlayArg::SkeletonDepth,
        },
        skinning: match o.skinning {
            Skinning::Lbs => SkinningArg::Lbs,
            Skinning::Dqs => SkinningArg::Dqs,
        },
        compare: None,
        shadows: if o.shadows {
            ShadowsArg::On
        } else {
            ShadowsArg::Off
        },
    }
}

fn camera_arg(camera: Option<CameraMode>) -> Option<CameraArg> {
    camera.map(|c| match c {
        CameraMode::Fixed => CameraArg::Fixed,
        CameraMode::Follow => CameraArg::Follow,
    })
}
