//! Nodes, skins, meshes and materials of a glTF document (docs/gltf.md, "Import").
//!
//! - Node transforms are TRS or a matrix; the hierarchy must be a forest (one parent per
//!   node, no cycles), else an error names the node.
//! - A skin's inverse bind matrices are the identity when absent.
//! - Meshes come from the scene's nodes (the default scene, else the first, else every root).
//! - Per primitive: triangles only; `POSITION` required; `NORMAL` (smooth normals when
//!   absent), `TEXCOORD_0`; u8/u16/u32 indices; `JOINTS_n`/`WEIGHTS_n` with u8/u16 joints
//!   and float or normalised u8/u16 weights.
//! - Weights are renormalised to sum 1; a vertex whose weights sum to 0 is bound to the joint
//!   nearest to it in the bind pose; both are counted in one warning per primitive set.

use std::path::Path;

use glam::{DMat4, DQuat, DVec3};

use crate::formats::error::{FormatError, Warning};
use crate::formats::text::MAX_MAGNITUDE;

use super::accessor::{self, Elements};
use super::texture::{self, Filters, TextureSampling, Wrap};
use super::{GltfNode, GltfSkin, LocalTransform, MAX_INFLUENCES};

/// A weight sum further than this from 1 counts as "not normalised" in the warning (the same
/// tolerance as `attachment.out`'s rows, docs/formats.md "Plausibility"); every sum is divided
/// out either way.
const WEIGHT_SUM_TOLERANCE: f64 = 0.01;

/// What every reader step needs: the document, its buffers and the file's name for errors.
pub struct Reading<'a> {
    pub document: &'a gltf::Document,
    pub buffers: &'a [Vec<u8>],
    pub path: &'a Path,
}

impl Reading<'_> {
    pub fn error(&self, message: impl Into<String>) -> FormatError {
        FormatError::whole_file(self.path, message)
    }

    pub fn read(&self, a: &gltf::Accessor<'_>, what: &str) -> Result<Elements, FormatError> {
        accessor::read(a, self.buffers, self.path, what)
    }
}

/// Up to [`MAX_INFLUENCES`] (joint, weight) pairs, largest weight first, summing to 1.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointWeights {
    pub joints: [u32; MAX_INFLUENCES],
    pub weights: [f64; MAX_INFLUENCES],
    pub count: usize,
}

impl JointWeights {
    /// One joint with weight 1 (a rigid vertex, or a vertex whose weights summed to 0).
    pub fn single(joint: u32) -> JointWeights {
        let mut out = JointWeights {
            count: 1,
            ..Default::default()
        };
        out.joints[0] = joint;
        out.weights[0] = 1.0;
        out
    }

    pub fn pairs(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        (0..self.count).map(|k| (self.joints[k], self.weights[k]))
    }
}

/// One triangle primitive, in the mesh node's (or, skinned, the bind pose's) coordinates.
#[derive(Clone, Debug)]
pub struct GltfPrimitive {
    pub positions: Vec<DVec3>,
    pub normals: Vec<DVec3>,
    pub uvs: Option<Vec<[f64; 2]>>,
    pub indices: Vec<u32>,
    /// Per vertex, in the skin's joint indices; `None` on a rigid (unskinned) mesh.
    pub influences: Option<Vec<JointWeights>>,
    pub material: Option<usize>,
}

/// A node that draws a mesh.
#[derive(Clone, Debug)]
pub struct MeshInstance {
    pub node: usize,
    pub mesh: usize,
    pub name: String,
    pub skin: Option<usize>,
    pub primitives: Vec<GltfPrimitive>,
}

/// What a material gives: the base colour is drawn, the other inputs are listed.
#[derive(Clone, Debug)]
pub struct GltfMaterial {
    pub name: String,
    /// Linear RGBA.
    pub base_color: [f64; 4],
    /// The image index of `baseColorTexture`, and its `TEXCOORD_n` set (the
    /// `KHR_texture_transform` override included).
    pub base_color_texture: Option<(usize, u32)>,
    /// How `baseColorTexture` is sampled (repeat, no transform without one).
    pub base_color_sampling: TextureSampling,
    /// Inputs marionette does not draw (`normalTexture`, `emissiveFactor`, ...).
    pub ignored: Vec<&'static str>,
}

fn check_vector(r: &Reading<'_>, v: &[f64], what: &str) -> Result<(), FormatError> {
    if let Some(x) = v.iter().find(|x| !x.is_finite() || x.abs() > MAX_MAGNITUDE) {
        return Err(r.error(format!(
            "{what}: expected finite values of magnitude at most 1e6 (what f32 rendering can represent), found {x:e}"
        )));
    }
    Ok(())
}

