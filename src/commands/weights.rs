//! `marionette weights`: bone heat weights for a mesh and a skeleton fitted into it, written in
//! Pinocchio's `attachment.out` format (docs/weights.md).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use glam::DVec3;

use marionette::files::{is_same_file, write_atomic_creating_folder};
use marionette::formats::{FittedSkeleton, ObjMesh, write_attachment};
use marionette::skin::heat::{HeatOptions, VisibilityRule, bone_heat_weights};

#[derive(clap::Args)]
pub struct Args {
    /// The mesh (OBJ): a closed, consistently oriented surface.
    #[arg(long, value_name = "M.obj")]
    mesh: PathBuf,
    /// The skeleton fitted into the mesh, in its coordinates (Pinocchio's skeleton.out).
    #[arg(long, value_name = "skeleton.out")]
    rig: PathBuf,
    /// c in H = c / d²: larger binds each vertex more tightly to its nearest visible bone.
    #[arg(long, value_name = "c", default_value_t = 1.0)]
    stiffness: f64,
    /// Where to write the weights (one row per referenced OBJ vertex, one column per bone).
    #[arg(long, value_name = "attachment.out", default_value = "attachment.out")]
    out: PathBuf,
    /// Accept a mesh with holes; visibility then sees through them.
    #[arg(long)]
    allow_open: bool,
    /// Which bone heats a vertex whose nearest bone it cannot see.
    #[arg(long, value_enum, default_value_t = Visibility::NearestVisible)]
    visibility: Visibility,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Visibility {
    /// The nearest bone the vertex sees (Baran and Popović's definition).
    NearestVisible,
    /// Only the nearest bone, and no heat if it is hidden (what Pinocchio's code does).
    Pinocchio,
}

pub fn run(args: Args, globals: &super::Globals) -> anyhow::Result<()> {
    for input in [&args.mesh, &args.rig] {
        if is_same_file(input, &args.out) {
            bail!(
                "--out {}: that is an input file; the weights would overwrite it",
                args.out.display()
            );
        }
    }
    let clock = Instant::now();
    let mesh = ObjMesh::load(&args.mesh).context("reading the mesh")?;
    let rig = FittedSkeleton::load(&args.rig).context("reading the rig")?;
    let read = clock.elapsed();
    for warning in &mesh.warnings {
        eprintln!("warning: {warning}");
    }

    let joints: Vec<DVec3> = rig.joints.iter().map(|j| j.position).collect();
    let parents: Vec<Option<usize>> = rig.joints.iter().map(|j| j.parent).collect();
    let options = HeatOptions {
        stiffness: args.stiffness,
        allow_open: args.allow_open,
        visibility: match args.visibility {
            Visibility::NearestVisible => VisibilityRule::NearestVisible,
            Visibility::Pinocchio => VisibilityRule::NearestIfVisible,
        },
    };
    let weights = bone_heat_weights(
        &mesh.positions,
        &mesh.triangles,
        &joints,
        &parents,
        &options,
    )
    .with_context(|| {
        format!(
            "computing bone heat weights for {} with {}",
            args.mesh.display(),
            args.rig.display()
        )
    })?;
    for warning in &weights.warnings {
        eprintln!("warning: {}: {warning}", args.mesh.display());
    }
    if weights.rows != mesh.referenced {
        bail!(
            "internal error: {} weight rows for {} referenced vertices",
            weights.rows.len(),
            mesh.referenced.len()
        );
    }

    let clock = Instant::now();
    let text = write_attachment(&weights.weights, weights.bones);
    write_atomic_creating_folder(&args.out, text.as_bytes())
        .with_context(|| format!("writing the weights to {}", args.out.display()))?;
    let written = clock.elapsed();

    if globals.verbose > 0 {
        let t = &weights.timings;
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        eprintln!(
            "weights: {} vertices, {} triangles, {} bones; {} vertices see no bone",
            weights.rows.len(),
            mesh.triangles.len(),
            weights.bones,
            weights.unseen_vertices
        );
        eprintln!("  read          {:8.1} ms", ms(read));
        eprintln!("  topology      {:8.1} ms", ms(t.topology));
        eprintln!("  laplacian     {:8.1} ms", ms(t.laplacian));
        eprintln!("  visibility    {:8.1} ms", ms(t.visibility));
        eprintln!("  factorisation {:8.1} ms", ms(t.factorisation));
        eprintln!("  solves        {:8.1} ms", ms(t.solves));
        eprintln!("  write         {:8.1} ms", ms(written));
        eprintln!("  total         {:8.1} ms", ms(read + t.total() + written));
    }
    Ok(())
}
