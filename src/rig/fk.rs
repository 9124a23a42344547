//! Forward kinematics and skinning matrices of a [`Rig`] (docs/math.md §2 and §5).
//!
//! Per frame the renderer calls [`Rig::pose`] (local rotations → global rotations and joint
//! positions) and then [`Rig::attachment_palette`] or [`Rig::skinning_matrices`]. Both write
//! into caller-provided storage and do not allocate once the buffers have the right size.

use glam::{DMat3, DMat4, DQuat, DVec3, Mat4};

use crate::rig::foot_ik::{self, Bones, Joints};
use crate::rig::mapping::JointMapping;
use crate::rig::motion::{LocalPose, Motion};
use crate::rig::retarget::{Retarget, RootPlacement};
use crate::rig::skeleton::Skeleton;

/// The global state of one frame: what forward kinematics produces.
/// Allocate once with [`Rig::new_pose`] and refill it every frame.
#[derive(Clone, Debug, PartialEq)]
pub struct GlobalPose {
    /// `G_k` per bone: the rotation from the rest pose to this frame, in world space.
    pub rotations: Vec<DQuat>,
    /// Start point of each bone (the parent's end; the root's start is its end).
    pub starts: Vec<DVec3>,
    /// End point of each bone: the joint positions. `ends[0]` is the root.
    pub ends: Vec<DVec3>,
    /// For a rig of another skeleton, the source skeleton's pose of the same frame (kept to
    /// reuse its storage).
    pub(crate) source: Option<Box<GlobalPose>>,
}

impl GlobalPose {
    fn with_len(n: usize) -> GlobalPose {
        GlobalPose {
            rotations: vec![DQuat::IDENTITY; n],
            starts: vec![DVec3::ZERO; n],
            ends: vec![DVec3::ZERO; n],
            source: None,
        }
    }

    pub(crate) fn resize(&mut self, n: usize) {
        self.rotations.resize(n, DQuat::IDENTITY);
        self.starts.resize(n, DVec3::ZERO);
        self.ends.resize(n, DVec3::ZERO);
    }

    /// The joint positions (bone end points, root first).
    pub fn joints(&self) -> &[DVec3] {
        &self.ends
    }
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub min: DVec3,
    pub max: DVec3,
}

impl Bounds {
    /// The empty box (min = +inf, max = -inf).
    pub const EMPTY: Bounds = Bounds {
        min: DVec3::INFINITY,
        max: DVec3::NEG_INFINITY,
    };

    pub fn include(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    pub fn centre(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }

    pub fn size(&self) -> DVec3 {
        self.max - self.min
    }
}

/// A skeleton ready to animate: the (possibly adapted) FK skeleton plus the rest pose the mesh
/// is bound to. Build it with [`Rig::unadapted`] (ASF units, ASF rest pose) or
/// [`Rig::adapt`] (mesh units, fitted rest pose).
#[derive(Clone, Debug)]
pub struct Rig {
    /// The skeleton FK runs on: adapted directions, lengths and axes in seed mode; the ASF's
    /// directions and axes with the fitted lengths in absolute mode.
    pub(crate) skeleton: Skeleton,
    /// The method FK runs with (`Seed` or `Absolute`; `None` when unadapted).
    pub(crate) retarget: Option<Retarget>,
    /// Whether `Retarget::Auto` chose `retarget`.
    pub(crate) chosen_by_auto: bool,
    pub(crate) mapping: Option<JointMapping>,
    /// `s`: fitted length over ASF length (1 when unadapted).
    pub(crate) scale: f64,
    /// `h`: the root's height above the lowest joint of the original ASF rest pose.
    pub(crate) root_height: f64,
    /// The ASF `:root position` (file units), added to the AMC root translation to give `r(t)`.
    pub(crate) asf_root_position: DVec3,
    /// The root's rest position: `P[0]` when adapted, the ASF position otherwise.
    pub(crate) rest_root: DVec3,
    /// `A_k` per bone (identity for the root, dropped bones and unadapted rigs).
    pub(crate) adaptation: Vec<DQuat>,
    /// Per bone the weight column's bone: bone ending at joint `j + 1` for column `j`.
    pub(crate) attachment_bones: Vec<usize>,
    /// For a rig of another skeleton ([`Rig::cross`]): the source skeleton and the chords.
    pub(crate) cross: Option<Box<CrossDrive>>,

