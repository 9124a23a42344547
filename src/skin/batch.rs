//! CPU skinning of whole meshes in f32, every frame: the `cpu-skinning` upload strategy's half
//! that runs on the host (docs/profiling.md). The same linear blend as the reference in
//! `lbs.rs` and as `shaders/skin_body.glsl`, in the shader's precision and order of operations:
//!   S  = w.x * B[j.x] + w.y * B[j.y] + w.z * B[j.z] + w.w * B[j.w]   (left to right, all four)
//!   p' = S * (p, 1)          (w' = the sum of the weights, as on the GPU)
//!   n' = mat3(S) * n         (normalised later, in the fragment shader)
//! Instances are independent: palette `i` skins copy `i` of the mesh. Large batches are split
//! across threads with `std::thread::scope`; small ones stay on the calling thread, where a
//! thread's start-up would cost more than it saves.

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec3, Vec4};

/// Below this many vertices per batch, one thread does all the work (spawning a scoped thread
/// costs tens of microseconds; 16k vertices take about a millisecond).
pub const PARALLEL_THRESHOLD: usize = 16 * 1024;

/// A vertex in the bind pose with its 4 influences (weights summing to 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestVertex {
    pub position: Vec3,
    pub normal: Vec3,
    pub weights: Vec4,
    pub joints: [u16; 4],
}

/// A skinned vertex as the pass-through shader reads it (`shaders/cpu_skinned.vert`): the
/// position with w = the sum of the weights, then the unnormalised normal. 28 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SkinnedVertex {
    pub position: [f32; 4],
    pub normal: [f32; 3],
}

/// The blended skinning matrix of `v`; a joint outside the palette counts as a zero matrix.
pub fn blend_f32(v: &RestVertex, palette: &[Mat4]) -> Mat4 {
    let bone = |k: usize| {
        palette
            .get(v.joints[k] as usize)
            .copied()
            .unwrap_or(Mat4::ZERO)
    };
    bone(0) * v.weights.x + bone(1) * v.weights.y + bone(2) * v.weights.z + bone(3) * v.weights.w
}

/// Skins one vertex.
pub fn skin_vertex_f32(v: &RestVertex, palette: &[Mat4]) -> SkinnedVertex {
    let skin = blend_f32(v, palette);
    let p = skin * v.position.extend(1.0);
    let n = Mat3::from_mat4(skin) * v.normal;
    SkinnedVertex {
        position: p.to_array(),
        normal: n.to_array(),
    }
}

/// The threads worth using for `vertices` vertices when `available` are there: one below
/// `PARALLEL_THRESHOLD`, all of them above.
pub fn threads_for(vertices: usize, available: usize) -> usize {
    if vertices < PARALLEL_THRESHOLD {
        1
    } else {
        available.clamp(1, 64)
    }
}

/// Skins `palettes.len() / bones` copies of the mesh `rest`, copy `i` with palette `i` (`bones`
/// matrices from `i * bones`), into `out` (one copy after another), on `threads` threads
/// (`threads_for` says how many pay). `out` must hold `rest.len()` vertices per copy; extra
/// palettes or output are ignored.
pub fn skin_instances(
    rest: &[RestVertex],
    palettes: &[Mat4],
    bones: usize,
    out: &mut [SkinnedVertex],
    threads: usize,
) {
    if rest.is_empty() || bones == 0 {
        return;
    }
    let copies = (palettes.len() / bones).min(out.len() / rest.len());
    let out = &mut out[..copies * rest.len()];
    let threads = threads.clamp(1, 64).min(out.len());
    let skin_range = |start: usize, chunk: &mut [SkinnedVertex]| {
        for (k, dst) in chunk.iter_mut().enumerate() {
            let global = start + k;
            let (copy, vertex) = (global / rest.len(), global % rest.len());
            let palette = &palettes[copy * bones..(copy + 1) * bones];
            *dst = skin_vertex_f32(&rest[vertex], palette);
        }
    };
    if threads <= 1 {
        skin_range(0, out);
        return;
    }
    let per_thread = out.len().div_ceil(threads);
    std::thread::scope(|scope| {
        for (t, chunk) in out.chunks_mut(per_thread).enumerate() {
            let skin_range = &skin_range;
            scope.spawn(move || skin_range(t * per_thread, chunk));
        }
    });
}

/// The threads `skin_instances` should use on this machine.
pub fn default_threads() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vertex(p: Vec3, joints: [u16; 4], weights: Vec4) -> RestVertex {
        RestVertex {
            position: p,
            normal: Vec3::Y,
            weights,
            joints,
        }
    }

    #[test]
    fn one_bone_translation_moves_the_point_and_keeps_w_at_one() {
        let palette = [Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0))];
        let v = vertex(
            Vec3::new(0.5, 0.0, -1.0),
            [0; 4],
            Vec4::new(1.0, 0.0, 0.0, 0.0),
        );
        let s = skin_vertex_f32(&v, &palette);
        assert_eq!(s.position, [1.5, 2.0, 2.0, 1.0]);
        assert_eq!(s.normal, [0.0, 1.0, 0.0]);
    }

    #[test]
    fn half_and_half_between_two_translations_lands_in_the_middle() {
        // 0.5 * (x + 2) + 0.5 * (x - 2) = x, exactly in binary floating point.
        let palette = [
            Mat4::from_translation(Vec3::new(2.0, 0.0, 0.0)),
            Mat4::from_translation(Vec3::new(-2.0, 0.0, 0.0)),
        ];
        let v = vertex(
            Vec3::new(0.25, 1.0, 0.0),
            [0, 1, 0, 0],
            Vec4::new(0.5, 0.5, 0.0, 0.0),
        );
        assert_eq!(
            skin_vertex_f32(&v, &palette).position,
            [0.25, 1.0, 0.0, 1.0]
        );
    }

    #[test]
    fn a_joint_outside_the_palette_contributes_nothing() {
        let palette = [Mat4::IDENTITY];
        let v = vertex(Vec3::ONE, [0, 7, 0, 0], Vec4::new(1.0, 0.0, 0.0, 0.0));
        assert_eq!(skin_vertex_f32(&v, &palette).position, [1.0, 1.0, 1.0, 1.0]);
    }

    #[test]
    fn threaded_and_single_threaded_batches_agree_bit_for_bit() {
        let rest: Vec<RestVertex> = (0..3000)
            .map(|i| {
                let t = i as f32 * 0.01;
                vertex(
                    Vec3::new(t.sin(), t.cos(), t),
                    [(i % 3) as u16, ((i + 1) % 3) as u16, 0, 0],
                    Vec4::new(0.75, 0.25, 0.0, 0.0),
                )
            })
            .collect();
        let copies = 8; // 24000 vertices: above PARALLEL_THRESHOLD
        let palettes: Vec<Mat4> = (0..copies * 3)
            .map(|k| Mat4::from_rotation_z(k as f32 * 0.1) * Mat4::from_translation(Vec3::X))
            .collect();
        let mut one = vec![SkinnedVertex::default(); rest.len() * copies];
        let mut four = one.clone();
        skin_instances(&rest, &palettes, 3, &mut one, 1);
        skin_instances(&rest, &palettes, 3, &mut four, 4);
        assert_eq!(one, four);
        // Copy 5 used palette 5.
        assert_eq!(
            one[5 * rest.len()],
            skin_vertex_f32(&rest[0], &palettes[15..18])
        );
    }
}
