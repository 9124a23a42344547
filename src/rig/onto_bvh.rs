//! A clip retargeted onto the skeleton of a BVH (docs/math.md §11.8): the output is a BVH with
//! the target's hierarchy, names, offsets and channels whose frames carry the clip.
//!
//! The target's rest pose is its OFFSET pose (every rotation channel 0). It is read as an ASF
//! skeleton ([`acclaim_skeleton`]): BVH joint `j` becomes the bone from `j` to its first child
//! (or its End Site), turned by `j`'s global rotation, and every other child hangs from a
//! connector bone that turns with `j`. [`Rig::cross`] drives that skeleton across skeletons
//! (§11.3), and each BVH joint takes the global rotation of the first of its segments (its
//! bone, then its connectors) that follows a source chord, so that the segment from the joint
//! to that child points along the chord; a joint none of whose segments does keeps its rest
//! rotation relative to its parent (`R_j = I`). The root turns with the source's
//! root and stands at `s r(t)` (§11.8).

use std::path::Path;

use glam::{DQuat, DVec3, EulerRot};

use crate::formats::bvh::{Bvh, Channel};
use crate::formats::error::Warning;
use crate::rig::RigError;
use crate::rig::bvh::acclaim_skeleton;
use crate::rig::correspondence::{Correspondence, JointTree};
use crate::rig::fk::Rig;
use crate::rig::motion::Motion;
use crate::rig::retarget::{RootMotion, RootPlacement};
use crate::rig::skeleton::Skeleton;

/// What a BVH joint's rotation follows: the source chord from the end of source bone `from` to
/// the end of source bone `to`, along the segment from the joint to `child` (a BVH joint) or,
/// for `None`, to the joint's End Site.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Follow {
    pub from: usize,
    pub to: usize,
    pub child: Option<usize>,
}

/// The retargeted clip and how it was made.
#[derive(Clone, Debug)]
pub struct OntoBvh {
    /// The target's hierarchy with one frame per source frame.
    pub bvh: Bvh,
    /// The joint correspondence in the `--print-joint-map` format (docs/math.md §11.2), over
    /// the target's joints as its ASF reading names them (connectors `PARENT-CHILD` included).
    pub table: String,
    /// Per BVH joint, the chord its rotation follows (`None`: the root, or a joint that keeps
    /// its rest rotation relative to its parent).
    pub follows: Vec<Option<Follow>>,
    /// `s`, the legs' length ratio the root's travel is scaled by (§11.4).
    pub scale: f64,
    /// What the target's channels cannot carry.
    pub warnings: Vec<Warning>,
}

/// The Euler order of a joint's rotation channels, `None` for a joint without any.
fn euler_order(
    channels: &[Channel],
    path: &Path,
    line: usize,
    name: &str,
) -> Result<Option<EulerRot>, RigError> {
    let axes: Vec<usize> = channels
        .iter()
        .filter(|c| c.is_rotation())
        .map(|c| c.axis())
        .collect();
    Ok(Some(match axes[..] {
        [] => return Ok(None),
        [0, 1, 2] => EulerRot::XYZ,
        [0, 2, 1] => EulerRot::XZY,
        [1, 0, 2] => EulerRot::YXZ,
        [1, 2, 0] => EulerRot::YZX,
        [2, 0, 1] => EulerRot::ZXY,
        [2, 1, 0] => EulerRot::ZYX,
        _ => {
            return Err(RigError::TargetChannels {
                path: path.to_path_buf(),
                line,
                detail: format!(
                    "joint `{name}` has the rotation channels {}: expected none or one about each axis (three), to carry any rotation",
                    channels
                        .iter()
                        .filter(|c| c.is_rotation())
                        .map(|c| c.name())
                        .collect::<Vec<_>>()
                        .join(" ")
                ),
            });
        }
    }))
}