    // Precomputed per bone for the per-frame loop.
    pub(crate) parents: Vec<Option<usize>>,
    pub(crate) axes: Vec<DQuat>,
    pub(crate) axes_inverse: Vec<DQuat>,
    pub(crate) offsets: Vec<DVec3>,
    /// The bind pose of the mesh: the start point of each bone in it.
    pub(crate) bind_starts: Vec<DVec3>,
    /// The rotation applied before `G_k`: `A_k^T` in absolute mode, identity otherwise.
    pub(crate) bind_rotations: Vec<DQuat>,
    /// Whether every bind rotation is the identity (skips a product per bone).
    pub(crate) bind_is_identity: bool,
    pub(crate) rest: GlobalPose,
}

impl Rig {
    /// The ASF skeleton itself, in ASF units: the mesh would be bound to the ASF rest pose.
    pub fn unadapted(skeleton: &Skeleton) -> Rig {
        Rig::bound_at(skeleton, skeleton.root_position)
    }

    /// `skeleton` unadapted, resting with its root at `rest_root` and bound to that rest pose:
    /// [`Rig::unadapted`], and what [`Rig::adapt`] starts from.
    pub(crate) fn bound_at(skeleton: &Skeleton, rest_root: DVec3) -> Rig {
        let n = skeleton.len();
        let mut rig = Rig {
            skeleton: skeleton.clone(),
            retarget: None,
            chosen_by_auto: false,
            mapping: None,
            scale: 1.0,
            root_height: skeleton.rest_root_height(),
            asf_root_position: skeleton.root_position,
            rest_root,
            adaptation: vec![DQuat::IDENTITY; n],
            attachment_bones: (1..n).collect(),
            cross: None,
            parents: Vec::new(),
            axes: Vec::new(),
            axes_inverse: Vec::new(),
            offsets: Vec::new(),
            bind_starts: Vec::new(),
            bind_rotations: vec![DQuat::IDENTITY; n],
            bind_is_identity: true,
            rest: GlobalPose::with_len(0),
        };
        rig.precompute();
        rig.bind_starts = rig.rest.starts.clone();
        rig
    }

    /// Fills the per-bone arrays from `self.skeleton` and computes the FK rest pose.
    pub(crate) fn precompute(&mut self) {
        let bones = &self.skeleton.bones;
        self.parents = bones.iter().map(|b| b.parent).collect();
        self.axes = bones.iter().map(|b| b.axis).collect();
        self.axes_inverse = bones.iter().map(|b| b.axis.conjugate()).collect();
        self.offsets = bones.iter().map(|b| b.offset()).collect();
        let mut rest = GlobalPose::with_len(bones.len());
        self.pose_with_root(&LocalPose::rest(bones.len()), self.rest_root, &mut rest);
        self.rest = rest;
    }

    /// The FK skeleton (names, hierarchy, adapted directions and lengths).
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Number of bones, the root included (31 for CMU).
    pub fn len(&self) -> usize {
        self.skeleton.len()
    }

    /// Always false: a rig has at least its root.
    pub fn is_empty(&self) -> bool {
        self.skeleton.is_empty()
    }

    /// `None` for an unadapted rig, else the retarget method.
    pub fn retarget(&self) -> Option<Retarget> {
        self.retarget
    }

    /// Whether `Retarget::Auto` chose the method [`Rig::retarget`] gives.
    pub fn chosen_by_auto(&self) -> bool {
        self.chosen_by_auto
    }

    /// The fitted-joint mapping of an adapted rig.
    pub fn mapping(&self) -> Option<&JointMapping> {
        self.mapping.as_ref()
    }

    /// The root's travel scale: the legs' `s` (docs/math.md eq. (10a)), or `s` over every bone
    /// (eq. (10)) for a skeleton without two legs; 1 for an unadapted rig.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// `h`: the root's height above the lowest joint of the ASF rest pose, in ASF units.
    pub fn root_height(&self) -> f64 {
        self.root_height
    }

    /// The root's rest position (`P[0]` when adapted).
    pub fn rest_root(&self) -> DVec3 {
        self.rest_root
    }

    /// The FK rest pose (every local rotation identity, the root at [`Rig::rest_root`]). In
    /// seed mode its joints are the fitted joints; in absolute mode the ASF's directions with
    /// the fitted lengths.
    pub fn rest_pose(&self) -> &GlobalPose {
        &self.rest
    }

    /// The start point of every bone in the pose the mesh is bound to (the fitted joints for
    /// an adapted rig, the ASF rest pose otherwise).
    pub fn bind_starts(&self) -> &[DVec3] {
        &self.bind_starts
    }

