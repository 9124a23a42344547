//! `marionette pose`: every joint position per frame, as CSV or JSON; with `--gltf`, the glTF
//! skin's joints over the file's own clip (docs/gltf.md, "Import").
//!
//! The argument groups [`MotionArgs`] and [`RigArgs`] and the loader [`load_animation`] are
//! shared with `render`, so both commands read, adapt and report a rig the same way.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use marionette::formats::pinocchio::{FittedSkeleton, JointMap};
use marionette::render::gltf_character::GltfCharacter;
use marionette::rig::{FrameRange, JointMapping, Motion, Rig, RootPlacement, Skeleton, Timing};

use super::args::{GltfArgs, RetargetArg, RootMotionArg};
use super::capture::BvhArgs;
use super::character::report_adaptation;

/// The skeleton and motion to read.
#[derive(clap::Args, Debug, Clone)]
pub struct MotionArgs {
    /// The ASF skeleton (or --bvh, or --gltf).
    #[arg(long, value_name = "S.asf", required_unless_present_any = ["bvh", "gltf"])]
    pub asf: Option<PathBuf>,
    /// The AMC motion; without it (and without --bvh) the rest pose is used (frame 0).
    #[arg(long, value_name = "M.amc", requires = "asf")]
    pub amc: Option<PathBuf>,
    #[command(flatten)]
    pub bvh: BvhArgs,
    /// AMC frame numbers to use, half-open: `A..B`, `A..` or `..B` (a BVH's frame i is number
    /// i + 1; with --gltf, output frames of the clip at --fps).
    #[arg(long, value_name = "A..B")]
    pub frames: Option<FrameRange>,
}

/// Frame rates. `pose` prints every AMC frame unless `--fps` is given (a glTF clip: 30 fps
/// without it); `render` passes its default output rate to [`TimingArgs::timing`].
#[derive(clap::Args, Debug, Clone)]
pub struct TimingArgs {
    /// Output frame rate: resample the motion (slerp of rotations, lerp of the root) at this rate.
    #[arg(long, value_name = "FPS")]
    pub fps: Option<f64>,
    /// Frame rate of the capture (default: a BVH's Frame Time; 120 for an AMC, which does not
    /// say, CMU's rate).
    #[arg(long, value_name = "FPS")]
    pub source_fps: Option<f64>,
}

impl TimingArgs {
    /// The timing with `--fps`, or `default_fps` without it; `None` when neither is given.
    /// `recorded_fps` is the capture's own rate, when its file says.
    pub fn timing(
        &self,
        default_fps: Option<f64>,
        recorded_fps: Option<f64>,
    ) -> anyhow::Result<Option<Timing>> {
        let source = self
            .source_fps
            .or(recorded_fps)
            .unwrap_or(marionette::rig::motion::DEFAULT_SOURCE_FPS);
        match self.fps.or(default_fps) {
            None => Ok(None),
            Some(fps) => Ok(Some(Timing::new(source, fps)?)),
        }
    }
}

/// Adapting to a Pinocchio-fitted skeleton.
#[derive(clap::Args, Debug, Clone)]
pub struct RigArgs {
    /// Pinocchio's fitted skeleton (`skeleton.out`); coordinates become the mesh's.
    #[arg(long, value_name = "skeleton.out")]
    pub rig: Option<PathBuf>,
    /// Which ASF bone ends at each fitted joint (`joint_names.txt` format); inferred without it.
    #[arg(long, value_name = "FILE", requires = "rig")]
    pub joint_map: Option<PathBuf>,
    /// The mesh axis that points up in the rig's coordinates (`rig --up`): x, y, z, -x, -y or
    /// -z. The rig is turned so that axis becomes the capture's +Y, and the joints are printed
    /// in those turned coordinates (the floor is then `floor_y`).
    #[arg(
        long,
        value_name = "AXIS",
        allow_hyphen_values = true,
        default_value = "y",
        requires = "rig"
    )]
    pub up: marionette::fit::orient::Up,
    /// The mesh axis the character faces in the rig's coordinates (`rig --front`), across
    /// --up; turned to the capture's +Z with the rest.
    #[arg(
        long,
        value_name = "AXIS",
        allow_hyphen_values = true,
        requires = "rig"
    )]
    pub front: Option<marionette::fit::orient::Axis>,
    /// How the capture drives the fitted skeleton.
    #[arg(long, value_enum, default_value_t)]
    pub retarget: RetargetArg,
    /// Whether the root travels.
    #[arg(long, value_enum, default_value_t)]
    pub root_motion: RootMotionArg,
    /// For a rig fitted for another skeleton: plant the feet during the capture's foot
    /// contacts, or leave them free (docs/math.md §11.5).
    #[arg(long, value_enum, default_value_t)]
    pub feet: super::retarget_args::FeetArg,
}

