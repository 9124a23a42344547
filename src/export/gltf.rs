//! The character as one glTF 2.0 asset (docs/gltf.md): the mesh with POSITION, NORMAL,
//! JOINTS_0 and WEIGHTS_0, one skin over the rig's joint hierarchy, and one animation sampled
//! at the output rate. The JSON is built from `gltf-json`'s schema types; the binary buffer
//! holds every array, each buffer view 4-byte aligned.

use std::path::{Path, PathBuf};

use glam::{DMat4, DQuat, DVec3};
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;

use crate::character::Character;
use crate::render::scene::BASE_COLOR;
use crate::skin::Influences;

use super::error::{ExportError, ExportResult};
use super::glb::glb_bytes;
use super::joints::JointHierarchy;

/// The two forms of a glTF asset, chosen by the output's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GltfFormat {
    /// `.glb`: one binary file, the JSON and the buffer in two chunks.
    Binary,
    /// `.gltf`: the JSON, with the buffer in a `.bin` file beside it.
    Json,
}

impl GltfFormat {
    /// The format `path`'s extension names (case-insensitive), or an error saying what was
    /// expected.
    pub fn of(path: &Path) -> ExportResult<GltfFormat> {
        let extension = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match extension.as_deref() {
            Some("glb") => Ok(GltfFormat::Binary),
            Some("gltf") => Ok(GltfFormat::Json),
            _ => Err(ExportError::Extension {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// What was written, for the command's summary.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfSummary {
    pub joints: usize,
    pub vertices: usize,
    pub triangles: usize,
    pub keyframes: usize,
    /// Seconds from the first keyframe to the last.
    pub duration: f64,
    /// The files written, the `.gltf` or `.glb` last.
    pub files: Vec<PathBuf>,
}

/// A glTF document and the bytes of its one buffer.
pub struct GltfAsset {
    pub root: json::Root,
    pub buffer: Vec<u8>,
    pub summary: GltfSummary,
}

/// Writes `character` to `path` as `.glb`, or as `.gltf` plus `.bin` (docs/gltf.md); every
/// file atomically, the `.bin` before the `.gltf` that names it.
pub fn write_gltf(character: &Character, path: &Path) -> ExportResult<GltfSummary> {
    write_asset(path, |uri| Ok(build_asset(character, uri)))
}

/// Writes the asset `build` makes (given the `.bin`'s URI for a `.gltf`, `None` for a `.glb`)
/// to `path`, as [`write_gltf`] does.
pub(super) fn write_asset(
    path: &Path,
    build: impl FnOnce(Option<String>) -> ExportResult<GltfAsset>,
) -> ExportResult<GltfSummary> {
    let format = GltfFormat::of(path)?;
    let encode = |message: String| ExportError::Encode {
        path: path.to_path_buf(),
        message,
    };
    match format {
        GltfFormat::Binary => {
            let mut asset = build(None)?;
            let json = asset.root.to_vec().map_err(|e| encode(e.to_string()))?;
            let bytes = glb_bytes(&json, &asset.buffer).ok_or_else(|| {
                encode("the asset is larger than the 4 GiB a .glb can hold; write .gltf".into())
            })?;
            write_atomic(path, &bytes)?;
            asset.summary.files = vec![path.to_path_buf()];
            Ok(asset.summary)
        }
        GltfFormat::Json => {
            let bin = path.with_extension("bin");
            let bin_name = bin
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let mut asset = build(Some(uri_escape(&bin_name)))?;
            let json = asset
                .root
                .to_vec_pretty()
                .map_err(|e| encode(e.to_string()))?;
            write_atomic(&bin, &asset.buffer)?;
            write_atomic(path, &json)?;
            asset.summary.files = vec![bin, path.to_path_buf()];
            Ok(asset.summary)
        }
    }
}

/// Writes `bytes` to `path` through the one atomic-write helper every command uses.
fn write_atomic(path: &Path, bytes: &[u8]) -> ExportResult<()> {
    crate::files::write_atomic(path, bytes).map_err(|source| ExportError::Output {
        path: path.to_path_buf(),
        source,
    })
}

/// The document and buffer of `character`; `buffer_uri` names the external `.bin` (`None`
/// for a `.glb`, whose buffer is its binary chunk).
pub fn build_asset(character: &Character, buffer_uri: Option<String>) -> GltfAsset {
    let joints = JointHierarchy::new(&character.rig);
    let mut doc = Document::default();

    // Joint nodes first, in bone order, so node k is rig bone k and JOINTS_0 holds bone indices.
    for k in 0..joints.len() {
        let children: Vec<json::Index<json::Node>> = joints.children[k]
            .iter()
            .map(|&c| json::Index::new(c as u32))
            .collect();
        doc.root.push(json::Node {
            name: Some(joints.names[k].clone()),
            translation: Some(joints.translations[k].as_vec3().to_array()),
            children: (!children.is_empty()).then_some(children),
            ..Default::default()
        });
    }

    let mesh = doc.mesh(character, joints.len());
    let root = json::Index::new(0);
    let skin = doc.skin(
        "rig",
        &joints.inverse_bind,
        (0..joints.len() as u32).map(json::Index::new).collect(),
        root,
    );
    doc.skinned_scene(mesh_name(character), mesh, skin, root);

    let keyframes = doc.animation(character, &joints);

    let triangles = character.obj.indices.len() / 3;
    let vertices = character.obj.vertices.len();
    let duration = (keyframes.max(1) - 1) as f64 / character.timing.fps;
    let (root, buffer) = doc.finish(buffer_uri);
    GltfAsset {
        root,
        buffer,
        summary: GltfSummary {
            joints: joints.len(),
            vertices,
            triangles,
            keyframes,
            duration,
            files: Vec::new(),
        },
    }
}

/// The document being built and its one buffer.
#[derive(Default)]
pub(super) struct Document {
    pub(super) root: json::Root,
    pub(super) buffer: Vec<u8>,
}

impl Document {
    /// The finished document, naming marionette as its generator, and its buffer (`uri`: the
    /// `.bin` of a `.gltf`, `None` for a `.glb`'s binary chunk).
    pub(super) fn finish(self, uri: Option<String>) -> (json::Root, Vec<u8>) {
        let Document { mut root, buffer } = self;
        root.asset = json::Asset {
            copyright: None,
            extensions: None,
            extras: Default::default(),
            generator: Some(format!("marionette {}", env!("CARGO_PKG_VERSION"))),
            min_version: None,
            version: "2.0".to_string(),
        };
        root.buffers.push(json::Buffer {
            byte_length: USize64(buffer.len() as u64),
            name: None,
            uri,
            extensions: None,
            extras: Default::default(),
        });
        (root, buffer)
    }

    /// A skin over `joints`, joint k bound by `inverse_bind[k]`, with `skeleton` as its root.
    pub(super) fn skin(
        &mut self,
        name: &str,
        inverse_bind: &[DMat4],
        joints: Vec<json::Index<json::Node>>,
        skeleton: json::Index<json::Node>,
    ) -> json::Index<json::Skin> {
        let matrices: Vec<f32> = inverse_bind
            .iter()
            .flat_map(|m| m.as_mat4().to_cols_array())
            .collect();
        let view = self.view(&f32_bytes(&matrices), None);
        let ibm = self.accessor(
            view,
            inverse_bind.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Mat4,
            None,
        );
        self.root.push(json::Skin {
            extensions: None,
            extras: Default::default(),
            inverse_bind_matrices: Some(ibm),
            joints,
            name: Some(name.to_string()),
            skeleton: Some(skeleton),
        })
    }

    /// The node `name` drawing `mesh` with `skin`, and the default scene of `skeleton` and it.
    /// The mesh node is a scene root with no transform of its own: glTF ignores a skinned mesh
    /// node's transform, so leaving it out keeps every reader in agreement.
    pub(super) fn skinned_scene(
        &mut self,
        name: String,
        mesh: json::Index<json::Mesh>,
        skin: json::Index<json::Skin>,
        skeleton: json::Index<json::Node>,
    ) {
        let mesh_node = self.root.push(json::Node {
            name: Some(name),
            mesh: Some(mesh),
            skin: Some(skin),
            ..Default::default()
        });
        let scene = self.root.push(json::Scene {
            extensions: None,
            extras: Default::default(),
            name: Some("marionette".to_string()),
            nodes: vec![skeleton, mesh_node],
        });
        self.root.scene = Some(scene);
    }

    /// Appends `bytes` as a buffer view starting on a 4-byte boundary (every component type's
    /// alignment, glTF 2.0 §3.6.2.4).
    pub(super) fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        self.buffer.resize(self.buffer.len().div_ceil(4) * 4, 0);
        let offset = self.buffer.len();
        self.buffer.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    /// An accessor over a whole, tightly packed view; `bounds` are its min and max.
    pub(super) fn accessor(
        &mut self,
        view: json::Index<json::buffer::View>,
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> json::Index<json::Accessor> {
        let (min, max) = match bounds {
            Some((min, max)) => (Some(json::Value::from(min)), Some(json::Value::from(max))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(count as u64),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// A float accessor of `width`-component elements, with min and max when `bounded`.
    pub(super) fn floats(
        &mut self,
        values: &[f32],
        width: usize,
        type_: json::accessor::Type,
        target: Option<json::buffer::Target>,
        bounded: bool,
    ) -> json::Index<json::Accessor> {
        let view = self.view(&f32_bytes(values), target);
        let bounds = bounded.then(|| component_bounds(values, width));
        self.accessor(
            view,
            values.len() / width,
            json::accessor::ComponentType::F32,
            type_,
            bounds,
        )
    }

    /// The one mesh: the GPU's vertices (distinct position/normal pairs) and triangles, and
    /// the 4 influences per vertex the GPU blends (docs/gltf.md).
    fn mesh(&mut self, character: &Character, joint_count: usize) -> json::Index<json::Mesh> {
        use json::accessor::{ComponentType, Type};
        use json::buffer::Target;
        use json::mesh::Semantic;

        let attributes = || character.vertex_attributes();
        let positions: Vec<f32> = attributes().flat_map(|(p, _)| p.to_array()).collect();
        let normals: Vec<f32> = attributes().flat_map(|(_, n)| n.to_array()).collect();
        let weights: Vec<f32> = character
            .influences
            .iter()
            .flat_map(|inf| unit_sum_f32(inf.weights))
            .collect();
        let position = self.floats(&positions, 3, Type::Vec3, Some(Target::ArrayBuffer), true);
        let normal = self.floats(&normals, 3, Type::Vec3, Some(Target::ArrayBuffer), false);
        let weight = self.floats(&weights, 4, Type::Vec4, Some(Target::ArrayBuffer), false);

        let (joint_bytes, joint_type) = joint_indices(&character.influences, joint_count);
        let joints_view = self.view(&joint_bytes, Some(Target::ArrayBuffer));
        let joints = self.accessor(
            joints_view,
            character.influences.len(),
            joint_type,
            Type::Vec4,
            None,
        );

        let triangles = &character.obj.indices;
        let index_bytes: Vec<u8> = triangles.iter().flat_map(|i| i.to_le_bytes()).collect();
        let indices_view = self.view(&index_bytes, Some(Target::ElementArrayBuffer));
        let indices = self.accessor(
            indices_view,
            triangles.len(),
            ComponentType::U32,
            Type::Scalar,
            None,
        );

        // marionette shades an OBJ character in its clay albedo; the material carries it, so a
        // reader (and `render --gltf`) shows the colour `render` draws instead of its default
        // white.
        let material = self.material("marionette clay", BASE_COLOR.extend(1.0).to_array());
        let attributes = [
            (Semantic::Positions, position),
            (Semantic::Normals, normal),
            (Semantic::Joints(0), joints),
            (Semantic::Weights(0), weight),
        ]
        .into_iter()
        .map(|(semantic, accessor)| (Valid(semantic), accessor))
        .collect();
        self.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some(mesh_name(character)),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        })
    }

    /// A matte material of base colour `rgba` (linear): not metallic, fully rough, the diffuse
    /// surface marionette shades.
    pub(super) fn material(&mut self, name: &str, rgba: [f32; 4]) -> json::Index<json::Material> {
        self.root.push(json::Material {
            name: Some(name.to_string()),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(rgba),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(1.0),
                ..Default::default()
            },
            ..Default::default()
        })
    }

    /// The clip sampled at the output frames, LINEAR: a rotation channel per joint and a
    /// translation channel for the root (eq. (19) and (11)). Returns the keyframe count.
    fn animation(&mut self, character: &Character, joints: &JointHierarchy) -> usize {
        use json::accessor::Type;
        use json::animation::{Interpolation, Property};

        let n = joints.len();
        let frames = character.frame_count();
        let mut times = Vec::with_capacity(frames);
        let mut rotations = vec![Vec::with_capacity(frames * 4); n];
        let mut root_translations = Vec::with_capacity(frames * 3);
        let mut local = character.motion.new_local_pose();
        let mut frame_rotations = Vec::with_capacity(n);
        let mut previous: Vec<DQuat> = vec![DQuat::IDENTITY; n];
        for i in 0..frames {
            character.motion.sample(i, &character.timing, &mut local);
            joints.local_rotations(&local, &mut frame_rotations);
            for (k, q) in frame_rotations.iter().enumerate() {
                // q and -q are the same rotation; keeping neighbours in one hemisphere makes
                // the reader's slerp take the short way, as marionette's own does.
                let q = if i > 0 && q.dot(previous[k]) < 0.0 {
                    -*q
                } else {
                    *q
                };
                previous[k] = q;
                rotations[k].extend(q.as_quat().to_array());
            }
            let root: DVec3 = JointHierarchy::root_translation(&character.root, &local);
            root_translations.extend(root.as_vec3().to_array());
            times.push((i as f64 / character.timing.fps) as f32);
        }

        let input = self.floats(&times, 1, Type::Scalar, None, true);
        let mut clip = ClipJson::default();
        let mut channel = |doc: &mut Document, node: usize, property, values: &[f32], type_| {
            let width = if property == Property::Rotation { 4 } else { 3 };
            let output = doc.floats(values, width, type_, None, false);
            clip.channel(node, property, input, output, Interpolation::Linear);
        };
        channel(
            self,
            0,
            Property::Translation,
            &root_translations,
            Type::Vec3,
        );
        for (k, values) in rotations.iter().enumerate() {
            channel(self, k, Property::Rotation, values, Type::Vec4);
        }
        clip.finish(self, clip_name(character));
        frames
    }
}

/// An animation's channels as they are written, each with its own sampler.
#[derive(Default)]
pub(super) struct ClipJson {
    channels: Vec<json::animation::Channel>,
    samplers: Vec<json::animation::Sampler>,
}

impl ClipJson {
    /// A channel setting `node`'s `path` from the keys `input` (times) and `output` (values).
    pub(super) fn channel(
        &mut self,
        node: usize,
        path: json::animation::Property,
        input: json::Index<json::Accessor>,
        output: json::Index<json::Accessor>,
        interpolation: json::animation::Interpolation,
    ) {
        self.channels.push(json::animation::Channel {
            sampler: json::Index::new(self.samplers.len() as u32),
            target: json::animation::Target {
                extensions: None,
                extras: Default::default(),
                node: json::Index::new(node as u32),
                path: Valid(path),
            },
            extensions: None,
            extras: Default::default(),
        });
        self.samplers.push(json::animation::Sampler {
            extensions: None,
            extras: Default::default(),
            input,
            interpolation: Valid(interpolation),
            output,
        });
    }

    /// The animation `name` of these channels, added to `doc`.
    pub(super) fn finish(self, doc: &mut Document, name: String) {
        doc.root.push(json::Animation {
            extensions: None,
            extras: Default::default(),
            channels: self.channels,
            name: Some(name),
            samplers: self.samplers,
        });
    }
}

/// The mesh's name: its OBJ file's stem.
fn mesh_name(character: &Character) -> String {
    stem(&character.obj.path, "mesh")
}

/// The animation's name: the AMC file's stem (`02_01`).
fn clip_name(character: &Character) -> String {
    stem(&character.motion.path, "clip")
}

pub(super) fn stem(path: &Path, fallback: &str) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| fallback.to_string())
}

/// JOINTS_0's bytes and component type: u8 while every joint index fits (at most 256 joints),
/// u16 beyond (docs/gltf.md).
fn joint_indices(
    influences: &[Influences],
    joint_count: usize,
) -> (Vec<u8>, json::accessor::ComponentType) {
    if joint_count <= 256 {
        let bytes = influences
            .iter()
            .flat_map(|inf| inf.bones.map(|b| b as u8))
            .collect();
        (bytes, json::accessor::ComponentType::U8)
    } else {
        let bytes = influences
            .iter()
            .flat_map(|inf| inf.bones)
            .flat_map(u16::to_le_bytes)
            .collect();
        (bytes, json::accessor::ComponentType::U16)
    }
}

/// Little-endian bytes of `values` (glTF buffers are little-endian, §3.6.2.1).
pub(super) fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Per component the min and max over elements of `width` components: exactly the stored
/// f32 values, as the validator compares them.
fn component_bounds(values: &[f32], width: usize) -> (Vec<f32>, Vec<f32>) {
    let mut min = vec![f32::INFINITY; width];
    let mut max = vec![f32::NEG_INFINITY; width];
    for element in values.chunks_exact(width) {
        for (c, &v) in element.iter().enumerate() {
            min[c] = min[c].min(v);
            max[c] = max[c].max(v);
        }
    }
    (min, max)
}

/// The weights in f32 with the rounding put back into the largest one, so their f32 sum is 1
/// as the GPU's f64 sum is (readers check it, glTF 2.0 §3.7.3.3).
fn unit_sum_f32(weights: [f64; 4]) -> [f32; 4] {
    let mut w = weights.map(|x| x as f32);
    put_rounding_in_largest(&mut w);
    w
}

/// Replaces the largest of `w` by 1 minus the f32 sum of the others (the first of equal ones),
/// so the f32 weights sum to 1 (`unit_sum_f32`, for any number of weights).
pub(super) fn put_rounding_in_largest(w: &mut [f32]) {
    let largest = (0..w.len())
        .max_by(|&a, &b| w[a].total_cmp(&w[b]).then(b.cmp(&a)))
        .unwrap_or(0);
    let others: f32 = (0..w.len()).filter(|&i| i != largest).map(|i| w[i]).sum();
    if let Some(l) = w.get_mut(largest) {
        *l = 1.0 - others;
    }
}

/// `name` as a relative URI: unreserved characters as they are, every other byte
/// percent-encoded (RFC 3986 §2.1), so a file name with spaces still resolves.
fn uri_escape(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for byte in name.bytes() {
        if byte.is_ascii_alphanumeric() || matches!(byte, b'-' | b'.' | b'_' | b'~') {
            out.push(byte as char);
        } else {
            out.push_str(&format!("%{byte:02X}"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use gltf_json::accessor::ComponentType;

    use super::{GltfFormat, component_bounds, joint_indices, unit_sum_f32, uri_escape};
    use crate::skin::Influences;

    #[test]
    fn joints_are_bytes_up_to_256_bones_and_u16_beyond() {
        let influences = [Influences {
            bones: [255, 1, 0, 0],
            weights: [0.5, 0.5, 0.0, 0.0],
        }];
        let (bytes, kind) = joint_indices(&influences, 256);
        assert_eq!((bytes, kind), (vec![255, 1, 0, 0], ComponentType::U8));
        let wide = [Influences {
            bones: [300, 1, 0, 0],
            weights: [0.5, 0.5, 0.0, 0.0],
        }];
        let (bytes, kind) = joint_indices(&wide, 301);
        // 300 = 0x012C, little-endian.
        assert_eq!(
            (bytes, kind),
            (vec![0x2C, 0x01, 1, 0, 0, 0, 0, 0], ComponentType::U16)
        );
    }

    #[test]
    fn the_extension_chooses_the_format() {
        assert_eq!(
            GltfFormat::of(Path::new("a/b.glb")).ok(),
            Some(GltfFormat::Binary)
        );
        assert_eq!(
            GltfFormat::of(Path::new("b.GLTF")).ok(),
            Some(GltfFormat::Json)
        );
        let error = GltfFormat::of(Path::new("b.obj")).unwrap_err().to_string();
        assert!(error.contains("b.obj") && error.contains(".glb"), "{error}");
    }

    #[test]
    fn weights_sum_to_one_in_f32() {
        // The largest weight is last: it becomes 1 minus the f32 sum of the others, a
        // subtraction that is exact for a sum in [0.5, 2] (Sterbenz), so the sum is exactly 1.
        let w = unit_sum_f32([0.1, 0.2, 0.3, 0.4]);
        assert_eq!(w.iter().sum::<f32>(), 1.0);
        let first = unit_sum_f32([0.4, 0.3, 0.2, 0.1]);
        assert!((first.iter().sum::<f32>() - 1.0).abs() <= f32::EPSILON);
        assert_eq!(w[0], 0.1f32);
        assert!((w[3] - 0.4).abs() < 1e-7);
        assert_eq!(unit_sum_f32([1.0, 0.0, 0.0, 0.0]), [1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn bounds_are_taken_per_component() {
        let (min, max) = component_bounds(&[1.0, -2.0, 3.0, 0.5, 4.0, -1.0], 3);
        assert_eq!(min, vec![0.5, -2.0, -1.0]);
        assert_eq!(max, vec![1.0, 4.0, 3.0]);
    }

    #[test]
    fn uris_escape_everything_but_unreserved_characters() {
        assert_eq!(uri_escape("my walk #2.bin"), "my%20walk%20%232.bin");
        assert_eq!(uri_escape("a-b_c~d.bin"), "a-b_c~d.bin");
    }
}