fn node_name(node: &gltf::Node<'_>) -> String {
    node.name()
        .map(str::to_string)
        .unwrap_or_else(|| format!("node {}", node.index()))
}

/// The node forest and an order with every parent before its children.
pub fn read_nodes(r: &Reading<'_>) -> Result<(Vec<GltfNode>, Vec<usize>), FormatError> {
    let mut nodes = Vec::new();
    for node in r.document.nodes() {
        let name = node_name(&node);
        let rest = match node.transform() {
            gltf::scene::Transform::Matrix { matrix } => {
                let m = DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)));
                check_vector(r, &m.to_cols_array(), &format!("node {name} matrix"))?;
                LocalTransform::Matrix(m)
            }
            gltf::scene::Transform::Decomposed {
                translation,
                rotation,
                scale,
            } => {
                let t = translation.map(f64::from);
                let q = rotation.map(f64::from);
                let s = scale.map(f64::from);
                check_vector(r, &t, &format!("node {name} translation"))?;
                check_vector(r, &q, &format!("node {name} rotation"))?;
                check_vector(r, &s, &format!("node {name} scale"))?;
                let rotation = DQuat::from_array(q);
                if rotation.length() < 1e-6 {
                    return Err(r.error(format!(
                        "node {name}: expected a unit rotation quaternion, found length {}",
                        rotation.length()
                    )));
                }
                LocalTransform::Trs {
                    translation: DVec3::from_array(t),
                    rotation: rotation.normalize(),
                    scale: DVec3::from_array(s),
                }
            }
        };
        nodes.push(GltfNode {
            name,
            parent: None,
            children: node.children().map(|c| c.index()).collect(),
            rest,
        });
    }
    for p in 0..nodes.len() {
        for c in nodes[p].children.clone() {
            if let Some(other) = nodes[c].parent {
                return Err(r.error(format!(
                    "node {} is a child of both node {} and node {}; a glTF node has one parent",
                    nodes[c].name, nodes[other].name, nodes[p].name
                )));
            }
            nodes[c].parent = Some(p);
        }
    }
    let mut order: Vec<usize> = (0..nodes.len())
        .filter(|&n| nodes[n].parent.is_none())
        .collect();
    let mut next = 0;
    while next < order.len() {
        order.extend(nodes[order[next]].children.iter().copied());
        next += 1;
    }
    if order.len() != nodes.len() {
        let stuck = (0..nodes.len()).find(|n| !order.contains(n)).unwrap_or(0);
        return Err(r.error(format!(
            "node {} is part of a cycle in the node hierarchy",
            nodes[stuck].name
        )));
    }
    Ok((nodes, order))
}

pub fn read_skins(r: &Reading<'_>) -> Result<Vec<GltfSkin>, FormatError> {
    let mut skins = Vec::new();
    for skin in r.document.skins() {
        let name = skin
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("skin {}", skin.index()));
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        let inverse_bind = match skin.inverse_bind_matrices() {
            None => vec![DMat4::IDENTITY; joints.len()],
            Some(a) => {
                let what = format!("inverseBindMatrices of skin {name}");
                let e = r.read(&a, &what)?;
                if e.components != 16 || e.count() < joints.len() {
                    return Err(r.error(format!(
                        "{what}: expected {} MAT4 elements (one per joint), found {} of {} components",
                        joints.len(),
                        e.count(),
                        e.components
                    )));
                }
                check_vector(r, &e.values, &what)?;
                (0..joints.len())
                    .map(|j| {
                        let m: [f64; 16] = e.element(j).try_into().unwrap_or([0.0; 16]);
                        DMat4::from_cols_array(&m)
                    })
                    .collect()
            }
        };
        skins.push(GltfSkin {
            name,
            joints,
            inverse_bind,
            skeleton: skin.skeleton().map(|n| n.index()),
        });
    }
    Ok(skins)
}

/// The nodes the scene draws: the default scene's, else the first scene's, else every root's
/// subtree.
fn scene_nodes(r: &Reading<'_>, nodes: &[GltfNode]) -> Vec<usize> {
    let roots: Vec<usize> = match r
        .document
        .default_scene()
        .or_else(|| r.document.scenes().next())
    {
        Some(scene) => scene.nodes().map(|n| n.index()).collect(),
        None => (0..nodes.len())
            .filter(|&n| nodes[n].parent.is_none())
            .collect(),
    };
    let mut out = roots;
    let mut next = 0;
    while next < out.len() {
        out.extend(nodes[out[next]].children.iter().copied());
        next += 1;
    }
    out.sort_unstable();
    out.dedup();
    out
}

