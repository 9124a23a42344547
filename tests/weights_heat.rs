//! Bone heat weights on meshes built in code: the closed-mesh path, the two-bone cylinder,
//! and every error and fallback path (docs/weights.md, "Robustness").

use glam::DVec3;
use marionette::mesh::MeshError;
use marionette::skin::heat::{
    BoneHeatWeights, HeatError, HeatOptions, HeatWarning, VisibilityRule, bone_heat_weights,
};
use std::f64::consts::TAU;

const RADIUS: f64 = 0.3;
const LENGTH: f64 = 2.0;
const SEGMENTS: u32 = 24;
const RINGS: u32 = 41;

/// A closed cylinder along +Y from y = 0 to LENGTH, faces counter-clockwise seen from
/// outside: RINGS rings of SEGMENTS vertices, then the bottom and top cap centres.
fn cylinder(offset: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for r in 0..RINGS {
        let y = LENGTH * f64::from(r) / f64::from(RINGS - 1);
        for s in 0..SEGMENTS {
            let a = TAU * f64::from(s) / f64::from(SEGMENTS);
            p.push(offset + DVec3::new(RADIUS * a.cos(), y, RADIUS * a.sin()));
        }
    }
    let bottom = p.len() as u32;
    p.push(offset);
    let top = p.len() as u32;
    p.push(offset + DVec3::new(0.0, LENGTH, 0.0));
    let at = |r: u32, s: u32| r * SEGMENTS + s % SEGMENTS;
    let mut t = Vec::new();
    for r in 0..RINGS - 1 {
        for s in 0..SEGMENTS {
            let (a, b, c, d) = (at(r, s), at(r, s + 1), at(r + 1, s + 1), at(r + 1, s));
            t.push([a, c, b]);
            t.push([a, d, c]);
        }
    }
    for s in 0..SEGMENTS {
        t.push([bottom, at(0, s), at(0, s + 1)]);
        t.push([top, at(RINGS - 1, s + 1), at(RINGS - 1, s)]);
    }
    (p, t)
}

/// Two bones along the axis, symmetric about the middle: root (0, 0.1, 0) -> (0, 1, 0) ->
/// (0, 1.9, 0).
fn two_bone_rig(offset: DVec3) -> (Vec<DVec3>, Vec<Option<usize>>) {
    (
        [0.1, 1.0, 1.9]
            .iter()
            .map(|&y| offset + DVec3::new(0.0, y, 0.0))
            .collect(),
        vec![None, Some(0), Some(1)],
    )
}

fn weights_of(
    p: &[DVec3],
    t: &[[u32; 3]],
    joints: &[DVec3],
    parents: &[Option<usize>],
) -> BoneHeatWeights {
    bone_heat_weights(p, t, joints, parents, &HeatOptions::default()).unwrap()
}

/// Mean weight of bone `b` over ring `r` of the cylinder.
fn ring_mean(w: &BoneHeatWeights, r: u32, b: usize) -> f64 {
    (0..SEGMENTS)
        .map(|s| w.row((r * SEGMENTS + s) as usize)[b])
        .sum::<f64>()
        / f64::from(SEGMENTS)
}

/// Rows sum to 1 within Pinocchio's rounding (docs/formats.md, `attachment.out`: 1 +- 0.0005),
/// every value in [0, 1] and a multiple of 1e-4.
fn assert_rows_are_partitions_of_unity(w: &BoneHeatWeights) {
    for r in 0..w.rows.len() {
        let row = w.row(r);
        let sum: f64 = row.iter().sum();
        assert!((sum - 1.0).abs() <= 0.0005 + 1e-12, "row {r} sums to {sum}");
        for &x in row {
            assert!((0.0..=1.0).contains(&x), "row {r} has {x}");
            assert!(
                ((x * 1e4).round() - x * 1e4).abs() < 1e-6,
                "row {r}: {x} not rounded"
            );
        }
    }
}