/// What `pose` and `render` work from.
pub struct Animation {
    pub skeleton: Skeleton,
    /// `None` without `--amc`: the rest pose.
    pub motion: Option<Motion>,
    pub rig: Rig,
    pub root: RootPlacement,
    /// The capture's own frame rate, when its file records one (a BVH's Frame Time).
    pub recorded_fps: Option<f64>,
}

/// Reads the ASF (and AMC), builds the rig (adapted with `--rig`) and reports on stderr:
/// reader warnings, the largest bone turn of the adaptation with the `--retarget absolute`
/// suggestion in seed mode, and with `-v` the mapping and the dropped bones.
pub fn load_animation(
    motion_args: &MotionArgs,
    rig_args: &RigArgs,
    globals: &super::Globals,
) -> anyhow::Result<Animation> {
    let capture = motion_args
        .bvh
        .load_with(motion_args.asf.as_deref(), motion_args.amc.as_deref())?;
    let asf = &capture.asf;
    for warning in &asf.warnings {
        eprintln!("warning: {warning}");
    }
    let skeleton = Skeleton::from_asf(asf).context("building the skeleton")?;
    let motion = match &capture.amc {
        None => {
            if motion_args.frames.is_some() {
                bail!("--frames selects frames of a motion: pass --amc M.amc (or --bvh M.bvh)");
            }
            None
        }
        Some(amc) => {
            for warning in &amc.warnings {
                eprintln!("warning: {warning}");
            }
            let range = motion_args.frames.unwrap_or(FrameRange::ALL);
            Some(Motion::from_amc(&skeleton, amc, range).context("selecting frames (--frames)")?)
        }
    };

    let rig = match &rig_args.rig {
        None => Rig::unadapted(&skeleton),
        Some(path) => {
            let mut fitted =
                FittedSkeleton::load(path).context("reading the fitted skeleton (--rig)")?;
            let up = rig_args
                .up
                .facing_opt(rig_args.front)
                .map_err(anyhow::Error::msg)?;
            for joint in &mut fitted.joints {
                joint.position = up.to_y_up(joint.position);
            }
            let cross_text = rig_args
                .joint_map
                .as_ref()
                .and_then(|path| std::fs::read_to_string(path).ok())
                .filter(|text| marionette::rig::correspondence::is_correspondence_map(text));
            let mut unmatched = None;
            let mapping = match (&rig_args.joint_map, &cross_text) {
                (Some(map_path), None) => {
                    let map =
                        JointMap::load(map_path).context("reading the joint map (--joint-map)")?;
                    Some(
                        JointMapping::from_joint_map(&skeleton, &fitted, &map, map_path).context(
                            "checking the joint map against the ASF and the fitted skeleton",
                        )?,
                    )
                }
                (_, Some(_)) => None,
                // A rig fitted for another skeleton is driven across skeletons (docs/math.md §11).
                (None, None) => match JointMapping::infer(&skeleton, &fitted) {
                    Err(error @ marionette::rig::RigError::MappingImpossible { .. }) => {
                        unmatched = Some(error);
                        None
                    }
                    other => Some(other.context("matching the fitted joints to ASF bones")?),
                },
            };
            let rig = match mapping {
                Some(mapping) => {
                    Rig::adapt(&skeleton, &fitted, &mapping, rig_args.retarget.retarget())
                        .context("adapting the ASF skeleton to the fitted skeleton")?
                }
                None => {
                    let map = cross_text.as_deref().zip(rig_args.joint_map.as_deref());
                    marionette::rig::cross::across(&skeleton, &fitted, map).map_err(|cross| {
                        let why = format!("nor can it be driven across skeletons: {cross}");
                        match unmatched {
                            Some(error) => anyhow::anyhow!("{error}\n  {why}"),
                            None => anyhow::anyhow!("driving the rig across skeletons: {cross}"),
                        }
                    })?
                }
            };
            report_adaptation(&rig, globals);
            rig
        }
    };
    let mode = rig_args.root_motion.root_motion();
    let root = match &motion {
        Some(motion) => RootPlacement::new(&rig, motion, mode),
        None => RootPlacement::with_first_root(&rig, skeleton.root_position, mode),
    };
    Ok(Animation {
        skeleton,
        motion,
        rig,
        root,
        recorded_fps: capture.recorded_fps,
    })
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Format {
    #[default]
    Csv,
    Json,
}

/// Prints every joint position per frame: the root, then the end of every ASF bone in
/// bonedata order. Frames are the selected AMC frames, or samples at `--fps` (labelled with
/// their fractional AMC frame number). Coordinates are in ASF units, in metres with
/// `--meters`, or in the mesh's coordinates with `--rig`. With `--gltf`: the world position of
/// every joint node of the file's skins at each output frame of its clip (docs/gltf.md).
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub motion: MotionArgs,
    /// A glTF 2.0 character in place of --asf/--amc/--bvh/--rig, and its clip.
    #[command(flatten)]
    pub gltf: GltfArgs,
    /// With --gltf: one pose, at this clip time in seconds (from the clip's start), instead of
    /// every output frame.
    #[arg(
        long,
        value_name = "SECONDS",
        requires = "gltf",
        conflicts_with = "frames"
    )]
    pub time: Option<f64>,
    #[command(flatten)]
    pub rig: RigArgs,
    #[command(flatten)]
    pub timing: TimingArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// Convert ASF units to metres (CMU: x 0.0564444); not with --rig.
    #[arg(long, conflicts_with = "rig")]
    pub meters: bool,
}

