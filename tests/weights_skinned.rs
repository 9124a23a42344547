//! Issue 8's third acceptance figure: sveta skinned with our bone heat weights against sveta
//! skinned with Pinocchio's, on frames 100 and 200 of the 02_01 walk.
//!
//! Both use the library's 4-largest rule (docs/math.md §8) and linear blend skinning with the rig's
//! skinning matrices (seed adaptation, joint map from `joint_names.txt`); the two skinned meshes
//! must differ by a median vertex distance under 0.5% of the mesh's bounding-box diagonal.

mod common;

use glam::{DMat4, DVec3};
use marionette::formats::amc::Amc;
use marionette::formats::asf::Asf;
use marionette::formats::{Attachment, FittedSkeleton, JointMap, ObjMesh};
use marionette::rig::{
    FrameRange, JointMapping, Motion, Retarget, Rig, RootMotion, RootPlacement, Skeleton,
};
use marionette::skin::heat::{HeatOptions, bone_heat_weights};
use marionette::skin::influences::influences_for_row;
use marionette::skin::lbs::skin_point;

fn median_and_max(mut d: Vec<f64>) -> (f64, f64) {
    d.sort_by(f64::total_cmp);
    (d[d.len() / 2], d[d.len() - 1])
}

#[test]
fn sveta_skinned_with_our_weights_matches_pinocchio_weights_on_02_01() {
    let dir = require_shared_data!();
    let pinocchio = dir.join("pinocchio/cmu02_nothumbs");
    let mesh = ObjMesh::load(&dir.join("mesh/sveta.obj")).unwrap();
    let fitted = FittedSkeleton::load(&pinocchio.join("skeleton.out")).unwrap();
    let reference =
        Attachment::load(&pinocchio.join("attachment.out"), fitted.joints.len()).unwrap();
    reference.check_against(&mesh).unwrap();

    let joints: Vec<DVec3> = fitted.joints.iter().map(|j| j.position).collect();
    let parents: Vec<Option<usize>> = fitted.joints.iter().map(|j| j.parent).collect();
    let ours = bone_heat_weights(
        &mesh.positions,
        &mesh.triangles,
        &joints,
        &parents,
        &HeatOptions::default(),
    )
    .unwrap();
    let rest_bones = marionette::skin::heat::bones_of_rig(&joints, &parents).unwrap();
    // The library's 4-largest rule (docs/math.md §8), with the palette in weight-column order.
    let segments: Vec<(DVec3, DVec3)> = rest_bones.iter().map(|b| (b.head, b.tail)).collect();
    let columns: Vec<usize> = (0..segments.len()).collect();

    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let amc = Amc::load(&dir.join("mocap/02_01.amc"), &asf).unwrap();
    let skeleton = Skeleton::from_asf(&asf).unwrap();
    let map_path = pinocchio.join("joint_names.txt");
    let map = JointMap::load(&map_path).unwrap();
    let mapping = JointMapping::from_joint_map(&skeleton, &fitted, &map, &map_path).unwrap();
    let rig = Rig::adapt(&skeleton, &fitted, &mapping, Retarget::Seed).unwrap();
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL).unwrap();
    let root = RootPlacement::new(&rig, &motion, RootMotion::Full);
    assert_eq!(rig.attachment_bones().len(), ours.bones);

    let (lo, hi) =
        mesh.referenced
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &v| {
                let p = mesh.positions[v as usize];
                (lo.min(p), hi.max(p))
            });
    let diagonal = (hi - lo).length();

    let mut local = motion.new_local_pose();
    let mut pose = rig.new_pose();
    for number in [100u64, 200] {
        let index = motion
            .frame_numbers()
            .iter()
            .position(|&n| n == number)
            .unwrap();
        motion.frame(index, &mut local);
        rig.pose(&local, &root, &mut pose);
        // Column j of the weights belongs to the bone ending at fitted joint j + 1.
        let palette: Vec<DMat4> = rig
            .attachment_bones()
            .iter()
            .map(|&k| rig.skinning_matrix(&pose, k))
            .collect();
        let distances: Vec<f64> = mesh
            .referenced
            .iter()
            .enumerate()
            .map(|(r, &v)| {
                let p = mesh.positions[v as usize];
                let a = skin_point(
                    p,
                    &influences_for_row(ours.row(r), &columns, p, &segments),
                    &palette,
                );
                let b = skin_point(
                    p,
                    &influences_for_row(reference.row(r), &columns, p, &segments),
                    &palette,
                );
                (a - b).length()
            })
            .collect();
        let (median, max) = median_and_max(distances);
        eprintln!(
            "02_01 frame {number}: skinned-vertex distance median {median:.5} ({:.3}% of the \
             {diagonal:.3} bounding-box diagonal), max {max:.5} ({:.2}%)",
            100.0 * median / diagonal,
            100.0 * max / diagonal
        );
        assert!(median < 0.005 * diagonal, "frame {number}: median {median}");
    }
}
