//! The skinned-mesh pass: the character, skinned in the vertex shader from a per-frame bone
//! palette, over a ground grid, with two frames in flight and overlapped readback.
//!
//! Per frame `i` (slot `i % 2`):
//! 1. wait for the slot's fence: the GPU is done with frame `i - 2`, so its palette slices, its
//!    target and its readback buffer may be reused;
//! 2. hand frame `i - 2`'s pixels, now in the slot's readback buffer, to the caller (who passes
//!    them to the PNG worker), so encoding overlaps rendering;
//! 3. write frame `i`'s palettes (through the upload strategy) and scene uniforms;
//! 4. record the strategy's transfers, the pass (grid, one draw per instance) and the copy to
//!    the readback buffer, submit with the fence.
//!
//! How the palettes travel is the upload strategy's business (`crate::gpu::palette`): the
//! default, `ubo-dynamic`, writes them into a persistently mapped ring that the shader reads as
//! a uniform buffer. `cpu-skinning` skins the vertices on the CPU instead (`crate::skin::batch`)
//! and streams them through the same kind of ring; `compute-skin` skins them in a compute shader
//! recorded before the pass (`crate::gpu::compute_skin`). Both draw the skinned vertices with
//! the pass-through shader.
//!
//! This file holds the types, the constructor (a list of steps) and the public API;
//! `setup.rs` the constructor's steps, each creating one group of Vulkan objects; `frame.rs`
//! one frame: the writes for the GPU and the recording of its command buffer; `probe.rs` the
//! two measurements that are not frames (the captured positions, the vertex-stage timing).

use std::mem::offset_of;
use std::sync::Arc;
use std::time::Instant;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};

use crate::character::{Character, closed_and_outward};
use crate::formats::gltf::{Filters, Texels, Wrap};
use crate::gpu::Context;
use crate::gpu::buffer::Buffer;
use crate::gpu::command::{CommandPool, Fence};
use crate::gpu::compute_skin::ComputeSkin;
use crate::gpu::image::{RenderTarget, offscreen_formats};
use crate::gpu::palette::{PaletteSource, VertexStream};
use crate::gpu::pipeline::{Pipeline, PipelineLayout, vertex_attribute, vertex_binding};
use crate::gpu::query::TimestampPool;
use crate::gpu::readback::Readback;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;
use crate::gpu::submit::Semaphores;
use crate::gpu::texture::Texture;
use crate::skin::batch::{RestVertex, SkinnedVertex};

use super::error::{RenderError, RenderResult};
use super::hud::{HudLayout, HudPass};
use super::light::LightView;
use super::overlay::{Overlay, OverlayGeometry, SkeletonOverlay};
use super::scene::{BACKGROUND, SceneUniforms};
use super::upload::{Skinning, UploadPath};

mod frame;
mod probe;
mod setup;
mod shadow;

use setup::{
    FrameSet, MeshBuffers, PipelineParts, capture_buffer, capture_pipeline, check_inputs,
    mesh_texture, palette_spec, skinning_layout, target_extents,
};
use shadow::{ShadowPass, ShadowSetLayouts};

/// Frames the CPU may prepare while the GPU still works on earlier ones.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// Per-vertex attributes of binding 0, as `skin.vert` reads them.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SkinVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    /// The 4 largest weights, renormalised to sum 1 (unused slots 0).
    pub weights: [f32; 4],
}

/// A vertex's second set of 4 influences (its 5th to 8th largest; glTF's `JOINTS_1` and
/// `WEIGHTS_1`): binding 3 of the 8-influence vertex input, locations 5 (weights) and 7
/// (joints, 16-bit), and the fourth buffer of `skin8.comp`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SecondInfluences {
    pub weights: [f32; 4],
    pub joints: [u16; 4],
}

/// A mesh ready for the GPU: vertices, the palette index of each weight, triangles.
#[derive(Clone, Debug, Default)]
pub struct SkinnedMesh {
    /// The rest vertices; their `weights` are the 4 largest, renormalised to sum 1, unless
    /// `second` holds the rest of 8, when all 8 sum to 1.
    pub vertices: Vec<SkinVertex>,
    /// Palette indices of the 4 weights of each vertex.
    pub joints: Vec<[u16; 4]>,
    /// Each vertex's 5th to 8th influences, for a mesh with a vertex of more than 4 (a glTF
    /// character's); empty for every other mesh, which keeps the 4-influence vertex input and
    /// shaders (docs/gltf.md, "Import").
    pub second: Vec<SecondInfluences>,
    pub indices: Vec<u32>,
    /// Palette entries the mesh refers to (every joint index is below this).
    pub bone_count: usize,
    /// Whether back faces may be culled (a closed, consistently oriented mesh).
    pub cull_back_faces: bool,
    /// Per-vertex albedo (linear RGBA8) for the weight views; empty draws every vertex in the
    /// house clay colour.
    pub colors: Vec<[u8; 4]>,
    /// Per-vertex base-colour texture coordinates `(u, v, textured)`: `textured` is 1 where
    /// the vertex's material samples `texture`, 0 elsewhere. Empty: no vertex is textured.
    pub uvs: Vec<[f32; 3]>,
    /// The base-colour texture; without one a 1×1 white texture is bound, so one pipeline
    /// serves textured and untextured meshes.
    pub texture: Option<MeshTexture>,
}

