//! The bodies of the later demo variants (issue 22, docs/demo.md "Variants"): round ears, arms
//! hanging down, a gorilla build, short legs under a long torso, a big belly, separate eyes and
//! teeth, and an open neck seam. Each is the default body changed in one way that a fit can get
//! wrong, with its true skeleton moved the same way, so a joint sits in the new body exactly as
//! it sat in the default wherever the change is rigid around it.

use glam::{DQuat, DVec3};

use super::DemoError;
use super::body_plan::{BonePlan, METRES_PER_ASF_UNIT};
use super::body_shape::{BodyShape, Part, Primitive};
use super::mesh::shape_mesh;
use super::surface_nets::TriangleMesh;

/// The round ears (metres): flat discs on the upper sides of the head, each wider than the
/// head itself and rising above it, far above the T-pose arms. The left one; the right mirrors
/// it. Their radius is [`ROUND_EAR_RADII`].x; their blend into the head [`ROUND_EAR_BLEND`].
pub const ROUND_EAR_CENTRE: DVec3 = DVec3::new(0.13, 0.745, 0.0);
pub const ROUND_EAR_RADII: DVec3 = DVec3::new(0.10, 0.10, 0.025);
const ROUND_EAR_BLEND: f64 = 0.02;

/// How far the arms-down variant lowers each arm from the T-pose, about the front-back axis
/// through the shoulder joint: 10 degrees short of straight down.
pub const ARMS_DOWN_DEGREES: f64 = 80.0;

/// The gorilla: arms (everything beyond the shoulder joint) this much longer and thicker,
/// lowered by [`GORILLA_ARM_DEGREES`] so the hands reach the knees; the head, jaw and nose
/// scaled by [`GORILLA_HEAD`] about the point under the chin and sunk [`GORILLA_HEAD_SINK`]
/// metres into the shoulders.
pub const GORILLA_ARM_LENGTH: f64 = 1.5;
pub const GORILLA_ARM_THICKNESS: f64 = 1.3;
pub const GORILLA_ARM_DEGREES: f64 = 60.0;
pub const GORILLA_HEAD: f64 = 0.7;
pub const GORILLA_HEAD_SINK: f64 = 0.05;

/// Short legs under a long torso: heights between these default-body levels (metres) are
/// scaled by the rate beside them, and the body above and below moves with their ends. The
/// legs' span stops above the ankles, so the feet keep their shape; the torso's stops below the
/// armpits, so the level arms keep theirs.
pub const SHORT_LEGS: (f64, f64, f64) = (-0.88, -0.12, 0.45);
pub const LONG_TORSO: (f64, f64, f64) = (-0.02, 0.33, 1.4);

/// Thighs pressed together (a realistic mesh standing feet together): below the root each leg
/// moves [`THIGHS_TOGETHER`] towards the mid-plane, in full from the height `.1` down and by a
/// linear share between `.0` and `.1` (metres). The thighs, 2.6 cm apart at the top on the
/// default body, then overlap by 3.4 cm there and part again above the knees; the knees, calves
/// and feet stay 0.5 to 1.6 cm apart.
pub const THIGHS_TOGETHER: f64 = 0.03;
pub const THIGHS_RAMP: (f64, f64) = (-0.03, -0.15);

/// [`THIGHS_TOGETHER`]'s map: `target` takes a default-body point to the variant, `source`
/// back (for the points it reaches: the strip of width twice the shift about the mid-plane is
/// not reached, which in the pelvis narrows it by that much).
pub struct ThighSqueeze;

impl ThighSqueeze {
    fn shift(y: f64) -> f64 {
        let (top, full) = THIGHS_RAMP;
        THIGHS_TOGETHER * ((top - y) / (top - full)).clamp(0.0, 1.0)
    }

    pub fn target(p: DVec3) -> DVec3 {
        let moved = (p.x.abs() - Self::shift(p.y)).max(0.0);
        DVec3::new(moved.copysign(p.x), p.y, p.z)
    }

    pub fn source(p: DVec3) -> DVec3 {
        DVec3::new(p.x + Self::shift(p.y).copysign(p.x), p.y, p.z)
    }
}

