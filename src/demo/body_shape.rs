//! The demo character's body as an implicit surface: a smooth union of round cones and ellipsoids
//! placed on the rest skeleton (metres). `BodyShape::value` is negative inside, positive outside,
//! and close to a signed distance near the surface. `docs/demo.md` ("Mesh") lists the parts.

use glam::{DQuat, DVec3};

use super::body_plan::{BonePlan, ROOT_HEIGHT, SOLE_BELOW_TOES};
use super::surface_nets::Grid;

/// One solid, with its own signed distance function (exact or a close approximation).
#[derive(Clone, Debug, PartialEq)]
pub enum Primitive {
    /// Spheres of radius `ra` at `a` and `rb` at `b`, joined by their common tangent cone.
    RoundCone {
        a: DVec3,
        b: DVec3,
        ra: f64,
        rb: f64,
    },
    /// An axis-aligned ellipsoid.
    Ellipsoid { centre: DVec3, radii: DVec3 },
    /// An axis-aligned ellipsoid cut flat at `y = sole` (a smooth intersection with the half space
    /// above it, rounded over `rounding`): a foot with a flat sole.
    SoledEllipsoid {
        centre: DVec3,
        radii: DVec3,
        sole: f64,
        rounding: f64,
    },
    /// Another primitive turned rigidly by `rotation` about `pivot`: a limb's parts posed with
    /// its bones (the variants' lowered arms). Its distance is the inner one at the point turned
    /// back, exact wherever the inner one is.
    Turned {
        inner: Box<Primitive>,
        pivot: DVec3,
        rotation: DQuat,
    },
}

impl Primitive {
    pub fn distance(&self, p: DVec3) -> f64 {
        match *self {
            Primitive::RoundCone { a, b, ra, rb } => round_cone(p, a, b, ra, rb),
            Primitive::Ellipsoid { centre, radii } => ellipsoid(p - centre, radii),
            Primitive::SoledEllipsoid {
                centre,
                radii,
                sole,
                rounding,
            } => smooth_max(ellipsoid(p - centre, radii), sole - p.y, rounding),
            Primitive::Turned {
                ref inner,
                pivot,
                rotation,
            } => inner.distance(pivot + rotation.inverse() * (p - pivot)),
        }
    }

    /// The box that holds the solid.
    pub(super) fn bounds(&self) -> (DVec3, DVec3) {
        match *self {
            Primitive::RoundCone { a, b, ra, rb } => (
                (a - DVec3::splat(ra)).min(b - DVec3::splat(rb)),
                (a + DVec3::splat(ra)).max(b + DVec3::splat(rb)),
            ),
            Primitive::Ellipsoid { centre, radii }
            | Primitive::SoledEllipsoid { centre, radii, .. } => (centre - radii, centre + radii),
            // The inner box's corners turned: a box that holds the turned solid.
            Primitive::Turned {
                ref inner,
                pivot,
                rotation,
            } => {
                let (lo, hi) = inner.bounds();
                (0..8).fold(
                    (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
                    |(a, b), c| {
                        let corner = DVec3::new(
                            if c & 1 == 0 { lo.x } else { hi.x },
                            if c & 2 == 0 { lo.y } else { hi.y },
                            if c & 4 == 0 { lo.z } else { hi.z },
                        );
                        let q = pivot + rotation * (corner - pivot);
                        (a.min(q), b.max(q))
                    },
                )
            }
        }
    }

    pub(super) fn mirrored(&self) -> Primitive {
        let m = |v: DVec3| DVec3::new(-v.x, v.y, v.z);
        match self.clone() {
            Primitive::RoundCone { a, b, ra, rb } => Primitive::RoundCone {
                a: m(a),
                b: m(b),
                ra,
                rb,
            },
            Primitive::Ellipsoid { centre, radii } => Primitive::Ellipsoid {
                centre: m(centre),
                radii,
            },
            Primitive::SoledEllipsoid {
                centre,
                radii,
                sole,
                rounding,
            } => Primitive::SoledEllipsoid {
                centre: m(centre),
                radii,
                sole,
                rounding,
            },
            // S R S with S = diag(-1, 1, 1) is the rotation whose quaternion has its y and z
            // parts negated (docs/demo.md, "Local frames", mirrors angles the same way).
            Primitive::Turned {
                inner,
                pivot,
                rotation,
            } => Primitive::Turned {
                inner: Box::new(inner.mirrored()),
                pivot: m(pivot),
                rotation: DQuat::from_xyzw(rotation.x, -rotation.y, -rotation.z, rotation.w),
            },
        }
    }
}

/// A primitive and the radius over which it blends into the parts before it (0 = a hard union).
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    pub name: &'static str,
    pub primitive: Primitive,
    pub blend: f64,
}

