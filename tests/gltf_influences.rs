//! More than four influences and rigs larger than a uniform block (issue 23, docs/gltf.md
//! "Import"): a synthetic glTF with `JOINTS_1`/`WEIGHTS_1` skinned by every path against
//! positions worked out by hand, a 2,000-joint skin through the storage-buffer fallback, and the
//! GPU's skin against the CPU's on the shared models.

mod common;
#[path = "common/gltf_build.rs"]
mod gltf_build;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat4, DVec3, Mat4, Vec3};
use gltf_build::{Builder, at};
use gltf_json as json;
use json::accessor::{ComponentType, Type};
use marionette::gpu::palette::UploadStrategy;
use marionette::gpu::{Context, Validation};
use marionette::render::camera::Camera;
use marionette::render::gltf_character::{GltfCharacter, upload_for};
use marionette::render::skinned::{
    GroundPush, RendererOptions, SkinnedMesh, SkinnedRenderer, UploadOptions,
};
use marionette::render::upload::UploadPath;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gltf_influences");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Joint k's offset: the skin's joints are children of the root at these translations, with no
/// inverse bind matrices (the identity), so at rest joint k's skinning matrix is T(OFFSETS[k])
/// and a vertex moves by sum_i w_i OFFSETS[j_i]. The last four point along y, far from the
/// first four's x, so a dropped influence shows.
const OFFSETS: [[f32; 3]; 8] = [
    [1.0, 0.0, 0.0],
    [2.0, 0.0, 0.0],
    [3.0, 0.0, 0.0],
    [4.0, 0.0, 0.0],
    [0.0, 10.0, 0.0],
    [0.0, 20.0, 0.0],
    [0.0, 30.0, 0.0],
    [0.0, 40.0, 0.0],
];

/// The rest positions of the triangle, across the offsets' xy plane so that it stays wide.
const REST: [[f32; 3]; 3] = [[-10.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 0.0, 10.0]];

/// Each vertex's (joint, weight) pairs as `JOINTS_0` + `JOINTS_1` and `WEIGHTS_0` +
/// `WEIGHTS_1` hold them (the joints shuffled, the weights summing to 1): vertex 0 has 8
/// influences, vertex 1 has 5, vertex 2 has 4 (its second set all zero).
const INFLUENCES: [[(u8, f32); 8]; 3] = [
    [
        (3, 0.30),
        (1, 0.20),
        (0, 0.15),
        (2, 0.12),
        (7, 0.10),
        (4, 0.07),
        (6, 0.04),
        (5, 0.02),
    ],
    [
        (0, 0.40),
        (5, 0.25),
        (1, 0.15),
        (2, 0.12),
        (6, 0.08),
        (0, 0.0),
        (0, 0.0),
        (0, 0.0),
    ],
    [
        (2, 0.50),
        (3, 0.30),
        (0, 0.15),
        (1, 0.05),
        (0, 0.0),
        (0, 0.0),
        (0, 0.0),
        (0, 0.0),
    ],
];

/// Weight `i` of vertex `v` as the file holds it: f32 in set 0, normalised u16 (n / 65535,
/// n = round(65535 w)) in set 1.
fn stored_weight(v: usize, i: usize) -> f64 {
    let w = INFLUENCES[v][i].1;
    if i < 4 {
        f64::from(w)
    } else {
        f64::from(quantised(w)) / 65535.0
    }
}

fn quantised(w: f32) -> u16 {
    (w * 65535.0).round() as u16
}

/// Vertex `v` skinned at rest by hand: every influence, or (`four`) the 4 largest, each divided
/// by their sum (the importer's renormalisation). The 4 largest are the first four of
/// `INFLUENCES` (written in decreasing order).
fn by_hand(v: usize, four: bool) -> DVec3 {
    let kept = if four { 4 } else { 8 };
    let sum: f64 = (0..kept).map(|i| stored_weight(v, i)).sum();
    let offset: DVec3 = (0..kept)
        .map(|i| {
            let joint = INFLUENCES[v][i].0 as usize;
            Vec3::from(OFFSETS[joint]).as_dvec3() * stored_weight(v, i)
        })
        .sum();
    Vec3::from(REST[v]).as_dvec3() + offset / sum
}

