//! The benchmark's scene: `instances` characters in a grid, each with its own palette and its
//! own motion phase (instance `i` plays frame `f + PHASE_STEP * i`), and the meshes they wear.
//!
//! Palettes larger than the skeleton are padded with synthetic bones, animated by the same kind
//! of forward kinematics (`SyntheticRig`), so the FK cost grows with the bone count as it would
//! for a real rig of that size. Each instance's grid position is folded into its palette
//! (a translation added to every matrix), so the shaders need no per-instance transform.

use std::path::Path;
use std::sync::{Mutex, PoisonError};
use std::time::Instant;

use glam::{DMat4, Mat4, Vec3};

use crate::character::{Animator, Character};
use crate::formats::gltf::Pose;
use crate::formats::obj::ObjMesh;
use crate::render::first_scene::TORUS_OBJ;
use crate::render::gltf_character::GltfCharacter;
use crate::render::skinned::{SkinVertex, SkinnedMesh};
use crate::skin::batch;

pub use super::synthetic_rig::SyntheticRig;
use super::thread_choice::{Split, ThreadChoice};

/// Frames between the motion phases of neighbouring instances.
pub const PHASE_STEP: usize = 7;

/// The grid position of instance `i` of `n`, `spacing` apart, centred on the origin (x, z).
pub fn grid_offset(i: usize, n: usize, spacing: f32) -> Vec3 {
    let cols = (n as f32).sqrt().ceil().max(1.0) as usize;
    let rows = n.div_ceil(cols);
    let (row, col) = (i / cols, i % cols);
    Vec3::new(
        (col as f32 - (cols - 1) as f32 * 0.5) * spacing,
        0.0,
        -(row as f32 - (rows - 1) as f32 * 0.5) * spacing,
    )
}

/// The box that holds `n` instances of a mesh whose own box is `[min, max]`.
pub fn grid_bounds(min: Vec3, max: Vec3, n: usize, spacing: f32) -> (Vec3, Vec3) {
    (0..n.max(1)).fold((min, max), |(lo, hi), i| {
        let o = grid_offset(i, n.max(1), spacing);
        (lo.min(min + o), hi.max(max + o))
    })
}

/// Adds a translation to affine matrices: `T(offset) * m` for each (exact: only the translation
/// column changes, because the last row of an affine matrix is 0 0 0 1).
fn place(palette: &mut [Mat4], offset: Vec3) {
    for m in palette {
        m.w_axis += offset.extend(0.0);
    }
}

/// Below this many matrices in a frame's palettes (instances x bones), `Crowd::fill` stays on
/// the calling thread: starting and joining a scoped thread costs tens of microseconds
/// (`cargo bench --bench fk` measures it), as much as FK of a few thousand bones.
pub const PARALLEL_BONES: usize = 16 * 1024;

/// The most threads `Crowd::fill` uses.
const MAX_THREADS: usize = 8;

/// Where a crowd's palettes come from.
#[derive(Clone)]
pub enum Motion<'a> {
    /// Every bone synthetic (the tiny mesh and the gate's torus).
    Synthetic(SyntheticRig),
    /// The character's own rig for its bones, synthetic bones after them.
    Character {
        animator: Animator<'a>,
        frames: usize,
        rig_bones: usize,
        padding: SyntheticRig,
    },
    /// A glTF character's own skin over its clip (output frame `phase % frames` at its fps,
    /// posed in f64 as `render --gltf` poses it), synthetic bones after its palette.
    Gltf {
        character: &'a GltfCharacter,
        frames: usize,
        pose: Pose,
        /// The f64 palette before its conversion (one per thread, made once).
        wide: Vec<DMat4>,
        padding: SyntheticRig,
    },
}

/// Where the instances of a crowd stand: `grid_offset(i, instances, spacing)`.
#[derive(Clone, Copy)]
struct Grid {
    instances: usize,
    spacing: f32,
}