/// The field value far from every part: any positive number works, since only signs and values
/// near the surface matter.
const FAR: f64 = 1.0;

/// Past this distance beyond a part's box (plus twice the largest blend) the part cannot change the
/// union near the surface, so it is skipped. With the polynomial smooth minimum, a value d folded
/// in with blend k changes the running value f only where d < f + k, and every later part blends
/// with the running value over its own k: so the reach must cover the largest blend of all, not
/// only the part's own. Near the surface |f| is a few millimetres.
const CULL_MARGIN: f64 = 0.03;

#[derive(Clone, Debug)]
pub struct BodyShape {
    parts: Vec<Part>,
    /// Per part, the box outside which it is skipped (its bounds grown by twice the largest blend
    /// plus CULL_MARGIN).
    reach: Vec<(DVec3, DVec3)>,
}

impl BodyShape {
    pub fn new(parts: Vec<Part>) -> BodyShape {
        let blend = parts.iter().map(|p| p.blend).fold(0.0, f64::max);
        let grow = DVec3::splat(2.0 * blend + CULL_MARGIN);
        let reach = parts
            .iter()
            .map(|part| {
                let (lo, hi) = part.primitive.bounds();
                (lo - grow, hi + grow)
            })
            .collect();
        BodyShape { parts, reach }
    }

    /// The demo character around the rest skeleton of `plan` (which must be `bone_plan()`'s).
    pub fn around(plan: &[BonePlan]) -> BodyShape {
        BodyShape::new(body_parts(plan))
    }

    pub fn parts(&self) -> &[Part] {
        &self.parts
    }

    /// The field: the parts folded in order with the smooth minimum, each over its own blend.
    pub fn value(&self, p: DVec3) -> f64 {
        let mut f = FAR;
        for (part, &(lo, hi)) in self.parts.iter().zip(&self.reach) {
            if inside_box(p, lo, hi) {
                f = smooth_min(f, part.primitive.distance(p), part.blend);
            }
        }
        f
    }

    /// The box that holds the body.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        self.parts.iter().fold(
            (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
            |(lo, hi), part| {
                let (a, b) = part.primitive.bounds();
                (lo.min(a), hi.max(b))
            },
        )
    }

    /// `value` at every grid point (x fastest). Equal to calling `value` point by point, but each
    /// part only visits the grid points inside its reach.
    pub fn sample(&self, grid: &Grid) -> Vec<f64> {
        let [nx, ny, nz] = grid.dims;
        let mut f = vec![FAR; nx * ny * nz];
        for (part, &(lo, hi)) in self.parts.iter().zip(&self.reach) {
            let range = |axis: usize, n: usize| {
                let first = ((lo[axis] - grid.origin[axis]) / grid.cell).floor() - 1.0;
                let last = ((hi[axis] - grid.origin[axis]) / grid.cell).ceil() + 1.0;
                let clamp = |v: f64| v.clamp(0.0, n as f64 - 1.0) as usize;
                clamp(first)..=clamp(last)
            };
            for k in range(2, nz) {
                for j in range(1, ny) {
                    for i in range(0, nx) {
                        let p = grid.point(i, j, k);
                        if inside_box(p, lo, hi) {
                            let slot = &mut f[grid.index(i, j, k)];
                            *slot = smooth_min(*slot, part.primitive.distance(p), part.blend);
                        }
                    }
                }
            }
        }
        f
    }
}

fn inside_box(p: DVec3, lo: DVec3, hi: DVec3) -> bool {
    p.cmpge(lo).all() && p.cmple(hi).all()
}

