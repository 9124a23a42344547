//! The bench's character crowd (docs/profiling.md, "FK for crowds"): sveta's 31-bone rig padded
//! with synthetic bones to 1024, as the 1024-bone sveta cells fill it, on one thread and on two,
//! and against the reference evaluation (`Crowd::fill_mat4`, what `fill` computed before).

mod common;

use glam::Mat4;
use marionette::character::{Character, CharacterSpec};
use marionette::profiling::crowd::Crowd;
use marionette::rig::{Retarget, RootMotion};

const BONES: usize = 1024;
const INSTANCES: usize = 16;

fn sveta(data: &std::path::Path) -> Character {
    let spec = CharacterSpec::shared_walk(data, Retarget::Seed, RootMotion::InPlace);
    Character::load(&spec).expect("the shared walk loads")
}

#[test]
fn sveta_s_crowd_on_two_threads_equals_one_thread_bit_for_bit() {
    let data = require_shared_data!();
    let character = sveta(&data);
    let mut crowd = Crowd::character(&character, BONES, 1.0, INSTANCES).with_threads(2);
    let mut alone = vec![Mat4::ZERO; BONES * INSTANCES];
    let mut split = vec![Mat4::IDENTITY; BONES * INSTANCES];
    for frame in [0, 3, 200] {
        crowd.fill_on(frame, INSTANCES, &mut alone, 1);
        crowd.fill_on(frame, INSTANCES, &mut split, 2);
        assert!(alone == split, "frame {frame}");
    }
}

#[test]
fn sveta_s_own_bones_are_unchanged_and_the_padding_within_rounding() {
    let data = require_shared_data!();
    let character = sveta(&data);
    let rig_bones = character.rig.len();
    let mut crowd = Crowd::character(&character, BONES, 1.0, INSTANCES);
    let mut fast = vec![Mat4::ZERO; BONES * INSTANCES];
    let mut reference = vec![Mat4::ZERO; BONES * INSTANCES];
    crowd.fill_on(5, INSTANCES, &mut fast, 1);
    crowd.fill_mat4(5, INSTANCES, &mut reference);
    // The padding's bound, from the one derived in `profiling::synthetic_rig`'s tests with
    // e = f32::EPSILON: 993 synthetic bones are at most 9 levels deep (10 levels, 11 allowed
    // here), and a 4 x 4 grid of spacing 1 puts no instance more than 1.5 from the centre.
    let e = f32::EPSILON;
    let rotation = 11.0 * 4.0 * e;
    let translation = 11.0 * rotation * 0.045 + 4.0 * 11.0 * e + (1.5 + 1.0) * e;
    for (i, (f, r)) in fast
        .chunks_exact(BONES)
        .zip(reference.chunks_exact(BONES))
        .enumerate()
    {
        // Her own bones come from the same f64 FK and the same placement in both.
        assert_eq!(f[..rig_bones], r[..rig_bones], "instance {i}'s rig bones");
        for (a, b) in f[rig_bones..].iter().zip(&r[rig_bones..]) {
            for (p, q) in [
                (a.x_axis, b.x_axis),
                (a.y_axis, b.y_axis),
                (a.z_axis, b.z_axis),
            ] {
                assert!((p - q).abs().max_element() <= rotation, "instance {i}");
            }
            assert!(
                (a.w_axis - b.w_axis).abs().max_element() <= translation,
                "instance {i}"
            );
        }
    }
}