/// A mesh's base-colour texture: sRGB RGBA8 texels (rows top first, glTF's UV origin) and
/// how u and v wrap and texels are filtered.
#[derive(Clone, Debug)]
pub struct MeshTexture {
    pub name: String,
    pub texels: Texels,
    pub wrap: [Wrap; 2],
    pub filters: Filters,
}

/// One vertex of the albedo stream (binding 2 for GPU skinning, 1 for pre-skinned vertices):
/// its albedo and its base-colour texture coordinate, 16 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
struct SurfaceVertex {
    /// Linear RGBA8 (`layout(location = 4) in vec4 in_albedo`).
    albedo: [u8; 4],
    /// `(u, v, textured)` (`layout(location = 6) in vec3 in_uv`).
    uv: [f32; 3],
}

impl SkinnedMesh {
    /// `character` packed for the GPU: per vertex its rest position, normal and 4 weights
    /// (binding 0, `SkinVertex`), its 4 palette indices, the triangles and the colours.
    pub fn of(character: &Character) -> SkinnedMesh {
        let vertices = character
            .vertex_attributes()
            .zip(&character.influences)
            .map(|((position, normal), inf)| SkinVertex {
                position: position.to_array(),
                normal: normal.to_array(),
                weights: inf.weights.map(|w| w as f32),
            })
            .collect();
        SkinnedMesh {
            vertices,
            joints: character.influences.iter().map(|inf| inf.bones).collect(),
            second: Vec::new(),
            indices: character.obj.indices.clone(),
            bone_count: character.rig.len(),
            cull_back_faces: closed_and_outward(&character.obj),
            colors: character.colors.clone(),
            uvs: Vec::new(),
            texture: None,
        }
    }

    /// Influences a vertex of this mesh holds on the GPU: 8 with a second set, else 4.
    pub fn influences(&self) -> usize {
        if self.second.is_empty() { 4 } else { 8 }
    }

    /// The mesh as the 4-influence paths draw it: each vertex's 4 largest influences (the first
    /// set), renormalised to sum 1, and no second set (docs/gltf.md, "Import").
    pub fn with_four_influences(&self) -> SkinnedMesh {
        let mut four = SkinnedMesh {
            second: Vec::new(),
            ..self.clone()
        };
        if self.second.is_empty() {
            return four;
        }
        for v in &mut four.vertices {
            let sum: f32 = v.weights.iter().sum();
            if sum > 0.0 {
                v.weights = v.weights.map(|w| w / sum);
            }
        }
        four
    }

    /// The vertices with their influences, as the CPU skinning reads them.
    pub fn rest_vertices(&self) -> Vec<RestVertex> {
        self.vertices
            .iter()
            .zip(&self.joints)
            .map(|(v, j)| RestVertex {
                position: Vec3::from_array(v.position),
                normal: Vec3::from_array(v.normal),
                weights: Vec4::from_array(v.weights),
                joints: *j,
            })
            .collect()
    }
}

/// The ground under the character: a grid quad at the floor height.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GroundPush {
    /// x, z: centre; y: floor height; w: half extent.
    pub center_floor_extent: Vec4,
    /// x: grid spacing.
    pub spacing: Vec4,
    pub background: Vec4,
}

impl GroundPush {
    pub fn new(center: Vec3, floor_y: f32, half_extent: f32, spacing: f32) -> GroundPush {
        GroundPush {
            center_floor_extent: Vec4::new(center.x, floor_y, center.z, half_extent),
            spacing: Vec4::new(spacing, 0.0, 0.0, 0.0),
            background: Vec4::from(BACKGROUND),
        }
    }
}

/// What the caller supplies for each frame.
pub struct FrameInput<'a> {
    /// Fill `palette[i * bone_count..(i + 1) * bone_count]` with the skinning matrices of
    /// instance `i` (one instance unless `UploadOptions::instances` says more).
    pub palette: &'a mut [Mat4],
    pub view_proj: Mat4,
    pub ground: GroundPush,
    /// Draw the ground grid (on by default; the benchmark turns it off).
    pub draw_ground: bool,
    /// Instances to draw this frame, 1 to `UploadOptions::instances`.
    pub instances: u32,
    /// The light's view for the shadow map (`Framing::light`); read only with
    /// `RendererOptions::shadows`. The default is a light over a unit sphere at the origin.
    pub light: LightView,
    /// The frame's overlay vertices (empty at the start of each frame); drawn only after
    /// `SkinnedRenderer::enable_overlay`.
    pub overlay: &'a mut OverlayGeometry,
}

