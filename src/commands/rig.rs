//! `marionette rig`: fits an ASF skeleton (or a Pinocchio input skeleton) into a closed mesh and
//! writes Pinocchio's three rig files, with bone heat weights (docs/rigging.md).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};

use marionette::files::{FolderLock, prepare_output_folder, write_atomic};
use marionette::fit::embed::{Fit, FitOptions, Pin, RigFiles, SkeletonSource, Stage, rig_files};
use marionette::fit::picture::front_view;
use marionette::formats::ObjMesh;
use marionette::formats::pinocchio::{JointMap, parse_input_skeleton};
use marionette::progress::{Progress, drawn};
use marionette::render::output::write_png;
use marionette::rig::Skeleton;
use marionette::rig::export::drop_subtrees;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The mesh (OBJ): one character, of one or more pieces (small holes, vertices split at
    /// seams, flipped faces and fins are read through), standing along +Y (or see --up),
    /// facing +Z (or see --front).
    #[arg(long, value_name = "M.obj")]
    pub mesh: PathBuf,
    /// The ASF skeleton whose rest pose is fitted.
    #[arg(long, value_name = "S.asf", required_unless_present_any = ["skeleton", "bvh"])]
    pub asf: Option<PathBuf>,
    /// A BVH whose rest pose is the skeleton to fit (in place of --asf; docs/formats.md, "BVH").
    #[arg(long, value_name = "M.bvh", conflicts_with_all = ["asf", "skeleton"])]
    pub bvh: Option<PathBuf>,
    /// A Pinocchio input skeleton instead of an ASF (`name x y z parent` lines). A
    /// `joint_names.txt` beside it names its joints and is written out again.
    #[arg(long, value_name = "skeleton_in.txt", conflicts_with_all = ["asf", "drop"])]
    pub skeleton: Option<PathBuf>,
    /// ASF bones whose whole subtrees to leave out, comma-separated. Default: none (the full
    /// skeleton fits; short side branches such as thumbs are placed after the search).
    #[arg(long, value_name = "bone,...")]
    pub drop: Option<String>,
    /// The folder to write skeleton.out, attachment.out and joint_names.txt into.
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub out: PathBuf,
    /// Also draw the fit into this PNG: the mesh from the front, the medial spheres (blue
    /// circles), their graph (orange) and the fitted skeleton (red), seen through the body.
    #[arg(long, value_name = "PATH.png")]
    pub debug_picture: Option<PathBuf>,
    /// The debug picture's width and height in pixels.
    #[arg(
        long,
        value_name = "PIXELS",
        default_value_t = 512,
        requires = "debug_picture"
    )]
    pub debug_picture_size: u32,
    /// Partial embeddings the search may expand before it gives up.
    #[arg(long, value_name = "N", default_value_t = FitOptions::default().search.max_nodes)]
    pub max_nodes: usize,
    /// The mesh axis that points up: x, y, z, -x, -y or -z (many exports are Z-up). The
    /// joints are written in the mesh's own coordinates.
    #[arg(
        long,
        value_name = "AXIS",
        allow_hyphen_values = true,
        default_value = "y"
    )]
    pub up: marionette::fit::orient::Up,
    /// The mesh axis the character faces, across --up: x, y, z, -x, -y or -z (default: +z,
    /// or the axis --up's turn takes to +z, -y for a Z-up export). Pinocchio's convention is
    /// facing +Z; a mesh facing another way fails the verdict's `feet_forward` without it.
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
    pub front: Option<marionette::fit::orient::Axis>,
    /// Seconds the search may run before it gives up.
    #[arg(long, value_name = "S", default_value_t = FitOptions::default().search.max_time.as_secs_f64())]
    pub max_seconds: f64,
    /// Fix a joint at a point in mesh coordinates: the ASF bone name (or input skeleton name)
    /// or the joint's index in skeleton.out. Repeatable. The search and the refinement keep it
    /// exactly there (docs/rigging.md, "Pins").
    #[arg(long, value_name = "JOINT=X,Y,Z")]
    pub pin: Vec<String>,
    /// A fit that fails its self-checks (fit_report.json) is a warning, exit 0, instead of an
    /// error.
    #[arg(long)]
    pub accept_poor_fit: bool,
    /// Keep the skeleton's own proportions and pose: no rescaling to the mesh's crotch and
    /// neck, no arms turned (docs/rigging.md, "Anatomy"). For a mesh whose measurement misleads,
    /// such as a skirt read as the crotch.
    #[arg(long)]
    pub keep_proportions: bool,
}