/// Which evaluation of the same palettes (`SyntheticRig`).
#[derive(Clone, Copy)]
enum Evaluation {
    /// `SyntheticRig::palette_placed`.
    Fast,
    /// `SyntheticRig::palette_mat4`, then `place`: what `fill` computed before it was made fast.
    Reference,
}

impl Motion<'_> {
    /// Instance `i`'s palette at `frame` into `palette`.
    fn instance(
        &mut self,
        frame: usize,
        i: usize,
        grid: Grid,
        palette: &mut [Mat4],
        how: Evaluation,
    ) {
        let phase = frame + PHASE_STEP * i;
        let offset = grid_offset(i, grid.instances, grid.spacing);
        let (rig, synthetic) = match self {
            Motion::Synthetic(rig) => (rig, palette),
            Motion::Character {
                animator,
                frames,
                rig_bones,
                padding,
            } => {
                let (own, pad) = palette.split_at_mut(*rig_bones);
                animator.palette_f32(phase % *frames, own);
                place(own, offset);
                (padding, pad)
            }
            Motion::Gltf {
                character,
                frames,
                pose,
                wide,
                padding,
            } => {
                let (own, pad) = palette.split_at_mut(wide.len());
                character.palette_at(character.frame_time(phase % *frames), pose, wide);
                for (out, m) in own.iter_mut().zip(wide.iter()) {
                    *out = m.as_mat4();
                }
                place(own, offset);
                (padding, pad)
            }
        };
        match how {
            Evaluation::Fast => rig.palette_placed(phase, offset, synthetic),
            Evaluation::Reference => {
                rig.palette_mat4(phase, synthetic);
                place(synthetic, offset);
            }
        }
    }
}

/// `instances` animated characters in a grid, each palette `bones` matrices long.
pub struct Crowd<'a> {
    /// One evaluator (rig and scratch) per thread `fill` may use; the first is the calling
    /// thread's.
    motions: Vec<Motion<'a>>,
    bones: usize,
    spacing: f32,
    /// The number of instances the grid is laid out for.
    layout_instances: usize,
    /// One thread or all, for the large fills, by their timings.
    split: ThreadChoice,
}

