//! Made-up skeletons against hand-written correspondences: a CMU-named source (its ASF built
//! from joint positions), Mixamo-named and `Bone_N`-named targets of other proportions and
//! other joint counts.

use std::path::Path;
use std::sync::LazyLock;

use glam::DVec3;

use super::*;
use crate::rig::testing::{JointRow, Spec, asf, joint_table};

/// (name, parent, rest position) per joint, root first, left = +x, metres.
type Joints = [JointRow];

/// A CMU-named skeleton's joints: joint k at the end of ASF bone k.
static CMU: LazyLock<Vec<JointRow>> = LazyLock::new(|| joint_table(include_str!("cmu.joints")));

/// Mixamo's joints (at segment starts), another spine and no clavicle-end joint; the names
/// without their `mixamorig:` prefix, which [`mixamo`] adds.
static MIXAMO: LazyLock<Vec<JointRow>> =
    LazyLock::new(|| joint_table(include_str!("mixamo.joints")));

/// A 17-joint skeleton in the manner of Human3.6M's (the arms branching from the chest at
/// shoulder height, a neck joint at the base of the head, the head top as the last spine
/// joint; stockier, the knees bent forward); named here for reading, its names are replaced by `Bone_N` in the tests.
static SEVENTEEN: LazyLock<Vec<JointRow>> =
    LazyLock::new(|| joint_table(include_str!("seventeen.joints")));

fn tree(joints: &Joints, naming: Naming) -> JointTree {
    let index = |name: &str| joints.iter().position(|(n, _, _)| *n == name);
    JointTree {
        names: joints.iter().map(|(n, _, _)| n.to_string()).collect(),
        parents: joints.iter().map(|(_, p, _)| index(p)).collect(),
        positions: joints
            .iter()
            .map(|(_, _, p)| DVec3::from_array(*p))
            .collect(),
        naming,
    }
}

/// The Mixamo joints as Mixamo names them, `mixamorig:` first.
fn mixamo() -> JointTree {
    let mut t = tree(&MIXAMO, Naming::JointStart);
    t.names = t.names.iter().map(|n| format!("mixamorig:{n}")).collect();
    t
}

fn unnamed(joints: &Joints) -> JointTree {
    let mut t = tree(joints, Naming::JointStart);
    t.names = (0..t.len()).map(|j| format!("Bone_{j}")).collect();
    t
}

/// The CMU joints as an ASF skeleton (each bone from its parent's joint to its own), through
/// [`JointTree::from_skeleton`].
fn cmu_source() -> JointTree {
    source_of(&CMU)
}

/// CMU-named `joints` as an ASF skeleton, as [`cmu_source`].
fn source_of(joints: &Joints) -> JointTree {
    let at = |name: &str| DVec3::from_array(joints.iter().find(|(n, _, _)| *n == name).unwrap().2);
    let offsets: Vec<([f64; 3], f64)> = joints[1..]
        .iter()
        .map(|(name, parent, _)| {
            let v = at(name) - at(parent);
            (v.normalize().to_array(), v.length())
        })
        .collect();
    let specs: Vec<Spec> = joints[1..]
        .iter()
        .zip(&offsets)
        .map(|((name, parent, _), (d, l))| Spec::bone(name, parent, *d).length(*l))
        .collect();
    let mut asf = asf(&specs);
    asf.root.position = at("root");
    let skeleton = Skeleton::from_asf(&asf).unwrap();
    let t = JointTree::from_skeleton(&skeleton);
    assert_eq!(
        t.names,
        joints.iter().map(|(n, _, _)| *n).collect::<Vec<_>>()
    );
    t
}

/// `expected` as (target name, source name or `-`) against the correspondence.
fn check(c: &Correspondence, target: &JointTree, source: &JointTree, expected: &[(&str, &str)]) {
    assert_eq!(expected.len(), target.len(), "every target joint listed");
    for (j, (t, s)) in expected.iter().enumerate() {
        assert_eq!(target.names[j], *t);
        let got = c.source_of_target[j].map_or("-", |k| source.names[k].as_str());
        assert_eq!(got, *s, "target joint {j} `{t}`");
    }
}

