//! Loading the character for `render`, `skin` and `export-gltf` (rigging the mesh first when
//! no rig files are given), and the reports on stderr that go with it (reader warnings, the
//! adaptation and its retarget advice), shared with `pose`.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context as _;

use marionette::character::{Character, CharacterParts, CharacterSpec};
use marionette::fit::embed::{FitOptions, SkeletonSource, Stage, rig_files};
use marionette::fit::orient::Up;
use marionette::formats::ObjMesh;
use marionette::formats::amc::Amc;
use marionette::formats::asf::Asf;
use marionette::formats::pinocchio::{Attachment, FittedSkeleton, JointMap};
use marionette::rig::{Retarget, Rig, Skeleton};

use super::Globals;
use super::args::{CharacterArgs, RIGGED_JOINT_MAP};
use super::capture::Capture;
use super::retarget_args::FeetArg;

/// Above this per-bone angle of `A` (degrees) the seed method carries a visible rest-pose
/// difference into every frame, so `pose` and `render` suggest `--retarget absolute` (and
/// `--retarget auto` takes it).
pub const SUGGEST_ABSOLUTE_DEGREES: f64 = marionette::rig::AUTO_SEED_MAX_DEGREES;

/// Loads the character and reports what the user should know (warnings, the retarget advice).
/// Without `--rig` and `--weights`, the mesh is rigged here first, as `marionette rig` does.
pub fn load_character(args: &CharacterArgs, globals: &Globals) -> anyhow::Result<Character> {
    let capture = args
        .files
        .bvh
        .load_with(args.files.asf.as_deref(), args.files.amc.as_deref())?;
    let spec = args.spec(capture.source_fps(args.files.motion.source_fps))?;
    let Capture {
        asf,
        amc: Some(amc),
        ..
    } = capture
    else {
        anyhow::bail!("expected a motion: --amc M.amc, or --bvh M.bvh");
    };
    let mut character = if args.files.rig.is_some() {
        Character::load_with_capture(&spec, asf, amc)?
    } else {
        let parts = rig_here(args, &spec, asf, amc, globals)?;
        Character::from_parts(parts, &spec)?
    };
    if args.files.cross.feet != FeetArg::default() {
        character.set_feet(args.files.cross.feet.feet());
    }
    for warning in &character.warnings {
        eprintln!("warning: {warning}");
    }
    report_adaptation(&character.rig, globals);
    report_feet(&character, globals);
    if let Some(path) = &args.files.cross.print_joint_map {
        let Some(table) = character.rig.cross_table() else {
            anyhow::bail!(
                "--print-joint-map {}: {} was fitted from the clip's own skeleton, so there is no correspondence across skeletons to write (its mapping is joint_names.txt's)",
                path.display(),
                spec.rig.display()
            );
        };
        write_joint_map(path, table)?;
    }
    Ok(character)
}

/// `--print-joint-map FILE`: writes the correspondence `table` (atomically, like every other
/// output) and says so.
pub fn write_joint_map(path: &Path, table: &str) -> anyhow::Result<()> {
    marionette::files::write_atomic(path, table.as_bytes()).with_context(|| {
        format!(
            "writing the joint map (--print-joint-map {})",
            path.display()
        )
    })?;
    eprintln!("retarget: wrote the correspondence to {}", path.display());
    Ok(())
}

/// Reports the adaptation on stderr: with `-v` the mapping, the dropped bones and `s`; always
/// the largest bone turn, with the `--retarget absolute` suggestion in seed mode.
pub fn report_adaptation(rig: &Rig, globals: &Globals) {
    if let Some(table) = rig.cross_table() {
        eprintln!(
            "retarget: the rig's skeleton ({} joints) is not the clip's: each matched bone follows the clip's global rotation (docs/math.md §11), root travel scaled by the legs, s = {:.6}",
            rig.len(),
            rig.scale()
        );
        if globals.verbose > 0 {
            eprint!("correspondence (target joint = end of source bone):\n{table}");
        }
        return;
    }
    let skeleton = rig.skeleton();
    let name = |k: usize| skeleton.bones.get(k).map_or("?", |b| b.name.as_str());
    if let (true, Some(mapping)) = (globals.verbose > 0, rig.mapping()) {
        eprintln!("mapping (fitted joint = end of ASF bone):");
        for (j, &k) in mapping.bone_of_joint.iter().enumerate() {
            eprintln!("  {j:>3} = {}", name(k));
        }
        let dropped: Vec<&str> = mapping.dropped_bones().into_iter().map(name).collect();
        if dropped.is_empty() {
            eprintln!("dropped bones: none");
        } else {
            eprintln!("dropped bones: {}", dropped.join(", "));
        }
        eprintln!(
            "root travel scale s = {:.6} (the legs', docs/math.md eq. (10a))",
            rig.scale()
        );
    }
    match rig.largest_adaptation() {
        None => {
            eprintln!(
                "adaptation: no bone turns (the fitted skeleton has the ASF's rest directions)"
            );
            if rig.chosen_by_auto() {
                report_auto(rig.retarget(), 0.0, "no bone");
            }
        }
        Some((k, angle)) => {
            let degrees = angle.to_degrees();
            eprintln!("adaptation: largest bone turn {degrees:.1}° ({})", name(k));
            if rig.chosen_by_auto() {
                report_auto(rig.retarget(), degrees, name(k));
            }
            if rig.retarget() == Some(Retarget::Seed) && degrees > SUGGEST_ABSOLUTE_DEGREES {
                eprintln!(
                    "hint: `{}` turns {degrees:.1}° from the capture's rest pose to the mesh's; the seed method keeps that \
                     difference in every frame (arms or legs may cross); try --retarget absolute",
                    name(k)
                );
            }
        }
    }
}

