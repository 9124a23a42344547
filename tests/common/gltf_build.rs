//! Synthetic glTF files for the import tests, built from `gltf-json`'s schema types: a
//! `Builder` collects accessors, nodes, meshes, skins and clips and writes a `.glb` (or the
//! `.gltf` JSON with an external or data-URI buffer).

#![allow(dead_code)]

use gltf_json as json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::validation::Checked::Valid;
use json::validation::USize64;

/// One animation channel for [`Builder::clip`]: the node, the property, the
/// interpolation, the key times and the flat key values.
pub type Channel<'a> = (
    json::Index<json::Node>,
    Property,
    Interpolation,
    &'a [f32],
    &'a [f32],
);

pub use json::animation::{Interpolation, Property};

#[derive(Default)]
pub struct Builder {
    pub root: json::Root,
    pub bin: Vec<u8>,
}

/// Little-endian bytes of f32 values.
pub fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

impl Builder {
    pub fn new() -> Builder {
        Builder::default()
    }

    /// A buffer view over `bytes`, appended to the one buffer (4-byte aligned).
    pub fn view(&mut self, bytes: &[u8]) -> json::Index<json::buffer::View> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: None,
            extensions: None,
            extras: Default::default(),
        })
    }

    /// An accessor of `count` elements over `bytes`.
    pub fn accessor(
        &mut self,
        bytes: &[u8],
        count: usize,
        component: ComponentType,
        type_: Type,
        normalized: bool,
    ) -> json::Index<json::Accessor> {
        let view = self.view(bytes);
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(count as u64),
            component_type: Valid(GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(type_),
            min: None,
            max: None,
            name: None,
            normalized,
            sparse: None,
        })
    }

    pub fn floats(&mut self, values: &[f32], type_: Type) -> json::Index<json::Accessor> {
        let width = match type_ {
            Type::Scalar => 1,
            Type::Vec2 => 2,
            Type::Vec3 => 3,
            Type::Vec4 => 4,
            Type::Mat4 => 16,
            _ => panic!("unused type"),
        };
        self.accessor(
            &f32_bytes(values),
            values.len() / width,
            ComponentType::F32,
            type_,
            false,
        )
    }

    pub fn node(&mut self, node: json::Node) -> json::Index<json::Node> {
        self.root.push(node)
    }

    pub fn set_children(
        &mut self,
        parent: json::Index<json::Node>,
        children: &[json::Index<json::Node>],
    ) {
        self.root.nodes[parent.value()].children = Some(children.to_vec());
    }

    /// `JOINTS_0`/`WEIGHTS_0` accessors binding vertex `v` wholly to joint `joints[v]`: u8
    /// joints `[j, 0, 0, 0]`, f32 weights `[1, 0, 0, 0]`.
    pub fn rigid_influences(
        &mut self,
        joints: &[u8],
    ) -> (json::Index<json::Accessor>, json::Index<json::Accessor>) {
        let n = joints.len();
        let indices: Vec<u8> = joints.iter().flat_map(|&j| [j, 0, 0, 0]).collect();
        let weights: Vec<f32> = (0..n).flat_map(|_| [1.0, 0.0, 0.0, 0.0]).collect();
        let j = self.accessor(&indices, n, ComponentType::U8, Type::Vec4, false);
        let w = self.floats(&weights, Type::Vec4);
        (j, w)
    }

    /// A triangle mesh with `POSITION` (and, given, `JOINTS_n`/`WEIGHTS_n` accessors).
    pub fn mesh(
        &mut self,
        positions: &[[f32; 3]],
        influences: &[(json::Index<json::Accessor>, json::Index<json::Accessor>)],
    ) -> json::Index<json::Mesh> {
        let flat: Vec<f32> = positions.iter().flatten().copied().collect();
        let position = self.floats(&flat, Type::Vec3);
        // The spec requires POSITION's bounds (NaN is skipped: f32::min ignores it).
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        for p in positions {
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        let accessor = &mut self.root.accessors[position.value()];
        accessor.min = Some(json::Value::from(min.to_vec()));
        accessor.max = Some(json::Value::from(max.to_vec()));
        let mut attributes = std::collections::BTreeMap::new();
        attributes.insert(Valid(json::mesh::Semantic::Positions), position);
        for (set, &(joints, weights)) in influences.iter().enumerate() {
            attributes.insert(Valid(json::mesh::Semantic::Joints(set as u32)), joints);
            attributes.insert(Valid(json::mesh::Semantic::Weights(set as u32)), weights);
        }
        let count = positions.len() as u32;
        let indices: Vec<u32> = (0..count - count % 3).collect();
        let index_bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let indices = self.accessor(
            &index_bytes,
            indices.len(),
            ComponentType::U32,
            Type::Scalar,
            false,
        );
        self.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: None,
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material: None,
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        })
    }

    pub fn skin(
        &mut self,
        joints: &[json::Index<json::Node>],
        inverse_bind: Option<&[[f32; 16]]>,
        skeleton: Option<json::Index<json::Node>>,
    ) -> json::Index<json::Skin> {
        let inverse_bind_matrices = inverse_bind.map(|m| {
            let flat: Vec<f32> = m.iter().flatten().copied().collect();
            self.floats(&flat, Type::Mat4)
        });
        self.root.push(json::Skin {
            extensions: None,
            extras: Default::default(),
            inverse_bind_matrices,
            joints: joints.to_vec(),
            name: None,
            skeleton,
        })
    }

    /// A clip with one channel per (node, property, interpolation, times, flat values).
    pub fn clip(&mut self, name: &str, channels: &[Channel]) {
        let mut samplers = Vec::new();
        let mut out = Vec::new();
        for (i, &(node, property, interpolation, times, values)) in channels.iter().enumerate() {
            let input = self.floats(times, Type::Scalar);
            let type_ = if property == Property::Rotation {
                Type::Vec4
            } else {
                Type::Vec3
            };
            let output = self.floats(values, type_);
            samplers.push(json::animation::Sampler {
                extensions: None,
                extras: Default::default(),
                input,
                interpolation: Valid(interpolation),
                output,
            });
            out.push(json::animation::Channel {
                sampler: json::Index::new(i as u32),
                target: json::animation::Target {
                    extensions: None,
                    extras: Default::default(),
                    node,
                    path: Valid(property),
                },
                extensions: None,
                extras: Default::default(),
            });
        }
        self.root.push(json::Animation {
            extensions: None,
            extras: Default::default(),
            channels: out,
            name: Some(name.to_string()),
            samplers,
        });
    }

    /// The scene (every node without a parent) and the buffer, finished.
    fn finish(&mut self, uri: Option<String>) {
        let mut is_child = vec![false; self.root.nodes.len()];
        for node in &self.root.nodes {
            for c in node.children.iter().flatten() {
                is_child[c.value()] = true;
            }
        }
        let roots = (0..self.root.nodes.len())
            .filter(|&n| !is_child[n])
            .map(|n| json::Index::new(n as u32))
            .collect();
        self.root.scenes = vec![json::Scene {
            extensions: None,
            extras: Default::default(),
            name: None,
            nodes: roots,
        }];
        self.root.scene = Some(json::Index::new(0));
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.root.buffers = vec![json::Buffer {
            byte_length: USize64(self.bin.len() as u64),
            name: None,
            uri,
            extensions: None,
            extras: Default::default(),
        }];
    }

    /// The `.glb` bytes.
    pub fn glb(mut self) -> Vec<u8> {
        self.finish(None);
        let text = json::serialize::to_vec(&self.root).unwrap();
        marionette::export::glb::glb_bytes(&text, &self.bin).unwrap()
    }

    /// The `.gltf` JSON naming `uri` for its buffer, and the buffer's bytes.
    pub fn gltf(mut self, uri: &str) -> (Vec<u8>, Vec<u8>) {
        self.finish(Some(uri.to_string()));
        (json::serialize::to_vec(&self.root).unwrap(), self.bin)
    }
}