    /// `A_k`, the rotation the seed method applied to bone `k` (identity when not adapted).
    pub fn adaptation_rotation(&self, bone: usize) -> DQuat {
        self.adaptation
            .get(bone)
            .copied()
            .unwrap_or(DQuat::IDENTITY)
    }

    /// The bone with the largest angle of `A_k` and that angle in radians, if any bone was
    /// adapted.
    pub fn largest_adaptation(&self) -> Option<(usize, f64)> {
        self.adaptation
            .iter()
            .enumerate()
            .map(|(k, a)| (k, quat_angle(*a)))
            .filter(|(_, angle)| *angle > 0.0)
            .max_by(|x, y| x.1.total_cmp(&y.1))
    }

    /// For each weight column `j` of Pinocchio's `attachment.out`, the bone ending at fitted
    /// joint `j + 1` (for an unadapted rig: bone `j + 1`).
    pub fn attachment_bones(&self) -> &[usize] {
        &self.attachment_bones
    }

    /// A pose buffer of the right size for [`Rig::pose`].
    pub fn new_pose(&self) -> GlobalPose {
        GlobalPose::with_len(self.len())
    }

    /// Forward kinematics (docs/math.md eq. (4)–(6)):
    /// `G_k = G_p C_k M_k C_k^T`, `start_k = end_p`, `end_k = start_k + G_k (length_k direction_k)`,
    /// with `G_root = M_root` and the root at `root.root_position(local.root_translation)`.
    /// Missing local rotations count as identity. No allocation when `out` has the right size.
    /// For a rig of another skeleton ([`Rig::cross`]) `local` is the source's local pose,
    /// docs/math.md §11.3 replaces eq. (4)–(6), and the feet are planted as
    /// [`Rig::plan_feet`] planned (§11.5).
    pub fn pose(&self, local: &LocalPose, root: &RootPlacement, out: &mut GlobalPose) {
        let root_position = root.root_position(local.root_translation);
        let Some(drive) = &self.cross else {
            return self.pose_with_root(local, root_position, out);
        };
        self.cross_pose(drive, local, root_position, out);
        if let (Some(legs), Some(plan)) = (&drive.legs, &drive.plan) {
            let joints = Joints {
                rotations: &mut out.rotations,
                starts: &mut out.starts,
                ends: &mut out.ends,
            };
            foot_ik::plant(&self.bones(), legs, plan, local.frame, root, joints);
        }
    }

    /// The per-bone data foot planting needs.
    pub(crate) fn bones(&self) -> Bones<'_> {
        Bones {
            parents: &self.parents,
            offsets: &self.offsets,
            bind_rotations: &self.bind_rotations,
        }
    }

    /// [`Rig::pose`] with an explicit root position.
    pub fn pose_with_root(&self, local: &LocalPose, root_position: DVec3, out: &mut GlobalPose) {
        let n = self.parents.len();
        out.resize(n);
        let per_bone = self
            .parents
            .iter()
            .zip(&self.axes)
            .zip(&self.axes_inverse)
            .zip(&self.offsets)
            .enumerate();
        for (k, (((parent, c), c_inverse), offset)) in per_bone {
            let m = local.rotations.get(k).copied().unwrap_or(DQuat::IDENTITY);
            let local_global = *c * m * *c_inverse;
            let (g, start) = match *parent {
                Some(p) => (out.rotations[p] * local_global, out.ends[p]),
                None => (local_global, root_position),
            };
            out.rotations[k] = g;
            out.starts[k] = start;
            out.ends[k] = start + g * *offset;
        }
    }

    /// The skinning matrix of every bone (docs/math.md eq. (7)):
    /// `S_k = T(start_k) G_k B_k T(-bind_start_k)`, with `B_k = A_k^T` in absolute mode and
    /// identity otherwise. Writes `min(out.len(), len())` matrices.
    pub fn skinning_matrices(&self, pose: &GlobalPose, out: &mut [DMat4]) {
        for (k, s) in out.iter_mut().enumerate().take(self.len()) {
            *s = self.skinning_matrix(pose, k);
        }
    }

    /// [`Rig::skinning_matrices`] converted to f32 for the GPU.
    pub fn skinning_matrices_f32(&self, pose: &GlobalPose, out: &mut [Mat4]) {
        for (k, s) in out.iter_mut().enumerate().take(self.len()) {
            *s = self.skinning_matrix(pose, k).as_mat4();
        }
    }

