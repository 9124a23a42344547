//! BVH against the real data: CMU's take 02_03 in the community BVH conversion read against the
//! same take's ASF/AMC (an independent conversion, made with another tool), and the round trips
//! ASF/AMC → BVH → FK and BVH → ASF/AMC → BVH. Facts from ../shared/data/README.md and
//! docs/formats.md ("BVH").

mod common;

use std::collections::HashMap;
use std::path::Path;

use glam::DVec3;
use marionette::formats::bvh::{Bvh, write_bvh};
use marionette::formats::{Amc, Asf, write_amc, write_asf};
use marionette::rig::bvh::{acclaim_from_bvh, bvh_from_motion};
use marionette::rig::names::{Part, role_of};
use marionette::rig::{FrameRange, GlobalPose, Motion, Rig, Skeleton};

/// Every frame of a skeleton and motion posed by the rig's FK, the root where the capture puts it.
fn poses(skeleton: &Skeleton, motion: &Motion) -> Vec<GlobalPose> {
    let rig = Rig::unadapted(skeleton);
    let mut local = motion.new_local_pose();
    (0..motion.len())
        .map(|i| {
            motion.frame(i, &mut local);
            let mut pose = rig.new_pose();
            rig.pose_with_root(
                &local,
                skeleton.root_position + local.root_translation,
                &mut pose,
            );
            pose
        })
        .collect()
}

fn acclaim(asf: &Asf, amc: &Amc) -> (Skeleton, Motion) {
    let skeleton = Skeleton::from_asf(asf).unwrap();
    let motion = Motion::from_amc(&skeleton, amc, FrameRange::ALL).unwrap();
    (skeleton, motion)
}

/// The rest pose's extent in y: the "height" tolerances are fractions of.
fn height(skeleton: &Skeleton) -> f64 {
    let joints = skeleton.rest_joints();
    let ys = joints.iter().map(|p| p.y);
    ys.clone().fold(f64::NEG_INFINITY, f64::max) - ys.fold(f64::INFINITY, f64::min)
}

/// Each joint's position by name in frame `frame`, by the FK written out in `common::bvh`
/// (independently of the converter).
fn bvh_fk(bvh: &Bvh, frame: usize) -> HashMap<String, DVec3> {
    let pose = common::bvh::bvh_pose(bvh, Some(frame));
    bvh.joints
        .iter()
        .zip(pose.positions)
        .map(|(joint, p)| (joint.name.clone(), p))
        .collect()
}

#[test]
fn cmu_02_03_bvh_reads_with_its_rest_frame() {
    let dir = require_shared_data!();
    let bvh = Bvh::load(&dir.join("mocap/02_03.bvh")).unwrap();
    // README: 174 frames at 120 fps, MotionBuilder names, ZYX rotations, CRLF.
    assert_eq!(bvh.frame_count(), 174);
    assert_eq!(bvh.frame_rate(), 120.0);
    assert_eq!(bvh.joints.len(), 31);
    assert_eq!(bvh.joints[0].name, "Hips");
    assert_eq!(bvh.channel_count, 6 + 30 * 3);
    assert!(bvh.joint_index("LeftUpLeg").is_some());
    assert!(bvh.warnings.is_empty(), "{:?}", bvh.warnings);
}

/// The BVH bone (of the skeleton read from the BVH) that has the same role as each ASF bone,
/// found by the name table alone.
fn correspondence(asf: &Skeleton, bvh: &Skeleton) -> Vec<usize> {
    asf.bones
        .iter()
        .map(|bone| {
            let role = role_of(&bone.name).unwrap_or_else(|| panic!("no role for {}", bone.name));
            let matches: Vec<usize> = (0..bvh.len())
                .filter(|&m| role_of(&bvh.bones[m].name) == Some(role))
                .collect();
            assert_eq!(matches.len(), 1, "{} ({role:?}): {matches:?}", bone.name);
            matches[0]
        })
        .collect()
}