/// Vertex `i` of a `joint_row` file: triangle `i / 3`'s corner `i % 3`, the same triangle for
/// every joint.
pub fn row_triangle_vertex(i: usize) -> [f32; 3] {
    match i % 3 {
        0 => [0.0, 0.0, 0.0],
        1 => [0.0, 1.0, 0.0],
        _ => [0.0, 0.0, 0.2],
    }
}

/// A `.glb` of `n` joints in a row, joint k at (spacing k, 0, 0) under one root, no inverse bind
/// matrices (the identity), so at rest joint k's skinning matrix is T(spacing k, 0, 0); a fan of
/// `n` triangles, triangle k's three vertices (`row_triangle_vertex`) bound wholly to joint k
/// (u16 joints), so every palette entry is read and moves its own triangle by its offset.
pub fn joint_row(n: usize, spacing: f32) -> Vec<u8> {
    let mut b = Builder::new();
    let positions: Vec<[f32; 3]> = (0..3 * n).map(row_triangle_vertex).collect();
    let joints: Vec<u8> = (0..3 * n)
        .flat_map(|i| [(i / 3) as u16, 0, 0, 0])
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let weights: Vec<f32> = [1.0, 0.0, 0.0, 0.0].repeat(3 * n);
    let j = b.accessor(&joints, 3 * n, ComponentType::U16, Type::Vec4, false);
    let w = b.floats(&weights, Type::Vec4);
    let mesh = b.mesh(&positions, &[(j, w)]);
    let root = b.node(json::Node::default());
    let nodes: Vec<_> = (0..n)
        .map(|k| b.node(at([k as f32 * spacing, 0.0, 0.0])))
        .collect();
    b.set_children(root, &nodes);
    let skin = b.skin(&nodes, None, Some(root));
    b.node(json::Node {
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    });
    b.glb()
}

/// An independent base64 encoder (RFC 4648), for data URIs.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let word = (chunk[0] as u32) << 16
            | (*chunk.get(1).unwrap_or(&0) as u32) << 8
            | *chunk.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[(word >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A node with a translation (and nothing else).
pub fn at(translation: [f32; 3]) -> json::Node {
    json::Node {
        translation: Some(translation),
        ..Default::default()
    }
}

/// Column-major translation matrix.
pub fn translation_matrix(t: [f32; 3]) -> [f32; 16] {
    [
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, t[0], t[1], t[2], 1.0,
    ]
}