#[test]
fn mixamo_names_onto_cmu_bones() {
    let source = cmu_source();
    let target = mixamo();
    let c = Correspondence::infer(&target, &source, Path::new("t.out")).unwrap();
    let side = |l: &str| {
        [
            ("UpLeg", format!("{l}hipjoint")),
            ("Leg", format!("{l}femur")),
            ("Foot", format!("{l}tibia")),
            ("ToeBase", format!("{l}foot")),
            ("Toe_End", format!("{l}toes")),
        ]
    };
    let mut expected: Vec<(String, String)> = vec![("mixamorig:Hips".into(), "root".into())];
    for (l, word) in [("l", "Left"), ("r", "Right")] {
        for (part, bone) in side(l) {
            expected.push((format!("mixamorig:{word}{part}"), bone));
        }
    }
    for (t, s) in [
        ("Spine", "lowerback"),
        ("Spine1", "upperback"),
        // Between upperback's and thorax's ends there is no CMU joint.
        ("Spine2", "-"),
        ("Neck", "thorax"),
        ("Head", "upperneck"),
        ("HeadTop_End", "head"),
    ] {
        expected.push((format!("mixamorig:{t}"), s.into()));
    }
    for (l, word) in [("l", "Left"), ("r", "Right")] {
        // Mixamo's shoulder joint is where CMU's clavicle starts: the thorax's end, on the spine.
        expected.push((format!("mixamorig:{word}Shoulder"), "-".into()));
        for (part, bone) in [
            ("Arm", "clavicle"),
            ("ForeArm", "humerus"),
            ("Hand", "radius"),
            ("HandIndex1", "hand"),
        ] {
            expected.push((format!("mixamorig:{word}{part}"), format!("{l}{bone}")));
        }
    }
    let expected: Vec<(&str, &str)> = expected
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    check(&c, &target, &source, &expected);
    assert_eq!(c.found[2], Some(Found::Names));
    assert_eq!(c.found[5], Some(Found::Geometry), "LeftToe_End has no role");
}

#[test]
fn cmu_names_onto_cmu_bones_of_other_proportions_are_the_identity() {
    let source = cmu_source();
    let mut target = tree(&CMU, Naming::BoneEnd);
    for p in &mut target.positions {
        *p *= DVec3::new(1.3, 0.8, 1.0);
    }
    let c = Correspondence::infer(&target, &source, Path::new("t.out")).unwrap();
    let names: Vec<(&str, &str)> = CMU.iter().map(|(n, _, _)| (*n, *n)).collect();
    let mut expected = names.clone();
    // The thumbs lie on no chain: unmatched, they follow the wrist.
    for e in &mut expected {
        if e.0.ends_with("thumb") {
            e.1 = "-";
        }
    }
    check(&c, &target, &source, &expected);
}

#[test]
fn seventeen_unnamed_joints_onto_cmu_bones_by_geometry() {
    let source = cmu_source();
    let target = unnamed(&SEVENTEEN);
    let c = Correspondence::infer(&target, &source, Path::new("t.out")).unwrap();
    let by_reading: [&str; 17] = [
        "root",
        "lhipjoint",
        "lfemur",
        "ltibia",
        "rhipjoint",
        "rfemur",
        "rtibia",
        "upperback",
        "thorax",
        // The 17's neck sits at the base of the head (as Human3.6M's neck/nose joint does).
        "upperneck",
        "head",
        "lclavicle",
        "lhumerus",
        "lradius",
        "rclavicle",
        "rhumerus",
        "rradius",
    ];
    let names: Vec<String> = (0..17).map(|j| format!("Bone_{j}")).collect();
    let expected: Vec<(&str, &str)> = names.iter().map(String::as_str).zip(by_reading).collect();
    check(&c, &target, &source, &expected);
    assert!(c.found.iter().all(|f| *f == Some(Found::Geometry)));
    assert_eq!(c.chain_of_target[13], Some(Chain::LeftArm));
    assert_eq!(c.chain_of_target[6], Some(Chain::RightLeg));
}

#[test]
fn seventeen_unnamed_joints_onto_mixamo_joints() {
    // A BVH-like source named at segment starts; the ankles go to the feet's starts.
    let source = mixamo();
    let target = unnamed(&SEVENTEEN);
    let c = Correspondence::infer(&target, &source, Path::new("t.out")).unwrap();
    let by_reading = [
        "Hips",
        "LeftUpLeg",
        "LeftLeg",
        "LeftFoot",
        "RightUpLeg",
        "RightLeg",
        "RightFoot",
        "Spine1",
        "Spine2",
        "Head",
        "HeadTop_End",
        "LeftArm",
        "LeftForeArm",
        "LeftHand",
        "RightArm",
        "RightForeArm",
        "RightHand",
    ];
    let names: Vec<String> = (0..17).map(|j| format!("Bone_{j}")).collect();
    let full: Vec<String> = by_reading
        .iter()
        .map(|n| format!("mixamorig:{n}"))
        .collect();
    let expected: Vec<(&str, &str)> = names
        .iter()
        .map(String::as_str)
        .zip(full.iter().map(String::as_str))
        .collect();
    check(&c, &target, &source, &expected);
}

