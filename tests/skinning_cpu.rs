//! CPU skinning: the 4-largest weight rule and LBS against hand calculations.

use glam::{DMat4, DVec3};
use marionette::skin::Influences;
use marionette::skin::influences::{influences_for_row, nearest_segment, top4, truncated_mass};
use marionette::skin::lbs::{skin_normal, skin_point};

fn close(a: DVec3, b: DVec3) -> bool {
    a.distance(b) < 1e-12
}

#[test]
fn lbs_blends_two_bones_as_hand_computed() {
    // Bone 0 stays; bone 1 turns 90° about +Z around its start (1, 0, 0):
    // S1 = T(1,0,0) Rz(90°) T(-1,0,0). Point (2,0,0): S0 p = (2,0,0), S1 p = (1,1,0);
    // half and half gives (1.5, 0.5, 0).
    let s1 = DMat4::from_translation(DVec3::X)
        * DMat4::from_rotation_z(std::f64::consts::FRAC_PI_2)
        * DMat4::from_translation(-DVec3::X);
    let palette = [DMat4::IDENTITY, s1];
    let half = Influences {
        bones: [0, 1, 0, 0],
        weights: [0.5, 0.5, 0.0, 0.0],
    };
    assert!(close(
        skin_point(DVec3::new(2.0, 0.0, 0.0), &half, &palette),
        DVec3::new(1.5, 0.5, 0.0)
    ));
    let rigid = Influences {
        bones: [1, 0, 0, 0],
        weights: [1.0, 0.0, 0.0, 0.0],
    };
    assert!(close(
        skin_point(DVec3::new(2.0, 0.0, 0.0), &rigid, &palette),
        DVec3::new(1.0, 1.0, 0.0)
    ));
    // The normal +X of a fully bone-1 vertex turns to +Y.
    assert!(close(skin_normal(DVec3::X, &rigid, &palette), DVec3::Y));
    // A point at the joint itself does not move under either bone.
    assert!(close(skin_point(DVec3::X, &half, &palette), DVec3::X));
}

#[test]
fn top4_keeps_the_four_largest_and_renormalises() {
    let row = [0.05, 0.3, 0.1, 0.2, 0.15, 0.2];
    let best = top4(&row).expect("positive row");
    let columns: Vec<usize> = best.iter().map(|b| b.0).collect();
    // 0.3, then the 0.2 tie (columns 3 and 5: lower first), then 0.15.
    assert_eq!(columns, vec![1, 3, 5, 4]);
    let sum = 0.3 + 0.2 + 0.2 + 0.15;
    assert!((best[0].1 - 0.3 / sum).abs() < 1e-15);
    assert!((best.iter().map(|b| b.1).sum::<f64>() - 1.0).abs() < 1e-15);
}

#[test]
fn top4_breaks_ties_towards_the_lower_bone_index() {
    let row = [0.2; 6];
    let columns: Vec<usize> = top4(&row).expect("row").iter().map(|b| b.0).collect();
    assert_eq!(columns, vec![0, 1, 2, 3]);
}

#[test]
fn negative_weights_are_clamped_and_unused_slots_are_zero() {
    let row = [-0.0004, 0.6, 0.4];
    let inf = influences_for_row(&row, &[7, 8, 9], DVec3::ZERO, &[]);
    assert_eq!(inf.bones, [8, 9, 0, 0]);
    assert_eq!(inf.weights, [0.6, 0.4, 0.0, 0.0]);
}

#[test]
fn an_all_zero_row_binds_to_the_nearest_rest_segment() {
    let segments = [
        (DVec3::ZERO, DVec3::Y), // distance 1 from (1, 0.5, 0)
        (DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 0.4, 0.0)), // distance 0.1
        (DVec3::new(5.0, 0.0, 0.0), DVec3::new(6.0, 0.0, 0.0)),
    ];
    let p = DVec3::new(1.0, 0.5, 0.0);
    assert_eq!(nearest_segment(p, &segments), Some(1));
    let inf = influences_for_row(&[0.0, 0.0, 0.0], &[0, 1, 2], p, &segments);
    assert_eq!(inf.bones[0], 1);
    assert_eq!(inf.weights, [1.0, 0.0, 0.0, 0.0]);
}

#[test]
fn truncated_mass_is_what_the_four_largest_leave_out() {
    let row = [0.4, 0.2, 0.2, 0.1, 0.06, 0.04];
    assert!((truncated_mass(&row) - 0.1).abs() < 1e-12);
    assert_eq!(truncated_mass(&[0.0, 0.0]), 0.0);
}

#[test]
fn back_faces_are_culled_only_on_closed_outward_meshes() {
    use marionette::character::closed_and_outward;
    use marionette::formats::obj::ObjMesh;
    use std::path::Path;
    // A tetrahedron wound outwards (signed volume +1/6), the same flipped, and with a face missing.
    let v = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
    let outward = format!("{v}f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
    let inward = format!("{v}f 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n");
    let open = format!("{v}f 1 3 2\nf 1 2 4\nf 1 4 3\n");
    let parse = |t: &str| ObjMesh::parse(t, Path::new("tetra.obj")).expect("parses");
    assert!(closed_and_outward(&parse(&outward)));
    assert!(!closed_and_outward(&parse(&inward)));
    assert!(!closed_and_outward(&parse(&open)));
}

#[test]
fn view_colour_maps_hit_their_published_end_points() {
    use marionette::render::colors::{categorical, viridis};
    use marionette::render::views::dominant_column;
    // matplotlib's viridis starts at #440154 and ends at #fde725.
    assert_eq!(viridis(0.0), [0x44, 0x01, 0x54]);
    assert_eq!(viridis(1.0), [0xfd, 0xe7, 0x25]);
    assert_eq!(viridis(f64::NAN), viridis(0.0));
    // Neighbouring bones never share a colour.
    for k in 0..40 {
        assert_ne!(categorical(k), categorical(k + 1));
    }
    assert_eq!(
        dominant_column(&[0.1, 0.5, 0.5, 0.2]),
        1,
        "ties go to the lower column"
    );
}
