//! The demo character's skeleton plan: CMU's 30 bones, ids and hierarchy, with the project's own
//! proportions (a stylised adult of about 1.73 m), authored in metres and in the CMU conventions:
//! Y up, facing +Z, the character's left at +X, T-pose rest, the root at the origin.
//!
//! Every joint is given as a rest position; directions and lengths follow from it. The numbers
//! and the reasoning behind them are in `docs/demo.md` ("Proportions").

use glam::DVec3;

/// Metres per ASF length unit in the CMU convention: `:units length 0.45` means a unit is
/// 1/0.45 inch, so metres = value x 0.0254 / 0.45 (docs/formats.md, "CMU's skeletons").
pub const METRES_PER_ASF_UNIT: f64 = 0.0254 / 0.45;

/// One bone of the plan, in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct BonePlan {
    pub name: String,
    /// CMU's bone id (1..=30).
    pub id: i64,
    /// Index into the plan, `None` for a child of the root.
    pub parent: Option<usize>,
    /// Rest position of the bone's start (its parent's end), metres.
    pub start: DVec3,
    /// Rest position of the bone's end, metres.
    pub end: DVec3,
    /// ASF `axis` angles in degrees, order XYZ.
    pub axis_deg: DVec3,
    /// Degrees of freedom in AMC order, as ASF tokens (`rx`, `ry`, `rz`).
    pub dofs: &'static [&'static str],
    /// One `(lo, hi)` in degrees per dof.
    pub limits_deg: Vec<(f64, f64)>,
}

impl BonePlan {
    pub fn length(&self) -> f64 {
        (self.end - self.start).length()
    }

    pub fn direction(&self) -> DVec3 {
        (self.end - self.start).normalize()
    }
}

/// Root height above the floor in the rest pose, metres. The floor is the level of the lowest rest
/// joint (the toe tips), which is where the renderer draws the ground (issue 4, root mapping).
pub const ROOT_HEIGHT: f64 = 0.957;

/// How far the soles reach below the lowest joint (the toe tips), metres.
pub const SOLE_BELOW_TOES: f64 = 0.004;

// Rest joint positions of the left side (x > 0), metres, root at the origin. The right side
// mirrors them in x.
const HIP: [f64; 3] = [0.085, -0.07, 0.0];
const KNEE: [f64; 3] = [0.085, -0.49, 0.0];
const ANKLE: [f64; 3] = [0.085, -0.89, 0.0];
const BALL: [f64; 3] = [0.085, -0.952, 0.125];
const TOE_TIP: [f64; 3] = [0.085, -ROOT_HEIGHT, 0.175];
const LOWER_BACK_END: [f64; 3] = [0.0, 0.125, 0.0];
const UPPER_BACK_END: [f64; 3] = [0.0, 0.255, 0.0];
const THORAX_END: [f64; 3] = [0.0, 0.385, 0.0];
const LOWER_NECK_END: [f64; 3] = [0.0, 0.475, 0.005];
const UPPER_NECK_END: [f64; 3] = [0.0, 0.555, 0.012];
const HEAD_END: [f64; 3] = [0.0, 0.70, 0.012];
const SHOULDER: [f64; 3] = [0.165, 0.43, 0.0];
const ELBOW: [f64; 3] = [0.455, 0.43, 0.0];
const WRIST: [f64; 3] = [0.625, 0.43, 0.0];
const WRIST_END: [f64; 3] = [0.705, 0.43, 0.0];
const HAND_END: [f64; 3] = [0.775, 0.43, 0.0];
const FINGERS_END: [f64; 3] = [0.845, 0.43, 0.0];
const THUMB_END: [f64; 3] = [0.74, 0.43, 0.035];

// Local frames (ASF `axis`, degrees, XYZ). Legs, spine, neck, head and clavicles keep the global
// frame (axis 0): `rx` flexes about the left-right axis. The arms use CMU's idea of a frame whose
// local y runs along the bone: for the upper arm and forearm local x is vertical, so `rx` swings
// the arm forward in the T-pose (elbow flexion for the forearm); for the wrist, hand, fingers and
// thumb local x is front-back, so `rx` curls the fingers toward the palm (the palm faces down in
// the T-pose). The right side mirrors the left.
const AXIS_ZERO: [f64; 3] = [0.0, 0.0, 0.0];
const AXIS_LEFT_ARM: [f64; 3] = [0.0, 0.0, -90.0];
const AXIS_LEFT_HAND: [f64; 3] = [0.0, 90.0, -90.0];