/// The big belly (metres): an ellipsoid on the front of the waist, blended over
/// [`BELLY_BLEND`]; its front lies 14 cm before the default waist's.
pub const BELLY_CENTRE: DVec3 = DVec3::new(0.0, 0.07, 0.07);
pub const BELLY_RADII: DVec3 = DVec3::new(0.15, 0.16, 0.17);
const BELLY_BLEND: f64 = 0.05;

/// The eyeballs (metres): spheres sunk 6 mm into the front of the head, so each is a separate
/// closed piece that passes through the head's surface, as eyes in sockets do. The left one.
pub const EYE_CENTRE: DVec3 = DVec3::new(0.032, 0.675, 0.101);
pub const EYE_RADIUS: f64 = 0.016;
/// Two rows of teeth (metres), each a separate closed piece inside the jaw: a bar of
/// [`TEETH_RADIUS`] bent along an arc of [`TEETH_ARC`] radius around the points below, from -60
/// to 60 degrees (seven round cones through eight points on the arc).
pub const UPPER_TEETH: DVec3 = DVec3::new(0.0, 0.613, 0.062);
pub const LOWER_TEETH: DVec3 = DVec3::new(0.0, 0.600, 0.062);
pub const TEETH_ARC: f64 = 0.032;
pub const TEETH_RADIUS: f64 = 0.0035;
const TOOTH_BLEND: f64 = 0.002;
/// The small pieces' grids (metres): a few cells across their thinnest part.
const EYE_CELL: f64 = 0.002;
const TOOTH_CELL: f64 = 0.001;

/// The open neck seam (metres): every triangle that reaches within half of [`NECK_SEAM_GAP`]
/// of the level [`NECK_SEAM_Y`] is removed, which leaves the head and the body as two pieces,
/// each open at the neck: a ring-shaped hole one or two cells wide, between the `lowerneck` and
/// `upperneck` joints.
pub const NECK_SEAM_Y: f64 = 0.50;
pub const NECK_SEAM_GAP: f64 = 0.008;

/// The default body's parts that move with an arm, and the bones (without their side's `l` or
/// `r`) whose joints do.
const ARM_PARTS: [&str; 6] = [
    "deltoid",
    "upper arm",
    "forearm",
    "forearm muscle",
    "hand",
    "thumb",
];
const ARM_BONES: [&str; 6] = ["humerus", "radius", "wrist", "hand", "fingers", "thumb"];

fn is_arm_bone(name: &str) -> Option<f64> {
    side_of(name, &ARM_BONES)
}

fn joint(plan: &[BonePlan], name: &str) -> DVec3 {
    plan.iter()
        .find(|b| b.name == name)
        .map_or(DVec3::ZERO, |b| b.end)
}

/// The body with round ears.
pub fn round_ears(shape: &BodyShape) -> BodyShape {
    let ear = Part {
        name: "round ear",
        primitive: Primitive::Ellipsoid {
            centre: ROUND_EAR_CENTRE,
            radii: ROUND_EAR_RADII,
        },
        blend: ROUND_EAR_BLEND,
    };
    let mirrored = Part {
        primitive: ear.primitive.mirrored(),
        ..ear.clone()
    };
    let mut parts = shape.parts().to_vec();
    parts.extend([ear, mirrored]);
    BodyShape::new(parts)
}

/// The body with a big belly.
pub fn big_belly(shape: &BodyShape) -> BodyShape {
    let mut parts = shape.parts().to_vec();
    parts.push(Part {
        name: "belly",
        primitive: Primitive::Ellipsoid {
            centre: BELLY_CENTRE,
            radii: BELLY_RADII,
        },
        blend: BELLY_BLEND,
    });
    BodyShape::new(parts)
}

