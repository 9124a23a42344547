//! A glTF character ready for the GPU (docs/gltf.md, "Import"): the file read into a
//! [`GltfAsset`] and flattened into a [`Figure`], the clip chosen, and the figure packed as the
//! [`SkinnedMesh`] every palette strategy draws.
//!
//! The GPU's vertex keeps up to 8 influences: a figure with a vertex of more than 4 is packed
//! with a second set (`SkinnedMesh::second`), which `ubo-dynamic`, `ssbo-dynamic` and
//! `compute-skin` blend; the other paths keep each vertex's 4 largest, renormalised (the rule
//! of `skin::influences`, docs/math.md §8), and [`GltfCharacter::influence_note`] says so. The
//! CPU reference ([`Figure::skin_cpu`]) uses every influence. Each vertex takes its material's
//! `baseColorFactor` as its albedo, multiplied in the fragment shader by the character's
//! base-colour texture where its material samples it (one texture per character:
//! `base_color_texture`).

use std::path::Path;
use std::time::Instant;

use ash::vk;
use glam::{DMat4, Mat4};

use crate::gpu::Context;
use crate::gpu::palette::UploadStrategy;
use crate::rig::plant::Feet;
use crate::rig::{Motion, RootMotion, Skeleton, Timing};

use crate::formats::gltf::scene::JointWeights;
use crate::formats::gltf::texture::decode;
use crate::formats::gltf::{Figure, GltfAsset, GltfMaterial, MAX_INFLUENCES, Pose};

use super::error::{RenderError, RenderResult};
use super::gltf_driven::{CaptureDrive, capture_palette};
use super::layout::MAX_BONES;
use super::skinned::{MeshTexture, SecondInfluences, SkinVertex, SkinnedMesh, UploadOptions};
use super::upload::UploadPath;

/// Influences the GPU vertex holds in its first set (all of them on the 4-influence paths).
const GPU_INFLUENCES: usize = 4;

/// The highest output frame rate a clip is sampled at.
const MAX_FPS: f64 = 1000.0;

pub struct GltfCharacter {
    pub asset: GltfAsset,
    pub figure: Figure,
    /// The played clip (`--animation`), `None` when the file has none (the rest pose).
    pub clip: Option<usize>,
    /// Output frames per second.
    pub fps: f64,
    pub mesh: SkinnedMesh,
    /// Vertices with more than 4 influences, which the 4-influence paths drop weight from.
    pub truncated_vertices: usize,
    /// The selected output frames `first..end` (`--frames A..B`, in output frames).
    pub frames: (usize, usize),
    /// Seconds the drawn base-colour texture took to decode (PNG or JPEG to RGBA8), `None`
    /// without one.
    pub texture_decode_seconds: Option<f64>,
    /// A capture of another skeleton driving the skin in place of the file's clips
    /// ([`GltfCharacter::drive_with`]); `clip` is then `None`.
    pub capture: Option<Box<CaptureDrive>>,
}

impl GltfCharacter {
    /// Reads `path`, picks the clip `animation` (a name or an index; the first by default) and
    /// decodes the base-colour texture the shaded view draws (`render`, `view`).
    pub fn load(path: &Path, animation: Option<&str>, fps: f64) -> RenderResult<GltfCharacter> {
        let mut character = GltfCharacter::load_untextured(path, animation, fps)?;
        character.texture_decode_seconds =
            base_color_texture(&mut character.asset, &character.figure, &mut character.mesh);
        Ok(character)
    }

    /// [`GltfCharacter::load`] without decoding any image: for the commands that read the
    /// geometry and never the colour (`skin`, `pose`); every vertex draws its factor.
    pub fn load_untextured(
        path: &Path,
        animation: Option<&str>,
        fps: f64,
    ) -> RenderResult<GltfCharacter> {
        if !(fps.is_finite() && fps > 0.0 && fps <= MAX_FPS) {
            return Err(RenderError::Input(format!(
                "--fps {fps}: expected an output frame rate above 0 and at most {MAX_FPS}"
            )));
        }
        let asset = GltfAsset::load(path)?;
        let clip = match animation {
            Some(choice) => Some(asset.clip_index(choice)?),
            None => (!asset.clips.is_empty()).then_some(0),
        };
        let figure = Figure::from_asset(&asset);
        if figure.triangles.is_empty() {
            return Err(RenderError::Input(format!(
                "{}: the scene draws no triangles",
                path.display()
            )));
        }
        if figure.palette.len() > u16::MAX as usize + 1 {
            return Err(RenderError::Input(format!(
                "{}: {} palette entries; the GPU's joint indices are 16-bit (at most 65536)",
                path.display(),
                figure.palette.len()
            )));
        }
        let (mesh, truncated_vertices) = gpu_mesh(&asset, &figure);
        let mut character = GltfCharacter {
            asset,
            figure,
            clip,
            fps,
            mesh,
            truncated_vertices,
            frames: (0, 0),
            texture_decode_seconds: None,
            capture: None,
        };
        character.frames = (0, character.clip_frames());
        Ok(character)
    }

