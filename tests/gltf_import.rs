//! glTF import (issue 23, docs/gltf.md "Import"): synthetic files built with `gltf-json`,
//! each checked against hand-computed positions; bad files, each a clear error naming the
//! file and the cause; the shared models load.

mod common;
#[path = "common/gltf_build.rs"]
mod gltf_build;

use std::path::Path;

use glam::{DMat4, DVec3};
use gltf_build::{Builder, Interpolation, Property, at, base64, translation_matrix};
use gltf_json as json;
use json::accessor::{ComponentType, Type};
use marionette::formats::gltf::{Figure, GltfAsset};

const EPS: f64 = 1e-6;

fn parse(bytes: &[u8]) -> GltfAsset {
    GltfAsset::parse(bytes, Path::new("synthetic.glb")).expect("the synthetic file loads")
}

fn parse_err(bytes: &[u8]) -> String {
    match GltfAsset::parse(bytes, Path::new("bad.glb")) {
        Ok(_) => panic!("the bad file loaded"),
        Err(e) => e.to_string(),
    }
}

/// Every vertex of the figure at time `t` of clip `clip` (the CPU reference).
fn skinned(asset: &GltfAsset, clip: Option<usize>, t: f64) -> Vec<DVec3> {
    let figure = Figure::from_asset(asset);
    let mut pose = asset.new_pose();
    asset.pose_at(clip, t, &mut pose);
    let mut palette = vec![DMat4::IDENTITY; figure.palette.len()];
    figure.palette(&pose, &mut palette);
    figure.skin_cpu(&palette)
}

fn assert_near(found: DVec3, expected: DVec3) {
    assert!(
        found.distance(expected) < EPS,
        "found {found}, expected {expected}"
    );
}