#[test]
fn a_target_without_legs_is_an_error_naming_it() {
    let source = cmu_source();
    // Only the spine and arms of the 17-joint skeleton: nothing below the root.
    let mut target = unnamed(&SEVENTEEN);
    for p in &mut target.positions[1..7] {
        p.y = 1.6;
    }
    let error = Correspondence::infer(&target, &source, Path::new("legless.out")).unwrap_err();
    let text = error.to_string();
    assert!(text.starts_with("legless.out: no left leg found"), "{text}");
}

#[test]
fn a_joint_map_overrides_and_a_missing_bone_names_file_and_line() {
    let source = cmu_source();
    let target = unnamed(&SEVENTEEN);
    let mut c = Correspondence::infer(&target, &source, Path::new("t.out")).unwrap();
    let text = "# my map\nBone_13 lwrist\n9 -  # leave the neck alone\n";
    c.apply_joint_map(text, Path::new("map.txt"), &target, &source)
        .unwrap();
    assert_eq!(
        c.source_of_target[13],
        source.names.iter().position(|n| n == "lwrist")
    );
    assert_eq!(c.found[13], Some(Found::JointMap));
    assert_eq!(c.source_of_target[9], None);
    let bad = "Bone_1 lhipjoint\nBone_2 lfemurr\n";
    let error = c
        .apply_joint_map(bad, Path::new("map.txt"), &target, &source)
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with("map.txt:2: the source skeleton has no bone `lfemurr`"),
        "{error}"
    );
    let error = c
        .apply_joint_map("Bone_99 lfemur\n", Path::new("map.txt"), &target, &source)
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with("map.txt:1: the target skeleton has no joint `Bone_99`"),
        "{error}"
    );
}

#[test]
fn the_printed_joint_map_reads_back_to_the_same_correspondence() {
    let source = cmu_source();
    let target = unnamed(&SEVENTEEN);
    let inferred = Correspondence::infer(&target, &source, Path::new("t.out")).unwrap();
    let text = inferred.to_joint_map(&target, &source);
    assert!(
        text.contains("Bone_13 lradius # joint 13, left arm, geometry"),
        "{text}"
    );
    let mut read = inferred.clone();
    read.source_of_target = vec![None; target.len()];
    read.apply_joint_map(&text, Path::new("printed.txt"), &target, &source)
        .unwrap();
    assert_eq!(read.source_of_target, inferred.source_of_target);
}

#[test]
fn an_ankle_within_reach_is_paired_rather_than_left_out_for_the_toe() {
    // The legs of 02.asf over its leg length (ankle 0.966 below the root, the ball and the toe
    // tip 0.17 and 0.24 forward on the floor) and of CesiumMan (a high ankle, 0.902 below, and
    // a short foot, its toe 0.04 forward). Leaving the ankle out (0.2) for the toe on the
    // capture's ankle (0.034) once cost 0.234 against 0.237 for the two pairs (0.078, then
    // 0.129 + 0.03 for the toe on the ball, a minor point); leaving a joint out now costs more
    // than any pair, so both are paired in order.
    let mut joints = CMU.to_vec();
    for (name, _, p) in joints.iter_mut() {
        let (x, y, z) = match name.trim_start_matches(['l', 'r']) {
            "hipjoint" => (0.1, -0.110, 0.038),
            "femur" => (0.12, -0.547, 0.038),
            "tibia" => (0.12, -0.966, 0.038),
            "foot" => (0.12, -0.999, 0.170),
            "toes" => (0.12, -1.0, 0.238),
            _ => continue,
        };
        let x = if name.starts_with('l') { x } else { -x };
        *p = [x, 1.0 + y, z];
    }
    let source = source_of(&joints);
    let leg: &Joints = &[
        ("pelvis", "", [0.0, 1.0, 0.0]),
        ("hip_l", "pelvis", [0.07, 0.901, 0.036]),
        ("knee_l", "hip_l", [0.08, 0.503, 0.104]),
        ("ankle_l", "knee_l", [0.08, 0.098, -0.007]),
        ("toe_l", "ankle_l", [0.08, 0.0, 0.041]),
        ("hip_r", "pelvis", [-0.07, 0.901, 0.036]),
        ("knee_r", "hip_r", [-0.08, 0.503, 0.104]),
        ("ankle_r", "knee_r", [-0.08, 0.098, -0.007]),
        ("toe_r", "ankle_r", [-0.08, 0.0, 0.041]),
        ("spine", "pelvis", [0.0, 1.3, 0.0]),
        ("head", "spine", [0.0, 1.7, 0.0]),
    ];
    let target = unnamed(leg);
    let c = Correspondence::infer(&target, &source, Path::new("t.out")).unwrap();
    let got = |j: usize| c.source_of_target[j].map(|k| source.names[k].as_str());
    assert_eq!(
        [got(3), got(4), got(7), got(8)],
        [Some("ltibia"), Some("lfoot"), Some("rtibia"), Some("rfoot")]
    );
}