const DOF_XYZ: &[&str] = &["rx", "ry", "rz"];
const SPINE_LIMITS: &[(f64, f64)] = &[(-30.0, 40.0), (-30.0, 30.0), (-30.0, 30.0)];

#[derive(Clone, Copy)]
enum Side {
    Left,
    Right,
    Middle,
}

impl Side {
    fn point(self, p: [f64; 3]) -> DVec3 {
        match self {
            Side::Right => DVec3::new(-p[0], p[1], p[2]),
            Side::Left | Side::Middle => DVec3::from_array(p),
        }
    }

    /// Mirroring in x (S = diag(-1, 1, 1)) keeps a rotation about x and negates rotations about
    /// y and z: S Rz(a) Ry(b) Rx(c) S = Rz(-a) Ry(-b) Rx(c). So a right-side axis triple keeps its x
    /// angle and negates the others, and so do the local rotations and their limits.
    fn axis(self, a: [f64; 3]) -> DVec3 {
        match self {
            Side::Right => DVec3::new(a[0], -a[1], -a[2]),
            Side::Left | Side::Middle => DVec3::from_array(a),
        }
    }

    fn limits(self, dofs: &[&str], limits: &[(f64, f64)]) -> Vec<(f64, f64)> {
        dofs.iter()
            .zip(limits)
            .map(|(&dof, &(lo, hi))| match self {
                Side::Right if dof != "rx" => (-hi, -lo),
                _ => (lo, hi),
            })
            .collect()
    }
}

/// One row of the plan as written below, on the left side; the builder mirrors it: the bone's
/// name, ASF id, parent's name, end point, axis (degrees), dofs and their limits (degrees).
struct Row(
    &'static str,
    i64,
    &'static str,
    [f64; 3],
    [f64; 3],
    &'static [&'static str],
    &'static [(f64, f64)],
);

const LEFT_LEG: [Row; 5] = [
    Row("lhipjoint", 1, "root", HIP, AXIS_ZERO, &[], &[]),
    Row(
        "lfemur",
        2,
        "lhipjoint",
        KNEE,
        AXIS_ZERO,
        DOF_XYZ,
        &[(-120.0, 30.0), (-45.0, 45.0), (-40.0, 40.0)],
    ),
    Row(
        "ltibia",
        3,
        "lfemur",
        ANKLE,
        AXIS_ZERO,
        &["rx"],
        &[(-5.0, 150.0)],
    ),
    Row(
        "lfoot",
        4,
        "ltibia",
        BALL,
        AXIS_ZERO,
        &["rx", "rz"],
        &[(-45.0, 50.0), (-30.0, 30.0)],
    ),
    Row(
        "ltoes",
        5,
        "lfoot",
        TOE_TIP,
        AXIS_ZERO,
        &["rx"],
        &[(-60.0, 30.0)],
    ),
];

const SPINE: [Row; 6] = [
    Row(
        "lowerback",
        11,
        "root",
        LOWER_BACK_END,
        AXIS_ZERO,
        DOF_XYZ,
        SPINE_LIMITS,
    ),
    Row(
        "upperback",
        12,
        "lowerback",
        UPPER_BACK_END,
        AXIS_ZERO,
        DOF_XYZ,
        SPINE_LIMITS,
    ),
    Row(
        "thorax",
        13,
        "upperback",
        THORAX_END,
        AXIS_ZERO,
        DOF_XYZ,
        SPINE_LIMITS,
    ),
    Row(
        "lowerneck",
        14,
        "thorax",
        LOWER_NECK_END,
        AXIS_ZERO,
        DOF_XYZ,
        SPINE_LIMITS,
    ),
    Row(
        "upperneck",
        15,
        "lowerneck",
        UPPER_NECK_END,
        AXIS_ZERO,
        DOF_XYZ,
        SPINE_LIMITS,
    ),
    Row(
        "head",
        16,
        "upperneck",
        HEAD_END,
        AXIS_ZERO,
        DOF_XYZ,
        SPINE_LIMITS,
    ),
];