const TRIANGLE: [[f32; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// One rigid triangle on one animated node, keys at t = 0 and 2 s, sampled at t = 0.5 (s = ¼).
fn one_channel(property: Property, interpolation: Interpolation, values: &[f32]) -> Vec<DVec3> {
    let mut b = Builder::new();
    let mesh = b.mesh(&TRIANGLE, &[]);
    let node = b.node(json::Node {
        mesh: Some(mesh),
        ..Default::default()
    });
    b.clip("c", &[(node, property, interpolation, &[0.0, 2.0], values)]);
    skinned(&parse(&b.glb()), Some(0), 0.5)
}

// The key values: translation 0 -> (1,0,0), scale (1,1,1) -> (2,1,1), rotation identity -> 90°
// about z. CUBICSPLINE adds an out-tangent (1,0,0) (per second) at the first key for
// translation and scale, zero tangents for rotation.
const T_KEYS: [f32; 6] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
const T_CUBIC: [f32; 18] = [
    0.0, 0.0, 0.0, /* v0 */ 0.0, 0.0, 0.0, /* b0 */ 1.0, 0.0, 0.0, /* a1 */ 0.0,
    0.0, 0.0, /* v1 */ 1.0, 0.0, 0.0, /* b1 */ 0.0, 0.0, 0.0,
];
const S_KEYS: [f32; 6] = [1.0, 1.0, 1.0, 2.0, 1.0, 1.0];
const S_CUBIC: [f32; 18] = [
    0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 1.0, 1.0, 0.0, 0.0, 0.0,
];
const SQRT_HALF: f32 = std::f32::consts::FRAC_1_SQRT_2;
const R_KEYS: [f32; 8] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, SQRT_HALF, SQRT_HALF];
const R_CUBIC: [f32; 24] = [
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, //
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, SQRT_HALF, SQRT_HALF, 0.0, 0.0, 0.0, 0.0,
];

#[test]
fn step_holds_the_earlier_key_on_all_three_paths() {
    let t = one_channel(Property::Translation, Interpolation::Step, &T_KEYS);
    assert_near(t[0], DVec3::new(1.0, 0.0, 0.0));
    let s = one_channel(Property::Scale, Interpolation::Step, &S_KEYS);
    assert_near(s[0], DVec3::new(1.0, 0.0, 0.0));
    let r = one_channel(Property::Rotation, Interpolation::Step, &R_KEYS);
    assert_near(r[0], DVec3::new(1.0, 0.0, 0.0));
}

#[test]
fn linear_interpolates_and_slerps_on_all_three_paths() {
    // s = 0.25: translation x = 0.25; scale x = 1.25; rotation 22.5° about z.
    let t = one_channel(Property::Translation, Interpolation::Linear, &T_KEYS);
    assert_near(t[0], DVec3::new(1.25, 0.0, 0.0));
    let s = one_channel(Property::Scale, Interpolation::Linear, &S_KEYS);
    assert_near(s[0], DVec3::new(1.25, 0.0, 0.0));
    let r = one_channel(Property::Rotation, Interpolation::Linear, &R_KEYS);
    let a = 22.5f64.to_radians();
    assert_near(r[0], DVec3::new(a.cos(), a.sin(), 0.0));
}

#[test]
fn cubic_spline_scales_tangents_by_the_key_interval_on_all_three_paths() {
    // s = 1/4, d = 2: h00 = 27/32, h10 = 9/64, h01 = 5/32, h11 = -3/64.
    // translation x = h10 * d * 1 + h01 * 1 = 0.28125 + 0.15625 = 0.4375 (0.296875 unscaled).
    let t = one_channel(Property::Translation, Interpolation::CubicSpline, &T_CUBIC);
    assert_near(t[0], DVec3::new(1.4375, 0.0, 0.0));
    // scale x = h00 * 1 + h10 * d * 1 + h01 * 2 = 0.84375 + 0.28125 + 0.3125 = 1.4375.
    let s = one_channel(Property::Scale, Interpolation::CubicSpline, &S_CUBIC);
    assert_near(s[0], DVec3::new(1.4375, 0.0, 0.0));
    // rotation: q = h00 (0,0,0,1) + h01 (0,0,√½,√½), normalised: half angle
    // atan2(0.15625 √½, 0.84375 + 0.15625 √½) = 0.1152722 rad.
    let r = one_channel(Property::Rotation, Interpolation::CubicSpline, &R_CUBIC);
    let angle = 2.0 * 0.110_485_4_f64.atan2(0.954_235_4);
    assert_near(r[0], DVec3::new(angle.cos(), angle.sin(), 0.0));
}

#[test]
fn before_the_first_and_after_the_last_key_the_end_values_hold() {
    let mut b = Builder::new();
    let mesh = b.mesh(&TRIANGLE, &[]);
    let node = b.node(json::Node {
        mesh: Some(mesh),
        ..Default::default()
    });
    b.clip(
        "c",
        &[(
            node,
            Property::Translation,
            Interpolation::Linear,
            &[1.0, 2.0],
            &T_KEYS,
        )],
    );
    let asset = parse(&b.glb());
    assert_eq!((asset.clips[0].start, asset.clips[0].end), (1.0, 2.0));
    assert_near(skinned(&asset, Some(0), 0.0)[0], DVec3::new(1.0, 0.0, 0.0));
    assert_near(skinned(&asset, Some(0), 5.0)[0], DVec3::new(2.0, 0.0, 0.0));
}

#[test]
fn matrix_and_trs_nodes_place_a_mesh_alike() {
    // T(1,2,3) Rz(90°): (1,0,0) -> (0,1,0) + (1,2,3) = (1,3,3).
    let mut b = Builder::new();
    let mesh = b.mesh(&TRIANGLE, &[]);
    b.node(json::Node {
        mesh: Some(mesh),
        matrix: Some([
            0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 2.0, 3.0, 1.0,
        ]),
        ..Default::default()
    });
    b.node(json::Node {
        mesh: Some(mesh),
        translation: Some([1.0, 2.0, 3.0]),
        rotation: Some(json::scene::UnitQuaternion([
            0.0, 0.0, SQRT_HALF, SQRT_HALF,
        ])),
        ..Default::default()
    });
    let v = skinned(&parse(&b.glb()), None, 0.0);
    assert_near(v[0], DVec3::new(1.0, 3.0, 3.0));
    assert_near(v[3], DVec3::new(1.0, 3.0, 3.0));
}

#[test]
fn the_skinned_nodes_own_transform_is_ignored() {
    // Mesh node at (100, 0, 0), joint at (0, 1, 0) with an identity IBM: (1,0,0) -> (1,1,0).
    let mut b = Builder::new();
    let influences = b.rigid_influences(&[0; 3]);
    let mesh = b.mesh(&TRIANGLE, &[influences]);
    let joint = b.node(at([0.0, 1.0, 0.0]));
    let skin = b.skin(&[joint], Some(&[translation_matrix([0.0; 3])]), None);
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        translation: Some([100.0, 0.0, 0.0]),
        ..Default::default()
    });
    assert_near(
        skinned(&parse(&b.glb()), None, 0.0)[0],
        DVec3::new(1.0, 1.0, 0.0),
    );
}

#[test]
fn missing_inverse_bind_matrices_are_the_identity() {
    let mut b = Builder::new();
    let influences = b.rigid_influences(&[0; 3]);
    let mesh = b.mesh(&TRIANGLE, &[influences]);
    let joint = b.node(at([0.0, 1.0, 0.0]));
    let skin = b.skin(&[joint], None, None);
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    let asset = parse(&b.glb());
    assert_eq!(asset.skins[0].inverse_bind, vec![DMat4::IDENTITY]);
    assert_near(skinned(&asset, None, 0.0)[0], DVec3::new(1.0, 1.0, 0.0));
}