    /// Drives the skin by `motion` of `skeleton` at the output rate (`source_fps` the
    /// capture's), the correspondence inferred or read from `map` (its text and path, the
    /// `--joint-map` format; docs/gltf.md, "Driven by a capture"), the feet planted or free
    /// (docs/math.md §11.5). The file's clips no longer play, and every output frame of the
    /// motion is selected.
    pub fn drive_with(
        &mut self,
        skeleton: &Skeleton,
        motion: Motion,
        map: Option<(&str, &Path)>,
        root_motion: RootMotion,
        source_fps: f64,
        feet: Feet,
    ) -> RenderResult<()> {
        let timing = Timing::new(source_fps, self.fps)?;
        let capture = CaptureDrive::new(
            &self.asset,
            skeleton,
            motion,
            map,
            root_motion,
            timing,
            feet,
        )?;
        self.clip = None;
        self.capture = Some(Box::new(capture));
        self.frames = (0, self.clip_frames());
        Ok(())
    }

    /// Draws every vertex in `colors` (a weight view's, one per figure vertex) instead of its
    /// material: the base-colour texture is dropped too, so the view's colours are not
    /// multiplied by the texels.
    pub fn show_view_colors(&mut self, colors: Vec<[u8; 4]>) {
        self.mesh.colors = colors;
        self.mesh.texture = None;
        self.mesh.uvs.clear();
    }

    /// `-v`'s line on the base-colour texture: its decoding (PNG or JPEG to RGBA8, on the CPU)
    /// and its upload (`upload_seconds`: staging, copy, mip chain blitted on the GPU, waited
    /// for; `SkinnedRenderer::texture_upload_seconds`), timed separately.
    pub fn texture_timing(&self, upload_seconds: f64, levels: u32) -> String {
        match (&self.mesh.texture, self.texture_decode_seconds) {
            (Some(texture), Some(decode)) => format!(
                "texture: {} ({}x{}): decoded in {:.1} ms, uploaded with {levels} mip levels in {:.1} ms",
                texture.name,
                texture.texels.width,
                texture.texels.height,
                decode * 1e3,
                upload_seconds * 1e3
            ),
            _ => format!(
                "texture: none drawn (a 1x1 white texture, uploaded in {:.1} ms)",
                upload_seconds * 1e3
            ),
        }
    }

    /// Every output frame of the clip (or the capture) at `fps` (one, the rest pose, without
    /// either).
    pub fn clip_frames(&self) -> usize {
        if let Some(capture) = &self.capture {
            return capture.frames();
        }
        self.clip
            .map_or(1, |c| self.asset.clips[c].frame_count(self.fps))
    }

    /// The clip time of output frame `i` of the whole clip (or seconds into the capture).
    pub fn clip_time(&self, i: usize) -> f64 {
        if self.capture.is_some() {
            return i as f64 / self.fps;
        }
        self.clip
            .map_or(0.0, |c| self.asset.clips[c].frame_time(i, self.fps))
    }

    /// Keeps output frames `start..end` of the clip (either end open); an empty or
    /// out-of-clip range is an error naming the clip's frame count.
    pub fn select_frames(&mut self, start: Option<u64>, end: Option<u64>) -> RenderResult<()> {
        let all = self.clip_frames();
        let first = start.unwrap_or(0) as usize;
        let last = end.map_or(all, |e| (e as usize).min(all));
        if first >= last {
            return Err(RenderError::Input(format!(
                "{}: --frames selects no output frame (the clip has {all} at {} fps: 0..{all})",
                self.asset.path.display(),
                self.fps
            )));
        }
        self.frames = (first, last);
        Ok(())
    }

    /// The selected output frames.
    pub fn frame_count(&self) -> usize {
        self.frames.1 - self.frames.0
    }

    /// The clip time of selected frame `i` (output frame `first + i`), from the frame index.
    pub fn frame_time(&self, i: usize) -> f64 {
        self.clip_time(self.frames.0 + i)
    }

    /// The clip's (or the capture's) length in seconds (0 without either).
    pub fn duration(&self) -> f64 {
        if let Some(capture) = &self.capture {
            return capture.duration();
        }
        self.clip.map_or(0.0, |c| self.asset.clips[c].duration())
    }

