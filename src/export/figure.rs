//! A glTF character re-exported through marionette's writer (`export-gltf --gltf`,
//! docs/gltf.md, "Re-export"): the file's node hierarchy with its static transforms, the figure
//! as one mesh under one skin (its palette: a joint per (node, inverse bind matrix) entry), the
//! base colours of its materials, and the chosen clip's channels with their own keys and
//! interpolation.
//!
//! Node `k` of the input is node `k` of the output; one node is added above the input's root
//! nodes (`marionette root`, the identity), so that every joint has a common root as the skin
//! needs, and one for the mesh, a scene root without a transform (glTF ignores a skinned mesh
//! node's own transform). Each primitive of the input is a primitive of the output, its
//! vertices in the input's order, so a reader finds the figure's vertices in the figure's
//! order. A rigid part's palette entry is its node with the identity: its node-local vertices
//! follow the node exactly as before.

use std::collections::HashMap;
use std::path::Path;

use gltf_json as json;
use json::validation::Checked::Valid;

use crate::formats::gltf::{
    Figure, GltfAsset as SourceAsset, Interpolation, LocalTransform, Property,
};

use super::error::{ExportError, ExportResult};
use super::gltf::{
    ClipJson, Document, GltfAsset, GltfSummary, put_rounding_in_largest, stem, write_asset,
};

/// Influences per JOINTS_n/WEIGHTS_n set.
const SET: usize = 4;

/// Writes `figure` (flattened from `source`) and `source`'s clip `clip` to `path` as `.glb`, or
/// `.gltf` plus `.bin`.
pub fn write_figure_gltf(
    source: &SourceAsset,
    figure: &Figure,
    clip: Option<usize>,
    path: &Path,
) -> ExportResult<GltfSummary> {
    let encode = |message: String| ExportError::Encode {
        path: path.to_path_buf(),
        message,
    };
    let ranges = vertex_ranges(source, figure).map_err(encode)?;
    check_joints_unique(source, figure).map_err(encode)?;
    write_asset(path, |uri| {
        Ok(build_figure_asset(source, figure, clip, &ranges, uri))
    })
}

/// The vertex range of each part: the figure appends each input primitive's vertices in turn
/// (`Figure::from_asset`), one part per primitive.
fn vertex_ranges(source: &SourceAsset, figure: &Figure) -> Result<Vec<(usize, usize)>, String> {
    let mut ranges = Vec::new();
    let mut start = 0;
    for primitive in source.meshes.iter().flat_map(|m| &m.primitives) {
        let end = start + primitive.positions.len();
        ranges.push((start, end));
        start = end;
    }
    if ranges.len() != figure.parts.len() || start != figure.positions.len() {
        return Err(format!(
            "the figure's {} parts and {} vertices are not the file's {} primitives and {start} vertices",
            figure.parts.len(),
            figure.positions.len(),
            ranges.len()
        ));
    }
    Ok(ranges)
}

/// One glTF skin names each joint node once; the figure's palette does when no node is bound
/// with two inverse bind matrices (two skins binding one joint differently).
fn check_joints_unique(source: &SourceAsset, figure: &Figure) -> Result<(), String> {
    let mut seen: HashMap<usize, usize> = HashMap::new();
    for (k, entry) in figure.palette.iter().enumerate() {
        if let Some(first) = seen.insert(entry.node, k) {
            return Err(format!(
                "node {} ({}) is bound by two inverse bind matrices (palette entries {first} and {k}); one glTF skin holds each joint once, so this file cannot be re-exported as one skin",
                entry.node, source.nodes[entry.node].name
            ));
        }
    }
    Ok(())
}

