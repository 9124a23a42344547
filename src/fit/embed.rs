//! The whole fit in one call: mesh → distance field and medial spheres → graph → search →
//! split → refinement → short branches → the mesh's proportions and a second embedding at them
//! ("Anatomy") → joints in mesh coordinates; and the rig files made from it, in memory
//! (docs/rigging.md, the list of stages under its title). Deterministic.

use std::time::{Duration, Instant};

use glam::{DQuat, DVec3};

use crate::fit::anatomy;
use crate::fit::bridge;
use crate::fit::discretize::{Discretization, DiscretizeOptions, discretize};
use crate::fit::error::FitError;
use crate::fit::field::{MedialSpheres, Sphere};
use crate::fit::graph::SphereGraph;
use crate::fit::mesh::FitMesh;
use crate::fit::narrowing;
use crate::fit::neck::{find_neck, head_middle};
use crate::fit::orient::Up;
use crate::fit::pieces::check_standing;
use crate::fit::reduce::ReducedSkeleton;
use crate::fit::refine::{Energy, Mirror, MirroredJoints, RefinedBone, refine_within};
use crate::fit::report::{Bridges, EXTREMITY_LIMIT, FitReport, FitState, beyond_leaves, check_fit};
use crate::fit::search::{Embedding, Search, SearchFailure, SearchMirror, SearchOptions};
use crate::fit::skeleton::{FitSkeleton, SkeletonProblem};
use crate::fit::split::points_along;
use crate::fit::symmetry::{MirrorPlane, find_mirror_plane};
use crate::formats::pinocchio::{FittedJoint, InputJoint, JointMap};
use crate::formats::{ObjMesh, write_attachment, write_fitted_skeleton};
use crate::rig::export::pinocchio_input;
use crate::rig::skeleton::Skeleton;
use crate::skin::heat::{HeatOptions, bone_heat_weights};

/// Where the skeleton comes from.
#[derive(Clone, Copy, Debug)]
pub enum SkeletonSource<'a> {
    /// An ASF rest pose without the dropped subtrees (per bone, as `rig::export` marks them).
    Asf {
        skeleton: &'a Skeleton,
        dropped: &'a [bool],
    },
    /// A Pinocchio input skeleton, with the joint map that names its joints when there is one.
    Input {
        joints: &'a [InputJoint],
        map: Option<&'a JointMap>,
    },
}

/// A joint the user fixed (`rig --pin JOINT=X,Y,Z`): the search and the refinement keep it
/// exactly there (docs/rigging.md, "Pins").
#[derive(Clone, Debug, PartialEq)]
pub struct Pin {
    /// The joint's name (the ASF bone ending there, or the input skeleton's name) or its index
    /// in skeleton.out.
    pub joint: String,
    /// Mesh coordinates.
    pub position: DVec3,
}

/// The options of every stage.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    pub discretize: DiscretizeOptions,
    pub search: SearchOptions,
    /// Rounds of the refinement (each: all joints, then joint by joint).
    pub refine_passes: usize,
    /// The mesh axis that points up (`rig --up`, `fit/orient.rs`).
    pub up: Up,
    pub pins: Vec<Pin>,
    /// Whether the mesh's own proportions rescale the skeleton (docs/rigging.md, "Anatomy");
    /// off, one height ratio scales it whole.
    pub anatomy: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            discretize: DiscretizeOptions::default(),
            search: SearchOptions::default(),
            refine_passes: 10,
            up: Up::Y,
            pins: Vec::new(),
            anatomy: true,
        }
    }
}

/// The stages, as progress reports name them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Discretize,
    Graph,
    Search,
    Refine,
    Weights,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Discretize => "distance field and medial spheres",
            Stage::Graph => "sphere graph and shortest paths",
            Stage::Search => "embedding search",
            Stage::Refine => "refinement",
            Stage::Weights => "bone heat weights",
        }
    }
}

/// The figures of one fit, for `-v`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitFigures {
    pub octree_cells: usize,
    pub octree_leaves: usize,
    pub spheres: usize,
    pub graph_edges: usize,
    pub reduced_joints: usize,
    pub search_nodes: usize,
    pub search_cost: f64,
    pub energy_before: f64,
    pub energy_after: f64,
}

/// Wall-clock time per stage.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitTimings {
    pub distance_field: Duration,
    pub spheres: Duration,
    pub graph: Duration,
    pub search: Duration,
    pub refine: Duration,
    pub weights: Duration,
    /// Finding the mirror plane.
    pub symmetry: Duration,
    /// The fit report's checks.
    pub checks: Duration,
}

impl FitTimings {
    pub fn total(&self) -> Duration {
        self.distance_field
            + self.spheres
            + self.graph
            + self.symmetry
            + self.search
            + self.refine
            + self.checks
            + self.weights
    }
}

/// A fitted skeleton.
#[derive(Clone, Debug)]
pub struct Fit {
    /// Pinocchio's `skeleton.out` joints, in mesh coordinates.
    pub joints: Vec<FittedJoint>,
    /// Per joint: its name (the ASF bone ending there, or the input file's name).
    pub names: Vec<String>,
    /// The joint map for `joint_names.txt` (an ASF source, or an input with its map).
    pub joint_map: Option<JointMap>,
    /// The medial spheres and their graph's edges, in mesh coordinates (for pictures).
    pub medial: MedialSpheres,
    pub figures: FitFigures,
    pub timings: FitTimings,
    /// The self-checks and their verdict (`fit_report.json`).
    pub report: FitReport,
}

/// Per joint, its pin in the unit frame; an unknown joint is an error naming the known ones.
fn resolve_pins(
    pins: &[Pin],
    skeleton: &FitSkeleton,
    mesh: &FitMesh,
) -> Result<Vec<Option<DVec3>>, FitError> {
    let mut out = vec![None; skeleton.len()];
    for pin in pins {
        let j = skeleton
            .names
            .iter()
            .position(|n| *n == pin.joint)
            .or_else(|| {
                pin.joint
                    .parse::<usize>()
                    .ok()
                    .filter(|&i| i < skeleton.len())
            })
            .ok_or_else(|| FitError::UnknownPin {
                joint: pin.joint.clone(),
                known: skeleton.names.join(", "),
            })?;
        out[j] = Some(mesh.normalisation.to_unit(pin.position));
    }
    Ok(out)
}