/// The Euler angles (degrees) of `r` in `order` nearest `previous`, so that a joint that turns
/// smoothly has smooth channels: of the two triples every rotation has, `(a, b, c)` and
/// `(a + 180, 180 - b, c + 180)`, each angle moved by whole turns to the previous frame's, the
/// one nearer it (the first frame takes `b` within ±90°).
fn continuous_euler(r: DQuat, order: EulerRot, previous: Option<[f64; 3]>) -> [f64; 3] {
    let (a, b, c) = r.to_euler(order);
    let first = [a.to_degrees(), b.to_degrees(), c.to_degrees()];
    let Some(previous) = previous else {
        return first;
    };
    let near = |angles: [f64; 3]| {
        let mut out = angles;
        for (v, p) in out.iter_mut().zip(previous) {
            *v += 360.0 * ((p - *v) / 360.0).round();
        }
        out
    };
    let distance = |angles: &[f64; 3]| -> f64 {
        angles
            .iter()
            .zip(previous)
            .map(|(v, p)| (v - p).abs())
            .sum()
    };
    let one = near(first);
    let other = near([first[0] + 180.0, 180.0 - first[1], first[2] + 180.0]);
    if distance(&other) < distance(&one) {
        other
    } else {
        one
    }
}

/// The BVH target read as an ASF skeleton (module docs), with the maps between its joints and
/// the skeleton's bones.
struct TargetSkeleton {
    /// The target's OFFSET pose as an ASF skeleton ([`acclaim_skeleton`]).
    skeleton: Skeleton,
    /// Per BVH joint, its bone in `skeleton`.
    bone_of: Vec<usize>,
    /// Per bone of `skeleton`, the BVH joint it is (`None`: a connector).
    joint_of: Vec<Option<usize>>,
    /// `skeleton` as the correspondence sees it, zero-length bones' names swapped with their
    /// first connector with a length.
    tree: JointTree,
}

/// What a driven BVH joint's rotation takes: the bone of the target skeleton whose global
/// rotation it follows, and the turn from the joint's segment onto that bone (§11.8).
type Driver = (usize, DQuat);

/// Reads `target` as an ASF skeleton, maps its joints to bones and back, and names the tree
/// the correspondence matches (a twist helper's zero-length bone gives its name away).
fn target_skeleton(target: &Bvh) -> Result<TargetSkeleton, RigError> {
    let (asf, asf_bone_of) = acclaim_skeleton(target, None);
    let skeleton = Skeleton::from_asf(&asf)?;
    // Per BVH joint its bone in `skeleton`, and per bone the BVH joint it is (None: a connector).
    let mut bone_of = vec![0; target.joints.len()];
    let mut joint_of = vec![None; skeleton.len()];
    joint_of[0] = Some(0);
    for (j, a) in asf_bone_of.iter().enumerate() {
        if let Some(k) = a.and_then(|a| skeleton.bones.iter().position(|b| b.asf_index == Some(a)))
        {
            bone_of[j] = k;
            joint_of[k] = Some(j);
        }
    }
    let mut tree = JointTree::from_skeleton(&skeleton);
    // A joint whose first child sits on it (a twist helper listed first) has a bone of no
    // length. Its name tells where the segment from the joint runs (`LeftForeArm`: to the
    // wrist), and that is its first connector with a length: the two swap names.
    for &k in bone_of.iter().skip(1) {
        if skeleton.bones[k].length > 0.0 {
            continue;
        }
        let connector = skeleton.bones[k]
            .children
            .iter()
            .copied()
            .find(|&c| joint_of[c].is_none() && skeleton.bones[c].length > 0.0);
        if let Some(c) = connector {
            tree.names.swap(k, c);
        }
    }
    Ok(TargetSkeleton {
        skeleton,
        bone_of,
        joint_of,
        tree,
    })
}

/// Per BVH joint, the first of its segments (its bone, then its connectors) that follows a
/// source chord (`chords`, per bone of the target skeleton): the bone whose pose the joint
/// takes with the turn from the joint's segment onto it, and the chord it follows (`None`
/// for the root and for a joint none of whose segments follows one).
fn drivers(
    target: &Bvh,
    shape: &TargetSkeleton,
    chords: &[Option<(usize, usize)>],
) -> (Vec<Option<Driver>>, Vec<Option<Follow>>) {
    let TargetSkeleton {
        skeleton,
        bone_of,
        joint_of,
        ..
    } = shape;
    // Per BVH joint, the segment (a bone of `skeleton`) whose chord sets its rotation, and the
    // turn from the joint's segment to that bone's rest direction: the identity for its own
    // bone; a connector starts at the end of the joint's bone, not at the joint, so the
    // segment from the joint to that child is turned onto the connector first (§11.8).
    let mut follows = vec![None; target.joints.len()];
    let mut driver = vec![None; target.joints.len()];
    for (j, joint) in target.joints.iter().enumerate().skip(1) {
        let k = bone_of[j];
        let principal = (k, joint.children.first().copied(), DQuat::IDENTITY);
        let connectors = skeleton.bones[k].children.iter().filter_map(|&c| {
            if joint_of[c].is_some() {
                return None;
            }
            let g = skeleton.bones[c]
                .children
                .first()
                .and_then(|&g| joint_of[g])?;
            let segment = target.joints[g].offset.try_normalize()?;
            let connector = skeleton.bones[c].offset().try_normalize()?;
            Some((c, Some(g), DQuat::from_rotation_arc(segment, connector)))
        });
        let found = std::iter::once(principal)
            .chain(connectors)
            .find_map(|(bone, child, turn)| {
                let (from, to) = chords.get(bone).copied().flatten()?;
                Some(((bone, turn), Follow { from, to, child }))
            });
        if let Some((bone, follow)) = found {
            driver[j] = Some(bone);
            follows[j] = Some(follow);
        }
    }
    (driver, follows)
}