impl<'a> Crowd<'a> {
    /// A crowd of synthetic skeletons of `bones` bones.
    pub fn synthetic(bones: usize, spacing: f32, layout_instances: usize) -> Crowd<'static> {
        Crowd::of(
            Motion::Synthetic(SyntheticRig::new(bones)),
            bones,
            spacing,
            layout_instances,
        )
    }

    /// A crowd of `character`, its palette padded to `bones` (at least the rig's size).
    pub fn character(
        character: &'a Character,
        bones: usize,
        spacing: f32,
        layout_instances: usize,
    ) -> Crowd<'a> {
        let rig_bones = character.rig.len();
        let motion = Motion::Character {
            animator: character.animator(),
            frames: character.frame_count().max(1),
            rig_bones,
            padding: SyntheticRig::new(bones.saturating_sub(rig_bones)),
        };
        Crowd::of(motion, bones.max(rig_bones), spacing, layout_instances)
    }

    /// A crowd of the glTF `character` playing its selected frames, its palette padded to
    /// `bones` (at least the figure's palette).
    pub fn gltf(
        character: &'a GltfCharacter,
        bones: usize,
        spacing: f32,
        layout_instances: usize,
    ) -> Crowd<'a> {
        let own = character.figure.palette.len();
        let motion = Motion::Gltf {
            character,
            frames: character.frame_count().max(1),
            pose: character.asset.new_pose(),
            wide: vec![DMat4::IDENTITY; own],
            padding: SyntheticRig::new(bones.saturating_sub(own)),
        };
        Crowd::of(motion, bones.max(own), spacing, layout_instances)
    }

    fn of(motion: Motion<'a>, bones: usize, spacing: f32, layout_instances: usize) -> Crowd<'a> {
        Crowd {
            motions: vec![motion],
            bones,
            spacing,
            layout_instances,
            split: ThreadChoice::default(),
        }
        .with_threads(batch::default_threads())
    }

    /// The same crowd with up to `threads` threads for its large frames (at least 1, at most
    /// `MAX_THREADS`); each has its own copy of the rig's scratch, made here, not per frame.
    pub fn with_threads(mut self, threads: usize) -> Crowd<'a> {
        let threads = threads.clamp(1, MAX_THREADS);
        let first = self.motions[0].clone();
        self.motions.resize(threads, first);
        self
    }

    pub fn bones(&self) -> usize {
        self.bones
    }

    /// The threads `fill` may use.
    pub fn threads(&self) -> usize {
        self.motions.len()
    }

    /// Fills `out` (`instances * bones` matrices) with frame `frame`'s palettes: FK per
    /// instance at its own phase, then its grid position. Frames of at least `PARALLEL_BONES`
    /// matrices run on one thread or on all the crowd's, whichever their recent fills measured
    /// faster (`ThreadChoice`); the palettes are the same either way.
    pub fn fill(&mut self, frame: usize, instances: usize, out: &mut [Mat4]) {
        let matrices = instances * self.bones;
        if matrices < PARALLEL_BONES || self.motions.len() == 1 {
            self.fill_on(frame, instances, out, 1);
            return;
        }
        let split = self.split.choose();
        let threads = match split {
            Split::OneThread => 1,
            Split::AllThreads => self.motions.len(),
        };
        let started = Instant::now();
        self.fill_on(frame, instances, out, threads);
        self.split
            .record(split, started.elapsed().as_secs_f64() / matrices as f64);
    }

    /// `fill` on `threads` threads (1 to `threads()`), whatever the frame's size, the calling
    /// thread one of them. The threads take the next instance from a shared queue (a lock held
    /// for one `next()`, tens of nanoseconds against an instance's FK: about 0.5 µs at 64
    /// bones, 9 µs at 1024), so a thread that gets less of a busy core does less of the work. Each instance's palette depends
    /// only on its index and the frame, so the split does not change a bit.
    pub fn fill_on(&mut self, frame: usize, instances: usize, out: &mut [Mat4], threads: usize) {
        let bones = self.bones.max(1);
        let instances = instances.min(out.len() / bones);
        let grid = self.grid(instances);
        let palettes = out[..instances * bones].chunks_exact_mut(bones).enumerate();
        let threads = threads.clamp(1, self.motions.len()).min(instances.max(1));
        let Some((own, others)) = self.motions[..threads].split_first_mut() else {
            return;
        };
        if others.is_empty() {
            for (i, palette) in palettes {
                own.instance(frame, i, grid, palette, Evaluation::Fast);
            }
            return;
        }
        let queue = Mutex::new(palettes);
        let work = |motion: &mut Motion<'_>| {
            loop {
                // The guard is a temporary of this statement: the lock is released before the
                // instance is computed (a `while let` would hold it through the body).
                let next = queue.lock().unwrap_or_else(PoisonError::into_inner).next();
                let Some((i, palette)) = next else {
                    break;
                };
                motion.instance(frame, i, grid, palette, Evaluation::Fast);
            }
        };
        std::thread::scope(|scope| {
            for motion in others {
                scope.spawn(|| work(motion));
            }
            work(own);
        });
    }

    /// The same palettes from the reference evaluation, on the calling thread: glam's general
    /// `Mat4` products and `f32::sin` for every synthetic bone (`SyntheticRig::palette_mat4`),
    /// then the grid position added in a second pass. What `fill` computed before it was made
    /// fast; the "before" row of `cargo bench --bench fk` and the tests' reference.
    pub fn fill_mat4(&mut self, frame: usize, instances: usize, out: &mut [Mat4]) {
        let bones = self.bones.max(1);
        let grid = self.grid(instances);
        for (i, palette) in out.chunks_exact_mut(bones).take(instances).enumerate() {
            self.motions[0].instance(frame, i, grid, palette, Evaluation::Reference);
        }
    }

    fn grid(&self, instances: usize) -> Grid {
        Grid {
            instances: self.layout_instances.max(instances),
            spacing: self.spacing,
        }
    }
}