/// Polynomial smooth minimum (quadratic): equal to min(a, b) where |a - b| >= k, and at most k/4
/// below it where the two are close. k = 0 is the plain minimum.
pub fn smooth_min(a: f64, b: f64, k: f64) -> f64 {
    if k <= 0.0 {
        return a.min(b);
    }
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

pub fn smooth_max(a: f64, b: f64, k: f64) -> f64 {
    -smooth_min(-a, -b, k)
}

/// Signed distance to a round cone (Quilez's closed form, one square root).
fn round_cone(p: DVec3, a: DVec3, b: DVec3, ra: f64, rb: f64) -> f64 {
    let ba = b - a;
    let l2 = ba.length_squared();
    if l2 < 1e-18 {
        return (p - a).length() - ra.max(rb);
    }
    let rr = ra - rb;
    let a2 = l2 - rr * rr;
    let pa = p - a;
    let y = pa.dot(ba);
    let z = y - l2;
    let x2 = (pa * l2 - ba * y).length_squared();
    let y2 = y * y * l2;
    let z2 = z * z * l2;
    let k = sign(rr) * rr * rr * x2;
    if sign(z) * a2 * z2 > k {
        return (x2 + z2).sqrt() / l2 - rb;
    }
    if sign(y) * a2 * y2 < k {
        return (x2 + y2).sqrt() / l2 - ra;
    }
    ((x2 * a2 / l2).sqrt() + y * rr) / l2 - ra
}

/// GLSL's sign: 0 at 0.
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Approximate signed distance to an axis-aligned ellipsoid at the origin (Quilez's
/// `k0 (k0 - 1) / k1`): exact on the surface and along the axes, smooth everywhere.
fn ellipsoid(p: DVec3, radii: DVec3) -> f64 {
    let k0 = (p / radii).length();
    let k1 = (p / (radii * radii)).length();
    if k1 < 1e-12 {
        return -radii.min_element();
    }
    k0 * (k0 - 1.0) / k1
}

/// The parts, left side first where a part has two sides. Positions come from the plan's joints
/// where a part follows a bone, so the mesh stays around the skeleton if the proportions change.
fn body_parts(plan: &[BonePlan]) -> Vec<Part> {
    let joint = |name: &str| {
        plan.iter()
            .find(|b| b.name == name)
            .map_or(DVec3::ZERO, |b| b.end)
    };
    let sided = parts::sided(&joint);
    let mut parts = parts::midline(&joint);
    for p in &sided {
        parts.push(p.clone());
        parts.push(Part {
            primitive: p.primitive.mirrored(),
            ..p.clone()
        });
    }
    parts
}

/// The table of parts, its constructors named after the primitives they build.
mod parts {
    use glam::DVec3;

    use super::{Part, Primitive, ROOT_HEIGHT, SOLE_BELOW_TOES};

    fn round_cone(a: DVec3, b: DVec3, ra: f64, rb: f64) -> Primitive {
        Primitive::RoundCone { a, b, ra, rb }
    }

    fn ellipsoid(centre: DVec3, radii: DVec3) -> Primitive {
        Primitive::Ellipsoid { centre, radii }
    }

    fn part(name: &'static str, primitive: Primitive, blend: f64) -> Part {
        Part {
            name,
            primitive,
            blend,
        }
    }

    /// The parts that come in pairs, written for the left side: legs and arms.
    pub(super) fn sided(joint: &impl Fn(&str) -> DVec3) -> Vec<Part> {
        let v = DVec3::new;
        let sole = -ROOT_HEIGHT - SOLE_BELOW_TOES;
        let (hip, knee, ankle) = (joint("lhipjoint"), joint("lfemur"), joint("ltibia"));
        let (shoulder, elbow, wrist_end) = (joint("lclavicle"), joint("lhumerus"), joint("lwrist"));
        let (thorax, fingers) = (joint("thorax"), joint("lfingers"));
        let hand_centre = 0.5 * (wrist_end + fingers) - v(0.0, 0.002, 0.0);
        let hand_length = 0.5 * (fingers.x - wrist_end.x) + 0.015;

        vec![
            part(
                "buttock",
                ellipsoid(v(0.068, -0.085, -0.04), v(0.085, 0.09, 0.075)),
                0.04,
            ),
            part("thigh", round_cone(hip, knee, 0.072, 0.047), 0.04),
            part("shin", round_cone(knee, ankle, 0.046, 0.032), 0.008),
            part(
                "calf",
                ellipsoid(knee + v(0.0, -0.14, -0.018), v(0.05, 0.11, 0.052)),
                0.03,
            ),
            part(
                "foot",
                Primitive::SoledEllipsoid {
                    centre: v(ankle.x, sole + 0.021, 0.055),
                    radii: v(0.047, 0.06, 0.135),
                    sole,
                    rounding: 0.012,
                },
                0.03,
            ),
            part("shoulder", round_cone(thorax, shoulder, 0.075, 0.05), 0.04),
            part(
                "deltoid",
                ellipsoid(shoulder + v(0.02, -0.005, -0.005), v(0.075, 0.062, 0.062)),
                0.04,
            ),
            part("upper arm", round_cone(shoulder, elbow, 0.05, 0.037), 0.03),
            part("forearm", round_cone(elbow, wrist_end, 0.036, 0.025), 0.008),
            part(
                "forearm muscle",
                ellipsoid(elbow + v(0.07, 0.0, 0.0), v(0.09, 0.036, 0.042)),
                0.02,
            ),
            part(
                "hand",
                ellipsoid(hand_centre, v(hand_length, 0.019, 0.042)),
                0.02,
            ),
            part(
                "thumb",
                round_cone(
                    wrist_end + v(0.01, -0.004, 0.02),
                    wrist_end + v(0.04, -0.004, 0.05),
                    0.014,
                    0.011,
                ),
                0.012,
            ),
        ]
    }

    /// The parts on the midline: trunk, neck and head.
    pub(super) fn midline(joint: &impl Fn(&str) -> DVec3) -> Vec<Part> {
        let v = DVec3::new;
        let thorax = joint("thorax");
        let neck_top = joint("upperneck") + v(0.0, 0.03, 0.0);
        vec![
            part(
                "pelvis",
                ellipsoid(v(0.0, -0.035, -0.005), v(0.16, 0.105, 0.11)),
                0.0,
            ),
            part(
                "waist",
                ellipsoid(v(0.0, 0.12, 0.0), v(0.138, 0.14, 0.098)),
                0.09,
            ),
            part(
                "chest",
                ellipsoid(v(0.0, 0.29, 0.005), v(0.158, 0.14, 0.108)),
                0.09,
            ),
            part(
                "neck",
                round_cone(thorax - v(0.0, 0.005, 0.005), neck_top, 0.062, 0.05),
                0.03,
            ),
            part(
                "head",
                ellipsoid(v(0.0, 0.655, 0.018), v(0.083, 0.11, 0.098)),
                0.03,
            ),
            part(
                "jaw",
                ellipsoid(v(0.0, 0.595, 0.04), v(0.062, 0.055, 0.07)),
                0.025,
            ),
            part(
                "nose",
                ellipsoid(v(0.0, 0.645, 0.113), v(0.015, 0.024, 0.02)),
                0.012,
            ),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capsule_distance_is_distance_to_segment_minus_radius() {
        let (a, b) = (DVec3::ZERO, DVec3::new(0.0, 2.0, 0.0));
        // Beside the middle, beyond each end, and on the axis inside.
        assert!((round_cone(DVec3::new(3.0, 1.0, 0.0), a, b, 0.5, 0.5) - 2.5).abs() < 1e-12);
        assert!((round_cone(DVec3::new(0.0, 5.0, 0.0), a, b, 0.5, 0.5) - 2.5).abs() < 1e-12);
        assert!((round_cone(DVec3::new(0.0, -1.0, 0.0), a, b, 0.5, 0.5) - 0.5).abs() < 1e-12);
        assert!((round_cone(DVec3::new(0.0, 1.0, 0.0), a, b, 0.5, 0.5) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn round_cone_end_caps_are_spheres_of_their_radii() {
        let (a, b) = (DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0));
        // Straight beyond each end the nearest surface point is on that end's sphere.
        assert!((round_cone(DVec3::new(0.0, 0.0, -2.0), a, b, 0.3, 0.1) - 1.7).abs() < 1e-12);
        assert!((round_cone(DVec3::new(0.0, 0.0, 3.0), a, b, 0.3, 0.1) - 1.9).abs() < 1e-12);
    }

    #[test]
    fn ellipsoid_distance_is_exact_along_the_axes() {
        let r = DVec3::new(1.0, 2.0, 3.0);
        assert!((ellipsoid(DVec3::new(2.0, 0.0, 0.0), r) - 1.0).abs() < 1e-12);
        assert!((ellipsoid(DVec3::new(0.0, 3.0, 0.0), r) - 1.0).abs() < 1e-12);
        assert!((ellipsoid(DVec3::new(0.0, 0.0, 2.0), r) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn smooth_min_is_min_when_far_apart_and_at_most_a_quarter_blend_below() {
        assert_eq!(smooth_min(1.0, 3.0, 0.5), 1.0);
        assert!((smooth_min(1.0, 1.0, 0.4) - 0.9).abs() < 1e-12);
        assert_eq!(smooth_min(1.0, 2.0, 0.0), 1.0);
    }

    #[test]
    fn sampled_grid_equals_pointwise_value() {
        let plan = super::super::body_plan::bone_plan();
        let shape = BodyShape::around(&plan);
        let grid = Grid {
            origin: DVec3::new(-0.9, -1.0, -0.2),
            cell: 0.05,
            dims: [37, 36, 10],
        };
        let samples = shape.sample(&grid);
        for k in 0..10 {
            for j in 0..36 {
                for i in 0..37 {
                    let p = grid.point(i, j, k);
                    assert_eq!(samples[grid.index(i, j, k)], shape.value(p), "{p}");
                }
            }
        }
    }
}
