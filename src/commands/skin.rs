//! `marionette skin`: the mesh skinned at one AMC frame (or, with `--gltf`, at `--time` of a
//! glTF clip), written as OBJ. The CPU reference (f64 LBS) by default; `--gpu` reads the
//! positions back from the drawing vertex shader.

use std::path::PathBuf;

use anyhow::Context as _;
use glam::{DMat4, Mat4};

use marionette::files::{is_same_file, write_atomic_creating_folder};
use marionette::formats::obj::write_obj;
use marionette::gpu::Context;
use marionette::render::gltf_character::{GltfCharacter, upload_for};
use marionette::render::skinned::{RendererOptions, SkinnedMesh, SkinnedRenderer, UploadOptions};
use marionette::render::upload::{Skinning, UploadPath};

use super::args::{CharacterSource, SkinningArg, Source};
use super::character::load_character;
use super::gltf_capture::load_driven;
use super::render::report_gltf;
use super::{Globals, GpuArgs, finish_validation};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub source: CharacterSource,
    /// The AMC frame number to pose.
    #[arg(long, required_unless_present = "gltf", conflicts_with = "gltf")]
    pub frame: Option<u64>,
    /// With --gltf: the clip time in seconds to pose (from the clip's start, or with a capture
    /// from its first selected frame; default 0).
    #[arg(long, value_name = "SECONDS", requires = "gltf")]
    pub time: Option<f64>,
    /// Where the posed OBJ goes.
    #[arg(long, value_name = "posed.obj")]
    pub out: PathBuf,
    /// Skin on the GPU (the vertex shader that draws), instead of the CPU reference.
    #[arg(long)]
    pub gpu: bool,
    /// lbs: linear blend skinning; dqs: dual quaternion skinning (keeps volume under twist).
    #[arg(long, value_enum, default_value_t)]
    pub skinning: SkinningArg,
    #[command(flatten)]
    pub gpu_args: GpuArgs,
}

pub fn run(args: Args, globals: &Globals) -> anyhow::Result<()> {
    let method = args.skinning.method();
    let inputs = match args.source.source("--mesh/--asf/--amc")? {
        Source::Gltf(path) => return run_gltf(&args, path, false, globals),
        Source::GltfCapture(path) => return run_gltf(&args, path, true, globals),
        Source::Files(inputs) => *inputs,
    };
    let inputs = &inputs;
    let frame = args.frame.unwrap_or(0);
    if let Some(input) = inputs
        .paths()
        .into_iter()
        .find(|i| is_same_file(i, &args.out))
    {
        anyhow::bail!(
            "--out {}: that is an input file ({}); the posed OBJ would overwrite it",
            args.out.display(),
            input.display()
        );
    }

    let character = load_character(inputs, globals)?;
    let mut animator = character.animator();
    if animator.pose_amc_frame(frame).is_none() {
        let numbers = character.motion.frame_numbers();
        anyhow::bail!(
            "{}: frame {} is not among the selected frames ({}..={})",
            inputs.capture_paths().1.display(),
            frame,
            numbers.first().copied().unwrap_or(0),
            numbers.last().copied().unwrap_or(0)
        );
    }
    let positions = if args.gpu {
        let mut palette = vec![Mat4::IDENTITY; character.rig.len()];
        animator.current_palette_f32(&mut palette);
        let captured = capture_on_gpu(
            &SkinnedMesh::of(&character),
            &palette,
            method,
            &args,
            &|_| None,
        )?;
        character.scatter_to_positions(&captured)
    } else {
        let mut palette = vec![DMat4::IDENTITY; character.rig.len()];
        animator.current_palette_f64(&mut palette);
        character.skin_cpu_with(&palette, method)
    };
    // Posed in the capture's +Y-up world; written in the mesh file's own axes (`--up`).
    let positions: Vec<_> = positions
        .into_iter()
        .map(|p| character.up.from_y_up(p))
        .collect();
    let text = write_obj(&positions, &character.obj.triangles);
    // Like `render`, `skin` creates the folder its output goes in.
    write_atomic_creating_folder(&args.out, text.as_bytes())
        .with_context(|| format!("writing the posed mesh to {}", args.out.display()))?;
    Ok(())
}