/// Both arms turned down by `degrees` about the front-back axis through their shoulder joints,
/// rigidly: the arm parts of `shape` (built around `plan`) and the arm joints of `plan`.
pub fn lower_arms(
    shape: &BodyShape,
    plan: &[BonePlan],
    degrees: f64,
) -> (BodyShape, Vec<BonePlan>) {
    // The left arm turns clockwise seen from the front (+z), the right one mirrors it.
    let down = DQuat::from_rotation_z(-degrees.to_radians());
    turn_limbs(shape, plan, Limbs::Arms, down)
}

/// The gorilla build: returns its body and its plan.
pub fn gorilla(plan: &[BonePlan]) -> (BodyShape, Vec<BonePlan>) {
    let shoulder = joint(plan, "lclavicle");
    // Longer arms, still level: every arm joint moves out from its shoulder.
    let mut long: Vec<BonePlan> = plan
        .iter()
        .map(|b| match is_arm_bone(&b.name) {
            Some(side) => {
                let stretch = |p: DVec3| {
                    let x = side * shoulder.x;
                    DVec3::new(x + (p.x - x) * GORILLA_ARM_LENGTH, p.y, p.z)
                };
                BonePlan {
                    start: stretch(b.start),
                    end: stretch(b.end),
                    ..b.clone()
                }
            }
            None => b.clone(),
        })
        .collect();
    let pivot = chin(plan) - DVec3::Y * GORILLA_HEAD_SINK;
    let chin_point = chin(plan);
    let head_map = |p: DVec3| pivot + (p - chin_point) * GORILLA_HEAD;
    for b in &mut long {
        if matches!(b.name.as_str(), "upperneck" | "head") {
            b.end = head_map(b.end);
        }
        if b.name == "head" {
            b.start = head_map(b.start);
        }
    }
    // The neck follows the sunk upper-neck joint (the body's parts are placed on the plan).
    let thick = GORILLA_ARM_THICKNESS;
    let parts: Vec<Part> = BodyShape::around(&long)
        .parts()
        .iter()
        .map(|part| match &part.primitive {
            Primitive::RoundCone { a, b, ra, rb } if thickened(part.name) => Part {
                primitive: Primitive::RoundCone {
                    a: *a,
                    b: *b,
                    ra: ra * thick,
                    rb: rb * thick,
                },
                ..part.clone()
            },
            Primitive::Ellipsoid { centre, radii } if thickened(part.name) => Part {
                primitive: Primitive::Ellipsoid {
                    centre: *centre,
                    radii: *radii * thick,
                },
                ..part.clone()
            },
            Primitive::Ellipsoid { centre, radii } if is_head_part(part.name) => Part {
                primitive: Primitive::Ellipsoid {
                    centre: head_map(*centre),
                    radii: *radii * GORILLA_HEAD,
                },
                blend: part.blend * GORILLA_HEAD,
                ..part.clone()
            },
            _ => part.clone(),
        })
        .collect();
    lower_arms(&BodyShape::new(parts), &long, GORILLA_ARM_DEGREES)
}

/// The arm parts a gorilla has thicker: all of them (thin flat hands tilted against the grid
/// would show surface nets ambiguous cells).
fn thickened(name: &str) -> bool {
    ARM_PARTS.contains(&name)
}

fn is_head_part(name: &str) -> bool {
    matches!(name, "head" | "jaw" | "nose")
}

/// The point under the default chin: the bottom of the jaw, on the midline, at the upper
/// neck's depth (the pivot the big head and the gorilla's small head scale about).
pub fn chin(plan: &[BonePlan]) -> DVec3 {
    let neck = joint(plan, "upperneck");
    let shape = BodyShape::around(plan);
    let bottom = shape
        .parts()
        .iter()
        .filter(|p| is_head_part(p.name))
        .filter_map(|p| match p.primitive {
            Primitive::Ellipsoid { centre, radii } => Some(centre.y - radii.y),
            _ => None,
        })
        .fold(f64::INFINITY, f64::min);
    DVec3::new(0.0, bottom, neck.z)
}

