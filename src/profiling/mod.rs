//! `marionette bench`: the upload-path matrix (docs/profiling.md).
//!
//! A run measures, in this order and in one process:
//! 1. the references (`floor`): an empty command buffer's submit + fence wait, the floor of the
//!    acceptance target, and the empty pass, the frame's rendering pass with no draws;
//! 2. the correctness gate (`gate`): every strategy renders the same scene, and a strategy whose
//!    frames differ is refused, so a broken path can never be timed;
//! 3. every cell of the plan (`plan`): strategy x mesh x palette size x instance count, each
//!    `plan.frames` frames after `plan.warmup` on a renderer that writes GPU timestamps, with a
//!    `memcpy` of the same bytes (`measure`); the cells faster than `plan.retime_below` (`plan::RETIME_BELOW`) are
//!    then timed again on a renderer that writes none, so that their host spans leave out the
//!    timestamps' cost, while the slow cells, where it is noise, are timed once;
//! 4. the floor again, and the acceptance targets (`report`).
//!
//! The scene is a grid of instances, each its own palette and motion phase (`crowd`), of one of
//! three meshes: the tiny quad, sveta, or a glTF character (CesiumMan by default).

pub mod crowd;
pub mod environment;
pub mod floor;
pub mod gate;
pub mod measure;
pub mod plan;
pub mod plot;
pub mod report;
pub mod synthetic_rig;
pub mod thread_choice;

use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;

use crate::character::Character;
use crate::gpu::Context;
use crate::gpu::command::EmptySubmission;
use crate::gpu::palette::UploadStrategy;
use crate::render::RenderResult;
use crate::render::camera::Camera;
use crate::render::gltf_character::GltfCharacter;
use crate::render::light::LightView;
use crate::render::skinned::{RendererOptions, SkinnedMesh, SkinnedRenderer, UploadOptions};
use crate::render::upload::UploadPath;

use crowd::Crowd;
use environment::Environment;
use floor::EmptyPass;
use gate::GateOutcome;
use measure::{CellResult, CellSettings, Stats};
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

/// The two characters a plan may draw besides the tiny mesh, each one or why there is none.
pub struct Characters<'a> {
    /// sveta (`MeshKind::Character`).
    pub sveta: CharacterInput<'a>,
    /// The glTF character (`MeshKind::Gltf`).
    pub gltf: Result<&'a GltfCharacter, String>,
}

impl Characters<'_> {
    /// Neither character, for `reason` (a plan of the tiny mesh only).
    pub fn none(reason: &str) -> Characters<'static> {
        Characters {
            sveta: Err(reason.to_string()),
            gltf: Err(reason.to_string()),
        }
    }
}

/// The character a mesh kind's cells animate.
#[derive(Clone, Copy)]
enum Subject<'a> {
    Obj(&'a Character),
    Gltf(&'a GltfCharacter),
}

impl Subject<'_> {
    /// The mesh the GPU draws, before its palette is padded.
    fn mesh(self) -> SkinnedMesh {
        match self {
            Subject::Obj(c) => SkinnedMesh::of(c),
            Subject::Gltf(c) => c.mesh.clone(),
        }
    }
}

