//! Variants of the demo character with known true skeletons, for testing skeleton fitting on
//! more than one body (docs/demo.md, "Variants"): the default in its T-pose, the arms lowered
//! into an A-pose, tall and thin, short and wide, big-headed, and in the A-pose with big
//! cartoon ears; then (issue 22, `variant_shapes.rs`) round ears, arms hanging down, a gorilla,
//! short legs under a long torso, a big belly, separate eyes and teeth, and an open neck seam.
//!
//! Each is the default body deformed by a map of space: the true skeleton is the default rest
//! skeleton carried by the map, and the mesh is the zero set of the default field pulled back
//! through it (`value(p) = body(source(p))`), polygonised like the default. Where the map is
//! rigid around a joint, the joint sits in the body exactly as it does in the default. The
//! default character itself (`DemoCharacter`) is not touched by any of this.

use glam::{DQuat, DVec3};

use super::DemoError;
use super::body_plan::{BonePlan, METRES_PER_ASF_UNIT, bone_plan};
use super::body_shape::{BodyShape, Part, Primitive, smooth_min};
use super::mesh::{CELL_METRES, body_mesh, shape_mesh};
use super::rig::{RestRig, rest_rig};
use super::skeleton::demo_asf;
use super::surface_nets::{Grid, TriangleMesh, polygonise};
use super::variant_shapes::{
    ARMS_DOWN_DEGREES, ARMS_FORWARD_DEGREES, HeightMap, LONG_TORSO, Limbs, SHORT_LEGS,
    ThighSqueeze, WIDE_STANCE_DEGREES, big_belly, chin, eyes_and_teeth, gorilla, lower_arms,
    open_neck_seam, round_ears, skirt, tail, turn_limbs,
};
use crate::formats::Asf;

/// One test character: its skeleton (the truth a fit is measured against) and its mesh, both
/// in ASF units with the root at the origin, like the default demo's.
#[derive(Clone, Debug)]
pub struct Variant {
    pub name: &'static str,
    pub asf_text: String,
    pub asf: Asf,
    /// The rest skeleton as Pinocchio's fitted joints, with the joint map and the input
    /// skeleton (thumbs dropped, as `export-pinocchio` does).
    pub rest: RestRig,
    pub mesh: TriangleMesh,
    /// The skeleton a fit is given: the variant's own (`asf`), except where the variant is
    /// about fitting a skeleton in another pose (`arms-down` gets the T-pose one). Its bones
    /// are the same as `asf`'s, so the fitted joints compare with `rest.joints` one to one.
    pub fit_asf: Asf,
}

/// The variants' names, in the order [`variants`] returns them.
pub const VARIANT_NAMES: [&str; 18] = [
    "t-pose",
    "a-pose",
    "tall-thin",
    "short-wide",
    "big-head",
    "big-ears",
    "round-ears",
    "arms-down",
    "gorilla",
    "short-legs",
    "big-belly",
    "eyes-teeth",
    "open-neck",
    "thighs-together",
    "tail",
    "wide-stance",
    "arms-forward",
    "skirt",
];

/// The variants whose mesh is more than one closed piece, or open: the fit reads them through
/// the winding number of all their pieces (docs/rigging.md, "Several pieces and open meshes").
pub const PIECEWISE_VARIANTS: [&str; 3] = ["eyes-teeth", "open-neck", "skirt"];

/// How far the A-pose lowers each arm from the T-pose, about the front-back axis through the
/// shoulder joint.
pub const A_POSE_DEGREES: f64 = 40.0;

/// The A-pose's grid spacing. The arms, tilted against the grid, show surface nets an ambiguous
/// (checkerboard) cell face at many spacings, the default's 1.05 cm among them; 1 cm has none.
/// A change to the body or the angle may need another spacing: the variants' test says so.
pub const A_POSE_CELL_METRES: f64 = 0.01;

/// Scale of the tall and thin variant (x, y, z), and of the short and wide one.
pub const TALL_THIN: DVec3 = DVec3::new(0.8, 1.15, 0.8);
pub const SHORT_WIDE: DVec3 = DVec3::new(1.3, 0.85, 1.3);

/// How much larger the big head is, about the point under its chin.
pub const BIG_HEAD: f64 = 1.6;