/// The joints vertex format: 8-bit indices up to 256 bones, 16-bit above (both have mandatory
/// vertex-buffer support).
fn joint_format(bone_count: usize) -> (vk::Format, u32) {
    if bone_count <= 256 {
        (vk::Format::R8G8B8A8_UINT, 4)
    } else {
        (vk::Format::R16G16B16A16_UINT, 8)
    }
}

/// One frame in flight's own resources: what a submission needs apart from where it draws
/// (docs/architecture.md, "Frames in flight"). The target is another type, so that the same
/// recording draws into an offscreen target for `render` or for a window.
struct FrameSlot {
    cmd: vk::CommandBuffer,
    fence: Fence,
    timestamps: Option<TimestampPool>,
    /// The output frame whose pixels this slot's readback buffer will hold once the fence signals.
    pending: Option<usize>,
    /// Whether a frame was ever submitted from this slot (its timestamps hold values).
    submitted: bool,
}

/// Where one slot's offscreen frames go: the target the pass draws into, and the host-visible
/// buffer its colour is copied to.
struct OffscreenOutput {
    target: RenderTarget,
    readback: Readback,
}

/// What a frame is recorded for: a picture, or `capture_positions`' skinned positions (the
/// capture pipeline, one panel, no ground, overlay, HUD or copy out).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum FramePurpose {
    Picture,
    CapturePositions,
}

/// Where the skinning happens and how its input reaches the GPU.
enum Deformation {
    /// GPU skinning; the palettes travel by the source's strategy.
    Palette(Box<dyn PaletteSource>),
    /// CPU skinning (`cpu-skinning`): skinned vertices stream to a pass-through shader.
    Cpu(Box<CpuSkinning>),
    /// Compute pre-skinning (`compute-skin`): the palettes go up packed, a dispatch before the
    /// pass skins every instance into a device-local vertex buffer, drawn like `Cpu`'s.
    Compute(Box<ComputeSkin>),
}

struct CpuSkinning {
    stream: VertexStream,
    rest: Vec<RestVertex>,
    skinned: Vec<SkinnedVertex>,
    threads: usize,
}

/// The second panel of `--compare`: the same mesh, palettes, camera and overlay, drawn to the
/// right of the first by another palette strategy (dual quaternions against matrices) with its
/// own shader, pipeline and pipeline layout (set 0 is shared, set 1 is the strategy's).
struct ComparePanel {
    pipeline: Pipeline,
    /// Its mesh drawn into its own shadow map (with `RendererOptions::shadows`).
    shadow_pipeline: Option<Pipeline>,
    layout: PipelineLayout,
    source: Box<dyn PaletteSource>,
}

/// How the renderer skins and uploads its animation, and for how many instances.
#[derive(Clone, Copy, Debug)]
pub struct UploadOptions {
    /// How the animation reaches the vertex shader (`render --upload`, the rows of `bench`).
    pub upload: UploadPath,
    /// The blend: LBS's matrices, or DQS's dual quaternions (which travel the `ubo-dynamic`
    /// way only).
    pub skinning: Skinning,
    /// The most instances a frame draws (each with its own palette).
    pub instances: u32,
    /// Write GPU timestamps around each frame's transfers and pass (the benchmark).
    pub timestamps: bool,
    /// Draw a second panel to the right of the first, from the same palettes skinned by this
    /// method on the GPU, through the same upload path (e.g. `Dqs` for `--compare lbs,dqs`):
    /// the target is then two panels wide.
    pub compare: Option<Skinning>,
}

impl UploadOptions {
    /// Influences a vertex keeps on this path: 8 where every palette it draws has an
    /// 8-influence shader (`ubo-dynamic`, `ssbo-dynamic`) and on `compute-skin`; 4 on the
    /// others, which blend a vertex's 4 largest, renormalised (docs/gltf.md, "Import").
    pub fn influences(&self) -> usize {
        let eight = |skinning: Skinning| match self.upload.palette(skinning) {
            Ok(Some(palette)) => palette.properties().shader8.is_some(),
            Ok(None) => self.upload == UploadPath::ComputeSkin,
            Err(_) => false,
        };
        if eight(self.skinning) && self.compare.is_none_or(eight) {
            8
        } else {
            4
        }
    }
}

impl Default for UploadOptions {
    fn default() -> Self {
        UploadOptions {
            upload: UploadPath::default(),
            skinning: Skinning::default(),
            instances: 1,
            timestamps: false,
            compare: None,
        }
    }
}

/// The spans of a frame: on the host, and on the GPU (from timestamps) when enabled. One
/// frame's seconds (`FrameTimings`), or their statistics over a bench cell's frames
/// (`profiling::CellResult`).
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameSpans<T> {
    /// The caller's `prepare` (forward kinematics and palette fill).
    pub prepare: T,
    /// Skinning the vertices on the CPU (cpu-skinning only).
    pub cpu_skinning: T,
    /// Writing the palettes (or skinned vertices) for the GPU: copies into mapped memory, flushes.
    pub host_write: T,
    /// Recording the command buffer.
    pub record: T,
    /// Submission to the fence's signal, waited for at once (`timed_frame` only).
    pub submit_wait: T,
    /// GPU time from the start of the command buffer to the end of its transfers, and to the
    /// end of the pass.
    pub gpu_transfer: Option<T>,
    pub gpu_total: Option<T>,
}