/// Fits the skeleton into the mesh. `progress` hears of each stage as it ends.
pub fn fit_skeleton(
    mesh: &FitMesh,
    source: SkeletonSource,
    options: &FitOptions,
    progress: &mut dyn FnMut(Stage, Duration),
) -> Result<Fit, FitError> {
    let clock = Instant::now();
    let geometry = discretize(mesh, &options.discretize)?;
    progress(Stage::Discretize, clock.elapsed());
    let mut timings = FitTimings {
        distance_field: geometry.timings.surface + geometry.timings.field,
        spheres: geometry.timings.samples + geometry.timings.spheres + geometry.timings.edges,
        ..FitTimings::default()
    };
    // The body's height (its box, sheets left out: `FitMesh::new`) and floor come from the
    // surface the skeleton is fitted into: a hair card above the head or a sheet below the
    // feet is not the character's.
    let unit_height = mesh.mesh_height() * mesh.normalisation.scale;
    let bottom = mesh
        .surface_positions()
        .iter()
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min);
    let (skeleton, joint_map) = skeleton_to_fit(source, unit_height)?;
    let clock = Instant::now();
    let mut graph = SphereGraph::new(&geometry.medial);
    let bridges = bridge::bridges(&graph, &geometry.field, &geometry.surface, unit_height);
    let bridged = (!bridges.is_empty()).then(|| Bridges {
        parts: graph.components().len(),
        ends: bridges
            .iter()
            .map(|&(a, b)| {
                let to_mesh = |v: usize| mesh.normalisation.to_mesh(graph.centre(v));
                (to_mesh(a), to_mesh(b))
            })
            .collect(),
    });
    if !bridges.is_empty() {
        let mut medial = geometry.medial.clone();
        medial.edges.extend(&bridges);
        graph = SphereGraph::new(&medial);
    }
    timings.graph = clock.elapsed();
    progress(Stage::Graph, timings.graph);

    let pins = resolve_pins(&options.pins, &skeleton, mesh)?;
    let clock = Instant::now();
    // Measured on the union's surface: a piece's vertices inside another lie off it, at
    // their depth, mirrored or not.
    let plane = find_mirror_plane(&geometry.field, mesh.surface_positions(), unit_height);
    timings.symmetry = clock.elapsed();
    let context = PassContext {
        mesh,
        geometry: &geometry,
        graph: &graph,
        options,
        pins: &pins,
        plane: &plane,
        height: unit_height,
        bottom,
    };
    let first = embed_pass(&context, &skeleton, &mut timings)?;
    let (skeleton, pass, mut report) = second_embedding(&context, skeleton, first, &mut timings);
    report.bridges = bridged;
    report.sheets = mesh.figures.sheet_pieces;
    report.mesh = mesh.figures;
    progress(Stage::Search, timings.search);
    progress(Stage::Refine, timings.refine);
    let Pass {
        unit,
        nodes,
        cost,
        energy: (energy_before, energy_after),
        search_stopped: _,
        hips_parted,
        leg_paths: _,
    } = pass;
    report.hips_parted = hips_parted;

    let joints = unit
        .iter()
        .zip(&skeleton.parents)
        .map(|(&p, &parent)| FittedJoint {
            position: mesh.normalisation.to_mesh(p),
            parent,
        })
        .collect();
    let medial = medial_in_mesh(&geometry, mesh);
    Ok(Fit {
        joints,
        names: skeleton.names.clone(),
        joint_map,
        medial,
        figures: FitFigures {
            octree_cells: geometry.octree_figures.cells,
            octree_leaves: geometry.octree_figures.leaves,
            spheres: graph.len(),
            graph_edges: graph.edge_count(),
            reduced_joints: ReducedSkeleton::new(&skeleton).len(),
            search_nodes: nodes,
            search_cost: cost,
            energy_before,
            energy_after,
        },
        timings,
        report,
    })
}

/// The first embedding `first` of `skeleton` judged, and when the mesh's own proportions or the
/// arms' pose differ from the skeleton's (docs/rigging.md, "Anatomy"), a second embedding at
/// them, which replaces the first only when it passes the checks the first passed. Returns the
/// skeleton and embedding that stand, with their report.
fn second_embedding(
    context: &PassContext,
    skeleton: FitSkeleton,
    first: Pass,
    timings: &mut FitTimings,
) -> (FitSkeleton, Pass, FitReport) {
    let PassContext {
        geometry,
        options,
        plane,
        height,
        bottom,
        ..
    } = *context;
    let mut checks = Duration::ZERO;
    let mut judge = |skeleton: &FitSkeleton, pass: &Pass| {
        let clock = Instant::now();
        let report = context.judge(skeleton, pass);
        checks += clock.elapsed();
        report
    };
    if !options.anatomy {
        let report = judge(&skeleton, &first);
        timings.checks = checks;
        return (skeleton, first, report);
    }
    // Where the body ends below the first embedding's root decides the legs' length, and the
    // rest of the skeleton fills the height they leave.
    let plane_x = if plane.symmetric {
        plane.x
    } else {
        first.unit[0].x
    };
    let proportions = anatomy::measure(
        &geometry.field,
        &skeleton,
        (&first.unit, first.leg_paths.as_ref()),
        plane_x,
        bottom,
        height,
    );
    let turns = anatomy::arm_turns(&skeleton, &first.unit);
    let rescales = proportions.as_ref().is_some_and(|p| !p.is_rest());
    let (skeleton, pass, second, mut report) = if rescales || !turns.is_empty() {
        let mut changed = match &proportions {
            Some(p) if rescales => anatomy::rescale(&skeleton, p),
            _ => skeleton.clone(),
        };
        changed = anatomy::repose(&changed, &turns);
        embed_again(context, (skeleton, first), changed, timings, &mut judge)
    } else {
        let report = judge(&skeleton, &first);
        (skeleton, first, Ok(()), report)
    };
    let mut pass = pass;
    let crotch = proportions.as_ref().map(|p| p.crotch);
    let mut head_held = None;
    if let Some((upright, leaf)) = upright_head(
        context, &skeleton, &mut pass, &report, crotch, timings, &mut judge,
    ) {
        report = upright;
        head_held = Some(context.mesh.normalisation.to_mesh(leaf));
    }
    let mut spine_lifted = None;
    let hip_target = proportions
        .as_ref()
        .map(|p| bottom + (p.crotch - bottom) / anatomy::CROTCH_OF_HIP);
    if let Some((lifted, lift)) = lift_trunk(
        context, &skeleton, &mut pass, hip_target, &report, &mut judge,
    ) {
        report = lifted;
        spine_lifted = Some(lift / height);
    }
    if let Some(held) = hold_girdles(context, &skeleton, &mut pass, &report, &mut judge) {
        report = held;
    }
    if let Some((stretched, stretches)) =
        reach_extremities(context, &skeleton, &mut pass, &report, &mut judge)
    {
        report = stretched;
        report.arms_stretched = stretches
            .iter()
            .map(|s| (skeleton.names[s.pivot].clone(), s.factor))
            .collect();
    }
    bend_at_narrowings(context, &skeleton, &mut pass, &mut report, &mut judge);
    report.spine_lifted = spine_lifted;
    report.head_held = head_held;
    timings.checks = checks;
    let detail = match (&second, rescales) {
        (Err(e), _) => format!("the embedding at them was not kept ({e}); kept the first"),
        (Ok(()), true) => "the skeleton rescaled to them".to_string(),
        (Ok(()), false) => "within the spread of the rest skeleton's, kept".to_string(),
    };
    report.proportions = proportions.map(|p| {
        anatomy::ProportionsUsed::new(&p, bottom, height, rescales && second.is_ok(), detail)
    });
    report.arms_turned = if second.is_ok() {
        turns
            .iter()
            .map(|t| (skeleton.names[t.pivot].clone(), t.degrees))
            .collect()
    } else {
        Vec::new()
    };
    (skeleton, pass, report)
}

