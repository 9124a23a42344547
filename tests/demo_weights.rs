//! The demo's skinning weights (issue 6, "Rig and weights"): bone heat rows that sum to one,
//! each body part bound to its own bones, varying smoothly over the mesh.

use std::sync::OnceLock;

use glam::DVec3;
use marionette::demo::DemoCharacter;
use marionette::demo::character::WeightsSource;

fn character() -> &'static DemoCharacter {
    static CHARACTER: OnceLock<DemoCharacter> = OnceLock::new();
    CHARACTER.get_or_init(|| DemoCharacter::build().expect("the demo builds"))
}

/// Column of the bone ending at a fitted joint (joint_names.txt: column = joint - 1).
fn column(bone: &str) -> usize {
    character()
        .joint_map
        .by_bone(bone)
        .unwrap_or_else(|| panic!("no joint for {bone}"))
        .joint
        - 1
}

fn row(v: usize) -> &'static [f64] {
    character().attachment.row(v)
}

/// The vertex furthest along `direction`.
fn extreme(direction: DVec3) -> usize {
    let positions = &character().mesh.positions;
    (0..positions.len())
        .max_by(|&a, &b| {
            positions[a]
                .dot(direction)
                .total_cmp(&positions[b].dot(direction))
        })
        .unwrap()
}

#[test]
fn one_row_per_vertex_and_one_column_per_fitted_bone() {
    let c = character();
    assert_eq!(c.attachment.rows(), c.mesh.positions.len());
    assert_eq!(c.attachment.bones, c.fitted.joints.len() - 1);
    assert_eq!(c.attachment.bones, 28);
}

#[test]
fn the_weights_come_from_bone_heat() {
    assert_eq!(character().weights_source, WeightsSource::BoneHeat);
}

#[test]
fn rows_sum_to_one_and_are_never_negative() {
    // Pinocchio's rounding to 4 decimals leaves the sums within 0.0005 of 1 (docs/formats.md,
    // `attachment.out`). Bone heat gives full rows; the renderer keeps the 4 largest
    // (skin::influences).
    for v in 0..character().attachment.rows() {
        let r = row(v);
        let sum: f64 = r.iter().sum();
        assert!((sum - 1.0).abs() <= 0.0005, "vertex {v}: sum {sum}");
        assert!(r.iter().all(|&w| w >= 0.0), "vertex {v}: {r:?}");
    }
}

#[test]
fn extremities_follow_their_own_bones() {
    let top = row(extreme(DVec3::Y));
    assert!(top[column("head")] > 0.95, "top of the head: {top:?}");
    let left_tip = row(extreme(DVec3::X));
    let right_tip = row(extreme(-DVec3::X));
    assert!(left_tip[column("lfingers")] + left_tip[column("lhand")] > 0.95);
    assert!(right_tip[column("rfingers")] + right_tip[column("rhand")] > 0.95);
    let toe = row(extreme(DVec3::new(0.3, -1.0, 1.0)));
    assert!(
        toe[column("ltoes")] + toe[column("lfoot")] > 0.95,
        "toe: {toe:?}"
    );
}

#[test]
fn a_knee_blends_thigh_and_shin() {
    // Vertices at the height of the left knee joint, on the left leg: both bones count.
    let c = character();
    let knee = c.fitted.joints[c.joint_map.by_bone("lfemur").unwrap().joint].position;
    let near: Vec<usize> = (0..c.mesh.positions.len())
        .filter(|&v| {
            let p = c.mesh.positions[v];
            (p.y - knee.y).abs() < 0.1 && p.x > 0.0 && (p.x - knee.x).abs() < 2.0
        })
        .collect();
    assert!(!near.is_empty());
    for v in near {
        let (thigh, shin) = (row(v)[column("lfemur")], row(v)[column("ltibia")]);
        assert!(
            thigh > 0.2 && shin > 0.2,
            "vertex {v}: thigh {thigh}, shin {shin}"
        );
    }
}

#[test]
fn the_left_half_never_follows_the_right_limbs() {
    // A vertex well left of the middle (x > 10 cm) carries less than 10% of its weight on the
    // bones of the right arm (from the humerus on) and leg (from the femur on): no right bone is
    // visible from it, so only a little heat diffuses across the body. The clavicles and hip
    // joints start at the middle and may reach across.
    let c = character();
    let right: Vec<usize> = c
        .joint_map
        .entries
        .iter()
        .skip(1)
        .filter(|e| {
            let limb = [
                "rhumerus", "rradius", "rwrist", "rhand", "rfingers", "rfemur", "rtibia", "rfoot",
                "rtoes",
            ];
            limb.contains(&e.bone_name.as_str())
        })
        .map(|e| e.joint - 1)
        .collect();
    for (v, p) in c.mesh.positions.iter().enumerate() {
        if p.x * 0.0564444 > 0.1 {
            let across: f64 = right.iter().map(|&j| row(v)[j]).sum();
            assert!(
                across < 0.1,
                "vertex {v} at {p}: {across} on the right limbs"
            );
        }
    }
}

#[test]
fn weights_vary_smoothly_across_every_edge() {
    // Neighbouring vertices (about a centimetre apart) differ by at most 0.5 in any bone's weight,
    // and 99% of edges by at most 0.2, so the skin does not crease. Bone heat changes a
    // vertex's nearest visible bone abruptly in the thin hands, which is where the largest
    // steps are. The two hip joints count as one bone: both are rigid with the root, so which
    // one carries the weight cannot show.
    let c = character();
    let (l, r) = (column("lhipjoint"), column("rhipjoint"));
    let merged = |v: u32| {
        let mut w = row(v as usize).to_vec();
        w[l] += w[r];
        w[r] = 0.0;
        w
    };
    let mut steps = Vec::new();
    for t in &c.mesh.triangles {
        for e in 0..3 {
            let (a, b) = (merged(t[e]), merged(t[(e + 1) % 3]));
            for (j, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!(
                    (x - y).abs() <= 0.5,
                    "edge {}-{}: column {j} goes {x} -> {y}",
                    t[e],
                    t[(e + 1) % 3]
                );
            }
            steps.push(
                a.iter()
                    .zip(&b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max),
            );
        }
    }
    steps.sort_by(f64::total_cmp);
    let p99 = steps[steps.len() * 99 / 100];
    assert!(p99 <= 0.2, "99% of edges step by at most 0.2, found {p99}");
}