impl<T: Copy> FrameSpans<T> {
    /// `summary` of each span's series over `frames`; a GPU span only when every frame has it.
    pub fn over<U>(frames: &[FrameSpans<T>], summary: impl Fn(&[T]) -> U) -> FrameSpans<U> {
        let host =
            |span: fn(&FrameSpans<T>) -> T| summary(&frames.iter().map(span).collect::<Vec<T>>());
        let gpu = |span: fn(&FrameSpans<T>) -> Option<T>| {
            let series = frames.iter().map(span).collect::<Option<Vec<T>>>();
            series.map(|series| summary(&series))
        };
        FrameSpans {
            prepare: host(|s| s.prepare),
            cpu_skinning: host(|s| s.cpu_skinning),
            host_write: host(|s| s.host_write),
            record: host(|s| s.record),
            submit_wait: host(|s| s.submit_wait),
            gpu_transfer: gpu(|s| s.gpu_transfer),
            gpu_total: gpu(|s| s.gpu_total),
        }
    }
}

/// One frame's spans, in seconds, and what it recorded.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameTimings {
    pub spans: FrameSpans<f64>,
    /// Draw commands the frame recorded (every pass: mesh, ground, overlay, HUD) and compute
    /// dispatches (compute-skin's one).
    pub draw_calls: u32,
    pub dispatches: u32,
}

pub struct SkinnedRenderer {
    ctx: Arc<Context>,
    // Drop waits for the GPU, then the fields drop top to bottom, which is fine because no
    // field needs one declared above it to be destroyed: the frames go before the pool that
    // frees their command buffers, the mesh pipelines before their layout, the frame set before
    // the buffers it points at.
    frames: Vec<FrameSlot>,
    outputs: Vec<OffscreenOutput>,
    /// What every pipeline was made from: its shaders, vertex inputs and attachment formats (those
    /// of the offscreen targets), kept for the pipelines made later (`time_vertex_stage`).
    parts: PipelineParts,
    pipeline: Pipeline,
    capture_pipeline: Option<Pipeline>,
    grid_pipeline: Pipeline,
    /// The shadow maps and their pass, with `RendererOptions::shadows`.
    shadow: Option<ShadowPass>,
    pipeline_layout: PipelineLayout,
    compare: Option<ComparePanel>,
    frame_set: FrameSet,
    /// The mesh's base-colour texture (1×1 white without one), read through `frame_set`.
    texture: Texture,
    /// Seconds the texture's upload took (staging, copy, mip blits, waited for).
    texture_upload_seconds: f64,
    scene_ring: UniformRing,
    deformation: Deformation,
    /// The upload path `deformation` was made for.
    upload: UploadPath,
    capture: Buffer,
    mesh: MeshBuffers,
    /// Whether the albedo stream carries view colours (then the scene's base colour is white).
    colored: bool,
    bone_count: usize,
    instances: u32,
    palette: Vec<Mat4>,
    pool: CommandPool,
    /// The whole target: `panels` panels of `panel` side by side.
    extent: vk::Extent2D,
    panel: vk::Extent2D,
    readback: bool,
    /// Seconds each frame's palette write (host copy + flush) took, for the benchmark.
    upload_seconds: Vec<f64>,
    /// The skeleton overlay's pipelines and buffers, once enabled.
    overlay: Option<SkeletonOverlay>,
    overlay_geometry: OverlayGeometry,
    /// Legends and panel labels, once set.
    hud: Option<HudPass>,
}

/// Options of a renderer.
#[derive(Clone, Copy, Debug)]
pub struct RendererOptions {
    /// The size of one panel: the whole target unless `UploadOptions::compare` adds a second.
    pub width: u32,
    pub height: u32,
    /// Copy every frame back to the host (off only for render-only benchmarks).
    pub readback: bool,
    /// Draw the directional light's shadow map before the main pass and shade with it
    /// (docs/architecture.md, "Shadows"). Off, the frames are those of a renderer without the
    /// shadow pass, byte for byte. The commands turn it on by default (`--shadows`).
    pub shadows: bool,
}