/// The synthetic file: the triangle with its two influence sets (u8 joints and f32 weights in
/// set 0, u16 joints and normalised u16 weights in set 1), 8 joints under one root.
fn eight_influence_file() -> PathBuf {
    let mut b = Builder::new();
    let mut sets = Vec::new();
    for set in 0..2 {
        let pairs = INFLUENCES.map(|row| [0, 1, 2, 3].map(|k| row[4 * set + k]));
        let (joints, weights) = if set == 0 {
            let joints: Vec<u8> = pairs.iter().flatten().map(|&(j, _)| j).collect();
            let weights: Vec<f32> = pairs.iter().flatten().map(|&(_, w)| w).collect();
            let j = b.accessor(&joints, 3, ComponentType::U8, Type::Vec4, false);
            (j, b.floats(&weights, Type::Vec4))
        } else {
            let joints: Vec<u8> = pairs
                .iter()
                .flatten()
                .flat_map(|&(j, _)| u16::from(j).to_le_bytes())
                .collect();
            // Normalised u16 (`stored_weight`); the importer renormalises the sum to 1.
            let weights: Vec<u8> = pairs
                .iter()
                .flatten()
                .flat_map(|&(_, w)| quantised(w).to_le_bytes())
                .collect();
            let j = b.accessor(&joints, 3, ComponentType::U16, Type::Vec4, false);
            let w = b.accessor(&weights, 3, ComponentType::U16, Type::Vec4, true);
            (j, w)
        };
        sets.push((joints, weights));
    }
    let mesh = b.mesh(&REST, &sets);
    let root = b.node(json::Node::default());
    let joints: Vec<_> = OFFSETS.iter().map(|&t| b.node(at(t))).collect();
    b.set_children(root, &joints);
    let skin = b.skin(&joints, None, Some(root));
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    let file = scratch("eight_influences.glb");
    std::fs::write(&file, b.glb()).unwrap();
    file
}

/// The largest distance between `got` and `want`, over the diagonal of `want`'s box.
fn relative_error(got: &[DVec3], want: &[DVec3]) -> f64 {
    assert_eq!(got.len(), want.len());
    let (lo, hi) = want
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    let worst = got
        .iter()
        .zip(want)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f64::max);
    worst / lo.distance(hi)
}

/// The rest palette of `character` in f32 (every pose at t = 0 of no clip).
fn rest_palette(character: &GltfCharacter) -> Vec<Mat4> {
    let mut pose = character.asset.new_pose();
    let mut palette = vec![Mat4::IDENTITY; character.figure.palette.len()];
    character.palette_f32_at(0.0, &mut pose, &mut palette);
    palette
}

/// A 256x256 renderer of `mesh` through `upload`, without shadows.
fn renderer(ctx: &Arc<Context>, mesh: &SkinnedMesh, upload: UploadPath) -> SkinnedRenderer {
    let options = RendererOptions {
        width: 256,
        height: 256,
        readback: true,
        shadows: false,
    };
    let upload_options = UploadOptions {
        upload,
        ..UploadOptions::default()
    };
    SkinnedRenderer::with_upload(ctx, mesh, options, upload_options)
        .unwrap_or_else(|e| panic!("{upload}: {e}"))
}

/// The skinned positions the vertex shader of `upload` computes for `palette`.
fn captured(
    ctx: &Arc<Context>,
    mesh: &SkinnedMesh,
    palette: &[Mat4],
    upload: UploadPath,
) -> Vec<DVec3> {
    renderer(ctx, mesh, upload)
        .capture_positions(palette)
        .unwrap_or_else(|e| panic!("{upload}: {e}"))
        .iter()
        .map(|p| p.truncate().as_dvec3())
        .collect()
}

#[test]
fn the_cpu_reference_blends_all_eight_influences() {
    let character = GltfCharacter::load(&eight_influence_file(), None, 30.0).unwrap();
    assert_eq!(character.figure.max_influences(), 8);
    assert_eq!(character.truncated_vertices, 2);
    let mut pose = character.asset.new_pose();
    let mut palette = vec![DMat4::IDENTITY; character.figure.palette.len()];
    character.palette_at(0.0, &mut pose, &mut palette);
    let want: Vec<DVec3> = (0..3).map(|v| by_hand(v, false)).collect();
    let error = relative_error(&character.figure.skin_cpu(&palette), &want);
    assert!(error < 1e-5, "{error:e} of the diagonal");
}