/// At least 7 significant digits (10 here); exponent form for very small or large values.
fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v.is_finite() {
            "0".into()
        } else {
            format!("{v}")
        };
    }
    let magnitude = v.abs().log10().floor();
    if !(-4.0..15.0).contains(&magnitude) {
        return format!("{v:.9e}");
    }
    let decimals = (9.0 - magnitude).max(0.0) as usize;
    format!("{v:.decimals$}")
}

fn frame_label(frame: f64) -> String {
    if frame.fract() == 0.0 {
        format!("{frame:.0}")
    } else {
        number(frame)
    }
}

fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn json_number(v: f64) -> String {
    if v.is_finite() {
        number(v)
    } else {
        "null".into()
    }
}

pub fn run(args: Args, globals: &super::Globals) -> anyhow::Result<()> {
    if let Some(path) = &args.gltf.gltf {
        return run_gltf(&args, path);
    }
    if args.meters && args.rig.rig.is_some() {
        bail!("--meters converts ASF units; with --rig the coordinates are the mesh's");
    }
    let mut animation = load_animation(&args.motion, &args.rig, globals)?;
    let timing = args.timing.timing(None, animation.recorded_fps)?;
    if let Some(motion) = &animation.motion {
        let source_fps = args
            .timing
            .source_fps
            .or(animation.recorded_fps)
            .unwrap_or(marionette::rig::motion::DEFAULT_SOURCE_FPS);
        animation
            .rig
            .plan_feet(motion, source_fps, args.rig.feet.feet(), None);
        if globals.verbose > 0 {
            super::character::print_feet(&animation.rig, motion, &animation.root);
        }
    }
    let rig = &animation.rig;
    let factor = if args.meters {
        animation.skeleton.meters_per_unit
    } else {
        1.0
    };
    let order = rig.skeleton().bonedata_order().to_vec();
    let names: Vec<&str> = order
        .iter()
        .map(|&k| rig.skeleton().bones[k].name.as_str())
        .collect();

    // One (frame label, joint positions) per frame.
    let mut frames: Vec<(String, Vec<glam::DVec3>)> = Vec::new();
    match &animation.motion {
        None => {
            let rest = rig.rest_pose();
            frames.push((
                "0".into(),
                order.iter().map(|&k| rest.ends[k] * factor).collect(),
            ));
        }
        Some(motion) => {
            let mut local = motion.new_local_pose();
            let mut pose = rig.new_pose();
            let count = timing.map_or(motion.len(), |t| motion.sample_count(&t));
            for i in 0..count {
                match &timing {
                    None => motion.frame(i, &mut local),
                    Some(t) => motion.sample(i, t, &mut local),
                }
                rig.pose(&local, &animation.root, &mut pose);
                frames.push((
                    frame_label(local.frame),
                    order.iter().map(|&k| pose.ends[k] * factor).collect(),
                ));
            }
        }
    }

    let units = if args.rig.rig.is_some() {
        "mesh"
    } else if args.meters {
        "metres"
    } else {
        "asf"
    };
    let floor_y = animation.root.floor_height() * factor;
    print_frames(args.format, units, floor_y, &names, &frames)
}

