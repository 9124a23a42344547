//! `marionette export-gltf`: the rigged, animated character as one glTF 2.0 asset (mesh, skin,
//! animation) for Blender, three.js, Godot or a game engine (docs/gltf.md).

use std::path::PathBuf;

use anyhow::Context as _;

use marionette::export::gltf::{GltfFormat, write_gltf};

use super::Globals;
use super::args::CharacterArgs;
use super::character::load_character;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub inputs: CharacterArgs,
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
    let character = load_character(&args.inputs, globals)?;
    let summary = write_gltf(&character, &args.out)
        .with_context(|| format!("writing {}", args.out.display()))?;
    if !args.quiet {
        let files: Vec<String> = summary
            .files
            .iter()
            .map(|f| f.display().to_string())
            .collect();
        println!(
            "{} joints, {} vertices, {} triangles, {} keyframes ({:.2} s at {} fps) -> {}",
            summary.joints,
            summary.vertices,
            summary.triangles,
            summary.keyframes,
            summary.duration,
            args.inputs.motion.fps,
            files.join(" and ")
        );
    }
    Ok(())
}
