//! The ASF rest pose against facts from docs/formats.md, "CMU's skeletons" (subject 07 stands 26.78
//! units from toes to head joint; T-pose, Y up, facing +Z, the character's left at +X).

mod common;

use marionette::formats::asf::Asf;
use marionette::rig::Skeleton;

fn subject_07(dir: &std::path::Path) -> Skeleton {
    let asf = Asf::load(&dir.join("mocap/07.asf")).unwrap();
    Skeleton::from_asf(&asf).unwrap()
}

#[test]
fn subject_07_stands_26_78_units_from_toes_to_head() {
    let dir = require_shared_data!();
    let skeleton = subject_07(&dir);
    let joints = skeleton.rest_joints();
    let at = |name: &str| joints[skeleton.bone_index(name).unwrap()];
    let lowest_toe = at("ltoes").y.min(at("rtoes").y);
    let height = at("head").y - lowest_toe;
    assert!((height - 26.78).abs() < 0.01, "toes to head: {height}");
    // 1.512 m with the CMU factor.
    assert!((height * skeleton.meters_per_unit - 1.512).abs() < 0.001);
}

#[test]
fn subject_07_rests_in_a_t_pose_with_the_left_at_plus_x() {
    let dir = require_shared_data!();
    let skeleton = subject_07(&dir);
    let joints = skeleton.rest_joints();
    let at = |name: &str| joints[skeleton.bone_index(name).unwrap()];
    // Left hip, knee, hand at +x; right ones at -x.
    for (left, right) in [
        ("lfemur", "rfemur"),
        ("lhumerus", "rhumerus"),
        ("lfingers", "rfingers"),
    ] {
        assert!(at(left).x > 0.0 && at(right).x < 0.0, "{left} {right}");
    }
    // T-pose: the arms are horizontal, at shoulder height.
    for arm in [
        "lhumerus", "lradius", "lwrist", "rhumerus", "rradius", "rwrist",
    ] {
        let bone = &skeleton.bones[skeleton.bone_index(arm).unwrap()];
        assert!(bone.direction.y.abs() < 1e-6, "{arm} is not horizontal");
    }
    // Y up: the head is above the root and the toes below it.
    assert!(at("head").y > 0.0 && at("ltoes").y < 0.0);
}

#[test]
fn subject_07_toes_point_to_plus_z() {
    let dir = require_shared_data!();
    let skeleton = subject_07(&dir);
    let joints = skeleton.rest_joints();
    for (foot, toes) in [("lfoot", "ltoes"), ("rfoot", "rtoes")] {
        let step =
            joints[skeleton.bone_index(toes).unwrap()] - joints[skeleton.bone_index(foot).unwrap()];
        assert!(step.z > 0.99 * step.length(), "{toes}: {step:?}");
    }
}
