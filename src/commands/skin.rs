//! `marionette skin`: the mesh skinned at one AMC frame, written as OBJ. The CPU reference
//! (f64 LBS) by default; `--gpu` reads the positions back from the drawing vertex shader.

use std::path::PathBuf;

use anyhow::Context as _;
use glam::{DMat4, Mat4};

use marionette::files::{is_same_file, write_atomic_creating_folder};
use marionette::formats::obj::write_obj;
use marionette::gpu::Context;
use marionette::render::skinned::{RendererOptions, SkinnedMesh, SkinnedRenderer, UploadOptions};

use super::args::{CharacterArgs, SkinningArg};
use super::character::load_character;
use super::{Globals, GpuArgs, finish_validation};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub inputs: CharacterArgs,
    /// The AMC frame number to pose.
    #[arg(long)]
    pub frame: u64,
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
    if let Some(input) = args
        .inputs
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

    let character = load_character(&args.inputs, globals)?;
    let mut animator = character.animator();
    if animator.pose_amc_frame(args.frame).is_none() {
        let numbers = character.motion.frame_numbers();
        anyhow::bail!(
            "{}: frame {} is not among the selected frames ({}..={})",
            args.inputs.capture_paths().1.display(),
            args.frame,
            numbers.first().copied().unwrap_or(0),
            numbers.last().copied().unwrap_or(0)
        );
    }
    let positions = if args.gpu {
        let mut palette = vec![Mat4::IDENTITY; character.rig.len()];
        animator.current_palette_f32(&mut palette);
        let ctx = Context::new(&args.gpu_args.options()).context("cannot set up Vulkan")?;
        let counter = ctx.validation_counter();
        let captured = {
            let mut renderer = SkinnedRenderer::with_upload(
                &ctx,
                &SkinnedMesh::of(&character),
                RendererOptions {
                    width: 256,
                    height: 256,
                    readback: false,
                    shadows: false,
                },
                // The skinning method is the palette's form: matrices for LBS, dual
                // quaternions for DQS, both uploaded the default (ubo-dynamic) way.
                UploadOptions {
                    skinning: method,
                    ..UploadOptions::default()
                },
            )?;
            renderer.capture_positions(&palette)?
        };
        drop(ctx);
        finish_validation(&counter, &args.gpu_args)?;
        character.scatter_to_positions(&captured)
    } else {
        let mut palette = vec![DMat4::IDENTITY; character.rig.len()];
        animator.current_palette_f64(&mut palette);
        character.skin_cpu_with(&palette, method)
    };
    let text = write_obj(&positions, &character.obj.triangles);
    // Like `render`, `skin` creates the folder its output goes in.
    write_atomic_creating_folder(&args.out, text.as_bytes())
        .with_context(|| format!("writing the posed mesh to {}", args.out.display()))?;
    Ok(())
}
