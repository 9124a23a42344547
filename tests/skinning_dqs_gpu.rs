//! GPU dual quaternion skinning (shaders/skin_dqs.vert) against the CPU reference (skin::dqs)
//! on the shared data: sveta + cmu02_nothumbs + the 02_01 walk, at 3 frames.

mod common;

use common::gpu::with_validated_context;
use glam::{DMat4, Mat4};
use marionette::character::{Character, CharacterSpec};
use marionette::gpu::Validation;
use marionette::render::skinned::{RendererOptions, SkinnedMesh, SkinnedRenderer, UploadOptions};
use marionette::render::upload::Skinning;
use marionette::rig::{Retarget, RootMotion};

#[test]
fn gpu_dqs_matches_the_cpu_reference_at_three_frames() {
    let data = require_shared_data!();
    let spec = CharacterSpec::shared_walk(&data, Retarget::Absolute, RootMotion::Full);
    let character = Character::load(&spec).expect("load sveta");
    let (lo, hi) = character.obj.positions.iter().fold(
        (glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let diagonal = (hi - lo).length();
    with_validated_context(Validation::On, "GPU DQS capture", |ctx| {
        let mut renderer = SkinnedRenderer::with_upload(
            ctx,
            &SkinnedMesh::of(&character),
            RendererOptions {
                width: 256,
                height: 256,
                readback: false,
                shadows: false,
            },
            UploadOptions {
                skinning: Skinning::Dqs,
                ..UploadOptions::default()
            },
        )
        .expect("renderer");
        let mut animator = character.animator();
        for frame in [1u64, 150, 300] {
            animator.pose_amc_frame(frame).expect("frame");
            let mut p32 = vec![Mat4::IDENTITY; character.rig.len()];
            let mut p64 = vec![DMat4::IDENTITY; character.rig.len()];
            animator.current_palette_f32(&mut p32);
            animator.current_palette_f64(&mut p64);
            let gpu =
                character.scatter_to_positions(&renderer.capture_positions(&p32).expect("capture"));
            let cpu = character.skin_cpu_with(&p64, Skinning::Dqs);
            let worst = gpu
                .iter()
                .zip(&cpu)
                .map(|(g, c)| g.distance(*c))
                .fold(0.0, f64::max);
            assert!(
                worst <= 1e-5 * diagonal,
                "frame {frame}: GPU and CPU DQS differ by {worst} (> 1e-5 of the diagonal {diagonal})"
            );
            // And DQS is not LBS: the two differ visibly on a walking character.
            let lbs = character.skin_cpu(&p64);
            let apart = lbs
                .iter()
                .zip(&cpu)
                .map(|(a, b)| a.distance(*b))
                .fold(0.0, f64::max);
            assert!(
                apart > 1e-3 * diagonal,
                "frame {frame}: DQS differs from LBS ({apart})"
            );
        }
    });
}
