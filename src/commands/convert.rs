//! `marionette convert`: ASF/AMC to BVH, and BVH to ASF/AMC (docs/formats.md, "BVH").
//! The conversions keep forward kinematics: every joint of the written files lands where the
//! read ones put it, frame for frame. With `--onto TARGET.bvh` the clip is retargeted onto the
//! target's skeleton instead (docs/math.md §11.8).

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use marionette::files::{is_same_file, write_atomic_creating_folder};
use marionette::formats::amc::{Amc, write_amc};
use marionette::formats::asf::{Asf, write_asf};
use marionette::formats::bvh::{Bvh, write_bvh};
use marionette::rig::bvh::{acclaim_from_bvh, bvh_from_motion, guess_meters_per_unit};
use marionette::rig::onto_bvh::onto_bvh;
use marionette::rig::{FrameRange, Motion, Skeleton};

/// `--asf S.asf --amc M.amc --out M.bvh`, or `--bvh M.bvh --out-asf S.asf --out-amc M.amc`;
/// either source with `--onto TARGET.bvh --out OUT.bvh`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The ASF skeleton to convert (with --amc and --out).
    #[arg(long, value_name = "S.asf", requires_all = ["amc", "out"], conflicts_with = "bvh")]
    pub asf: Option<PathBuf>,
    /// The AMC motion to convert.
    #[arg(long, value_name = "M.amc", requires = "asf")]
    pub amc: Option<PathBuf>,
    /// Where to write the BVH.
    #[arg(long, value_name = "M.bvh")]
    pub out: Option<PathBuf>,
    /// Retarget the clip onto this BVH's skeleton (its OFFSET pose is the rest pose): --out
    /// gets its hierarchy, names, offsets and channels carrying the clip (docs/math.md §11.8).
    #[arg(long, value_name = "TARGET.bvh", requires = "out", conflicts_with_all = ["out_asf", "out_amc"])]
    pub onto: Option<PathBuf>,
    /// With --onto: `target_joint source_bone` lines overriding the inferred correspondence
    /// (docs/math.md §11.2; the target's joints as its ASF reading names them).
    #[arg(long, value_name = "FILE", requires = "onto")]
    pub joint_map: Option<PathBuf>,
    /// With --onto: write the correspondence to FILE in the format --joint-map reads.
    #[arg(long, value_name = "FILE", requires = "onto")]
    pub print_joint_map: Option<PathBuf>,
    /// Frames per second of the AMC (AMC files do not say; CMU captures at 120).
    #[arg(long, default_value_t = 120.0, requires = "asf")]
    pub source_fps: f64,
    /// The BVH to convert (with --out-asf and --out-amc, or --onto and --out).
    #[arg(long, value_name = "M.bvh")]
    pub bvh: Option<PathBuf>,
    /// Where to write the ASF skeleton.
    #[arg(long, value_name = "S.asf", requires = "bvh")]
    pub out_asf: Option<PathBuf>,
    /// Where to write the AMC motion.
    #[arg(long, value_name = "M.amc", requires = "bvh")]
    pub out_amc: Option<PathBuf>,
    /// Metres per BVH unit, for the ASF's `:units length` (default: guessed from the rest
    /// height, docs/formats.md "BVH").
    #[arg(long, value_name = "METRES", requires = "bvh")]
    pub bvh_scale: Option<f64>,
}

pub fn run(args: Args, globals: &super::Globals) -> anyhow::Result<()> {
    if let Some(target) = &args.onto {
        return onto(&args, target, globals);
    }
    match (&args.asf, &args.amc, &args.out, &args.bvh) {
        (Some(asf), Some(amc), Some(out), None) => to_bvh(asf, amc, out, args.source_fps),
        (None, None, None, Some(bvh)) => match (&args.out_asf, &args.out_amc) {
            (Some(out_asf), Some(out_amc)) => to_acclaim(bvh, out_asf, out_amc, args.bvh_scale),
            _ => bail!("--bvh needs --out-asf S.asf and --out-amc M.amc"),
        },
        _ => bail!(
            "expected --asf S.asf --amc M.amc --out M.bvh, or --bvh M.bvh --out-asf S.asf --out-amc M.amc, or either clip with --onto TARGET.bvh --out OUT.bvh"
        ),
    }
}