/// The big ears (metres), on the A-pose body: each leaves the side of the head at
/// [`EAR_ROOT`] (the left one; the right mirrors it), [`EAR_LENGTH`] long and level, as thick
/// as an upper arm at its root and a forearm at its tip. Longer than half an arm and exactly
/// along the T-pose arms' rest direction, while the real arms hang 40° below it, they look like
/// a better pair of arms to a search that only sees limb-like runs and their directions.
pub const EAR_ROOT: DVec3 = DVec3::new(0.06, 0.645, 0.0);
pub const EAR_LENGTH: f64 = 0.35;
pub const EAR_RADII: (f64, f64) = (0.05, 0.03);
/// The blend between the ears and the head (metres).
const EAR_BLEND: f64 = 0.02;

/// Every variant.
pub fn variants() -> Result<Vec<Variant>, DemoError> {
    VARIANT_NAMES.iter().map(|name| variant(name)).collect()
}

/// The variant called `name` (one of [`VARIANT_NAMES`]).
pub fn variant(name: &str) -> Result<Variant, DemoError> {
    let plan = bone_plan();
    let shape = BodyShape::around(&plan);
    let (name, plan, mesh) = match name {
        "t-pose" => ("t-pose", plan, body_mesh(&shape)?),
        "a-pose" => {
            let lower = ArmLowering::new(&plan);
            let moved = move_joints(&plan, |p| lower.target(p));
            let (lo, hi) = shape.bounds();
            let mesh = warped_mesh(&shape, lo, hi, A_POSE_CELL_METRES, &|p| lower.source(p))?;
            ("a-pose", moved, mesh)
        }
        "tall-thin" | "short-wide" => {
            let (name, scale) = if name == "tall-thin" {
                ("tall-thin", TALL_THIN)
            } else {
                ("short-wide", SHORT_WIDE)
            };
            let moved = move_joints(&plan, |p| p * scale);
            let (lo, hi) = shape.bounds();
            let mesh = warped_mesh(&shape, lo * scale, hi * scale, CELL_METRES, &|p| p / scale)?;
            (name, moved, mesh)
        }
        "big-head" => {
            let (big, pivot) = big_head(&shape, &plan);
            let moved = move_joints(&plan, |p| {
                if p.y > pivot.y {
                    pivot + (p - pivot) * BIG_HEAD
                } else {
                    p
                }
            });
            ("big-head", moved, body_mesh(&big)?)
        }
        "big-ears" => {
            let lower = ArmLowering::new(&plan);
            let moved = move_joints(&plan, |p| lower.target(p));
            let ears = big_ears();
            let (lo, hi) = shape.bounds();
            // The ears are added after the lowering, which would turn them down with the arms.
            let field =
                |p: DVec3| smooth_min(shape.value(lower.source(p)), ears.value(p), EAR_BLEND);
            let mesh = field_mesh(lo, hi, A_POSE_CELL_METRES, &field)?;
            ("big-ears", moved, mesh)
        }
        "round-ears" => ("round-ears", plan, body_mesh(&round_ears(&shape))?),
        "arms-down" => {
            let (lowered, moved) = lower_arms(&shape, &plan, ARMS_DOWN_DEGREES);
            ("arms-down", moved, body_mesh(&lowered)?)
        }
        "gorilla" => {
            // Tilted arms again: the A-pose's spacing has no ambiguous cell here either.
            let (body, moved) = gorilla(&plan);
            ("gorilla", moved, shape_mesh(&body, A_POSE_CELL_METRES)?)
        }
        "short-legs" => {
            let map = HeightMap::new(&[SHORT_LEGS, LONG_TORSO]);
            let moved = move_joints(&plan, |p| DVec3::new(p.x, map.forward(p.y), p.z));
            let (lo, hi) = shape.bounds();
            let to = |p: DVec3| DVec3::new(p.x, map.forward(p.y), p.z);
            let from = |p: DVec3| DVec3::new(p.x, map.inverse(p.y), p.z);
            let mesh = warped_mesh(&shape, to(lo), to(hi), CELL_METRES, &from)?;
            ("short-legs", moved, mesh)
        }
        "big-belly" => ("big-belly", plan, body_mesh(&big_belly(&shape))?),
        "eyes-teeth" => ("eyes-teeth", plan, eyes_and_teeth(body_mesh(&shape)?)?),
        "open-neck" => ("open-neck", plan, open_neck_seam(&body_mesh(&shape)?)),
        "tail" => ("tail", plan, shape_mesh(&tail(&shape), A_POSE_CELL_METRES)?),
        "wide-stance" | "arms-forward" => {
            // The left leg turns out anticlockwise seen from the front; about +y, a negative
            // angle takes +x (the left arm) towards +z (the front).
            let (name, limbs, left) = if name == "wide-stance" {
                let out = DQuat::from_rotation_z(WIDE_STANCE_DEGREES.to_radians());
                ("wide-stance", Limbs::Legs, out)
            } else {
                let forward = DQuat::from_rotation_y(-ARMS_FORWARD_DEGREES.to_radians());
                ("arms-forward", Limbs::Arms, forward)
            };
            let (body, moved) = turn_limbs(&shape, &plan, limbs, left);
            (name, moved, shape_mesh(&body, A_POSE_CELL_METRES)?)
        }
        "skirt" => ("skirt", plan, skirt(body_mesh(&shape)?)?),
        "thighs-together" => {
            let moved = move_joints(&plan, ThighSqueeze::target);
            let (lo, hi) = shape.bounds();
            let mesh = warped_mesh(&shape, lo, hi, CELL_METRES, &ThighSqueeze::source)?;
            ("thighs-together", moved, mesh)
        }
        other => {
            return Err(DemoError::Plan(format!(
                "no variant {other:?} (the variants are {})",
                VARIANT_NAMES.join(", ")
            )));
        }
    };
    let (asf_text, asf) = demo_asf(&plan)?;
    let rest = rest_rig(&asf)?;
    let fit_asf = if name == "arms-down" || name == "arms-forward" {
        demo_asf(&bone_plan())?.1
    } else {
        asf.clone()
    };
    Ok(Variant {
        name,
        asf_text,
        asf,
        rest,
        mesh,
        fit_asf,
    })
}