#[test]
fn the_community_bvh_of_02_03_agrees_with_the_amc_frame_by_frame() {
    let dir = require_shared_data!();
    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let amc = Amc::load(&dir.join("mocap/02_03.amc"), &asf).unwrap();
    let (a_skeleton, a_motion) = acclaim(&asf, &amc);
    let bvh = Bvh::load(&dir.join("mocap/02_03.bvh")).unwrap();
    let (b_asf, b_amc) = acclaim_from_bvh(&bvh, None);
    let (b_skeleton, b_motion) = acclaim(&b_asf, &b_amc);
    let map = correspondence(&a_skeleton, &b_skeleton);
    let a_poses = poses(&a_skeleton, &a_motion);
    let b_poses = poses(&b_skeleton, &b_motion);
    // The BVH's first frame is a rest pose: its frame k + 1 is the AMC's frame k.
    assert_eq!(b_poses.len(), a_poses.len() + 1);
    let h = height(&a_skeleton);
    let part = |k: usize| role_of(&a_skeleton.bones[k].name).unwrap().part;
    let below_thorax = |k: usize| {
        matches!(
            part(k),
            Part::Hips
                | Part::HipJoint
                | Part::Thigh
                | Part::Shin
                | Part::Foot
                | Part::Toe
                | Part::LowerBack
                | Part::UpperBack
        )
    };
    let thorax = a_skeleton.bone_index("thorax").unwrap();
    let wrist = |k: usize| {
        ["lwrist", "rwrist"]
            .into_iter()
            .filter_map(|w| a_skeleton.bone_index(w))
            .find(|&w| a_skeleton.is_in_subtree(k, w))
    };
    let (mut worst_angle, mut worst_lower, mut worst_upper) = (0.0f64, 0.0f64, 0.0f64);
    let (mut offset_min, mut offset_max) = (f64::INFINITY, 0.0f64);
    for (frame, a) in a_poses.iter().enumerate() {
        let b = &b_poses[frame + 1];
        for (k, bone) in a_skeleton.bones.iter().enumerate().skip(1) {
            let m = map[k];
            // Global bone direction. The BVH drops the thorax's and the wrists' lengths, so those
            // bones have no segment there: their direction is the global rotation applied to the
            // ASF's rest direction (the same rotation turns every other bone).
            let d_a = a.rotations[k] * bone.direction;
            let segment = b.ends[m] - b.starts[m];
            let d_b = if segment.length() > 1e-9 * h {
                segment.normalize()
            } else {
                b.rotations[m] * bone.direction
            };
            worst_angle = worst_angle.max(d_a.angle_between(d_b).to_degrees());
            let gap = b.ends[m] - a.ends[k];
            if below_thorax(k) {
                worst_lower = worst_lower.max(gap.length() / h);
            } else if k != thorax {
                // The upper body sits lower by the thorax's rest vector turned by the thorax
                // (and from a wrist's end on, by the wrist's too).
                let mut expected = -(a.rotations[thorax] * a_skeleton.bones[thorax].offset());
                if let Some(w) = wrist(k) {
                    expected -= a.rotations[w] * a_skeleton.bones[w].offset();
                } else {
                    offset_min = offset_min.min(gap.length());
                    offset_max = offset_max.max(gap.length());
                }
                worst_upper = worst_upper.max((gap - expected).length() / h);
            }
        }
        assert!(
            (b.ends[0] - a.ends[0]).length() < 1e-4 * h,
            "root, frame {frame}"
        );
    }
    common::note(&format!(
        "02_03.bvh vs 02_03.amc over {} frames: largest bone direction difference {worst_angle:.2e}°; \
         joints below the thorax within {worst_lower:.2e} of the height ({h:.3} units); the upper body sits \
         {offset_min:.5}..{offset_max:.5} units (thorax length {:.5}) from the AMC's, and within {worst_upper:.2e} \
         of the height of the dropped thorax (and wrist) vectors",
        a_poses.len(),
        a_skeleton.bones[thorax].length
    ));
    assert!(worst_angle < 0.01, "{worst_angle}°");
    assert!(worst_lower < 1e-4, "{worst_lower}");
    assert!(worst_upper < 1e-4, "{worst_upper}");
}