/// The source clip of `--onto`: its skeleton, motion and seconds per frame.
fn source_clip(args: &Args) -> anyhow::Result<(Skeleton, Motion, f64, Vec<PathBuf>)> {
    match (&args.asf, &args.amc, &args.bvh) {
        (Some(asf_path), Some(amc_path), None) => {
            check_fps(args.source_fps)?;
            let (skeleton, motion) = load_acclaim(asf_path, amc_path)?;
            let inputs = vec![asf_path.clone(), amc_path.clone()];
            Ok((skeleton, motion, 1.0 / args.source_fps, inputs))
        }
        (None, None, Some(bvh_path)) => {
            let bvh = Bvh::load(bvh_path).context("reading the motion (--bvh)")?;
            let (asf, amc) = acclaim_from_bvh(&bvh, None);
            for warning in bvh.warnings.iter().chain(&asf.warnings) {
                eprintln!("warning: {warning}");
            }
            let skeleton = Skeleton::from_asf(&asf).context("building the skeleton")?;
            let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL)?;
            Ok((skeleton, motion, bvh.frame_time, vec![bvh_path.clone()]))
        }
        _ => bail!(
            "--onto: expected the clip as --asf S.asf --amc M.amc or as --bvh M.bvh, with --out OUT.bvh"
        ),
    }
}

/// `--onto TARGET.bvh --out OUT.bvh`: the clip retargeted onto the target's skeleton.
fn onto(args: &Args, target_path: &Path, globals: &super::Globals) -> anyhow::Result<()> {
    let Some(out) = &args.out else {
        bail!("--onto needs --out OUT.bvh");
    };
    let (skeleton, motion, frame_time, inputs) = source_clip(args)?;
    let mut all_inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    all_inputs.push(target_path);
    all_inputs.extend(args.joint_map.as_deref());
    refuse_overwriting(&[out], &all_inputs)?;
    if let Some(print) = &args.print_joint_map {
        refuse_overwriting(&[print], &all_inputs)?;
        if is_same_file(print, out) {
            bail!("--print-joint-map and --out name the same file");
        }
    }
    let target = Bvh::load(target_path).context("reading the target skeleton (--onto)")?;
    for warning in &target.warnings {
        eprintln!("warning: {warning}");
    }
    let map_text = match &args.joint_map {
        Some(path) => Some(
            std::fs::read_to_string(path)
                .with_context(|| format!("reading the joint map {}", path.display()))?,
        ),
        None => None,
    };
    let map = map_text.as_deref().zip(args.joint_map.as_deref());
    let made = onto_bvh(&skeleton, &motion, &target, map, frame_time, out)?;
    for warning in &made.warnings {
        eprintln!("warning: {warning}");
    }
    if globals.verbose > 0 {
        eprint!("{}", made.table);
    }
    if let Some(print) = &args.print_joint_map {
        write_atomic_creating_folder(print, made.table.as_bytes())
            .with_context(|| format!("writing the joint map to {}", print.display()))?;
    }
    write_atomic_creating_folder(out, write_bvh(&made.bvh).as_bytes())
        .with_context(|| format!("writing the BVH to {}", out.display()))?;
    let following = made.follows.iter().filter(|f| f.is_some()).count();
    eprintln!(
        "wrote {} frames at {} fps onto the {} joints of {} ({following} follow the clip, the rest keep their rest rotation; root travel scaled by {:.6}) to {}",
        made.bvh.frame_count(),
        made.bvh.frame_rate(),
        made.bvh.joints.len(),
        target_path.display(),
        made.scale,
        out.display()
    );
    Ok(())
}