    /// The skinning matrices in the column order of Pinocchio's weights: `out[j]` is the
    /// matrix of [`Rig::attachment_bones`]`[j]`. Writes `min(out.len(), attachment_bones().len())`.
    pub fn attachment_palette(&self, pose: &GlobalPose, out: &mut [Mat4]) {
        for (s, &k) in out.iter_mut().zip(&self.attachment_bones) {
            *s = self.skinning_matrix(pose, k).as_mat4();
        }
    }

    /// `S_k` of one bone (identity for an index out of range).
    #[inline]
    pub fn skinning_matrix(&self, pose: &GlobalPose, k: usize) -> DMat4 {
        let (Some(g), Some(start), Some(bind), Some(bind_start)) = (
            pose.rotations.get(k),
            pose.starts.get(k),
            self.bind_rotations.get(k),
            self.bind_starts.get(k),
        ) else {
            return DMat4::IDENTITY;
        };
        let r = if self.bind_is_identity {
            *g
        } else {
            *g * *bind
        };
        let m = DMat3::from_quat(r);
        let t = *start - m * *bind_start;
        DMat4::from_cols(
            m.x_axis.extend(0.0),
            m.y_axis.extend(0.0),
            m.z_axis.extend(0.0),
            t.extend(1.0),
        )
    }

    /// The box around every joint over all frames of `motion` (for framing a camera).
    pub fn joint_bounds(&self, motion: &Motion, root: &RootPlacement) -> Bounds {
        self.robust_joint_bounds(motion, root).0
    }

    /// The box of every joint over the frames whose pose is not an outlier of the path, and
    /// the indices of the outlier frames (docs/formats.md, "Plausibility").
    ///
    /// Each frame's pose has a centre (the middle of its joint box). Per axis, the centres'
    /// 5th and 95th percentiles bound the bulk of the path; a frame whose centre lies further
    /// outside them than the path's spread plus two body sizes is an outlier: one bad root
    /// translation (1e4 in frame 21 of a walk) must not shrink the character in every frame.
    pub fn robust_joint_bounds(
        &self,
        motion: &Motion,
        root: &RootPlacement,
    ) -> (Bounds, Vec<usize>) {
        let mut local = motion.new_local_pose();
        let mut pose = self.new_pose();
        let mut frames = Vec::with_capacity(motion.len());
        for i in 0..motion.len() {
            motion.frame(i, &mut local);
            self.pose(&local, root, &mut pose);
            let mut frame = Bounds::EMPTY;
            for p in &pose.ends {
                frame.include(*p);
            }
            frames.push(frame);
        }
        let outliers = path_outliers(&frames);
        let mut bounds = Bounds::EMPTY;
        for (i, frame) in frames.iter().enumerate() {
            if outliers.binary_search(&i).is_err() {
                bounds.include(frame.min);
                bounds.include(frame.max);
            }
        }
        (bounds, outliers)
    }
}

/// The frames (sorted indices) whose box centre is an outlier of the path the centres make;
/// see [`Rig::robust_joint_bounds`].
fn path_outliers(frames: &[Bounds]) -> Vec<usize> {
    let usable: Vec<&Bounds> = frames.iter().filter(|b| !b.is_empty()).collect();
    if usable.len() < 3 {
        return Vec::new();
    }
    let percentile = |values: &mut Vec<f64>, q: f64| {
        values.sort_by(f64::total_cmp);
        values[((values.len() - 1) as f64 * q).round() as usize]
    };
    let mut sizes: Vec<f64> = usable.iter().map(|b| b.size().length()).collect();
    let body = percentile(&mut sizes, 0.5);
    let mut low = DVec3::ZERO;
    let mut high = DVec3::ZERO;
    for axis in 0..3 {
        let mut centres: Vec<f64> = usable.iter().map(|b| b.centre()[axis]).collect();
        let (q05, q95) = (
            percentile(&mut centres, 0.05),
            percentile(&mut centres, 0.95),
        );
        let margin = (q95 - q05) + 2.0 * body;
        low[axis] = q05 - margin;
        high[axis] = q95 + margin;
    }
    frames
        .iter()
        .enumerate()
        .filter(|(_, b)| {
            let c = b.centre();
            !b.is_empty() && (c.cmplt(low).any() || c.cmpgt(high).any())
        })
        .map(|(i, _)| i)
        .collect()
}