/// Joint `k` of vertex `v` in a palette of `bones`: spread over the whole palette by a
/// multiplicative hash, so every part of a large palette is read.
fn spread_joint(v: usize, k: usize, bones: usize) -> u16 {
    let h = (v as u32)
        .wrapping_mul(2_654_435_761)
        .wrapping_add((k as u32).wrapping_mul(40_503));
    (h % bones as u32) as u16
}

/// The weights of `spread_joint`'s four influences.
const SPREAD_WEIGHTS: [f32; 4] = [0.4, 0.3, 0.2, 0.1];

/// The tiny mesh: one quad (two triangles) facing away from the camera, so back-face culling
/// drops it after the vertex shader. It isolates the upload and the per-draw cost: each draw
/// still skins its 4 vertices from the palette, but rasterizes nothing.
pub fn tiny_mesh(bones: usize) -> SkinnedMesh {
    // Counter-clockwise seen from -Z: its front faces -Z, and every camera looks from +Z.
    let corners = [
        Vec3::new(-0.1, 0.0, 0.0),
        Vec3::new(-0.1, 0.2, 0.0),
        Vec3::new(0.1, 0.2, 0.0),
        Vec3::new(0.1, 0.0, 0.0),
    ];
    let mut mesh = SkinnedMesh {
        bone_count: bones,
        cull_back_faces: true,
        indices: vec![0, 1, 2, 0, 2, 3],
        ..Default::default()
    };
    for (v, p) in corners.iter().enumerate() {
        mesh.vertices.push(SkinVertex {
            position: p.to_array(),
            normal: [0.0, 0.0, -1.0],
            weights: SPREAD_WEIGHTS,
        });
        mesh.joints
            .push([0, 1, 2, 3].map(|k| spread_joint(v, k, bones)));
    }
    mesh
}

/// The correctness gate's mesh: the project's torus, each vertex on 4 bones spread over a
/// palette of `bones`, so a palette read from the wrong place, instance or frame shows.
pub fn gate_mesh(bones: usize) -> SkinnedMesh {
    let obj = ObjMesh::parse(TORUS_OBJ, Path::new("torus.obj")).expect("the built-in torus parses");
    let mut mesh = SkinnedMesh {
        bone_count: bones,
        cull_back_faces: true,
        indices: obj.indices.clone(),
        ..Default::default()
    };
    for (v, vertex) in obj.vertices.iter().enumerate() {
        let p = obj.positions[vertex.position_index as usize];
        mesh.vertices.push(SkinVertex {
            position: p.as_vec3().to_array(),
            normal: vertex.normal.as_vec3().to_array(),
            weights: SPREAD_WEIGHTS,
        });
        mesh.joints
            .push([0, 1, 2, 3].map(|k| spread_joint(v, k, bones)));
    }
    mesh
}

/// `mesh` with its palette declared `bones` long (joints unchanged): a real skeleton padded
/// with synthetic bones.
pub fn padded(mesh: &SkinnedMesh, bones: usize) -> SkinnedMesh {
    SkinnedMesh {
        bone_count: bones.max(mesh.bone_count),
        ..mesh.clone()
    }
}