pub fn read_meshes(
    r: &Reading<'_>,
    nodes: &[GltfNode],
    skins: &[GltfSkin],
    notes: &mut Vec<String>,
    warnings: &mut Vec<Warning>,
) -> Result<Vec<MeshInstance>, FormatError> {
    let mut instances = Vec::new();
    let mut weights = WeightReport::default();
    for index in scene_nodes(r, nodes) {
        let Some(node) = r.document.nodes().nth(index) else {
            continue;
        };
        if node.camera().is_some() {
            notes.push(format!(
                "node {}: cameras are not used (marionette frames the character itself)",
                nodes[index].name
            ));
        }
        let Some(mesh) = node.mesh() else {
            continue;
        };
        let name = match mesh.name() {
            Some(name) => format!("mesh {} ({name})", mesh.index()),
            None => format!("mesh {}", mesh.index()),
        };
        let skin = node.skin().map(|s| s.index());
        let mut primitives = Vec::new();
        for primitive in mesh.primitives() {
            let label = format!("{name} primitive {}", primitive.index());
            if primitive.mode() != gltf::mesh::Mode::Triangles {
                notes.push(format!(
                    "{label}: {:?} primitives are not drawn (triangles only)",
                    primitive.mode()
                ));
                continue;
            }
            let targets = primitive.morph_targets().count();
            if targets > 0 {
                notes.push(format!(
                    "{label}: {targets} morph targets are not applied (drawn in the base shape)"
                ));
            }
            let joints = skin.map(|s| &skins[s]);
            let read = read_primitive(r, &primitive, &label, joints, &mut weights)?;
            primitives.push(read);
        }
        instances.push(MeshInstance {
            node: index,
            mesh: mesh.index(),
            name,
            skin,
            primitives,
        });
    }
    weights.warn(r.path, warnings);
    Ok(instances)
}

fn attribute<'a>(
    primitive: &gltf::Primitive<'a>,
    semantic: gltf::Semantic,
) -> Option<gltf::Accessor<'a>> {
    primitive.get(&semantic)
}

fn read_primitive(
    r: &Reading<'_>,
    primitive: &gltf::Primitive<'_>,
    label: &str,
    skin: Option<&GltfSkin>,
    report: &mut WeightReport,
) -> Result<GltfPrimitive, FormatError> {
    let position = attribute(primitive, gltf::Semantic::Positions).ok_or_else(|| {
        r.error(format!(
            "{label}: expected a POSITION attribute, found none"
        ))
    })?;
    let what = format!("POSITION of {label}");
    let e = r.read(&position, &what)?;
    if e.components != 3 || e.integer {
        return Err(r.error(format!("{what}: expected float VEC3 positions")));
    }
    check_vector(r, &e.values, &what)?;
    let positions: Vec<DVec3> = (0..e.count())
        .map(|i| DVec3::from_slice(e.element(i)))
        .collect();
    let n = positions.len();
    let indices = match primitive.indices() {
        None => (0..n as u32).collect(),
        Some(a) => {
            let what = format!("indices of {label}");
            let e = r.read(&a, &what)?;
            if !e.integer || e.components != 1 {
                return Err(r.error(format!("{what}: expected unsigned integer scalars")));
            }
            if let Some(bad) = e.values.iter().find(|&&i| i as usize >= n) {
                return Err(r.error(format!(
                    "{what}: index {bad} is not below the vertex count {n}"
                )));
            }
            e.values.iter().map(|&i| i as u32).collect::<Vec<u32>>()
        }
    };
    if indices.len() % 3 != 0 {
        return Err(r.error(format!(
            "{label}: expected a multiple of 3 indices for triangles, found {}",
            indices.len()
        )));
    }
    let vertex_attribute = |semantic, name, components, expected| {
        read_vertex_attribute(
            r,
            primitive,
            semantic,
            &format!("{name} of {label}"),
            n,
            components,
            expected,
        )
    };
    let normals = match vertex_attribute(gltf::Semantic::Normals, "NORMAL", 3, "VEC3 normals")? {
        Some(e) => (0..n)
            .map(|i| DVec3::from_slice(e.element(i)).normalize_or(DVec3::Y))
            .collect(),
        None => smooth_normals(&positions, &indices),
    };
    let uvs = vertex_attribute(
        gltf::Semantic::TexCoords(0),
        "TEXCOORD_0",
        2,
        "VEC2 coordinates",
    )?
    .map(|e| {
        (0..n)
            .map(|i| [e.values[2 * i], e.values[2 * i + 1]])
            .collect()
    });
    let influences = match skin {
        Some(skin) => Some(read_influences(
            r, primitive, label, skin, &positions, report,
        )?),
        None => None,
    };
    Ok(GltfPrimitive {
        positions,
        normals,
        uvs,
        indices,
        influences,
        material: primitive.material().index(),
    })
}