/// The rotation angle of a unit quaternion in [0, pi].
pub fn quat_angle(q: DQuat) -> f64 {
    2.0 * q.xyz().length().atan2(q.w.abs())
}

/// The source segment a target bone follows: from the end of source bone `from` (an ancestor)
/// to the end of source bone `to`.
#[derive(Clone, Debug)]
pub(crate) struct Chord {
    pub from: usize,
    pub to: usize,
    /// The chord's unit direction in the source rest pose.
    pub rest: DVec3,
    /// `A_j`: turns the target bone's rest direction onto `rest`.
    pub align: DQuat,
}

/// What [`Rig::pose`] needs for a rig of another skeleton.
#[derive(Clone, Debug)]
pub(crate) struct CrossDrive {
    /// The clip's skeleton, unadapted: its FK gives the source rotations and chords.
    pub source: Rig,
    /// Per target joint j > 0, the chord bone j follows (`None`: it follows its parent).
    pub chords: Vec<Option<Chord>>,
    /// The correspondence as `--print-joint-map` writes it.
    pub table: String,
    /// The target's leg length, for the foot report.
    pub leg_length: f64,
    /// The IK chains of the legs, for planting the feet (`None`: the target has no ankle two
    /// joints below a hip on both sides, or no source ankle for one).
    pub legs: Option<[foot_ik::Leg; 2]>,
    /// The clip's foot contacts, once [`Rig::plan_feet`] has run.
    pub plan: Option<foot_ik::FootPlan>,
}

impl Rig {
    /// For a rig of another skeleton, per target joint the source joint its bone's chord ends
    /// at (`None` for bones that follow their parent); `None` for other rigs.
    pub fn cross_chords(&self) -> Option<Vec<Option<(usize, usize)>>> {
        self.cross.as_ref().map(|c| {
            c.chords
                .iter()
                .map(|chord| chord.as_ref().map(|c| (c.from, c.to)))
                .collect()
        })
    }

    /// For a rig of another skeleton: the correspondence table (the `--print-joint-map`
    /// format).
    pub fn cross_table(&self) -> Option<&str> {
        self.cross.as_ref().map(|c| c.table.as_str())
    }

