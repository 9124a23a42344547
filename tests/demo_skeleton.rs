//! The demo skeleton (issue 6, "Skeleton"): CMU's bones, ids, hierarchy and dofs, CMU's
//! conventions, our own proportions, read through the ASF reader.

mod common;

use std::sync::OnceLock;

use marionette::demo::DemoCharacter;
use marionette::formats::{AngleUnit, Asf, Axis, Dof};
use marionette::rig::Skeleton;

/// Metres per ASF unit (docs/formats.md, "CMU's skeletons").
const METRES: f64 = 0.0564444;

fn asf() -> &'static Asf {
    static CHARACTER: OnceLock<DemoCharacter> = OnceLock::new();
    &CHARACTER
        .get_or_init(|| DemoCharacter::build().expect("the demo builds"))
        .asf
}

/// CMU's 30 bones in bonedata order (ids 1..=30) with their parents (`02.asf`).
const CMU: [(&str, &str); 30] = [
    ("lhipjoint", "root"),
    ("lfemur", "lhipjoint"),
    ("ltibia", "lfemur"),
    ("lfoot", "ltibia"),
    ("ltoes", "lfoot"),
    ("rhipjoint", "root"),
    ("rfemur", "rhipjoint"),
    ("rtibia", "rfemur"),
    ("rfoot", "rtibia"),
    ("rtoes", "rfoot"),
    ("lowerback", "root"),
    ("upperback", "lowerback"),
    ("thorax", "upperback"),
    ("lowerneck", "thorax"),
    ("upperneck", "lowerneck"),
    ("head", "upperneck"),
    ("lclavicle", "thorax"),
    ("lhumerus", "lclavicle"),
    ("lradius", "lhumerus"),
    ("lwrist", "lradius"),
    ("lhand", "lwrist"),
    ("lfingers", "lhand"),
    ("lthumb", "lwrist"),
    ("rclavicle", "thorax"),
    ("rhumerus", "rclavicle"),
    ("rradius", "rhumerus"),
    ("rwrist", "rradius"),
    ("rhand", "rwrist"),
    ("rfingers", "rhand"),
    ("rthumb", "rwrist"),
];

fn parent_name(asf: &Asf, i: usize) -> &str {
    asf.bones[i]
        .parent
        .map_or("root", |p| asf.bones[p].name.as_str())
}

#[test]
fn has_cmus_thirty_bones_ids_and_hierarchy() {
    let asf = asf();
    assert_eq!(asf.bones.len(), 30);
    for (i, (bone, &(name, parent))) in asf.bones.iter().zip(&CMU).enumerate() {
        assert_eq!(bone.name, name);
        assert_eq!(bone.id, Some(i as i64 + 1), "{name}");
        assert_eq!(parent_name(asf, i), parent, "{name}");
    }
    // docs/formats.md, "CMU's skeletons": thorax has three children, lwrist two.
    let children = |name: &str| asf.bones[asf.bone_index(name).unwrap()].children.len();
    assert_eq!(children("thorax"), 3);
    assert_eq!(children("lwrist"), 2);
}

#[test]
fn has_cmus_dofs_per_bone() {
    let asf = asf();
    let dofs = |name: &str| -> Vec<Dof> { asf.bones[asf.bone_index(name).unwrap()].dofs.clone() };
    assert!(dofs("lhipjoint").is_empty() && dofs("rhipjoint").is_empty());
    assert_eq!(dofs("lfemur"), [Dof::Rx, Dof::Ry, Dof::Rz]);
    assert_eq!(dofs("ltibia"), [Dof::Rx]);
    assert_eq!(dofs("lfoot"), [Dof::Rx, Dof::Rz]);
    assert_eq!(dofs("lclavicle"), [Dof::Ry, Dof::Rz]);
    assert_eq!(dofs("lwrist"), [Dof::Ry]);
    assert_eq!(dofs("lhand"), [Dof::Rx, Dof::Rz]);
    assert_eq!(dofs("lfingers"), [Dof::Rx]);
}

#[test]
fn matches_the_structure_of_a_real_cmu_skeleton() {
    // Names, ids, parents and dofs, bone by bone, as subject 02's ASF has them; no numbers.
    let dir = require_shared_data!();
    let cmu = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let ours = asf();
    assert_eq!(ours.bones.len(), cmu.bones.len());
    for (i, (a, b)) in ours.bones.iter().zip(&cmu.bones).enumerate() {
        assert_eq!(
            (&a.name, a.id, &a.dofs, a.limits.len()),
            (&b.name, b.id, &b.dofs, b.limits.len())
        );
        assert_eq!(parent_name(ours, i), parent_name(&cmu, i), "{}", a.name);
        assert_eq!(a.children.len(), b.children.len(), "{}", a.name);
    }
    assert_eq!(ours.root.order, cmu.root.order);
}

#[test]
fn uses_cmus_units_and_root() {
    let asf = asf();
    assert_eq!(asf.units.length, 0.45);
    assert_eq!(asf.units.angle, AngleUnit::Degrees);
    assert_eq!(
        asf.root.order,
        [Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz]
    );
    assert_eq!(asf.root.axis, [Axis::X, Axis::Y, Axis::Z]);
    assert_eq!(asf.root.position, glam::DVec3::ZERO);
    assert_eq!(asf.root.orientation, glam::DVec3::ZERO);
}

#[test]
fn rest_pose_is_a_t_pose_facing_plus_z_with_the_left_at_plus_x() {
    let skeleton = Skeleton::from_asf(asf()).unwrap();
    let rest = skeleton.rest_joints();
    let at = |name: &str| rest[skeleton.bone_index(name).unwrap()];
    // Arms straight out to the sides, level with the shoulders.
    for side in ["l", "r"] {
        let (shoulder, fingers) = (
            at(&format!("{side}clavicle")),
            at(&format!("{side}fingers")),
        );
        assert!((fingers.y - shoulder.y).abs() < 1e-9 && (fingers.z - shoulder.z).abs() < 1e-9);
    }
    assert!(at("lfingers").x > 0.5 / METRES && at("rfingers").x < -0.5 / METRES);
    assert!(at("lfemur").x > 0.0 && at("rfemur").x < 0.0);
    assert!(at("ltoes").z > at("ltibia").z + 0.1 / METRES);
    // Y up: the head on top, the toes at the bottom.
    let lowest = rest.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    assert_eq!(lowest, at("ltoes").y);
    assert!(rest.iter().all(|p| p.y <= at("head").y));
}

#[test]
fn stands_like_an_adult() {
    // Toes to head joint 1.5-1.8 m (subject 07 of CMU measures 1.512 m, docs/formats.md; the demo
    // is a little taller), the hip joints near half of it, thighs longer than shins' half.
    let skeleton = Skeleton::from_asf(asf()).unwrap();
    let rest = skeleton.rest_joints();
    let at = |name: &str| rest[skeleton.bone_index(name).unwrap()];
    let floor = at("ltoes").y;
    let height = (at("head").y - floor) * METRES;
    assert!((1.5..=1.8).contains(&height), "{height} m");
    let hip = (at("lhipjoint").y - floor) * METRES;
    assert!((0.45..=0.6).contains(&(hip / height)), "hip at {hip} m");
    let span = (at("lfingers").x - at("rfingers").x) * METRES;
    assert!((span / height - 1.0).abs() < 0.1, "span {span} m");
}
