//! `marionette bench`: the upload-path matrix (docs/profiling.md). Every strategy first passes
//! the correctness gate; then each cell is timed and the report goes to stdout, and optionally
//! to JSON, CSV and a plot. The meshes: the tiny quad, sveta, and a glTF character (CesiumMan
//! from the shared data, or `--gltf FILE`).

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use marionette::character::{Character, CharacterSpec};
use marionette::gpu::Context;
use marionette::profiling::plan::{MeshKind, Plan};
use marionette::profiling::{self, Characters, Step, plot};
use marionette::progress::{Progress, drawn};
use marionette::render::gltf_character::GltfCharacter;
use marionette::render::upload::UploadPath;
use marionette::rig::{Retarget, RootMotion};

use super::args::parse_upload;
use super::render::report_gltf;
use super::{Globals, GpuArgs, finish_validation, parse_size};

/// The glTF mesh without `--gltf`, in `--data`.
const CESIUM_MAN: &str = "gltf/CesiumMan_with_light.glb";

/// The output rate the glTF mesh's clip is sampled at (instance `i` plays output frame
/// `f + 7i`, as sveta plays AMC frames).
const GLTF_FPS: f64 = 30.0;

#[derive(clap::Args)]
pub struct Args {
    /// The quick preset: bones 31,1024 x instances 1,128 x every strategy, tiny mesh.
    #[arg(long)]
    pub quick: bool,
    /// Strategies to measure (comma-separated); default all.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = parse_upload)]
    pub strategies: Option<Vec<UploadPath>>,
    /// Palette sizes (comma-separated), 1 to 1024.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub bones: Option<Vec<u32>>,
    /// Instance counts (comma-separated), 1 to 4096.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub instances: Option<Vec<u32>>,
    /// Meshes (comma-separated): tiny, sveta, gltf.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_enum)]
    pub mesh: Option<Vec<MeshArg>>,
    /// The glTF mesh: a skinned glTF 2.0 character with its own clip (default:
    /// CesiumMan_with_light.glb in --data). It adds the gltf mesh to any preset.
    #[arg(long, value_name = "FILE")]
    pub gltf: Option<PathBuf>,
    /// The glTF mesh's clip, a name or an index (the first by default).
    #[arg(long, value_name = "NAME|INDEX")]
    pub animation: Option<String>,
    /// The most sveta instances (the full preset stops at 16: each one is 14k triangles to set up).
    #[arg(long, value_name = "N")]
    pub sveta_max_instances: Option<u32>,
    /// Timed frames per cell (the report's medians and p90s need at least 40).
    #[arg(long, value_name = "N")]
    pub frames: Option<usize>,
    /// Warm-up frames per cell, thrown away.
    #[arg(long, value_name = "N")]
    pub warmup: Option<usize>,
    /// Passes that draw the skinned mesh: 1, the main pass; 2, a shadow map's depth pass before
    /// it (docs/profiling.md, "Crowds and passes").
    #[arg(long, value_name = "1|2", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=2))]
    pub passes: u32,
    /// Frame size in pixels.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// The shared data folder with sveta, the Pinocchio rig, the CMU walk and CesiumMan.
    #[arg(long, value_name = "DIR", default_value = "../shared/data")]
    pub data: PathBuf,
    /// Write every figure as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write one CSV row per cell.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Plot frame time against bytes per frame (PNG).
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    /// No progress lines on stderr.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshArg {
    Tiny,
    Sveta,
    Gltf,
}

impl Args {
    fn plan(&self) -> anyhow::Result<Plan> {
        let mut plan = if self.quick {
            Plan::quick()
        } else {
            Plan::full()
        };
        if let Some(s) = &self.strategies {
            plan.strategies = s.clone();
            plan.strategies.dedup();
        }
        if let Some(b) = &self.bones {
            anyhow::ensure!(
                b.iter().all(|&n| (1..=1024).contains(&n)),
                "--bones: each palette size must be 1 to 1024 (MAX_BONES), found {b:?}"
            );
            plan.bones = b.clone();
        }
        if let Some(i) = &self.instances {
            anyhow::ensure!(
                i.iter().all(|&n| (1..=4096).contains(&n)),
                "--instances: each count must be 1 to 4096, found {i:?}"
            );
            plan.instances = i.clone();
        }
        if let Some(m) = &self.mesh {
            plan.meshes = m
                .iter()
                .map(|m| match m {
                    MeshArg::Tiny => MeshKind::Tiny,
                    MeshArg::Sveta => MeshKind::Character,
                    MeshArg::Gltf => MeshKind::Gltf,
                })
                .collect();
            plan.meshes.dedup();
        }
        if let Some(file) = &self.gltf {
            anyhow::ensure!(
                self.mesh.is_none() || plan.meshes.contains(&MeshKind::Gltf),
                "--gltf {}: the file is the gltf mesh, which --mesh leaves out (add gltf to --mesh)",
                file.display()
            );
            if !plan.meshes.contains(&MeshKind::Gltf) {
                plan.meshes.push(MeshKind::Gltf);
            }
        }
        anyhow::ensure!(
            self.animation.is_none() || plan.meshes.contains(&MeshKind::Gltf),
            "--animation picks the gltf mesh's clip, and this plan draws no gltf mesh"
        );
        if let Some(n) = self.sveta_max_instances {
            plan.character_instance_limit = Some(n);
        } else if self.instances.is_some() {
            // Asked for explicitly: measured as asked.
            plan.character_instance_limit = None;
            plan.gltf_instance_limit = None;
        }
        if let Some(n) = self.frames {
            anyhow::ensure!(n >= 1, "--frames must be at least 1");
            plan.frames = n;
        }
        if let Some(n) = self.warmup {
            plan.warmup = n;
        }
        plan.passes = self.passes;
        if let Some((w, h)) = self.size {
            plan.width = w;
            plan.height = h;
        }
        if self.strategies.is_some()
            || self.bones.is_some()
            || self.instances.is_some()
            || self.gltf.is_some()
        {
            plan.name = format!("{} (customised)", plan.name);
        }
        Ok(plan)
    }
}

