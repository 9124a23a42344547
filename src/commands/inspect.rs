//! `marionette inspect --gltf FILE`: what a glTF character holds, before anything is drawn:
//! its clips (length, channels, interpolations), skins and joints, meshes, materials (what is
//! drawn and what is ignored) and the notes of what is not supported (docs/gltf.md, "Import").

use std::path::PathBuf;
use std::time::Instant;

use marionette::formats::gltf::{Figure, GltfAsset};

use super::Globals;

#[derive(clap::Args)]
pub struct Args {
    /// The glTF 2.0 file (.glb, or .gltf with its buffers beside it).
    #[arg(long, value_name = "FILE.glb")]
    pub gltf: PathBuf,
}

pub fn run(args: Args, globals: &Globals) -> anyhow::Result<()> {
    let clock = Instant::now();
    let asset = GltfAsset::load(&args.gltf)?;
    let figure = Figure::from_asset(&asset);
    let took = clock.elapsed();
    for warning in &asset.warnings {
        eprintln!("warning: {warning}");
    }
    if globals.verbose > 0 {
        eprintln!("loaded in {:.1} ms", took.as_secs_f64() * 1e3);
    }
    print!("{}", describe(&asset, &figure));
    Ok(())
}

/// The report `inspect` prints (also what `--list` of the other commands shows).
pub fn describe(asset: &GltfAsset, figure: &Figure) -> String {
    let mut out = String::new();
    let mut line = |text: String| {
        out.push_str(&text);
        out.push('\n');
    };
    line(format!("{}:", asset.path.display()));
    line(format!("animations: {}", asset.clips.len()));
    for (i, clip) in asset.clips.iter().enumerate() {
        let mut kinds: Vec<&str> = clip
            .channels
            .iter()
            .map(|c| c.interpolation.name())
            .collect();
        kinds.sort_unstable();
        kinds.dedup();
        line(format!(
            "  {i:>2} {:<20} {:8.3} s  ({:.3}..{:.3}), {} channels, {}",
            clip.name,
            clip.duration(),
            clip.start,
            clip.end,
            clip.channels.len(),
            kinds.join("/")
        ));
    }
    line(format!("skins: {}", asset.skins.len()));
    for skin in &asset.skins {
        let names: Vec<&str> = skin
            .joints
            .iter()
            .map(|&n| asset.nodes[n].name.as_str())
            .collect();
        line(format!(
            "  {} ({} joints): {}",
            skin.name,
            skin.joints.len(),
            names.join(", ")
        ));
    }
    line(format!(
        "meshes: {} drawn ({} vertices, {} triangles, {} palette entries, up to {} influences)",
        asset.meshes.len(),
        figure.positions.len(),
        figure.triangles.len(),
        figure.palette.len(),
        figure.max_influences()
    ));
    for m in &asset.meshes {
        let skin = match m.skin {
            Some(s) => format!("skinned by {}", asset.skins[s].name),
            None => format!("rigid on node {}", asset.nodes[m.node].name),
        };
        line(format!(
            "  {} ({} primitives), {skin}",
            m.name,
            m.primitives.len()
        ));
    }
    line(format!("materials: {}", asset.materials.len()));
    for m in &asset.materials {
        let [r, g, b, a] = m.base_color;
        let texture = match m.base_color_texture {
            Some((image, set)) => format!(", baseColorTexture image {image} (TEXCOORD_{set})"),
            None => String::new(),
        };
        let ignored = if m.ignored.is_empty() {
            String::new()
        } else {
            format!("; ignored: {}", m.ignored.join(", "))
        };
        line(format!(
            "  {}: baseColorFactor ({r:.3}, {g:.3}, {b:.3}, {a:.3}){texture}{ignored}",
            m.name
        ));
    }
    for note in &asset.notes {
        line(format!("note: {note}"));
    }
    out
}
