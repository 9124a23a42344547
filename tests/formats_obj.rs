//! OBJ loading through tobj: the real mesh, triangulation, kept position indices, normals,
//! and matching Pinocchio's weight rows. Facts come from ../shared/data/README.md and hand
//! calculations.

mod common;

use std::path::Path;

use glam::DVec3;
use marionette::formats::{Attachment, ObjMesh, write_obj};

fn parse(text: &str) -> ObjMesh {
    ObjMesh::parse(text, Path::new("test.obj")).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn sveta_has_7201_vertices_and_14406_triangles() {
    let dir = require_shared_data!();
    let mesh = ObjMesh::load(&dir.join("mesh/sveta.obj")).unwrap();
    assert_eq!(mesh.positions.len(), 7201);
    assert_eq!(mesh.triangles.len(), 14406);
    assert_eq!(mesh.indices.len(), 3 * 14406);
    // One component, every vertex used; no normals in the file, so one smooth normal each.
    assert_eq!(mesh.referenced, (0..7201).collect::<Vec<u32>>());
    assert_eq!(mesh.vertices.len(), 7201);
}

#[test]
fn sveta_missing_mtl_is_a_warning() {
    let dir = require_shared_data!();
    let mesh = ObjMesh::load(&dir.join("mesh/sveta.obj")).unwrap();
    assert!(
        mesh.warnings
            .iter()
            .any(|w| w.line == Some(3) && w.message.contains("reconstructed_8.mtl")),
        "{:?}",
        mesh.warnings
    );
}

#[test]
fn sveta_gpu_triangles_match_the_position_triangles() {
    let dir = require_shared_data!();
    let mesh = ObjMesh::load(&dir.join("mesh/sveta.obj")).unwrap();
    // The first face line is `f 1 3 2`.
    assert_eq!(mesh.triangles[0], [0, 2, 1]);
    for (tri, gpu) in mesh.triangles.iter().zip(mesh.indices.chunks(3)) {
        for (p, v) in tri.iter().zip(gpu) {
            assert_eq!(mesh.vertices[*v as usize].position_index, *p);
        }
    }
}

#[test]
fn sveta_smooth_normals_are_unit_and_point_outwards() {
    let dir = require_shared_data!();
    let mesh = ObjMesh::load(&dir.join("mesh/sveta.obj")).unwrap();
    for v in &mesh.vertices {
        assert!((v.normal.length() - 1.0).abs() < 1e-12);
    }
    // Counter-clockwise outward faces of a closed mesh enclose a positive volume; the
    // area-weighted vertex normals then sum, weighted by the vertex's area, to about zero
    // (a closed surface's area vectors cancel), so check the sign through the volume and
    // the orientation through the normals' agreement with their faces.
    let p = |i: u32| mesh.positions[i as usize];
    let volume: f64 = mesh
        .triangles
        .iter()
        .map(|t| p(t[0]).dot(p(t[1]).cross(p(t[2]))) / 6.0)
        .sum();
    assert!(volume > 0.0, "volume {volume}");
    let mut agree = 0;
    for (t, gpu) in mesh.triangles.iter().zip(mesh.indices.chunks(3)) {
        let face = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
        let n = mesh.vertices[gpu[0] as usize].normal;
        if face.dot(n) > 0.0 {
            agree += 1;
        }
    }
    assert!(agree as f64 > 0.99 * mesh.triangles.len() as f64, "{agree}");
}

#[test]
fn smooth_normals_are_area_weighted() {
    // Vertex 1 is shared by a triangle of area 0.5 in the xy plane (normal +z) and one of
    // area 1.5 in the xz plane whose winding gives (0,0,3) x (1,0,0) = (0,3,0), normal +y:
    // the normal at vertex 1 is normalize(0.5 * z + 1.5 * y).
    let mesh = parse(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 3\nf 1 2 3\nf 1 4 2\n", //
    );
    let shared = mesh
        .vertices
        .iter()
        .find(|v| v.position_index == 0)
        .unwrap();
    let expected = DVec3::new(0.0, 1.5, 0.5).normalize();
    assert!(
        (shared.normal - expected).length() < 1e-12,
        "{}",
        shared.normal
    );
}

#[test]
fn quads_and_polygons_are_triangulated_as_fans() {
    let mesh = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 1 0\nf 1 2 3 4\nf 1 3 4 5 2\n");
    assert_eq!(
        mesh.triangles,
        vec![[0, 1, 2], [0, 2, 3], [0, 2, 3], [0, 3, 4], [0, 4, 1]]
    );
}

#[test]
fn gpu_vertices_keep_their_position_index_when_vertices_are_unused() {
    // `v` 1 and 3 are used by no face: Pinocchio would drop them.
    let mesh = parse("v 9 9 9\nv 0 0 0\nv 8 8 8\nv 1 0 0\nv 0 1 0\nf 2 4 5\n");
    assert_eq!(mesh.positions.len(), 5);
    assert_eq!(mesh.referenced, vec![1, 3, 4]);
    assert_eq!(mesh.triangles, vec![[1, 3, 4]]);
    let indices: Vec<u32> = mesh
        .indices
        .iter()
        .map(|&i| mesh.vertices[i as usize].position_index)
        .collect();
    assert_eq!(indices, vec![1, 3, 4]);
    assert!(mesh.warnings.iter().any(|w| w.message.contains("2 of 5")));
}

#[test]
fn negative_indices_count_back_from_the_last_vertex() {
    let mesh = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n");
    assert_eq!(mesh.triangles, vec![[0, 1, 2]]);
}

#[test]
fn file_normals_give_one_gpu_vertex_per_position_normal_pair() {
    // A cube corner: three faces, each with its own normal, meet at vertex 1.
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n\
                vn 0 0 -1\nvn 0 -1 0\nvn -1 0 0\n\
                f 1//1 3//1 2//1\nf 1//2 2//2 4//2\nf 1//3 4//3 3//3\n";
    let mesh = parse(text);
    assert_eq!(mesh.vertices.len(), 9, "3 faces x 3 corners, none shared");
    let at_origin: Vec<DVec3> = mesh
        .vertices
        .iter()
        .filter(|v| v.position_index == 0)
        .map(|v| v.normal)
        .collect();
    assert_eq!(at_origin, vec![-DVec3::Z, -DVec3::Y, -DVec3::X]);
}

#[test]
fn written_obj_reads_back() {
    let positions = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.5, 0.0, -2.0),
        DVec3::new(0.0, 1e-7, 0.0),
    ];
    let mesh = parse(&write_obj(&positions, &[[0, 1, 2]]));
    assert_eq!(mesh.positions, positions);
    assert_eq!(mesh.triangles, vec![[0, 1, 2]]);
}

