//! More than four influences and rigs larger than a uniform block (issue 23, docs/gltf.md
//! "Import"): a synthetic glTF with `JOINTS_1`/`WEIGHTS_1` skinned by every path against
//! positions worked out by hand, `--view truncation` of a synthetic tube, a 2,000-joint skin
//! through the storage-buffer fallback on every path and through `render`/`skin --gltf`, and
//! the GPU's skin against the CPU's on the shared models.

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

/// Writes `bytes` to a scratch file of its own for this call: the tests run in parallel (and
/// another test run may share the folder), and one rewriting a shared file while another reads
/// it gives the reader a half-written file.
fn write_scratch(stem: &str, bytes: &[u8]) -> PathBuf {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let file = scratch(&format!("{stem}-{}-{call}.glb", std::process::id()));
    std::fs::write(&file, bytes).unwrap();
    file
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
    write_scratch("eight_influences", &b.glb())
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

/// `skin --gltf FILE --out NAME.obj` with `extra` flags (and with `gpu`, `--gpu
/// --validate-sync`): its stderr and the skinned positions.
fn skin_cli(file: &Path, name: &str, gpu: bool, extra: &[&str]) -> (String, Vec<DVec3>) {
    let out = scratch(&format!("{name}_{gpu}.obj"));
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"));
    cmd.arg("skin")
        .arg("--gltf")
        .arg(file)
        .args(extra)
        .arg("--out")
        .arg(&out);
    if gpu {
        cmd.args(["--gpu", "--validate-sync"]);
    }
    let output = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{cmd:?}: {stderr}");
    (stderr, common::obj_positions(&out))
}

#[test]
fn skin_gpu_gltf_equals_the_hand_skin_with_eight_influences() {
    let file = eight_influence_file();
    let eight: Vec<DVec3> = (0..3).map(|v| by_hand(v, false)).collect();
    for gpu in [false, true] {
        let (stderr, positions) = skin_cli(&file, "eight", gpu, &[]);
        // ubo-dynamic keeps all 8: no note about dropped influences.
        assert!(!stderr.contains("renormalised"), "{stderr}");
        let error = relative_error(&positions, &eight);
        assert!(error <= 1e-5, "gpu {gpu}: {error:e} of the diagonal");
    }
}

/// The 2,000-joint file (`gltf_build::joint_row`): joint k at (0.01 k, 0, 0), triangle k on it.
const JOINTS: usize = 2000;
const SPACING: f32 = 0.01;

fn two_thousand_joint_file() -> PathBuf {
    write_scratch("joints_2000", &gltf_build::joint_row(JOINTS, SPACING))
}

/// The 2,000-joint file's vertices at rest, by hand: vertex 3k + c is corner c moved by joint
/// k's offset.
fn row_by_hand() -> Vec<DVec3> {
    (0..3 * JOINTS)
        .map(|i| {
            let p = Vec3::from(gltf_build::row_triangle_vertex(i)).as_dvec3();
            p + DVec3::new(f64::from(SPACING) * (i / 3) as f64, 0.0, 0.0)
        })
        .collect()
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

/// Joints of the tube, along y at `TUBE_LENGTH * k / 7`.
const TUBE_JOINTS: usize = 8;
const TUBE_LENGTH: f64 = 2.0;

/// The raw weight of tube joint `k` at height `y`: a Gaussian of width 0.8 around the joint,
/// in f32 as the file stores it (the importer divides by the sum).
fn tube_weight(y: f64, k: usize) -> f32 {
    let joint = TUBE_LENGTH * k as f64 / (TUBE_JOINTS - 1) as f64;
    (-((y - joint) / 0.8).powi(2)).exp() as f32
}

/// Tube joint `k`'s height, in f32 as the file stores it.
fn tube_joint_y(k: usize) -> f32 {
    (TUBE_LENGTH * k as f64 / (TUBE_JOINTS - 1) as f64) as f32
}

/// Tube joint `k`'s turn about z at the end (t = 1 s) of the `bend` clip.
fn tube_bend(k: usize) -> f64 {
    0.15 * k as f64
}

/// A tube of radius 0.2 along y from 0 to 2 (9 rings of 16 segments, as a triangle soup), each
/// vertex weighted to all 8 joints (`tube_weight`: 4 in set 0, 4 in set 1), inverse bind
/// matrices undoing the joints' translations, so the rest skin is the rest shape. With `bend`,
/// a clip `bend` turns joint k about z from 0 to `tube_bend(k)` over 1 s (LINEAR). Returns the
/// file and the rest positions.
fn tube_file(bend: bool) -> (PathBuf, Vec<[f32; 3]>) {
    let (rings, segments) = (9usize, 16usize);
    let ring_y = |r: usize| TUBE_LENGTH * r as f64 / (rings - 1) as f64;
    let corner = |r: usize, s: usize| {
        let a = std::f64::consts::TAU * (s % segments) as f64 / segments as f64;
        [
            (0.2 * a.cos()) as f32,
            ring_y(r) as f32,
            (0.2 * a.sin()) as f32,
        ]
    };
    let mut positions = Vec::new();
    for r in 0..rings - 1 {
        for s in 0..segments {
            let quad = [(r, s), (r + 1, s), (r + 1, s + 1), (r, s + 1)];
            for k in [0, 1, 2, 0, 2, 3] {
                positions.push(corner(quad[k].0, quad[k].1));
            }
        }
    }
    let heights: Vec<f64> = positions.iter().map(|p| f64::from(p[1])).collect();
    let mut b = Builder::new();
    let n = positions.len();
    let mut sets = Vec::new();
    for set in 0..2 {
        let joints: Vec<u8> = (0..n)
            .flat_map(|_| [0, 1, 2, 3].map(|k| (4 * set + k) as u8))
            .collect();
        let weights: Vec<f32> = heights
            .iter()
            .flat_map(|&y| [0, 1, 2, 3].map(|k| tube_weight(y, 4 * set + k)))
            .collect();
        let j = b.accessor(&joints, n, ComponentType::U8, Type::Vec4, false);
        sets.push((j, b.floats(&weights, Type::Vec4)));
    }
    let mesh = b.mesh(&positions, &sets);
    let root = b.node(json::Node::default());
    let offsets: Vec<[f32; 3]> = (0..TUBE_JOINTS)
        .map(|k| [0.0, tube_joint_y(k), 0.0])
        .collect();
    let joints: Vec<_> = offsets.iter().map(|&t| b.node(at(t))).collect();
    b.set_children(root, &joints);
    let inverse: Vec<[f32; 16]> = offsets
        .iter()
        .map(|t| gltf_build::translation_matrix([0.0, -t[1], 0.0]))
        .collect();
    let skin = b.skin(&joints, Some(&inverse), Some(root));
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    if bend {
        let keys: Vec<[f32; 8]> = (0..TUBE_JOINTS)
            .map(|k| {
                let half = (tube_bend(k) / 2.0) as f32;
                [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, half.sin(), half.cos()]
            })
            .collect();
        let channels: Vec<_> = joints
            .iter()
            .zip(&keys)
            .map(|(&joint, keys)| {
                (
                    joint,
                    gltf_build::Property::Rotation,
                    gltf_build::Interpolation::Linear,
                    &[0.0f32, 1.0][..],
                    &keys[..],
                )
            })
            .collect();
        b.clip("bend", &channels);
    }
    (write_scratch("tube", &b.glb()), positions)
}

/// The bent tube at clip time `t` by hand: joint k's skinning matrix turns about its point
/// (0, y_k, 0) by t * `tube_bend(k)` (LINEAR slerp from the identity about one axis turns
/// linearly), and vertex p goes to sum_k w_k (R_k (p - c_k) + c_k), the weights divided by
/// their sum.
fn bent_by_hand(positions: &[[f32; 3]], t: f64) -> Vec<DVec3> {
    positions
        .iter()
        .map(|&p| {
            let p = Vec3::from(p).as_dvec3();
            let w: Vec<f64> = (0..TUBE_JOINTS)
                .map(|k| f64::from(tube_weight(p.y, k)))
                .collect();
            let sum: f64 = w.iter().sum();
            (0..TUBE_JOINTS)
                .map(|k| {
                    let c = DVec3::new(0.0, f64::from(tube_joint_y(k)), 0.0);
                    let turned = glam::DQuat::from_rotation_z(t * tube_bend(k)) * (p - c) + c;
                    turned * w[k] / sum
                })
                .sum()
        })
        .collect()
}

/// The weight the 4-largest rule drops at height `y`, by hand: the 8 stored weights, the 4
/// smallest over the sum of all.
fn tube_dropped(y: f64) -> f64 {
    let mut w: Vec<f64> = (0..TUBE_JOINTS)
        .map(|k| f64::from(tube_weight(y, k)))
        .collect();
    w.sort_by(|a, b| b.total_cmp(a));
    w[4..].iter().sum::<f64>() / w.iter().sum::<f64>()
}

#[test]
fn the_truncation_view_colours_each_vertex_by_the_weight_the_four_influence_paths_drop() {
    use marionette::render::colors::{linear_rgba, viridis};
    use marionette::render::views::{TRUNCATION_SCALE, View, gltf_view_colors};
    let (file, positions) = tube_file(false);
    let heights: Vec<f64> = positions.iter().map(|p| f64::from(p[1])).collect();
    let character = GltfCharacter::load(&file, None, 30.0).unwrap();
    let colors = gltf_view_colors(&character.figure, &View::Truncation)
        .unwrap()
        .expect("the truncation view colours the mesh");
    assert_eq!(colors.len(), heights.len());
    let mut largest: f64 = 0.0;
    for (color, &y) in colors.iter().zip(&heights) {
        let dropped = tube_dropped(y);
        largest = largest.max(dropped);
        let want = linear_rgba(viridis(dropped / TRUNCATION_SCALE));
        let off = color.iter().zip(want).map(|(a, b)| a.abs_diff(b)).max();
        assert!(
            off <= Some(1),
            "at y = {y}: {color:?}, want {want:?} ({dropped} dropped)"
        );
    }
    eprintln!("the tube's 4-influence paths drop up to {largest:.3} of a vertex's weight");
    assert!(largest > 0.05, "the tube must drop something: {largest}");
    // The shaded view keeps the materials' colours.
    assert_eq!(
        gltf_view_colors(&character.figure, &View::Shaded).unwrap(),
        None
    );
}

#[test]
fn render_gltf_view_truncation_of_an_eight_influence_tube_matches_its_reference() {
    let (file, _) = tube_file(false);
    let (_, image) = render_cli(&file, &scratch("truncation"), &["--view", "truncation"]);
    let driver = common::gpu::with_validated_context(Validation::On, "driver", |ctx| {
        common::reference::driver_string(ctx.info())
    });
    // gltf_truncation_tube: `render --gltf tube.glb --view truncation` of the test's synthetic
    // tube, 8 joints along it and every vertex weighted to all 8: dark at both ends, where the
    // 4 largest leave out 0.06 of the weight, brightest in the middle, where they leave out
    // the most (0.28); the legend's bar runs over 0..0.3.
    common::reference::assert_matches_reference(
        "gltf_truncation_tube",
        &image,
        &driver,
        common::reference::Tolerance::default(),
    );
}

#[test]
fn render_gltf_refuses_the_views_that_read_an_obj_rig() {
    let (file, _) = tube_file(false);
    for view in [
        &["--view", "dominant"][..],
        &["--view", "weights", "--bone", "j0"],
    ] {
        let output = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
            .arg("render")
            .arg("--gltf")
            .arg(&file)
            .args(view)
            .arg("--out")
            .arg(scratch("refused"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{view:?}");
        assert!(
            stderr.contains("the dominant and weights views are not done for glTF characters"),
            "{view:?}: {stderr}"
        );
    }
}

#[test]
fn the_shared_models_drop_no_weight_in_the_truncation_view() {
    use marionette::render::colors::{linear_rgba, viridis};
    use marionette::render::views::{View, gltf_view_colors};
    let data = require_shared_data!();
    for file in ["CesiumMan_with_light.glb", "RobotExpressive.glb"] {
        let character = GltfCharacter::load(&data.join("gltf").join(file), None, 30.0).unwrap();
        let colors = gltf_view_colors(&character.figure, &View::Truncation)
            .unwrap()
            .unwrap();
        // At most 4 influences a vertex: every vertex takes the scale's bottom colour.
        let zero = linear_rgba(viridis(0.0));
        assert!(colors.iter().all(|&c| c == zero), "{file}");
    }
}

#[test]
fn every_upload_path_skins_the_two_thousand_joint_rig_or_falls_back_to_a_storage_buffer() {
    let character = GltfCharacter::load(&two_thousand_joint_file(), None, 30.0).unwrap();
    let want = row_by_hand();
    let palette = rest_palette(&character);
    common::gpu::with_validated_context(Validation::Synchronization, "2,000 joints", |ctx| {
        let push = ctx.push_descriptor().is_some();
        for path in UploadPath::ALL {
            // compute-skin has no capture: `render --gltf` draws it below.
            if path == UploadPath::ComputeSkin
                || (path == UploadPath::Palette(UploadStrategy::PushDescriptor) && !push)
            {
                continue;
            }
            let (upload, note) = upload_for(ctx, JOINTS, path);
            // A palette read as a uniform block cannot hold 2,000 mat4 (MAX_BONES 1024); the
            // storage-buffer strategies and the CPU's skin can.
            let uniform = matches!(
                path,
                UploadPath::Palette(
                    UploadStrategy::UboDynamic
                        | UploadStrategy::PushDescriptor
                        | UploadStrategy::StagingCopy
                        | UploadStrategy::UpdateBuffer
                        | UploadStrategy::UboMat3x4
                )
            );
            if uniform {
                let note = note.unwrap_or_else(|| panic!("{path}: the fallback says so"));
                assert!(
                    note.starts_with(&format!("2000 joints do not fit {path}'s uniform block")),
                    "{note}"
                );
                assert_eq!(upload, UploadPath::Palette(UploadStrategy::SsboDynamic));
            } else {
                assert_eq!((upload, note), (path, None), "{path}");
            }
            let error = relative_error(&captured(ctx, &character.mesh, &palette, upload), &want);
            eprintln!(
                "2,000 joints, {path} (drawn by {upload}): largest error {error:.2e} of the diagonal"
            );
            assert!(error <= 1e-5, "{path}: {error:e} of the diagonal");
        }
    });
}

#[test]
fn skin_gpu_gltf_skins_two_thousand_joints_through_a_storage_buffer_and_says_so() {
    let file = two_thousand_joint_file();
    let want = row_by_hand();
    for gpu in [false, true] {
        let (stderr, positions) = skin_cli(&file, "joints_2000", gpu, &[]);
        let notes: Vec<&str> = stderr
            .lines()
            .filter(|l| l.contains("do not fit"))
            .collect();
        // The CPU's skin has no uniform block; the GPU's default, ubo-dynamic, falls back.
        assert_eq!(notes.len(), usize::from(gpu), "{stderr}");
        if gpu {
            assert!(
                notes[0].starts_with("note: 2000 joints do not fit ubo-dynamic's uniform block"),
                "{stderr}"
            );
        }
        let error = relative_error(&positions, &want);
        eprintln!(
            "skin --gltf, 2,000 joints, gpu {gpu}: largest error {error:.2e} of the diagonal"
        );
        assert!(error <= 1e-5, "gpu {gpu}: {error:e} of the diagonal");
    }
}

/// `render --gltf FILE --size 256x256 --validate-sync` with `extra` flags into `out`: its stderr and
/// its one frame.
fn render_cli(file: &Path, out: &Path, extra: &[&str]) -> (String, image::RgbaImage) {
    let _ = std::fs::remove_dir_all(out);
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"));
    cmd.arg("render")
        .arg("--gltf")
        .arg(file)
        .args(["--size", "256x256", "--quiet", "--validate-sync"])
        .args(extra)
        .arg("--out")
        .arg(out);
    let output = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(output.status.success(), "{cmd:?}: {stderr}");
    let frame = image::open(out.join("frame_00000.png"))
        .unwrap_or_else(|e| panic!("{cmd:?}: frame 0: {e}"))
        .to_rgba8();
    (stderr, frame)
}

#[test]
fn render_gltf_draws_two_thousand_joints_through_a_storage_buffer_as_the_cpu_skin_does() {
    let file = two_thousand_joint_file();
    // The CPU's skin (`cpu-skinning`: skin::batch, then a pass-through draw) is the reference.
    let (stderr, reference) = render_cli(
        &file,
        &scratch("render_2000_cpu"),
        &["--upload", "cpu-skinning"],
    );
    assert!(!stderr.contains("do not fit"), "{stderr}");
    // The mesh is drawn: the lit white strip (no material, base colour 1) is far brighter
    // than the background and the grid's greys.
    let bright = reference
        .pixels()
        .filter(|p| p[0] > 180 && p[1] > 180 && p[2] > 180)
        .count();
    assert!(bright > 1000, "{bright} bright pixels");
    for (upload, falls_back) in [
        ("ubo-dynamic", true),
        ("staging-copy", true),
        ("ssbo-dynamic", false),
        ("compute-skin", false),
    ] {
        let out = scratch(&format!("render_2000_{upload}"));
        let (stderr, image) = render_cli(&file, &out, &["--upload", upload]);
        // One line on stderr says so; nothing else mentions the palette's size.
        let notes: Vec<&str> = stderr
            .lines()
            .filter(|l| l.contains("do not fit"))
            .collect();
        if falls_back {
            assert_eq!(notes.len(), 1, "{upload}: {stderr}");
            assert!(
                notes[0].starts_with(&format!(
                    "note: 2000 joints do not fit {upload}'s uniform block"
                )),
                "{stderr}"
            );
            assert!(
                notes[0].ends_with("using ssbo-dynamic, a storage buffer"),
                "{stderr}"
            );
        } else {
            assert!(notes.is_empty(), "{upload}: {stderr}");
        }
        let differing = reference
            .pixels()
            .zip(image.pixels())
            .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 2))
            .count();
        eprintln!(
            "render --gltf, 2,000 joints, --upload {upload}: {differing} pixels differ from cpu-skinning's by more than 2 levels"
        );
        assert!(differing < 20, "{upload}: {differing} pixels differ");
    }
}

#[test]
fn render_gltf_says_when_a_strategy_blends_only_the_largest_four() {
    let file = eight_influence_file();
    for (upload, four) in [
        ("ubo-dynamic", false),
        ("compute-skin", false),
        ("staging-copy", true),
        ("cpu-skinning", true),
    ] {
        let (stderr, _) = render_cli(
            &file,
            &scratch(&format!("note_{upload}")),
            &["--upload", upload],
        );
        let notes: Vec<&str> = stderr
            .lines()
            .filter(|l| l.contains("renormalised"))
            .collect();
        if four {
            // Vertices 0 and 1 have 8 and 5 influences.
            assert_eq!(
                notes,
                [format!(
                    "note: 2 vertices have more than 4 influences (up to 8); {upload} blends their largest 4, renormalised (ubo-dynamic, ssbo-dynamic and compute-skin keep 8)"
                )],
                "{stderr}"
            );
        } else {
            assert!(notes.is_empty(), "{upload}: {stderr}");
        }
    }
}

#[test]
fn skin_gpu_gltf_equals_the_cpu_skin_on_a_bent_eight_influence_tube() {
    let (file, positions) = tube_file(true);
    for time in ["0.5", "1"] {
        let t: f64 = time.parse().unwrap();
        let want = bent_by_hand(&positions, t);
        let name = format!("bent_{time}");
        let (_, cpu) = skin_cli(&file, &name, false, &["--time", time]);
        let (stderr, gpu) = skin_cli(&file, &name, true, &["--time", time]);
        // ubo-dynamic keeps all 8 (the file's weights, Gaussians, are renormalised on reading,
        // with a warning).
        assert!(!stderr.contains("blends their largest"), "{stderr}");
        let (cpu_error, gpu_error) = (relative_error(&cpu, &want), relative_error(&gpu, &cpu));
        eprintln!(
            "bent tube at {time} s: the CPU skin {cpu_error:.2e} of the diagonal from the hand skin, skin --gpu {gpu_error:.2e} from the CPU's"
        );
        assert!(cpu_error <= 1e-5, "at {time} s: {cpu_error:e}");
        assert!(gpu_error <= 1e-5, "at {time} s: {gpu_error:e}");
    }
    // The pose is one where the 4 dropped influences matter: a 4-influence path draws the
    // tube far outside the tolerance.
    let character = GltfCharacter::load(&file, Some("bend"), 30.0).unwrap();
    let mut pose = character.asset.new_pose();
    let mut palette = vec![Mat4::IDENTITY; character.figure.palette.len()];
    character.palette_f32_at(1.0, &mut pose, &mut palette);
    let four = common::gpu::with_validated_context(Validation::On, "bent tube", |ctx| {
        let path = UploadPath::Palette(UploadStrategy::StagingCopy);
        captured(ctx, &character.mesh, &palette, path)
    });
    let error = relative_error(&four, &bent_by_hand(&positions, 1.0));
    eprintln!("bent tube at 1 s through staging-copy (the largest 4): {error:.2e} of the diagonal");
    assert!(error > 1e-3, "{error:e}");
}