/// The plan with every joint moved by `f` (metres).
fn move_joints(plan: &[BonePlan], f: impl Fn(DVec3) -> DVec3) -> Vec<BonePlan> {
    plan.iter()
        .map(|b| BonePlan {
            start: f(b.start),
            end: f(b.end),
            ..b.clone()
        })
        .collect()
}

/// The zero set of `shape` pulled back through `source` (output point to default-body point),
/// over the output box `lo..hi` (metres), in ASF units like `body_mesh`.
fn warped_mesh(
    shape: &BodyShape,
    lo: DVec3,
    hi: DVec3,
    cell: f64,
    source: &dyn Fn(DVec3) -> DVec3,
) -> Result<TriangleMesh, DemoError> {
    field_mesh(lo, hi, cell, &|p: DVec3| shape.value(source(p)))
}

/// The zero set of `field` (metres, negative inside) over `lo..hi`, in ASF units.
fn field_mesh(
    lo: DVec3,
    hi: DVec3,
    cell: f64,
    field: &dyn Fn(DVec3) -> f64,
) -> Result<TriangleMesh, DemoError> {
    let grid = Grid::covering(lo, hi, cell, 3);
    let [nx, ny, nz] = grid.dims;
    let mut samples = Vec::with_capacity(grid.len());
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                samples.push(field(grid.point(i, j, k)));
            }
        }
    }
    let mut mesh = polygonise(&grid, &samples, field)?;
    for p in &mut mesh.positions {
        *p /= METRES_PER_ASF_UNIT;
    }
    Ok(mesh)
}

/// The A-pose: each arm turned down about the front-back axis through its shoulder joint. The
/// turn is full over the arm (a wide wedge of directions around the T-pose arm) and fades to
/// nothing towards the neck and the flank; along any circle about the axis the angle changes
/// slowly enough that the map stays one to one (its derivative along the circle,
/// `1 + angle'`, stays positive), so the body does not fold.
struct ArmLowering {
    /// The left shoulder joint; the right one mirrors it.
    shoulder: DVec3,
    angle: f64,
}

