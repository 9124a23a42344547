//! The demo's walk: a seamless loop generated from a few periodic joint curves, then put on the
//! floor by forward kinematics. `docs/demo.md` ("Walk") gives the curves and their sources.
//!
//! The joint angles are functions of the gait phase only, so every stride repeats exactly. The
//! root's height and forward travel are not curves: each frame the lowest contact point (heel,
//! ball or toe tip of either foot) is put on the floor, and the root moves by the opposite of the
//! motion of the contact points on the floor relative to the body, so a planted foot stays put.

use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::path::Path;

use glam::DVec3;

use super::DemoError;
use super::body_plan::{METRES_PER_ASF_UNIT, ROOT_HEIGHT};
use crate::formats::{Amc, AmcFrame, AngleUnit, Asf, Dof, write_amc};
use crate::rig::{FrameRange, GlobalPose, Motion, Rig, Skeleton};

/// The AMC's frame rate, as CMU's captures.
pub const SOURCE_FPS: f64 = 120.0;
/// Frames per stride (two steps): 1.1 s, a relaxed cadence of 109 steps a minute.
pub const STRIDE_FRAMES: usize = 132;
/// Strides in the loop: 2.2 s, 66 frames at 30 fps.
pub const STRIDES: usize = 2;
/// Distinct frames in the loop. The clip has one more: its last frame repeats the first, moved
/// forward by the distance walked (`Walk::loop_offset`).
pub const LOOP_FRAMES: usize = STRIDE_FRAMES * STRIDES;
/// The name the demo's AMC text is parsed under (and exported as).
pub const AMC_FILE: &str = "demo.amc";