/// What the target's channels cannot carry, as warnings on its lines: a driven joint without
/// rotation channels loses its driver (`driver`, `follows`) and keeps its rest rotation; a
/// root without position or rotation channels loses the clip's travel or turn.
fn channel_warnings(
    target: &Bvh,
    orders: &[Option<EulerRot>],
    driver: &mut [Option<Driver>],
    follows: &mut [Option<Follow>],
) -> Vec<Warning> {
    let mut warnings = Vec::new();
    for (j, joint) in target.joints.iter().enumerate() {
        if orders[j].is_none() && driver[j].is_some() {
            warnings.push(Warning::at(
                &target.path,
                joint.line,
                format!(
                    "joint `{}` has no rotation channels: it keeps its rest rotation relative to its parent instead of following the clip",
                    joint.name
                ),
            ));
            driver[j] = None;
            follows[j] = None;
        }
    }
    let root_joint = &target.joints[0];
    if !root_joint.channels.iter().any(|c| !c.is_rotation()) {
        warnings.push(Warning::at(
            &target.path,
            root_joint.line,
            "the root has no position channels: the clip's travel is lost".to_string(),
        ));
    }
    if orders[0].is_none() {
        warnings.push(Warning::at(
            &target.path,
            root_joint.line,
            "the root has no rotation channels: the body does not turn with the clip's root"
                .to_string(),
        ));
    }
    warnings
}

/// The channel values of every frame of `motion` posed by `rig` on `target`'s joints. A
/// joint's global rotation is its driver bone's (`driver`) times the segment's turn, the
/// root's (with rotation channels) the source root's, any other's its parent's; its angles
/// are read in its Euler order (`orders`) nearest the previous frame's. The root's position
/// channels carry `s r(t)`, every other joint's its offset.
fn frame_values(
    source: &Skeleton,
    motion: &Motion,
    target: &Bvh,
    rig: &Rig,
    orders: &[Option<EulerRot>],
    driver: &[Option<Driver>],
) -> Vec<f64> {
    // The capture's origin and floor stay the output's: p_root = s r(t).
    let placement = RootPlacement {
        origin: DVec3::ZERO,
        scale: rig.scale(),
        reference: DVec3::ZERO,
        asf_position: source.root_position,
        mode: RootMotion::Full,
    };
    let mut local = motion.new_local_pose();
    let mut pose = rig.new_pose();
    let mut globals = vec![DQuat::IDENTITY; target.joints.len()];
    let mut previous = vec![[0.0; 3]; target.joints.len()];
    let mut values = Vec::with_capacity(motion.len() * target.channel_count);
    for i in 0..motion.len() {
        motion.frame(i, &mut local);
        rig.pose(&local, &placement, &mut pose);
        let root = placement.root_position(local.root_translation);
        for (j, joint) in target.joints.iter().enumerate() {
            let parent = joint.parent.map_or(DQuat::IDENTITY, |p| globals[p]);
            globals[j] = match (joint.parent, driver[j]) {
                (None, _) if orders[0].is_some() => pose.rotations[0],
                (Some(_), Some((bone, turn))) => pose.rotations[bone] * turn,
                _ => parent,
            };
            let r = (parent.conjugate() * globals[j]).normalize();
            let angles = orders[j].map_or([0.0; 3], |order| {
                continuous_euler(r, order, (i > 0).then_some(previous[j]))
            });
            previous[j] = angles;
            let mut next_angle = angles.iter();
            for channel in &joint.channels {
                values.push(match channel {
                    c if c.is_rotation() => next_angle.next().copied().unwrap_or(0.0),
                    c if joint.parent.is_none() => root[c.axis()],
                    c => joint.offset[c.axis()],
                });
            }
        }
    }
    values
}