    /// The clip time of `--time seconds`, counted from the clip's start (`skin` and `pose`); a
    /// time outside the clip is an error naming its length.
    pub fn time_in_clip(&self, seconds: f64) -> RenderResult<f64> {
        let duration = self.duration();
        if !seconds.is_finite() || seconds < 0.0 || seconds > duration + 1e-9 {
            return Err(RenderError::Input(format!(
                "{}: --time {seconds} is outside the clip (0 to {duration:.3} s)",
                self.asset.path.display()
            )));
        }
        Ok(self.clip.map_or(0.0, |c| self.asset.clips[c].start) + seconds)
    }

    /// The one-line note that `upload` blends fewer influences than some vertices have, if it
    /// does: the 4-influence paths take the 4 largest, renormalised.
    pub fn influence_note(&self, upload: &UploadOptions) -> Option<String> {
        (self.truncated_vertices > 0 && upload.influences() < self.figure.max_influences()).then(
            || {
                format!(
                    "{} vertices have more than {} influences (up to {}); {} blends their largest {}, renormalised (ubo-dynamic, ssbo-dynamic and compute-skin keep 8)",
                    self.truncated_vertices,
                    upload.influences(),
                    self.figure.max_influences(),
                    upload.upload,
                    upload.influences()
                )
            },
        )
    }

    /// The palette at clip time `t` (f64, the CPU reference's).
    pub fn palette_at(&self, t: f64, pose: &mut Pose, palette: &mut [DMat4]) {
        if let Some(capture) = &self.capture {
            return capture_palette(&self.asset, &self.figure, capture, t, pose, palette);
        }
        self.asset.pose_at(self.clip, t, pose);
        self.figure.palette(pose, palette);
    }

    /// The same in f32 for the GPU.
    pub fn palette_f32_at(&self, t: f64, pose: &mut Pose, palette: &mut [Mat4]) {
        let mut wide = vec![DMat4::IDENTITY; palette.len()];
        self.palette_at(t, pose, &mut wide);
        for (out, m) in palette.iter_mut().zip(&wide) {
            *out = m.as_mat4();
        }
    }
}

/// The way a palette of `bones` entries reaches the GPU: `upload`, unless it reads the palette
/// from a uniform block that cannot hold it (more than `MAX_BONES` entries, or more bytes than
/// the device's `maxUniformBufferRange`: 1024 mat4 on lavapipe's 64 KiB); then `ssbo-dynamic`,
/// the same ring read as a storage buffer, which has no such limit. The note says so.
pub fn upload_for(ctx: &Context, bones: usize, upload: UploadPath) -> (UploadPath, Option<String>) {
    let UploadPath::Palette(strategy) = upload else {
        return (upload, None);
    };
    let props = strategy.properties();
    let uniform = matches!(
        props.descriptor,
        vk::DescriptorType::UNIFORM_BUFFER | vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC
    );
    let bytes = bones * props.encoding.entry_bytes();
    let range = ctx.limits().max_uniform_buffer_range as usize;
    if !uniform || (bones <= MAX_BONES && bytes <= range) {
        return (upload, None);
    }
    let fallback = UploadPath::Palette(UploadStrategy::SsboDynamic);
    let note = format!(
        "{bones} joints do not fit {}'s uniform block (at most {} mat4 here: MAX_BONES {MAX_BONES}, maxUniformBufferRange {range} bytes); using {fallback}, a storage buffer",
        props.name,
        MAX_BONES.min(range / props.encoding.entry_bytes()),
    );
    (fallback, Some(note))
}

/// The 4 largest influences of `w` (already sorted, largest first), renormalised.
pub fn top4(w: &JointWeights) -> ([u16; 4], [f32; 4]) {
    let kept = w.count.min(GPU_INFLUENCES);
    let sum: f64 = w.weights[..kept].iter().sum();
    let mut joints = [0u16; 4];
    let mut weights = [0f32; 4];
    for k in 0..kept {
        joints[k] = w.joints[k] as u16;
        weights[k] = (w.weights[k] / sum) as f32;
    }
    (joints, weights)
}

/// Up to 8 influences of `w` (sorted, largest first, summing to 1) in two sets of 4, as they
/// are; unused slots joint 0, weight 0.
pub fn eight_influences(w: &JointWeights) -> (([u16; 4], [f32; 4]), SecondInfluences) {
    let mut joints = [0u16; MAX_INFLUENCES];
    let mut weights = [0f32; MAX_INFLUENCES];
    for k in 0..w.count.min(MAX_INFLUENCES) {
        joints[k] = w.joints[k] as u16;
        weights[k] = w.weights[k] as f32;
    }
    let first = (
        [joints[0], joints[1], joints[2], joints[3]],
        [weights[0], weights[1], weights[2], weights[3]],
    );
    let second = SecondInfluences {
        weights: [weights[4], weights[5], weights[6], weights[7]],
        joints: [joints[4], joints[5], joints[6], joints[7]],
    };
    (first, second)
}