/// The primitive's optional per-vertex attribute `semantic` (`what` in messages): `n` elements
/// of `components` finite values each (`expected` says which), or `None` when it has none.
fn read_vertex_attribute(
    r: &Reading<'_>,
    primitive: &gltf::Primitive<'_>,
    semantic: gltf::Semantic,
    what: &str,
    n: usize,
    components: usize,
    expected: &str,
) -> Result<Option<Elements>, FormatError> {
    let Some(a) = attribute(primitive, semantic) else {
        return Ok(None);
    };
    let e = r.read(&a, what)?;
    if e.components != components || e.count() != n {
        return Err(r.error(format!("{what}: expected {n} {expected}")));
    }
    check_vector(r, &e.values, what)?;
    Ok(Some(e))
}

/// Area-weighted vertex normals, for a primitive without `NORMAL`.
fn smooth_normals(positions: &[DVec3], indices: &[u32]) -> Vec<DVec3> {
    let mut normals = vec![DVec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| positions[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in t {
            normals[i as usize] += n;
        }
    }
    normals
        .into_iter()
        .map(|n| n.normalize_or(DVec3::Y))
        .collect()
}

/// Counts of the weight rows that were renormalised or rebound, for one warning per file.
#[derive(Default)]
struct WeightReport {
    off_sum: usize,
    zero_sum: usize,
    range: Option<(f64, f64)>,
    dropped: usize,
}

impl WeightReport {
    /// One warning per kind of repair that happened, led by how many vertices it touched.
    fn warn(&self, path: &Path, warnings: &mut Vec<Warning>) {
        let (lo, hi) = self.range.unwrap_or((0.0, 0.0));
        let repairs = [
            (
                self.off_sum,
                format!(
                    "vertices' weights do not sum to 1 (min {lo:.3}, max {hi:.3}); renormalised"
                ),
            ),
            (
                self.zero_sum,
                "vertices have weights summing to 0; each is bound to the joint nearest to it in the bind pose"
                    .to_owned(),
            ),
            (
                self.dropped,
                format!(
                    "vertices have more than {MAX_INFLUENCES} influences; the largest {MAX_INFLUENCES} are kept, renormalised"
                ),
            ),
        ];
        for (vertices, repair) in repairs {
            if vertices > 0 {
                warnings.push(Warning::whole_file(path, format!("{vertices} {repair}")));
            }
        }
    }
}

fn read_influences(
    r: &Reading<'_>,
    primitive: &gltf::Primitive<'_>,
    label: &str,
    skin: &GltfSkin,
    positions: &[DVec3],
    report: &mut WeightReport,
) -> Result<Vec<JointWeights>, FormatError> {
    let n = positions.len();
    let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    let mut set = 0;
    while let (Some(j), Some(w)) = (
        attribute(primitive, gltf::Semantic::Joints(set)),
        attribute(primitive, gltf::Semantic::Weights(set)),
    ) {
        let jw = format!("JOINTS_{set} of {label}");
        let ww = format!("WEIGHTS_{set} of {label}");
        let joints = r.read(&j, &jw)?;
        let weights = r.read(&w, &ww)?;
        if !joints.integer || joints.components != 4 || joints.count() != n {
            return Err(r.error(format!("{jw}: expected {n} unsigned integer VEC4 joints")));
        }
        if weights.components != 4 || weights.count() != n {
            return Err(r.error(format!("{ww}: expected {n} VEC4 weights")));
        }
        if weights.integer && !w.normalized() {
            return Err(r.error(format!(
                "{ww}: expected float or normalised u8/u16 weights, found unnormalised integers"
            )));
        }
        check_vector(r, &weights.values, &ww)?;
        for (v, row) in rows.iter_mut().enumerate() {
            for k in 0..4 {
                let joint = joints.element(v)[k];
                let weight = weights.element(v)[k];
                if weight <= 0.0 {
                    continue;
                }
                if joint as usize >= skin.joints.len() {
                    return Err(r.error(format!(
                        "{jw}: vertex {v} names joint {joint}, but skin {} has {} joints",
                        skin.name,
                        skin.joints.len()
                    )));
                }
                row.push((joint as u32, weight));
            }
        }
        set += 1;
    }
    if set == 0 {
        return Err(r.error(format!(
            "{label}: the mesh has skin {} but no JOINTS_0/WEIGHTS_0 attributes",
            skin.name
        )));
    }
    Ok(rows
        .into_iter()
        .zip(positions)
        .map(|(row, &p)| normalise_row(row, p, skin, report))
        .collect())
}

/// Merges repeated joints, keeps the largest [`MAX_INFLUENCES`] (ties: lower joint) and
/// divides by their sum; an empty row goes to the nearest joint of the bind pose.
fn normalise_row(
    mut row: Vec<(u32, f64)>,
    p: DVec3,
    skin: &GltfSkin,
    report: &mut WeightReport,
) -> JointWeights {
    row.sort_by_key(|&(j, _)| j);
    row.dedup_by(|b, a| {
        let same = a.0 == b.0;
        if same {
            a.1 += b.1;
        }
        same
    });
    let sum: f64 = row.iter().map(|&(_, w)| w).sum();
    if row.is_empty() || sum <= 0.0 {
        report.zero_sum += 1;
        return JointWeights::single(nearest_joint(p, skin));
    }
    if (sum - 1.0).abs() > WEIGHT_SUM_TOLERANCE {
        report.off_sum += 1;
        let (lo, hi) = report.range.unwrap_or((sum, sum));
        report.range = Some((lo.min(sum), hi.max(sum)));
    }
    row.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    if row.len() > MAX_INFLUENCES {
        report.dropped += 1;
        row.truncate(MAX_INFLUENCES);
    }
    let kept: f64 = row.iter().map(|&(_, w)| w).sum();
    let mut out = JointWeights {
        count: row.len(),
        ..Default::default()
    };
    for (k, &(j, w)) in row.iter().enumerate() {
        out.joints[k] = j;
        out.weights[k] = w / kept;
    }
    out
}

/// The joint whose bind-pose origin (`IBM_j^-1` applied to the origin) is nearest to `p`.
fn nearest_joint(p: DVec3, skin: &GltfSkin) -> u32 {
    let mut best = (0u32, f64::INFINITY);
    for (j, ibm) in skin.inverse_bind.iter().enumerate() {
        let origin = ibm.inverse().transform_point3(DVec3::ZERO);
        let d = origin.distance_squared(p);
        if d < best.1 {
            best = (j as u32, d);
        }
    }
    best.0
}

pub fn read_materials(r: &Reading<'_>) -> Vec<GltfMaterial> {
    r.document
        .materials()
        .map(|m| {
            let pbr = m.pbr_metallic_roughness();
            let mut ignored = Vec::new();
            if pbr.metallic_roughness_texture().is_some() {
                ignored.push("metallicRoughnessTexture");
            }
            if pbr.metallic_factor() != 1.0 || pbr.roughness_factor() != 1.0 {
                ignored.push("metallicFactor/roughnessFactor");
            }
            if m.normal_texture().is_some() {
                ignored.push("normalTexture");
            }
            if m.occlusion_texture().is_some() {
                ignored.push("occlusionTexture");
            }
            if m.emissive_texture().is_some() {
                ignored.push("emissiveTexture");
            }
            if m.emissive_factor() != [0.0; 3] {
                ignored.push("emissiveFactor");
            }
            if m.alpha_mode() != gltf::material::AlphaMode::Opaque {
                ignored.push("alphaMode");
            }
            let texture = pbr.base_color_texture().map(|info| {
                let (sampling, set) = texture::sampling(&info);
                (info.texture().source().index(), set, sampling)
            });
            GltfMaterial {
                name: m
                    .name()
                    .map(str::to_string)
                    .unwrap_or_else(|| format!("material {}", m.index().unwrap_or(0))),
                base_color: pbr.base_color_factor().map(f64::from),
                base_color_texture: texture.map(|(image, set, _)| (image, set)),
                base_color_sampling: texture.map_or(
                    TextureSampling {
                        wrap: [Wrap::Repeat; 2],
                        filters: Filters::default(),
                        transform: None,
                    },
                    |(_, _, sampling)| sampling,
                ),
                ignored,
            }
        })
        .collect()
}