/// What [`run`] reports as it goes: a line of its log (floors, gate, retimings), or a cell
/// measured, with the count of cells done (skipped ones included) and its own line.
pub enum Step<'a> {
    Line(&'a str),
    Cell { done: usize, line: &'a str },
}

/// Runs `plan` on `ctx`; `progress` hears about each step.
pub fn run(
    ctx: &Arc<Context>,
    plan: &Plan,
    characters: &Characters<'_>,
    progress: &mut dyn FnMut(Step<'_>),
) -> RenderResult<Report> {
    let started = Instant::now();
    let mut environment = Environment::new(ctx, plan);
    if let (true, Ok(gltf)) = (plan.meshes.contains(&MeshKind::Gltf), &characters.gltf) {
        environment.gltf_mesh = Some(describe_gltf(gltf));
    }
    let empty = EmptySubmission::new(ctx)?;
    let (tiny_width, tiny_height) = plan.frame_size(MeshKind::Tiny);
    let tiny_pass = EmptyPass::new(ctx, tiny_width, tiny_height)?;
    let mut floors = Floors::before(&empty, &tiny_pass)?;
    progress(Step::Line(&format!(
        "floor: empty submit + fence {:.1} µs, empty {tiny_width}x{tiny_height} pass {:.1} µs (medians of {FLOOR_REPEATS})",
        Stats::of(&floors.submit).median * 1e6,
        Stats::of(&floors.pass).median * 1e6
    )));

    let gate = run_gate(ctx, plan, progress);
    let mut matrix = Matrix::new(ctx, plan, &empty, &gate, progress);
    for &mesh_kind in &plan.meshes {
        matrix.measure_mesh(mesh_kind, characters)?;
    }
    let Matrix {
        cells,
        skipped,
        upload_memory,
        ..
    } = matrix;
    if !upload_memory.is_empty() {
        environment.upload_memory = upload_memory;
    }

    floors.after(&empty, &tiny_pass)?;
    environment.load_after = environment::load_average();
    Ok(Report {
        plan: plan.clone(),
        environment,
        floor: Stats::of(&floors.submit),
        pass_floor: Stats::of(&floors.pass),
        gate,
        cells,
        skipped,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The two references, sampled before and after the cells together.
struct Floors {
    /// Submit + fence of an empty command buffer.
    submit: Vec<f64>,
    /// Submit + fence of the tiny mesh's rendering pass alone.
    pass: Vec<f64>,
}

impl Floors {
    fn before(empty: &EmptySubmission, pass: &EmptyPass) -> RenderResult<Floors> {
        let submit = (0..FLOOR_REPEATS)
            .map(|_| empty.time())
            .collect::<Result<Vec<f64>, _>>()?;
        let pass = (0..FLOOR_REPEATS)
            .map(|_| pass.time())
            .collect::<Result<Vec<f64>, _>>()?;
        Ok(Floors { submit, pass })
    }

    /// Interleaved, so that both see the same state of the machine after the cells.
    fn after(&mut self, empty: &EmptySubmission, pass: &EmptyPass) -> RenderResult<()> {
        for _ in 0..FLOOR_REPEATS {
            self.submit.push(empty.time()?);
            self.pass.push(pass.time()?);
        }
        Ok(())
    }
}

/// The correctness gate, reported strategy by strategy.
fn run_gate(
    ctx: &Arc<Context>,
    plan: &Plan,
    progress: &mut dyn FnMut(Step<'_>),
) -> Vec<GateOutcome> {
    progress(Step::Line("gate: every strategy renders the gate scene"));
    let gate = gate::run_gate(ctx, &plan.strategies, &plan.bones, plan.shadows());
    for outcome in &gate {
        progress(Step::Line(&format!(
            "  {:<16} {}",
            outcome.strategy.name(),
            outcome.verdict.describe()
        )));
    }
    gate
}

/// One mesh kind at one palette size, shared by the strategies timed on it.
struct MeshCase<'c> {
    kind: MeshKind,
    character: Option<Subject<'c>>,
    mesh: SkinnedMesh,
    bones: u32,
    instance_counts: Vec<u32>,
    capacity: u32,
    width: u32,
    height: u32,
    spacing: f32,
    view_proj: glam::Mat4,
    /// The key light's view of the whole grid (drawn only with `--passes 2`).
    light: LightView,
}

/// The cells of the matrix as they are measured, with the count for the progress lines.
struct Matrix<'a> {
    ctx: &'a Arc<Context>,
    plan: &'a Plan,
    empty: &'a EmptySubmission,
    progress: &'a mut dyn FnMut(Step<'_>),
    /// The strategies that passed the gate.
    measured: Vec<UploadPath>,
    cells: Vec<CellResult>,
    skipped: Vec<Skip>,
    /// `ubo-dynamic`'s memory, for the environment (empty until it is seen).
    upload_memory: String,
    total: usize,
    done: usize,
    frame_counter: usize,
}

impl<'a> Matrix<'a> {
    /// Starts with the gate's refusals as skips.
    fn new(
        ctx: &'a Arc<Context>,
        plan: &'a Plan,
        empty: &'a EmptySubmission,
        gate: &[GateOutcome],
        progress: &'a mut dyn FnMut(Step<'_>),
    ) -> Matrix<'a> {
        let skipped = gate
            .iter()
            .filter(|o| !o.verdict.passed())
            .map(|o| Skip {
                strategy: Some(o.strategy),
                mesh: None,
                bones: None,
                reason: o.verdict.describe(),
            })
            .collect();
        let measured = gate
            .iter()
            .filter(|o| o.verdict.passed())
            .map(|o| o.strategy)
            .collect();
        Matrix {
            ctx,
            plan,
            empty,
            progress,
            measured,
            cells: Vec::new(),
            skipped,
            upload_memory: String::new(),
            total: plan.cell_count(),
            done: 0,
            frame_counter: 0,
        }
    }

    /// Every palette size and strategy on one mesh kind; a character's cells are skipped, with
    /// the reason, when there is no such character.
    fn measure_mesh(&mut self, kind: MeshKind, characters: &Characters<'_>) -> RenderResult<()> {
        let plan = self.plan;
        let instance_counts = plan.instances_for(kind);
        let Some(&capacity) = instance_counts.iter().max() else {
            return Ok(());
        };
        let character = match kind {
            MeshKind::Tiny => Ok(None),
            MeshKind::Character => characters.sveta.as_ref().map(|&c| Some(Subject::Obj(c))),
            MeshKind::Gltf => characters.gltf.as_ref().map(|&c| Some(Subject::Gltf(c))),
        };
        let character = match character {
            Err(reason) => {
                self.skipped.push(Skip {
                    strategy: None,
                    mesh: Some(kind),
                    bones: None,
                    reason: reason.clone(),
                });
                self.done += instance_counts.len() * plan.bones.len() * plan.strategies.len();
                return Ok(());
            }
            Ok(subject) => subject,
        };
        let (width, height) = plan.frame_size(kind);
        let empty_pass = EmptyPass::new(self.ctx, width, height)?;
        let packed = character.map(Subject::mesh);
        for &bones in &plan.bones {
            // A palette smaller than the character's own is not this size's cell (it would be
            // padded to the character's, and measured again under another name).
            if let Some(own) = packed.as_ref().map(|m| m.bone_count)
                && own > bones as usize
            {
                self.skipped.push(Skip {
                    strategy: None,
                    mesh: Some(kind),
                    bones: Some(bones),
                    reason: format!("the mesh's own palette has {own} entries, more than {bones}"),
                });
                self.done += instance_counts.len() * plan.strategies.len();
                continue;
            }
            let mesh = match &packed {
                Some(c) => crowd::padded(c, bones as usize),
                None => crowd::tiny_mesh(bones as usize),
            };
            let (spacing, view_proj, light) = framing(&mesh, capacity as usize, width, height);
            let case = MeshCase {
                kind,
                character,
                mesh,
                bones,
                instance_counts: instance_counts.clone(),
                capacity,
                width,
                height,
                spacing,
                view_proj,
                light,
            };
            for &strategy in &plan.strategies {
                self.measure_strategy(&case, strategy, &empty_pass);
            }
        }
        Ok(())
    }

    fn make_renderer(
        &self,
        case: &MeshCase<'_>,
        strategy: UploadPath,
        timestamps: bool,
    ) -> RenderResult<SkinnedRenderer> {
        SkinnedRenderer::with_upload(
            self.ctx,
            &case.mesh,
            RendererOptions {
                width: case.width,
                height: case.height,
                readback: false,
                shadows: self.plan.shadows(),
            },
            UploadOptions {
                upload: strategy,
                instances: case.capacity,
                timestamps,
                ..UploadOptions::default()
            },
        )
    }

    /// One strategy's cells on `case`: every instance count, then the fast ones again.
    fn measure_strategy(
        &mut self,
        case: &MeshCase<'_>,
        strategy: UploadPath,
        empty_pass: &EmptyPass,
    ) {
        if !self.measured.contains(&strategy) {
            self.done += case.instance_counts.len();
            return;
        }
        // The first timing writes timestamps (when the device has them), for the GPU
        // column; the cells faster than `plan.retime_below` are then timed again without them,
        // for host spans free of their cost (docs/profiling.md).
        let timestamps = self.ctx.info().timestamp_valid_bits > 0;
        let mut renderer = match self.make_renderer(case, strategy, timestamps) {
            Ok(r) => r,
            Err(e) => {
                self.skipped.push(Skip {
                    strategy: Some(strategy),
                    mesh: Some(case.kind),
                    bones: Some(case.bones),
                    reason: e.to_string(),
                });
                self.done += case.instance_counts.len();
                return;
            }
        };
        if strategy == UploadPath::Palette(UploadStrategy::UboDynamic)
            && self.upload_memory.is_empty()
        {
            self.upload_memory = format!("{:?}", renderer.upload_memory());
        }
        let bones_in_palette = case.mesh.bone_count;
        let layout_instances = case.capacity as usize;
        let mut crowd = match case.character {
            Some(Subject::Obj(c)) => {
                Crowd::character(c, bones_in_palette, case.spacing, layout_instances)
            }
            Some(Subject::Gltf(c)) => {
                Crowd::gltf(c, bones_in_palette, case.spacing, layout_instances)
            }
            None => Crowd::synthetic(bones_in_palette, case.spacing, layout_instances),
        };
        let first_cell = self.cells.len();
        for &instances in &case.instance_counts {
            self.done += 1;
            self.time_cell(
                &mut renderer,
                &mut crowd,
                case,
                strategy,
                instances,
                empty_pass,
            );
        }
        drop(renderer);
        self.retime_without_timestamps(case, strategy, &mut crowd, first_cell, empty_pass);
    }

    /// The first (timestamped) timing of one cell.
    fn time_cell(
        &mut self,
        renderer: &mut SkinnedRenderer,
        crowd: &mut Crowd<'_>,
        case: &MeshCase<'_>,
        strategy: UploadPath,
        instances: u32,
        empty_pass: &EmptyPass,
    ) {
        let settings = self.settings(case, instances);
        match measure::measure_cell(
            renderer,
            crowd,
            &settings,
            self.empty,
            empty_pass,
            &mut self.frame_counter,
        ) {
            Ok(cell) => {
                (self.progress)(Step::Cell {
                    done: self.done,
                    line: &format!(
                        "[{:>3}/{}] {}: {}",
                        self.done,
                        self.total,
                        cell_name(strategy, case, instances),
                        cell_timing(&cell)
                    ),
                });
                self.cells.push(cell);
            }
            Err(e) => self.skipped.push(Skip {
                strategy: Some(strategy),
                mesh: Some(case.kind),
                bones: Some(case.bones),
                reason: format!("{instances} instances: {e}"),
            }),
        }
    }

    /// Times the cells from `first_cell` on that were faster than `plan.retime_below` again, on a
    /// renderer without timestamps, keeping the GPU columns of the first timing.
    fn retime_without_timestamps(
        &mut self,
        case: &MeshCase<'_>,
        strategy: UploadPath,
        crowd: &mut Crowd<'_>,
        first_cell: usize,
        empty_pass: &EmptyPass,
    ) {
        let fast: Vec<usize> = (first_cell..self.cells.len())
            .filter(|&k| {
                self.cells[k].host_timestamped
                    && self.cells[k].frame.median < self.plan.retime_below
            })
            .collect();
        if fast.is_empty() {
            return;
        }
        let mut plain = match self.make_renderer(case, strategy, false) {
            Ok(r) => r,
            Err(e) => {
                (self.progress)(Step::Line(&format!(
                    "  {} {} bones: host spans keep the timestamps' cost ({e})",
                    strategy.name(),
                    case.bones
                )));
                return;
            }
        };
        for k in fast {
            let instances = self.cells[k].instances;
            let settings = self.settings(case, instances);
            match measure::measure_cell(
                &mut plain,
                crowd,
                &settings,
                self.empty,
                empty_pass,
                &mut self.frame_counter,
            ) {
                Ok(mut host) => {
                    (self.progress)(Step::Line(&format!(
                        "      {}: again without timestamps, {}",
                        cell_name(strategy, case, instances),
                        cell_timing(&host)
                    )));
                    let timed = &self.cells[k];
                    host.spans.gpu_transfer = timed.spans.gpu_transfer;
                    host.spans.gpu_total = timed.spans.gpu_total;
                    self.cells[k] = host;
                }
                // The timestamped timing stands (marked *): losing the run for the
                // second timing of one cell would be worse.
                Err(e) => (self.progress)(Step::Line(&format!(
                    "  {} {} bones {} instances: host spans keep the timestamps' cost ({e})",
                    strategy.name(),
                    case.bones,
                    instances
                ))),
            }
        }
    }

    fn settings(&self, case: &MeshCase<'_>, instances: u32) -> CellSettings {
        CellSettings {
            mesh: case.kind,
            instances,
            warmup: self.plan.warmup,
            frames: self.plan.frames,
            view_proj: case.view_proj,
            light: case.light,
        }
    }
}

/// A cell as the progress lines name it, in aligned columns.
fn cell_name(strategy: UploadPath, case: &MeshCase<'_>, instances: u32) -> String {
    format!(
        "{:<16} {:<5} {:>4} bones {:>4} instances",
        strategy.name(),
        case.kind.name(),
        case.bones,
        instances
    )
}

/// A cell's median frame and host write, for the progress lines.
fn cell_timing(cell: &CellResult) -> String {
    format!(
        "frame {:>9.1} µs, write {:>8.1} µs",
        cell.frame.median * 1e6,
        cell.spans.host_write.median * 1e6
    )
}

/// The glTF mesh as the report names it: the file, its palette and mesh, the clip it plays.
pub fn describe_gltf(character: &GltfCharacter) -> String {
    let name = character.asset.path.file_name().map_or_else(
        || character.asset.path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let clip = character
        .clip
        .map_or("no clip (the rest pose)".to_string(), |c| {
            format!(
                "clip {:?}, {} frames at {} fps",
                character.asset.clips[c].name,
                character.frame_count(),
                character.fps
            )
        });
    format!(
        "{name}: {} palette entries, {} vertices, {} triangles; {clip}",
        character.figure.palette.len(),
        character.mesh.vertices.len(),
        character.mesh.indices.len() / 3
    )
}

/// The grid spacing for `mesh` and a camera that sees `instances` of them.
fn framing(
    mesh: &SkinnedMesh,
    instances: usize,
    width: u32,
    height: u32,
) -> (f32, glam::Mat4, LightView) {
    let (lo, hi) = crowd::mesh_bounds(mesh);
    let size = hi - lo;
    let spacing = (size.x.max(size.z) * 1.25).max(0.1);
    let (min, max) = crowd::grid_bounds(lo, hi, instances, spacing);
    let aspect = width as f32 / height as f32;
    let camera = Camera::three_quarter(min, max.max(min + Vec3::splat(1e-3)), aspect);
    (
        spacing,
        camera.view_proj(aspect),
        LightView::around(min, max),
    )
}