fn gpu_mesh(asset: &GltfAsset, figure: &Figure) -> (SkinnedMesh, usize) {
    let mut mesh = SkinnedMesh {
        bone_count: figure.palette.len(),
        // glTF meshes are often open or single pieces of clothing: draw both faces.
        cull_back_faces: false,
        indices: figure.triangles.iter().flatten().copied().collect(),
        ..Default::default()
    };
    let truncated = figure
        .influences
        .iter()
        .filter(|w| w.count > GPU_INFLUENCES)
        .count();
    // With a vertex of more than 4 influences every vertex gets a second set, and its first
    // set holds its 4 largest as they are (all 8 sum to 1); else the first set alone, top4.
    let eight = truncated > 0;
    for ((p, n), w) in figure
        .positions
        .iter()
        .zip(&figure.normals)
        .zip(&figure.influences)
    {
        let (joints, weights) = if eight {
            let (first, second) = eight_influences(w);
            mesh.second.push(second);
            first
        } else {
            top4(w)
        };
        mesh.vertices.push(SkinVertex {
            position: p.as_vec3().to_array(),
            normal: n.as_vec3().to_array(),
            weights,
        });
        mesh.joints.push(joints);
    }
    // Per-vertex albedo: the material's baseColorFactor (linear RGBA8).
    let mut colors = vec![[255u8; 4]; figure.positions.len()];
    for part in &figure.parts {
        let color = part
            .material
            .and_then(|m| asset.materials.get(m))
            .map_or([1.0; 4], |m| m.base_color)
            .map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
        let triangles =
            &figure.triangles[part.first_triangle..part.first_triangle + part.triangle_count];
        for &v in triangles.iter().flatten() {
            colors[v as usize] = color;
        }
    }
    mesh.colors = colors;
    (mesh, truncated)
}

/// The character's one drawn base-colour texture: the first material (in part order) whose
/// `baseColorTexture` reads `TEXCOORD_0` and decodes. Its texels become `mesh.texture`, and the
/// vertices of every part whose material samples that image get their UVs (through the
/// material's `KHR_texture_transform`) and `textured` = 1; all others draw their factor alone.
/// Each texture that is not drawn gets one note saying why. Returns the decoding time.
fn base_color_texture(
    asset: &mut GltfAsset,
    figure: &Figure,
    mesh: &mut SkinnedMesh,
) -> Option<f64> {
    let mut notes: Vec<String> = Vec::new();
    let mut note = |material: &GltfMaterial, why: String| {
        let line = format!(
            "material {}: baseColorTexture {why}; drawn with its baseColorFactor",
            material.name
        );
        if !notes.contains(&line) {
            notes.push(line);
        }
    };
    // The drawn image and its decoding time; the images that failed to read or decode.
    let mut drawn: Option<(usize, f64)> = None;
    let mut failed: Vec<usize> = Vec::new();
    let mut uvs = vec![[0.0f32; 3]; figure.positions.len()];
    for part in &figure.parts {
        let Some(material) = part.material.and_then(|m| asset.materials.get(m)) else {
            continue;
        };
        let Some((image, set)) = material.base_color_texture else {
            continue;
        };
        if set != 0 {
            note(material, format!("reads TEXCOORD_{set}, which is not read"));
            continue;
        }
        match drawn {
            Some((chosen, _)) if chosen != image => {
                note(
                    material,
                    format!(
                        "image {image} is not drawn (one texture per character: image {chosen} is)"
                    ),
                );
                continue;
            }
            Some(_) => {}
            None if failed.contains(&image) => continue,
            None => {
                let Some(encoded) = asset.images.get(image) else {
                    continue;
                };
                let started = Instant::now();
                let texels = encoded
                    .bytes
                    .as_ref()
                    .map_err(String::clone)
                    .and_then(|b| decode(b));
                match texels {
                    Ok(texels) => {
                        drawn = Some((image, started.elapsed().as_secs_f64()));
                        mesh.texture = Some(MeshTexture {
                            name: encoded.name.clone(),
                            texels,
                            wrap: material.base_color_sampling.wrap,
                            filters: material.base_color_sampling.filters,
                        });
                    }
                    Err(e) => {
                        note(material, format!("image {image} ({}): {e}", encoded.name));
                        failed.push(image);
                        continue;
                    }
                }
            }
        }
        let transform = material.base_color_sampling.transform;
        let triangles =
            &figure.triangles[part.first_triangle..part.first_triangle + part.triangle_count];
        for &v in triangles.iter().flatten() {
            let uv = figure.uvs[v as usize];
            let [u, w] = transform.map_or(uv, |t| t.apply(uv));
            uvs[v as usize] = [u as f32, w as f32, 1.0];
        }
    }
    if drawn.is_some() {
        mesh.uvs = uvs;
    }
    asset.notes.extend(notes);
    drawn.map(|(_, seconds)| seconds)
}
