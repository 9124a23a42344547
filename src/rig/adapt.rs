//! Adapting the ASF skeleton to a Pinocchio-fitted skeleton, and placing the root in mesh
//! space (docs/math.md §4 and §6).

use glam::{DQuat, DVec3};

use crate::formats::pinocchio::FittedSkeleton;
use crate::rig::RigError;
use crate::rig::correspondence::{Chain, JointTree};
use crate::rig::fk::Rig;
use crate::rig::mapping::{
    JointMapping, ZERO_LENGTH_FRACTION, check_fitted, fitted_bone, fitted_size,
};
use crate::rig::motion::Motion;
use crate::rig::retarget::{AUTO_SEED_MAX_DEGREES, Retarget, RootMotion, RootPlacement};
use crate::rig::skeleton::Skeleton;

/// A unit direction and whether the vector had one (zero-length vectors do not).
fn unit(v: DVec3) -> Option<DVec3> {
    let length = v.length();
    (length > 0.0 && length.is_finite()).then(|| v / length)
}

/// The fitted joint at the end of `bone`, if it was not dropped.
fn joint_of(mapping: &JointMapping, bone: usize) -> Option<usize> {
    mapping.joint_of_bone.get(bone).copied().flatten()
}

/// s (docs/math.md eq. (10)): fitted over ASF length, summed over the bones `counts` admits
/// with a non-zero length on both sides; `None` when none has.
fn summed_scale(
    skeleton: &Skeleton,
    fitted: &FittedSkeleton,
    mapping: &JointMapping,
    zero: f64,
    counts: impl Fn(usize) -> bool,
) -> Option<f64> {
    let mut fitted_sum = 0.0;
    let mut asf_sum = 0.0;
    for (k, bone) in skeleton.bones.iter().enumerate().skip(1) {
        if !counts(k) {
            continue;
        }
        if let Some(j) = joint_of(mapping, k) {
            let v = fitted_bone(fitted, j);
            if v.length() > zero && bone.length > 0.0 && unit(bone.direction).is_some() {
                fitted_sum += v.length();
                asf_sum += bone.length;
            }
        }
    }
    (asf_sum > 0.0).then(|| fitted_sum / asf_sum)
}

/// s over every bone (eq. (10)): the factor for the bones the fit dropped.
fn fitted_scale(
    skeleton: &Skeleton,
    fitted: &FittedSkeleton,
    mapping: &JointMapping,
    zero: f64,
) -> Result<f64, RigError> {
    summed_scale(skeleton, fitted, mapping, zero, |_| true).ok_or_else(|| RigError::NoScale {
        path: fitted.path.clone(),
    })
}

/// The root's travel scale (docs/math.md eq. (10a)): eq. (10) over the bones of the two leg
/// chains alone, since the legs carry the root over the floor; `all` (eq. (10)) for a
/// skeleton without two legs. A source whose upper body is segmented otherwise (a BVH without
/// the thorax's length) or whose arms are longer then travels as far on the same legs.
fn travel_scale(
    skeleton: &Skeleton,
    fitted: &FittedSkeleton,
    mapping: &JointMapping,
    zero: f64,
    all: f64,
) -> f64 {
    let mut in_leg = vec![false; skeleton.len()];
    let chains = JointTree::from_skeleton(skeleton).chains();
    let legs: Vec<&Vec<usize>> = chains
        .iter()
        .filter(|(c, _)| matches!(c, Chain::LeftLeg | Chain::RightLeg))
        .map(|(_, joints)| joints)
        .collect();
    if legs.len() != 2 {
        return all;
    }
    for &k in legs.into_iter().flatten() {
        if let Some(slot) = in_leg.get_mut(k) {
            *slot = true;
        }
    }
    summed_scale(skeleton, fitted, mapping, zero, |k| in_leg[k]).unwrap_or(all)
}

/// The skeleton adapted both ways, and each bone's turn `A_k`.
struct Adapted {
    seed: Skeleton,
    absolute: Skeleton,
    adaptation: Vec<DQuat>,
}

