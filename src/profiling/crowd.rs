//! The benchmark's scene: `instances` characters in a grid, each with its own palette and its
//! own motion phase (instance `i` plays frame `f + PHASE_STEP * i`), and the meshes they wear.
//!
//! Palettes larger than the skeleton are padded with synthetic bones, animated by the same kind
//! of forward kinematics (`SyntheticRig`), so the FK cost grows with the bone count as it would
//! for a real rig of that size. Each instance's grid position is folded into its palette
//! (a translation added to every matrix), so the shaders need no per-instance transform.

use std::f32::consts::TAU;
use std::path::Path;

use glam::{Mat4, Vec3};

use crate::formats::obj::ObjMesh;
use crate::render::character::{Animator, Character};
use crate::render::first_scene::TORUS_OBJ;
use crate::render::skinned::{SkinVertex, SkinnedMesh};

/// Frames between the motion phases of neighbouring instances.
pub const PHASE_STEP: usize = 7;

/// Seconds of synthetic motion per frame (the synthetic rig's clock).
const SYNTHETIC_FRAME_TIME: f32 = 1.0 / 30.0;

/// A tree of `bones` bones (bone k's parent is (k - 1) / 2), each a short offset from its parent
/// and a small oscillating rotation: forward kinematics of a made-up skeleton of any size.
pub struct SyntheticRig {
    parents: Vec<usize>,
    offsets: Vec<Vec3>,
    axes: Vec<Vec3>,
    /// The inverse of each bone's rest (bind) transform: a translation, as the rest pose has no
    /// rotation.
    rest_inverse: Vec<Mat4>,
    globals: Vec<Mat4>,
}

impl SyntheticRig {
    pub fn new(bones: usize) -> SyntheticRig {
        let parents: Vec<usize> = (0..bones).map(|k| k.saturating_sub(1) / 2).collect();
        let offsets: Vec<Vec3> = (0..bones)
            .map(|k| {
                let a = k as f32 * 2.4;
                Vec3::new(a.cos(), 0.5 * (k as f32 * 1.3).sin(), a.sin()) * 0.04
            })
            .collect();
        let axes: Vec<Vec3> = (0..bones)
            .map(|k| if k % 2 == 0 { Vec3::Z } else { Vec3::X })
            .collect();
        let mut rest = vec![Vec3::ZERO; bones];
        for k in 1..bones {
            rest[k] = rest[parents[k]] + offsets[k];
        }
        SyntheticRig {
            rest_inverse: rest.iter().map(|&p| Mat4::from_translation(-p)).collect(),
            parents,
            offsets,
            axes,
            globals: vec![Mat4::IDENTITY; bones],
        }
    }

    pub fn len(&self) -> usize {
        self.parents.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// FK at synthetic frame `frame`: `out[k] = G_k * R_k^-1`, the skinning matrices.
    pub fn palette(&mut self, frame: usize, out: &mut [Mat4]) {
        let t = frame as f32 * SYNTHETIC_FRAME_TIME * TAU * 0.5;
        for k in 0..self.parents.len().min(out.len()) {
            let angle = 0.15 * (t + 0.37 * k as f32).sin();
            let local = Mat4::from_translation(if k == 0 { Vec3::ZERO } else { self.offsets[k] })
                * Mat4::from_axis_angle(self.axes[k], angle);
            self.globals[k] = if k == 0 {
                local
            } else {
                self.globals[self.parents[k]] * local
            };
            out[k] = self.globals[k] * self.rest_inverse[k];
        }
    }
}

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

/// Where a crowd's palettes come from.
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
}

/// `instances` animated characters in a grid, each palette `bones` matrices long.
pub struct Crowd<'a> {
    motion: Motion<'a>,
    bones: usize,
    spacing: f32,
    /// The number of instances the grid is laid out for.
    layout_instances: usize,
}

impl<'a> Crowd<'a> {
    /// A crowd of synthetic skeletons of `bones` bones.
    pub fn synthetic(bones: usize, spacing: f32, layout_instances: usize) -> Crowd<'static> {
        Crowd {
            motion: Motion::Synthetic(SyntheticRig::new(bones)),
            bones,
            spacing,
            layout_instances,
        }
    }

    /// A crowd of `character`, its palette padded to `bones` (at least the rig's size).
    pub fn character(
        character: &'a Character,
        bones: usize,
        spacing: f32,
        layout_instances: usize,
    ) -> Crowd<'a> {
        let rig_bones = character.rig.len();
        Crowd {
            motion: Motion::Character {
                animator: character.animator(),
                frames: character.frame_count().max(1),
                rig_bones,
                padding: SyntheticRig::new(bones.saturating_sub(rig_bones)),
            },
            bones: bones.max(rig_bones),
            spacing,
            layout_instances,
        }
    }

    pub fn bones(&self) -> usize {
        self.bones
    }

    /// Fills `out` (`instances * bones` matrices) with frame `frame`'s palettes: FK per
    /// instance at its own phase, then its grid position.
    pub fn fill(&mut self, frame: usize, instances: usize, out: &mut [Mat4]) {
        let (bones, spacing, n) = (
            self.bones,
            self.spacing,
            self.layout_instances.max(instances),
        );
        for (i, palette) in out.chunks_exact_mut(bones).take(instances).enumerate() {
            let phase = frame + PHASE_STEP * i;
            match &mut self.motion {
                Motion::Synthetic(rig) => rig.palette(phase, palette),
                Motion::Character {
                    animator,
                    frames,
                    rig_bones,
                    padding,
                } => {
                    let (own, pad) = palette.split_at_mut(*rig_bones);
                    animator.palette_f32(phase % *frames, own);
                    padding.palette(phase, pad);
                }
            }
            place(palette, grid_offset(i, n, spacing));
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
    fn the_synthetic_rig_at_rest_angles_gives_identity_skinning_matrices() {
        // sin(0.37 k + t) = 0 only at k = 0, t = 0; check the root, whose rest is the origin.
        let mut rig = SyntheticRig::new(3);
        let mut out = [Mat4::ZERO; 3];
        rig.palette(0, &mut out);
        assert!(out[0].abs_diff_eq(Mat4::IDENTITY, 1e-6));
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
    fn spread_joints_stay_inside_the_palette() {
        let mesh = tiny_mesh(31);
        assert!(mesh.joints.iter().flatten().all(|&j| j < 31));
        let gate = gate_mesh(1024);
        let highest = gate.joints.iter().flatten().max().copied().unwrap_or(0);
        assert!(highest > 1000, "a 1024-bone palette is read near its end");
    }
}
