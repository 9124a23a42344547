//! `marionette bench`: the upload-path matrix (docs/profiling.md).
//!
//! A run measures, in this order and in one process:
//! 1. the references (`floor`): an empty command buffer's submit + fence wait, the floor of the
//!    acceptance target, and the empty pass, the frame's rendering pass with no draws;
//! 2. the correctness gate (`gate`): every strategy renders the same scene, and a strategy whose
//!    frames differ is refused, so a broken path can never be timed;
//! 3. every cell of the plan (`plan`): strategy x mesh x palette size x instance count, each
//!    `plan.frames` frames after `plan.warmup` on a renderer that writes GPU timestamps, with a
//!    `memcpy` of the same bytes (`measure`); the cells faster than `measure::RETIME_BELOW` are
//!    then timed again on a renderer that writes none, so that their host spans leave out the
//!    timestamps' cost, while the slow cells, where it is noise, are timed once;
//! 4. the floor again, and the acceptance targets (`report`).
//!
//! The scene is a grid of instances, each its own palette and motion phase (`crowd`).

pub mod crowd;
pub mod environment;
pub mod floor;
pub mod gate;
pub mod measure;
pub mod plan;
pub mod plot;
pub mod report;

use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;

use crate::gpu::Context;
use crate::gpu::command::EmptySubmission;
use crate::gpu::palette::UploadStrategy;
use crate::render::RenderResult;
use crate::render::camera::Camera;
use crate::render::character::Character;
use crate::render::skinned::{RendererOptions, SkinnedMesh, SkinnedRenderer, UploadOptions};
use crate::render::upload::UploadPath;

use crowd::Crowd;
use environment::Environment;
use floor::EmptyPass;
use gate::GateOutcome;
use measure::{CellResult, CellSettings, RETIME_BELOW, Stats};
use plan::{MeshKind, Plan};

/// Empty submits per floor measurement.
const FLOOR_REPEATS: usize = 200;

/// A cell, strategy or mesh that was not measured, and why.
#[derive(Clone, Debug)]
pub struct Skip {
    pub strategy: Option<UploadPath>,
    pub mesh: Option<MeshKind>,
    pub bones: Option<u32>,
    pub reason: String,
}

/// Everything a run measured.
#[derive(Clone, Debug)]
pub struct Report {
    pub plan: Plan,
    pub environment: Environment,
    /// Submit + fence of an empty command buffer, before and after the cells together.
    pub floor: Stats,
    /// Submit + fence of the tiny mesh's rendering pass alone (`EmptyPass`), before and after
    /// the cells together.
    pub pass_floor: Stats,
    pub gate: Vec<GateOutcome>,
    pub cells: Vec<CellResult>,
    pub skipped: Vec<Skip>,
    pub seconds: f64,
}

/// The character mesh, or why there is none (the shared data is absent).
pub type CharacterInput<'a> = Result<&'a Character, String>;

