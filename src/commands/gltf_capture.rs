//! `render --gltf FILE --asf S.asf --amc M.amc` (or `--bvh M.bvh`): a capture of another
//! skeleton driving the file's skin (docs/gltf.md, "Driven by a capture"; docs/math.md §11.7),
//! with the reports of a rig driven across skeletons: one line on stderr, `-v` the
//! correspondence table and the feet, `--joint-map` and `--print-joint-map` as for a fitted
//! `skeleton.out`.

use std::path::Path;

use anyhow::Context as _;

use marionette::render::gltf_character::GltfCharacter;
use marionette::rig::{FrameRange, Motion, Skeleton};

use super::Globals;
use super::args::CharacterSource;
use super::character::{print_feet, write_joint_map};

/// Loads `path` and drives its skin by the capture `source` names; `--frames A..B` are the
/// capture's frame numbers, as for an OBJ character.
/// `report` prints the file's warnings and notes (`render`'s `report_gltf`).
pub fn load_driven(
    path: &Path,
    source: &CharacterSource,
    globals: &Globals,
    report: impl Fn(&GltfCharacter),
) -> anyhow::Result<GltfCharacter> {
    let files = &source.files;
    let capture = files
        .bvh
        .load_with(files.asf.as_deref(), files.amc.as_deref())?;
    for warning in &capture.asf.warnings {
        eprintln!("warning: {warning}");
    }
    let source_fps = capture.source_fps(files.motion.source_fps);
    let Some(amc) = capture.amc else {
        anyhow::bail!("expected a motion: --amc M.amc, or --bvh M.bvh");
    };
    let skeleton = Skeleton::from_asf(&capture.asf).context("building the capture's skeleton")?;
    let motion = Motion::from_amc(
        &skeleton,
        &amc,
        files.motion.frames.unwrap_or(FrameRange::ALL),
    )?;
    let map = match &files.joint_map {
        Some(map) => Some((
            std::fs::read_to_string(map).with_context(|| {
                format!("reading the joint map (--joint-map {})", map.display())
            })?,
            map.clone(),
        )),
        None => None,
    };
    let mut character = GltfCharacter::load(path, None, files.motion.fps)?;
    report(&character);
    character.drive_with(
        &skeleton,
        motion,
        map.as_ref()
            .map(|(text, path)| (text.as_str(), path.as_path())),
        files.motion.root_motion.root_motion(),
        source_fps,
        files.cross.feet.feet(),
    )?;
    let Some(capture) = character.capture.as_deref() else {
        anyhow::bail!("{}: the capture did not attach", path.display());
    };
    eprintln!("{}", capture.summary());
    let rig = &capture.drive.rig;
    if let Some(table) = rig.cross_table() {
        if globals.verbose > 0 {
            eprint!("correspondence (target joint = end of source bone):\n{table}");
            print_feet(rig, &capture.motion, &capture.root);
        }
        if let Some(out) = &files.cross.print_joint_map {
            write_joint_map(out, table)?;
        }
    }
    Ok(character)
}
