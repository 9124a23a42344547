//! The glTF scene as one drawable character (docs/gltf.md, "Import"): every mesh instance's
//! triangles in one vertex list, each vertex's influences indexing one palette.
//!
//! A palette entry is a (node, inverse bind matrix) pair and its matrix at a pose is
//! `G_node * IBM` (glTF 2.0, "Skins": the joint matrix). Skinned meshes get one entry per
//! distinct (joint node, IBM) of their skin, so several skins over one skeleton share entries;
//! a rigid mesh gets one entry for its node with the identity, every vertex weight 1. The
//! skinned mesh node's own transform is ignored, as the spec says: the joint matrices already
//! place the mesh.

use std::collections::HashMap;

use glam::{DMat4, DVec3};

use super::scene::JointWeights;
use super::{GltfAsset, LocalTransform};

/// One entry of the figure's palette.
#[derive(Clone, Debug, PartialEq)]
pub struct PaletteEntry {
    pub node: usize,
    pub inverse_bind: DMat4,
}

/// A run of triangles with one material, from one mesh instance.
#[derive(Clone, Debug)]
pub struct Part {
    /// Index into `Figure::triangles`.
    pub first_triangle: usize,
    pub triangle_count: usize,
    pub material: Option<usize>,
    /// Index into `GltfAsset::meshes`.
    pub instance: usize,
}

/// The flattened character.
#[derive(Clone, Debug, Default)]
pub struct Figure {
    pub palette: Vec<PaletteEntry>,
    /// Bind-pose positions (skinned) or node-local positions (rigid), per vertex.
    pub positions: Vec<DVec3>,
    pub normals: Vec<DVec3>,
    /// `TEXCOORD_0`, zero where a primitive has none.
    pub uvs: Vec<[f64; 2]>,
    /// Per vertex, in palette indices, largest first, summing to 1.
    pub influences: Vec<JointWeights>,
    pub triangles: Vec<[u32; 3]>,
    pub parts: Vec<Part>,
}

/// Node transforms at one moment: the local transforms a clip sets and their globals.
#[derive(Clone, Debug)]
pub struct Pose {
    pub local: Vec<LocalTransform>,
    /// `G_n = G_parent * L_n`.
    pub global: Vec<DMat4>,
}

impl GltfAsset {
    pub fn new_pose(&self) -> Pose {
        let mut pose = Pose {
            local: self.nodes.iter().map(|n| n.rest).collect(),
            global: vec![DMat4::IDENTITY; self.nodes.len()],
        };
        self.update_globals(&mut pose);
        pose
    }

    /// Poses the nodes at time `t` (seconds) of `clip`, or at rest for `None`.
    pub fn pose_at(&self, clip: Option<usize>, t: f64, pose: &mut Pose) {
        for (local, node) in pose.local.iter_mut().zip(&self.nodes) {
            *local = node.rest;
        }
        if let Some(clip) = clip.and_then(|c| self.clips.get(c)) {
            for channel in &clip.channels {
                let Some(local) = pose.local.get_mut(channel.node) else {
                    continue;
                };
                // The spec forbids animating a matrix node; a file that does anyway gets its
                // matrix decomposed, so the channel still moves the part it names.
                if let LocalTransform::Matrix(m) = *local {
                    let (scale, rotation, translation) = m.to_scale_rotation_translation();
                    *local = LocalTransform::Trs {
                        translation,
                        rotation,
                        scale,
                    };
                }
                if let LocalTransform::Trs {
                    translation,
                    rotation,
                    scale,
                } = local
                {
                    channel.apply(t, translation, rotation, scale);
                }
            }
        }
        self.update_globals(pose);
    }

    fn update_globals(&self, pose: &mut Pose) {
        for &n in &self.order {
            let local = pose.local[n].matrix();
            pose.global[n] = match self.nodes[n].parent {
                Some(p) => pose.global[p] * local,
                None => local,
            };
        }
    }
}

impl Figure {
    /// Flattens every mesh instance of `asset`.
    pub fn from_asset(asset: &GltfAsset) -> Figure {
        let mut figure = Figure::default();
        let mut entries: HashMap<(usize, [u64; 16]), u32> = HashMap::new();
        let mut entry = |figure: &mut Figure, node: usize, ibm: DMat4| -> u32 {
            let key = (node, ibm.to_cols_array().map(f64::to_bits));
            *entries.entry(key).or_insert_with(|| {
                figure.palette.push(PaletteEntry {
                    node,
                    inverse_bind: ibm,
                });
                (figure.palette.len() - 1) as u32
            })
        };
        for (instance_index, instance) in asset.meshes.iter().enumerate() {
            // Skin joint j -> palette entry; a rigid instance's one entry is its node's.
            let joint_entry: Vec<u32> = match instance.skin.and_then(|s| asset.skins.get(s)) {
                Some(skin) => skin
                    .joints
                    .iter()
                    .zip(&skin.inverse_bind)
                    .map(|(&node, &ibm)| entry(&mut figure, node, ibm))
                    .collect(),
                None => vec![entry(&mut figure, instance.node, DMat4::IDENTITY)],
            };
            for primitive in &instance.primitives {
                let base = figure.positions.len() as u32;
                figure.positions.extend_from_slice(&primitive.positions);
                figure.normals.extend_from_slice(&primitive.normals);
                match &primitive.uvs {
                    Some(uvs) => figure.uvs.extend_from_slice(uvs),
                    None => figure
                        .uvs
                        .extend(std::iter::repeat_n([0.0; 2], primitive.positions.len())),
                }
                match &primitive.influences {
                    Some(rows) => figure.influences.extend(rows.iter().map(|row| {
                        let mut out = *row;
                        for k in 0..row.count {
                            out.joints[k] = joint_entry[row.joints[k] as usize];
                        }
                        out
                    })),
                    None => figure.influences.extend(std::iter::repeat_n(
                        JointWeights::single(joint_entry[0]),
                        primitive.positions.len(),
                    )),
                }
                let first_triangle = figure.triangles.len();
                figure.triangles.extend(
                    primitive
                        .indices
                        .chunks_exact(3)
                        .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
                );
                figure.parts.push(Part {
                    first_triangle,
                    triangle_count: figure.triangles.len() - first_triangle,
                    material: primitive.material,
                    instance: instance_index,
                });
            }
        }
        figure
    }

    /// The palette at `pose`: `G_node * IBM` per entry (f64).
    pub fn palette(&self, pose: &Pose, out: &mut [DMat4]) {
        for (m, e) in out.iter_mut().zip(&self.palette) {
            *m = pose.global[e.node] * e.inverse_bind;
        }
    }

    /// The CPU reference: every vertex skinned by every one of its influences (f64 LBS,
    /// `p' = sum_i w_i M_i p`).
    pub fn skin_cpu(&self, palette: &[DMat4]) -> Vec<DVec3> {
        self.positions
            .iter()
            .zip(&self.influences)
            .map(|(&p, inf)| {
                inf.pairs()
                    .map(|(j, w)| palette[j as usize].transform_point3(p) * w)
                    .sum()
            })
            .collect()
    }

    /// The most influences any vertex has.
    pub fn max_influences(&self) -> usize {
        self.influences.iter().map(|i| i.count).max().unwrap_or(0)
    }
}