#[test]
fn the_eight_influence_paths_match_the_hand_skin_and_the_others_the_largest_four() {
    let character = GltfCharacter::load(&eight_influence_file(), None, 30.0).unwrap();
    // Only a mesh with a vertex of more than 4 influences carries the second set.
    assert_eq!(character.mesh.influences(), 8);
    let palette = rest_palette(&character);
    let eight: Vec<DVec3> = (0..3).map(|v| by_hand(v, false)).collect();
    let four: Vec<DVec3> = (0..3).map(|v| by_hand(v, true)).collect();
    // The two differ by far more than the tolerance: the 8 keep the y offsets.
    assert!(relative_error(&four, &eight) > 0.05);
    common::gpu::with_validated_context(Validation::Synchronization, "8 influences", |ctx| {
        let push = ctx.push_descriptor().is_some();
        for path in UploadPath::ALL {
            let keeps = UploadOptions {
                upload: path,
                ..UploadOptions::default()
            }
            .influences();
            let expected = match path {
                UploadPath::Palette(UploadStrategy::UboDynamic | UploadStrategy::SsboDynamic)
                | UploadPath::ComputeSkin => 8,
                _ => 4,
            };
            assert_eq!(keeps, expected, "{path}");
            // compute-skin has no capture: its pixels are checked below.
            if path == UploadPath::ComputeSkin
                || (path == UploadPath::Palette(UploadStrategy::PushDescriptor) && !push)
            {
                continue;
            }
            let got = captured(ctx, &character.mesh, &palette, path);
            let want = if keeps == 8 { &eight } else { &four };
            let error = relative_error(&got, want);
            eprintln!("{path}: {keeps} influences, largest error {error:.2e} of the diagonal");
            assert!(error <= 1e-5, "{path}: {error:e} of the diagonal");
        }
    });
}

/// One 256x256 frame of `mesh` at `palette` through `upload`, no ground, the camera on the box
/// of the hand-skinned triangle.
fn picture(
    ctx: &Arc<Context>,
    mesh: &SkinnedMesh,
    palette: &[Mat4],
    upload: UploadPath,
) -> image::RgbaImage {
    let mut renderer = renderer(ctx, mesh, upload);
    let (lo, hi) = (0..3)
        .map(|v| by_hand(v, false).as_vec3())
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p), hi.max(p))
        });
    let camera = Camera::three_quarter(lo, hi, 1.0);
    let mut images = Vec::new();
    renderer
        .render_frames(
            1,
            |_, input| {
                input.palette.copy_from_slice(palette);
                input.view_proj = camera.view_proj(1.0);
                input.draw_ground = false;
                input.ground = GroundPush::new(Vec3::ZERO, 0.0, 1.0, 1.0);
                Ok(())
            },
            |_, image| {
                images.push(image);
                Ok(())
            },
        )
        .unwrap();
    images.remove(0)
}

#[test]
fn compute_skin_draws_the_eight_influence_skin_that_ubo_dynamic_draws() {
    let character = GltfCharacter::load(&eight_influence_file(), None, 30.0).unwrap();
    let palette = rest_palette(&character);
    let [ubo, compute, staging] =
        common::gpu::with_validated_context(Validation::Synchronization, "compute-skin", |ctx| {
            [
                UploadPath::Palette(UploadStrategy::UboDynamic),
                UploadPath::ComputeSkin,
                UploadPath::Palette(UploadStrategy::StagingCopy),
            ]
            .map(|path| picture(ctx, &character.mesh, &palette, path))
        });
    for (name, image) in [("ubo", &ubo), ("compute", &compute), ("staging", &staging)] {
        image.save(scratch(&format!("{name}.png"))).unwrap();
    }
    let differing = |a: &image::RgbaImage, b: &image::RgbaImage| {
        a.pixels()
            .zip(b.pixels())
            .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 2))
            .count()
    };
    eprintln!(
        "pixels differing by more than 2 levels: compute-skin vs ubo-dynamic {}, staging-copy vs ubo-dynamic {}",
        differing(&ubo, &compute),
        differing(&ubo, &staging)
    );
    // Both skin 8 influences with the same blend: the same pixels but for rounding at edges.
    assert!(
        differing(&ubo, &compute) < 20,
        "{} pixels differ",
        differing(&ubo, &compute)
    );
    // The 4-influence path draws the triangle elsewhere (vertex 0 6.3 units lower).
    assert!(
        differing(&ubo, &staging) > 500,
        "{} pixels differ",
        differing(&ubo, &staging)
    );
}