/// sveta walking in place (each instance stays in its grid cell).
fn load_sveta(data: &Path) -> Result<Character, String> {
    if !data.is_dir() {
        return Err(format!(
            "{} not found, so the real-mesh (sveta) cells are skipped; only the tiny mesh is measured",
            data.display()
        ));
    }
    let spec = CharacterSpec::shared_walk(data, Retarget::Seed, RootMotion::InPlace);
    Character::load(&spec).map_err(|e| format!("cannot load sveta from {}: {e}", data.display()))
}

/// The glTF mesh: `--gltf FILE`, whose failure to load is an error, or else CesiumMan from the
/// shared data, whose absence (or failure) skips the gltf cells with the reason.
fn load_gltf_mesh(args: &Args) -> anyhow::Result<Result<GltfCharacter, String>> {
    let load = |path: &Path| {
        let character = GltfCharacter::load(path, args.animation.as_deref(), GLTF_FPS)?;
        report_gltf(&character);
        anyhow::Ok(character)
    };
    if let Some(path) = &args.gltf {
        return load(path).map(Ok);
    }
    let path = args.data.join(CESIUM_MAN);
    if !path.is_file() {
        return Ok(Err(format!(
            "{} not found, so the gltf (CesiumMan) cells are skipped",
            path.display()
        )));
    }
    Ok(load(&path).map_err(|e| format!("cannot load the gltf mesh: {e:#}")))
}

pub fn run(args: Args, _globals: &Globals) -> anyhow::Result<()> {
    let plan = args.plan()?;
    if plan.frames < 40 {
        eprintln!(
            "note: {} timed frames per cell; the documented figures use at least 40",
            plan.frames
        );
    }
    let character = if plan.meshes.contains(&MeshKind::Character) {
        load_sveta(&args.data)
    } else {
        Err("the sveta mesh is not in this plan".into())
    };
    if let Err(reason) = &character
        && plan.meshes.contains(&MeshKind::Character)
    {
        eprintln!("note: {reason}");
    }
    let gltf = if plan.meshes.contains(&MeshKind::Gltf) {
        load_gltf_mesh(&args)?
    } else {
        Err("the gltf mesh is not in this plan".into())
    };
    if let Err(reason) = &gltf
        && plan.meshes.contains(&MeshKind::Gltf)
    {
        eprintln!("note: {reason}");
    }
    let characters = Characters {
        sveta: character.as_ref().map_err(|e| e.clone()),
        gltf: gltf.as_ref().map_err(|e| e.clone()),
    };
    let ctx = Context::new(&args.gpu.options()).context("cannot set up Vulkan")?;
    let counter = ctx.validation_counter();
    let quiet = args.quiet;
    // Every log line as before; on a terminal a bar over the cells below them.
    let progress = Progress::counting(plan.cell_count() as u64, "cells", drawn(quiet));
    let report = profiling::run(&ctx, &plan, &characters, &mut |step| match step {
        _ if quiet => {}
        Step::Line(line) => progress.line(line),
        Step::Cell { done, line } => {
            progress.line(line);
            progress.set_done(done as u64);
        }
    });
    drop(progress);
    drop(ctx);
    let report = report.context("the benchmark failed")?;
    print!("{}", report.table());
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report.json()).context("encoding JSON")?;
        marionette::files::write_atomic(path, (text + "\n").as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.csv {
        marionette::files::write_atomic(path, report.csv().as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        plot::write_plot(&report, path).map_err(anyhow::Error::msg)?;
    }
    finish_validation(&counter, &args.gpu)
}
