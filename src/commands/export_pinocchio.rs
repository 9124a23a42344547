//! `marionette export-pinocchio`: the ASF rest pose as a Pinocchio input skeleton
//! (`-skel FILE`), with the joint map that ties Pinocchio's joints back to ASF bones.

use std::path::PathBuf;

use anyhow::{Context, bail};

use marionette::files::{is_same_file, write_atomic_creating_folder};
use marionette::formats::pinocchio::write_input_skeleton;
use marionette::rig::Skeleton;
use marionette::rig::export::{default_drops, drop_subtrees, pinocchio_input};

use super::capture::load_capture;

/// Writes joint 0 at the root and one joint at each bone's end (bonedata order), scaled into
/// the unit cube, and the joint map beside it.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The ASF skeleton.
    #[arg(long, value_name = "S.asf", required_unless_present = "bvh")]
    pub asf: Option<PathBuf>,
    /// A BVH whose rest pose is the skeleton (in place of --asf; docs/formats.md, "BVH").
    #[arg(long, value_name = "M.bvh", conflicts_with = "asf")]
    pub bvh: Option<PathBuf>,
    /// Metres per BVH unit (default: guessed from the rest height).
    #[arg(long, value_name = "METRES", requires = "bvh")]
    pub bvh_scale: Option<f64>,
    /// Bones whose whole subtrees to leave out, comma-separated, or `none`.
    /// Default: `lthumb,rthumb` where present (Pinocchio's search explodes on the full CMU skeleton).
    #[arg(long, value_name = "bone,...|none")]
    pub drop: Option<String>,
    /// Where to write the input skeleton.
    #[arg(long, value_name = "skeleton_in.txt")]
    pub out: PathBuf,
    /// Where to write the joint map. Default: `joint_names.txt` beside --out.
    #[arg(long, value_name = "joint_names.txt")]
    pub map: Option<PathBuf>,
}

pub fn run(args: Args, globals: &super::Globals) -> anyhow::Result<()> {
    let asf = load_capture(
        args.asf.as_deref(),
        None,
        args.bvh.as_deref(),
        args.bvh_scale,
    )?
    .asf;
    let input = args
        .asf
        .as_ref()
        .or(args.bvh.as_ref())
        .cloned()
        .unwrap_or_default();
    for warning in &asf.warnings {
        eprintln!("warning: {warning}");
    }
    let skeleton = Skeleton::from_asf(&asf).context("building the skeleton")?;
    let names: Vec<String> = match args.drop.as_deref().map(str::trim) {
        None => default_drops(&skeleton),
        Some("none") => Vec::new(),
        Some(list) => list
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(str::to_string)
            .collect(),
    };
    let dropped =
        drop_subtrees(&skeleton, &names).context("choosing the bones to drop (--drop)")?;
    let export = pinocchio_input(&skeleton, &dropped);

    let map_path = args
        .map
        .clone()
        .unwrap_or_else(|| args.out.with_file_name("joint_names.txt"));
    if map_path == args.out {
        bail!(
            "the joint map and the input skeleton would both be written to {}; pass --map",
            args.out.display()
        );
    }
    for out in [&args.out, &map_path] {
        if is_same_file(out, &input) {
            bail!(
                "{}: that is the input skeleton (--asf or --bvh); it would be overwritten",
                out.display()
            );
        }
    }
    write_atomic_creating_folder(&args.out, write_input_skeleton(&export.joints).as_bytes())
        .with_context(|| format!("writing the input skeleton to {}", args.out.display()))?;
    write_atomic_creating_folder(&map_path, export.map.write().as_bytes())
        .with_context(|| format!("writing the joint map to {}", map_path.display()))?;

    let dropped_names: Vec<&str> = (0..skeleton.len())
        .filter(|&k| export.dropped[k])
        .map(|k| skeleton.bones[k].name.as_str())
        .collect();
    eprintln!(
        "wrote {} joints to {} and the joint map to {}",
        export.joints.len(),
        args.out.display(),
        map_path.display()
    );
    if globals.verbose > 0 || !dropped_names.is_empty() {
        let list = if dropped_names.is_empty() {
            "none".to_string()
        } else {
            dropped_names.join(", ")
        };
        eprintln!("dropped bones: {list}");
    }
    Ok(())
}