/// Output frames per second of a glTF clip without `--fps` (`render`'s default).
const GLTF_FPS: f64 = 30.0;

/// `pose --gltf`: every joint of the file's skins (each once, in skin order, a skin's joints in
/// its order), at every output frame of the clip at `--fps` (`--frames A..B` of them), or at
/// `--time S`. A joint's position is its node's global translation, the scene's roots included.
/// A file without a skin gets the nodes its clip animates instead, and a note saying so.
fn run_gltf(args: &Args, path: &Path) -> anyhow::Result<()> {
    let m = &args.motion;
    if m.asf.is_some() || m.amc.is_some() || m.bvh.bvh.is_some() || args.rig.rig.is_some() {
        bail!("--gltf takes the place of --asf/--amc/--bvh/--rig; give one or the other");
    }
    if args.meters {
        bail!("--meters converts ASF units; glTF coordinates are already metres");
    }
    if args.timing.source_fps.is_some() {
        bail!("--source-fps is a capture's rate; a glTF clip's keys carry their own times");
    }
    let fps = args.timing.fps.unwrap_or(GLTF_FPS);
    let mut character = GltfCharacter::load_untextured(path, args.gltf.animation.as_deref(), fps)?;
    for warning in &character.asset.warnings {
        eprintln!("warning: {warning}");
    }
    for note in &character.asset.notes {
        eprintln!("note: {note}");
    }
    let joints = gltf_joints(&character)?;
    // (frame label, clip time): output frame numbers; `--time` is labelled `time * fps`.
    let times: Vec<(String, f64)> = match args.time {
        Some(seconds) => vec![(frame_label(seconds * fps), character.time_in_clip(seconds)?)],
        None => {
            if let Some(range) = m.frames {
                character.select_frames(range.start, range.end)?;
            }
            (0..character.frame_count())
                .map(|i| {
                    (
                        (character.frames.0 + i).to_string(),
                        character.frame_time(i),
                    )
                })
                .collect()
        }
    };
    let asset = &character.asset;
    let mut pose = asset.new_pose();
    let mut floor_y = f64::INFINITY;
    let frames: Vec<(String, Vec<glam::DVec3>)> = times
        .into_iter()
        .map(|(label, t)| {
            asset.pose_at(character.clip, t, &mut pose);
            let positions: Vec<glam::DVec3> = joints
                .iter()
                .map(|&n| pose.global[n].transform_point3(glam::DVec3::ZERO))
                .collect();
            floor_y = positions.iter().map(|p| p.y).fold(floor_y, f64::min);
            (label, positions)
        })
        .collect();
    let names: Vec<&str> = joints
        .iter()
        .map(|&n| asset.nodes[n].name.as_str())
        .collect();
    print_frames(args.format, "metres", floor_y, &names, &frames)
}

