//! The demo character's mesh is a closed, outward-facing, single-piece 2-manifold around its
//! skeleton (issue 6, "Mesh"). The checks are written here from their definitions, independently
//! of the polygoniser.

use std::collections::HashMap;
use std::sync::OnceLock;

use glam::DVec3;
use marionette::demo::body_plan::{METRES_PER_ASF_UNIT, bone_plan};
use marionette::demo::body_shape::BodyShape;
use marionette::demo::mesh::body_mesh;
use marionette::demo::surface_nets::TriangleMesh;

fn mesh() -> &'static TriangleMesh {
    static MESH: OnceLock<TriangleMesh> = OnceLock::new();
    MESH.get_or_init(|| body_mesh(&BodyShape::around(&bone_plan())).expect("the demo mesh builds"))
}

/// Directed edge -> how many triangles use it in that direction.
fn directed_edges(mesh: &TriangleMesh) -> HashMap<(u32, u32), usize> {
    let mut edges = HashMap::new();
    for t in &mesh.triangles {
        for e in 0..3 {
            *edges.entry((t[e], t[(e + 1) % 3])).or_insert(0) += 1;
        }
    }
    edges
}

#[test]
fn has_between_five_and_thirty_thousand_vertices() {
    let n = mesh().positions.len();
    assert!((5_000..=30_000).contains(&n), "{n} vertices");
}

#[test]
fn every_edge_borders_exactly_two_triangles_in_opposite_directions() {
    // Watertight and consistently oriented at once: each directed edge is used exactly once and
    // its reverse exactly once, so each undirected edge has two faces that agree on winding.
    let edges = directed_edges(mesh());
    for (&(a, b), &count) in &edges {
        assert_eq!(
            count, 1,
            "edge {a}->{b} is used {count} times in that direction"
        );
        assert_eq!(
            edges.get(&(b, a)),
            Some(&1),
            "edge {a}->{b} has no opposite half: a hole or a flipped face"
        );
    }
}

#[test]
fn every_vertex_has_one_fan_of_triangles_around_it() {
    // A manifold vertex: the triangles around it form a single cycle (no two cones touching at a
    // point). Walk the cycle through the opposite edges and count the triangles met.
    let mesh = mesh();
    let mut around: Vec<Vec<(u32, u32)>> = vec![Vec::new(); mesh.positions.len()];
    for t in &mesh.triangles {
        for e in 0..3 {
            around[t[e] as usize].push((t[(e + 1) % 3], t[(e + 2) % 3]));
        }
    }
    for (v, fan) in around.iter().enumerate() {
        assert!(fan.len() >= 3, "vertex {v} has {} triangles", fan.len());
        let next: HashMap<u32, u32> = fan.iter().copied().collect();
        let start = fan[0].0;
        let mut at = start;
        let mut steps = 0;
        loop {
            at = next[&at];
            steps += 1;
            if at == start || steps > fan.len() {
                break;
            }
        }
        assert_eq!(steps, fan.len(), "vertex {v} has more than one fan");
    }
}

#[test]
fn is_one_connected_piece() {
    let mesh = mesh();
    let mut parent: Vec<u32> = (0..mesh.positions.len() as u32).collect();
    fn find(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            parent[v as usize] = parent[parent[v as usize] as usize];
            v = parent[v as usize];
        }
        v
    }
    for t in &mesh.triangles {
        for e in 0..3 {
            let (a, b) = (find(&mut parent, t[e]), find(&mut parent, t[(e + 1) % 3]));
            parent[a as usize] = b;
        }
    }
    let root = find(&mut parent, 0);
    for v in 0..mesh.positions.len() as u32 {
        assert_eq!(find(&mut parent, v), root, "vertex {v} is in another piece");
    }
}

#[test]
fn no_triangle_is_degenerate() {
    // Three distinct corners and an area well above rounding: at least 1e-4 of a square
    // centimetre (the grid cell is about a centimetre).
    let mesh = mesh();
    let min_area = 1e-8 / METRES_PER_ASF_UNIT.powi(2);
    for (i, t) in mesh.triangles.iter().enumerate() {
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "triangle {i}: {t:?}"
        );
        let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
        let area = 0.5 * (b - a).cross(c - a).length();
        assert!(area > min_area, "triangle {i} has area {area}");
    }
}

fn signed_volume(mesh: &TriangleMesh) -> f64 {
    // Divergence theorem: the sum of the tetrahedra (origin, a, b, c); positive when the
    // triangles wind counter-clockwise seen from outside.
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

#[test]
fn encloses_a_positive_volume_of_a_human_size() {
    // A person of 40-100 kg at about the density of water fills 0.04-0.1 m^3.
    let litres = signed_volume(mesh()) * METRES_PER_ASF_UNIT.powi(3) * 1000.0;
    assert!((40.0..=100.0).contains(&litres), "{litres} litres");
}

#[test]
fn stands_between_one_and_a_half_and_two_metres_tall_facing_plus_z() {
    let mesh = mesh();
    let (lo, hi) = mesh.positions.iter().fold(
        (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let height = (hi.y - lo.y) * METRES_PER_ASF_UNIT;
    assert!((1.5..=2.0).contains(&height), "{height} m");
    // T-pose: the arm span is about the height, and the toes reach further forward than the heels
    // reach back (facing +Z).
    let span = (hi.x - lo.x) * METRES_PER_ASF_UNIT;
    assert!(
        (span / height - 1.0).abs() < 0.15,
        "span {span} m, height {height} m"
    );
    assert!(hi.z > -lo.z, "front {} back {}", hi.z, lo.z);
}

/// Ray casting along a fixed skew direction: an odd number of crossings means inside.
fn contains(mesh: &TriangleMesh, p: DVec3) -> bool {
    let dir = DVec3::new(0.3, 0.2, 1.0).normalize();
    let mut crossings = 0;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
        // Moeller-Trumbore.
        let (e1, e2) = (b - a, c - a);
        let h = dir.cross(e2);
        let det = e1.dot(h);
        if det.abs() < 1e-12 {
            continue;
        }
        let s = p - a;
        let u = s.dot(h) / det;
        let q = s.cross(e1);
        let v = dir.dot(q) / det;
        if u < 0.0 || v < 0.0 || u + v > 1.0 {
            continue;
        }
        if e2.dot(q) / det > 0.0 {
            crossings += 1;
        }
    }
    crossings % 2 == 1
}

#[test]
fn encloses_every_bone_of_the_rest_skeleton() {
    // Pinocchio embeds a skeleton inside the mesh, and the weights measure distances to bones:
    // every joint and every bone's midpoint must be inside.
    let mesh = mesh();
    for bone in bone_plan() {
        let (start, end) = (
            bone.start / METRES_PER_ASF_UNIT,
            bone.end / METRES_PER_ASF_UNIT,
        );
        for (what, p) in [("end", end), ("middle", 0.5 * (start + end))] {
            assert!(contains(mesh, p), "{} {what} at {p} is outside", bone.name);
        }
    }
}