/// `JOINT=X,Y,Z`.
fn parse_pin(text: &str) -> anyhow::Result<Pin> {
    let expected =
        "expected JOINT=X,Y,Z (a joint name or index, then three numbers in mesh coordinates)";
    let Some((joint, point)) = text.split_once('=') else {
        bail!("--pin {text}: no `=`; {expected}");
    };
    let joint = joint.trim();
    if joint.is_empty() {
        bail!("--pin {text}: no joint before `=`; {expected}");
    }
    let numbers: Vec<&str> = point.split(',').map(str::trim).collect();
    let parsed: Vec<f64> = numbers
        .iter()
        .filter_map(|n| n.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect();
    if numbers.len() != 3 || parsed.len() != 3 {
        bail!("--pin {text}: `{point}` is not three finite numbers; {expected}");
    }
    Ok(Pin {
        joint: joint.to_string(),
        position: glam::DVec3::new(parsed[0], parsed[1], parsed[2]),
    })
}

/// The stages of a fit in the order `rig_files` reports them (fit/embed.rs), for the spinner's
/// "stage under way".
const STAGES: [Stage; 5] = [
    Stage::Discretize,
    Stage::Graph,
    Stage::Search,
    Stage::Refine,
    Stage::Weights,
];

pub fn run(args: Args, globals: &super::Globals) -> anyhow::Result<()> {
    let clock = Instant::now();
    let obj = ObjMesh::load(&args.mesh).context("reading the mesh (--mesh)")?;
    for warning in &obj.warnings {
        eprintln!("warning: {warning}");
    }
    let options = fit_options(&args)?;
    let files = {
        // `rig` has no --quiet: its stage lines are its log, above the spinner on a terminal.
        let progress = Progress::stages(STAGES.len() as u64, "rig", drawn(false));
        progress.say(STAGES[0].name());
        let mut report = |stage: Stage, took: Duration| {
            progress.line(&format!(
                "rig: {:<34} {:8.1} ms",
                stage.name(),
                took.as_secs_f64() * 1e3
            ));
            progress.step();
            if let Some(next) = STAGES.iter().position(|&s| s == stage).map(|k| k + 1)
                && let Some(next) = STAGES.get(next)
            {
                progress.say(next.name());
            }
        };
        fit(&args, &obj, &options, &mut report)?
    };
    let report_path = write_rig_files(&args, &files)?;
    let fit = &files.fit;
    if let Some(path) = &args.debug_picture {
        let picture = front_view(&obj.positions, &obj.triangles, fit, args.debug_picture_size);
        write_png(path, &picture)
            .with_context(|| format!("writing the debug picture {}", path.display()))?;
        eprintln!(
            "rig: drew the spheres, graph and skeleton into {}",
            path.display()
        );
    }
    eprintln!(
        "rig: fitted {} joints ({} in the search) into {} in {:.2} s; wrote {}",
        fit.joints.len(),
        fit.figures.reduced_joints,
        args.mesh.display(),
        clock.elapsed().as_secs_f64(),
        args.out.display()
    );
    if let Some(line) = fit.report.mesh.line() {
        eprintln!("rig: {line}");
    }
    let garments = fit.report.mesh.garment_pieces;
    if fit.report.sheets > garments {
        eprintln!(
            "rig: {} open sheet(s) enclosing no volume (hair cards, eyelashes) left out of the fit; their vertices are weighted with the rest",
            fit.report.sheets - garments
        );
    }
    if garments > 0 {
        eprintln!(
            "rig: {garments} garment(s) (open pieces the body passes through: a dress, a jacket) left out of the fit; their vertices are weighted with the rest"
        );
    }
    if let Some(bridges) = &fit.report.bridges {
        eprintln!("rig: {}", bridges.line());
    }
    if let Some(proportions) = &fit.report.proportions {
        eprintln!("rig: {}", proportions.line());
    }
    print_arms(
        "arms turned to the mesh's pose before fitting again",
        &fit.report.arms_turned,
        |joint, degrees| format!("about `{joint}` by {degrees:.0} degrees"),
    );
    print_arms(
        "arms stretched to the extremities their leaves stopped short of",
        &fit.report.arms_stretched,
        |joint, factor| format!("about `{joint}` x{factor:.2}"),
    );
    for (joint, from, to) in &fit.report.limbs_bent {
        eprintln!(
            "rig: `{joint}` moved to where its limb narrows, from {:.0} % to {:.0} % of the limb",
            100.0 * from,
            100.0 * to
        );
    }
    if let Some(p) = fit.report.head_held {
        eprintln!(
            "rig: the head chain bent into the face; fitted again with the head's leaf held above the middle of the head, at {:.4},{:.4},{:.4}",
            p.x, p.y, p.z
        );
    }
    if let Some(lift) = fit.report.spine_lifted {
        eprintln!(
            "rig: the trunk lifted by {:.1} % of the height to the top of the head its leaf stopped short of",
            100.0 * lift
        );
    }
    if fit.report.hips_parted {
        eprintln!(
            "rig: the hips lay together in one solid mass (a skirt or robe over the legs); put at the rest skeleton's offsets from the root"
        );
    }
    if globals.verbose > 0 {
        print_figures(fit);
    }
    verdict(&files.fit.report, &report_path, args.accept_poor_fit)
}

/// The fit's limits and pins from the command line, each checked.
fn fit_options(args: &Args) -> anyhow::Result<FitOptions> {
    if !(args.max_seconds > 0.0 && args.max_seconds.is_finite()) {
        bail!(
            "--max-seconds: expected a positive number of seconds, found {}",
            args.max_seconds
        );
    }
    if !(16..=8192).contains(&args.debug_picture_size) {
        bail!(
            "--debug-picture-size: expected 16 to 8192 pixels, found {}",
            args.debug_picture_size
        );
    }
    let mut options = FitOptions::default();
    options.search.max_nodes = args.max_nodes;
    options.search.max_time = Duration::from_secs_f64(args.max_seconds);
    options.up = args.up.facing_opt(args.front).map_err(anyhow::Error::msg)?;
    options.anatomy = !args.keep_proportions;
    options.pins = args
        .pin
        .iter()
        .map(|p| parse_pin(p))
        .collect::<anyhow::Result<_>>()?;
    Ok(options)
}

/// The skeleton to fit (an input skeleton with its joint map, or an ASF or BVH less the
/// dropped subtrees) fitted into `obj`.
fn fit(
    args: &Args,
    obj: &ObjMesh,
    options: &FitOptions,
    progress: &mut dyn FnMut(Stage, Duration),
) -> anyhow::Result<RigFiles> {
    let what = format!("fitting the skeleton into {}", args.mesh.display());
    if let Some(path) = &args.skeleton {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading the input skeleton {}", path.display()))?;
        let joints =
            parse_input_skeleton(&text, path).context("reading the input skeleton (--skeleton)")?;
        let map_path = path.with_file_name("joint_names.txt");
        let map = if map_path.is_file() {
            Some(JointMap::load(&map_path).context("reading the joint map beside --skeleton")?)
        } else {
            None
        };
        if let Some(map) = &map
            && map.entries.len() != joints.len()
        {
            bail!(
                "{}: {} entries for the {} joints of {}: the joint map beside --skeleton must describe it",
                map_path.display(),
                map.entries.len(),
                joints.len(),
                path.display()
            );
        }
        let source = SkeletonSource::Input {
            joints: &joints,
            map: map.as_ref(),
        };
        return rig_files(obj, source, options, progress).context(what);
    }
    if args.asf.is_none() && args.bvh.is_none() {
        bail!("pass --asf S.asf, --bvh M.bvh or --skeleton skeleton_in.txt");
    }
    let asf =
        super::capture::load_capture(args.asf.as_deref(), None, args.bvh.as_deref(), None)?.asf;
    for warning in &asf.warnings {
        eprintln!("warning: {warning}");
    }
    let skeleton = Skeleton::from_asf(&asf).context("building the skeleton")?;
    let names: Vec<String> = args
        .drop
        .as_deref()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty() && *s != "none")
        .map(str::to_string)
        .collect();
    let dropped =
        drop_subtrees(&skeleton, &names).context("choosing the bones to drop (--drop)")?;
    let source = SkeletonSource::Asf {
        skeleton: &skeleton,
        dropped: &dropped,
    };
    rig_files(obj, source, options, progress).context(what)
}