/// The skeleton `changed` (rescaled or reposed from `first`'s) embedded again: it stands when
/// its fit passes the checks, or when the first's fails them too; otherwise the first stands,
/// with why the second was not kept.
fn embed_again(
    context: &PassContext,
    (skeleton, first): (FitSkeleton, Pass),
    changed: FitSkeleton,
    timings: &mut FitTimings,
    judge: &mut impl FnMut(&FitSkeleton, &Pass) -> FitReport,
) -> (FitSkeleton, Pass, Result<(), String>, FitReport) {
    match embed_pass(context, &changed, timings) {
        Ok(second) => {
            let second_report = judge(&changed, &second);
            if second_report.passed() {
                return (changed, second, Ok(()), second_report);
            }
            let first_report = judge(&skeleton, &first);
            if first_report.passed() {
                let failed = second_report.failures().next().map_or("", |c| c.name);
                let why = format!("its fit failed check `{failed}`, the first passed");
                (skeleton, first, Err(why), first_report)
            } else {
                (changed, second, Ok(()), second_report)
            }
        }
        Err(e) => {
            let first_report = judge(&skeleton, &first);
            (skeleton, first, Err(e.to_string()), first_report)
        }
    }
}

/// Where a head bent into the face is held ([`upright_head`]): above the head's middle (its
/// deepest point on the mirror plane) by this share of the depth there, that is, of the way
/// to the top of a round head. The demo family's true head joints lie 0.39 to 0.86 of it
/// above the middle (median 0.61), and the fit's own leaves, where the search finds the head,
/// 0.35 to 0.67 on all but two; the low end, since a leaf held higher pulls the thorax up
/// with it (docs/rigging.md, "Anatomy", "A head bent into the face").
const HEAD_LEAF_RISE: f64 = 0.4;

/// The embedding `pass`, judged `report`, whose head's bone turned from its rest direction
/// into the face or the back of the head (the `head_upright` check failed), embedded again
/// with the head's leaf held above the middle of the mesh's head ([`head_middle`]: the
/// deepest point on the mirror plane above the neck [`find_neck`] finds; [`HEAD_LEAF_RISE`]),
/// as a pin holds a joint. The new report and where the leaf was held (unit frame) when that
/// embedding passes `head_upright` and every check the first passed; `None` (and `pass` as it
/// was) otherwise, or with the head pinned, no crotch measured or no neck on the mid-line.
fn upright_head(
    context: &PassContext,
    skeleton: &FitSkeleton,
    pass: &mut Pass,
    report: &FitReport,
    crotch: Option<f64>,
    timings: &mut FitTimings,
    judge: &mut impl FnMut(&FitSkeleton, &Pass) -> FitReport,
) -> Option<(FitReport, DVec3)> {
    let head = skeleton.head()?;
    let bent = report
        .checks
        .iter()
        .any(|c| c.name == "head_upright" && c.applies && !c.passed);
    if !bent || context.pins[head].is_some() {
        return None;
    }
    // A leaf bent into the face reached an extremity there (the nose); one that also stopped
    // short of an extremity (as the `leaves_at_extremities` check measures) is another
    // failure (docs/rigging.md, "A head bent into the face").
    let short = context.shortfalls(skeleton, pass, &[head]);
    if short.iter().any(|&s| s > EXTREMITY_LIMIT * context.height) {
        return None;
    }
    let field = &context.geometry.field;
    let plane_x = if context.plane.symmetric {
        context.plane.x
    } else {
        pass.unit[0].x
    };
    let top = context.bottom + context.height;
    let neck = find_neck(field, plane_x, crotch?, top)?;
    let (middle, depth) = head_middle(field, plane_x, &neck, top)?;
    let leaf = middle + DVec3::Y * HEAD_LEAF_RISE * depth;
    let mut pins = context.pins.to_vec();
    pins[head] = Some(leaf);
    let held = PassContext {
        pins: &pins,
        ..*context
    };
    let upright = embed_pass(&held, skeleton, timings).ok()?;
    let after = judge(skeleton, &upright);
    let straightened = after
        .checks
        .iter()
        .any(|c| c.name == "head_upright" && c.passed);
    if !straightened || lost_a_check(report, &after) {
        return None;
    }
    *pass = upright;
    Some((after, leaf))
}

/// Whether a check that passed `before` fails `after`.
fn lost_a_check(before: &FitReport, after: &FitReport) -> bool {
    before
        .checks
        .iter()
        .zip(&after.checks)
        .any(|(b, a)| b.passed && !a.passed)
}