/// The vertex input of the GPU-skinning shaders: binding 0 the rest vertices, binding 1 the
/// joints, binding 2 the per-vertex albedo; with `eight` influences binding 3 the second set
/// (`SecondInfluences`, locations 5 and 7 of skin_inputs.glsl).
fn skin_vertex_input(
    bone_count: usize,
    eight: bool,
) -> (
    Vec<vk::VertexInputBindingDescription>,
    Vec<vk::VertexInputAttributeDescription>,
) {
    let (joint_format, joint_stride) = joint_format(bone_count);
    let mut bindings = vec![
        vertex_binding(0, std::mem::size_of::<SkinVertex>()),
        vertex_binding(1, joint_stride as usize),
        vertex_binding(2, std::mem::size_of::<SurfaceVertex>()),
    ];
    let [position, normal] = position_and_normal(
        vk::Format::R32G32B32_SFLOAT,
        offset_of!(SkinVertex, position),
        offset_of!(SkinVertex, normal),
    );
    let mut attributes = vec![
        position,
        normal,
        vertex_attribute(
            2,
            0,
            vk::Format::R32G32B32A32_SFLOAT,
            offset_of!(SkinVertex, weights),
        ),
        vertex_attribute(3, 1, joint_format, 0),
    ];
    attributes.extend(surface_attributes(2));
    if eight {
        bindings.push(vertex_binding(
            SECOND_BINDING,
            std::mem::size_of::<SecondInfluences>(),
        ));
        attributes.push(vertex_attribute(
            SECOND_WEIGHTS_LOCATION,
            SECOND_BINDING,
            vk::Format::R32G32B32A32_SFLOAT,
            offset_of!(SecondInfluences, weights),
        ));
        // 16-bit whatever the palette's size: R16G16B16A16_UINT has mandatory support.
        attributes.push(vertex_attribute(
            SECOND_JOINTS_LOCATION,
            SECOND_BINDING,
            vk::Format::R16G16B16A16_UINT,
            offset_of!(SecondInfluences, joints),
        ));
    }
    (bindings, attributes)
}

/// The vertex binding of the second influence set, and the locations of skin_inputs.glsl's
/// `in_weights1` and `in_joints1` (4 is the albedo's, 6 the texture coordinate's).
pub const SECOND_BINDING: u32 = 3;
pub const SECOND_WEIGHTS_LOCATION: u32 = 5;
pub const SECOND_JOINTS_LOCATION: u32 = 7;

/// `layout(location = 4) in vec4 in_albedo` of skin_output.glsl: per-vertex albedo, RGBA8
/// (binding 2 for GPU skinning, binding 1 for cpu-skinning).
const ALBEDO_LOCATION: u32 = 4;

/// `layout(location = 6) in vec3 in_uv` of skin_output.glsl: the base-colour texture
/// coordinate, beside the albedo in the same stream (`SurfaceVertex`).
const UV_LOCATION: u32 = 6;

/// Locations 0 and 1 of binding 0, the same in every mesh shader: the position (in
/// `position_format`, at byte `position`) and the normal (a vec3 at byte `normal`).
fn position_and_normal(
    position_format: vk::Format,
    position: usize,
    normal: usize,
) -> [vk::VertexInputAttributeDescription; 2] {
    [
        vertex_attribute(0, 0, position_format, position),
        vertex_attribute(1, 0, vk::Format::R32G32B32_SFLOAT, normal),
    ]
}

/// The `SurfaceVertex` stream on `binding`: the albedo and the texture coordinate.
fn surface_attributes(binding: u32) -> [vk::VertexInputAttributeDescription; 2] {
    let [albedo, uv] = [
        offset_of!(SurfaceVertex, albedo),
        offset_of!(SurfaceVertex, uv),
    ];
    [
        vertex_attribute(ALBEDO_LOCATION, binding, vk::Format::R8G8B8A8_UNORM, albedo),
        vertex_attribute(UV_LOCATION, binding, vk::Format::R32G32B32_SFLOAT, uv),
    ]
}

/// The vertex input of `cpu_skinned.vert`: binding 0 the skinned `SkinnedVertex`, binding 1
/// the per-vertex albedo.
fn cpu_vertex_input() -> (
    [vk::VertexInputBindingDescription; 2],
    [vk::VertexInputAttributeDescription; 4],
) {
    // The position's w carries the sum of the weights.
    let [position, normal] = position_and_normal(
        vk::Format::R32G32B32A32_SFLOAT,
        offset_of!(SkinnedVertex, position),
        offset_of!(SkinnedVertex, normal),
    );
    let [albedo, uv] = surface_attributes(1);
    (
        [
            vertex_binding(0, std::mem::size_of::<SkinnedVertex>()),
            vertex_binding(1, std::mem::size_of::<SurfaceVertex>()),
        ],
        [position, normal, albedo, uv],
    )
}

/// The ring of scene uniforms: a slice per frame in flight; with `shadows` a second one each,
/// the light's view (slot + FRAMES_IN_FLIGHT), which the shadow pass selects by its dynamic
/// offset.
fn scene_ring(ctx: &Arc<Context>, shadows: bool) -> RenderResult<UniformRing> {
    let views = if shadows { 2 } else { 1 };
    Ok(UniformRing::new(
        ctx,
        "scene uniforms ring",
        std::mem::size_of::<SceneUniforms>() as u64,
        (FRAMES_IN_FLIGHT * views) as u32,
        vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
    )?)
}