/// Directions about the shoulder (degrees from the +x axis, in the xy plane, left side) where
/// the lowering is full, and where it has faded out. The wedge holds the arm in both poses; below
/// it lies the flank, above it the neck and head, which must not be turned into the arm's place
/// (an output point turns back up, so the upper fade stays below the neck's directions, about
/// 115 degrees and more). The upper fade is wider than 1.5 times the angle, which keeps the map
/// one to one.
const FULL_FROM: f64 = -75.0;
const FADE_BELOW: f64 = -95.0;
const FULL_TO: f64 = 20.0;
const FADE_ABOVE: f64 = 100.0;
/// Distance from the axis (metres) over which the turn grows from nothing, so it is smooth at
/// the axis.
const AXIS_FADE: f64 = 0.06;

impl ArmLowering {
    fn new(plan: &[BonePlan]) -> ArmLowering {
        let shoulder = plan
            .iter()
            .find(|b| b.name == "lclavicle")
            .map_or(DVec3::ZERO, |b| b.end);
        ArmLowering {
            shoulder,
            angle: A_POSE_DEGREES.to_radians(),
        }
    }

    /// Where a default-body joint goes: the arm's joints (beyond the shoulder, in the full
    /// wedge) turn down by the whole angle; the others stay.
    fn target(&self, p: DVec3) -> DVec3 {
        self.turn(p, -1.0, true)
    }

    /// Where an output point comes from in the default body: turned back up, by the faded
    /// angle of its own direction.
    fn source(&self, p: DVec3) -> DVec3 {
        self.turn(p, 1.0, false)
    }

    fn turn(&self, p: DVec3, sense: f64, joints: bool) -> DVec3 {
        // Work on the left side; the right side is its mirror image.
        let mirror = p.x < 0.0;
        let q = if mirror {
            DVec3::new(-p.x, p.y, p.z)
        } else {
            p
        };
        let r = q - self.shoulder;
        let radius = r.x.hypot(r.y);
        let direction = r.y.atan2(r.x).to_degrees();
        let weight = if joints {
            // Joints are far out along the arm or not on it at all.
            f64::from(radius > 1e-9 && (FULL_FROM..=FULL_TO).contains(&direction))
        } else {
            // The wedge holds the output arm (turned down by the angle) as well as the T-pose
            // direction, so arm points of either turn by the whole angle.
            smoothstep(FADE_BELOW, FULL_FROM, direction)
                * (1.0 - smoothstep(FULL_TO, FADE_ABOVE, direction))
                * smoothstep(0.0, AXIS_FADE, radius)
        };
        let a = sense * self.angle * weight;
        let (s, c) = a.sin_cos();
        let turned = self.shoulder + DVec3::new(c * r.x - s * r.y, s * r.x + c * r.y, r.z);
        if mirror {
            DVec3::new(-turned.x, turned.y, turned.z)
        } else {
            turned
        }
    }
}

fn smoothstep(edge0: f64, edge1: f64, x: f64) -> f64 {
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The two big ears alone; the skeleton has no bones in them.
fn big_ears() -> BodyShape {
    let ear = Part {
        name: "ear",
        primitive: Primitive::RoundCone {
            a: EAR_ROOT,
            b: EAR_ROOT + DVec3::X * EAR_LENGTH,
            ra: EAR_RADII.0,
            rb: EAR_RADII.1,
        },
        blend: 0.0,
    };
    let mirrored = Part {
        primitive: ear.primitive.mirrored(),
        ..ear.clone()
    };
    BodyShape::new(vec![ear, mirrored])
}

/// The default body with the head, jaw and nose scaled by [`BIG_HEAD`] about the point under
/// the chin (the bottom of the jaw, on the midline), and that point.
fn big_head(shape: &BodyShape, plan: &[BonePlan]) -> (BodyShape, DVec3) {
    let is_head = |name: &str| matches!(name, "head" | "jaw" | "nose");
    let pivot = chin(plan);
    let parts = shape
        .parts()
        .iter()
        .map(|p| match p.primitive {
            Primitive::Ellipsoid { centre, radii } if is_head(p.name) => super::body_shape::Part {
                primitive: Primitive::Ellipsoid {
                    centre: pivot + (centre - pivot) * BIG_HEAD,
                    radii: radii * BIG_HEAD,
                },
                blend: p.blend * BIG_HEAD,
                ..p.clone()
            },
            _ => p.clone(),
        })
        .collect();
    (BodyShape::new(parts), pivot)
}