/// Each bone's new length, and for seed its new direction and axis (see [`Rig::adapt`]).
fn adapt_bones(
    skeleton: &Skeleton,
    fitted: &FittedSkeleton,
    mapping: &JointMapping,
    zero: f64,
    scale: f64,
) -> Result<Adapted, RigError> {
    let mut seed = skeleton.clone();
    let mut absolute = skeleton.clone();
    let mut adaptation = vec![DQuat::IDENTITY; skeleton.len()];
    for (k, bone) in skeleton.bones.iter().enumerate().skip(1) {
        let Some(j) = joint_of(mapping, k) else {
            // Dropped at export: keep direction and axis, follow the parent, scale by s.
            seed.bones[k].length = bone.length * scale;
            absolute.bones[k].length = bone.length * scale;
            continue;
        };
        let parent_bone = bone.parent.unwrap_or(0);
        if joint_of(mapping, parent_bone).is_none() {
            return Err(RigError::DroppedMidChain {
                bone: bone.name.clone(),
                parent: skeleton.bones[parent_bone].name.clone(),
                joint: j,
            });
        }
        let v = fitted_bone(fitted, j);
        let length = v.length();
        seed.bones[k].length = length;
        absolute.bones[k].length = length;
        if length <= zero {
            seed.bones[k].length = 0.0;
            absolute.bones[k].length = 0.0;
            continue;
        }
        let d_new = v / length;
        match skeleton.chain_direction(k) {
            None => {
                seed.bones[k].direction = d_new;
                absolute.bones[k].direction = d_new;
            }
            Some(d_old) => {
                // glam handles the antiparallel case with an axis perpendicular to d_old.
                let a = DQuat::from_rotation_arc(d_old, d_new);
                adaptation[k] = a;
                seed.bones[k].axis = (a * bone.axis).normalize();
                seed.bones[k].direction = d_new;
                absolute.bones[k].direction = d_old;
            }
        }
    }
    Ok(Adapted {
        seed,
        absolute,
        adaptation,
    })
}

/// Auto (docs/math.md §4.4): seed while every turn is small, absolute otherwise.
fn resolve_auto(retarget: Retarget, adaptation: &[DQuat]) -> Retarget {
    let largest_turn = adaptation
        .iter()
        .map(|a| crate::rig::fk::quat_angle(*a))
        .fold(0.0, f64::max);
    match retarget {
        Retarget::Auto if largest_turn.to_degrees() <= AUTO_SEED_MAX_DEGREES => Retarget::Seed,
        Retarget::Auto => Retarget::Absolute,
        other => other,
    }
}

impl Rig {
    /// Adapts `skeleton` to `fitted` through `mapping` (docs/math.md §4).
    ///
    /// For every bone k mapped to fitted joint j, with its start at the fitted joint of its
    /// parent: `v = P[j] - P[start]`, `d_new = v / |v|`, `A_k = rotation_arc(d_old, d_new)`.
    /// Seed: `C_k := A_k C_k`, `direction_k := d_new`, `length_k := |v|`.
    /// Absolute: direction and axis stay the ASF's, `length_k := |v|`, and the skinning
    /// matrices apply `A_k^T` first.
    /// A zero-length fitted bone keeps direction and axis (`A = I`, length 0); an ASF bone of
    /// zero length takes its nearest ancestor's rest direction as `d_old`
    /// ([`Skeleton::chain_direction`]), and `d_new` with `A = I` where there is none. Dropped bones
    /// keep direction and axis and scale their length by `s`. The root rests at `P[0]` and
    /// travels by the legs' `s` (eq. (10a)).
    pub fn adapt(
        skeleton: &Skeleton,
        fitted: &FittedSkeleton,
        mapping: &JointMapping,
        retarget: Retarget,
    ) -> Result<Rig, RigError> {
        check_fitted(fitted)?;
        let zero = ZERO_LENGTH_FRACTION * fitted_size(fitted);
        let scale = fitted_scale(skeleton, fitted, mapping, zero)?;
        let Adapted {
            seed,
            absolute,
            adaptation,
        } = adapt_bones(skeleton, fitted, mapping, zero, scale)?;
        let chosen_by_auto = retarget == Retarget::Auto;
        let retarget = resolve_auto(retarget, &adaptation);
        let rest_root = fitted
            .joints
            .first()
            .map(|j| j.position)
            .unwrap_or(DVec3::ZERO);
        // The mesh is bound to the seed rest pose (the fitted joints) in both methods.
        let mut rig = Rig::bound_at(&seed, rest_root);
        rig.retarget = Some(retarget);
        rig.chosen_by_auto = chosen_by_auto;
        rig.mapping = Some(mapping.clone());
        rig.scale = travel_scale(skeleton, fitted, mapping, zero, scale);
        rig.root_height = skeleton.rest_root_height();
        rig.adaptation = adaptation;
        rig.attachment_bones = mapping.bone_of_joint.iter().skip(1).copied().collect();
        if retarget == Retarget::Absolute {
            rig.skeleton = absolute;
            rig.bind_rotations = rig.adaptation.iter().map(|a| a.conjugate()).collect();
            rig.bind_is_identity = false;
            rig.precompute();
        }
        Ok(rig)
    }
}