/// Applies `change` to the embedding `pass` judged `before`, and keeps it when no check that
/// passed fails for it: its report then, `None` (and `pass` as it was) otherwise.
fn keep_if_no_worse(
    skeleton: &FitSkeleton,
    pass: &mut Pass,
    before: &FitReport,
    judge: &mut impl FnMut(&FitSkeleton, &Pass) -> FitReport,
    change: impl FnOnce(&mut [DVec3]),
) -> Option<FitReport> {
    let kept = pass.unit.clone();
    change(&mut pass.unit);
    let after = judge(skeleton, pass);
    if lost_a_check(before, &after) {
        pass.unit = kept;
        return None;
    }
    Some(after)
}

/// The embedding `pass`, judged `report`, with a trunk sunk below the head's extremity lifted
/// to it ([`anatomy::spine_lift`]); the new report and the lift (unit frame) when it moved and
/// no check that passed fails. A trunk with a pinned joint stays.
fn lift_trunk(
    context: &PassContext,
    skeleton: &FitSkeleton,
    pass: &mut Pass,
    hip_target: Option<f64>,
    report: &FitReport,
    judge: &mut impl FnMut(&FitSkeleton, &Pass) -> FitReport,
) -> Option<(FitReport, f64)> {
    let lift = anatomy::spine_lift(skeleton, &pass.unit, context.height, hip_target, |leaves| {
        context.shortfalls(skeleton, pass, leaves)
    })?;
    if lift.joints.iter().any(|&(j, _)| context.pins[j].is_some()) {
        return None;
    }
    keep_if_no_worse(skeleton, pass, report, judge, |unit| {
        anatomy::lift_spine(unit, &lift)
    })
    .map(|after| (after, lift.lift))
}

/// The embedding `pass`, judged `report`, with each shoulder sunk below the joint its girdle
/// leaves (where the rest skeleton holds it above) turned back to its girdle's rest directions
/// ([`anatomy::hold_girdles`]); the new report when it changed and no check that passed fails.
/// Pinned girdles stay.
fn hold_girdles(
    context: &PassContext,
    skeleton: &FitSkeleton,
    pass: &mut Pass,
    report: &FitReport,
    judge: &mut impl FnMut(&FitSkeleton, &Pass) -> FitReport,
) -> Option<FitReport> {
    let girdles: Vec<Vec<usize>> = anatomy::shoulder_girdles(skeleton)
        .into_iter()
        .filter(|chain| chain.iter().all(|&j| context.pins[j].is_none()))
        .filter(|chain| {
            let (first, last) = (chain[0], chain[chain.len() - 1]);
            skeleton.parents[first].is_some_and(|start| {
                pass.unit[last].y < pass.unit[start].y
                    && skeleton.rest[last].y > skeleton.rest[start].y
            })
        })
        .collect();
    if girdles.is_empty() {
        return None;
    }
    keep_if_no_worse(skeleton, pass, report, judge, |unit| {
        anatomy::hold_girdles(skeleton, unit, &girdles)
    })
}

/// The embedding `pass`, judged `report`, with the arms whose leaves stopped short of their
/// extremities stretched to them ([`anatomy::arm_stretches`]); the new report and the
/// stretches when any arm stretched and no check that passed fails (a stretch that takes a
/// joint out of the mesh is not kept). Pinned arms stay.
fn reach_extremities(
    context: &PassContext,
    skeleton: &FitSkeleton,
    pass: &mut Pass,
    report: &FitReport,
    judge: &mut impl FnMut(&FitSkeleton, &Pass) -> FitReport,
) -> Option<(FitReport, Vec<anatomy::ArmStretch>)> {
    let mut stretches = anatomy::arm_stretches(skeleton, &pass.unit, context.height, |leaves| {
        context.shortfalls(skeleton, pass, leaves)
    });
    stretches.retain(|s| {
        context.pins[s.pivot].is_none() && s.joints.iter().all(|&j| context.pins[j].is_none())
    });
    if stretches.is_empty() {
        return None;
    }
    keep_if_no_worse(skeleton, pass, report, judge, |unit| {
        anatomy::stretch(unit, &stretches)
    })
    .map(|after| (after, stretches))
}

/// The embedding `pass`, judged `report`, with each limb's middle joint (knee, elbow) moved
/// to where the mesh narrows along it ([`narrowing::narrowing`]) when any joint moves and no
/// check that passed fails: `report` then becomes the new one, with the moves in its
/// `limbs_bent`. Pinned joints stay.
fn bend_at_narrowings(
    context: &PassContext,
    skeleton: &FitSkeleton,
    pass: &mut Pass,
    report: &mut FitReport,
    judge: &mut impl FnMut(&FitSkeleton, &Pass) -> FitReport,
) {
    let bends: Vec<narrowing::Bend> = narrowing::limbs(skeleton, &anatomy::limb_starts(skeleton))
        .into_iter()
        .filter(|limb| context.pins[limb.middle].is_none())
        .filter_map(|limb| narrowing::narrowing(&context.geometry.field, &pass.unit, limb))
        .collect();
    if bends.is_empty() {
        return;
    }
    let moved = keep_if_no_worse(skeleton, pass, report, judge, |unit| {
        for bend in &bends {
            unit[bend.limb.middle] = bend.at;
        }
    });
    if let Some(after) = moved {
        *report = after;
        report.limbs_bent = bends
            .iter()
            .map(|b| (skeleton.names[b.limb.middle].clone(), b.from, b.to))
            .collect();
    }
}

/// The medial spheres and their graph, in mesh coordinates.
fn medial_in_mesh(geometry: &Discretization, mesh: &FitMesh) -> MedialSpheres {
    MedialSpheres {
        spheres: geometry
            .medial
            .spheres
            .iter()
            .map(|s| Sphere {
                centre: mesh.normalisation.to_mesh(s.centre),
                radius: mesh.normalisation.length_to_mesh(s.radius),
            })
            .collect(),
        edges: geometry.medial.edges.clone(),
    }
}