#[test]
fn closed_cylinder_gets_one_row_per_vertex_that_sums_to_one() {
    let (p, t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    let w = weights_of(&p, &t, &j, &parents);
    assert_eq!(w.bones, 2);
    assert_eq!(w.rows, (0..p.len() as u32).collect::<Vec<_>>());
    assert!(w.warnings.is_empty(), "{:?}", w.warnings);
    assert_eq!(w.unseen_vertices, 0);
    assert_rows_are_partitions_of_unity(&w);
}

#[test]
fn two_bone_cylinder_weights_fall_monotonically_along_the_axis() {
    let (p, t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    let w = weights_of(&p, &t, &j, &parents);
    let lower: Vec<f64> = (0..RINGS).map(|r| ring_mean(&w, r, 0)).collect();
    for r in 1..RINGS as usize {
        assert!(
            lower[r] <= lower[r - 1],
            "ring {r}: {} > {}",
            lower[r],
            lower[r - 1]
        );
    }
    // Strictly across the joint, where the bones share the skin.
    for r in 15..=25 {
        assert!(lower[r] < lower[r - 1], "ring {r} is flat: {}", lower[r]);
    }
    assert!(lower[0] > 0.95 && lower[RINGS as usize - 1] < 0.05);
}

#[test]
fn symmetric_rig_splits_the_middle_ring_evenly_and_mirrors() {
    // The mesh and the rig are symmetric under y -> 2 - y, which swaps the bones (up to the
    // quad diagonals, which do not mirror).
    let (p, t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    let w = weights_of(&p, &t, &j, &parents);
    assert!((ring_mean(&w, RINGS / 2, 0) - 0.5).abs() < 0.01);
    for r in 0..RINGS {
        let mirrored = ring_mean(&w, RINGS - 1 - r, 1);
        assert!((ring_mean(&w, r, 0) - mirrored).abs() < 0.01, "ring {r}");
    }
}

#[test]
fn higher_stiffness_sharpens_the_transition() {
    let (p, t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    let ring = 14; // y = 0.7, below the joint: bone 0 dominates more as c grows.
    let mut previous = 0.0;
    for c in [0.3, 1.0, 3.0] {
        let options = HeatOptions {
            stiffness: c,
            ..HeatOptions::default()
        };
        let w = bone_heat_weights(&p, &t, &j, &parents, &options).unwrap();
        let here = ring_mean(&w, ring, 0);
        assert!(here > previous, "c = {c}: {here} <= {previous}");
        previous = here;
    }
}

#[test]
fn clockwise_faces_give_the_same_weights_with_a_warning() {
    let (p, t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    let flipped: Vec<[u32; 3]> = t.iter().map(|t| [t[0], t[2], t[1]]).collect();
    let a = weights_of(&p, &t, &j, &parents);
    let b = weights_of(&p, &flipped, &j, &parents);
    assert_eq!(b.warnings, vec![HeatWarning::InwardFacing]);
    assert_eq!(a.weights, b.weights);
}

#[test]
fn unreferenced_position_gets_no_row() {
    let (mut p, t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    p.insert(0, DVec3::new(5.0, 5.0, 5.0));
    let t: Vec<[u32; 3]> = t.iter().map(|t| t.map(|v| v + 1)).collect();
    let w = weights_of(&p, &t, &j, &parents);
    assert_eq!(w.rows, (1..p.len() as u32).collect::<Vec<_>>());
    assert_eq!(
        w.warnings,
        vec![HeatWarning::UnreferencedPositions { count: 1 }]
    );
}

#[test]
fn open_mesh_is_an_error_naming_a_boundary_edge() {
    let (p, mut t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    // Drop the top cap: the top ring's SEGMENTS edges become the boundary.
    t.retain(|t| !t.contains(&(RINGS * SEGMENTS + 1)));
    let e = bone_heat_weights(&p, &t, &j, &parents, &HeatOptions::default()).unwrap_err();
    match e {
        HeatError::Mesh(MeshError::OpenMesh { count, edge }) => {
            assert_eq!(count, SEGMENTS as usize);
            assert!(edge.iter().all(|&v| v >= (RINGS - 1) * SEGMENTS));
        }
        other => panic!("expected OpenMesh, got {other:?}"),
    }
    assert!(e_text(&p, &t, &j, &parents).contains("--allow-open"));
}

fn e_text(p: &[DVec3], t: &[[u32; 3]], j: &[DVec3], parents: &[Option<usize>]) -> String {
    bone_heat_weights(p, t, j, parents, &HeatOptions::default())
        .unwrap_err()
        .to_string()
}

#[test]
fn open_mesh_is_accepted_on_request_with_a_warning() {
    let (p, mut t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    t.retain(|t| !t.contains(&(RINGS * SEGMENTS + 1)));
    let options = HeatOptions {
        allow_open: true,
        ..HeatOptions::default()
    };
    let w = bone_heat_weights(&p, &t, &j, &parents, &options).unwrap();
    assert!(w.warnings.contains(&HeatWarning::OpenMeshAccepted {
        boundary_edges: SEGMENTS as usize
    }));
    assert_rows_are_partitions_of_unity(&w);
}

/// A fin, a third triangle on an edge, is accepted with a warning naming the edge (the
/// winding number and the heat equation are defined there); its two free edges make the mesh
/// open, which takes `allow_open` as any hole does.
#[test]
fn a_non_manifold_edge_is_accepted_with_a_warning() {
    let (mut p, mut t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    // A fin: a third triangle on the edge between vertices 0 and 1 of the bottom ring.
    p.push(DVec3::new(1.0, -0.5, 0.0));
    t.push([0, 1, p.len() as u32 - 1]);
    match bone_heat_weights(&p, &t, &j, &parents, &HeatOptions::default()) {
        Err(HeatError::Mesh(MeshError::OpenMesh { count: 2, .. })) => {}
        other => panic!("expected OpenMesh, got {other:?}"),
    }
    let options = HeatOptions {
        allow_open: true,
        ..HeatOptions::default()
    };
    let w = bone_heat_weights(&p, &t, &j, &parents, &options).unwrap();
    assert!(w.warnings.contains(&HeatWarning::NonManifoldAccepted {
        edges: 1,
        first: [0, 1]
    }));
    assert_rows_are_partitions_of_unity(&w);
}

/// One face wound against its neighbours is turned round with its piece: the weights are
/// those of the cylinder as built, with a warning.
#[test]
fn a_flipped_face_is_turned_round_with_a_warning() {
    let (p, t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    let mut flipped = t.clone();
    flipped[100] = [t[100][0], t[100][2], t[100][1]];
    let (a, b) = (
        weights_of(&p, &t, &j, &parents),
        weights_of(&p, &flipped, &j, &parents),
    );
    assert_eq!(b.warnings, vec![HeatWarning::Rewound { flipped: 1 }]);
    assert_eq!(a.weights, b.weights);
}

/// A Möbius strip cannot be wound consistently: still an orientation error, open mesh
/// allowed. Its 6 quads run round a ring; the last joins the top edge to the bottom.
#[test]
fn a_moebius_strip_is_an_orientation_error() {
    let n = 6u32;
    let p: Vec<DVec3> = (0..2 * n)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k % n) / f64::from(n);
            DVec3::new(a.cos(), if k < n { 0.2 } else { -0.2 }, a.sin())
        })
        .collect();
    let (top, bottom) = (|i: u32| i % n, |i: u32| n + i % n);
    let mut t = Vec::new();
    for i in 0..n - 1 {
        t.push([top(i), bottom(i), bottom(i + 1)]);
        t.push([top(i), bottom(i + 1), top(i + 1)]);
    }
    // The twist: top(n - 1) meets bottom(0), bottom(n - 1) meets top(0).
    t.push([top(n - 1), bottom(n - 1), top(0)]);
    t.push([top(n - 1), top(0), bottom(0)]);
    let (j, parents) = (
        vec![DVec3::new(-1.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0)],
        vec![None, Some(0)],
    );
    let options = HeatOptions {
        allow_open: true,
        ..HeatOptions::default()
    };
    match bone_heat_weights(&p, &t, &j, &parents, &options) {
        Err(HeatError::Mesh(MeshError::InconsistentOrientation { .. })) => {}
        other => panic!("expected InconsistentOrientation, got {other:?}"),
    }
}

#[test]
fn two_components_each_diffuse_their_own_heat() {
    // Cylinder A holds bone 0; cylinder B, 3 units along +X, holds the end of bone 1, which
    // runs from A's root joint into B.
    let (mut p, mut t) = cylinder(DVec3::ZERO);
    let (pb, tb) = cylinder(DVec3::new(3.0, 0.0, 0.0));
    let n = p.len() as u32;
    p.extend(pb);
    t.extend(tb.iter().map(|t| t.map(|v| v + n)));
    let j = vec![
        DVec3::new(0.0, 0.1, 0.0),
        DVec3::new(0.0, 1.9, 0.0),
        DVec3::new(3.0, 1.0, 0.0),
    ];
    let parents = vec![None, Some(0), Some(0)];
    let w = weights_of(&p, &t, &j, &parents);
    assert!(
        w.warnings
            .contains(&HeatWarning::SeveralComponents { count: 2 })
    );
    assert_rows_are_partitions_of_unity(&w);
    // No heat flows between components: B only ever sees bone 1.
    for r in n as usize..w.rows.len() {
        assert_eq!(w.row(r), &[0.0, 1.0], "row {r}");
    }
}

#[test]
fn component_that_sees_no_bone_takes_its_nearest_bone() {
    // A second cylinder with no bone inside, beside the top of A.
    let (mut p, mut t) = cylinder(DVec3::ZERO);
    let (pb, tb) = cylinder(DVec3::new(1.0, 1.5, 0.0));
    let n = p.len() as u32;
    p.extend(pb);
    t.extend(tb.iter().map(|t| t.map(|v| v + n)));
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    let w = weights_of(&p, &t, &j, &parents);
    assert!(w.warnings.contains(&HeatWarning::ComponentSeesNoBone {
        first_position: n as usize,
        vertices: n as usize,
    }));
    assert_rows_are_partitions_of_unity(&w);
    // Its top end (y 3.5) is nearest the upper bone, which ends at y 1.9.
    let top_centre = w.rows.len() - 1;
    assert_eq!(w.row(top_centre), &[0.0, 1.0]);
}

/// Splits the edge x -> y of triangle `tri` (x, y, z) at `m`, keeping the mesh closed and
/// manifold: (x, m, z), (m, y, z) and the triangle (x, y, m), which has zero area when `m`
/// lies on the edge.
fn split_with_flat_triangle(p: &mut Vec<DVec3>, t: &mut Vec<[u32; 3]>, tri: usize, m: DVec3) {
    let [x, y, z] = t[tri];
    let mi = p.len() as u32;
    p.push(m);
    t[tri] = [x, mi, z];
    t.push([mi, y, z]);
    t.push([x, y, mi]);
}

/// The largest difference between the weights of the first `rows` rows of `a` and `b`.
fn largest_difference(a: &BoneHeatWeights, b: &BoneHeatWeights, rows: usize) -> f64 {
    a.weights[..rows * a.bones]
        .iter()
        .zip(&b.weights)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn zero_area_triangle_is_guarded_with_a_warning() {
    let (p0, t0) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    let (mut p, mut t) = (p0.clone(), t0.clone());
    let tri = 10 * 2 * SEGMENTS as usize; // a triangle between rings 10 and 11
    let [x, y, _] = t[tri];
    let m = (p[x as usize] + p[y as usize]) / 2.0;
    split_with_flat_triangle(&mut p, &mut t, tri, m);
    let w = weights_of(&p, &t, &j, &parents);
    assert!(
        w.warnings
            .iter()
            .any(|w| matches!(w, HeatWarning::DegenerateTriangles { count: 1, .. })),
        "{:?}",
        w.warnings
    );
    assert_rows_are_partitions_of_unity(&w);
    // The surface is the same; only its triangulation changed, locally.
    let plain = weights_of(&p0, &t0, &j, &parents);
    assert!(largest_difference(&w, &plain, p0.len()) < 0.01);
}

#[test]
fn sliver_triangle_keeps_the_system_solvable() {
    // The split point 1e-9 off the edge, inward: a sliver with angles of about 1e-8 rad,
    // whose cotangents (about 1e8) would make the system indefinite if clamped one by one.
    let (p0, t0) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    let (mut p, mut t) = (p0.clone(), t0.clone());
    let tri = 10 * 2 * SEGMENTS as usize;
    let [x, y, _] = t[tri];
    let mid = (p[x as usize] + p[y as usize]) / 2.0;
    let m = mid - 1e-9 * DVec3::new(mid.x, 0.0, mid.z).normalize();
    split_with_flat_triangle(&mut p, &mut t, tri, m);
    let w = weights_of(&p, &t, &j, &parents);
    assert!(w.warnings.is_empty(), "{:?}", w.warnings);
    assert_rows_are_partitions_of_unity(&w);
    let plain = weights_of(&p0, &t0, &j, &parents);
    assert!(largest_difference(&w, &plain, p0.len()) < 0.01);
}

#[test]
fn triangle_repeating_a_corner_is_dropped_with_a_warning() {
    let (p, mut t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    t.push([5, 5, 6]);
    let w = weights_of(&p, &t, &j, &parents);
    assert_eq!(
        w.warnings,
        vec![HeatWarning::RepeatedCornerTriangles {
            count: 1,
            first: t.len() - 1
        }]
    );
    assert_rows_are_partitions_of_unity(&w);
}

#[test]
fn rig_outside_the_mesh_is_an_error() {
    let (p, t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::new(10.0, 0.0, 0.0));
    match bone_heat_weights(&p, &t, &j, &parents, &HeatOptions::default()) {
        Err(HeatError::RigOutsideMesh { .. }) => {}
        other => panic!("expected RigOutsideMesh, got {other:?}"),
    }
}

#[test]
fn joint_poking_out_of_the_mesh_is_a_warning() {
    let (p, t) = cylinder(DVec3::ZERO);
    let (mut j, parents) = two_bone_rig(DVec3::ZERO);
    j[2].y = LENGTH + 0.05;
    let w = weights_of(&p, &t, &j, &parents);
    assert_eq!(
        w.warnings,
        vec![HeatWarning::JointsOutside { joints: vec![2] }]
    );
    assert_rows_are_partitions_of_unity(&w);
}

#[test]
fn pinocchio_rule_leaves_more_vertices_unheated() {
    // With Pinocchio's rule a vertex whose nearest bone is hidden gets no heat; with the
    // nearest-visible rule the next bone may heat it, so it never leaves more unseen.
    let (p, t) = cylinder(DVec3::ZERO);
    let j = vec![
        DVec3::new(0.0, 0.1, 0.0),
        DVec3::new(0.0, 1.9, 0.0),
        // Bone 1 pokes out through the side wall: the vertices nearest to it cannot see it.
        DVec3::new(0.6, 1.0, 0.0),
    ];
    let parents = vec![None, Some(0), Some(1)];
    let rule = |visibility| HeatOptions {
        visibility,
        ..HeatOptions::default()
    };
    let ours = bone_heat_weights(&p, &t, &j, &parents, &rule(VisibilityRule::NearestVisible));
    let pinocchio = bone_heat_weights(
        &p,
        &t,
        &j,
        &parents,
        &rule(VisibilityRule::NearestIfVisible),
    );
    let (ours, pinocchio) = (ours.unwrap(), pinocchio.unwrap());
    assert!(pinocchio.unseen_vertices > ours.unseen_vertices);
}

#[test]
fn invalid_inputs_are_errors() {
    let (p, t) = cylinder(DVec3::ZERO);
    let (j, parents) = two_bone_rig(DVec3::ZERO);
    let run = |p: &[DVec3], t: &[[u32; 3]], j: &[DVec3], parents: &[Option<usize>], c: f64| {
        let options = HeatOptions {
            stiffness: c,
            ..HeatOptions::default()
        };
        bone_heat_weights(p, t, j, parents, &options).unwrap_err()
    };
    assert_eq!(
        run(&p, &[], &j, &parents, 1.0),
        HeatError::Mesh(MeshError::EmptyMesh)
    );
    assert!(matches!(
        run(&p, &[[0, 1, 99_999]], &j, &parents, 1.0),
        HeatError::Mesh(MeshError::IndexOutOfRange { index: 99_999, .. })
    ));
    let mut nan = p.clone();
    nan[3].x = f64::NAN;
    assert!(matches!(
        run(&nan, &t, &j, &parents, 1.0),
        HeatError::Mesh(MeshError::NonFinitePosition { position: 3, .. })
    ));
    for c in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            run(&p, &t, &j, &parents, c),
            HeatError::BadStiffness(_)
        ));
    }
    assert_eq!(
        run(&p, &t, &j[..1], &parents[..1], 1.0),
        HeatError::TooFewJoints { joints: 1 }
    );
    assert!(matches!(
        run(&p, &t, &j, &parents[..2], 1.0),
        HeatError::ParentCountMismatch { .. }
    ));
    assert_eq!(
        run(&p, &t, &j, &[None, Some(0), None], 1.0),
        HeatError::BadParent {
            joint: 2,
            parent: None
        }
    );
    assert_eq!(
        run(&p, &t, &j, &[None, Some(7), Some(1)], 1.0),
        HeatError::BadParent {
            joint: 1,
            parent: Some(7)
        }
    );
}