#[test]
fn an_inverse_bind_matrix_undoes_the_joints_rest_placement() {
    let mut b = Builder::new();
    let influences = b.rigid_influences(&[0; 3]);
    let mesh = b.mesh(&TRIANGLE, &[influences]);
    let joint = b.node(at([0.0, 1.0, 0.0]));
    let skin = b.skin(
        &[joint],
        Some(&[translation_matrix([0.0, -1.0, 0.0])]),
        None,
    );
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    b.clip(
        "lift",
        &[(
            joint,
            Property::Translation,
            Interpolation::Linear,
            &[0.0, 1.0],
            &[0.0, 1.0, 0.0, 0.0, 3.0, 0.0],
        )],
    );
    let asset = parse(&b.glb());
    // At rest J = T(0,1,0) T(0,-1,0) = I; at t = 0.5 the joint is at y = 2: +1.
    assert_near(skinned(&asset, None, 0.0)[0], DVec3::new(1.0, 0.0, 0.0));
    assert_near(skinned(&asset, Some(0), 0.5)[0], DVec3::new(1.0, 1.0, 0.0));
}

#[test]
fn joints_outside_the_skeleton_roots_subtree_still_move_the_mesh() {
    // skeleton = node A; the joint B is A's sibling at (0, 0, 5).
    let mut b = Builder::new();
    let influences = b.rigid_influences(&[0; 3]);
    let mesh = b.mesh(&TRIANGLE, &[influences]);
    let a = b.node(at([7.0, 0.0, 0.0]));
    let joint = b.node(at([0.0, 0.0, 5.0]));
    let skin = b.skin(&[joint], None, Some(a));
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    assert_near(
        skinned(&parse(&b.glb()), None, 0.0)[0],
        DVec3::new(1.0, 0.0, 5.0),
    );
}

#[test]
fn two_meshes_sharing_one_skin_share_its_palette_entries() {
    let mut b = Builder::new();
    let influences = b.rigid_influences(&[0; 3]);
    let first = b.mesh(&TRIANGLE, &[influences]);
    let second = b.mesh(&TRIANGLE, &[influences]);
    let joint = b.node(at([0.0, 2.0, 0.0]));
    let skin = b.skin(&[joint], None, None);
    for mesh in [first, second] {
        b.node(json::Node {
            mesh: Some(mesh),
            skin: Some(skin),
            ..Default::default()
        });
    }
    let asset = parse(&b.glb());
    assert_eq!(Figure::from_asset(&asset).palette.len(), 1);
    let v = skinned(&asset, None, 0.0);
    assert_near(v[0], DVec3::new(1.0, 2.0, 0.0));
    assert_near(v[3], DVec3::new(1.0, 2.0, 0.0));
}

/// Joint 0 at the origin, joint 1 at (1, 0, 0); one vertex at the origin with `influences`.
fn two_joints(
    joints: (&[u8], ComponentType),
    weights: (&[u8], ComponentType, bool),
) -> Result<GltfAsset, String> {
    let mut b = Builder::new();
    let j = b.accessor(joints.0, 3, joints.1, Type::Vec4, false);
    let w = b.accessor(weights.0, 3, weights.1, Type::Vec4, weights.2);
    let mesh = b.mesh(&[[0.0; 3]; 3], &[(j, w)]);
    let j0 = b.node(at([0.0; 3]));
    let j1 = b.node(at([1.0, 0.0, 0.0]));
    let skin = b.skin(&[j0, j1], None, None);
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    GltfAsset::parse(&b.glb(), Path::new("two_joints.glb")).map_err(|e| e.to_string())
}

#[test]
fn u8_and_u16_joints_with_normalised_weights() {
    // u8 joints, u8 normalised weights 128/255 and 127/255: x = 127/255.
    let joints: Vec<u8> = [0u8, 1, 0, 0].repeat(3);
    let weights: Vec<u8> = [128u8, 127, 0, 0].repeat(3);
    let asset = two_joints(
        (&joints, ComponentType::U8),
        (&weights, ComponentType::U8, true),
    )
    .unwrap();
    assert_near(
        skinned(&asset, None, 0.0)[0],
        DVec3::new(127.0 / 255.0, 0.0, 0.0),
    );
    assert!(asset.warnings.is_empty(), "{:?}", asset.warnings);
    // u16 joints, u16 normalised weights 16384/65535 and 49151/65535: x = 49151/65535.
    let joints: Vec<u8> = [0u16, 1, 0, 0]
        .repeat(3)
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let weights: Vec<u8> = [16384u16, 49151, 0, 0]
        .repeat(3)
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let asset = two_joints(
        (&joints, ComponentType::U16),
        (&weights, ComponentType::U16, true),
    )
    .unwrap();
    assert_near(
        skinned(&asset, None, 0.0)[0],
        DVec3::new(49151.0 / 65535.0, 0.0, 0.0),
    );
}