#[test]
fn real_weights_match_the_real_mesh() {
    let dir = require_shared_data!();
    let mesh = ObjMesh::load(&dir.join("mesh/sveta.obj")).unwrap();
    let weights =
        Attachment::load(&dir.join("pinocchio/cmu02_nothumbs/attachment.out"), 29).unwrap();
    weights.check_against(&mesh).unwrap();
    // Every vertex is referenced, so row r belongs to position r.
    assert_eq!(weights.row_for_position(&mesh, 0), Some(weights.row(0)));
    assert_eq!(
        weights.row_for_position(&mesh, 7200),
        Some(weights.row(7200))
    );
    assert_eq!(weights.row_for_position(&mesh, 7201), None);
}

#[test]
fn weight_rows_follow_the_referenced_vertices() {
    let mesh = parse("v 9 9 9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 2 3 4\n");
    let weights = Attachment::parse("1 0 \n0 1 \n0.5 0.5 \n", Path::new("a.out"), 3).unwrap();
    weights.check_against(&mesh).unwrap();
    assert_eq!(weights.row_for_position(&mesh, 0), None, "unused vertex");
    assert_eq!(weights.row_for_position(&mesh, 1), Some(&[1.0, 0.0][..]));
    assert_eq!(weights.row_for_position(&mesh, 3), Some(&[0.5, 0.5][..]));
}

#[test]
fn a_row_per_v_line_names_both_counts_and_the_unreferenced_vertex_rule() {
    let mesh = parse("v 9 9 9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 2 3 4\n");
    let weights = Attachment::parse("1 0 \n1 0 \n0 1 \n0.5 0.5 \n", Path::new("a.out"), 3).unwrap();
    let error = weights.check_against(&mesh).unwrap_err();
    let text = error.to_string();
    assert!(text.starts_with("a.out: "), "{text}");
    assert!(text.contains("expected 3 weight rows"), "{text}");
    assert!(text.contains("found 4"), "{text}");
    assert!(text.contains("Pinocchio drops"), "{text}");
}
