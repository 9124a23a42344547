//! The geometric half of skeleton fitting (`marionette::fit`): the mesh checks, the exact and
//! the octree distance, the medial spheres and their graph, and the demo variants it is tested
//! on (docs/rigging.md, "Distance field" and "Medial spheres and graph").

mod common;

use std::f64::consts::PI;
use std::time::Duration;

use glam::DVec3;
use marionette::demo::body_plan::METRES_PER_ASF_UNIT;
use marionette::demo::variant_shapes::NECK_SEAM_Y;
use marionette::demo::variants::{PIECEWISE_VARIANTS, VARIANT_NAMES, variant};
use marionette::demo::{DemoCharacter, variants};
use marionette::fit::Normalisation;
use marionette::fit::field::SignedDistance;
use marionette::fit::octree::{OctreeField, OctreeOptions};
use marionette::fit::surface::SurfaceDistance;
use marionette::fit::{Discretization, DiscretizeOptions, FitError, FitMesh, discretize};
use marionette::mesh::{MeshError, topology};

const TAU: f64 = 0.003;

/// The box `lo..hi` as 12 triangles, counter-clockwise seen from outside (or from inside when
/// `inward`), vertices numbered from `first`.
fn cuboid(lo: DVec3, hi: DVec3, first: u32, inward: bool) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let positions = (0..8)
        .map(|c| {
            DVec3::new(
                if c & 1 == 0 { lo.x } else { hi.x },
                if c & 2 == 0 { lo.y } else { hi.y },
                if c & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    // Each face's corners counter-clockwise seen from outside (corner bits x, y, z).
    let faces = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let mut triangles = Vec::new();
    for [a, b, c, d] in faces {
        for mut t in [[a, b, c], [a, c, d]] {
            if inward {
                t.swap(1, 2);
            }
            triangles.push(t.map(|v| v + first));
        }
    }
    (positions, triangles)
}

/// A capsule: the points within `radius` of the segment from `-half_length` to `half_length`
/// on the x axis, as rings of `segments` vertices (hemispherical caps of `segments / 4` rings)
/// closed by a pole at each end; outward counter-clockwise.
fn capsule(half_length: f64, radius: f64, segments: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let cap_rings = segments / 4;
    // (x of the ring's centre, ring radius), from the -x pole to the +x pole.
    let mut rings = Vec::new();
    for i in 1..=cap_rings {
        let a = PI / 2.0 * (1.0 - i as f64 / cap_rings as f64);
        rings.push((-half_length - radius * a.sin(), radius * a.cos()));
    }
    for i in 0..=cap_rings - 1 {
        let a = PI / 2.0 * (i as f64 / cap_rings as f64);
        rings.push((half_length + radius * a.sin(), radius * a.cos()));
    }
    let mut positions = vec![DVec3::new(-half_length - radius, 0.0, 0.0)];
    for &(x, r) in &rings {
        for s in 0..segments {
            let a = 2.0 * PI * s as f64 / segments as f64;
            positions.push(DVec3::new(x, r * a.cos(), r * a.sin()));
        }
    }
    positions.push(DVec3::new(half_length + radius, 0.0, 0.0));
    let n = segments as u32;
    let ring = |i: usize, s: u32| 1 + i as u32 * n + s % n;
    let last = positions.len() as u32 - 1;
    let mut triangles = Vec::new();
    for s in 0..n {
        // Seen from -x, the first ring runs clockwise as s grows (y, z right-handed about +x).
        triangles.push([0, ring(0, s + 1), ring(0, s)]);
        triangles.push([last, ring(rings.len() - 1, s), ring(rings.len() - 1, s + 1)]);
    }
    for i in 0..rings.len() - 1 {
        for s in 0..n {
            let (a, b, c, d) = (
                ring(i, s),
                ring(i, s + 1),
                ring(i + 1, s + 1),
                ring(i + 1, s),
            );
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    (positions, triangles)
}

/// A deterministic pseudo-random point in `lo..hi` (an LCG).
fn random_point(state: &mut u64, lo: f64, hi: f64) -> DVec3 {
    let mut next = || {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((*state >> 11) as f64 / (1u64 << 53) as f64)
    };
    DVec3::new(next(), next(), next())
}

/// Signed distance to the axis-aligned box of centre `c` and half extents `h`.
fn box_distance(p: DVec3, c: DVec3, h: DVec3) -> f64 {
    let q = (p - c).abs() - h;
    q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
}

#[test]
fn exact_distance_to_a_cube_is_the_box_distance() {
    let (positions, triangles) = cuboid(DVec3::ZERO, DVec3::ONE, 0, false);
    let mesh = FitMesh::new(&positions, &triangles).unwrap();
    // Normalised: the unit cube becomes the cube of side 0.9 centred at 0.5.
    let surface = SurfaceDistance::new(&mesh);
    let mut s = 1;
    for _ in 0..2000 {
        let p = random_point(&mut s, -0.3, 1.3);
        let want = box_distance(p, DVec3::splat(0.5), DVec3::splat(0.45));
        let got = surface.signed_distance(p);
        assert!((got - want).abs() < 1e-12, "{p}: {got} against {want}");
    }
}

#[test]
fn exact_distance_to_a_capsule_is_within_its_facets_of_the_true_capsule() {
    // Half length 1, radius 0.5: extent 3, so the unit frame scales by 0.3.
    let segments = 64;
    let (positions, triangles) = capsule(1.0, 0.5, segments);
    let mesh = FitMesh::new(&positions, &triangles).unwrap();
    assert!(!mesh.reversed, "the capsule is wound outward");
    let surface = SurfaceDistance::new(&mesh);
    let (half, radius) = (0.3, 0.15);
    // The facets lie inside the smooth capsule by at most the sagitta of a ring segment and of
    // a cap ring step: radius (1 - cos(pi / segments)) each, so twice that bounds the gap.
    let gap = 2.0 * radius * (1.0 - (PI / segments as f64).cos());
    let mut s = 2;
    for _ in 0..2000 {
        let p = random_point(&mut s, 0.0, 1.0);
        let q = p - DVec3::splat(0.5);
        let on_axis = DVec3::new(q.x.clamp(-half, half), 0.0, 0.0);
        let want = (q - on_axis).length() - radius;
        let got = surface.signed_distance(p);
        assert!(
            got >= want - 1e-12 && got <= want + gap,
            "{p}: {got} against {want} (facets within {gap})"
        );
    }
}

#[test]
fn nested_shells_are_inside_between_them_and_outside_in_the_cavity() {
    // A hollow box: the outer wall outward, the inner wall facing into the cavity.
    let (mut positions, mut triangles) = cuboid(DVec3::splat(0.1), DVec3::splat(0.9), 0, false);
    let (inner, inner_triangles) = cuboid(DVec3::splat(0.35), DVec3::splat(0.65), 8, true);
    positions.extend(inner);
    triangles.extend(inner_triangles);
    let surface = SurfaceDistance::from_triangles(&positions, &triangles);
    let field = OctreeField::build(&surface, &OctreeOptions::default());
    for (p, want) in [
        (DVec3::new(0.2, 0.5, 0.5), -0.1), // in the wall, 0.1 from both shells
        (DVec3::new(0.5, 0.5, 0.5), 0.15), // the middle of the cavity
        (DVec3::new(0.5, 0.4, 0.45), 0.05), // off centre in the cavity
        (DVec3::new(0.95, 0.5, 0.5), 0.05), // outside
        (DVec3::new(0.5, 0.8, 0.3), -0.1), // in the wall, above the cavity
    ] {
        let exact = surface.signed_distance(p);
        assert!((exact - want).abs() < 1e-12, "exact at {p}: {exact}");
        let interpolated = field.signed_distance(p);
        assert!(
            (interpolated - want).abs() <= TAU,
            "field at {p}: {interpolated}"
        );
    }
}

#[test]
fn field_interpolates_the_exact_distance_within_tolerance() {
    let (positions, triangles) = capsule(1.0, 0.5, 48);
    let mesh = FitMesh::new(&positions, &triangles).unwrap();
    let surface = SurfaceDistance::new(&mesh);
    let field = OctreeField::build(&surface, &OctreeOptions::default());
    // Inside the mesh no cell is pruned, so every lattice point the build evaluated there is a
    // leaf corner (reproduced exactly) or a point of a leaf that passed the split test (within
    // tau).
    let inside: Vec<(DVec3, f64)> = field
        .exact_points()
        .iter()
        .copied()
        .filter(|&(_, v)| v < 0.0)
        .collect();
    let worst_lattice = inside
        .iter()
        .map(|&(p, exact)| (field.signed_distance(p) - exact).abs())
        .fold(0.0, f64::max);
    assert!(inside.len() > 1000);
    assert!(worst_lattice <= TAU, "worst {worst_lattice}");
    // Between lattice points, inside the mesh and near it, the error stays of the order of tau.
    let mut s = 3;
    let (mut worst, mut sum, mut count) = (0.0_f64, 0.0, 0);
    for _ in 0..20000 {
        let p = random_point(&mut s, 0.0, 1.0);
        let exact = surface.signed_distance(p);
        if exact > 0.05 {
            continue;
        }
        let error = (field.signed_distance(p) - exact).abs();
        worst = worst.max(error);
        sum += error;
        count += 1;
    }
    assert!(count > 1000);
    assert!(worst <= 2.0 * TAU, "largest error {worst}");
    assert!(
        sum / count as f64 <= TAU / 2.0,
        "mean error {}",
        sum / count as f64
    );
}

#[test]
fn capsule_spheres_lie_on_its_axis_with_its_radius_and_form_one_chain() {
    let (positions, triangles) = capsule(1.0, 0.5, 64);
    let mesh = FitMesh::new(&positions, &triangles).unwrap();
    let d = discretize(&mesh, &DiscretizeOptions::default()).unwrap();
    let (half, radius) = (0.3, 0.15);
    let spheres = &d.medial.spheres;
    assert!(spheres.len() >= 4, "{} spheres", spheres.len());
    for s in spheres {
        let q = s.centre - DVec3::splat(0.5);
        let axis = DVec3::new(q.x.clamp(-half, half), 0.0, 0.0);
        assert!(
            (q - axis).length() <= 3.0 * TAU,
            "centre {} off the axis",
            s.centre
        );
        assert!(
            s.radius <= radius + 1e-9 && s.radius >= radius - 3.0 * TAU,
            "radius {}",
            s.radius
        );
    }
    for w in spheres.windows(2) {
        // Largest first, radii compared to 2^-32 (docs/rigging.md, "Medial spheres and graph").
        assert!(w[0].radius >= w[1].radius - 1e-9, "largest first");
    }
    // One connected graph over all the spheres.
    let mut reached = vec![false; spheres.len()];
    reached[0] = true;
    let mut changed = true;
    while changed {
        changed = false;
        for &(a, b) in &d.medial.edges {
            assert!(a < b);
            if reached[a] != reached[b] {
                reached[a] = true;
                reached[b] = true;
                changed = true;
            }
        }
    }
    assert!(reached.iter().all(|&r| r), "the graph is not connected");
}

#[test]
fn a_scaled_and_moved_copy_gives_the_same_spheres() {
    let (positions, triangles) = capsule(1.0, 0.5, 48);
    let moved: Vec<DVec3> = positions
        .iter()
        .map(|&p| p * 100.0 + DVec3::new(-37.5, 1200.25, 3.0))
        .collect();
    let a = discretize(
        &FitMesh::new(&positions, &triangles).unwrap(),
        &DiscretizeOptions::default(),
    )
    .unwrap();
    let b = discretize(
        &FitMesh::new(&moved, &triangles).unwrap(),
        &DiscretizeOptions::with_threads(1),
    )
    .unwrap();
    assert_eq!(a.medial.spheres.len(), b.medial.spheres.len());
    assert_eq!(a.medial.edges, b.medial.edges);
    for (x, y) in a.medial.spheres.iter().zip(&b.medial.spheres) {
        assert!((x.centre - y.centre).length() < 1e-9 && (x.radius - y.radius).abs() < 1e-9);
    }
}

#[test]
fn normalisation_puts_the_largest_extent_at_0_9_around_the_centre_and_back() {
    let (positions, triangles) = cuboid(
        DVec3::new(-4.0, 2.0, 0.0),
        DVec3::new(6.0, 7.0, 2.0),
        0,
        false,
    );
    let mesh = FitMesh::new(&positions, &triangles).unwrap();
    let n = mesh.normalisation;
    // Largest extent 10 -> 0.9: scale 0.09; centre (1, 4.5, 1) -> (0.5, 0.5, 0.5).
    assert!((n.scale - 0.09).abs() < 1e-15);
    assert!((n.to_unit(DVec3::new(1.0, 4.5, 1.0)) - DVec3::splat(0.5)).length() < 1e-15);
    assert!(
        (n.to_unit(DVec3::new(6.0, 7.0, 2.0)) - DVec3::new(0.95, 0.725, 0.59)).length() < 1e-15
    );
    for &p in &positions {
        assert!((n.to_mesh(n.to_unit(p)) - p).length() < 1e-12);
    }
    assert_eq!(mesh.mesh_height(), 5.0);
}

#[test]
fn inward_wound_mesh_is_turned_outward() {
    let (positions, triangles) = cuboid(DVec3::ZERO, DVec3::ONE, 0, true);
    let mesh = FitMesh::new(&positions, &triangles).unwrap();
    assert!(mesh.reversed);
    let surface = SurfaceDistance::new(&mesh);
    assert!((surface.signed_distance(DVec3::splat(0.5)) + 0.45).abs() < 1e-12);
}

/// A box without its lid is open, not refused: the winding number still tells its inside
/// (about 0.8 at the centre), and the figures say how open it is.
#[test]
fn an_open_box_is_read_through_its_hole() {
    let (positions, mut triangles) = cuboid(DVec3::ZERO, DVec3::ONE, 0, false);
    triangles.truncate(10); // the top face (+z) is missing
    let mesh = FitMesh::new(&positions, &triangles).unwrap();
    let f = mesh.figures;
    assert_eq!((f.pieces, f.open_pieces, f.boundary_edges), (1, 1, 4));
    assert!(
        (f.boundary_length - 4.0).abs() < 1e-12,
        "{}",
        f.boundary_length
    );
    let surface = SurfaceDistance::new(&mesh);
    assert!(surface.is_inside(DVec3::splat(0.5)));
}

#[test]
fn two_characters_side_by_side_are_refused_naming_a_vertex_of_each() {
    let (mut positions, mut triangles) = cuboid(DVec3::ZERO, DVec3::ONE, 0, false);
    let (more, more_triangles) = cuboid(DVec3::splat(2.0), DVec3::splat(3.0), 8, false);
    positions.extend(more);
    triangles.extend(more_triangles);
    let e = FitMesh::new(&positions, &triangles).unwrap_err();
    assert_eq!(
        e,
        FitError::SeveralCharacters {
            count: 2,
            first: [0, 8]
        }
    );
    let message = e.to_string();
    assert!(
        message.contains("2 separate groups of pieces of similar size"),
        "{message}"
    );
    assert!(
        message.contains("vertex 1 is in one, vertex 9 in another"),
        "{message}"
    );
    assert!(message.contains("one character at a time"), "{message}");
}

/// A body with a small piece beside it (a hat floating just above, an inward-wound eye
/// inside): one character, fitted into the union; the inner piece's triangles are left out of
/// the distance field and the inward one is turned outward.
#[test]
fn a_body_with_accessories_is_one_character_of_several_pieces() {
    let (mut positions, mut triangles) = cuboid(DVec3::ZERO, DVec3::new(1.0, 3.0, 1.0), 0, false);
    let (hat, hat_triangles) = cuboid(
        DVec3::new(0.2, 3.02, 0.2),
        DVec3::new(0.8, 3.3, 0.8),
        8,
        false,
    );
    positions.extend(hat);
    triangles.extend(hat_triangles);
    let (eye, eye_triangles) = cuboid(
        DVec3::new(0.4, 2.5, 0.4),
        DVec3::new(0.6, 2.7, 0.6),
        16,
        true,
    );
    positions.extend(eye);
    triangles.extend(eye_triangles);
    let mesh = FitMesh::new(&positions, &triangles).unwrap();
    let f = mesh.figures;
    assert_eq!((f.pieces, f.open_pieces, f.reversed_pieces), (3, 0, 1));
    assert_eq!(
        f.inner_triangles, 12,
        "the eye's 12 triangles are inside the body"
    );
    assert_eq!(mesh.surface_triangles.len(), 24);
    let surface = SurfaceDistance::new(&mesh);
    let n = mesh.normalisation;
    // Inside the body next to the eye: inside, and as far from the surface as the body says.
    let p = n.to_unit(DVec3::new(0.5, 2.3, 0.5));
    assert!((surface.signed_distance(p) + n.scale * 0.5).abs() < 1e-9);
    assert!(
        surface.is_inside(n.to_unit(DVec3::new(0.5, 3.1, 0.5))),
        "inside the hat"
    );
    assert!(
        !surface.is_inside(n.to_unit(DVec3::new(0.5, 3.01, 0.5))),
        "between body and hat"
    );
}

#[test]
fn a_small_hole_is_read_through_and_reported() {
    let (positions, mut triangles) = cuboid(DVec3::ZERO, DVec3::ONE, 0, false);
    triangles.remove(11); // half of the top face (+z) is missing
    let mesh = FitMesh::new(&positions, &triangles).unwrap();
    let f = mesh.figures;
    assert_eq!((f.pieces, f.open_pieces, f.boundary_edges), (1, 1, 3));
    // The hole's rim: two unit sides and the diagonal, over the height 1.
    assert!(
        (f.boundary_length - (2.0 + 2f64.sqrt())).abs() < 1e-12,
        "{}",
        f.boundary_length
    );
    let surface = SurfaceDistance::new(&mesh);
    assert!(surface.is_inside(mesh.normalisation.to_unit(DVec3::new(0.5, 0.5, 0.3))));
    assert!(!surface.is_inside(mesh.normalisation.to_unit(DVec3::new(0.5, 0.5, 1.3))));
}

#[test]
fn a_flat_sheet_and_a_floor_under_a_body_are_refused() {
    // Two triangles of a square: no volume.
    let sheet = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 0.0, 1.0), DVec3::Z];
    let e = FitMesh::new(&sheet, &[[0, 1, 2], [0, 2, 3]]).unwrap_err();
    assert_eq!(e, FitError::FlatSheet);
    assert!(e.to_string().contains("flat sheet"), "{e}");
    // A floor 10 wide under a body 1 x 2 x 1: the largest piece is flat and level.
    let (mut positions, mut triangles) = cuboid(DVec3::ZERO, DVec3::new(1.0, 2.0, 1.0), 0, false);
    let first = positions.len() as u32;
    positions.extend([
        DVec3::new(-5.0, -0.1, -5.0),
        DVec3::new(5.0, -0.1, -5.0),
        DVec3::new(5.0, -0.1, 5.0),
        DVec3::new(-5.0, -0.1, 5.0),
    ]);
    triangles.extend([[first, first + 2, first + 1], [first, first + 3, first + 2]]);
    let e = FitMesh::new(&positions, &triangles).unwrap_err();
    assert_eq!(
        e,
        FitError::FlatLargestPiece {
            vertex: 8,
            horizontal: true
        }
    );
    assert!(e.to_string().contains("like a floor"), "{e}");
}

/// A face wound against its neighbours is turned round (the cuboid as built, one face
/// counted); a fin, a third triangle on an edge, is accepted and counted.
#[test]
fn a_flipped_face_is_turned_round_and_a_shared_edge_accepted() {
    let (positions, triangles) = cuboid(DVec3::ZERO, DVec3::ONE, 0, false);
    let mut flipped = triangles.clone();
    flipped[0].swap(1, 2);
    let (built, turned) = (
        FitMesh::new(&positions, &triangles).unwrap(),
        FitMesh::new(&positions, &flipped).unwrap(),
    );
    assert_eq!((turned.figures.rewound, built.figures.rewound), (1, 0));
    assert_eq!(turned.triangles, built.triangles);
    let (positions, mut triangles) = cuboid(DVec3::ZERO, DVec3::ONE, 0, false);
    let mut positions = positions;
    positions.push(DVec3::new(0.5, -1.0, 0.5));
    triangles.push([0, 1, 8]); // a fin on the edge between corners 0 and 1
    let finned = FitMesh::new(&positions, &triangles).unwrap();
    assert_eq!(
        (
            finned.figures.non_manifold_edges,
            finned.figures.boundary_edges
        ),
        (1, 2)
    );
}

#[test]
fn degenerate_input_is_refused() {
    assert_eq!(
        FitMesh::new(&[], &[]).unwrap_err(),
        FitError::Mesh(MeshError::EmptyMesh)
    );
    let e = FitMesh::new(&[DVec3::ZERO], &[[0, 1, 2]]).unwrap_err();
    assert!(e.to_string().contains("refers to vertex 2"), "{e}");
    let (mut positions, triangles) = cuboid(DVec3::ZERO, DVec3::ONE, 0, false);
    positions[3].y = f64::NAN;
    let e = FitMesh::new(&positions, &triangles).unwrap_err();
    assert!(
        matches!(
            e,
            FitError::Mesh(MeshError::NonFinitePosition { position: 3, .. })
        ),
        "{e:?}"
    );
}

#[test]
fn variants_are_closed_connected_manifolds_around_their_skeletons() {
    let all = variants().unwrap();
    let names: Vec<&str> = all.iter().map(|v| v.name).collect();
    assert_eq!(names, VARIANT_NAMES);
    let demo = DemoCharacter::build().unwrap();
    for v in all.iter().filter(|v| !PIECEWISE_VARIANTS.contains(&v.name)) {
        // FitMesh checks closed, manifold, consistently oriented and one piece.
        let mesh = FitMesh::new(&v.mesh.positions, &v.mesh.triangles)
            .unwrap_or_else(|e| panic!("{}: {e}", v.name));
        assert!(!mesh.reversed, "{}", v.name);
        let surface = SurfaceDistance::new(&mesh);
        // Every joint inside; the toe tips sit 4 mm above the soles, which the polygonisation
        // may cut to less than nothing: within tau of the surface then.
        for (j, joint) in v.rest.joints.iter().enumerate() {
            let d = surface.signed_distance(mesh.normalisation.to_unit(joint.position));
            assert!(d < TAU, "{}: joint {j} is outside the mesh ({d})", v.name);
        }
        assert_eq!(v.rest.joints.len(), demo.fitted.joints.len(), "{}", v.name);
    }
    // The T-pose is the demo character itself.
    assert_eq!(all[0].mesh, demo.mesh);
    assert_eq!(all[0].asf_text, demo.asf_text);
}

/// The variants made of several pieces or left open: every piece manifold and outward, the
/// pieces and holes the names promise, and every joint inside by the winding number of all
/// the pieces together.
#[test]
fn piecewise_variants_have_their_pieces_and_holes_and_hold_their_skeletons() {
    let demo = DemoCharacter::build().unwrap();
    for name in PIECEWISE_VARIANTS {
        let v = variant(name).unwrap();
        let t = topology::analyse(v.mesh.positions.len(), &v.mesh.triangles);
        assert!(t.non_manifold_edges.is_empty(), "{name}");
        assert!(t.misoriented_edges.is_empty(), "{name}");
        assert_eq!(t.labels, t.components, "{name}: a vertex no triangle uses");
        let height = v
            .mesh
            .positions
            .iter()
            .map(|p| p.y)
            .fold(f64::MIN, f64::max)
            - v.mesh
                .positions
                .iter()
                .map(|p| p.y)
                .fold(f64::MAX, f64::min);
        match name {
            "eyes-teeth" => {
                // Body, two eyes, two rows of teeth, all closed.
                assert_eq!(t.components, 5, "{name}");
                assert!(t.boundary_edges.is_empty(), "{name}");
            }
            "open-neck" => {
                // Head and body, open where they meet: every boundary edge at the seam.
                assert_eq!(t.components, 2, "{name}");
                assert!(!t.boundary_edges.is_empty(), "{name}");
                let seam = NECK_SEAM_Y / METRES_PER_ASF_UNIT;
                for e in &t.boundary_edges {
                    let y = 0.5
                        * (v.mesh.positions[e[0] as usize].y + v.mesh.positions[e[1] as usize].y);
                    assert!((y - seam).abs() < 0.02 * height, "{name}: boundary at {y}");
                }
            }
            "skirt" => {
                // Body and skirt, both closed, the legs' tops inside the skirt.
                assert_eq!(t.components, 2, "{name}");
                assert!(t.boundary_edges.is_empty(), "{name}");
            }
            other => panic!("no checks for {other}"),
        }
        let (lo, hi) = v.mesh.positions.iter().fold(
            (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
            |(a, b), &p| (a.min(p), b.max(p)),
        );
        let n = Normalisation::of_box(lo, hi);
        let unit: Vec<DVec3> = v.mesh.positions.iter().map(|&p| n.to_unit(p)).collect();
        let surface = SurfaceDistance::from_triangles(&unit, &v.mesh.triangles);
        for (j, joint) in v.rest.joints.iter().enumerate() {
            let p = n.to_unit(joint.position);
            // Toe tips may sit on the sole (see above): inside or within tau of the surface.
            assert!(
                surface.is_inside(p) || surface.unsigned_distance(p) < TAU,
                "{name}: joint {j} is outside the mesh"
            );
        }
        assert_eq!(
            v.rest.joints, demo.fitted.joints,
            "{name}: the T-pose skeleton"
        );
    }
}

#[test]
fn variants_move_the_joints_as_their_names_say() {
    let all = variants().unwrap();
    let joint = |v: usize, name: &str| {
        let k = all[v]
            .rest
            .joint_map
            .entries
            .iter()
            .position(|e| e.bone_name == name)
            .unwrap();
        all[v].rest.joints[k].position
    };
    let height = |v: usize| joint(v, "head").y - joint(v, "ltoes").y;
    // Tall and thin: heights x 1.15, widths x 0.8; short and wide: x 0.85 and x 1.3.
    assert!((height(2) / height(0) - 1.15).abs() < 1e-9);
    assert!((joint(2, "lhumerus").x / joint(0, "lhumerus").x - 0.8).abs() < 1e-9);
    assert!((height(3) / height(0) - 0.85).abs() < 1e-9);
    assert!((joint(3, "lhipjoint").x / joint(0, "lhipjoint").x - 1.3).abs() < 1e-9);
    // A-pose: the elbow 40 degrees below the shoulder's horizontal, the upper arm as long.
    let (shoulder, elbow) = (joint(1, "lclavicle"), joint(1, "lhumerus"));
    let drop = (shoulder.y - elbow.y)
        .atan2(elbow.x - shoulder.x)
        .to_degrees();
    assert!((drop - 40.0).abs() < 1e-9, "{drop}");
    let upper_arm = |v: usize| (joint(v, "lhumerus") - joint(v, "lclavicle")).length();
    assert!((upper_arm(1) - upper_arm(0)).abs() < 1e-9);
    // Big head: the head bone 1.6 times as long, the legs as they were.
    let head_bone = |v: usize| (joint(v, "head") - joint(v, "upperneck")).length();
    assert!((head_bone(4) / head_bone(0) - 1.6).abs() < 1e-9);
    assert_eq!(joint(4, "ltoes"), joint(0, "ltoes"));
    let index = |name: &str| VARIANT_NAMES.iter().position(|n| *n == name).unwrap();
    let below = |v: usize, side: &str| {
        let (s, e) = (
            joint(v, &format!("{side}clavicle")),
            joint(v, &format!("{side}humerus")),
        );
        (s.y - e.y).atan2((e.x - s.x).abs()).to_degrees()
    };
    // Arms down: both elbows 80 degrees below their shoulders, the upper arms as long.
    let down = index("arms-down");
    for side in ["l", "r"] {
        assert!(
            (below(down, side) - 80.0).abs() < 1e-9,
            "{}",
            below(down, side)
        );
    }
    assert!((upper_arm(down) - upper_arm(0)).abs() < 1e-9);
    // The gorilla: upper arms 1.5 times as long, 60 degrees down, the head bone 0.7 times as
    // long and its end lower than the default's by more than the sink.
    let g = index("gorilla");
    assert!((upper_arm(g) / upper_arm(0) - 1.5).abs() < 1e-9);
    assert!((below(g, "r") - 60.0).abs() < 1e-9);
    assert!((head_bone(g) / head_bone(0) - 0.7).abs() < 1e-9);
    assert!(joint(g, "head").y < joint(0, "head").y - 0.05 / 0.0254 * 0.45);
    // Short legs: from the hip joint (y -0.07 m) to the ankle (-0.89 m) the default leg is
    // 0.82 m; 0.05 of it lies above the scaled span, 0.01 below, 0.76 within it at 0.45: so
    // (0.05 + 0.342 + 0.01) / 0.82 of the length. The thorax higher above the root.
    let leg = |v: usize| (joint(v, "ltibia") - joint(v, "lhipjoint")).length();
    let sl = index("short-legs");
    assert!(
        (leg(sl) / leg(0) - 0.402 / 0.82).abs() < 1e-9,
        "{}",
        leg(sl) / leg(0)
    );
    assert!(joint(sl, "thorax").y > 1.3 * joint(0, "thorax").y);
    // Thighs together: each leg 3 cm nearer the mid-plane below y -0.15 m (knees and ankles,
    // default x 0.085 m), by a third of that at the hip joints (y -0.07 m, a third of the way
    // down the ramp from -0.03 m); the trunk and the arms where they were.
    let tt = index("thighs-together");
    for (bone, x) in [("lfemur", 0.055), ("ltibia", 0.055), ("lhipjoint", 0.075)] {
        let ratio = joint(tt, bone).x / joint(0, bone).x;
        assert!((ratio - x / 0.085).abs() < 1e-9, "{bone}: {ratio}");
        assert_eq!(joint(tt, bone).y, joint(0, bone).y, "{bone}");
    }
    for bone in ["root", "thorax", "head", "lhumerus", "rradius"] {
        assert_eq!(joint(tt, bone), joint(0, bone), "{bone}");
    }
    // Wide stance: each knee 25 degrees out from straight below its hip, the thigh as long.
    let ws = index("wide-stance");
    for side in ["l", "r"] {
        let (hip, knee) = (
            joint(ws, &format!("{side}hipjoint")),
            joint(ws, &format!("{side}femur")),
        );
        let out = (knee.x - hip.x).abs().atan2(hip.y - knee.y).to_degrees();
        assert!((out - 25.0).abs() < 1e-9, "{side}: {out}");
    }
    assert!((leg(ws) - leg(0)).abs() < 1e-9);
    // Arms forward: each elbow 80 degrees forward of straight out, level with its shoulder.
    let af = index("arms-forward");
    for side in ["l", "r"] {
        let (s, e) = (
            joint(af, &format!("{side}clavicle")),
            joint(af, &format!("{side}humerus")),
        );
        let forward = (e.z - s.z).atan2((e.x - s.x).abs()).to_degrees();
        assert!((forward - 80.0).abs() < 1e-9, "{side}: {forward}");
        assert!((e.y - s.y).abs() < 1e-9);
    }
    assert!((upper_arm(af) - upper_arm(0)).abs() < 1e-9);
    // The rest keep the default skeleton.
    for name in [
        "round-ears",
        "big-belly",
        "eyes-teeth",
        "open-neck",
        "tail",
        "skirt",
    ] {
        assert_eq!(all[index(name)].rest.joints, all[0].rest.joints, "{name}");
    }
}

fn report(name: &str, d: &Discretization) {
    let o = d.octree_figures;
    let m = d.medial_figures;
    let t = d.timings;
    eprintln!(
        "{name}: cells {} leaves {} depth {} exact {} winding {} pruned {} | candidates {} \
         samples {} spheres {} edges {}+{} | surface {:?} field {:?} samples {:?} spheres {:?} \
         edges {:?} total {:?}",
        o.cells,
        o.leaves,
        o.depth,
        o.exact_evaluations,
        o.winding_evaluations,
        o.pruned_outside,
        m.candidates,
        m.samples,
        m.spheres,
        m.intersecting_edges,
        m.segment_edges,
        t.surface,
        t.field,
        t.samples,
        t.spheres,
        t.edges,
        t.total()
    );
}

/// Stage figures and times on sveta and the demo character, printed (`--nocapture`) and held
/// to what the stages are by definition (docs/rigging.md, "Distance field", "Medial spheres
/// and graph"); the benchmark
/// `cargo bench --bench rig` measures the times.
#[test]
fn stage_figures() {
    let data = require_shared_data!("stage_figures");
    let mesh = FitMesh::load(&data.join("mesh/sveta.obj")).unwrap();
    let by_threads = [1, 2].map(|threads| {
        let d = discretize(&mesh, &DiscretizeOptions::with_threads(threads)).unwrap();
        report(&format!("sveta, {threads} thread(s)"), &d);
        check_stage_figures(&d);
        d
    });
    // The thread count changes the times only.
    let [one, two] = &by_threads;
    assert_eq!(one.octree_figures, two.octree_figures);
    assert_eq!(one.medial_figures, two.medial_figures);
    assert_eq!(one.medial.edges, two.medial.edges);
    let demo = DemoCharacter::build().unwrap();
    let mesh = FitMesh::new(&demo.mesh.positions, &demo.mesh.triangles).unwrap();
    let d = discretize(&mesh, &DiscretizeOptions::default()).unwrap();
    report("demo", &d);
    check_stage_figures(&d);
}

/// What any discretisation's figures obey: an octree split makes 8 children of a leaf; the
/// winding numbers, the medial candidates and samples and the spheres are each a subset of the
/// stage before; every edge is intersecting or segment; every stage takes time.
fn check_stage_figures(d: &Discretization) {
    let (o, m) = (d.octree_figures, d.medial_figures);
    let splits = (o.cells - 1) / 8;
    assert_eq!((o.cells - 1) % 8, 0, "{o:?}");
    assert_eq!(o.leaves, o.cells - splits, "{o:?}");
    assert!(o.pruned_outside <= o.leaves, "{o:?}");
    let max_depth = DiscretizeOptions::default().octree.max_depth;
    assert!(o.depth >= 1 && o.depth <= max_depth, "{o:?}");
    assert!(o.winding_evaluations <= o.exact_evaluations, "{o:?}");
    // Candidates are lattice points, each evaluated once (the root's 8 corners perhaps apart).
    assert!(m.candidates <= o.exact_evaluations + 8, "{o:?} {m:?}");
    assert!(m.samples <= m.candidates && m.spheres <= m.samples, "{m:?}");
    assert!(
        m.spheres >= 1 && m.spheres == d.medial.spheres.len(),
        "{m:?}"
    );
    assert_eq!(
        d.medial.edges.len(),
        m.intersecting_edges + m.segment_edges,
        "{m:?}"
    );
    for &(a, b) in &d.medial.edges {
        assert!(
            a < b && b < m.spheres,
            "edge ({a}, {b}) of {} spheres",
            m.spheres
        );
    }
    // The spheres lie inside the mesh, which lies in the unit cube.
    for s in &d.medial.spheres {
        let inside = (0..3).all(|a| (0.0..=1.0).contains(&s.centre[a]));
        assert!(inside && s.radius > 0.0, "{s:?}");
    }
    let t = d.timings;
    for (stage, time) in [
        ("surface", t.surface),
        ("field", t.field),
        ("samples", t.samples),
        ("spheres", t.spheres),
        ("edges", t.edges),
    ] {
        assert!(time > Duration::ZERO, "{stage} took no time");
    }
}