#[test]
fn weights_far_from_one_are_renormalised_with_one_warning() {
    // f32 weights 3 and 1 on every vertex: 0.75 and 0.25, x = 0.25.
    let joints: Vec<u8> = [0u8, 1, 0, 0].repeat(3);
    let weights = gltf_build::f32_bytes(&[3.0, 1.0, 0.0, 0.0].repeat(3));
    let asset = two_joints(
        (&joints, ComponentType::U8),
        (&weights, ComponentType::F32, false),
    )
    .unwrap();
    assert_near(skinned(&asset, None, 0.0)[0], DVec3::new(0.25, 0.0, 0.0));
    assert_eq!(asset.warnings.len(), 1, "{:?}", asset.warnings);
    let text = asset.warnings[0].to_string();
    assert!(
        text.contains("3 vertices' weights do not sum to 1") && text.contains("renormalised"),
        "{text}"
    );
}

#[test]
fn weights_summing_to_zero_bind_to_the_nearest_joint_with_one_warning() {
    let joints: Vec<u8> = [0u8, 1, 0, 0].repeat(3);
    let weights = gltf_build::f32_bytes(&[0.0; 12]);
    let mut b = Builder::new();
    let j = b.accessor(&joints, 3, ComponentType::U8, Type::Vec4, false);
    let w = b.accessor(&weights, 3, ComponentType::F32, Type::Vec4, false);
    // The vertices sit at (0.9, 0, 0): nearest to joint 1's bind origin (1, 0, 0).
    let mesh = b.mesh(&[[0.9, 0.0, 0.0]; 3], &[(j, w)]);
    let j0 = b.node(at([0.0; 3]));
    let j1 = b.node(at([1.0, 0.0, 0.0]));
    let skin = b.skin(
        &[j0, j1],
        Some(&[
            translation_matrix([0.0; 3]),
            translation_matrix([-1.0, 0.0, 0.0]),
        ]),
        None,
    );
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    b.clip(
        "up",
        &[(
            j1,
            Property::Translation,
            Interpolation::Linear,
            &[0.0, 1.0],
            &[1.0, 0.0, 0.0, 1.0, 4.0, 0.0],
        )],
    );
    let asset = parse(&b.glb());
    assert_eq!(asset.warnings.len(), 1, "{:?}", asset.warnings);
    assert!(asset.warnings[0].to_string().contains("summing to 0"));
    // Joint 1 rises by 4 at t = 1: the vertex follows it.
    assert_near(skinned(&asset, Some(0), 1.0)[0], DVec3::new(0.9, 4.0, 0.0));
}

#[test]
fn joints_1_and_weights_1_give_eight_influences() {
    // Joint k at (k, 0, 0), each weight 1/8 over JOINTS_0 (0..4) and JOINTS_1 (4..8):
    // x = (0 + 1 + ... + 7) / 8 = 3.5.
    let mut b = Builder::new();
    let set0: Vec<u8> = [0u8, 1, 2, 3].repeat(3);
    let set1: Vec<u8> = [4u8, 5, 6, 7].repeat(3);
    let w: Vec<f32> = vec![0.125; 12];
    let j0 = b.accessor(&set0, 3, ComponentType::U8, Type::Vec4, false);
    let w0 = b.floats(&w, Type::Vec4);
    let j1 = b.accessor(&set1, 3, ComponentType::U8, Type::Vec4, false);
    let w1 = b.floats(&w, Type::Vec4);
    let mesh = b.mesh(&[[0.0; 3]; 3], &[(j0, w0), (j1, w1)]);
    let joints: Vec<_> = (0..8).map(|k| b.node(at([k as f32, 0.0, 0.0]))).collect();
    let skin = b.skin(&joints, None, None);
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    let asset = parse(&b.glb());
    assert_eq!(Figure::from_asset(&asset).max_influences(), 8);
    assert_near(skinned(&asset, None, 0.0)[0], DVec3::new(3.5, 0.0, 0.0));
}

#[test]
fn a_two_thousand_joint_skin_loads_and_skins() {
    // Joint k at (k, 0, 0) under one root; triangle k's vertices bound to joint k
    // (`gltf_build::joint_row`), so vertex 3k + c sits at corner c moved by (k, 0, 0).
    let n = 2000usize;
    let asset = parse(&gltf_build::joint_row(n, 1.0));
    assert_eq!(Figure::from_asset(&asset).palette.len(), n);
    let v = skinned(&asset, None, 0.0);
    assert_near(v[3 * 1999], DVec3::new(1999.0, 0.0, 0.0));
    assert_near(v[3 * 1997 + 1], DVec3::new(1997.0, 1.0, 0.0));
    assert_near(v[2], DVec3::new(0.0, 0.0, 0.2));
}