/// The nodes `pose --gltf` prints: every skin's joints, each once; without a skin, the nodes
/// the clip animates (in node order), with a note; neither is an error.
fn gltf_joints(character: &GltfCharacter) -> anyhow::Result<Vec<usize>> {
    let asset = &character.asset;
    let mut seen = vec![false; asset.nodes.len()];
    let mut joints = Vec::new();
    for &j in asset.skins.iter().flat_map(|s| &s.joints) {
        if seen.get_mut(j).is_some_and(|s| !std::mem::replace(s, true)) {
            joints.push(j);
        }
    }
    if !joints.is_empty() {
        return Ok(joints);
    }
    let Some(clip) = character.clip.map(|c| &asset.clips[c]) else {
        bail!(
            "{}: no skin and no animation: there are no joints to print",
            asset.path.display()
        );
    };
    for channel in &clip.channels {
        if let Some(s) = seen.get_mut(channel.node) {
            *s = true;
        }
    }
    let animated: Vec<usize> = (0..seen.len()).filter(|&n| seen[n]).collect();
    eprintln!(
        "note: {} has no skin; printing the {} nodes clip {:?} animates",
        asset.path.display(),
        animated.len(),
        clip.name
    );
    Ok(animated)
}

/// A CSV field: quoted (quotes doubled) when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

/// Writes `frames` (label, one position per name) to stdout as CSV or JSON.
fn print_frames(
    format: Format,
    units: &str,
    floor_y: f64,
    names: &[&str],
    frames: &[(String, Vec<glam::DVec3>)],
) -> anyhow::Result<()> {
    let mut out = String::new();
    match format {
        Format::Csv => {
            out.push_str("frame,joint,x,y,z\n");
            for (label, joints) in frames {
                for (name, p) in names.iter().zip(joints) {
                    let _ = writeln!(
                        out,
                        "{label},{},{},{},{}",
                        csv_field(name),
                        number(p.x),
                        number(p.y),
                        number(p.z)
                    );
                }
            }
        }
        Format::Json => {
            let _ = writeln!(out, "{{");
            let _ = writeln!(out, "  \"units\": \"{units}\",");
            let _ = writeln!(out, "  \"floor_y\": {},", json_number(floor_y));
            let joint_list: Vec<String> = names.iter().map(|n| json_string(n)).collect();
            let _ = writeln!(out, "  \"joints\": [{}],", joint_list.join(", "));
            let _ = writeln!(out, "  \"frames\": [");
            for (i, (label, joints)) in frames.iter().enumerate() {
                let positions: Vec<String> = joints
                    .iter()
                    .map(|p| {
                        format!(
                            "[{}, {}, {}]",
                            json_number(p.x),
                            json_number(p.y),
                            json_number(p.z)
                        )
                    })
                    .collect();
                let comma = if i + 1 < frames.len() { "," } else { "" };
                let _ = writeln!(
                    out,
                    "    {{\"frame\": {label}, \"positions\": [{}]}}{comma}",
                    positions.join(", ")
                );
            }
            let _ = writeln!(out, "  ]");
            let _ = writeln!(out, "}}");
        }
    }
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(out.as_bytes())
        .and_then(|()| stdout.flush())
        .context("writing the joint positions to stdout")?;
    Ok(())
}
