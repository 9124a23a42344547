//! A made-up glTF-like skeleton with IK-style feet (hanging from a floor root, beside pole
//! targets), driven by a made-up CMU-named source; figures by hand or from the source's own FK.

use std::path::PathBuf;
use std::sync::LazyLock;

use glam::{DMat4, DQuat, DVec3};

use super::*;
use crate::formats::gltf::{GltfNode, GltfSkin, LocalTransform};
use crate::rig::mapping::angle_between;
use crate::rig::motion::LocalPose;
use crate::rig::retarget::{RootMotion, RootPlacement};
use crate::rig::testing::{JointRow, Spec, asf, joint_table};

/// (name, parent, world rest position) per node, parents first; left = +x, facing +z.
type Nodes = [JointRow];

/// An IK-style rig: the floor root `Root` carries the pelvis, the feet and the pole targets;
/// the legs end at the knees' bones (`Shin.L` ends where `Foot.L` hangs).
static IK_RIG: LazyLock<Vec<JointRow>> =
    LazyLock::new(|| joint_table(include_str!("ik_rig.joints")));

/// A glTF asset of `nodes`, every node a joint of one skin, each node's world rotation a
/// different turn (so that local and world frames differ), plus a non-joint prop node
/// `Prop` under `Foot.L`.
fn asset_of(nodes: &Nodes, path: &str) -> GltfAsset {
    let world = |i: usize| {
        let (_, _, p) = nodes[i];
        let q = DQuat::from_euler(glam::EulerRot::YXZ, 0.3 * i as f64, 0.1, -0.2);
        DMat4::from_rotation_translation(q, DVec3::from_array(p))
    };
    let index = |name: &str| nodes.iter().position(|(n, _, _)| *n == name);
    let mut out: Vec<GltfNode> = nodes
        .iter()
        .enumerate()
        .map(|(i, (name, parent, _))| {
            let parent = index(parent);
            let local = parent.map_or(world(i), |p| world(p).inverse() * world(i));
            GltfNode {
                name: name.to_string(),
                parent,
                children: Vec::new(),
                rest: LocalTransform::Matrix(local),
            }
        })
        .collect();
    let foot = index("Foot.L");
    out.push(GltfNode {
        name: "Prop".into(),
        parent: foot,
        children: Vec::new(),
        rest: LocalTransform::Matrix(DMat4::from_translation(DVec3::new(0.0, 0.0, 0.05))),
    });
    for i in 0..out.len() {
        if let Some(p) = out[i].parent {
            out[p].children.push(i);
        }
    }
    GltfAsset {
        path: PathBuf::from(path),
        order: (0..out.len()).collect(),
        skins: vec![GltfSkin {
            name: "skin".into(),
            joints: (0..nodes.len()).collect(),
            inverse_bind: (0..nodes.len()).map(|i| world(i).inverse()).collect(),
            skeleton: None,
        }],
        nodes: out,
        meshes: Vec::new(),
        materials: Vec::new(),
        images: Vec::new(),
        clips: Vec::new(),
        notes: Vec::new(),
        warnings: Vec::new(),
    }
}

/// A CMU-named source: hip joints, legs with feet, spine, neck, head and arms (ASF units).
fn source() -> Skeleton {
    Skeleton::from_asf(&asf(&[
        Spec::bone("lhipjoint", "root", [1.0, -0.5, 0.0]).length(2.0),
        Spec::bone("lfemur", "lhipjoint", [0.2, -1.0, 0.0]).length(7.0),
        Spec::bone("ltibia", "lfemur", [0.0, -1.0, 0.0]).length(7.0),
        Spec::bone("lfoot", "ltibia", [0.0, -0.3, 1.0]).length(2.0),
        Spec::bone("rhipjoint", "root", [-1.0, -0.5, 0.0]).length(2.0),
        Spec::bone("rfemur", "rhipjoint", [-0.2, -1.0, 0.0]).length(7.0),
        Spec::bone("rtibia", "rfemur", [0.0, -1.0, 0.0]).length(7.0),
        Spec::bone("rfoot", "rtibia", [0.0, -0.3, 1.0]).length(2.0),
        Spec::bone("lowerback", "root", [0.0, 1.0, 0.0]).length(3.0),
        Spec::bone("thorax", "lowerback", [0.0, 1.0, 0.0]).length(4.0),
        Spec::bone("lowerneck", "thorax", [0.0, 1.0, 0.0]).length(2.0),
        Spec::bone("head", "lowerneck", [0.0, 1.0, 0.0]).length(3.0),
        Spec::bone("lclavicle", "thorax", [1.0, 0.0, 0.0]).length(2.0),
        Spec::bone("lhumerus", "lclavicle", [1.0, 0.0, 0.0]).length(5.0),
        Spec::bone("lradius", "lhumerus", [1.0, 0.0, 0.0]).length(4.0),
        Spec::bone("rclavicle", "thorax", [-1.0, 0.0, 0.0]).length(2.0),
        Spec::bone("rhumerus", "rclavicle", [-1.0, 0.0, 0.0]).length(5.0),
        Spec::bone("rradius", "rhumerus", [-1.0, 0.0, 0.0]).length(4.0),
    ]))
    .unwrap()
}