#[test]
fn a_rigid_part_on_an_animated_node_follows_it() {
    // The kenney case: no skin; parent P animated from (0,0,0) to (0,0,2) over 1 s, child C at
    // rest (1, 0, 0) with the mesh: at t = 0.5 the vertex (1,0,0) is at (2, 0, 1).
    let mut b = Builder::new();
    let mesh = b.mesh(&TRIANGLE, &[]);
    let p = b.node(json::Node::default());
    let c = b.node(json::Node {
        mesh: Some(mesh),
        translation: Some([1.0, 0.0, 0.0]),
        ..Default::default()
    });
    b.set_children(p, &[c]);
    b.clip(
        "walk",
        &[(
            p,
            Property::Translation,
            Interpolation::Linear,
            &[0.0, 1.0],
            &[0.0, 0.0, 0.0, 0.0, 0.0, 2.0],
        )],
    );
    let asset = parse(&b.glb());
    assert!(asset.skins.is_empty());
    assert_near(skinned(&asset, Some(0), 0.5)[0], DVec3::new(2.0, 0.0, 1.0));
}

#[test]
fn a_gltf_with_its_bin_beside_it_and_a_data_uri_load() {
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf_import_bin");
    std::fs::create_dir_all(&scratch).unwrap();
    let build = || {
        let mut b = Builder::new();
        let mesh = b.mesh(&TRIANGLE, &[]);
        b.node(at([0.0, 0.0, 3.0]));
        b.root.nodes[0].mesh = Some(mesh);
        b
    };
    let (text, bin) = build().gltf("tri%20angle.bin");
    std::fs::write(scratch.join("tri angle.bin"), &bin).unwrap();
    std::fs::write(scratch.join("tri.gltf"), &text).unwrap();
    let asset = GltfAsset::load(&scratch.join("tri.gltf")).unwrap();
    assert_near(skinned(&asset, None, 0.0)[0], DVec3::new(1.0, 0.0, 3.0));
    // The same bytes as a data URI (RFC 2397, base64).
    let (_, bin) = build().gltf("x");
    let uri = format!("data:application/octet-stream;base64,{}", base64(&bin));
    let (text, _) = build().gltf(&uri);
    let asset = GltfAsset::parse(&text, Path::new("inline.gltf")).unwrap();
    assert_near(skinned(&asset, None, 0.0)[0], DVec3::new(1.0, 0.0, 3.0));
    // And a missing .bin names the file it looked for.
    std::fs::remove_file(scratch.join("tri angle.bin")).unwrap();
    let error = GltfAsset::load(&scratch.join("tri.gltf"))
        .err()
        .unwrap()
        .to_string();
    assert!(
        error.contains("tri.gltf") && error.contains("tri angle.bin"),
        "{error}"
    );
}

/// A small valid skinned file to break in the bad-input tests.
fn small_skinned() -> Vec<u8> {
    let mut b = Builder::new();
    let influences = b.rigid_influences(&[0; 3]);
    let mesh = b.mesh(&TRIANGLE, &[influences]);
    let joint = b.node(at([0.0, 1.0, 0.0]));
    let skin = b.skin(&[joint], None, None);
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    b.glb()
}

#[test]
fn a_truncated_glb_is_an_error_naming_the_lengths() {
    let bytes = small_skinned();
    let error = parse_err(&bytes[..bytes.len() - 10]);
    assert!(
        error.starts_with("bad.glb: truncated GLB: the header declares"),
        "{error}"
    );
    assert!(parse_err(&bytes[..7]).contains("truncated GLB"));
}

#[test]
fn a_chunk_longer_than_the_file_is_a_bad_chunk_length() {
    let mut bytes = small_skinned();
    // The JSON chunk's length field (bytes 12..16) claims 1 MB.
    bytes[12..16].copy_from_slice(&1_000_000u32.to_le_bytes());
    let error = parse_err(&bytes);
    assert!(
        error.contains("bad chunk length: chunk 0 at byte 12 declares 1000000 bytes"),
        "{error}"
    );
}

#[test]
fn an_accessor_past_its_buffer_view_is_an_error_naming_it() {
    let mut b = Builder::new();
    let influences = b.rigid_influences(&[0; 3]);
    let mesh = b.mesh(&TRIANGLE, &[influences]);
    b.node(json::Node {
        mesh: Some(mesh),
        ..Default::default()
    });
    // The POSITION accessor (index 2) claims 5 vertices in a 36-byte view.
    b.root.accessors[2].count = json::validation::USize64(5);
    let error = parse_err(&b.glb());
    assert!(
        error.contains("accessor 2 (POSITION of mesh 0 primitive 0)")
            && error.contains("reach past the end of buffer view"),
        "{error}"
    );
}

#[test]
fn a_joint_index_beyond_the_skin_is_an_error() {
    let mut b = Builder::new();
    let influences = b.rigid_influences(&[5; 3]);
    let mesh = b.mesh(&TRIANGLE, &[influences]);
    let joint = b.node(at([0.0, 1.0, 0.0]));
    let skin = b.skin(&[joint], None, None);
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    let error = parse_err(&b.glb());
    assert!(
        error.contains(
            "JOINTS_0 of mesh 0 primitive 0: vertex 0 names joint 5, but skin skin 0 has 1 joints"
        ),
        "{error}"
    );
}

