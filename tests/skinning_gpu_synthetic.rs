//! The GPU skinning pass on a project-authored mesh: a torus bent by two bones. Checks the
//! vertex shader's output against the CPU reference, and a 60-frame run with two frames in
//! flight under synchronization validation.

mod common;

use std::path::Path;

use common::gpu::with_validated_context;
use glam::{DMat4, DVec3, Mat4, Vec3};
use marionette::formats::obj::ObjMesh;
use marionette::gpu::Validation;
use marionette::render::camera::Camera;
use marionette::render::first_scene::TORUS_OBJ;
use marionette::render::skinned::{
    GroundPush, RendererOptions, SkinVertex, SkinnedMesh, SkinnedRenderer,
};
use marionette::skin::Influences;
use marionette::skin::lbs::skin_point;

/// The torus with bone 0 on the -X half and bone 1 on the +X half, blended across x = 0.
fn two_bone_torus() -> (SkinnedMesh, Vec<DVec3>, Vec<Influences>) {
    let obj = ObjMesh::parse(TORUS_OBJ, Path::new("torus.obj")).expect("torus parses");
    let mut mesh = SkinnedMesh {
        bone_count: 2,
        cull_back_faces: true,
        indices: obj.indices.clone(),
        ..Default::default()
    };
    let mut points = Vec::new();
    let mut influences = Vec::new();
    for v in &obj.vertices {
        let p = obj.positions[v.position_index as usize];
        let w1 = ((p.x + 0.5) / 1.0).clamp(0.0, 1.0);
        let inf = Influences {
            bones: [0, 1, 0, 0],
            weights: [1.0 - w1, w1, 0.0, 0.0],
        };
        mesh.vertices.push(SkinVertex {
            position: p.as_vec3().to_array(),
            normal: v.normal.as_vec3().to_array(),
            weights: [inf.weights[0] as f32, inf.weights[1] as f32, 0.0, 0.0],
        });
        mesh.joints.push([0, 1, 0, 0]);
        points.push(p);
        influences.push(inf);
    }
    (mesh, points, influences)
}

/// A 256x256 renderer for `mesh`.
fn renderer_256(
    ctx: &std::sync::Arc<marionette::gpu::Context>,
    mesh: &SkinnedMesh,
    readback: bool,
) -> SkinnedRenderer {
    SkinnedRenderer::new(
        ctx,
        mesh,
        RendererOptions {
            width: 256,
            height: 256,
            readback,
            shadows: false,
        },
    )
    .expect("renderer")
}

fn bend(t: f64) -> [DMat4; 2] {
    let pivot = DVec3::new(0.2, 0.0, 0.0);
    [
        DMat4::from_rotation_y(0.3 * t),
        DMat4::from_translation(pivot + DVec3::new(0.0, 0.1 * t, 0.0))
            * DMat4::from_rotation_z(0.8 * t)
            * DMat4::from_translation(-pivot),
    ]
}

#[test]
fn gpu_skinned_positions_match_the_cpu_reference() {
    let (mesh, points, influences) = two_bone_torus();
    with_validated_context(Validation::On, "capture", |ctx| {
        let mut renderer = renderer_256(ctx, &mesh, true);
        let diagonal = 2.0 * (1.42f64 * 1.42 * 2.0 + 0.42 * 0.42).sqrt();
        for t in [0.0, 0.5, 1.0] {
            let palette64 = bend(t);
            let palette: Vec<Mat4> = palette64.iter().map(|m| m.as_mat4()).collect();
            let gpu = renderer.capture_positions(&palette).expect("capture");
            assert_eq!(gpu.len(), points.len());
            let worst = points
                .iter()
                .zip(&influences)
                .zip(&gpu)
                .map(|((&p, inf), g)| {
                    skin_point(p, inf, &palette64).distance(g.truncate().as_dvec3())
                })
                .fold(0.0, f64::max);
            assert!(
                worst <= 1e-5 * diagonal,
                "t={t}: worst distance {worst} > 1e-5 of the diagonal"
            );
        }
    });
}