/// skeleton.out, attachment.out, fit_report.json and joint_names.txt in `--out`, under its
/// lock; the report's path.
fn write_rig_files(args: &Args, files: &RigFiles) -> anyhow::Result<PathBuf> {
    prepare_output_folder(&args.out)
        .with_context(|| format!("creating the output folder {}", args.out.display()))?;
    let _lock = FolderLock::acquire(&args.out)
        .with_context(|| format!("locking the output folder {}", args.out.display()))?;
    write(&args.out.join("skeleton.out"), &files.skeleton)?;
    write(&args.out.join("attachment.out"), &files.attachment)?;
    let report_path = args.out.join("fit_report.json");
    write(&report_path, &files.fit.report.to_json())?;
    match &files.joint_names {
        Some(text) => write(&args.out.join("joint_names.txt"), text)?,
        None => eprintln!(
            "rig: no joint_names.txt written: the input skeleton's joints have no bone names (put a joint_names.txt beside --skeleton)"
        ),
    }
    Ok(report_path)
}

/// One stderr line listing the arms the fit changed (`what`), each as `each(joint, figure)`;
/// nothing when there are none.
fn print_arms(what: &str, arms: &[(String, f64)], each: impl Fn(&str, f64) -> String) {
    if arms.is_empty() {
        return;
    }
    let list: Vec<String> = arms.iter().map(|(joint, v)| each(joint, *v)).collect();
    eprintln!("rig: {what}: {}", list.join(", "));
}