/// A periodic curve through `(phase, degrees)` keys (phases in [0, 1), increasing): a monotone
/// cubic Hermite spline (Fritsch-Carlson tangents) wrapping around at phase 1. Monotone means no
/// overshoot: every extreme of the curve is a key, and a run of equal keys stays flat.
pub struct Curve(pub &'static [(f64, f64)]);

impl Curve {
    pub fn at(&self, phase: f64) -> f64 {
        let keys = self.0;
        let n = keys.len() as isize;
        if n == 0 {
            return 0.0;
        }
        let phase = phase.rem_euclid(1.0);
        // Key j for any integer j: the keys repeat with period 1 in phase.
        let key = |j: isize| {
            let (t, v) = keys[j.rem_euclid(n) as usize];
            (t + j.div_euclid(n) as f64, v)
        };
        let secant = |j: isize| {
            let ((ta, va), (tb, vb)) = (key(j), key(j + 1));
            (vb - va) / (tb - ta)
        };
        // Catmull-Rom-like average of the neighbouring secants, zero at an extreme, and limited to
        // three times the smaller secant (Fritsch-Carlson), which rules out overshoot.
        let tangent = |j: isize| {
            let (before, after) = (secant(j - 1), secant(j));
            if before * after <= 0.0 {
                return 0.0;
            }
            let m = 0.5 * (before + after);
            m.signum() * m.abs().min(3.0 * before.abs().min(after.abs()))
        };
        // The segment starts at the last key at or before `phase` (key -1 before the first).
        let i = keys
            .iter()
            .rposition(|&(t, _)| t <= phase)
            .map_or(-1, |i| i as isize);
        let ((t0, v0), (t1, v1)) = (key(i), key(i + 1));
        let (m0, m1) = (tangent(i), tangent(i + 1));
        let h = t1 - t0;
        let s = (phase - t0) / h;
        let (s2, s3) = (s * s, s * s * s);
        (2.0 * s3 - 3.0 * s2 + 1.0) * v0
            + (s3 - 2.0 * s2 + s) * h * m0
            + (-2.0 * s3 + 3.0 * s2) * v1
            + (s3 - s2) * h * m1
    }
}

// Joint curves over one stride of a leg, phase 0 = that leg's heel strike, degrees. Shapes after
// the normal adult walk of gait textbooks (Perry; Winter): the hip flexed at heel strike and
// extended before toe-off (about 0.62); the knee's small stance flexion after loading (0.15) and
// its large swing flexion (0.72).

/// Hip flexion (thigh forward).
pub const HIP_FLEXION: Curve = Curve(&[
    (0.00, 22.0),
    (0.10, 20.0),
    (0.40, -5.0),
    (0.56, -10.0),
    (0.70, 12.0),
    (0.80, 22.0),
    (0.90, 25.0),
]);
/// Knee flexion (shin back).
pub const KNEE_FLEXION: Curve = Curve(&[
    (0.00, 3.0),
    (0.14, 16.0),
    (0.38, 5.0),
    (0.52, 20.0),
    (0.62, 40.0),
    (0.72, 60.0),
    (0.84, 30.0),
    (0.96, 3.0),
]);
/// Foot pitch against the floor (toes down positive), not against the shin: heel strike with the
/// toes up, flat on the floor through mid-stance, rolling onto the toes at push-off, toes up
/// again in swing to clear the floor. The ankle angle follows from it and the leg above.
pub const FOOT_PITCH: Curve = Curve(&[
    (0.00, -14.0),
    (0.08, 0.0),
    (0.40, 0.0),
    (0.50, 6.0),
    (0.62, 34.0),
    (0.70, 18.0),
    (0.78, -6.0),
    (0.92, -12.0),
]);
/// Toe extension (toes up against the foot): the foot's pitch from heel rise to toe-off, with the
/// same keys, so the toes stay flat on the floor while the heel rises.
pub const TOE_EXTENSION: Curve = Curve(&[
    (0.00, 0.0),
    (0.40, 0.0),
    (0.50, 6.0),
    (0.62, 34.0),
    (0.70, 0.0),
]);

/// Rotations `(rx, ry, rz)` in degrees per bone name; bones not listed stay at 0.
type Angles = BTreeMap<String, DVec3>;

/// One side's limb angles at that side's phase. The right side mirrors the left: the same x
/// angles, negated y and z angles (`docs/demo.md`, "Local frames").
fn limb_angles(angles: &mut Angles, phase: f64, left: bool) {
    let (prefix, mirror) = if left { ('l', 1.0) } else { ('r', -1.0) };
    let mut set = |bone: &str, rx: f64, ry: f64, rz: f64| {
        angles.insert(
            format!("{prefix}{bone}"),
            DVec3::new(rx, mirror * ry, mirror * rz),
        );
    };
    let swing = -(TAU * phase).cos(); // +1 when the other leg strikes (phase 0.5)
    // Legs, feet and the spine turn about x in the global frame (axis 0), so the foot's pitch is
    // the sum of the x angles down the chain: femur + tibia + foot = pitch.
    let (femur, tibia) = (-HIP_FLEXION.at(phase), KNEE_FLEXION.at(phase));
    set("femur", femur, 0.0, 0.0);
    set("tibia", tibia, 0.0, 0.0);
    set("foot", FOOT_PITCH.at(phase) - femur - tibia, 0.0, 0.0);
    set("toes", -TOE_EXTENSION.at(phase), 0.0, 0.0);
    // Arms hang 12 degrees out from the body and swing opposite to the legs on their side.
    set("humerus", 4.0 + 16.0 * swing, 0.0, -78.0);
    set("radius", 16.0 + 8.0 * swing, 0.0, 0.0);
    set("fingers", 12.0, 0.0, 0.0);
}

/// Every bone's angles at frame `f` of the loop.
pub fn angles_at(frame: usize) -> (DVec3, Angles) {
    let phase = (frame % STRIDE_FRAMES) as f64 / STRIDE_FRAMES as f64;
    let mut angles = Angles::new();
    limb_angles(&mut angles, phase, true);
    limb_angles(&mut angles, (phase + 0.5).rem_euclid(1.0), false);
    let (c, c2) = ((TAU * phase).cos(), (2.0 * TAU * phase).cos());
    // The pelvis turns its left side forward at the left heel strike and drops on the swing side.
    let twist = -4.0 * c;
    let obliquity = 3.0 * (TAU * (phase + 0.05)).sin();
    let root = DVec3::new(0.0, twist, obliquity);
    let mut set = |bone: &str, v: DVec3| {
        angles.insert(bone.to_string(), v);
    };
    // The trunk leans forward a little, bobs twice a stride, counter-turns the shoulders against
    // the pelvis and keeps the head level and looking ahead.
    set(
        "lowerback",
        DVec3::new(3.0 + 0.8 * c2, 2.0 * c, -0.6 * obliquity),
    );
    set("upperback", DVec3::new(0.0, 2.5 * c, -0.3 * obliquity));
    set("thorax", DVec3::new(0.0, 2.5 * c, 0.0));
    set(
        "lowerneck",
        DVec3::new(-2.0 - 0.8 * c2, -2.0 * c, -0.1 * obliquity),
    );
    set("upperneck", DVec3::new(-1.0, 0.0, 0.0));
    set("head", DVec3::new(0.0, -1.5 * c, 0.0));
    (root, angles)
}

/// One frame's AMC values with the root at the origin of translation.
fn frame_values(asf: &Asf, frame: usize) -> ([f64; 6], Vec<Vec<f64>>) {
    let deg = std::f64::consts::PI / 180.0;
    let (root, angles) = angles_at(frame);
    let pick = |v: DVec3, dof: Dof| match dof {
        Dof::Rx => v.x * deg,
        Dof::Ry => v.y * deg,
        Dof::Rz => v.z * deg,
        _ => 0.0,
    };
    let mut root_values = [0.0; 6];
    for (slot, &dof) in root_values.iter_mut().zip(&asf.root.order) {
        *slot = pick(root, dof);
    }
    let bones = asf
        .bones
        .iter()
        .map(|bone| {
            let v = angles.get(&bone.name).copied().unwrap_or(DVec3::ZERO);
            bone.dofs.iter().map(|&dof| pick(v, dof)).collect()
        })
        .collect();
    (root_values, bones)
}

/// The generated walk: AMC text, what `Amc::parse` reads from it, and the loop's geometry.
#[derive(Clone, Debug)]
pub struct Walk {
    pub amc_text: String,
    pub amc: Amc,
    /// How far the root moves over one loop (ASF units): the clip's last frame is its first
    /// moved by this. A looping player shows frames 0..LOOP_FRAMES and adds this per loop.
    pub loop_offset: DVec3,
}

/// How close to the lowest contact point (metres) another one must be to carry weight. The root
/// moves by the opposite of the mean motion of the contact points, each weighted by
/// `exp(-((y - y_lowest) / CONTACT_HEIGHT)^2)`: a foot flat on the floor carries all its points,
/// a rising heel lets go within a few millimetres, and in double support both feet share the
/// (small) mismatch between the legs. The weights change continuously, so does the speed.
const CONTACT_HEIGHT: f64 = 0.005;

/// The root's horizontal step from frame f to f + 1 given both frames' contact points.
fn travel_step(now: &[DVec3; 6], next: &[DVec3; 6]) -> DVec3 {
    let lowest = now.iter().map(|c| c.y).fold(f64::INFINITY, f64::min);
    let height = CONTACT_HEIGHT / METRES_PER_ASF_UNIT;
    let (mut sum, mut total) = (DVec3::ZERO, 0.0);
    for (a, b) in now.iter().zip(next) {
        let w = (-((a.y - lowest) / height).powi(2)).exp();
        sum += w * (*b - *a);
        total += w;
    }
    let mean = sum / total;
    -DVec3::new(mean.x, 0.0, mean.z)
}

/// Contact points of one foot: heel (a point of the foot's sole, carried by the `foot` bone),
/// ball (end of `foot`) and toe tip (end of `toes`). Indices are `crate::rig::Skeleton` bones.
struct Foot {
    foot: usize,
    toes: usize,
    /// The heel point relative to the foot bone's start, in the rest pose.
    heel_offset: DVec3,
}

impl Foot {
    fn new(skeleton: &Skeleton, rest: &GlobalPose, side: &str) -> Result<Foot, DemoError> {
        let bone = |name: String| {
            skeleton
                .bone_index(&name)
                .ok_or_else(|| DemoError::Plan(format!("the ASF has no bone {name}")))
        };
        let (foot, toes) = (bone(format!("{side}foot"))?, bone(format!("{side}toes"))?);
        let start = rest.starts[foot];
        // 5 cm behind the ankle, at the floor level of the rest pose (the toe tips' level): the
        // back of the flat sole, where a heel strikes.
        let heel = DVec3::new(
            start.x,
            -ROOT_HEIGHT / METRES_PER_ASF_UNIT,
            -0.05 / METRES_PER_ASF_UNIT,
        );
        Ok(Foot {
            foot,
            toes,
            heel_offset: heel - start,
        })
    }

    fn contacts(&self, pose: &GlobalPose) -> [DVec3; 3] {
        let heel = pose.starts[self.foot] + pose.rotations[self.foot] * self.heel_offset;
        [heel, pose.ends[self.foot], pose.ends[self.toes]]
    }
}

fn amc_of(frames: Vec<AmcFrame>) -> Amc {
    Amc {
        path: AMC_FILE.into(),
        angle: AngleUnit::Degrees,
        frames,
        warnings: Vec::new(),
    }
}

/// The walk over `asf` (the demo skeleton), written as AMC and read back.
pub fn demo_walk(asf: &Asf) -> Result<Walk, DemoError> {
    let skeleton = Skeleton::from_asf(asf)?;
    let rig = Rig::unadapted(&skeleton);
    let feet = [
        Foot::new(&skeleton, rig.rest_pose(), "l")?,
        Foot::new(&skeleton, rig.rest_pose(), "r")?,
    ];

    // The joint angles of every frame, the root not yet translated.
    let mut frames: Vec<AmcFrame> = (0..=LOOP_FRAMES)
        .map(|f| {
            let (root, bones) = frame_values(asf, f);
            AmcFrame {
                number: f as u64 + 1,
                line: 0,
                root,
                bones,
            }
        })
        .collect();
    let untranslated = amc_of(frames.clone());
    let motion = Motion::from_amc(&skeleton, &untranslated, FrameRange::ALL)?;
    let mut local = motion.new_local_pose();
    let mut pose = rig.new_pose();
    let contacts: Vec<[DVec3; 6]> = (0..motion.len())
        .map(|i| {
            motion.frame(i, &mut local);
            rig.pose_with_root(&local, skeleton.root_position, &mut pose);
            let ([a, b, c], [d, e, f]) = (feet[0].contacts(&pose), feet[1].contacts(&pose));
            [a, b, c, d, e, f]
        })
        .collect();
    if contacts.len() != frames.len() {
        return Err(DemoError::Plan(
            "the walk lost frames on its way through the rig".into(),
        ));
    }

    // Height: the lowest contact point on the floor (y = 0). Travel: the contact points on the
    // floor stay put (`travel_step`).
    let lowest = |c: &[DVec3; 6]| {
        (0..6)
            .min_by(|&a, &b| c[a].y.total_cmp(&c[b].y))
            .unwrap_or(0)
    };
    let mut travel = vec![DVec3::ZERO; LOOP_FRAMES + 1];
    for f in 0..LOOP_FRAMES {
        travel[f + 1] = travel[f] + travel_step(&contacts[f], &contacts[f + 1]);
    }
    // The pose repeats exactly, so the only drift left is sideways by rounding (left and right
    // mirror each other): take it out linearly so the loop closes.
    let drift_x = travel[LOOP_FRAMES].x;
    for (f, t) in travel.iter_mut().enumerate() {
        t.x -= drift_x * f as f64 / LOOP_FRAMES as f64;
    }
    let loop_offset = travel[LOOP_FRAMES];

    for (f, frame) in frames.iter_mut().enumerate() {
        let height = -contacts[f][lowest(&contacts[f])].y;
        let translation = DVec3::new(travel[f].x, height, travel[f].z);
        for (slot, dof) in frame.root.iter_mut().zip(&asf.root.order) {
            match dof {
                Dof::Tx => *slot = translation.x,
                Dof::Ty => *slot = translation.y,
                Dof::Tz => *slot = translation.z,
                _ => {}
            }
        }
    }
    let amc_text = write_amc(&amc_of(frames), asf);
    let amc = Amc::parse(&amc_text, Path::new(AMC_FILE), asf)?;
    Ok(Walk {
        amc_text,
        amc,
        loop_offset,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_passes_through_its_keys_and_wraps() {
        let c = Curve(&[(0.0, 1.0), (0.25, 3.0), (0.6, -2.0)]);
        assert!((c.at(0.0) - 1.0).abs() < 1e-12);
        assert!((c.at(0.25) - 3.0).abs() < 1e-12);
        assert!((c.at(0.6) + 2.0).abs() < 1e-12);
        assert!((c.at(1.0) - 1.0).abs() < 1e-12);
        assert!((c.at(0.9) - c.at(-0.1)).abs() < 1e-12);
    }

    #[test]
    fn curve_never_overshoots_its_keys() {
        // Between two keys the curve stays between their values, and equal keys give a flat run.
        let c = Curve(&[(0.0, -14.0), (0.08, 0.0), (0.4, 0.0), (0.62, 36.0)]);
        for i in 0..=1000 {
            let phase = i as f64 / 1000.0;
            let v = c.at(phase);
            assert!((-14.0..=36.0).contains(&v), "{v} at {phase}");
            if (0.08..=0.4).contains(&phase) {
                assert!(v.abs() < 1e-12, "{v} at {phase} on the flat run");
            }
        }
    }

    #[test]
    fn curve_is_continuous_across_the_wrap() {
        let c = Curve(&[(0.1, 1.0), (0.5, 3.0), (0.8, -2.0)]);
        for edge in [0.1, 0.5, 0.8, 1.0] {
            let (a, b) = (c.at(edge - 1e-9), c.at(edge + 1e-9));
            assert!((a - b).abs() < 1e-6, "jump at {edge}: {a} vs {b}");
        }
    }
}