/// The skinning vertex shader's positions for `palette`, read back (the capture pipeline);
/// `note_for` says what the upload path drops (a glTF vertex's influences beyond its 4).
fn capture_on_gpu(
    mesh: &SkinnedMesh,
    palette: &[Mat4],
    method: Skinning,
    args: &Args,
    note_for: &dyn Fn(&UploadOptions) -> Option<String>,
) -> anyhow::Result<Vec<glam::Vec4>> {
    let ctx = Context::new(&args.gpu_args.options()).context("cannot set up Vulkan")?;
    let counter = ctx.validation_counter();
    // A glTF rig larger than a uniform block falls back to a storage buffer, and says so.
    let (upload, note) = upload_for(&ctx, mesh.bone_count, UploadPath::default());
    if let Some(note) = note {
        eprintln!("note: {note}");
    }
    // The skinning method is the palette's form: matrices for LBS, dual quaternions for DQS,
    // both uploaded the default (ubo-dynamic) way.
    let upload = UploadOptions {
        upload,
        skinning: method,
        ..UploadOptions::default()
    };
    if let Some(note) = note_for(&upload) {
        eprintln!("note: {note}");
    }
    let captured = {
        let mut renderer = SkinnedRenderer::with_upload(
            &ctx,
            mesh,
            RendererOptions {
                width: 256,
                height: 256,
                readback: false,
                shadows: false,
            },
            upload,
        )?;
        renderer.capture_positions(palette)?
    };
    drop(ctx);
    finish_validation(&counter, &args.gpu_args)?;
    Ok(captured)
}

/// `skin --gltf`: the glTF figure at `--time` of its clip (with `driven`, seconds into the
/// capture of `--asf`/`--amc` or `--bvh` driving its skin), every vertex of every drawn mesh
/// in file order (docs/gltf.md, "Import" and "Driven by a capture"). The CPU reference uses every influence; `--gpu`
/// the 4 the GPU's vertex holds.
fn run_gltf(
    args: &Args,
    path: &std::path::Path,
    driven: bool,
    globals: &Globals,
) -> anyhow::Result<()> {
    if is_same_file(path, &args.out) {
        anyhow::bail!(
            "--out {}: that is the input file; the posed OBJ would overwrite it",
            args.out.display()
        );
    }
    if args.skinning.method() != Skinning::Lbs {
        anyhow::bail!("--gltf skins with LBS only (glTF's skinning); leave out --skinning");
    }
    let character = if driven {
        load_driven(path, &args.source, globals, report_gltf)?
    } else {
        let character =
            GltfCharacter::load_untextured(path, args.source.gltf.animation.as_deref(), 30.0)?;
        report_gltf(&character);
        character
    };
    let time = character.time_in_clip(args.time.unwrap_or(0.0))?;
    let mut pose = character.asset.new_pose();
    let figure = &character.figure;
    let positions = if args.gpu {
        let mut palette = vec![Mat4::IDENTITY; figure.palette.len()];
        character.palette_f32_at(time, &mut pose, &mut palette);
        let note = |upload: &UploadOptions| character.influence_note(upload);
        let captured = capture_on_gpu(&character.mesh, &palette, Skinning::Lbs, args, &note)?;
        captured.iter().map(|p| p.truncate().as_dvec3()).collect()
    } else {
        let mut palette = vec![DMat4::IDENTITY; figure.palette.len()];
        character.palette_at(time, &mut pose, &mut palette);
        figure.skin_cpu(&palette)
    };
    let text = write_obj(&positions, &figure.triangles);
    write_atomic_creating_folder(&args.out, text.as_bytes())
        .with_context(|| format!("writing the posed mesh to {}", args.out.display()))?;
    Ok(())
}