    /// [`Rig::pose`] of a rig of another skeleton: `local` is the source's local pose.
    pub(crate) fn cross_pose(
        &self,
        drive: &CrossDrive,
        local: &LocalPose,
        root_position: DVec3,
        out: &mut GlobalPose,
    ) {
        let mut source = out
            .source
            .take()
            .unwrap_or_else(|| Box::new(drive.source.new_pose()));
        drive
            .source
            .pose_with_root(local, drive.source.rest_root(), &mut source);
        let n = self.parents.len();
        out.resize(n);
        for k in 0..n {
            let (q, start) = match self.parents[k] {
                None => (source.rotations[0], root_position),
                Some(p) => {
                    let q = match drive.chords.get(k).and_then(Option::as_ref) {
                        Some(c) => {
                            let g = source.rotations[c.to];
                            let now = source.ends[c.to] - source.ends[c.from];
                            let turned = g * c.rest;
                            match now.try_normalize() {
                                Some(now) => DQuat::from_rotation_arc(turned, now) * g * c.align,
                                None => g * c.align,
                            }
                        }
                        None => out.rotations[p],
                    };
                    (q, out.ends[p])
                }
            };
            out.rotations[k] = q;
            out.starts[k] = start;
            out.ends[k] = start + q * self.offsets[k];
        }
        out.source = Some(source);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::retarget::RootMotion;
    use crate::rig::testing::{Spec, asf, small_humanoid};
    use std::f64::consts::FRAC_PI_2;

    fn chain(axis_degrees: [f64; 3]) -> Rig {
        let asf = asf(&[
            Spec::bone("a", "root", [1.0, 0.0, 0.0])
                .length(2.0)
                .axis(axis_degrees),
            Spec::bone("b", "a", [1.0, 0.0, 0.0]),
        ]);
        Rig::unadapted(&Skeleton::from_asf(&asf).unwrap())
    }

    fn at_origin(rig: &Rig) -> RootPlacement {
        RootPlacement::with_first_root(rig, DVec3::ZERO, RootMotion::Full)
    }

    #[test]
    fn turning_a_bone_carries_its_children() {
        // a along +x (2), b along +x (1); a turns 90° about z: a ends at (0, 2, 0), b at (0, 3, 0).
        let rig = chain([0.0; 3]);
        let mut local = LocalPose::rest(rig.len());
        local.rotations[1] = DQuat::from_rotation_z(FRAC_PI_2);
        let mut pose = rig.new_pose();
        rig.pose(&local, &at_origin(&rig), &mut pose);
        assert!((pose.ends[1] - DVec3::new(0.0, 2.0, 0.0)).length() < 1e-12);
        assert!((pose.starts[2] - pose.ends[1]).length() < 1e-12);
        assert!((pose.ends[2] - DVec3::new(0.0, 3.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn local_rotations_turn_about_the_bone_axis_frame() {
        // C = Rz(90°): the bone's local x axis is the global y axis. M = Rx(90°) is therefore a
        // quarter turn about global y, which takes +x to -z: a ends at (0, 0, -2).
        let rig = chain([0.0, 0.0, 90.0]);
        let mut local = LocalPose::rest(rig.len());
        local.rotations[1] = DQuat::from_rotation_x(FRAC_PI_2);
        let mut pose = rig.new_pose();
        rig.pose(&local, &at_origin(&rig), &mut pose);
        assert!(
            (pose.ends[1] - DVec3::new(0.0, 0.0, -2.0)).length() < 1e-12,
            "{:?}",
            pose.ends[1]
        );
    }

    #[test]
    fn root_translation_moves_every_joint() {
        let rig = chain([0.0; 3]);
        let mut local = LocalPose::rest(rig.len());
        local.root_translation = DVec3::new(1.0, 2.0, 3.0);
        let mut pose = rig.new_pose();
        rig.pose(&local, &at_origin(&rig), &mut pose);
        assert!((pose.ends[2] - DVec3::new(4.0, 2.0, 3.0)).length() < 1e-12);
    }

    fn arbitrary_local(rig: &Rig) -> LocalPose {
        let mut local = LocalPose::rest(rig.len());
        for (k, q) in local.rotations.iter_mut().enumerate() {
            let k = k as f64;
            *q = DQuat::from_euler(glam::EulerRot::ZYX, 0.3 * k, -0.2 * k + 0.1, 0.7 - 0.05 * k);
        }
        local.root_translation = DVec3::new(0.5, -1.0, 2.0);
        local
    }

    #[test]
    fn skinning_matrices_carry_rest_bones_onto_posed_bones() {
        // S_k maps the bone's rest segment onto its posed segment (docs/math.md eq. (7)).
        let rig = Rig::unadapted(&Skeleton::from_asf(&small_humanoid()).unwrap());
        let mut pose = rig.new_pose();
        rig.pose(&arbitrary_local(&rig), &at_origin(&rig), &mut pose);
        let mut matrices = vec![DMat4::ZERO; rig.len()];
        rig.skinning_matrices(&pose, &mut matrices);
        let rest = rig.rest_pose();
        for (k, s) in matrices.iter().enumerate() {
            assert!((s.transform_point3(rest.starts[k]) - pose.starts[k]).length() < 1e-12);
            assert!((s.transform_point3(rest.ends[k]) - pose.ends[k]).length() < 1e-12);
        }
    }

    #[test]
    fn rest_pose_skinning_matrices_are_identity() {
        let rig = Rig::unadapted(&Skeleton::from_asf(&small_humanoid()).unwrap());
        let mut matrices = vec![DMat4::ZERO; rig.len()];
        rig.skinning_matrices(rig.rest_pose(), &mut matrices);
        for s in matrices {
            assert!(s.abs_diff_eq(DMat4::IDENTITY, 1e-12), "{s:?}");
        }
    }

    #[test]
    fn posing_again_reuses_the_buffers() {
        let rig = Rig::unadapted(&Skeleton::from_asf(&small_humanoid()).unwrap());
        let mut pose = rig.new_pose();
        let pointers = (
            pose.rotations.as_ptr(),
            pose.starts.as_ptr(),
            pose.ends.as_ptr(),
        );
        rig.pose(&arbitrary_local(&rig), &at_origin(&rig), &mut pose);
        assert_eq!(
            pointers,
            (
                pose.rotations.as_ptr(),
                pose.starts.as_ptr(),
                pose.ends.as_ptr()
            )
        );
    }

    #[test]
    fn unadapted_attachment_columns_are_bones_one_to_n() {
        let rig = Rig::unadapted(&Skeleton::from_asf(&small_humanoid()).unwrap());
        assert_eq!(rig.attachment_bones(), &[1, 2, 3, 4, 5, 6, 7, 8, 9, 10]);
    }
}