#[test]
fn nan_or_huge_keyframes_and_positions_are_errors() {
    for bad in [f32::NAN, 1e30] {
        let mut b = Builder::new();
        let mesh = b.mesh(&TRIANGLE, &[]);
        let node = b.node(json::Node {
            mesh: Some(mesh),
            ..Default::default()
        });
        b.clip(
            "c",
            &[(
                node,
                Property::Translation,
                Interpolation::Linear,
                &[0.0, 1.0],
                &[0.0, 0.0, 0.0, bad, 0.0, 0.0],
            )],
        );
        let error = parse_err(&b.glb());
        assert!(
            error.contains(
                "animation c channel 0: expected finite key values of magnitude at most 1e6"
            ),
            "{error}"
        );
        let mut b = Builder::new();
        let mesh = b.mesh(&[[0.0; 3], [bad, 0.0, 0.0], [0.0; 3]], &[]);
        b.node(json::Node {
            mesh: Some(mesh),
            ..Default::default()
        });
        let error = parse_err(&b.glb());
        assert!(
            error.contains("POSITION of mesh 0 primitive 0")
                && error.contains("magnitude at most 1e6"),
            "{error}"
        );
    }
}

/// Found by `make fuzz` (the gltf target): gltf-json leaves channel targets unvalidated and
/// the `gltf` crate unwraps them, so both of these panicked inside it.
#[test]
fn a_channel_with_an_unknown_path_or_a_missing_node_is_an_error() {
    let clip = |b: &mut Builder| {
        let mesh = b.mesh(&TRIANGLE, &[]);
        let node = b.node(json::Node {
            mesh: Some(mesh),
            ..Default::default()
        });
        b.clip(
            "c",
            &[(
                node,
                Property::Translation,
                Interpolation::Linear,
                &[0.0, 1.0],
                &T_KEYS,
            )],
        );
    };
    let mut b = Builder::new();
    clip(&mut b);
    // The same length, so the GLB's chunk lengths still hold.
    let bytes = b.glb();
    let (from, to) = (&b"\"translation\""[..], &b"\"tbanslation\""[..]);
    let at = bytes
        .windows(from.len())
        .position(|w| w == from)
        .expect("the channel's path in the JSON");
    let mut bad = bytes.clone();
    bad[at..at + to.len()].copy_from_slice(to);
    let error = parse_err(&bad);
    assert!(
        error.contains(
            "animation c channel 0: expected a target path of translation, rotation, scale or weights"
        ),
        "{error}"
    );

    let mut b = Builder::new();
    clip(&mut b);
    b.root.animations[0].channels[0].target.node = json::Index::new(7);
    let error = parse_err(&b.glb());
    assert!(
        error.contains("animation c channel 0: expected a target node below 1")
            && error.contains("found node 7"),
        "{error}"
    );
}

/// Found by `make fuzz` (the gltf target): gltf-json's own validation looked the POSITION
/// accessor up unchecked and panicked.
#[test]
fn a_position_accessor_past_the_last_accessor_is_an_error() {
    let mut b = Builder::new();
    let mesh = b.mesh(&TRIANGLE, &[]);
    b.node(json::Node {
        mesh: Some(mesh),
        ..Default::default()
    });
    let position = json::validation::Checked::Valid(json::mesh::Semantic::Positions);
    b.root.meshes[0].primitives[0]
        .attributes
        .insert(position, json::Index::new(40));
    let error = parse_err(&b.glb());
    assert!(
        error.contains("POSITION of mesh 0 primitive 0: expected an accessor below")
            && error.contains("found accessor 40"),
        "{error}"
    );
}

#[test]
fn an_unsupported_required_extension_is_refused_and_a_used_one_noted() {
    let mut b = Builder::new();
    let mesh = b.mesh(&TRIANGLE, &[]);
    b.node(json::Node {
        mesh: Some(mesh),
        ..Default::default()
    });
    b.root.extensions_used = vec![
        "KHR_draco_mesh_compression".into(),
        "KHR_texture_transform".into(),
    ];
    b.root.extensions_required = vec!["KHR_draco_mesh_compression".into()];
    let error = parse_err(&b.glb());
    assert!(
        error.contains("requires the extension KHR_draco_mesh_compression"),
        "{error}"
    );

    let mut b = Builder::new();
    let mesh = b.mesh(&TRIANGLE, &[]);
    b.node(json::Node {
        mesh: Some(mesh),
        ..Default::default()
    });
    b.root.extensions_used = vec!["KHR_materials_unlit".into()];
    let asset = parse(&b.glb());
    assert_eq!(asset.notes, vec!["extension KHR_materials_unlit is used by the file but ignored (it changes only the look)".to_string()]);

    // KHR_texture_transform is read (docs/gltf.md, "Materials"): no note.
    let mut b = Builder::new();
    let mesh = b.mesh(&TRIANGLE, &[]);
    b.node(json::Node {
        mesh: Some(mesh),
        ..Default::default()
    });
    b.root.extensions_used = vec!["KHR_texture_transform".into()];
    b.root.extensions_required = vec!["KHR_texture_transform".into()];
    assert!(parse(&b.glb()).notes.is_empty());
}