/// A monotone, piecewise linear map of heights (metres, default body to variant): spans
/// `(from, to, rate)` scale by their rate, the rest of the body moves rigidly with their ends,
/// and the root's level (0) stays.
#[derive(Clone, Debug)]
pub struct HeightMap {
    /// Breakpoints in the default body, ascending, with their mapped heights; between
    /// breakpoint k and k + 1 the rate is `rates[k + 1]`, below the first `rates[0]`.
    source: Vec<f64>,
    target: Vec<f64>,
    rates: Vec<f64>,
}

impl HeightMap {
    /// Non-overlapping spans, ascending.
    pub fn new(spans: &[(f64, f64, f64)]) -> HeightMap {
        let mut source = Vec::new();
        let mut rates = vec![1.0];
        for &(from, to, rate) in spans {
            source.extend([from, to]);
            rates.extend([rate, 1.0]);
        }
        // The mapped height of each breakpoint, anchored at 0 -> 0.
        let raw = |y: f64| {
            let mut h = y;
            for &(from, to, rate) in spans {
                let (a, b) = (y.min(0.0), y.max(0.0));
                let overlap = (b.min(to) - a.max(from)).max(0.0);
                h += (rate - 1.0) * overlap * y.signum();
            }
            h
        };
        let target = source.iter().map(|&y| raw(y)).collect();
        HeightMap {
            source,
            target,
            rates,
        }
    }

    fn apply(from: &[f64], to: &[f64], rates: &[f64], y: f64, forward: bool) -> f64 {
        let k = from.partition_point(|&b| b <= y);
        let (base_from, base_to, rate) = if k == 0 {
            (from[0], to[0], rates[0])
        } else {
            (from[k - 1], to[k - 1], rates[k])
        };
        let r = if forward { rate } else { 1.0 / rate };
        base_to + (y - base_from) * r
    }

    /// The variant's height of a default-body height.
    pub fn forward(&self, y: f64) -> f64 {
        HeightMap::apply(&self.source, &self.target, &self.rates, y, true)
    }

    /// The default-body height a variant height comes from.
    pub fn inverse(&self, y: f64) -> f64 {
        HeightMap::apply(&self.target, &self.source, &self.rates, y, false)
    }
}

/// The body, two eyeballs and two rows of teeth, each a separate closed piece (ASF units).
pub fn eyes_and_teeth(body: TriangleMesh) -> Result<TriangleMesh, DemoError> {
    let mut mesh = body;
    let eye = Part {
        name: "eye",
        primitive: Primitive::Ellipsoid {
            centre: EYE_CENTRE,
            radii: DVec3::splat(EYE_RADIUS),
        },
        blend: 0.0,
    };
    for primitive in [eye.primitive.clone(), eye.primitive.mirrored()] {
        let shape = BodyShape::new(vec![Part {
            primitive,
            ..eye.clone()
        }]);
        mesh.append(&shape_mesh(&shape, EYE_CELL)?);
    }
    for centre in [UPPER_TEETH, LOWER_TEETH] {
        mesh.append(&shape_mesh(&teeth(centre), TOOTH_CELL)?);
    }
    Ok(mesh)
}

/// One row of teeth, one piece.
fn teeth(centre: DVec3) -> BodyShape {
    let at = |i: u32| {
        let angle = (-60.0 + 120.0 * f64::from(i) / 7.0_f64).to_radians();
        centre + TEETH_ARC * DVec3::new(angle.sin(), 0.0, angle.cos())
    };
    let parts = (0..7)
        .map(|i| Part {
            name: "teeth",
            primitive: Primitive::RoundCone {
                a: at(i),
                b: at(i + 1),
                ra: TEETH_RADIUS,
                rb: TEETH_RADIUS,
            },
            blend: TOOTH_BLEND,
        })
        .collect();
    BodyShape::new(parts)
}

