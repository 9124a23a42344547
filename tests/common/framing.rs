//! How much of its own picture the character fills, measured on rendered frames.
//!
//! Each frame is rendered twice through `render`'s frame loop (`super::stills`) with the same camera and ground:
//! once as it is, once with the character's triangles replaced by a single degenerate one, which
//! draws nothing. The camera and the ground depend only on the clip, never on the triangles, so
//! the two frames are the same background (lavapipe is deterministic), and a pixel that differs
//! belongs to the character. A row holds character pixels when any of its pixels differs; the
//! fill of a frame is the fraction of its rows that do. This needs no knowledge of colours, the
//! grid or the shading, and nothing from the camera code under test.

use image::RgbaImage;
use marionette::character::Character;
use marionette::gpu::Validation;
use marionette::render::animation::FrameLook;
use marionette::render::framing::CameraMode;

use super::gpu::{assert_validation_clean, validated_context};
use super::stills::render_stills;

/// The fraction of rows of `with` that differ from `without` anywhere.
pub fn character_rows(with: &RgbaImage, without: &RgbaImage) -> f64 {
    assert_eq!(with.dimensions(), without.dimensions());
    let (width, height) = with.dimensions();
    let rows = (0..height)
        .filter(|&y| (0..width).any(|x| with.get_pixel(x, y) != without.get_pixel(x, y)))
        .count();
    rows as f64 / height as f64
}

/// The median of `values` (the upper one of the middle two for an even count).
pub fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted[sorted.len() / 2]
}

/// The AMC frame numbers of every 10th output frame (0, 10, 20, ...) of `character`'s clip; its
/// timing must step whole source frames (120 -> 30 fps steps 4), so that each output frame is a
/// captured frame.
pub fn every_tenth_output_frame(character: &Character) -> Vec<u64> {
    let step = character.timing.step();
    assert_eq!(step.fract(), 0.0, "the timing steps whole source frames");
    let numbers = character.motion.frame_numbers();
    (0..character.frame_count())
        .step_by(10)
        .map(|i| numbers[i * step as usize])
        .collect()
}

/// Renders the AMC `frames` of `character` at `size`x`size` with `camera`, with and without its
/// triangles, and returns each frame's fill (`character_rows`).
pub fn measured_fill(
    character: &mut Character,
    camera: CameraMode,
    frames: &[u64],
    size: u32,
) -> Vec<f64> {
    let (ctx, counter) = validated_context(Validation::On);
    let render = |character: &Character| {
        render_stills(
            &ctx,
            character,
            frames,
            (size, size),
            camera,
            &FrameLook::default(),
        )
    };
    let with = render(character);
    let triangles = std::mem::replace(&mut character.obj.indices, vec![0, 0, 0]);
    let without = render(character);
    character.obj.indices = triangles;
    drop(ctx);
    assert_validation_clean(&counter, "framing measurement");
    with.iter()
        .zip(&without)
        .map(|(a, b)| character_rows(a, b))
        .collect()
}