/// The frames in flight: every slot's own resources (with `timestamps`, its timestamp pool),
/// then every slot's offscreen output at the whole target's `extent`.
fn frames_in_flight(
    ctx: &Arc<Context>,
    pool: &CommandPool,
    extent: vk::Extent2D,
    timestamps: bool,
) -> RenderResult<(Vec<FrameSlot>, Vec<OffscreenOutput>)> {
    let frames = (0..FRAMES_IN_FLIGHT)
        .map(|slot| FrameSlot::new(ctx, pool, slot, timestamps))
        .collect::<RenderResult<Vec<_>>>()?;
    let outputs = (0..FRAMES_IN_FLIGHT)
        .map(|slot| OffscreenOutput::new(ctx, slot, extent))
        .collect::<RenderResult<Vec<_>>>()?;
    Ok((frames, outputs))
}

impl SkinnedRenderer {
    /// A renderer with the default upload (`ubo-dynamic`, one instance).
    pub fn new(
        ctx: &Arc<Context>,
        mesh: &SkinnedMesh,
        options: RendererOptions,
    ) -> RenderResult<SkinnedRenderer> {
        SkinnedRenderer::with_upload(ctx, mesh, options, UploadOptions::default())
    }

    /// A renderer that skins with `upload.skinning` and uploads by `upload.upload`, for up to
    /// `upload.instances` instances a frame.
    pub fn with_upload(
        ctx: &Arc<Context>,
        mesh: &SkinnedMesh,
        options: RendererOptions,
        upload: UploadOptions,
    ) -> RenderResult<SkinnedRenderer> {
        let palettes = check_inputs(ctx, mesh, &upload)?;
        // A path that keeps 4 influences draws each vertex's 4 largest, renormalised.
        let four;
        let mesh = if mesh.influences() > upload.influences() {
            four = mesh.with_four_influences();
            &four
        } else {
            mesh
        };
        let pool = CommandPool::new(ctx, "skinned renderer commands")?;
        let mesh_buffers = MeshBuffers::upload(ctx, &pool, mesh)?;
        let started = Instant::now();
        let texture = mesh_texture(ctx, &pool, mesh)?;
        let texture_upload_seconds = started.elapsed().as_secs_f64();
        let capture = capture_buffer(ctx, mesh)?;
        let scene_ring = scene_ring(ctx, options.shadows)?;
        let palette_spec = palette_spec(mesh, &upload);
        let deformation = Deformation::new(
            ctx,
            &pool,
            mesh,
            &mesh_buffers,
            &upload,
            palettes.first,
            palette_spec,
        )?;
        let frame_set = FrameSet::new(ctx, &scene_ring, &capture, &texture)?;
        let shadow_layouts = if options.shadows {
            Some(ShadowSetLayouts::new(ctx)?)
        } else {
            None
        };
        let pipeline_layout = skinning_layout(
            ctx,
            "skinning layout",
            &frame_set.layout,
            deformation
                .palette_source()
                .map(|source| source.set_layout()),
            shadow_layouts.as_ref(),
        )?;

        let formats = offscreen_formats(ctx)?;
        let parts = PipelineParts::new(ctx, mesh, &deformation, formats, options.shadows)?;
        let mesh_desc = parts.mesh_desc(&pipeline_layout, &deformation);
        let pipeline = Pipeline::graphics(ctx, &mesh_desc)?;
        let compare = match palettes.compared {
            None => None,
            Some(palette) => Some(ComparePanel::new(
                ctx,
                palette,
                palette_spec,
                &frame_set.layout,
                &parts,
                &mesh_desc,
                shadow_layouts.as_ref(),
            )?),
        };
        let capture_pipeline = capture_pipeline(ctx, &deformation, &mesh_desc, &parts)?;
        let grid_pipeline = Pipeline::graphics(ctx, &parts.grid_desc(&pipeline_layout))?;
        let panels = if compare.is_some() { 2 } else { 1 };
        let shadow = match shadow_layouts {
            None => None,
            Some(layouts) => Some(ShadowPass::new(ctx, layouts, panels, &mesh_desc)?),
        };

        let (panel, extent) = target_extents(&options, compare.is_some())?;
        let (frames, outputs) = frames_in_flight(ctx, &pool, extent, upload.timestamps)?;
        Ok(SkinnedRenderer {
            ctx: ctx.clone(),
            frames,
            outputs,
            parts,
            pipeline,
            capture_pipeline,
            grid_pipeline,
            shadow,
            pipeline_layout,
            frame_set,
            texture,
            texture_upload_seconds,
            scene_ring,
            deformation,
            upload: upload.upload,
            compare,
            capture,
            mesh: mesh_buffers,
            colored: !mesh.colors.is_empty(),
            bone_count: mesh.bone_count,
            instances: upload.instances,
            palette: vec![Mat4::IDENTITY; mesh.bone_count * upload.instances as usize],
            pool,
            extent,
            panel,
            readback: options.readback,
            upload_seconds: Vec::new(),
            overlay: None,
            overlay_geometry: OverlayGeometry::default(),
            hud: None,
        })
    }
}