/// The body with its neck seam left open (ASF units in, ASF units out): the triangles across
/// the seam removed, and the vertices only they used.
pub fn open_neck_seam(body: &TriangleMesh) -> TriangleMesh {
    let level = NECK_SEAM_Y / METRES_PER_ASF_UNIT;
    let half = 0.5 * NECK_SEAM_GAP / METRES_PER_ASF_UNIT;
    let kept: Vec<[u32; 3]> = body
        .triangles
        .iter()
        .copied()
        .filter(|t| {
            let y = t.map(|v| body.positions[v as usize].y);
            let (lo, hi) = (y[0].min(y[1]).min(y[2]), y[0].max(y[1]).max(y[2]));
            lo > level + half || hi < level - half
        })
        .collect();
    let mut row = vec![u32::MAX; body.positions.len()];
    let mut positions = Vec::new();
    let triangles = kept
        .iter()
        .map(|t| {
            t.map(|v| {
                if row[v as usize] == u32::MAX {
                    row[v as usize] = positions.len() as u32;
                    positions.push(body.positions[v as usize]);
                }
                row[v as usize]
            })
        })
        .collect();
    TriangleMesh {
        positions,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn height_map_scales_its_spans_keeps_the_root_and_inverts() {
        let map = HeightMap::new(&[SHORT_LEGS, LONG_TORSO]);
        assert_eq!(map.forward(0.0), 0.0);
        // By hand: 0.33 is 0.35 above -0.02, which maps to -0.028, so 0.33 -> -0.028 + 0.49.
        assert!((map.forward(0.33) - 0.462).abs() < 1e-12);
        assert!((map.forward(0.5) - 0.632).abs() < 1e-12);
        // -0.12 -> -0.028 - 0.1 = -0.128; -0.88 -> -0.128 - 0.76 * 0.45 = -0.47.
        assert!((map.forward(-0.88) + 0.47).abs() < 1e-12);
        assert!((map.forward(-0.9) + 0.49).abs() < 1e-12);
        for y in [-1.0, -0.5, -0.1, -0.01, 0.2, 0.4, 0.9] {
            assert!((map.inverse(map.forward(y)) - y).abs() < 1e-12, "{y}");
        }
    }

    #[test]
    fn a_turned_primitive_is_the_inner_one_turned() {
        let inner = Primitive::Ellipsoid {
            centre: DVec3::new(1.0, 0.0, 0.0),
            radii: DVec3::new(0.5, 0.1, 0.1),
        };
        let turned = Primitive::Turned {
            inner: Box::new(inner.clone()),
            pivot: DVec3::ZERO,
            rotation: DQuat::from_rotation_z(-90f64.to_radians()),
        };
        // Turned a quarter down about z: the ellipsoid now lies along -y.
        assert!(turned.distance(DVec3::new(0.0, -1.0, 0.0)) < -0.09);
        assert!((turned.distance(DVec3::new(0.0, -2.0, 0.0)) - 0.5).abs() < 1e-12);
        let (lo, hi) = turned.bounds();
        assert!((lo - DVec3::new(-0.1, -1.5, -0.1)).length() < 1e-12, "{lo}");
        assert!((hi - DVec3::new(0.1, -0.5, 0.1)).length() < 1e-12, "{hi}");
        // The mirror image turns the other way.
        let m = turned.mirrored();
        assert!((m.distance(DVec3::new(0.0, -2.0, 0.0)) - 0.5).abs() < 1e-12);
        assert!(m.distance(DVec3::new(-0.0, -1.0, 0.0)) < -0.09);
        assert!(m.distance(DVec3::new(1.0, 0.0, 0.0)) > 0.3);
    }
}

/// A tail (metres): a round cone from the small of the back ([`TAIL`]`.0`, radius `.2`) down
/// to the floor behind the heels (`.1`, radius `.3`), blended over [`TAIL_BLEND`]; no bone in
/// it. Long and limb-like, reaching the floor, it is a third leg to a search that only sees
/// runs of the graph.
pub const TAIL: (DVec3, DVec3, f64, f64) = (
    DVec3::new(0.0, -0.05, -0.08),
    DVec3::new(0.0, -0.90, -0.75),
    0.07,
    0.025,
);
const TAIL_BLEND: f64 = 0.04;

/// The body with a tail.
pub fn tail(shape: &BodyShape) -> BodyShape {
    let (a, b, ra, rb) = TAIL;
    let mut parts = shape.parts().to_vec();
    parts.push(Part {
        name: "tail",
        primitive: Primitive::RoundCone { a, b, ra, rb },
        blend: TAIL_BLEND,
    });
    BodyShape::new(parts)
}

/// A wide stance: each leg turned out by this many degrees about the front-back axis through
/// its hip joint.
pub const WIDE_STANCE_DEGREES: f64 = 25.0;

/// Arms held forward: each arm turned this many degrees forward about the vertical through its
/// shoulder joint (fitted with the T-pose skeleton, as `arms-down` is).
pub const ARMS_FORWARD_DEGREES: f64 = 80.0;

const LEG_PARTS: [&str; 4] = ["thigh", "shin", "calf", "foot"];
const LEG_BONES: [&str; 4] = ["femur", "tibia", "foot", "toes"];

/// The side (1 left, -1 right) of a bone named `l`/`r` + one of `bones`.
fn side_of(name: &str, bones: &[&str]) -> Option<f64> {
    let (side, rest) = name.split_at(1);
    let sign = match side {
        "l" => 1.0,
        "r" => -1.0,
        _ => return None,
    };
    bones.contains(&rest).then_some(sign)
}

/// The limbs [`turn_limbs`] turns: the arms about their shoulder joints, or the legs about
/// their hip joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Limbs {
    Arms,
    Legs,
}