/// `motion` of `source` retargeted onto the skeleton of `target` (module docs), `frame_time`
/// seconds a frame, the correspondence inferred and overridden by a `--joint-map` file (`map`:
/// its text and path). `out` names the result.
pub fn onto_bvh(
    source: &Skeleton,
    motion: &Motion,
    target: &Bvh,
    map: Option<(&str, &Path)>,
    frame_time: f64,
    out: &Path,
) -> Result<OntoBvh, RigError> {
    let orders = target
        .joints
        .iter()
        .map(|j| euler_order(&j.channels, &target.path, j.line, &j.name))
        .collect::<Result<Vec<_>, _>>()?;
    let shape = target_skeleton(target)?;
    let tree = &shape.tree;
    let source_tree = JointTree::from_skeleton(source);
    let correspondence = Correspondence::infer_with_map(tree, &source_tree, &target.path, map)?;
    let rig = Rig::cross(source, &tree.to_fitted(&target.path), tree, &correspondence)?;
    let chords = rig.cross_chords().unwrap_or_default();
    let (mut driver, mut follows) = drivers(target, &shape, &chords);
    let warnings = channel_warnings(target, &orders, &mut driver, &mut follows);
    let values = frame_values(source, motion, target, &rig, &orders, &driver);
    let bvh = Bvh {
        path: out.to_path_buf(),
        joints: target.joints.clone(),
        frame_time,
        channel_count: target.channel_count,
        values,
        frame_lines: (0..motion.len()).map(|i| i + 1).collect(),
        warnings: Vec::new(),
    };
    let table = rig.cross_table().unwrap_or_default().to_string();
    Ok(OntoBvh {
        bvh,
        table,
        follows,
        scale: rig.scale(),
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::bvh::write_bvh;
    use crate::rig::motion::FrameRange;
    use crate::rig::testing::small_humanoid;

    /// The rotation a BVH reader composes from a joint's channels in listed order.
    fn composed(channels: &[Channel], values: &[f64]) -> DQuat {
        channels
            .iter()
            .zip(values)
            .fold(DQuat::IDENTITY, |r, (c, v)| match c {
                Channel::Xrotation => r * DQuat::from_rotation_x(v.to_radians()),
                Channel::Yrotation => r * DQuat::from_rotation_y(v.to_radians()),
                Channel::Zrotation => r * DQuat::from_rotation_z(v.to_radians()),
                _ => r,
            })
    }

    /// The six orders of three rotation channels, with the Euler order each reads as.
    fn every_order() -> Vec<([Channel; 3], EulerRot)> {
        use Channel::{Xrotation as X, Yrotation as Y, Zrotation as Z};
        let orders = [
            [X, Y, Z],
            [X, Z, Y],
            [Y, X, Z],
            [Y, Z, X],
            [Z, X, Y],
            [Z, Y, X],
        ];
        orders
            .into_iter()
            .map(|c| {
                (
                    c,
                    euler_order(&c, Path::new("t.bvh"), 1, "j")
                        .unwrap()
                        .unwrap(),
                )
            })
            .collect()
    }

    #[test]
    fn every_order_of_three_rotation_channels_reads_back_the_rotation() {
        let r = DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 1.1);
        for (channels, order) in every_order() {
            let (a, b, c) = r.to_euler(order);
            let [a, b, c] = [a.to_degrees(), b.to_degrees(), c.to_degrees()];
            let back = composed(&channels, &[a, b, c]);
            assert!(
                back.dot(r).abs() > 1.0 - 1e-12,
                "{channels:?}: {back} vs {r}"
            );
            // The other triple of the same rotation (continuous_euler's choice).
            let other = composed(&channels, &[a + 180.0, 180.0 - b, c + 180.0]);
            assert!(
                other.dot(r).abs() > 1.0 - 1e-12,
                "{channels:?}: {other} vs {r}"
            );
        }
    }

    #[test]
    fn the_channels_of_a_smooth_turn_are_smooth() {
        for (channels, order) in every_order() {
            // Two full turns about a tilted axis: through ±180° and through the middle angle's
            // ±90° of every order.
            let axis = DVec3::new(0.2, 0.9, -0.4).normalize();
            let mut previous = None;
            for step in 0..=720 {
                let r = DQuat::from_axis_angle(axis, (step as f64).to_radians() * 2.0)
                    * DQuat::from_rotation_x(0.3);
                let angles = continuous_euler(r, order, previous);
                let back = composed(&channels, &angles);
                assert!(back.dot(r).abs() > 1.0 - 1e-12, "{channels:?} step {step}");
                if let Some(p) = previous {
                    let jump = (0..3).map(|k| (angles[k] - p[k]).abs()).fold(0.0, f64::max);
                    assert!(jump < 20.0, "{channels:?} step {step}: {p:?} to {angles:?}");
                }
                previous = Some(angles);
            }
        }
    }

    #[test]
    fn two_rotation_channels_are_an_error_naming_the_line() {
        let channels = [Channel::Zrotation, Channel::Xrotation];
        let e = euler_order(&channels, Path::new("t.bvh"), 7, "Knee").unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("t.bvh:7: joint `Knee`"), "{text}");
        assert!(text.contains("Zrotation Xrotation"), "{text}");
    }

    /// The small humanoid's own skeleton written as a BVH is a target that needs no turn: its
    /// rest pose is the source's, so every output frame turns each joint as the source does.
    #[test]
    fn the_source_onto_its_own_bvh_keeps_every_rotation() {
        let skeleton = Skeleton::from_asf(&small_humanoid()).unwrap();
        let n = skeleton.len();
        let rotations: Vec<DQuat> = (0..2 * n)
            .map(|i| DQuat::from_euler(EulerRot::XYZ, 0.1 * i as f64, -0.2, 0.05 * i as f64))
            .collect();
        let motion = Motion::from_parts(
            "m.amc".into(),
            n,
            vec![1, 2],
            vec![DVec3::ZERO, DVec3::new(1.0, 0.5, -2.0)],
            rotations,
        )
        .unwrap();
        let own = crate::rig::bvh::bvh_from_motion(&skeleton, &motion, 0.01, Path::new("t.bvh"));
        let own = Bvh::parse(&write_bvh(&own), Path::new("t.bvh")).unwrap();
        let made = onto_bvh(&skeleton, &motion, &own, None, 0.01, Path::new("o.bvh")).unwrap();
        assert_eq!(made.bvh.frame_count(), 2);
        assert!((made.scale - 1.0).abs() < 1e-12, "{}", made.scale);
        // Every joint with a child of non-zero offset follows its own bone's chord, so its
        // rotation is the source's; the others keep the parent's. Compare the global rotations
        // of the joints that follow (a chord of one bone: Q = G_b exactly, eq. of §11.3).
        let motion_back = {
            let (asf, amc) = crate::rig::bvh::acclaim_from_bvh(&made.bvh, Some(1.0));
            let back = Skeleton::from_asf(&asf).unwrap();
            (
                back.clone(),
                Motion::from_amc(&back, &amc, FrameRange::ALL).unwrap(),
            )
        };
        let (back, back_motion) = motion_back;
        let rig = Rig::unadapted(&skeleton);
        let back_rig = Rig::unadapted(&back);
        let (mut local, mut back_local) = (motion.new_local_pose(), back_motion.new_local_pose());
        let (mut pose, mut back_pose) = (rig.new_pose(), back_rig.new_pose());
        for i in 0..2 {
            motion.frame(i, &mut local);
            back_motion.frame(i, &mut back_local);
            rig.pose_with_root(
                &local,
                skeleton.root_position + local.root_translation,
                &mut pose,
            );
            back_rig.pose_with_root(
                &back_local,
                back.root_position + back_local.root_translation,
                &mut back_pose,
            );
            for (j, follow) in made.follows.iter().enumerate() {
                let Some(follow) = follow else { continue };
                let k = back.bone_index(&made.bvh.joints[j].name).unwrap();
                let angle = crate::rig::fk::quat_angle(
                    back_pose.rotations[k] * pose.rotations[follow.to].conjugate(),
                );
                assert!(angle < 1e-9, "frame {i}, joint {j}: {angle}");
            }
            assert!((back_pose.ends[0] - pose.ends[0]).length() < 1e-9);
        }
        assert!(made.follows.iter().filter(|f| f.is_some()).count() >= 8);
    }
}