fn bone(skeleton: &Skeleton, name: &str) -> usize {
    skeleton.bones.iter().position(|b| b.name == name).unwrap()
}

#[test]
fn the_pelvis_roots_the_tree_and_ik_feet_join_their_legs() {
    let asset = asset_of(&IK_RIG, "ik.glb");
    let target = GltfTarget::from_asset(&asset).unwrap();
    let name = |j: usize| target.tree.names[j].as_str();
    let joint = |n: &str| target.tree.names.iter().position(|m| m == n).unwrap();
    // Root lies at the floor: the pelvis, its largest child subtree, is joint 0.
    assert_eq!(name(0), "Pelvis");
    // The feet hang from Root in the file; here they continue the legs (the nearest joint,
    // 0.44 below the knee, within the 0.5 of bones from the pelvis to it), toes with them.
    assert_eq!(target.tree.parents[joint("Foot.L")], Some(joint("Shin.L")));
    assert_eq!(target.tree.parents[joint("Foot.R")], Some(joint("Shin.R")));
    assert_eq!(target.tree.parents[joint("Toe.L")], Some(joint("Foot.L")));
    assert!(target.attached[joint("Foot.L")] && !target.attached[joint("Toe.L")]);
    // The floor root and the pole targets are left out.
    let left_out: Vec<&str> = target
        .left_out
        .iter()
        .map(|&k| asset.nodes[k].name.as_str())
        .collect();
    assert_eq!(left_out, ["Root", "PoleTarget.L", "PoleTarget.R"]);
    assert_eq!(target.tree.len(), IK_RIG.len() - 3);
    for (j, p) in target.tree.parents.iter().enumerate() {
        assert!(p.is_none_or(|p| p < j), "parents first: {j} {p:?}");
    }
    assert_eq!(target.tree.feet(), Some([joint("Toe.L"), joint("Toe.R")]));
    // The rest positions are the nodes' world positions.
    let at = |n: &str| DVec3::from_array(IK_RIG.iter().find(|(m, _, _)| *m == n).unwrap().2);
    assert!((target.tree.positions[joint("Foot.L")] - at("Foot.L")).length() < 1e-12);
}

#[test]
fn a_far_joint_is_not_attached_and_a_body_joint_is_never_moved() {
    // A helper without a helper's name, 1.2 in front of the knee (0.5 of bones from the
    // pelvis): too far from every joint of the body to be part of it.
    let mut nodes = IK_RIG.to_vec();
    nodes.push(("Bone_7", "Root", [0.1, 0.5, 1.2]));
    let asset = asset_of(&nodes, "far.glb");
    let target = GltfTarget::from_asset(&asset).unwrap();
    assert!(target.tree.names.iter().all(|n| n != "Bone_7"));
    // A rig whose top joint is the pelvis keeps every joint where it is.
    let plain: Vec<_> = IK_RIG[1..16]
        .iter()
        .map(|&(n, p, x)| (n, if p == "Root" { "" } else { p }, x))
        .collect();
    let target = GltfTarget::from_asset(&asset_of(&plain, "plain.glb")).unwrap();
    assert_eq!(target.tree.len(), 15);
    assert!(target.attached.iter().all(|a| !a) && target.left_out.is_empty());
}

/// A source pose: every bone turned by its own rotation, the root moved.
fn some_pose(skeleton: &Skeleton, t: f64) -> LocalPose {
    let mut local = LocalPose::rest(skeleton.len());
    for (k, q) in local.rotations.iter_mut().enumerate() {
        let k = k as f64;
        *q = DQuat::from_euler(
            glam::EulerRot::ZYX,
            0.2 * (t + k).sin(),
            0.15 * (0.7 * t - k).cos(),
            0.3 * (1.3 * t + 0.5 * k).sin(),
        );
    }
    local.root_translation = DVec3::new(3.0 * t, 0.5 * t.sin(), -t);
    local
}