/// The skeleton the source describes, at the mesh's height, and the joint map that names its
/// joints.
fn skeleton_to_fit(
    source: SkeletonSource,
    unit_height: f64,
) -> Result<(FitSkeleton, Option<JointMap>), FitError> {
    let (skeleton, joint_map) = match source {
        SkeletonSource::Asf { skeleton, dropped } => (
            FitSkeleton::from_asf(skeleton, dropped, unit_height),
            Some(pinocchio_input(skeleton, dropped).map),
        ),
        SkeletonSource::Input { joints, map } => (
            FitSkeleton::from_input(joints, map, unit_height),
            map.filter(|m| m.entries.len() == joints.len()).cloned(),
        ),
    };
    let skeleton = skeleton.map_err(|problem| match problem {
        SkeletonProblem::Flat => FitError::FlatSkeleton,
        SkeletonProblem::NoFeet => FitError::NoFeet,
    })?;
    Ok((skeleton, joint_map))
}

/// What one embedding needs besides the skeleton.
struct PassContext<'a> {
    mesh: &'a FitMesh,
    geometry: &'a Discretization,
    graph: &'a SphereGraph,
    options: &'a FitOptions,
    pins: &'a [Option<DVec3>],
    plane: &'a MirrorPlane,
    height: f64,
    /// The mesh's lowest point (unit frame y).
    bottom: f64,
}

impl PassContext<'_> {
    /// One embedding as the fit report's checks see it.
    fn state<'a>(&'a self, skeleton: &'a FitSkeleton, pass: &'a Pass) -> FitState<'a> {
        FitState {
            skeleton,
            joints: &pass.unit,
            field: &self.geometry.surface,
            vertices: self.mesh.surface_positions(),
            plane: *self.plane,
            height: self.height,
            bottom: self.bottom,
            pins: self.pins,
            search_stopped: pass.search_stopped.clone(),
            up: self.options.up,
        }
    }

    /// Per leaf in `leaves`, how far the mesh goes on beyond it past its radius (unit frame).
    fn shortfalls(&self, skeleton: &FitSkeleton, pass: &Pass, leaves: &[usize]) -> Vec<f64> {
        beyond_leaves(&self.state(skeleton, pass), leaves)
    }

    /// The fit report's checks on one embedding.
    fn judge(&self, skeleton: &FitSkeleton, pass: &Pass) -> FitReport {
        let state = self.state(skeleton, pass);
        let plane_x_mesh = self
            .mesh
            .normalisation
            .to_mesh(DVec3::new(self.plane.x, 0.5, 0.5))
            .x;
        check_fit(&state, plane_x_mesh)
    }
}

/// One embedding of one skeleton: the search, the split along its paths, the refinement and
/// the joints placed afterwards.
struct Pass {
    unit: Vec<DVec3>,
    nodes: usize,
    cost: f64,
    energy: (f64, f64),
    /// Why the search stopped before the end, when a budget ran out.
    search_stopped: Option<String>,
    /// Whether the hips were put at the rest skeleton's offsets from the root, the mesh not
    /// telling them apart ([`anatomy::part_hips`]).
    hips_parted: bool,
    /// The two legs' medial paths from the root (sphere centres, unit frame).
    leg_paths: Option<[Vec<DVec3>; 2]>,
}

/// The two legs' medial paths from the root: the sphere centres the split placed each leg
/// along, root first.
fn leg_paths(
    skeleton: &FitSkeleton,
    reduced: &ReducedSkeleton,
    paths: &[Vec<(DVec3, f64)>],
) -> Option<[Vec<DVec3>; 2]> {
    let legs: Vec<Vec<DVec3>> = reduced
        .joints
        .iter()
        .filter(|r| r.parent == Some(0) && r.chain.iter().any(|&j| skeleton.foot[j]))
        .filter_map(|r| {
            r.chain
                .first()
                .map(|&j| paths[j].iter().map(|m| m.0).collect())
        })
        .collect();
    <[Vec<DVec3>; 2]>::try_from(legs).ok()
}

fn embed_pass(
    context: &PassContext,
    skeleton: &FitSkeleton,
    timings: &mut FitTimings,
) -> Result<Pass, FitError> {
    let PassContext {
        geometry,
        graph,
        options,
        pins,
        plane,
        height,
        ..
    } = *context;
    let reduced = ReducedSkeleton::new(skeleton);
    let mut search_options = options.search;
    if plane.symmetric {
        search_options.mirror = Some(SearchMirror {
            plane: plane.x,
            height,
        });
    }
    let reduced_pins: Vec<Option<DVec3>> = reduced.joints.iter().map(|j| pins[j.joint]).collect();

    let clock = Instant::now();
    let search = Search::new(graph, skeleton, &reduced, search_options).with_pins(&reduced_pins);
    let name_of = |r: usize| skeleton.names[reduced.joints[r].joint].clone();
    let to_error = |failure: SearchFailure| match failure {
        SearchFailure::NoEmbedding { joint } => {
            inside_in_parts(context, name_of(joint)).unwrap_or(FitError::NoEmbedding {
                joint: name_of(joint),
            })
        }
        SearchFailure::NodeBudget { joint, nodes } => FitError::SearchNodeBudget {
            joint: name_of(joint),
            nodes,
        },
        SearchFailure::TimeBudget { joint, nodes } => FitError::SearchTimeBudget {
            joint: name_of(joint),
            seconds: clock.elapsed().as_secs_f64(),
            nodes,
        },
    };
    let (embedding, stopped) = search.run_or_complete().map_err(to_error)?;
    let search_stopped = stopped.map(|failure| to_error(failure).to_string());
    let search_stopped =
        search_stopped.map(|text| text.split('\n').next().unwrap_or_default().to_string());
    timings.search += clock.elapsed();

    let clock = Instant::now();
    let (mut unit, medial_paths) = split_embedding(graph, skeleton, &reduced, &embedding, pins);
    let energy = refine_embedding(
        geometry,
        skeleton,
        &mut unit,
        &medial_paths,
        options.refine_passes,
        pins,
        (plane.symmetric.then_some(plane), height),
    );
    if plane.symmetric && plane.p90 <= STRICT_P90 {
        mirror_pairs_exactly(skeleton, &mut unit, pins, plane);
    }
    let hips_parted = anatomy::part_hips(skeleton, &mut unit, pins);
    let leg_paths = leg_paths(skeleton, &reduced, &medial_paths);
    place_short_branches(skeleton, &mut unit);
    for (j, pin) in pins.iter().enumerate() {
        if let Some(p) = pin {
            unit[j] = *p;
        }
    }
    timings.refine += clock.elapsed();
    Ok(Pass {
        unit,
        nodes: embedding.nodes,
        cost: embedding.cost,
        energy,
        search_stopped,
        hips_parted,
        leg_paths,
    })
}