fn build_figure_asset(
    source: &SourceAsset,
    figure: &Figure,
    clip: Option<usize>,
    ranges: &[(usize, usize)],
    buffer_uri: Option<String>,
) -> GltfAsset {
    let mut doc = Document::default();
    let clip = clip.and_then(|c| source.clips.get(c));
    let animated: Vec<bool> = (0..source.nodes.len())
        .map(|n| clip.is_some_and(|c| c.channels.iter().any(|ch| ch.node == n)))
        .collect();
    for (n, node) in source.nodes.iter().enumerate() {
        doc.root.push(node_json(
            &node.name,
            node.rest,
            animated[n],
            node.children.iter().copied(),
        ));
    }
    let roots = (0..source.nodes.len()).filter(|&n| source.nodes[n].parent.is_none());
    let root = doc.root.push(json::Node {
        name: Some("marionette root".to_string()),
        children: Some(roots.map(|n| json::Index::new(n as u32)).collect()),
        ..Default::default()
    });

    let inverse_bind: Vec<_> = figure.palette.iter().map(|e| e.inverse_bind).collect();
    let joints = figure
        .palette
        .iter()
        .map(|e| json::Index::new(e.node as u32))
        .collect();
    let skin = doc.skin("figure", &inverse_bind, joints, root);
    let mesh = figure_mesh(&mut doc, source, figure, ranges);
    doc.skinned_scene(stem(&source.path, "figure"), mesh, skin, root);
    let (keyframes, duration) = match clip {
        Some(clip) => clip_json(&mut doc, clip),
        None => (0, 0.0),
    };
    let (root, buffer) = doc.finish(buffer_uri);
    GltfAsset {
        root,
        buffer,
        summary: GltfSummary {
            joints: figure.palette.len(),
            vertices: figure.positions.len(),
            triangles: figure.triangles.len(),
            keyframes,
            duration,
            files: Vec::new(),
        },
    }
}

/// A node with its static transform: TRS as given, a matrix as given unless the clip animates
/// the node (the spec forbids animating a matrix node; a reader decomposes it, as marionette
/// does, so it is written decomposed).
fn node_json(
    name: &str,
    rest: LocalTransform,
    animated: bool,
    children: impl Iterator<Item = usize>,
) -> json::Node {
    let children: Vec<json::Index<json::Node>> =
        children.map(|c| json::Index::new(c as u32)).collect();
    let mut node = json::Node {
        name: Some(name.to_string()),
        children: (!children.is_empty()).then_some(children),
        ..Default::default()
    };
    let (translation, rotation, scale) = match rest {
        LocalTransform::Matrix(m) if !animated => {
            node.matrix = Some(m.as_mat4().to_cols_array());
            return node;
        }
        LocalTransform::Matrix(m) => {
            let (s, r, t) = m.to_scale_rotation_translation();
            (t, r, s)
        }
        LocalTransform::Trs {
            translation,
            rotation,
            scale,
        } => (translation, rotation, scale),
    };
    node.translation = Some(translation.as_vec3().to_array());
    node.rotation = Some(json::scene::UnitQuaternion(
        rotation.normalize().as_quat().to_array(),
    ));
    node.scale = Some(scale.as_vec3().to_array());
    node
}