/// The IK rig driven by the CMU-named source, and both.
fn ik_drive() -> (GltfAsset, Skeleton, GltfDrive) {
    let asset = asset_of(&IK_RIG, "ik.glb");
    let skeleton = source();
    let target = GltfTarget::from_asset(&asset).unwrap();
    let drive = GltfDrive::new(&skeleton, target, &asset.path, None).unwrap();
    (asset, skeleton, drive)
}

#[test]
fn ik_feet_continue_their_shin_along_the_source_shin() {
    let (asset, skeleton, drive) = ik_drive();
    let joint = |n: &str| drive.target.tree.names.iter().position(|m| m == n).unwrap();
    let foot = joint("Foot.L");
    // Matched by names: the foot's start is the end of ltibia.
    let ankle = bone(&skeleton, "ltibia");
    assert_eq!(drive.correspondence.source_of_target[foot], Some(ankle));
    // The legs' ratio by hand: the target pelvis at 1.0 above its lowest joint (the toes,
    // 0.02); the source root 2 sin(26.6°)... computed from its own rest joints instead.
    let rest = skeleton.rest_joints();
    let lowest = rest.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    let s = (1.0 - 0.02) / (rest[0].y - lowest);
    assert!((drive.rig.scale() - s).abs() < 1e-12);

    let plain = Rig::unadapted(&skeleton);
    let root = RootPlacement::with_first_root(&drive.rig, skeleton.root_position, RootMotion::Full);
    let (mut pose, mut own) = (drive.rig.new_pose(), plain.new_pose());
    let mut nodes = asset.new_pose();
    for t in [0.0, 0.4, 1.7, 3.1] {
        let local = some_pose(&skeleton, t);
        drive.rig.pose(&local, &root, &mut pose);
        plain.pose_with_root(&local, skeleton.root_position, &mut own);
        // At the end of the leg it hangs beside (docs/math.md §11.7.3): the knee plus the
        // target's rest shin length along the source's shin.
        let knee = drive.target.tree.parents[foot].unwrap();
        let tree = &drive.target.tree.positions;
        let shin = own.ends[ankle] - own.ends[bone(&skeleton, "lfemur")];
        let want = pose.ends[knee] + (tree[foot] - tree[knee]).length() * shin.normalize();
        assert!((pose.ends[foot] - want).length() < 1e-12, "t {t}");
        drive.node_globals(&asset, &pose, &mut nodes);
        let node = drive.target.nodes[foot];
        let at = nodes.global[node].transform_point3(DVec3::ZERO);
        assert!((at - want).length() < 1e-12, "t {t}: {at} {want}");
        // The foot node turns with its bone to the toes, which follows the source's foot
        // bone: the rest toe offset, carried by the foot node, points along it.
        let lfoot = bone(&skeleton, "lfoot");
        let rest = asset.new_pose().global;
        let rest_toe = rest[drive.target.nodes[joint("Toe.L")]].transform_point3(DVec3::ZERO);
        let local_toe = rest[node].inverse().transform_point3(rest_toe);
        let posed = nodes.global[node].transform_point3(local_toe) - at;
        let want = own.ends[lfoot] - own.ends[ankle];
        assert!(angle_between(posed, want) < 1e-9, "t {t}");
        // A prop under the foot rides with it; the pole targets stay at rest.
        let prop = asset.nodes.len() - 1;
        let expected = nodes.global[node] * asset.nodes[prop].rest.matrix();
        assert!(nodes.global[prop].abs_diff_eq(expected, 1e-12));
        let pole = asset
            .nodes
            .iter()
            .position(|n| n.name == "PoleTarget.L")
            .unwrap();
        assert_eq!(nodes.global[pole], asset.new_pose().global[pole]);
    }
}

