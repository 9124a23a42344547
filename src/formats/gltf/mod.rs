//! glTF 2.0 characters in (docs/gltf.md, "Import"): `.glb`, `.gltf` with its `.bin` files,
//! and data URIs, read into a [`GltfAsset`] (the node hierarchy, skins, meshes, materials and
//! clips, in f64) and flattened into a [`Figure`]: one vertex list whose influences index one
//! palette of (node, inverse bind matrix) entries, skinned and rigid meshes alike.
//!
//! Pure CPU, like every reader here. The JSON schema and its index checks come from the
//! `gltf` crate; the GLB container, buffers and accessors are read here so that every byte
//! range is checked and every error names the file and the glTF object at fault.
//!
//! - `container.rs`: GLB chunks, buffers (BIN chunk, files, data URIs);
//! - `accessor.rs`: typed, bounds-checked accessor reads;
//! - `scene.rs`: nodes, skins, meshes and materials;
//! - `animation.rs`: clips and their interpolation (STEP, LINEAR, CUBICSPLINE);
//! - `figure.rs`: the flattened, drawable character, posing and the CPU skin;
//! - `texture.rs`: base-colour images, their sampling and decoding.

pub mod accessor;
pub mod animation;
pub mod container;
pub mod figure;
pub mod scene;
pub mod texture;

use std::path::{Path, PathBuf};

use glam::{DMat4, DQuat, DVec3};

use crate::formats::error::{FormatError, Warning};

pub use animation::{Channel, Clip, Interpolation, Property};
pub use figure::{Figure, PaletteEntry, Pose};
pub use scene::{GltfMaterial, GltfPrimitive, MeshInstance};
pub use texture::{Filter, Filters, GltfImage, Texels, TextureSampling, Wrap};

/// The extensions marionette reads. Any other in `extensionsRequired` is an error naming it
/// (unless it is [`LOOK_ONLY_EXTENSIONS`]); in `extensionsUsed` only, a one-line note.
pub const SUPPORTED_EXTENSIONS: &[&str] = &["KHR_texture_transform"];

/// Extensions that change only how a file looks (lights, material models, texture placement),
/// never its geometry or motion: even when required, the character is drawn without them, and
/// a note says which. `KHR_lights_punctual` is required by the shared CesiumMan file.
pub const LOOK_ONLY_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_clearcoat",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_materials_sheen",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_unlit",
    "KHR_materials_variants",
    "KHR_materials_volume",
];

/// The most influences a vertex keeps (`JOINTS_0`/`WEIGHTS_0` and `JOINTS_1`/`WEIGHTS_1`); a
/// file with more sets keeps the largest 8, renormalised, and says so.
pub const MAX_INFLUENCES: usize = 8;

/// A node's transform relative to its parent, as the file gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LocalTransform {
    /// `T * R * S`.
    Trs {
        translation: DVec3,
        rotation: DQuat,
        scale: DVec3,
    },
    /// A `matrix` (never animated: the spec forbids animating a matrix node).
    Matrix(DMat4),
}

impl LocalTransform {
    pub fn matrix(&self) -> DMat4 {
        match *self {
            LocalTransform::Trs {
                translation,
                rotation,
                scale,
            } => DMat4::from_scale_rotation_translation(scale, rotation, translation),
            LocalTransform::Matrix(m) => m,
        }
    }
}

/// One node of the hierarchy: the skeleton's joints are nodes, so their names, parents and
/// rest transforms are all here (the `bvh` retargeting reads them).
#[derive(Clone, Debug)]
pub struct GltfNode {
    /// The file's name, or `node N`.
    pub name: String,
    pub parent: Option<usize>,
    pub children: Vec<usize>,
    /// The static transform (the pose when no clip plays).
    pub rest: LocalTransform,
}

/// A skin: which nodes are its joints and the inverse bind matrix of each.
#[derive(Clone, Debug)]
pub struct GltfSkin {
    pub name: String,
    /// Node index of joint `j`.
    pub joints: Vec<usize>,
    /// `IBM_j`; the identity when the file has none (glTF 2.0, "Skins").
    pub inverse_bind: Vec<DMat4>,
    /// The `skeleton` hint; never used for the maths (joint matrices are global).
    pub skeleton: Option<usize>,
}

/// Everything read from one glTF file.
#[derive(Clone, Debug)]
pub struct GltfAsset {
    pub path: PathBuf,
    pub nodes: Vec<GltfNode>,
    /// Node indices, every parent before its children.
    pub order: Vec<usize>,
    pub skins: Vec<GltfSkin>,
    /// Every node of the scene that draws a mesh, in node order.
    pub meshes: Vec<MeshInstance>,
    pub materials: Vec<GltfMaterial>,
    /// Every image, still encoded (`texture::decode` decodes one).
    pub images: Vec<GltfImage>,
    pub clips: Vec<Clip>,
    /// What the file holds that is not drawn (morph targets, used extensions, lights), one
    /// line each.
    pub notes: Vec<String>,
    pub warnings: Vec<Warning>,
}