/// Parts of the graph with at least this share of the volume are counted and listed (up to
/// [`PARTS_LISTED`]) in [`FitError::InsideInParts`]: limbs, not crumbs.
const LISTED_SHARE: f64 = 0.01;
const PARTS_LISTED: usize = 4;

/// When the search found no embedding because the sphere graph is cut into parts of the body
/// (docs/rigging.md, "Several pieces and open meshes"), the error that says so: how many parts,
/// where the largest lie and how thin a limb may be before it has no spheres. `None` when one
/// part holds nearly all of it, and the search failed for another reason.
fn inside_in_parts(context: &PassContext, joint: String) -> Option<FitError> {
    let graph = context.graph;
    let parts = graph.components();
    if !bridge::body_is_cut(graph, &parts) {
        return None;
    }
    let total: f64 = parts.iter().map(|p| bridge::volume(graph, p)).sum();
    let body: Vec<&Vec<usize>> = parts
        .iter()
        .filter(|p| bridge::volume(graph, p) >= LISTED_SHARE * total)
        .collect();
    let to_mesh = |p: DVec3| context.mesh.normalisation.to_mesh(p);
    let described = body
        .iter()
        .take(PARTS_LISTED)
        .map(|part| {
            let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            for &v in part.iter() {
                let s = graph.sphere(v);
                lo = lo.min(to_mesh(s.centre - DVec3::splat(s.radius)));
                hi = hi.max(to_mesh(s.centre + DVec3::splat(s.radius)));
            }
            format!(
                "x {:.3}..{:.3}, y {:.3}..{:.3}, z {:.3}..{:.3}",
                lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let more = body.len().saturating_sub(PARTS_LISTED);
    let described = if more > 0 {
        format!("{described}; and {more} more")
    } else {
        described
    };
    Some(FitError::InsideInParts {
        joint,
        parts: body.len(),
        described,
        thinnest: context
            .mesh
            .normalisation
            .length_to_mesh(2.0 * context.options.discretize.medial.min_depth),
    })
}

/// Joint positions of the discrete embedding (unit frame): every reduced joint at its vertex,
/// the joints of its chain along the path there at their rest fractions; and per joint, the
/// medial path of its chain (centres and radii). Joints placed after the search stay NaN.
///
/// A pinned reduced joint's chain runs from its graph vertex on to the pin itself (and a chain
/// below a pinned joint starts at the pin), so that the joints between are spread up to the
/// pin rather than left where the graph ends (docs/rigging.md, "Pins").
fn split_embedding(
    graph: &SphereGraph,
    skeleton: &FitSkeleton,
    reduced: &ReducedSkeleton,
    embedding: &Embedding,
    pins: &[Option<DVec3>],
) -> (Vec<DVec3>, Vec<Vec<(DVec3, f64)>>) {
    let mut unit = vec![DVec3::NAN; skeleton.len()];
    let mut paths = vec![Vec::new(); skeleton.len()];
    unit[0] = pins[0].unwrap_or(graph.centre(embedding.vertices[0]));
    for (r, joint) in reduced.joints.iter().enumerate().skip(1) {
        let Some(parent) = joint.parent else { continue };
        let path = graph.path(embedding.vertices[parent], embedding.vertices[r]);
        let mut medial: Vec<(DVec3, f64)> = path
            .iter()
            .map(|&v| (graph.centre(v), graph.sphere(v).radius))
            .collect();
        if let Some(pin) = pins[reduced.joints[parent].joint]
            && let Some(&(_, radius)) = medial.first()
        {
            medial.insert(0, (pin, radius));
        }
        if let Some(pin) = pins[joint.joint] {
            let radius = medial.last().map_or(0.0, |m| m.1);
            medial.push((pin, radius));
        } else if joint.leaf {
            let start = graph.centre(embedding.vertices[parent]);
            extend_to_extremity(&mut medial, start, joint.rest_length);
        }
        let centres: Vec<DVec3> = medial.iter().map(|m| m.0).collect();
        let lengths: Vec<f64> = joint
            .chain
            .iter()
            .map(|&j| skeleton.bone_length(j))
            .collect();
        let fractions = crate::fit::split::cumulative_fractions(&lengths);
        for (&j, p) in joint.chain.iter().zip(points_along(&centres, &fractions)) {
            unit[j] = p;
            paths[j] = medial.clone();
        }
    }
    (unit, paths)
}

/// A leaf's medial path ends at the centre of its last sphere, up to a whole radius short of
/// the extremity the leaf's joint stands for (a toe tip, a finger tip), and splitting it there
/// shortens every bone of the chain by its share of that gap. So where the path from `start`
/// is shorter than the chain's `rest_length` (at the scale the search embedded), it goes on
/// through that sphere along its last step, by the shortfall but at most to the sphere's
/// surface, its radius tapering to zero. The chain is then split along the whole limb, and the
/// refinement's surface term pulls the leaf back inside by its margin (docs/rigging.md,
/// "Splitting").
fn extend_to_extremity(medial: &mut Vec<(DVec3, f64)>, start: DVec3, rest_length: f64) {
    let Some(&(end, radius)) = medial.last() else {
        return;
    };
    let from = match medial.len() {
        1 => start,
        n => medial[n - 2].0,
    };
    let mut length = start.distance(medial[0].0);
    length += medial
        .windows(2)
        .map(|w| w[0].0.distance(w[1].0))
        .sum::<f64>();
    let reach = (rest_length - length).clamp(0.0, radius);
    let direction = (end - from).normalize_or_zero();
    if direction != DVec3::ZERO && reach > 0.0 {
        medial.push((end + direction * reach, radius - reach));
    }
}

/// The refinement's soft mirror term: a pair `f` of the height from mirror images costs
/// `MIRROR_PAIR_WEIGHT · f²` (2.5 % costs 0.06, about what a bone half a percent of the height
/// outside its margin costs in the surface term) on a mesh whose mirrored surface lies within
/// [`STRICT_P90`] of itself (90 % of it); the weight falls linearly to zero at twice that.
/// A mesh only roughly symmetric (sveta, whose arms are posed a little differently: 90 %
/// within 1.47 %) keeps its spine on the plane but its pairs where its surface puts them: with
/// the pair term at 100 sveta's fit moved from 1.25 % to 1.34 % mean off Pinocchio's
/// (docs/rigging.md, "Symmetry").
const MIRROR_PAIR_WEIGHT: f64 = 100.0;
const STRICT_P90: f64 = 0.005;

/// The pair weight for a mesh whose mirrored surface's 90th percentile is `p90`.
fn mirror_pair_weight(p90: f64) -> f64 {
    MIRROR_PAIR_WEIGHT * ((2.0 * STRICT_P90 - p90) / STRICT_P90).clamp(0.0, 1.0)
}

/// Refines the searched joints, pinned ones held at their pins and, on a symmetric mesh, the
/// whole skeleton held symmetric about `plane` (the mirror pairs' weight scaled by the mesh's
/// `height`); returns the energy before and after.
fn refine_embedding(
    geometry: &Discretization,
    skeleton: &FitSkeleton,
    unit: &mut [DVec3],
    medial_paths: &[Vec<(DVec3, f64)>],
    passes: usize,
    pins: &[Option<DVec3>],
    (plane, height): (Option<&MirrorPlane>, f64),
) -> (f64, f64) {
    for (j, pin) in pins.iter().enumerate() {
        if let Some(p) = pin {
            unit[j] = *p;
        }
    }
    let searched: Vec<usize> = (0..skeleton.len())
        .filter(|&j| !skeleton.placed_after[j])
        .collect();
    let free: Vec<usize> = searched
        .iter()
        .copied()
        .filter(|&j| pins[j].is_none())
        .collect();
    let mirror = plane.map(|plane| Mirror {
        plane: plane.x,
        central: searched
            .iter()
            .copied()
            .filter(|&j| skeleton.central[j])
            .collect(),
        // Pairs are held by the soft term below, not projected.
        pairs: Vec::new(),
        fixed: pins.iter().map(Option::is_some).collect(),
    });
    let mirrored = plane.map(|plane| MirroredJoints {
        plane: plane.x,
        weight: mirror_pair_weight(plane.p90) / (height * height),
        pairs: searched
            .iter()
            .filter_map(|&j| {
                skeleton.mirror[j]
                    .filter(|&m| m > j && !skeleton.placed_after[m])
                    .map(|m| (j, m))
            })
            .collect(),
    });
    let mut bones = Vec::new();
    let mut bone_of = vec![None; skeleton.len()];
    for &j in &searched {
        let Some(p) = skeleton.parents[j] else {
            continue;
        };
        bone_of[j] = Some(bones.len());
        bones.push(RefinedBone {
            joint: j,
            parent: p,
            // The rest length at the scale the search embedded (the skeleton's height fitted
            // to the mesh's), not the discrete embedding's own size: that is short by the
            // extremities' radii and would hold the chains at their shortfall.
            target_length: skeleton.bone_length(j),
            direction: (unit[j] - unit[p]).normalize_or_zero(),
            medial: medial_paths[j].clone(),
        });
    }
    let mut pairs = Vec::new();
    for &j in &searched {
        if let (Some(m), Some(a)) = (skeleton.mirror[j], bone_of[j])
            && m > j
            && let Some(b) = bone_of[m]
        {
            pairs.push((a, b));
        }
    }
    let energy = Energy {
        distance: &geometry.field,
        bones,
        pairs,
        mirrored,
    };
    let report = refine_within(&energy, unit, &free, passes, mirror.as_ref());
    (report.start, report.end)
}

/// On a mesh symmetric within [`STRICT_P90`], each searched pair of mirror joints is put at the
/// mean of its two places, one the other's mirror image: the soft pair term of the refinement
/// leaves a pair the search embedded on different sides of a wide part (a hip in a big belly)
/// apart by what the distance term holds them to. A pinned joint stays at its pin and its
/// partner is its mirror image; two pinned partners stay as they are.
fn mirror_pairs_exactly(
    skeleton: &FitSkeleton,
    unit: &mut [DVec3],
    pins: &[Option<DVec3>],
    plane: &MirrorPlane,
) {
    let pairs = (0..skeleton.len())
        .filter_map(|j| skeleton.mirror[j].map(|m| (j, m)))
        .filter(|&(j, m)| m > j && !skeleton.placed_after[j] && !skeleton.placed_after[m])
        .collect();
    let mirror = Mirror {
        plane: plane.x,
        central: Vec::new(),
        pairs,
        fixed: pins.iter().map(Option::is_some).collect(),
    };
    mirror.apply(unit);
}

/// The embedding's size relative to the rest skeleton: total fitted bone length over total
/// rest bone length, over the searched bones.
fn embedded_scale(skeleton: &FitSkeleton, unit: &[DVec3]) -> f64 {
    let (mut fitted, mut rest) = (0.0, 0.0);
    for j in 1..skeleton.len() {
        if skeleton.placed_after[j] {
            continue;
        }
        if let Some(p) = skeleton.parents[j] {
            fitted += unit[j].distance(unit[p]);
            rest += skeleton.bone_length(j);
        }
    }
    if rest > 0.0 && fitted > 0.0 {
        fitted / rest
    } else {
        1.0
    }
}

/// Places the joints of short side branches: each bone's rest offset turned by the rotation that
/// takes its parent bone's rest direction to its fitted one, at the embedding's scale.
fn place_short_branches(skeleton: &FitSkeleton, unit: &mut [DVec3]) {
    let scale = embedded_scale(skeleton, unit);
    for j in 0..skeleton.len() {
        if !skeleton.placed_after[j] {
            continue;
        }
        let Some(p) = skeleton.parents[j] else {
            continue;
        };
        let turn = match skeleton.parents[p] {
            Some(pp) => {
                let rest = (skeleton.rest[p] - skeleton.rest[pp]).normalize_or_zero();
                let fitted = (unit[p] - unit[pp]).normalize_or_zero();
                if rest == DVec3::ZERO || fitted == DVec3::ZERO {
                    DQuat::IDENTITY
                } else {
                    DQuat::from_rotation_arc(rest, fitted)
                }
            }
            None => DQuat::IDENTITY,
        };
        unit[j] = unit[p] + turn * (skeleton.rest[j] - skeleton.rest[p]) * scale;
    }
}

/// The three rig files, as text.
#[derive(Clone, Debug)]
pub struct RigFiles {
    /// `skeleton.out`.
    pub skeleton: String,
    /// `attachment.out`.
    pub attachment: String,
    /// `joint_names.txt`, when the joints have bone names.
    pub joint_names: Option<String>,
    pub fit: Fit,
}

/// Fits the skeleton into the OBJ mesh and computes its bone heat weights: the content of
/// `skeleton.out`, `attachment.out` and `joint_names.txt`, as `marionette rig` writes them.
pub fn rig_files(
    obj: &ObjMesh,
    source: SkeletonSource,
    options: &FitOptions,
    progress: &mut dyn FnMut(Stage, Duration),
) -> Result<RigFiles, FitError> {
    let turned: Vec<DVec3> = obj
        .positions
        .iter()
        .map(|&p| options.up.to_y_up(p))
        .collect();
    let mesh = FitMesh::new(&turned, &obj.triangles)?;
    check_standing(mesh.mesh_bounds.1 - mesh.mesh_bounds.0)?;
    // Pins are given in mesh coordinates: turned into the fit's frame with the mesh.
    let mut turned_options = options.clone();
    for pin in &mut turned_options.pins {
        pin.position = options.up.to_y_up(pin.position);
    }
    let mut fit = fit_skeleton(&mesh, source, &turned_options, progress)?;
    // The joints, and the points the report gives, back in the mesh's own coordinates, where
    // the weights are computed.
    for joint in &mut fit.joints {
        joint.position = options.up.from_y_up(joint.position);
    }
    if let Some(held) = fit.report.head_held.as_mut() {
        *held = options.up.from_y_up(*held);
    }
    if let Some(bridges) = fit.report.bridges.as_mut() {
        for (a, b) in &mut bridges.ends {
            (*a, *b) = (options.up.from_y_up(*a), options.up.from_y_up(*b));
        }
    }
    let clock = Instant::now();
    let joints: Vec<DVec3> = fit.joints.iter().map(|j| j.position).collect();
    let parents: Vec<Option<usize>> = fit.joints.iter().map(|j| j.parent).collect();
    let weights = bone_heat_weights(
        &obj.positions,
        &obj.triangles,
        &joints,
        &parents,
        // A mesh the fit read as open (docs/rigging.md, "Several pieces and open meshes") is
        // weighted with visibility seeing through its holes.
        &HeatOptions {
            allow_open: mesh.figures.boundary_edges > 0,
            ..HeatOptions::default()
        },
    )
    .map_err(|e| FitError::Weights {
        detail: e.to_string(),
    })?;
    if weights.rows != obj.referenced {
        return Err(FitError::Weights {
            detail: format!(
                "{} weight rows for {} referenced vertices",
                weights.rows.len(),
                obj.referenced.len()
            ),
        });
    }
    fit.timings.weights = clock.elapsed();
    progress(Stage::Weights, fit.timings.weights);
    Ok(RigFiles {
        skeleton: write_fitted_skeleton(&fit.joints),
        attachment: write_attachment(&weights.weights, weights.bones),
        joint_names: fit.joint_map.as_ref().map(JointMap::write),
        fit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path of two centres 0.1 apart, the last of radius 0.05: a chain of rest length 0.12
    /// goes on 0.02 past the last centre along the path; one of 0.3 stops at the sphere's
    /// surface (0.05 past); one of 0.08 is not extended.
    #[test]
    fn a_leaf_path_reaches_on_by_its_shortfall_up_to_the_last_sphere_s_surface() {
        let path = vec![(DVec3::ZERO, 0.08), (DVec3::new(0.0, -0.1, 0.0), 0.05)];
        let extended = |rest: f64| {
            let mut p = path.clone();
            extend_to_extremity(&mut p, DVec3::ZERO, rest);
            p
        };
        let short = extended(0.12);
        assert_eq!(short.len(), 3);
        assert!((short[2].0 - DVec3::new(0.0, -0.12, 0.0)).length() < 1e-12);
        assert!((short[2].1 - 0.03).abs() < 1e-12);
        let long = extended(0.3);
        assert!((long[2].0 - DVec3::new(0.0, -0.15, 0.0)).length() < 1e-12);
        assert!(long[2].1.abs() < 1e-12);
        assert_eq!(extended(0.08), path);
    }

    /// On a symmetric mesh the pair of hips the search left apart meet at the mean of their
    /// places mirrored, by hand: (0.30, 0.40, 0.02) and (-0.26, 0.44, 0.06) mirrored in
    /// x = 0.01 give (0.29, 0.42, 0.04) and (-0.27, 0.42, 0.04); a pin holds its joint and
    /// mirrors its partner.
    #[test]
    fn mirror_pairs_meet_at_their_mean_mirrored() {
        let skeleton =
            FitSkeleton::from_input(&crate::fit::skeleton::tests::stick_figure(), None, 0.9)
                .unwrap();
        let index = |n: &str| skeleton.names.iter().position(|m| m == n).unwrap();
        let (l, r) = (index("lhip"), index("rhip"));
        assert_eq!(skeleton.mirror[l], Some(r));
        let plane = MirrorPlane {
            x: 0.01,
            median: 0.0,
            p90: 0.0,
            symmetric: true,
        };
        let mut unit = skeleton.rest.clone();
        unit[l] = DVec3::new(0.30, 0.40, 0.02);
        unit[r] = DVec3::new(-0.26, 0.44, 0.06);
        let mut pins = vec![None; skeleton.len()];
        mirror_pairs_exactly(&skeleton, &mut unit, &pins, &plane);
        assert!(
            unit[l].distance(DVec3::new(0.29, 0.42, 0.04)) < 1e-12,
            "{}",
            unit[l]
        );
        assert!(
            unit[r].distance(DVec3::new(-0.27, 0.42, 0.04)) < 1e-12,
            "{}",
            unit[r]
        );
        pins[r] = Some(DVec3::new(-0.26, 0.44, 0.06));
        unit[r] = DVec3::new(-0.26, 0.44, 0.06);
        mirror_pairs_exactly(&skeleton, &mut unit, &pins, &plane);
        assert!(unit[r].distance(DVec3::new(-0.26, 0.44, 0.06)) < 1e-12);
        assert!(
            unit[l].distance(DVec3::new(0.28, 0.44, 0.06)) < 1e-12,
            "{}",
            unit[l]
        );
    }
}