impl SkinnedRenderer {
    /// Draws `hud` (legends, panel labels; pixels of the whole target) over every frame from
    /// now on; an empty layout removes it.
    pub fn set_hud(&mut self, hud: &HudLayout) -> RenderResult<()> {
        for frame in &mut self.frames {
            // The old HUD's vertex buffer may still be read by a frame in flight.
            frame.fence.wait()?;
        }
        self.hud = if hud.is_empty() {
            None
        } else {
            Some(HudPass::new(
                &self.ctx,
                &self.pool,
                hud,
                self.parts.formats,
                self.extent,
            )?)
        };
        Ok(())
    }

    /// Frame slot `slot` draws `hud` from its next frame on, without waiting for the other
    /// frames in flight (the window's HUD, which changes every frame). The caller has waited
    /// for the slot (`wait_slot`). The first call makes the HUD pass, as `set_hud` does.
    pub fn update_hud(&mut self, slot: usize, hud: &HudLayout) -> RenderResult<()> {
        match &mut self.hud {
            Some(pass) => pass.write_slot(&self.ctx, slot, hud),
            None => self.set_hud(hud),
        }
    }

    /// Draws `overlay` over the mesh from now on, from the vertices `prepare` puts in
    /// `FrameInput::overlay` (at most `capacity` a frame). `Overlay::None` turns it off.
    pub fn enable_overlay(&mut self, overlay: Overlay, capacity: usize) -> RenderResult<()> {
        for frame in &mut self.frames {
            // The old overlay's buffers may still be read by a frame in flight.
            frame.fence.wait()?;
        }
        self.overlay = match overlay {
            Overlay::None => None,
            _ => Some(SkeletonOverlay::new(
                &self.ctx,
                overlay,
                &self.pipeline_layout,
                self.parts.formats,
                FRAMES_IN_FLIGHT,
                capacity,
            )?),
        };
        Ok(())
    }

    pub fn bone_count(&self) -> usize {
        self.bone_count
    }

    /// Seconds the base-colour texture's upload took at creation (a 1×1 white one without a
    /// texture): staging, copy, mip chain, waited for.
    pub fn texture_upload_seconds(&self) -> f64 {
        self.texture_upload_seconds
    }

    /// The base-colour texture's size and mip levels.
    pub fn texture_levels(&self) -> (vk::Extent2D, u32) {
        (self.texture.extent(), self.texture.levels())
    }

    /// The whole target (and every delivered image): all panels.
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// One panel: the camera's aspect is this one's.
    pub fn panel_extent(&self) -> vk::Extent2D {
        self.panel
    }

    /// Panels side by side: 2 with `UploadOptions::compare`, else 1.
    pub fn panels(&self) -> u32 {
        if self.compare.is_some() { 2 } else { 1 }
    }

    /// The most instances a frame may draw.
    pub fn instances(&self) -> u32 {
        self.instances
    }

    /// How the animation reaches the vertex shader (the skinning method aside).
    pub fn upload(&self) -> UploadPath {
        self.upload
    }

    /// The property flags of the memory the host writes each frame.
    pub fn upload_memory(&self) -> vk::MemoryPropertyFlags {
        match &self.deformation {
            Deformation::Palette(source) => source.memory_properties(),
            Deformation::Cpu(cpu) => cpu.stream.memory_properties(),
            Deformation::Compute(compute) => compute.memory_properties(),
        }
    }

    /// Bytes the host writes per frame for `instances` instances (palettes or skinned vertices).
    pub fn bytes_per_frame(&self, instances: u32) -> u64 {
        match &self.deformation {
            Deformation::Palette(source) => source.bytes_per_frame(instances),
            Deformation::Cpu(cpu) => cpu.stream.bytes_per_frame(instances),
            Deformation::Compute(compute) => compute.bytes_per_frame(instances),
        }
    }