#[test]
fn sixty_frames_with_two_in_flight_are_clean_under_synchronization_validation() {
    let (mesh, _, _) = two_bone_torus();
    let delivered = with_validated_context(
        Validation::Synchronization,
        "60 frames, synchronization validation",
        |ctx| {
            let mut renderer = renderer_256(ctx, &mesh, true);
            let camera = Camera::three_quarter(Vec3::splat(-1.6), Vec3::splat(1.6), 1.0);
            let mut delivered = Vec::new();
            renderer
                .render_frames(
                    60,
                    |i, input| {
                        let palette = bend(i as f64 / 59.0);
                        for (dst, src) in input.palette.iter_mut().zip(&palette) {
                            *dst = src.as_mat4();
                        }
                        input.view_proj = camera.view_proj(1.0);
                        input.ground = GroundPush::new(Vec3::ZERO, -0.6, 3.0, 0.5);
                        Ok(())
                    },
                    |i, image| {
                        delivered.push((i, image));
                        Ok(())
                    },
                )
                .expect("render 60 frames");
            delivered
        },
    );
    let order: Vec<usize> = delivered.iter().map(|(i, _)| *i).collect();
    assert_eq!(
        order,
        (0..60).collect::<Vec<_>>(),
        "every frame delivered once, in order"
    );
    // The bend moves the mesh: first and last frames differ.
    assert_ne!(delivered[0].1.as_raw(), delivered[59].1.as_raw());
    delivered[59]
        .1
        .save(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/target/synthetic_last.png"
        ))
        .ok();
}

#[test]
fn above_256_bones_the_joints_travel_as_16_bit_indices() {
    // The same torus with its two bones moved to palette entries 7 and 299 of a 300-bone
    // palette: the joints no longer fit R8G8B8A8_UINT, so R16G16B16A16_UINT carries them.
    // Every other entry holds a wild transform, so a wrong index shows at once.
    let (mut mesh, points, _) = two_bone_torus();
    mesh.bone_count = 300;
    for j in &mut mesh.joints {
        *j = [7, 299, 0, 0];
    }
    with_validated_context(Validation::On, "300-bone capture", |ctx| {
        let mut renderer = renderer_256(ctx, &mesh, false);
        let bent = bend(1.0);
        let mut palette64 = vec![DMat4::from_translation(DVec3::splat(100.0)); 300];
        palette64[7] = bent[0];
        palette64[299] = bent[1];
        let palette: Vec<Mat4> = palette64.iter().map(|m| m.as_mat4()).collect();
        let gpu = renderer.capture_positions(&palette).expect("capture");
        let cpu_influences: Vec<Influences> = mesh
            .vertices
            .iter()
            .map(|v| Influences {
                bones: [7, 299, 0, 0],
                weights: [f64::from(v.weights[0]), f64::from(v.weights[1]), 0.0, 0.0],
            })
            .collect();
        let worst = points
            .iter()
            .zip(&cpu_influences)
            .zip(&gpu)
            .map(|((&p, inf), g)| skin_point(p, inf, &palette64).distance(g.truncate().as_dvec3()))
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-4,
            "16-bit joints pick the right palette entries (worst {worst})"
        );
    });
}

#[test]
fn the_vertex_stage_timing_runs_validation_clean_and_refuses_pre_skinned_paths() {
    use marionette::render::skinned::UploadOptions;
    use marionette::render::upload::UploadPath;
    let (mesh, _, _) = two_bone_torus();
    let options = RendererOptions {
        width: 64,
        height: 64,
        readback: false,
        shadows: false,
    };
    with_validated_context(Validation::On, "vertex-stage timing", |ctx| {
        let mut renderer = SkinnedRenderer::new(ctx, &mesh, options).expect("renderer");
        for passthrough in [false, true] {
            let seconds = renderer
                .time_vertex_stage(passthrough, 3, 2)
                .expect("vertex-stage timing");
            assert_eq!(seconds.len(), 2);
            assert!(seconds.iter().all(|s| *s > 0.0), "{seconds:?}");
        }
        for upload in [UploadPath::CpuSkinning, UploadPath::ComputeSkin] {
            let mut renderer = SkinnedRenderer::with_upload(
                ctx,
                &mesh,
                options,
                UploadOptions {
                    upload,
                    ..UploadOptions::default()
                },
            )
            .expect("renderer");
            let refusal = renderer
                .time_vertex_stage(false, 1, 1)
                .expect_err("no vertex-shader skinning to time");
            assert!(refusal.to_string().contains("pre-skinned"), "{refusal}");
        }
    });
}