#[test]
fn every_driven_node_carries_its_bone_along_the_source_chord() {
    let (asset, skeleton, drive) = ik_drive();
    let chords = drive.rig.cross_chords().unwrap();
    let plain = Rig::unadapted(&skeleton);
    let root = RootPlacement::with_first_root(&drive.rig, skeleton.root_position, RootMotion::Full);
    let (mut pose, mut own) = (drive.rig.new_pose(), plain.new_pose());
    let mut nodes = asset.new_pose();
    let rest = asset.new_pose().global;
    let tree = &drive.target.tree;
    let mut checked = 0;
    for t in [0.3, 2.2] {
        let local = some_pose(&skeleton, t);
        drive.rig.pose(&local, &root, &mut pose);
        plain.pose_with_root(&local, skeleton.root_position, &mut own);
        drive.node_globals(&asset, &pose, &mut nodes);
        for (c, chord) in chords.iter().enumerate() {
            let (Some((from, to)), Some(j)) = (chord, tree.parents[c]) else {
                continue;
            };
            if drive.target.attached[c] {
                continue;
            }
            // The child's rest position carried by the parent node's world matrix.
            let (pn, cn) = (drive.target.nodes[j], drive.target.nodes[c]);
            let child_in_parent = rest[pn].inverse().transform_point3(tree.positions[c]);
            let carried = nodes.global[pn].transform_point3(child_in_parent);
            let start = nodes.global[pn].transform_point3(DVec3::ZERO);
            let want = own.ends[*to] - own.ends[*from];
            let parent_turns_with_child = matches!(drive.turns[j], Turn::Child(k) if k == c);
            if parent_turns_with_child {
                assert!(angle_between(carried - start, want) < 1e-9, "{c}");
                checked += 1;
            }
            // The child node itself sits at the end of the bone.
            let end = nodes.global[cn].transform_point3(DVec3::ZERO);
            assert!(angle_between(end - start, want) < 1e-9, "{c}");
        }
    }
    assert!(checked >= 16, "{checked}");
}

#[test]
fn no_legs_and_no_skin_are_errors_naming_the_file() {
    // The upper body only.
    let upper: Vec<_> = IK_RIG[1..16]
        .iter()
        .filter(|(n, _, _)| !n.contains("Thigh") && !n.contains("Shin"))
        .map(|&(n, p, x)| (n, if p == "Root" { "" } else { p }, x))
        .collect();
    let asset = asset_of(&upper, "bust.glb");
    let target = GltfTarget::from_asset(&asset).unwrap();
    let error = GltfDrive::new(&source(), target, &asset.path, None).unwrap_err();
    let text = error.to_string();
    assert!(text.starts_with("bust.glb: no left leg found"), "{text}");

    let mut rigid = asset_of(&IK_RIG, "rigid.glb");
    rigid.skins.clear();
    let text = GltfTarget::from_asset(&rigid).unwrap_err().to_string();
    assert!(
        text.starts_with("rigid.glb: the file has no skin"),
        "{text}"
    );
}

#[test]
fn a_rig_facing_away_is_turned_about_y_to_face_z() {
    // The IK rig turned half round: its left (named .L) at -x, its toes pointing to -z: the
    // toes tell the front.
    let turned: Vec<_> = IK_RIG
        .iter()
        .map(|&(n, p, [x, y, z])| (n, p, [-x, y, -z]))
        .collect();
    let asset = asset_of(&turned, "turned.glb");
    let target = GltfTarget::from_asset(&asset).unwrap();
    let plain = GltfTarget::from_asset(&asset_of(&IK_RIG, "ik.glb")).unwrap();
    // The tree is the unturned rig's, up stays up.
    assert_eq!(target.tree.names, plain.tree.names);
    for (a, b) in target.tree.positions.iter().zip(&plain.tree.positions) {
        assert!((*a - *b).length() < 1e-12, "{a} {b}");
    }
    assert!((target.facing * DVec3::NEG_Z - DVec3::Z).length() < 1e-12);
    assert!((target.facing * DVec3::Y - DVec3::Y).length() < 1e-12);
    // Without toes (the feet the lowest leaves, hanging straight below the knees), the names
    // tell the sides; without either, glTF's +z front is kept.
    let toeless: Vec<_> = turned
        .iter()
        .copied()
        .filter(|(n, _, _)| !n.starts_with("Toe"))
        .collect();
    let target = GltfTarget::from_asset(&asset_of(&toeless, "toeless.glb")).unwrap();
    assert!((target.facing * DVec3::NEG_Z - DVec3::Z).length() < 1e-12);
    let mut unnamed = asset_of(&toeless, "unnamed.glb");
    for (i, node) in unnamed.nodes.iter_mut().enumerate() {
        node.name = format!("Bone_{i}");
    }
    let target = GltfTarget::from_asset(&unnamed).unwrap();
    assert!((target.facing * DVec3::Z - DVec3::Z).length() < 1e-12);
}