impl GltfAsset {
    /// Reads `path` (`.glb` or `.gltf`; buffers named by URI are read beside it).
    pub fn load(path: &Path) -> Result<GltfAsset, FormatError> {
        let bytes = std::fs::read(path)
            .map_err(|e| FormatError::whole_file(path, format!("cannot read the file: {e}")))?;
        GltfAsset::parse(&bytes, path)
    }

    /// Reads a glTF asset from bytes; `path` names it in errors and locates its buffers.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<GltfAsset, FormatError> {
        let (json, bin) = if container::is_glb(bytes) {
            let chunks = container::split_glb(bytes, path)?;
            (chunks.json, chunks.bin)
        } else {
            (bytes, None)
        };
        let mut root: gltf::json::Root = gltf::json::deserialize::from_slice(json)
            .map_err(|e| FormatError::whole_file(path, format!("expected glTF 2.0 JSON: {e}")))?;
        let mut notes = extension_notes(&root, path)?;
        // Noted above; the `gltf` crate's validation would refuse them as unsupported.
        root.extensions_required
            .retain(|name| !LOOK_ONLY_EXTENSIONS.contains(&name.as_str()));
        check_position_accessors(&root, path)?;
        let document = gltf::Document::from_json(root).map_err(|e| {
            FormatError::whole_file(path, format!("the glTF document is not valid: {e}"))
        })?;
        let buffers = document
            .buffers()
            .map(|buffer| {
                let source = match buffer.source() {
                    gltf::buffer::Source::Bin => container::BufferSource::Bin,
                    gltf::buffer::Source::Uri(uri) => container::BufferSource::Uri(uri),
                };
                container::buffer_bytes(source, buffer.length(), buffer.index(), bin, path)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let reading = scene::Reading {
            document: &document,
            buffers: &buffers,
            path,
        };
        let (nodes, order) = scene::read_nodes(&reading)?;
        let skins = scene::read_skins(&reading)?;
        let mut warnings = Vec::new();
        let meshes = scene::read_meshes(&reading, &nodes, &skins, &mut notes, &mut warnings)?;
        let materials = scene::read_materials(&reading);
        let images = texture::read_images(&document, &buffers, path);
        let clips = animation::read_clips(&reading, &mut notes)?;
        Ok(GltfAsset {
            path: path.to_path_buf(),
            nodes,
            order,
            skins,
            meshes,
            materials,
            images,
            clips,
            notes,
            warnings,
        })
    }

    /// The clip named `choice`, or with that index; the error lists the clips.
    pub fn clip_index(&self, choice: &str) -> Result<usize, FormatError> {
        if let Some(i) = self.clips.iter().position(|c| c.name == choice) {
            return Ok(i);
        }
        if let Ok(i) = choice.parse::<usize>()
            && i < self.clips.len()
        {
            return Ok(i);
        }
        let names: Vec<String> = self
            .clips
            .iter()
            .enumerate()
            .map(|(i, c)| format!("{i} {}", c.name))
            .collect();
        Err(FormatError::whole_file(
            &self.path,
            format!(
                "expected an animation name or index, found `{choice}`; the file has {}",
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ),
        ))
    }
}

/// Refuses a required extension marionette does not read; notes the only-used ones.
/// Every primitive's POSITION accessor exists. gltf-json 1.4's validation looks that accessor
/// up without a bounds check and panics on one past the end (found by `make fuzz`, the gltf
/// target), so it is checked before the document is validated.
fn check_position_accessors(root: &gltf::json::Root, path: &Path) -> Result<(), FormatError> {
    use gltf::json::mesh::Semantic;
    use gltf::json::validation::Checked;
    let accessors = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            if let Some(index) = primitive
                .attributes
                .get(&Checked::Valid(Semantic::Positions))
                && index.value() >= accessors
            {
                return Err(FormatError::whole_file(
                    path,
                    format!(
                        "POSITION of mesh {m} primitive {p}: expected an accessor below {accessors} (the file has {accessors}), found accessor {}",
                        index.value()
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn extension_notes(root: &gltf::json::Root, path: &Path) -> Result<Vec<String>, FormatError> {
    let known = |name: &String| {
        SUPPORTED_EXTENSIONS.contains(&name.as_str())
            || LOOK_ONLY_EXTENSIONS.contains(&name.as_str())
    };
    if let Some(name) = root.extensions_required.iter().find(|name| !known(name)) {
        return Err(FormatError::whole_file(
            path,
            format!(
                "the file requires the extension {name} (extensionsRequired), which marionette does not support"
            ),
        ));
    }
    Ok(root
        .extensions_used
        .iter()
        .filter(|name| !SUPPORTED_EXTENSIONS.contains(&name.as_str()))
        .map(|name| {
            let required = root.extensions_required.contains(name);
            format!(
                "extension {name} is {} by the file but ignored (it changes only the look)",
                if required { "required" } else { "used" }
            )
        })
        .collect())
}