/// The box around a mesh's rest positions.
pub fn mesh_bounds(mesh: &SkinnedMesh) -> (Vec3, Vec3) {
    mesh.vertices.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), v| {
            let p = Vec3::from_array(v.position);
            (lo.min(p), hi.max(p))
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_is_centred_and_one_spacing_apart() {
        // 4 instances: 2 x 2, at (+-0.5, 0, +-0.5) for spacing 1.
        assert_eq!(grid_offset(0, 4, 1.0), Vec3::new(-0.5, 0.0, 0.5));
        assert_eq!(grid_offset(3, 4, 1.0), Vec3::new(0.5, 0.0, -0.5));
        assert_eq!(grid_offset(0, 1, 3.0), Vec3::ZERO);
    }

    #[test]
    fn each_instance_gets_its_own_phase_and_position() {
        let mut crowd = Crowd::synthetic(8, 2.0, 2);
        let mut out = vec![Mat4::ZERO; 16];
        crowd.fill(0, 2, &mut out);
        // Instance 1 is at frame PHASE_STEP and one grid step away: its matrices differ in
        // more than the translation.
        assert_ne!(out[1].x_axis, out[9].x_axis);
        let mut alone = vec![Mat4::ZERO; 8];
        Crowd::synthetic(8, 2.0, 2).fill(PHASE_STEP, 1, &mut alone);
        let shift = grid_offset(1, 2, 2.0) - grid_offset(0, 2, 2.0);
        assert!((out[9].w_axis.truncate() - alone[1].w_axis.truncate() - shift).length() < 1e-5);
    }

    #[test]
    fn a_threaded_fill_equals_a_single_threaded_one_bit_for_bit() {
        // 11 instances on 3 threads, each with its own scratch, taking instances as they come.
        let (bones, instances) = (64, 11);
        let mut crowd = Crowd::synthetic(bones, 1.5, instances).with_threads(3);
        assert_eq!(crowd.threads(), 3);
        let mut alone = vec![Mat4::ZERO; bones * instances];
        let mut split = vec![Mat4::IDENTITY; bones * instances];
        for frame in [0, 5, 1000] {
            crowd.fill_on(frame, instances, &mut alone, 1);
            crowd.fill_on(frame, instances, &mut split, 3);
            assert!(alone == split, "frame {frame}");
        }
    }

    #[test]
    fn a_large_frame_is_split_and_still_equals_the_reference() {
        // 128 x 1024 matrices, past PARALLEL_BONES, split over both threads. Each entry is within
        // the fast path's rounding of the definition (the bound derived in `synthetic_rig`'s
        // tests, at the deepest level and the farthest grid place).
        let (bones, instances) = (1024, 128);
        assert!(bones * instances >= PARALLEL_BONES);
        let mut crowd = Crowd::synthetic(bones, 2.0, instances).with_threads(2);
        let mut fast = vec![Mat4::ZERO; bones * instances];
        let mut reference = vec![Mat4::ZERO; bones * instances];
        crowd.fill_on(3, instances, &mut fast, 2);
        crowd.fill_mat4(3, instances, &mut reference);
        // Depths up to 10 (11 levels); a 12 x 11 grid of spacing 2 puts no instance more than
        // 5.5 steps (11) from the centre on either axis.
        let e = f32::EPSILON;
        let rotation = 11.0 * 4.0 * e;
        let translation = 11.0 * rotation * 0.045 + 4.0 * 11.0 * e + (11.0 + 1.0) * e;
        for (f, r) in fast.iter().zip(&reference) {
            for (a, b) in [
                (f.x_axis, r.x_axis),
                (f.y_axis, r.y_axis),
                (f.z_axis, r.z_axis),
            ] {
                assert!((a - b).abs().max_element() <= rotation);
            }
            assert!((f.w_axis - r.w_axis).abs().max_element() <= translation);
        }
    }

    #[test]
    fn spread_joints_stay_inside_the_palette() {
        let mesh = tiny_mesh(31);
        assert!(mesh.joints.iter().flatten().all(|&j| j < 31));
        let gate = gate_mesh(1024);
        let highest = gate.joints.iter().flatten().max().copied().unwrap_or(0);
        assert!(highest > 1000, "a 1024-bone palette is read near its end");
    }
}