#[test]
fn asf_amc_to_bvh_and_back_keeps_every_joint() {
    let dir = require_shared_data!();
    for (asf_name, amc_name) in [
        ("02.asf", "02_01.amc"),
        ("07.asf", "07_05.amc"),
        ("09.asf", "09_06.amc"),
        ("131.asf", "131_04.amc"),
    ] {
        let asf = Asf::load(&dir.join("mocap").join(asf_name)).unwrap();
        let amc = Amc::load(&dir.join("mocap").join(amc_name), &asf).unwrap();
        let (skeleton, motion) = acclaim(&asf, &amc);
        let path = Path::new("round.bvh");
        let text = write_bvh(&bvh_from_motion(&skeleton, &motion, 1.0 / 120.0, path));
        let bvh = Bvh::parse(&text, path).unwrap();
        assert_eq!(bvh.frame_rate(), 120.0);
        let (b_asf, b_amc) = acclaim_from_bvh(&bvh, None);
        let (b_skeleton, b_motion) = acclaim(&b_asf, &b_amc);
        assert_eq!(b_skeleton.len(), skeleton.len(), "{amc_name}");
        let h = height(&skeleton);
        let (a, b) = (poses(&skeleton, &motion), poses(&b_skeleton, &b_motion));
        assert_eq!(a.len(), b.len());
        let mut worst = 0.0f64;
        for (pa, pb) in a.iter().zip(&b) {
            for (k, bone) in skeleton.bones.iter().enumerate() {
                let m = b_skeleton.bone_index(&bone.name).unwrap();
                worst = worst.max((pa.ends[k] - pb.ends[m]).length() / h);
            }
        }
        common::note(&format!(
            "{amc_name} → BVH → FK: largest joint difference {worst:.2e} of the height"
        ));
        assert!(worst < 1e-6, "{amc_name}: {worst}");
    }
}

#[test]
fn bvh_to_asf_amc_and_back_keeps_every_joint() {
    let dir = require_shared_data!();
    let path = dir.join("mocap/02_03.bvh");
    let bvh = Bvh::load(&path).unwrap();
    let (asf, amc) = acclaim_from_bvh(&bvh, None);
    // Through the text of both files, as `convert` writes them.
    let asf = Asf::parse(&write_asf(&asf), Path::new("o.asf")).unwrap();
    let amc = Amc::parse(&write_amc(&amc, &asf), Path::new("o.amc"), &asf).unwrap();
    let (skeleton, motion) = acclaim(&asf, &amc);
    let text = write_bvh(&bvh_from_motion(
        &skeleton,
        &motion,
        bvh.frame_time,
        Path::new("o.bvh"),
    ));
    let again = Bvh::parse(&text, Path::new("o.bvh")).unwrap();
    assert_eq!(again.frame_count(), bvh.frame_count());
    let h = height(&skeleton);
    let mut worst = 0.0f64;
    for frame in 0..bvh.frame_count() {
        let (a, b) = (bvh_fk(&bvh, frame), bvh_fk(&again, frame));
        for joint in bvh.joints.iter().skip(1) {
            let q = b
                .get(&joint.name)
                .unwrap_or_else(|| panic!("{}", joint.name));
            worst = worst.max((a[&joint.name] - *q).length() / h);
        }
        // The root is `root` in the Acclaim model.
        worst = worst.max((a[&bvh.joints[0].name] - b["root"]).length() / h);
    }
    common::note(&format!(
        "02_03.bvh → ASF/AMC → BVH: largest joint difference {worst:.2e} of the height"
    ));
    assert!(worst < 1e-6, "{worst}");
}