impl RootPlacement {
    /// The placement of `motion` on `rig`; `ref` uses the motion's first selected frame.
    pub fn new(rig: &Rig, motion: &Motion, mode: RootMotion) -> RootPlacement {
        let first = rig.asf_root_position + motion.root_translation(0);
        Self::with_first_root(rig, first, mode)
    }

    /// The placement given `r(first frame)` directly.
    pub fn with_first_root(rig: &Rig, first: DVec3, mode: RootMotion) -> RootPlacement {
        match rig.retarget() {
            None => RootPlacement {
                origin: rig.asf_root_position,
                scale: 1.0,
                reference: rig.asf_root_position,
                asf_position: rig.asf_root_position,
                mode,
            },
            Some(_) => RootPlacement {
                origin: rig.rest_root(),
                scale: rig.scale(),
                reference: DVec3::new(first.x, rig.root_height(), first.z),
                asf_position: rig.asf_root_position,
                mode,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::fk::quat_angle;
    use crate::rig::motion::LocalPose;
    use crate::rig::testing::{Spec, asf, fitted};
    use std::f64::consts::PI;

    /// root → a (+x, 2) → b (+x, 1) → c (+y, 1); axes chosen non-trivial.
    fn chain() -> Skeleton {
        Skeleton::from_asf(&asf(&[
            Spec::bone("a", "root", [1.0, 0.0, 0.0])
                .length(2.0)
                .axis([0.0, 0.0, 20.0]),
            Spec::bone("b", "a", [1.0, 0.0, 0.0]).axis([10.0, 0.0, 0.0]),
            Spec::bone("c", "b", [0.0, 1.0, 0.0]).axis([0.0, 30.0, 0.0]),
        ]))
        .unwrap()
    }

    /// Adapts `skeleton` (seed) to `fitted` with fitted joint `j` at the end of bone
    /// `bones[j]`: bones left out of `bones` are dropped.
    fn adapt_dropping(
        skeleton: &Skeleton,
        fitted: &FittedSkeleton,
        bones: &[usize],
    ) -> Result<Rig, RigError> {
        let mut joint_of_bone = vec![None; skeleton.len()];
        for (j, &k) in bones.iter().enumerate() {
            joint_of_bone[k] = Some(j);
        }
        let mapping = JointMapping {
            bone_of_joint: bones.to_vec(),
            joint_of_bone,
        };
        Rig::adapt(skeleton, fitted, &mapping, Retarget::Seed)
    }

    /// `skeleton` adapted to `fitted`, joint j being the end of bone j.
    /// A fitted chain from a root at the origin through `joints`, each the child of the one
    /// before.
    fn chain_fit(joints: &[[f64; 3]]) -> FittedSkeleton {
        let chain: Vec<([f64; 3], Option<usize>)> = std::iter::once(([0.0; 3], None))
            .chain(joints.iter().enumerate().map(|(k, p)| (*p, Some(k))))
            .collect();
        fitted(&chain)
    }

    fn adapted(skeleton: &Skeleton, fitted: &FittedSkeleton, retarget: Retarget) -> Rig {
        let mapping = JointMapping::identity(fitted.joints.len());
        Rig::adapt(skeleton, fitted, &mapping, retarget).unwrap()
    }

    #[test]
    fn an_antiparallel_fitted_bone_turns_the_frame_half_a_turn() {
        let skeleton = chain();
        // a points along -x in the fitted skeleton: exactly opposite; b and c keep their directions.
        let fitted = chain_fit(&[[-2.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, 1.0, 0.0]]);
        let rig = adapted(&skeleton, &fitted, Retarget::Seed);
        let a = rig.adaptation_rotation(1);
        assert!(a.is_finite() && a.is_normalized());
        assert!((quat_angle(a) - PI).abs() < 1e-12);
        assert!((a * DVec3::X + DVec3::X).length() < 1e-12);
        // The local direction is kept: C_new^T d_new = C_old^T d_old.
        let old = skeleton.bones[1].axis.conjugate() * skeleton.bones[1].direction;
        let new = rig.skeleton().bones[1].axis.conjugate() * rig.skeleton().bones[1].direction;
        assert!((old - new).length() < 1e-12);
        for (j, joint) in fitted.joints.iter().enumerate() {
            assert!((rig.rest_pose().ends[j] - joint.position).length() < 1e-12);
        }
        assert_eq!(rig.largest_adaptation().map(|(k, _)| k), Some(1));
    }

    #[test]
    fn a_zero_length_fitted_bone_keeps_direction_and_axis() {
        let skeleton = chain();
        // b has zero length in the fitted skeleton (joints 1 and 2 coincide).
        let fitted = chain_fit(&[[2.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0]]);
        let rig = adapted(&skeleton, &fitted, Retarget::Seed);
        let b = &rig.skeleton().bones[2];
        assert_eq!(b.length, 0.0);
        assert_eq!(b.direction, skeleton.bones[2].direction);
        assert_eq!(b.axis, skeleton.bones[2].axis);
        assert_eq!(rig.adaptation_rotation(2), DQuat::IDENTITY);
        assert!((rig.rest_pose().ends[3] - DVec3::new(2.0, 1.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn a_zero_length_asf_bone_continues_its_parents_direction() {
        // b has no length in the capture (a BVH joint with no offset to its child): its rest
        // direction is taken to be a's, +x. Fitted along +z, it turns a quarter about -y.
        let mut skeleton = chain();
        skeleton.bones[2].length = 0.0;
        skeleton.bones[2].direction = DVec3::ZERO;
        let fitted = chain_fit(&[[2.0, 0.0, 0.0], [2.0, 0.0, 1.0], [2.0, 1.0, 1.0]]);
        let quarter = DQuat::from_rotation_y(-PI / 2.0);
        let seed = adapted(&skeleton, &fitted, Retarget::Seed);
        assert!((seed.adaptation_rotation(2).dot(quarter).abs() - 1.0).abs() < 1e-12);
        let axis = quarter * skeleton.bones[2].axis;
        assert!(seed.skeleton().bones[2].axis.dot(axis).abs() > 1.0 - 1e-12);
        assert!((seed.rest_pose().ends[2] - DVec3::new(2.0, 0.0, 1.0)).length() < 1e-12);
        // Absolute: b points where the capture's chain would, along +x, at its fitted length.
        let absolute = adapted(&skeleton, &fitted, Retarget::Absolute);
        assert_eq!(absolute.skeleton().bones[2].direction, DVec3::X);
        assert!((absolute.rest_pose().ends[2] - DVec3::new(3.0, 0.0, 0.0)).length() < 1e-12);
        // A zero-length bone with no ancestor below the root to continue takes the fitted
        // direction without turning its frame.
        let mut skeleton = chain();
        skeleton.bones[1].length = 0.0;
        skeleton.bones[1].direction = DVec3::ZERO;
        let fitted = chain_fit(&[[0.0, 0.0, 2.0], [1.0, 0.0, 2.0], [1.0, 1.0, 2.0]]);
        let rig = adapted(&skeleton, &fitted, Retarget::Absolute);
        assert_eq!(rig.adaptation_rotation(1), DQuat::IDENTITY);
        assert_eq!(rig.skeleton().bones[1].direction, DVec3::Z);
        assert!((rig.rest_pose().ends[1] - DVec3::new(0.0, 0.0, 2.0)).length() < 1e-12);
    }

    #[test]
    fn scale_is_the_ratio_of_summed_lengths_and_scales_dropped_bones() {
        let skeleton = chain();
        // c is dropped; a and b are fitted with lengths 3 and 3 where the ASF has 2 and 1:
        // s = 6 / 3 = 2, so c (length 1) becomes 2 long, along +y, following b.
        let fitted = chain_fit(&[[0.0, 0.0, 3.0], [0.0, 0.0, 6.0]]);
        let rig = adapt_dropping(&skeleton, &fitted, &[0, 1, 2]).unwrap();
        assert!((rig.scale() - 2.0).abs() < 1e-15);
        let c = &rig.skeleton().bones[3];
        assert!((c.length - 2.0).abs() < 1e-15);
        assert_eq!(c.direction, skeleton.bones[3].direction);
        assert_eq!(c.axis, skeleton.bones[3].axis);
        assert!((rig.rest_pose().ends[3] - DVec3::new(0.0, 2.0, 6.0)).length() < 1e-12);
    }

    #[test]
    fn zero_length_bones_do_not_count_towards_the_scale() {
        let skeleton = chain();
        // b is zero in the fitted skeleton: s = |a_fit| / |a_asf| = 4 / 2, c counted too: (4 + 1) / (2 + 1).
        let fitted = chain_fit(&[[4.0, 0.0, 0.0], [4.0, 0.0, 0.0], [4.0, 1.0, 0.0]]);
        let rig = adapted(&skeleton, &fitted, Retarget::Seed);
        assert!((rig.scale() - 5.0 / 3.0).abs() < 1e-15);
    }

    /// The small humanoid fitted with its rest joints, each bone's offset times `legs` in the
    /// legs and times `upper` elsewhere.
    fn humanoid_fitted(skeleton: &Skeleton, legs: f64, upper: f64) -> FittedSkeleton {
        let rest = skeleton.rest_joints();
        let mut joints: Vec<([f64; 3], Option<usize>)> = Vec::new();
        for (k, bone) in skeleton.bones.iter().enumerate() {
            let Some(p) = bone.parent else {
                joints.push((rest[0].to_array(), None));
                continue;
            };
            let factor = if bone.name.contains("femur") || bone.name.contains("tibia") {
                legs
            } else {
                upper
            };
            let at = DVec3::from_array(joints[p].0) + (rest[k] - rest[p]) * factor;
            joints.push((at.to_array(), Some(p)));
        }
        fitted(&joints)
    }

    #[test]
    fn the_root_travels_by_the_legs_and_dropped_bones_scale_by_all() {
        let source = Skeleton::from_asf(&crate::rig::testing::small_humanoid()).unwrap();
        // Legs twice their length, the upper body half: the legs' s is 2 whatever the upper
        // body does, while eq. (10) over every bone mixes the two.
        let rig = adapted(&source, &humanoid_fitted(&source, 2.0, 0.5), Retarget::Seed);
        assert!((rig.scale() - 2.0).abs() < 1e-12, "{}", rig.scale());
        // The same legs under another upper body travel as far.
        let other = adapted(&source, &humanoid_fitted(&source, 2.0, 3.0), Retarget::Seed);
        assert!((other.scale() - 2.0).abs() < 1e-12, "{}", other.scale());
        // A dropped hand (length 1) scales by eq. (10) over the bones kept: the legs' 16 units
        // twice, the upper body's other 11 (spine 3, head 1, two arms of 3, a hand of 1) half,
        // (32 + 5.5) / 27; the root still travels by the legs.
        let fitted = humanoid_fitted(&source, 2.0, 0.5);
        let hand = source.bone_index("lhand").unwrap();
        let kept: Vec<usize> = (0..source.len()).filter(|&k| k != hand).collect();
        let dropped = FittedSkeleton {
            path: fitted.path.clone(),
            joints: kept
                .iter()
                .map(|&k| {
                    let mut joint = fitted.joints[k].clone();
                    joint.parent = joint
                        .parent
                        .map(|p| kept.iter().position(|&q| q == p).unwrap());
                    joint
                })
                .collect(),
        };
        let rig = adapt_dropping(&source, &dropped, &kept).unwrap();
        assert!((rig.scale() - 2.0).abs() < 1e-12, "{}", rig.scale());
        let length = rig.skeleton().bones[hand].length;
        assert!((length - 37.5 / 27.0).abs() < 1e-12, "{length}");
    }

    #[test]
    fn a_mapping_that_drops_a_bone_mid_chain_is_an_error() {
        let skeleton = chain();
        // Joint 2 claims to be the end of c while b has no joint.
        let fitted = chain_fit(&[[2.0, 0.0, 0.0], [2.0, 1.0, 0.0]]);
        let error = adapt_dropping(&skeleton, &fitted, &[0, 1, 3]).unwrap_err();
        assert!(matches!(error, RigError::DroppedMidChain { .. }), "{error}");
    }

    #[test]
    fn absolute_keeps_asf_directions_and_binds_through_a_transposed() {
        let skeleton = chain();
        let fitted = chain_fit(&[[0.0, 2.0, 0.0], [0.0, 3.0, 0.0], [-1.0, 3.0, 0.0]]);
        let rig = adapted(&skeleton, &fitted, Retarget::Absolute);
        for k in 1..4 {
            assert_eq!(
                rig.skeleton().bones[k].direction,
                skeleton.bones[k].direction
            );
            assert_eq!(rig.skeleton().bones[k].axis, skeleton.bones[k].axis);
        }
        // The FK rest pose points along the ASF (a along +x, 2 long) ...
        assert!((rig.rest_pose().ends[1] - DVec3::new(2.0, 0.0, 0.0)).length() < 1e-12);
        // ... and the rest skinning matrices carry the fitted bones onto it.
        let mut s = vec![glam::DMat4::ZERO; 4];
        rig.skinning_matrices(rig.rest_pose(), &mut s);
        for (k, s_k) in s.iter().enumerate().skip(1) {
            let start = fitted.joints[fitted.joints[k].parent.unwrap()].position;
            let end = fitted.joints[k].position;
            assert!((s_k.transform_point3(start) - rig.rest_pose().starts[k]).length() < 1e-12);
            assert!((s_k.transform_point3(end) - rig.rest_pose().ends[k]).length() < 1e-12);
        }
    }

    #[test]
    fn the_root_starts_on_the_mesh_with_its_feet_on_the_mesh_floor() {
        // P[0] = (1, 2, 3), s = 2 (a: ASF 2, fitted 4), h = 0: the chain never goes below the root.
        let skeleton = chain();
        let fitted = fitted(&[
            ([1.0, 2.0, 3.0], None),
            ([5.0, 2.0, 3.0], Some(0)),
            ([7.0, 2.0, 3.0], Some(1)),
            ([7.0, 4.0, 3.0], Some(2)),
        ]);
        let rig = adapted(&skeleton, &fitted, Retarget::Seed);
        assert!((rig.scale() - 2.0).abs() < 1e-15);
        assert_eq!(rig.root_height(), 0.0);
        let first = DVec3::new(10.0, 17.0, -30.0);
        let root = RootPlacement::with_first_root(&rig, first, RootMotion::Full);
        // p = P0 + s (r - (r_x(first), h, r_z(first))).
        assert!(
            (root.root_position(first) - DVec3::new(1.0, 2.0 + 2.0 * 17.0, 3.0)).length() < 1e-12
        );
        let later = DVec3::new(11.0, 16.0, -20.0);
        assert!((root.root_position(later) - DVec3::new(3.0, 34.0, 23.0)).length() < 1e-12);
        assert_eq!(root.floor_height(), 2.0);
        let in_place = RootPlacement::with_first_root(&rig, first, RootMotion::InPlace);
        assert!((in_place.root_position(later) - DVec3::new(1.0, 34.0, 3.0)).length() < 1e-12);
        let mut pose = rig.new_pose();
        rig.pose(
            &LocalPose {
                root_translation: later,
                ..LocalPose::rest(4)
            },
            &root,
            &mut pose,
        );
        assert!((pose.ends[0] - DVec3::new(3.0, 34.0, 23.0)).length() < 1e-12);
    }

    #[test]
    fn an_unadapted_rig_places_the_root_at_the_capture_position() {
        let rig = Rig::unadapted(&chain());
        let root =
            RootPlacement::with_first_root(&rig, DVec3::new(5.0, 5.0, 5.0), RootMotion::Full);
        let r = DVec3::new(7.466, 15.994, -36.732);
        assert_eq!(root.root_position(r), r);
        assert_eq!(root.floor_height(), 0.0);
    }
}
