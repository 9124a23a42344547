//! Test-only shapes with known skeletons: unions of capsules with their analytic signed
//! distance, and medial spheres packed along the capsules' axes the way the geometric stage
//! packs them (largest first, no centre inside an accepted sphere, edges between spheres that
//! intersect, or
//! whose segment stays deeper than half the smaller radius).

use glam::DVec3;

use crate::fit::field::{MedialSpheres, SignedDistance, Sphere};
use crate::formats::pinocchio::InputJoint;

/// A union of capsules `(a, b, radius)`.
#[derive(Clone, Debug)]
pub struct Capsules(pub Vec<(DVec3, DVec3, f64)>);

impl SignedDistance for Capsules {
    fn signed_distance(&self, p: DVec3) -> f64 {
        self.0
            .iter()
            .map(|&(a, b, r)| {
                let ab = b - a;
                let t = if ab.length_squared() > 0.0 {
                    ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                p.distance(a + ab * t) - r
            })
            .fold(f64::INFINITY, f64::min)
    }
}

impl Capsules {
    /// Spheres centred on the capsules' axes, radius the depth there, packed greedily.
    pub fn medial_spheres(&self) -> MedialSpheres {
        let mut samples: Vec<Sphere> = Vec::new();
        for &(a, b, r) in &self.0 {
            let steps = ((b - a).length() / (0.2 * r)).ceil().max(1.0) as usize;
            for i in 0..=steps {
                let centre = a.lerp(b, i as f64 / steps as f64);
                let radius = -self.signed_distance(centre);
                if radius > 0.0 {
                    samples.push(Sphere { centre, radius });
                }
            }
        }
        samples.sort_by(|x, y| y.radius.total_cmp(&x.radius));
        let mut spheres: Vec<Sphere> = Vec::new();
        for s in samples {
            if spheres
                .iter()
                .all(|t| t.centre.distance(s.centre) >= t.radius)
            {
                spheres.push(s);
            }
        }
        let mut edges = Vec::new();
        for i in 0..spheres.len() {
            for j in (i + 1)..spheres.len() {
                let (a, b) = (spheres[i], spheres[j]);
                let gap = a.centre.distance(b.centre);
                let deep = || {
                    (0..=20).all(|k| {
                        let p = a.centre.lerp(b.centre, k as f64 / 20.0);
                        self.signed_distance(p) < -0.5 * a.radius.min(b.radius)
                    })
                };
                if gap < a.radius + b.radius || (gap < 2.0 * (a.radius + b.radius) && deep()) {
                    edges.push((i, j));
                }
            }
        }
        MedialSpheres { spheres, edges }
    }
}

/// The joints of a figure, unit frame, height about 0.85: what a capsule body is built around.
#[derive(Clone, Debug)]
pub struct Figure {
    pub joints: Vec<InputJoint>,
}

impl Figure {
    /// A humanoid: root at the pelvis, legs to toes, spine to a chest where the neck and the
    /// arms branch, arms hanging `arm_drop` radians below horizontal. Joint names carry CMU's
    /// `l`/`r` prefixes; the character's left is +x, it faces +z.
    pub fn humanoid(arm_drop: f64) -> Figure {
        let mut joints = Vec::new();
        let mut add = |name: &str, p: DVec3, parent: Option<usize>| {
            joints.push(InputJoint {
                name: name.to_string(),
                position: p,
                parent,
            });
            joints.len() - 1
        };
        let c = DVec3::new(0.5, 0.0, 0.5);
        let root = add("root", c + DVec3::new(0.0, 0.45, 0.0), None);
        for side in [1.0, -1.0] {
            let s = if side > 0.0 { "l" } else { "r" };
            let hip = add(
                &format!("{s}hip"),
                c + DVec3::new(0.05 * side, 0.42, 0.0),
                Some(root),
            );
            let knee = add(
                &format!("{s}knee"),
                c + DVec3::new(0.06 * side, 0.25, 0.0),
                Some(hip),
            );
            let ankle = add(
                &format!("{s}ankle"),
                c + DVec3::new(0.06 * side, 0.07, 0.0),
                Some(knee),
            );
            add(
                &format!("{s}toe"),
                c + DVec3::new(0.06 * side, 0.04, 0.06),
                Some(ankle),
            );
        }
        let chest = add("chest", c + DVec3::new(0.0, 0.68, 0.0), Some(root));
        add("head", c + DVec3::new(0.0, 0.85, 0.0), Some(chest));
        let (down, out) = (arm_drop.sin(), arm_drop.cos());
        for side in [1.0, -1.0] {
            let s = if side > 0.0 { "l" } else { "r" };
            let shoulder = c + DVec3::new(0.08 * side, 0.68, 0.0);
            let arm = |t: f64| shoulder + DVec3::new(out * side, -down, 0.0) * t;
            let sh = add(&format!("{s}shoulder"), shoulder, Some(chest));
            let elbow = add(&format!("{s}elbow"), arm(0.13), Some(sh));
            let wrist = add(&format!("{s}wrist"), arm(0.25), Some(elbow));
            add(&format!("{s}fingers"), arm(0.31), Some(wrist));
        }
        Figure { joints }
    }

    /// The same figure standing in a T-pose: its rest skeleton.
    pub fn t_pose() -> Figure {
        Figure::humanoid(0.0)
    }

    pub fn position(&self, name: &str) -> DVec3 {
        self.joints
            .iter()
            .find(|j| j.name == name)
            .map(|j| j.position)
            .unwrap_or(DVec3::NAN)
    }

    /// A body around the figure: a capsule per bone, thicker for the torso and head.
    pub fn body(&self) -> Capsules {
        let mut capsules = Vec::new();
        for joint in &self.joints {
            let Some(p) = joint.parent else { continue };
            let parent = &self.joints[p];
            let radius = match joint.name.as_str() {
                "chest" => 0.07,
                "head" => 0.045,
                n if n.ends_with("hip") => 0.05,
                n if n.ends_with("shoulder") => 0.035,
                n if n.ends_with("knee") => 0.035,
                n if n.ends_with("ankle") => 0.028,
                n if n.ends_with("toe") => 0.02,
                _ => 0.022,
            };
            capsules.push((parent.position, joint.position, radius));
        }
        // The head is a ball on the neck.
        let head = self.position("head");
        capsules.push((head, head, 0.06));
        Capsules(capsules)
    }

    /// The figure's body with two big cartoon ears: thick capsules from the sides of the head,
    /// out and a little up, `length` long, as thick as the upper arms; the head rises to a
    /// crown above them.
    pub fn body_with_ears(&self, length: f64) -> Capsules {
        let mut body = self.body();
        let head = self.position("head");
        body.0
            .push((head, head + DVec3::new(0.0, 0.08, 0.0), 0.045));
        for (root, tip) in self.ears(length) {
            body.0.push((root, tip, 0.035));
        }
        body
    }

    /// Where the ears of [`Figure::body_with_ears`] start and end, left then right.
    pub fn ears(&self, length: f64) -> [(DVec3, DVec3); 2] {
        let head = self.position("head");
        [1.0, -1.0].map(|side| {
            let root = head + DVec3::new(0.03 * side, 0.0, 0.0);
            (
                root,
                root + DVec3::new(side, 0.25, 0.0).normalize() * length,
            )
        })
    }
}