    /// Renders `count` frames. `prepare(i, input)` fills frame `i`'s palette, camera and ground;
    /// `deliver(i, image)` receives frame `i`'s pixels (in order, two frames later than its
    /// submission, so that the caller's encoding overlaps the GPU's rendering). `deliver` is not
    /// called when readback is off.
    pub fn render_frames(
        &mut self,
        count: usize,
        mut prepare: impl FnMut(usize, &mut FrameInput<'_>) -> RenderResult<()>,
        mut deliver: impl FnMut(usize, image::RgbaImage) -> RenderResult<()>,
    ) -> RenderResult<()> {
        let result = (|| {
            for i in 0..count {
                let slot = i % FRAMES_IN_FLIGHT;
                self.retire(slot, &mut deliver)?;
                self.prepare_and_submit(slot, i, FramePurpose::Picture, |input| prepare(i, input))?;
            }
            // Drain: the last frames in submission order.
            for i in count.saturating_sub(FRAMES_IN_FLIGHT)..count {
                self.retire(i % FRAMES_IN_FLIGHT, &mut deliver)?;
            }
            Ok(())
        })();
        // Whatever happened, no submission may still be pending when the caller drops resources.
        let idle = self.ctx.wait_idle();
        for frame in &mut self.frames {
            frame.pending = None;
        }
        result.and(idle.map_err(RenderError::from))
    }

    /// Benchmark mode: renders frame `index` and waits for it before returning, timing each
    /// step on the host (and on the GPU when timestamps are on). No readback is delivered.
    pub fn timed_frame(
        &mut self,
        index: usize,
        prepare: impl FnOnce(&mut FrameInput<'_>) -> RenderResult<()>,
    ) -> RenderResult<FrameTimings> {
        let slot = index % FRAMES_IN_FLIGHT;
        self.frames[slot].fence.wait()?;
        self.frames[slot].pending = None;
        let mut timings = self.prepare_and_submit(slot, index, FramePurpose::Picture, prepare)?;
        let started = Instant::now();
        self.frames[slot].fence.wait()?;
        timings.spans.submit_wait += started.elapsed().as_secs_f64();
        self.frames[slot].pending = None;
        if let Some(pool) = &self.frames[slot].timestamps {
            let t = pool.read_nanoseconds()?;
            timings.spans.gpu_transfer = Some((t[1] - t[0]).max(0.0) * 1e-9);
            timings.spans.gpu_total = Some((t[2] - t[0]).max(0.0) * 1e-9);
        }
        Ok(timings)
    }

    /// Waits until slot `slot`'s last submission has completed, so its target, its slices of
    /// the rings and whatever its copy wrote are free (a window's frame loop).
    pub fn wait_slot(&mut self, slot: usize) -> RenderResult<()> {
        self.frames[slot].fence.wait()?;
        self.frames[slot].pending = None;
        Ok(())
    }

    /// The GPU times of slot `slot`'s last frame, from its timestamps; call after `wait_slot`.
    /// `None` without timestamps or before a first frame.
    pub fn slot_gpu_times(&self, slot: usize) -> RenderResult<Option<SlotGpuTimes>> {
        let frame = &self.frames[slot];
        match (&frame.timestamps, frame.submitted) {
            (Some(pool), true) => {
                let t = pool.read_nanoseconds()?;
                let seconds = |from: usize, to: usize| (t[to] - t[from]).max(0.0) * 1e-9;
                Ok(Some(SlotGpuTimes {
                    total: seconds(0, TS_END as usize),
                    copy_out: seconds(TS_PASS_END as usize, TS_END as usize),
                }))
            }
            _ => Ok(None),
        }
    }

    /// A window's frame: `prepare` fills frame `index`'s input as for `render_frames`, the frame
    /// is recorded into slot `slot`'s offscreen target exactly as `render` records it, then
    /// `finish(rec, target)` records the copy out of the target (to a swapchain image), and the
    /// submission waits on and signals `semaphores`. The caller waited for the slot
    /// (`wait_slot`). Nothing is read back.
    pub fn render_to(
        &mut self,
        slot: usize,
        index: usize,
        prepare: impl FnOnce(&mut FrameInput<'_>) -> RenderResult<()>,
        finish: &dyn Fn(&Recorder<'_>, &RenderTarget),
        semaphores: &Semaphores<'_>,
    ) -> RenderResult<FrameTimings> {
        let (draw, mut timings) = self.write_frame_input(slot, FramePurpose::Picture, prepare)?;
        let target = &self.outputs[slot].target;
        let copy = |rec: &Recorder<'_>| finish(rec, target);
        self.record_and_submit(index, &draw, target, &copy, semaphores, &mut timings)?;
        self.frames[slot].submitted = true;
        Ok(timings)
    }

    /// How long each frame's palette upload took (seconds), in submission order.
    pub fn upload_seconds(&self) -> &[f64] {
        &self.upload_seconds
    }

    pub fn vertex_count(&self) -> u32 {
        self.mesh.vertex_count
    }

    /// Waits for `slot`'s last submission and delivers its pixels.
    fn retire(
        &mut self,
        slot: usize,
        deliver: &mut impl FnMut(usize, image::RgbaImage) -> RenderResult<()>,
    ) -> RenderResult<()> {
        let frame = &mut self.frames[slot];
        frame.fence.wait()?;
        if let Some(index) = frame.pending.take()
            && self.readback
        {
            let image = self.outputs[slot].readback.to_image()?;
            deliver(index, image)?;
        }
        Ok(())
    }
}

/// Timestamps per frame: start, after the transfers, after the pass (and readback).
/// Timestamps per frame slot: 0 the frame's start, 1 after the palette transfers,
/// `TS_END` after everything, `TS_PASS_END` after the pass, before `finish`'s copy out
/// (window frames only).
const TIMESTAMPS: u32 = 4;
const TS_END: u32 = 2;
const TS_PASS_END: u32 = 3;

/// A window frame's GPU times (`slot_gpu_times`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlotGpuTimes {
    /// From the frame's start to the end of its copy out.
    pub total: f64,
    /// The copy out of the offscreen target alone (into the swapchain image).
    pub copy_out: f64,
}

impl Drop for SkinnedRenderer {
    fn drop(&mut self) {
        // Nothing may be destroyed while a frame is still in flight.
        let _ = self.ctx.wait_idle();
    }
}