/// `-v`: the fit's figures and the time of each stage.
fn print_figures(fit: &Fit) {
    let f = &fit.figures;
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let t = &fit.timings;
    eprintln!(
        "  octree cells      {:>10} ({} leaves)",
        f.octree_cells, f.octree_leaves
    );
    eprintln!("  spheres           {:>10}", f.spheres);
    eprintln!("  graph edges       {:>10}", f.graph_edges);
    eprintln!(
        "  search nodes      {:>10} (cost {:.4})",
        f.search_nodes, f.search_cost
    );
    eprintln!(
        "  energy            {:>10.4} -> {:.4}",
        f.energy_before, f.energy_after
    );
    eprintln!("  distance field    {:8.1} ms", ms(t.distance_field));
    eprintln!("  spheres           {:8.1} ms", ms(t.spheres));
    eprintln!("  graph             {:8.1} ms", ms(t.graph));
    eprintln!("  mirror plane      {:8.1} ms", ms(t.symmetry));
    eprintln!("  search            {:8.1} ms", ms(t.search));
    eprintln!("  refinement        {:8.1} ms", ms(t.refine));
    eprintln!("  fit report        {:8.1} ms", ms(t.checks));
    eprintln!("  weights           {:8.1} ms", ms(t.weights));
    eprintln!("  total             {:8.1} ms", ms(t.total()));
}

/// The verdict line; a poor fit is an error (exit 1) unless `--accept-poor-fit`. The files are
/// written either way, so that they can be looked at.
fn verdict(
    report: &marionette::fit::report::FitReport,
    report_path: &Path,
    accept: bool,
) -> anyhow::Result<()> {
    let line = report.verdict_line();
    if report.passed() {
        eprintln!("rig: {line}");
        return Ok(());
    }
    let others: Vec<&str> = report.failures().skip(1).map(|c| c.name).collect();
    let more = if others.is_empty() {
        String::new()
    } else {
        format!(" (also failed: {})", others.join(", "))
    };
    let written = format!(
        "the rig files were written anyway, for looking at, beside {}{more}",
        report_path.display()
    );
    if accept {
        eprintln!("warning: rig: {line}\n  {written}; accepted (--accept-poor-fit)");
        Ok(())
    } else {
        bail!("rig: {line}\n  {written}; pass --accept-poor-fit to accept this fit")
    }
}

fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    write_atomic(path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))
}