/// Both arms or both legs of `shape` (built around `plan`) and their joints in `plan`, turned
/// rigidly about the left limb's shoulder or hip joint by `left` and the right limb about its
/// own by the mirror image (the inverse, for a turn about y or z).
pub fn turn_limbs(
    shape: &BodyShape,
    plan: &[BonePlan],
    limbs: Limbs,
    left: DQuat,
) -> (BodyShape, Vec<BonePlan>) {
    let (parts, bones, pivot): (&[&str], &[&str], _) = match limbs {
        Limbs::Arms => (&ARM_PARTS, &ARM_BONES, joint(plan, "lclavicle")),
        Limbs::Legs => (&LEG_PARTS, &LEG_BONES, joint(plan, "lhipjoint")),
    };
    let pivot = |side: f64| DVec3::new(side * pivot.x, pivot.y, pivot.z);
    let rotation = |side: f64| if side > 0.0 { left } else { left.inverse() };
    let turned = shape
        .parts()
        .iter()
        .map(|part| {
            if !parts.contains(&part.name) {
                return part.clone();
            }
            let (lo, hi) = part.primitive.bounds();
            let side = (lo.x + hi.x).signum();
            Part {
                primitive: Primitive::Turned {
                    inner: Box::new(part.primitive.clone()),
                    pivot: pivot(side),
                    rotation: rotation(side),
                },
                ..part.clone()
            }
        })
        .collect();
    let moved = plan
        .iter()
        .map(|b| match side_of(&b.name, bones) {
            Some(side) => {
                let t = |p: DVec3| pivot(side) + rotation(side) * (p - pivot(side));
                BonePlan {
                    start: t(b.start),
                    end: t(b.end),
                    ..b.clone()
                }
            }
            None => b.clone(),
        })
        .collect();
    (BodyShape::new(turned), moved)
}

/// A balloon skirt (metres): an ellipsoid over the hips and thighs to mid-thigh, a separate
/// closed piece polygonised on its own grid ([`SKIRT_CELL`]), the legs inside it.
pub const SKIRT_CENTRE: DVec3 = DVec3::new(0.0, -0.22, -0.01);
pub const SKIRT_RADII: DVec3 = DVec3::new(0.24, 0.30, 0.19);
const SKIRT_CELL: f64 = 0.01;

/// The body and a balloon skirt, two closed pieces.
pub fn skirt(body: TriangleMesh) -> Result<TriangleMesh, DemoError> {
    let mut mesh = body;
    let skirt = BodyShape::new(vec![Part {
        name: "skirt",
        primitive: Primitive::Ellipsoid {
            centre: SKIRT_CENTRE,
            radii: SKIRT_RADII,
        },
        blend: 0.0,
    }]);
    mesh.append(&shape_mesh(&skirt, SKIRT_CELL)?);
    Ok(mesh)
}