/// The one stderr line of `--retarget auto`: the method it took and why (docs/math.md §4.4).
fn report_auto(method: Option<Retarget>, degrees: f64, bone: &str) {
    if method == Some(Retarget::Seed) {
        eprintln!(
            "retarget: auto took seed: the largest bone turn between the capture's rest pose and the mesh's is \
             {degrees:.1}° ({bone}), at most {SUGGEST_ABSOLUTE_DEGREES}°, where seed and absolute agree closely"
        );
    } else {
        eprintln!(
            "retarget: auto took absolute: the largest bone turn between the capture's rest pose and the mesh's is \
             {degrees:.1}° ({bone}), over {SUGGEST_ABSOLUTE_DEGREES}°, which seed would keep in every frame \
             (--retarget seed to have it anyway)"
        );
    }
}

/// Reads the inputs and fits the whole ASF skeleton into the mesh, with the weights: the
/// files `marionette rig` would write, kept in memory. Says so, and how long it took.
fn rig_here(
    args: &CharacterArgs,
    spec: &CharacterSpec,
    asf: Asf,
    amc: Amc,
    globals: &Globals,
) -> anyhow::Result<CharacterParts> {
    let obj = ObjMesh::load(&args.mesh).context("reading the mesh (--mesh)")?;
    let skeleton = Skeleton::from_asf(&asf).context("building the skeleton")?;
    let dropped = vec![false; skeleton.len()];
    eprintln!(
        "rig: no --rig/--weights given, so fitting {} into {} first",
        spec.asf.display(),
        args.mesh.display()
    );
    let clock = Instant::now();
    let verbose = globals.verbose > 0;
    let mut progress = |stage: Stage, took: Duration| {
        if verbose {
            eprintln!(
                "rig: {:<34} {:8.1} ms",
                stage.name(),
                took.as_secs_f64() * 1e3
            );
        }
    };
    let source = SkeletonSource::Asf {
        skeleton: &skeleton,
        dropped: &dropped,
    };
    // Fitted in the file's own axes, as `rig --up` writes them; `Character::from_parts` turns
    // mesh and rig up together.
    let options = FitOptions {
        up: spec.up,
        ..FitOptions::default()
    };
    let files = rig_files(&obj, source, &options, &mut progress).with_context(|| {
        format!(
            "rigging {} (or pass a rig: --rig skeleton.out --weights attachment.out)",
            args.mesh.display()
        )
    })?;
    eprintln!(
        "rig: fitted {} joints and computed their weights in {:.2} s; `marionette rig --mesh {} {} --out DIR` \
         writes them for --rig, --weights and --joint-map next time",
        files.fit.joints.len(),
        clock.elapsed().as_secs_f64(),
        args.mesh.display(),
        capture_flag(args, spec.up),
    );
    // The fit's self-checks (docs/rigging.md, "The fit report"): a poor fit is rendered
    // anyway, being in memory only, but not silently.
    let report = &files.fit.report;
    if report.passed() {
        eprintln!("rig: {}", report.verdict_line());
    } else {
        eprintln!(
            "warning: rig: {} (`marionette rig` writes fit_report.json and takes --pin)",
            report.verdict_line()
        );
    }
    let fitted = FittedSkeleton::parse(&files.skeleton, &spec.rig)?;
    let attachment = Attachment::parse(&files.attachment, &spec.weights, fitted.joints.len())?;
    let joint_map = match &files.joint_names {
        Some(text) => {
            let label = Path::new(RIGGED_JOINT_MAP);
            Some((JointMap::parse(text, label)?, label.to_path_buf()))
        }
        None => None,
    };
    Ok(CharacterParts {
        obj,
        attachment,
        fitted,
        asf,
        amc,
        joint_map,
    })
}

/// `--asf S.asf` or `--bvh M.bvh`, as the user typed it, and the flags of `up` (`--up`,
/// `--front`) when it is not the default, for the hint to run `rig`.
fn capture_flag(args: &CharacterArgs, up: Up) -> String {
    let capture = match (&args.files.bvh.bvh, &args.files.asf) {
        (Some(bvh), _) => format!("--bvh {}", bvh.display()),
        (None, asf) => format!("--asf {}", asf.clone().unwrap_or_default().display()),
    };
    match up.flags() {
        flags if flags.is_empty() => capture,
        flags => format!("{capture} {flags}"),
    }
}

/// `-v` on a rig of another skeleton: the feet over the capture's contacts, their height
/// above the target's floor and their sliding (docs/math.md §11.5).
fn report_feet(character: &Character, globals: &Globals) {
    if globals.verbose > 0 {
        print_feet(&character.rig, &character.motion, &character.root);
    }
}

/// The `feet:` line of `-v` for a rig driven across skeletons (nothing for other rigs).
pub fn print_feet(
    rig: &Rig,
    motion: &marionette::rig::Motion,
    root: &marionette::rig::RootPlacement,
) {
    let Some(r) = rig.cross_foot_report(motion, root) else {
        if rig.cross_table().is_some() {
            eprintln!(
                "feet: not planted: the target has no ankle two joints below each hip that corresponds to the clip's"
            );
        }
        return;
    };
    let planted = if rig.feet_planted() {
        "planted"
    } else {
        "free"
    };
    eprintln!(
        "feet ({planted}): over {} contacts of the capture's ankles, height above the floor {:.2} % of the leg ({:.4}), sliding {:.2} % of the stride ({:.4} of {:.4})",
        r.contacts,
        100.0 * r.height_fraction(),
        r.contact_height,
        100.0 * r.sliding_fraction(),
        r.sliding,
        r.stride,
    );
}