/// Runs `plan` on `ctx`; `progress` hears about each step.
pub fn run(
    ctx: &Arc<Context>,
    plan: &Plan,
    character: CharacterInput<'_>,
    progress: &mut dyn FnMut(&str),
) -> RenderResult<Report> {
    let started = Instant::now();
    let mut environment = Environment::new(ctx, plan);
    let empty = EmptySubmission::new(ctx)?;
    let mut floor = (0..FLOOR_REPEATS)
        .map(|_| empty.time())
        .collect::<Result<Vec<f64>, _>>()?;
    let (tiny_width, tiny_height) = plan.frame_size(MeshKind::Tiny);
    let tiny_pass = EmptyPass::new(ctx, tiny_width, tiny_height)?;
    let mut pass_floor = (0..FLOOR_REPEATS)
        .map(|_| tiny_pass.time())
        .collect::<Result<Vec<f64>, _>>()?;
    progress(&format!(
        "floor: empty submit + fence {:.1} µs, empty {tiny_width}x{tiny_height} pass {:.1} µs (medians of {FLOOR_REPEATS})",
        Stats::of(&floor).median * 1e6,
        Stats::of(&pass_floor).median * 1e6
    ));

    progress("gate: every strategy renders the gate scene");
    let gate = gate::run_gate(ctx, &plan.strategies, &plan.bones);
    for outcome in &gate {
        progress(&format!(
            "  {:<16} {}",
            outcome.strategy.name(),
            outcome.verdict.describe()
        ));
    }
    let mut skipped: Vec<Skip> = gate
        .iter()
        .filter(|o| !o.verdict.passed())
        .map(|o| Skip {
            strategy: Some(o.strategy),
            mesh: None,
            bones: None,
            reason: o.verdict.describe(),
        })
        .collect();
    let measured: Vec<UploadPath> = gate
        .iter()
        .filter(|o| o.verdict.passed())
        .map(|o| o.strategy)
        .collect();

    let mut cells = Vec::new();
    let total = plan.cell_count();
    let mut done = 0usize;
    let mut frame_counter = 0usize;
    for &mesh_kind in &plan.meshes {
        let instance_counts = plan.instances_for(mesh_kind);
        let Some(&capacity) = instance_counts.iter().max() else {
            continue;
        };
        let character = match (mesh_kind, &character) {
            (MeshKind::Character, Err(reason)) => {
                skipped.push(Skip {
                    strategy: None,
                    mesh: Some(mesh_kind),
                    bones: None,
                    reason: reason.clone(),
                });
                done += instance_counts.len() * plan.bones.len() * plan.strategies.len();
                continue;
            }
            (MeshKind::Character, Ok(c)) => Some(*c),
            (MeshKind::Tiny, _) => None,
        };
        let (width, height) = plan.frame_size(mesh_kind);
        let empty_pass = EmptyPass::new(ctx, width, height)?;
        for &bones in &plan.bones {
            let mesh = match character {
                Some(c) => crowd::padded(&c.mesh, bones as usize),
                None => crowd::tiny_mesh(bones as usize),
            };
            let (spacing, view_proj) = framing(&mesh, capacity as usize, width, height);
            for &strategy in &plan.strategies {
                if !measured.contains(&strategy) {
                    done += instance_counts.len();
                    continue;
                }
                let make_renderer = |timestamps: bool| {
                    SkinnedRenderer::with_upload(
                        ctx,
                        &mesh,
                        RendererOptions {
                            width,
                            height,
                            readback: false,
                        },
                        UploadOptions {
                            upload: strategy,
                            instances: capacity,
                            timestamps,
                            ..UploadOptions::default()
                        },
                    )
                };
                // The first timing writes timestamps (when the device has them), for the GPU
                // column; the cells faster than RETIME_BELOW are then timed again without them,
                // for host spans free of their cost (docs/profiling.md).
                let timestamps = ctx.info().timestamp_valid_bits > 0;
                let mut renderer = match make_renderer(timestamps) {
                    Ok(r) => r,
                    Err(e) => {
                        skipped.push(Skip {
                            strategy: Some(strategy),
                            mesh: Some(mesh_kind),
                            bones: Some(bones),
                            reason: e.to_string(),
                        });
                        done += instance_counts.len();
                        continue;
                    }
                };
                if strategy == UploadPath::Palette(UploadStrategy::UboDynamic)
                    && environment.upload_memory.is_empty()
                {
                    environment.upload_memory = format!("{:?}", renderer.upload_memory());
                }
                let bones_in_palette = mesh.bone_count;
                let mut crowd = match character {
                    Some(c) => Crowd::character(c, bones_in_palette, spacing, capacity as usize),
                    None => Crowd::synthetic(bones_in_palette, spacing, capacity as usize),
                };
                let first_cell = cells.len();
                for &instances in &instance_counts {
                    done += 1;
                    let settings = CellSettings {
                        mesh: mesh_kind,
                        instances,
                        warmup: plan.warmup,
                        frames: plan.frames,
                        view_proj,
                    };
                    match measure::measure_cell(
                        &mut renderer,
                        &mut crowd,
                        &settings,
                        &empty,
                        &empty_pass,
                        &mut frame_counter,
                    ) {
                        Ok(cell) => {
                            progress(&format!(
                                "[{done:>3}/{total}] {:<16} {:<5} {:>4} bones {:>4} instances: frame {:>9.1} µs, write {:>8.1} µs",
                                strategy.name(),
                                mesh_kind.name(),
                                bones,
                                instances,
                                cell.frame.median * 1e6,
                                cell.host_write.median * 1e6
                            ));
                            cells.push(cell);
                        }
                        Err(e) => skipped.push(Skip {
                            strategy: Some(strategy),
                            mesh: Some(mesh_kind),
                            bones: Some(bones),
                            reason: format!("{instances} instances: {e}"),
                        }),
                    }
                }
                drop(renderer);
                let fast: Vec<usize> = (first_cell..cells.len())
                    .filter(|&k| cells[k].host_timestamped && cells[k].frame.median < RETIME_BELOW)
                    .collect();
                if fast.is_empty() {
                    continue;
                }
                let mut plain = match make_renderer(false) {
                    Ok(r) => r,
                    Err(e) => {
                        progress(&format!(
                            "  {} {} bones: host spans keep the timestamps' cost ({e})",
                            strategy.name(),
                            bones
                        ));
                        continue;
                    }
                };
                for k in fast {
                    let timed = &cells[k];
                    let settings = CellSettings {
                        mesh: mesh_kind,
                        instances: timed.instances,
                        warmup: plan.warmup,
                        frames: plan.frames,
                        view_proj,
                    };
                    match measure::measure_cell(
                        &mut plain,
                        &mut crowd,
                        &settings,
                        &empty,
                        &empty_pass,
                        &mut frame_counter,
                    ) {
                        Ok(mut host) => {
                            progress(&format!(
                                "      {:<16} {:<5} {:>4} bones {:>4} instances: again without timestamps, frame {:>9.1} µs, write {:>8.1} µs",
                                strategy.name(),
                                mesh_kind.name(),
                                bones,
                                timed.instances,
                                host.frame.median * 1e6,
                                host.host_write.median * 1e6
                            ));
                            host.gpu_transfer = timed.gpu_transfer;
                            host.gpu_total = timed.gpu_total;
                            cells[k] = host;
                        }
                        // The timestamped timing stands (marked *): losing the run for the
                        // second timing of one cell would be worse.
                        Err(e) => progress(&format!(
                            "  {} {} bones {} instances: host spans keep the timestamps' cost ({e})",
                            strategy.name(),
                            bones,
                            timed.instances
                        )),
                    }
                }
            }
        }
    }
    for _ in 0..FLOOR_REPEATS {
        floor.push(empty.time()?);
        pass_floor.push(tiny_pass.time()?);
    }
    environment.load_after = environment::load_average();
    Ok(Report {
        plan: plan.clone(),
        environment,
        floor: Stats::of(&floor),
        pass_floor: Stats::of(&pass_floor),
        gate,
        cells,
        skipped,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The grid spacing for `mesh` and a camera that sees `instances` of them.
fn framing(mesh: &SkinnedMesh, instances: usize, width: u32, height: u32) -> (f32, glam::Mat4) {
    let (lo, hi) = crowd::mesh_bounds(mesh);
    let size = hi - lo;
    let spacing = (size.x.max(size.z) * 1.25).max(0.1);
    let (min, max) = crowd::grid_bounds(lo, hi, instances, spacing);
    let aspect = width as f32 / height as f32;
    let camera = Camera::three_quarter(min, max.max(min + Vec3::splat(1e-3)), aspect);
    (spacing, camera.view_proj(aspect))
}