const LEFT_ARM: [Row; 7] = [
    Row(
        "lclavicle",
        17,
        "thorax",
        SHOULDER,
        AXIS_ZERO,
        &["ry", "rz"],
        &[(-20.0, 20.0), (-20.0, 20.0)],
    ),
    Row(
        "lhumerus",
        18,
        "lclavicle",
        ELBOW,
        AXIS_LEFT_ARM,
        DOF_XYZ,
        &[(-90.0, 120.0), (-90.0, 90.0), (-100.0, 100.0)],
    ),
    Row(
        "lradius",
        19,
        "lhumerus",
        WRIST,
        AXIS_LEFT_ARM,
        &["rx"],
        &[(-5.0, 150.0)],
    ),
    Row(
        "lwrist",
        20,
        "lradius",
        WRIST_END,
        AXIS_LEFT_HAND,
        &["ry"],
        &[(-90.0, 90.0)],
    ),
    Row(
        "lhand",
        21,
        "lwrist",
        HAND_END,
        AXIS_LEFT_HAND,
        &["rx", "rz"],
        &[(-70.0, 70.0), (-30.0, 30.0)],
    ),
    Row(
        "lfingers",
        22,
        "lhand",
        FINGERS_END,
        AXIS_LEFT_HAND,
        &["rx"],
        &[(-10.0, 90.0)],
    ),
    Row(
        "lthumb",
        23,
        "lwrist",
        THUMB_END,
        AXIS_LEFT_HAND,
        &["rx", "rz"],
        &[(-45.0, 45.0), (-45.0, 45.0)],
    ),
];

/// The right-side name of a left-side bone (`lfemur` -> `rfemur`); other names are kept.
fn mirrored_name(name: &str) -> String {
    match name.strip_prefix('l') {
        Some(rest) if name != "lowerback" && name != "lowerneck" => format!("r{rest}"),
        _ => name.to_string(),
    }
}

/// The 30 bones in CMU's bonedata order (parents before children), ids 1..=30.
pub fn bone_plan() -> Vec<BonePlan> {
    let mut bones: Vec<BonePlan> = Vec::with_capacity(30);
    let mut push =
        |&Row(name, id, parent, end, axis, dofs, limits): &Row, side: Side, id_offset: i64| {
            let (name, parent_name) = match side {
                Side::Right => (mirrored_name(name), mirrored_name(parent)),
                Side::Left | Side::Middle => (name.to_string(), parent.to_string()),
            };
            let parent = bones.iter().position(|b| b.name == parent_name);
            let start = parent.map_or(DVec3::ZERO, |p| bones[p].end);
            bones.push(BonePlan {
                name,
                id: id + id_offset,
                parent,
                start,
                end: side.point(end),
                axis_deg: side.axis(axis),
                dofs,
                limits_deg: side.limits(dofs, limits),
            });
        };
    for row in &LEFT_LEG {
        push(row, Side::Left, 0);
    }
    for row in &LEFT_LEG {
        push(row, Side::Right, 5);
    }
    for row in &SPINE {
        push(row, Side::Middle, 0);
    }
    for row in &LEFT_ARM {
        push(row, Side::Left, 0);
    }
    for row in &LEFT_ARM {
        push(row, Side::Right, 7);
    }
    bones
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_has_cmu_bones_in_cmu_order_with_ids_one_to_thirty() {
        let plan = bone_plan();
        let names: Vec<_> = plan.iter().map(|b| b.name.as_str()).collect();
        let cmu = "lhipjoint lfemur ltibia lfoot ltoes rhipjoint rfemur rtibia rfoot rtoes \
                   lowerback upperback thorax lowerneck upperneck head lclavicle lhumerus lradius \
                   lwrist lhand lfingers lthumb rclavicle rhumerus rradius rwrist rhand rfingers rthumb";
        assert_eq!(names, cmu.split_whitespace().collect::<Vec<_>>());
        let ids: Vec<_> = plan.iter().map(|b| b.id).collect();
        assert_eq!(ids, (1..=30).collect::<Vec<_>>());
    }

    #[test]
    fn every_bone_has_positive_length_and_one_limit_per_dof() {
        for b in bone_plan() {
            assert!(b.length() > 0.01, "{} is {} m", b.name, b.length());
            assert_eq!(b.dofs.len(), b.limits_deg.len(), "{}", b.name);
        }
    }

    #[test]
    fn left_at_plus_x_and_toes_forward() {
        let plan = bone_plan();
        let end = |n: &str| plan.iter().find(|b| b.name == n).unwrap().end;
        assert!(end("lhumerus").x > 0.0 && end("rhumerus").x < 0.0);
        assert!(end("ltoes").z > end("ltibia").z);
        assert!(end("head").y > 0.0 && end("ltoes").y < 0.0);
    }
}
