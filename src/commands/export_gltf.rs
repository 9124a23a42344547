//! `marionette export-gltf`: the rigged, animated character as one glTF 2.0 asset (mesh, skin,
//! animation) for Blender, three.js, Godot or a game engine (docs/gltf.md); `--gltf FILE`
//! re-exports a glTF character (its skin, joints, inverse binds and one clip) through the same
//! writer.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use marionette::export::figure::write_figure_gltf;
use marionette::export::gltf::{GltfFormat, GltfSummary, write_gltf};
use marionette::files::is_same_file;
use marionette::formats::gltf::{Figure, GltfAsset};

use super::Globals;
use super::args::{CharacterSource, Source};
use super::character::load_character;
use super::render::report_asset;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub source: CharacterSource,
    /// The asset: NAME.glb (binary), or NAME.gltf (JSON, with NAME.bin beside it).
    #[arg(long, value_name = "character.glb")]
    pub out: PathBuf,
    /// No summary line.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: Args, globals: &Globals) -> anyhow::Result<()> {
    // A wrong extension is reported before any input is read.
    GltfFormat::of(&args.out)?;
    let inputs = match args.source.source("--mesh/--rig/--weights/--asf/--amc")? {
        Source::Files(inputs) => *inputs,
        Source::Gltf(path) => return run_gltf(&args, path),
        Source::GltfCapture(path) => anyhow::bail!(
            "{}: exporting a glTF skin driven by a capture is not built; `render --gltf` draws it (docs/gltf.md, \"Driven by a capture\")",
            path.display()
        ),
    };
    let character = load_character(&inputs, globals)?;
    let summary = write_gltf(&character, &args.out)
        .with_context(|| format!("writing {}", args.out.display()))?;
    if !args.quiet {
        println!(
            "{} joints, {} vertices, {} triangles, {} keyframes ({:.2} s at {} fps) -> {}",
            summary.joints,
            summary.vertices,
            summary.triangles,
            summary.keyframes,
            summary.duration,
            inputs.files.motion.fps,
            files(&summary)
        );
    }
    Ok(())
}

/// `export-gltf --gltf IN`: the file's figure and its clip (`--animation`, the first by
/// default) with its own keys; `--fps` and `--frames` do not apply (the keys are copied, not
/// resampled).
fn run_gltf(args: &Args, path: &Path) -> anyhow::Result<()> {
    let motion = &args.source.files.motion;
    if motion.frames.is_some() {
        anyhow::bail!(
            "--frames: export-gltf --gltf copies the clip's own keys; it does not cut or resample them"
        );
    }
    if is_same_file(path, &args.out) {
        anyhow::bail!(
            "--out {}: that is the input file; the export would overwrite it",
            args.out.display()
        );
    }
    let asset = GltfAsset::load(path)?;
    report_asset(&asset);
    let clip = match args.source.gltf.animation.as_deref() {
        Some(choice) => Some(asset.clip_index(choice)?),
        None => (!asset.clips.is_empty()).then_some(0),
    };
    let figure = Figure::from_asset(&asset);
    let summary = write_figure_gltf(&asset, &figure, clip, &args.out)
        .with_context(|| format!("writing {}", args.out.display()))?;
    if !args.quiet {
        let clip = clip.map_or("no clip".to_string(), |c| {
            format!("clip {:?}", asset.clips[c].name)
        });
        println!(
            "{} joints, {} vertices, {} triangles, {clip} ({} keys at most, {:.2} s) -> {}",
            summary.joints,
            summary.vertices,
            summary.triangles,
            summary.keyframes,
            summary.duration,
            files(&summary)
        );
    }
    Ok(())
}

fn files(summary: &GltfSummary) -> String {
    let files: Vec<String> = summary
        .files
        .iter()
        .map(|f| f.display().to_string())
        .collect();
    files.join(" and ")
}