#[test]
fn skin_gpu_gltf_equals_the_hand_skin_with_eight_influences() {
    let file = eight_influence_file();
    let eight: Vec<DVec3> = (0..3).map(|v| by_hand(v, false)).collect();
    for gpu in [false, true] {
        let out = scratch(&format!("eight_{gpu}.obj"));
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"));
        cmd.arg("skin")
            .arg("--gltf")
            .arg(&file)
            .arg("--out")
            .arg(&out);
        if gpu {
            cmd.args(["--gpu", "--validate"]);
        }
        let output = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(output.status.success(), "{cmd:?}: {stderr}");
        // ubo-dynamic keeps all 8: no note about dropped influences.
        assert!(!stderr.contains("renormalised"), "{stderr}");
        let error = relative_error(&common::obj_positions(&out), &eight);
        assert!(error <= 1e-5, "gpu {gpu}: {error:e} of the diagonal");
    }
}

/// The 2,000-joint file (`gltf_build::joint_row`): joint k at (0.01 k, 0, 0), triangle k on it.
const JOINTS: usize = 2000;
const SPACING: f32 = 0.01;

fn two_thousand_joint_file() -> PathBuf {
    let file = scratch("joints_2000.glb");
    std::fs::write(&file, gltf_build::joint_row(JOINTS, SPACING)).unwrap();
    file
}

#[test]
fn a_two_thousand_joint_skin_falls_back_to_a_storage_buffer_and_moves_each_vertex_by_its_joint() {
    let character = GltfCharacter::load(&two_thousand_joint_file(), None, 30.0).unwrap();
    assert_eq!(character.mesh.bone_count, JOINTS);
    let want: Vec<DVec3> = (0..3 * JOINTS)
        .map(|i| {
            let p = Vec3::from(gltf_build::row_triangle_vertex(i)).as_dvec3();
            p + DVec3::new(f64::from(SPACING) * (i / 3) as f64, 0.0, 0.0)
        })
        .collect();
    let palette = rest_palette(&character);
    let got =
        common::gpu::with_validated_context(Validation::Synchronization, "2,000 joints", |ctx| {
            // 2,000 mat4 are 128,000 bytes: more than lavapipe's 65,536-byte uniform range and
            // MAX_BONES (1024) on any device.
            let (upload, note) = upload_for(ctx, JOINTS, UploadPath::default());
            let note = note.expect("the fallback says so");
            eprintln!("note: {note}");
            assert!(
                note.contains("2000 joints do not fit ubo-dynamic"),
                "{note}"
            );
            assert_eq!(upload, UploadPath::Palette(UploadStrategy::SsboDynamic));
            captured(ctx, &character.mesh, &palette, upload)
        });
    let error = relative_error(&got, &want);
    eprintln!("2,000 joints through ssbo-dynamic: largest error {error:.2e} of the diagonal");
    assert!(error <= 1e-5, "{error:e} of the diagonal");
}

#[test]
fn the_gpu_skin_equals_the_cpu_skin_on_the_shared_models_over_their_clips() {
    let data = require_shared_data!();
    let cases = [
        ("CesiumMan_with_light.glb", "0"),
        ("RobotExpressive.glb", "Walking"),
        ("RobotExpressive.glb", "Dance"),
    ];
    common::gpu::with_validated_context(Validation::Synchronization, "shared models", |ctx| {
        for (file, clip) in cases {
            let character =
                GltfCharacter::load(&data.join("gltf").join(file), Some(clip), 30.0).unwrap();
            // Neither shared model has a vertex of more than 4 influences: both keep the
            // 4-influence vertex input (the synthetic file above covers 8).
            assert_eq!(character.figure.max_influences(), 4, "{file}");
            assert_eq!(character.mesh.influences(), 4, "{file}");
            let mut pose = character.asset.new_pose();
            let n = character.figure.palette.len();
            for quarter in 0..4 {
                let seconds = character.duration() * quarter as f64 / 4.0;
                let t = character.time_in_clip(seconds).unwrap();
                let mut wide = vec![DMat4::IDENTITY; n];
                character.palette_at(t, &mut pose, &mut wide);
                let cpu = character.figure.skin_cpu(&wide);
                let narrow: Vec<Mat4> = wide.iter().map(DMat4::as_mat4).collect();
                let gpu = captured(ctx, &character.mesh, &narrow, UploadPath::default());
                let error = relative_error(&gpu, &cpu);
                eprintln!(
                    "GPU vs CPU: {file} {clip} at {seconds:.3} s: largest error {error:.2e} of the diagonal"
                );
                assert!(error <= 1e-5, "{file} {clip} at {seconds}: {error:e}");
            }
        }
    });
}