fn refuse_overwriting(outputs: &[&Path], inputs: &[&Path]) -> anyhow::Result<()> {
    for out in outputs {
        for input in inputs {
            if is_same_file(out, input) {
                bail!(
                    "{}: that is an input file; it would be overwritten",
                    out.display()
                );
            }
        }
    }
    if outputs.len() == 2 && outputs[0] == outputs[1] {
        bail!("--out-asf and --out-amc name the same file");
    }
    Ok(())
}

/// `--source-fps` within the BVH writer's range.
fn check_fps(fps: f64) -> anyhow::Result<()> {
    if !(fps.is_finite() && fps > 0.0 && fps <= marionette::formats::bvh::MAX_FRAME_RATE) {
        bail!("--source-fps: expected a positive frame rate of at most 100000, found {fps}");
    }
    Ok(())
}

/// The skeleton and every frame of an ASF/AMC pair, the readers' warnings printed.
fn load_acclaim(asf_path: &Path, amc_path: &Path) -> anyhow::Result<(Skeleton, Motion)> {
    let asf = Asf::load(asf_path).context("reading the skeleton (--asf)")?;
    let amc = Amc::load(amc_path, &asf).context("reading the motion (--amc)")?;
    for warning in asf.warnings.iter().chain(&amc.warnings) {
        eprintln!("warning: {warning}");
    }
    let skeleton = Skeleton::from_asf(&asf).context("building the skeleton")?;
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL)?;
    Ok((skeleton, motion))
}

fn to_bvh(asf_path: &Path, amc_path: &Path, out: &Path, fps: f64) -> anyhow::Result<()> {
    check_fps(fps)?;
    refuse_overwriting(&[out], &[asf_path, amc_path])?;
    let (skeleton, motion) = load_acclaim(asf_path, amc_path)?;
    let bvh = bvh_from_motion(&skeleton, &motion, 1.0 / fps, out);
    write_atomic_creating_folder(out, write_bvh(&bvh).as_bytes())
        .with_context(|| format!("writing the BVH to {}", out.display()))?;
    eprintln!(
        "wrote {} joints and {} frames at {fps} fps to {}",
        bvh.joints.len(),
        bvh.frame_count(),
        out.display()
    );
    Ok(())
}

fn to_acclaim(
    bvh_path: &Path,
    out_asf: &Path,
    out_amc: &Path,
    scale: Option<f64>,
) -> anyhow::Result<()> {
    if let Some(s) = scale
        && !(s.is_finite() && s > 0.0)
    {
        bail!("--bvh-scale: expected a positive number of metres per BVH unit, found {s}");
    }
    refuse_overwriting(&[out_asf, out_amc], &[bvh_path])?;
    let bvh = Bvh::load(bvh_path).context("reading the motion (--bvh)")?;
    let (unit, unit_name) = match scale {
        Some(s) => (s, "given by --bvh-scale"),
        None => guess_meters_per_unit(&bvh),
    };
    let (asf, amc) = acclaim_from_bvh(&bvh, Some(unit));
    for warning in bvh.warnings.iter().chain(&asf.warnings) {
        eprintln!("warning: {warning}");
    }
    write_atomic_creating_folder(out_asf, write_asf(&asf).as_bytes())
        .with_context(|| format!("writing the skeleton to {}", out_asf.display()))?;
    write_atomic_creating_folder(out_amc, write_amc(&amc, &asf).as_bytes())
        .with_context(|| format!("writing the motion to {}", out_amc.display()))?;
    eprintln!(
        "wrote {} bones to {} and {} frames to {} (BVH unit: {unit} m, {unit_name}); an AMC does not record its rate: pass --source-fps {} with it",
        asf.bones.len(),
        out_asf.display(),
        amc.frames.len(),
        out_amc.display(),
        bvh.frame_rate()
    );
    Ok(())
}