/// The figure's mesh: one primitive per part over its own vertices, with the part's material.
fn figure_mesh(
    doc: &mut Document,
    source: &SourceAsset,
    figure: &Figure,
    ranges: &[(usize, usize)],
) -> json::Index<json::Mesh> {
    use json::accessor::{ComponentType, Type};
    use json::buffer::Target;
    use json::mesh::Semantic;

    let mut materials: HashMap<usize, json::Index<json::Material>> = HashMap::new();
    let sets = figure.max_influences().div_ceil(SET).max(1);
    let joint_type = if figure.palette.len() <= 256 {
        ComponentType::U8
    } else {
        ComponentType::U16
    };
    let mut primitives = Vec::with_capacity(figure.parts.len());
    for (part, &(start, end)) in figure.parts.iter().zip(ranges) {
        let count = end - start;
        let positions: Vec<f32> = figure.positions[start..end]
            .iter()
            .flat_map(|p| p.as_vec3().to_array())
            .collect();
        let normals: Vec<f32> = figure.normals[start..end]
            .iter()
            .flat_map(|n| n.as_vec3().normalize_or(glam::Vec3::Y).to_array())
            .collect();
        let position = doc.floats(&positions, 3, Type::Vec3, Some(Target::ArrayBuffer), true);
        let normal = doc.floats(&normals, 3, Type::Vec3, Some(Target::ArrayBuffer), false);
        let mut attributes = vec![(Semantic::Positions, position), (Semantic::Normals, normal)];
        let (joints, weights) = influence_columns(figure, start, end, sets);
        for set in 0..sets {
            let joint_bytes: Vec<u8> = joints[set]
                .iter()
                .flat_map(|&j| match joint_type {
                    ComponentType::U8 => vec![j as u8],
                    _ => (j as u16).to_le_bytes().to_vec(),
                })
                .collect();
            let view = doc.view(&joint_bytes, Some(Target::ArrayBuffer));
            let joint = doc.accessor(view, count, joint_type, Type::Vec4, None);
            let weight = doc.floats(
                &weights[set],
                4,
                Type::Vec4,
                Some(Target::ArrayBuffer),
                false,
            );
            attributes.push((Semantic::Joints(set as u32), joint));
            attributes.push((Semantic::Weights(set as u32), weight));
        }
        let triangles =
            &figure.triangles[part.first_triangle..part.first_triangle + part.triangle_count];
        let index_bytes: Vec<u8> = triangles
            .iter()
            .flatten()
            .flat_map(|&i| (i - start as u32).to_le_bytes())
            .collect();
        let view = doc.view(&index_bytes, Some(Target::ElementArrayBuffer));
        let indices = doc.accessor(
            view,
            3 * triangles.len(),
            ComponentType::U32,
            Type::Scalar,
            None,
        );
        let material = part.material.and_then(|m| {
            let source_material = source.materials.get(m)?;
            Some(*materials.entry(m).or_insert_with(|| {
                doc.material(
                    &source_material.name,
                    source_material.base_color.map(|c| c as f32),
                )
            }))
        });
        primitives.push(json::mesh::Primitive {
            attributes: attributes
                .into_iter()
                .map(|(semantic, accessor)| (Valid(semantic), accessor))
                .collect(),
            extensions: None,
            extras: Default::default(),
            indices: Some(indices),
            material,
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
        });
    }
    doc.root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some(stem(&source.path, "figure")),
        primitives,
        weights: None,
    })
}

/// Per JOINTS_n/WEIGHTS_n set, the joints and the f32 weights of vertices `start..end`; a
/// vertex's weights sum to 1 in f32 over all sets (the rounding in its largest, as the
/// validator checks).
fn influence_columns(
    figure: &Figure,
    start: usize,
    end: usize,
    sets: usize,
) -> (Vec<Vec<u32>>, Vec<Vec<f32>>) {
    let mut joints = vec![Vec::with_capacity(SET * (end - start)); sets];
    let mut weights = vec![Vec::with_capacity(SET * (end - start)); sets];
    for inf in &figure.influences[start..end] {
        let mut w: Vec<f32> = (0..sets * SET)
            .map(|k| {
                if k < inf.count {
                    inf.weights[k] as f32
                } else {
                    0.0
                }
            })
            .collect();
        put_rounding_in_largest(&mut w);
        for k in 0..sets * SET {
            joints[k / SET].push(if k < inf.count { inf.joints[k] } else { 0 });
            weights[k / SET].push(w[k]);
        }
    }
    (joints, weights)
}

/// The clip's channels with their own keys and interpolation; the most keys of a channel and
/// the clip's length.
fn clip_json(doc: &mut Document, clip: &crate::formats::gltf::Clip) -> (usize, f64) {
    use json::accessor::Type;
    use json::animation::{Interpolation as Interp, Property as Path};

    let mut json_clip = ClipJson::default();
    let mut keyframes = 0;
    for channel in &clip.channels {
        let times: Vec<f32> = channel.times.iter().map(|&t| t as f32).collect();
        keyframes = keyframes.max(times.len());
        let input = doc.floats(&times, 1, Type::Scalar, None, true);
        let (path, width, type_) = match channel.property {
            Property::Translation => (Path::Translation, 3, Type::Vec3),
            Property::Rotation => (Path::Rotation, 4, Type::Vec4),
            Property::Scale => (Path::Scale, 3, Type::Vec3),
        };
        let values: Vec<f32> = channel
            .values
            .iter()
            .flat_map(|v| v.as_vec4().to_array().into_iter().take(width))
            .collect();
        let output = doc.floats(&values, width, type_, None, false);
        let interpolation = match channel.interpolation {
            Interpolation::Step => Interp::Step,
            Interpolation::Linear => Interp::Linear,
            Interpolation::CubicSpline => Interp::CubicSpline,
        };
        json_clip.channel(channel.node, path, input, output, interpolation);
    }
    json_clip.finish(doc, clip.name.clone());
    (keyframes, clip.duration())
}