#[test]
fn the_shared_models_load_with_their_skins_and_clips() {
    let data = require_shared_data!();
    let cesium = GltfAsset::load(&data.join("gltf/CesiumMan_with_light.glb")).unwrap();
    assert_eq!(cesium.skins.len(), 1);
    assert_eq!(cesium.skins[0].joints.len(), 19);
    assert_eq!(cesium.clips.len(), 1);
    let robot = GltfAsset::load(&data.join("gltf/RobotExpressive.glb")).unwrap();
    assert_eq!(robot.skins.len(), 4);
    assert!(robot.skins.iter().all(|s| s.joints.len() == 43));
    assert_eq!(robot.clips.len(), 14);
    assert!(robot.clips.iter().any(|c| c.name == "Walking"));
    assert!(
        robot
            .notes
            .iter()
            .any(|n| n.contains("morph targets are not applied"))
    );
    let kenney = GltfAsset::load(&data.join("gltf/kenney_character.glb")).unwrap();
    assert!(kenney.skins.is_empty());
    assert_eq!(kenney.meshes.len(), 6);
    assert_eq!(kenney.clips.len(), 4);
}

/// The figure's vertices that `instance` (an index into `asset.meshes`) draws.
fn instance_vertices(figure: &Figure, instance: usize) -> Vec<usize> {
    let mut out: Vec<usize> = figure
        .parts
        .iter()
        .filter(|p| p.instance == instance)
        .flat_map(|p| &figure.triangles[p.first_triangle..p.first_triangle + p.triangle_count])
        .flatten()
        .map(|&v| v as usize)
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

fn diagonal(points: &[DVec3]) -> f64 {
    let (lo, hi) = points
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    lo.distance(hi)
}

/// Runs Blender's importer on `file` and compares its evaluated meshes with marionette's CPU
/// skin at ¼ steps of each named clip. The correspondence (docs/gltf.md, "Import"): a Blender
/// mesh object is the mesh instance of the node it is named after (Blender's `.001` suffixes
/// removed), and a Blender vertex is matched to the nearest vertex of that instance at the
/// same time (Blender merges and splits seam vertices, and its rest pose is its own, so there
/// is no index or rest-position correspondence); its distance is the error. Returns per clip
/// and time the largest error as a fraction of the posed figure's bounding-box diagonal.
fn blender_errors(file: &Path, clips: &[&str]) -> Vec<(String, f64, f64, usize)> {
    let asset = GltfAsset::load(file).unwrap();
    let figure = Figure::from_asset(&asset);
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf_import_blender");
    std::fs::create_dir_all(&scratch).unwrap();
    let out = scratch.join(format!(
        "{}.json",
        file.file_stem().unwrap().to_string_lossy()
    ));
    let mut cmd = std::process::Command::new("blender");
    cmd.args([
        "-b",
        "--factory-startup",
        "--python-exit-code",
        "1",
        "--python",
    ])
    .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/gltf/blender_import_check.py"))
    .arg("--")
    .arg(file)
    .arg(&out);
    let mut times = Vec::new();
    for (k, name) in clips.iter().enumerate() {
        let c = asset.clip_index(name).unwrap();
        let clip = &asset.clips[c];
        if k > 0 {
            cmd.arg("+");
        }
        cmd.arg(name);
        for q in 0..4 {
            let t = clip.start + clip.duration() * q as f64 / 4.0;
            cmd.arg(format!("{t}"));
            times.push((name.to_string(), c, t));
        }
    }
    let status = cmd.output().expect("blender runs");
    assert!(
        status.status.success(),
        "blender failed: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let point = |v: &serde_json::Value| {
        DVec3::new(
            v[0].as_f64().unwrap(),
            v[1].as_f64().unwrap(),
            v[2].as_f64().unwrap(),
        )
    };
    let mut results = Vec::new();
    for (name, c, t) in times {
        let mut pose = asset.new_pose();
        asset.pose_at(Some(c), t, &mut pose);
        let mut palette = vec![DMat4::IDENTITY; figure.palette.len()];
        figure.palette(&pose, &mut palette);
        let ours = figure.skin_cpu(&palette);
        let diag = diagonal(&ours);
        let key = format!("{name}@{}", blender_float(t));
        let mut worst = 0.0f64;
        let mut compared = 0;
        for object in report["objects"].as_array().unwrap() {
            let object_name = object["name"].as_str().unwrap();
            let base = object_name.split('.').next().unwrap_or(object_name);
            let instance = asset
                .meshes
                .iter()
                .position(|m| asset.nodes[m.node].name == object_name)
                .or_else(|| {
                    asset
                        .meshes
                        .iter()
                        .position(|m| asset.nodes[m.node].name == base)
                })
                .unwrap_or_else(|| panic!("no mesh node named {object_name}"));
            let candidates = instance_vertices(&figure, instance);
            let posed = object["posed"][&key]
                .as_array()
                .unwrap_or_else(|| panic!("{key}"));
            for p in posed {
                let p = point(p);
                let nearest = candidates
                    .iter()
                    .map(|&v| ours[v].distance(p))
                    .fold(f64::INFINITY, f64::min);
                worst = worst.max(nearest);
                compared += 1;
            }
        }
        results.push((name, t, worst / diag, compared));
    }
    results
}

/// Python's `repr` of a float, which names the Blender report's keys.
fn blender_float(t: f64) -> String {
    let text = format!("{t:?}");
    if text.contains('.') || text.contains('e') {
        text
    } else {
        format!("{text}.0")
    }
}

#[test]
fn blender_agrees_with_the_cpu_skin_on_the_shared_models() {
    let data = require_shared_data!();
    if std::process::Command::new("blender")
        .arg("--version")
        .output()
        .is_err()
    {
        common::note(
            "blender is not installed (make deps installs it); skipping the Blender check",
        );
        return;
    }
    let cases: [(&str, &[&str]); 2] = [
        ("gltf/CesiumMan_with_light.glb", &["Animation_0_Armature"]),
        ("gltf/RobotExpressive.glb", &["Walking", "Dance"]),
    ];
    for (file, clips) in cases {
        // One Blender session per clip: Blender keeps the last pose of bones a clip does not
        // key (Dance keys 11 of Walking's 19 channels), where glTF returns them to the nodes'
        // static transforms.
        let results = clips
            .iter()
            .flat_map(|&clip| blender_errors(&data.join(file), &[clip]));
        for (clip, t, error, vertices) in results {
            eprintln!(
                "blender vs marionette: {file} {clip} t = {t:.4} s: largest error {error:.2e} of the diagonal over {vertices} Blender vertices"
            );
            assert!(
                error <= 1e-4,
                "{file} {clip} at {t}: {error:e} of the diagonal"
            );
        }
    }
}

#[test]
fn skin_gpu_equals_the_cpu_skin_on_every_shared_model() {
    let data = require_shared_data!();
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf_import_gpu");
    std::fs::create_dir_all(&scratch).unwrap();
    let cases = [
        ("CesiumMan_with_light.glb", "0", "1.0"),
        ("RobotExpressive.glb", "Dance", "1.6"),
        ("kenney_character.glb", "walk", "0.2"),
    ];
    for (file, clip, time) in cases {
        let mut outputs = Vec::new();
        for gpu in [false, true] {
            let out = scratch.join(format!("{file}_{gpu}.obj"));
            let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"));
            cmd.arg("skin")
                .arg("--gltf")
                .arg(data.join("gltf").join(file))
                .args(["--animation", clip, "--time", time, "--out"])
                .arg(&out);
            if gpu {
                cmd.args(["--gpu", "--validate"]);
            }
            let output = cmd.output().unwrap();
            assert!(
                output.status.success(),
                "{cmd:?}: {}",
                String::from_utf8_lossy(&output.stderr)
            );
            outputs.push(common::obj_positions(&out));
        }
        let diag = diagonal(&outputs[0]);
        let worst = outputs[0]
            .iter()
            .zip(&outputs[1])
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f64::max);
        eprintln!(
            "skin --gpu vs CPU: {file} {clip} at {time} s: largest error {:.2e} of the diagonal",
            worst / diag
        );
        assert_eq!(outputs[0].len(), outputs[1].len());
        assert!(worst <= 1e-5 * diag, "{file}: {worst} (diagonal {diag})");
    }
}

/// The flags that drive a capture on a fitted rig mean nothing to a glTF character: with
/// --gltf they are refused by name before the file is read, on every command that takes both,
/// rather than silently dropped.
#[test]
fn capture_flags_with_gltf_are_refused_naming_them() {
    let scratch = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf_capture_flags");
    let out = scratch.join("out.glb");
    for command in ["render", "skin", "export-gltf"] {
        for (flags, named) in [
            (
                &["--retarget", "absolute"][..],
                "--retarget drives a capture",
            ),
            (&["--root-motion", "in-place"][..], "--root-motion drives"),
            (
                &["--joint-map", "names.txt", "--source-fps", "60"][..],
                "--joint-map, --source-fps drive a capture",
            ),
        ] {
            let output = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
                .arg(command)
                .args(["--gltf", "missing.glb", "--out"])
                .arg(&out)
                .args(flags)
                .output()
                .unwrap();
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert!(!output.status.success(), "{command} {flags:?}: {stderr}");
            assert!(stderr.contains(named), "{command} {flags:?}: {stderr}");
            assert!(stderr.contains("plays its own clip"), "{stderr}");
        }
    }
    assert!(!out.exists());
}
