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
//! and streams them through the same kind of ring.

use std::sync::Arc;
use std::time::Instant;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use gpu_allocator::MemoryLocation;

use crate::gpu::buffer::Buffer;
use crate::gpu::command::{CommandPool, Fence};
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use crate::gpu::image::{COLOR_FORMAT, OffscreenTarget};
use crate::gpu::palette::{self, PaletteSource, PaletteSpec, UploadStrategy, VertexStream};
use crate::gpu::pass::{self, Readback};
use crate::gpu::pipeline::{GraphicsPipelineDesc, Pipeline, PipelineLayout};
use crate::gpu::query::TimestampPool;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;
use crate::gpu::shaders::{self, ShaderModule};
use crate::gpu::upload::{as_bytes, upload_indices, upload_vertices};
use crate::gpu::{Context, GpuError};
use crate::skin::batch::{self, RestVertex, SkinnedVertex};

use super::error::{RenderError, RenderResult};
use super::hud::{HudLayout, HudPass};
use super::layout::{
    BONES_BINDING, CAPTURE_BINDING, INSTANCE_PUSH_OFFSET, MAX_BONES, PALETTE_SET,
    PUSH_CONSTANT_BYTES, SCENE_BINDING,
};
use super::overlay::{Overlay, OverlayGeometry, SkeletonOverlay};
use super::scene::{BACKGROUND, SceneUniforms};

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

/// A mesh ready for the GPU: vertices, the palette index of each weight, triangles.
#[derive(Clone, Debug, Default)]
pub struct SkinnedMesh {
    pub vertices: Vec<SkinVertex>,
    /// Palette indices of the 4 weights of each vertex.
    pub joints: Vec<[u16; 4]>,
    pub indices: Vec<u32>,
    /// Palette entries the mesh refers to (every joint index is below this).
    pub bone_count: usize,
    /// Whether back faces may be culled (a closed, consistently oriented mesh).
    pub cull_back_faces: bool,
    /// Per-vertex albedo (linear RGBA8) for the weight views; empty draws every vertex in the
    /// house clay colour.
    pub colors: Vec<[u8; 4]>,
}

impl SkinnedMesh {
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

struct FrameSlot {
    cmd: vk::CommandBuffer,
    fence: Fence,
    target: OffscreenTarget,
    readback: Readback,
    timestamps: Option<TimestampPool>,
    /// The output frame whose pixels this slot's readback buffer will hold once the fence signals.
    pending: Option<usize>,
}

/// Where the skinning happens and how its input reaches the GPU.
enum Deformation {
    /// GPU skinning; the palettes travel by the source's strategy.
    Palette(Box<dyn PaletteSource>),
    /// CPU skinning (`cpu-skinning`): skinned vertices stream to a pass-through shader.
    Cpu(Box<CpuSkinning>),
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
    layout: PipelineLayout,
    source: Box<dyn PaletteSource>,
}

/// How the renderer uploads its animation, and for how many instances.
#[derive(Clone, Copy, Debug)]
pub struct UploadOptions {
    pub strategy: UploadStrategy,
    /// The most instances a frame draws (each with its own palette).
    pub instances: u32,
    /// Write GPU timestamps around each frame's transfers and pass (the benchmark).
    pub timestamps: bool,
    /// Draw a second panel to the right of the first, from the same palettes through this
    /// strategy (a GPU-skinning one, e.g. `ubo-dualquat` for `--compare lbs,dqs`): the target
    /// is then two panels wide.
    pub compare: Option<UploadStrategy>,
}

impl Default for UploadOptions {
    fn default() -> Self {
        UploadOptions {
            strategy: UploadStrategy::default(),
            instances: 1,
            timestamps: false,
            compare: None,
        }
    }
}

/// Host-side spans of one frame, in seconds, and the GPU's (from timestamps) when enabled.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameTimings {
    /// The caller's `prepare` (forward kinematics and palette fill).
    pub prepare: f64,
    /// Skinning the vertices on the CPU (cpu-skinning only).
    pub cpu_skinning: f64,
    /// Writing the palettes (or skinned vertices) for the GPU: copies into mapped memory, flushes.
    pub host_write: f64,
    /// Recording the command buffer.
    pub record: f64,
    /// Submission to the fence's signal, waited for at once (`timed_frame` only).
    pub submit_wait: f64,
    /// GPU time from the start of the command buffer to the end of its transfers, and to the
    /// end of the pass.
    pub gpu_transfer: Option<f64>,
    pub gpu_total: Option<f64>,
}

pub struct SkinnedRenderer {
    ctx: Arc<Context>,
    // Drop waits for the GPU, then the fields drop top to bottom, which is fine because no
    // field needs one declared above it to be destroyed: the frames go before the pool that
    // frees their command buffers, the mesh pipelines before their layout, the frame set before
    // the buffers it points at.
    frames: Vec<FrameSlot>,
    pipeline: Pipeline,
    capture_pipeline: Option<Pipeline>,
    grid_pipeline: Pipeline,
    pipeline_layout: PipelineLayout,
    compare: Option<ComparePanel>,
    frame_set: FrameSet,
    scene_ring: UniformRing,
    deformation: Deformation,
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
}

/// The vertex input of the GPU-skinning shaders: binding 0 the rest vertices, binding 1 the
/// joints, binding 2 the per-vertex albedo.
fn skin_vertex_input(
    bone_count: usize,
) -> (
    [vk::VertexInputBindingDescription; 3],
    [vk::VertexInputAttributeDescription; 5],
) {
    let (joint_format, joint_stride) = joint_format(bone_count);
    let bindings = [
        vk::VertexInputBindingDescription {
            binding: 0,
            stride: std::mem::size_of::<SkinVertex>() as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        },
        vk::VertexInputBindingDescription {
            binding: 1,
            stride: joint_stride,
            input_rate: vk::VertexInputRate::VERTEX,
        },
        vk::VertexInputBindingDescription {
            binding: 2,
            stride: 4,
            input_rate: vk::VertexInputRate::VERTEX,
        },
    ];
    let attributes = [
        attribute(
            0,
            0,
            vk::Format::R32G32B32_SFLOAT,
            std::mem::offset_of!(SkinVertex, position),
        ),
        attribute(
            1,
            0,
            vk::Format::R32G32B32_SFLOAT,
            std::mem::offset_of!(SkinVertex, normal),
        ),
        attribute(
            2,
            0,
            vk::Format::R32G32B32A32_SFLOAT,
            std::mem::offset_of!(SkinVertex, weights),
        ),
        attribute(3, 1, joint_format, 0),
        attribute(ALBEDO_LOCATION, 2, vk::Format::R8G8B8A8_UNORM, 0),
    ];
    (bindings, attributes)
}

/// `layout(location = 4) in vec4 in_albedo` of skin_output.glsl: per-vertex albedo, RGBA8
/// (binding 2 for GPU skinning, binding 1 for cpu-skinning).
const ALBEDO_LOCATION: u32 = 4;

/// The vertex input of `cpu_skinned.vert`: binding 0 the skinned `SkinnedVertex`, binding 1
/// the per-vertex albedo.
fn cpu_vertex_input() -> (
    [vk::VertexInputBindingDescription; 2],
    [vk::VertexInputAttributeDescription; 3],
) {
    (
        [
            vk::VertexInputBindingDescription {
                binding: 0,
                stride: std::mem::size_of::<SkinnedVertex>() as u32,
                input_rate: vk::VertexInputRate::VERTEX,
            },
            vk::VertexInputBindingDescription {
                binding: 1,
                stride: 4,
                input_rate: vk::VertexInputRate::VERTEX,
            },
        ],
        [
            attribute(
                0,
                0,
                vk::Format::R32G32B32A32_SFLOAT,
                std::mem::offset_of!(SkinnedVertex, position),
            ),
            attribute(
                1,
                0,
                vk::Format::R32G32B32_SFLOAT,
                std::mem::offset_of!(SkinnedVertex, normal),
            ),
            attribute(ALBEDO_LOCATION, 1, vk::Format::R8G8B8A8_UNORM, 0),
        ],
    )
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

    /// A renderer that uploads its animation with `upload.strategy`, for up to
    /// `upload.instances` instances a frame.
    pub fn with_upload(
        ctx: &Arc<Context>,
        mesh: &SkinnedMesh,
        options: RendererOptions,
        upload: UploadOptions,
    ) -> RenderResult<SkinnedRenderer> {
        check_inputs(ctx, mesh, &upload)?;
        let pool = CommandPool::new(ctx, "skinned renderer commands")?;
        let mesh_buffers = MeshBuffers::upload(ctx, &pool, mesh)?;
        let capture = capture_buffer(ctx, mesh)?;
        let scene_ring = UniformRing::new(
            ctx,
            "scene uniforms ring",
            std::mem::size_of::<SceneUniforms>() as u64,
            FRAMES_IN_FLIGHT as u32,
            vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
        )?;
        let palette_spec = palette_spec(mesh, &upload);
        let deformation = Deformation::new(ctx, mesh, &upload, palette_spec)?;
        let frame_set = FrameSet::new(ctx, &scene_ring, &capture)?;
        let pipeline_layout = skinning_layout(
            ctx,
            "skinning layout",
            &frame_set.layout,
            deformation
                .palette_source()
                .map(|source| source.set_layout()),
        )?;

        let parts = PipelineParts::new(ctx, mesh, &deformation)?;
        let mesh_desc = parts.mesh_desc(&pipeline_layout, &deformation);
        let pipeline = Pipeline::graphics(ctx, &mesh_desc)?;
        let compare = match upload.compare {
            None => None,
            Some(strategy) => Some(ComparePanel::new(
                ctx,
                strategy,
                palette_spec,
                &frame_set.layout,
                &parts,
                &mesh_desc,
            )?),
        };
        let capture_pipeline = capture_pipeline(ctx, &deformation, &mesh_desc)?;
        let grid_pipeline = Pipeline::graphics(ctx, &parts.grid_desc(&pipeline_layout))?;

        let (panel, extent) = target_extents(&options, compare.is_some())?;
        let frames = (0..FRAMES_IN_FLIGHT)
            .map(|slot| FrameSlot::new(ctx, &pool, slot, extent, upload.timestamps))
            .collect::<RenderResult<Vec<_>>>()?;
        Ok(SkinnedRenderer {
            ctx: ctx.clone(),
            frames,
            pipeline,
            capture_pipeline,
            grid_pipeline,
            pipeline_layout,
            frame_set,
            scene_ring,
            deformation,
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

// The steps of `SkinnedRenderer::with_upload`, in the order it takes them.

/// Rejects what the renderer cannot draw before any Vulkan object exists: an empty or
/// inconsistent mesh, a skeleton the palette cannot hold, no instances, and strategies or
/// shader features the device lacks.
fn check_inputs(ctx: &Context, mesh: &SkinnedMesh, upload: &UploadOptions) -> RenderResult<()> {
    if mesh.vertices.is_empty() || mesh.indices.is_empty() {
        return Err(RenderError::Input(
            "the mesh has no triangles to draw".into(),
        ));
    }
    if mesh.joints.len() != mesh.vertices.len() {
        return Err(RenderError::Input(format!(
            "{} joint rows for {} vertices",
            mesh.joints.len(),
            mesh.vertices.len()
        )));
    }
    if mesh.bone_count == 0 || mesh.bone_count > MAX_BONES {
        return Err(RenderError::Input(format!(
            "the skeleton has {} bones; the palette holds 1 to {MAX_BONES} (MAX_BONES in shaders/layout.glsl)",
            mesh.bone_count
        )));
    }
    if let Some(j) = mesh
        .joints
        .iter()
        .flatten()
        .find(|&&j| j as usize >= mesh.bone_count)
    {
        return Err(RenderError::Input(format!(
            "a vertex refers to bone {j}, but the palette has {} bones",
            mesh.bone_count
        )));
    }
    if upload.instances == 0 {
        return Err(RenderError::Input("at least one instance is drawn".into()));
    }
    if let Some(reason) = upload.strategy.unsupported_reason(ctx) {
        return Err(RenderError::Gpu(GpuError::Unsupported(reason)));
    }
    if let Some(compare) = upload.compare {
        if compare == UploadStrategy::CpuSkinning {
            return Err(RenderError::Input(
                "the compared panel skins on the GPU; cpu-skinning cannot be compared".into(),
            ));
        }
        if let Some(reason) = compare.unsupported_reason(ctx) {
            return Err(RenderError::Gpu(GpuError::Unsupported(reason)));
        }
    }
    if !ctx.info().vertex_stores {
        return Err(RenderError::Gpu(GpuError::Unsupported(
            "the device lacks vertexPipelineStoresAndAtomics, which the skinning shader's capture path needs".into(),
        )));
    }
    if !mesh.colors.is_empty() && mesh.colors.len() != mesh.vertices.len() {
        return Err(RenderError::Input(format!(
            "{} colours for {} vertices",
            mesh.colors.len(),
            mesh.vertices.len()
        )));
    }
    Ok(())
}

/// The mesh's static buffers, uploaded once to device-local memory: the vertex streams the
/// GPU-skinning shaders read (rest vertices, joints, albedo) and the triangles.
struct MeshBuffers {
    /// `SkinVertex`es: binding 0 of the GPU-skinning pipelines.
    vertices: Buffer,
    /// The joint indices of each vertex, 8 or 16 bits each (`joint_format`): binding 1.
    joints: Buffer,
    indices: Buffer,
    /// Per-vertex albedo (white unless a weight view colours the mesh).
    albedo: Buffer,
    vertex_count: u32,
    index_count: u32,
}

impl MeshBuffers {
    /// Uploads `mesh` through `pool`'s transfers; the joints are narrowed to 8 bits where the
    /// palette allows it, and a mesh without colours gets white albedo.
    fn upload(ctx: &Arc<Context>, pool: &CommandPool, mesh: &SkinnedMesh) -> RenderResult<Self> {
        let vertices = upload_vertices(ctx, pool, "skinned vertices", as_bytes(&mesh.vertices))?;
        let (_, joint_stride) = joint_format(mesh.bone_count);
        let joint_bytes: Vec<u8> = if joint_stride == 4 {
            mesh.joints
                .iter()
                .flat_map(|j| j.map(|x| x as u8))
                .collect()
        } else {
            as_bytes(&mesh.joints).to_vec()
        };
        let joints = upload_vertices(ctx, pool, "skinned joints", &joint_bytes)?;
        let albedo: Vec<[u8; 4]> = if mesh.colors.is_empty() {
            vec![[255; 4]; mesh.vertices.len()]
        } else {
            mesh.colors.clone()
        };
        let albedo = upload_vertices(ctx, pool, "vertex albedo", as_bytes(&albedo))?;
        let indices = upload_indices(ctx, pool, "skinned indices", &mesh.indices)?;
        Ok(MeshBuffers {
            vertices,
            joints,
            indices,
            albedo,
            vertex_count: mesh.vertices.len() as u32,
            index_count: mesh.indices.len() as u32,
        })
    }

    /// Binds the three vertex streams of the GPU-skinning shaders (`skin_vertex_input`).
    fn bind_skinning_inputs(&self, rec: &Recorder<'_>) {
        rec.bind_vertex_buffers(
            0,
            &[(&self.vertices, 0), (&self.joints, 0), (&self.albedo, 0)],
        );
    }
}

/// The storage buffer the capture pipeline writes its skinned positions to (a `vec4` per
/// vertex), in host-readable memory so that `capture_positions` can read it after the fence.
fn capture_buffer(ctx: &Arc<Context>, mesh: &SkinnedMesh) -> RenderResult<Buffer> {
    Ok(Buffer::new(
        ctx,
        "captured positions",
        (mesh.vertices.len() * 16) as u64,
        vk::BufferUsageFlags::STORAGE_BUFFER,
        MemoryLocation::GpuToCpu,
    )?)
}

/// The stages that read the push constants (the ground, then the instance's first bone).
const PUSH_STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
);

/// What a palette source holds (the mesh's bones for each instance, a slice per frame in
/// flight) and where the shaders expect it (set 1, and the instance's first bone pushed at
/// `INSTANCE_PUSH_OFFSET`).
fn palette_spec(mesh: &SkinnedMesh, upload: &UploadOptions) -> PaletteSpec {
    PaletteSpec {
        entries: mesh.bone_count as u32,
        instances: upload.instances,
        frames: FRAMES_IN_FLIGHT as u32,
        set: PALETTE_SET,
        binding: BONES_BINDING,
        max_entries: MAX_BONES as u32,
        push_offset: INSTANCE_PUSH_OFFSET,
        push_stages: PUSH_STAGES,
    }
}

impl Deformation {
    /// The deformation `upload.strategy` names: a palette source for the GPU-skinning
    /// strategies, or for `cpu-skinning` a ring of skinned vertices (one slice per instance and
    /// frame in flight) with the rest vertices it skins from.
    fn new(
        ctx: &Arc<Context>,
        mesh: &SkinnedMesh,
        upload: &UploadOptions,
        palette_spec: PaletteSpec,
    ) -> RenderResult<Deformation> {
        Ok(if upload.strategy == UploadStrategy::CpuSkinning {
            let rest = mesh.rest_vertices();
            let per_instance = (rest.len() * std::mem::size_of::<SkinnedVertex>()) as u64;
            Deformation::Cpu(Box::new(CpuSkinning {
                stream: VertexStream::new(
                    ctx,
                    "cpu-skinned vertex ring",
                    per_instance,
                    upload.instances,
                    FRAMES_IN_FLIGHT as u32,
                )?,
                skinned: vec![SkinnedVertex::default(); rest.len() * upload.instances as usize],
                rest,
                threads: batch::default_threads(),
            }))
        } else {
            Deformation::Palette(palette::create(ctx, upload.strategy, palette_spec)?)
        })
    }

    /// The palette source when the GPU skins; none for `cpu-skinning`.
    fn palette_source(&self) -> Option<&dyn PaletteSource> {
        match self {
            Deformation::Palette(source) => Some(&**source),
            Deformation::Cpu(_) => None,
        }
    }
}

/// Descriptor set 0, the renderer's, with the layout and pool it comes from: the scene
/// uniforms (a dynamic uniform buffer: each frame in flight picks its slice of the ring by the
/// dynamic offset, so one set serves both) and the captured positions.
struct FrameSet {
    // The pool (which frees the set) drops before the layout the set was allocated with.
    set: vk::DescriptorSet,
    _pool: DescriptorPool,
    layout: DescriptorSetLayout,
}

impl FrameSet {
    fn new(ctx: &Arc<Context>, scene_ring: &UniformRing, capture: &Buffer) -> RenderResult<Self> {
        let layout = DescriptorSetLayout::new(
            ctx,
            "frame set layout",
            &[
                vk::DescriptorSetLayoutBinding::default()
                    .binding(SCENE_BINDING)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT),
                vk::DescriptorSetLayoutBinding::default()
                    .binding(CAPTURE_BINDING)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::VERTEX),
            ],
            vk::DescriptorSetLayoutCreateFlags::empty(),
        )?;
        let pool = DescriptorPool::new(
            ctx,
            "frame descriptors",
            1,
            &[
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
                    descriptor_count: 1,
                },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::STORAGE_BUFFER,
                    descriptor_count: 1,
                },
            ],
        )?;
        let set = pool.allocate("frame set", &layout)?;
        descriptor::write_buffer(
            ctx,
            set,
            SCENE_BINDING,
            vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
            scene_ring.buffer().raw(),
            0,
            scene_ring.slice_size(),
        );
        descriptor::write_buffer(
            ctx,
            set,
            CAPTURE_BINDING,
            vk::DescriptorType::STORAGE_BUFFER,
            capture.raw(),
            0,
            capture.size(),
        );
        Ok(FrameSet {
            set,
            _pool: pool,
            layout,
        })
    }
}

/// A pipeline layout that draws the mesh: set 0 the frame set, set 1 the palette's (none for
/// cpu-skinning), and the push constants (the ground, then the instance's first bone).
fn skinning_layout(
    ctx: &Arc<Context>,
    name: &str,
    frame_set: &DescriptorSetLayout,
    palette_set: Option<vk::DescriptorSetLayout>,
) -> RenderResult<PipelineLayout> {
    let push_range = [vk::PushConstantRange {
        stage_flags: PUSH_STAGES,
        offset: 0,
        size: PUSH_CONSTANT_BYTES,
    }];
    // Set 0 is the renderer's, set 1 the palette's (none for cpu-skinning).
    let mut set_layouts = vec![frame_set.raw()];
    set_layouts.extend(palette_set);
    Ok(PipelineLayout::new(ctx, name, &set_layouts, &push_range)?)
}

/// What the pass's own pipelines are made of: its shader modules, both vertex inputs (GPU
/// skinning's and cpu-skinning's), the mesh's cull mode and the depth format. The modules may
/// be destroyed once the pipelines exist, so this lives only through `with_upload`.
struct PipelineParts {
    /// The deformation's vertex shader: the palette source's, or `cpu_skinned.vert`.
    skin_vert: ShaderModule,
    shade_frag: ShaderModule,
    grid_vert: ShaderModule,
    grid_frag: ShaderModule,
    depth_format: vk::Format,
    skin_input: (
        [vk::VertexInputBindingDescription; 3],
        [vk::VertexInputAttributeDescription; 5],
    ),
    cpu_input: (
        [vk::VertexInputBindingDescription; 2],
        [vk::VertexInputAttributeDescription; 3],
    ),
    cull_mode: vk::CullModeFlags,
}

impl PipelineParts {
    fn new(
        ctx: &Arc<Context>,
        mesh: &SkinnedMesh,
        deformation: &Deformation,
    ) -> RenderResult<PipelineParts> {
        let vertex_spirv = match deformation {
            Deformation::Palette(source) => source.vertex_shader(),
            Deformation::Cpu(_) => shaders::CPU_SKINNED_VERT,
        };
        let skin_vert = ShaderModule::new(ctx, "skinning vertex shader", vertex_spirv)?;
        let shade_frag = ShaderModule::new(ctx, "shade.frag", shaders::SHADE_FRAG)?;
        let grid_vert = ShaderModule::new(ctx, "grid.vert", shaders::GRID_VERT)?;
        let grid_frag = ShaderModule::new(ctx, "grid.frag", shaders::GRID_FRAG)?;
        Ok(PipelineParts {
            skin_vert,
            shade_frag,
            grid_vert,
            grid_frag,
            depth_format: crate::gpu::image::depth_format(ctx)?,
            skin_input: skin_vertex_input(mesh.bone_count),
            cpu_input: cpu_vertex_input(),
            cull_mode: if mesh.cull_back_faces {
                vk::CullModeFlags::BACK
            } else {
                vk::CullModeFlags::NONE
            },
        })
    }

    /// The skinned mesh pipeline: the deformation's vertex shader and vertex input, lit by
    /// `shade.frag`, depth tested and written. The capture and compared pipelines are variants.
    fn mesh_desc<'a>(
        &'a self,
        layout: &'a PipelineLayout,
        deformation: &Deformation,
    ) -> GraphicsPipelineDesc<'a> {
        let (bindings, attributes): (
            &[vk::VertexInputBindingDescription],
            &[vk::VertexInputAttributeDescription],
        ) = match deformation {
            Deformation::Palette(_) => (&self.skin_input.0, &self.skin_input.1),
            Deformation::Cpu(_) => (&self.cpu_input.0, &self.cpu_input.1),
        };
        GraphicsPipelineDesc {
            name: "skinned mesh pipeline",
            layout,
            vertex: &self.skin_vert,
            fragment: &self.shade_frag,
            vertex_specialization: None,
            vertex_bindings: bindings,
            vertex_attributes: attributes,
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            cull_mode: self.cull_mode,
            depth_test: true,
            depth_write: true,
            color_format: COLOR_FORMAT,
            depth_format: self.depth_format,
            rasterizer_discard: false,
        }
    }

    /// The ground grid pipeline: a strip of 4 vertices made in `grid.vert` from the ground push
    /// constants, so it has no vertex input.
    fn grid_desc<'a>(&'a self, layout: &'a PipelineLayout) -> GraphicsPipelineDesc<'a> {
        GraphicsPipelineDesc {
            name: "ground grid pipeline",
            layout,
            vertex: &self.grid_vert,
            fragment: &self.grid_frag,
            vertex_specialization: None,
            vertex_bindings: &[],
            vertex_attributes: &[],
            topology: vk::PrimitiveTopology::TRIANGLE_STRIP,
            cull_mode: vk::CullModeFlags::NONE,
            depth_test: true,
            depth_write: true,
            color_format: COLOR_FORMAT,
            depth_format: self.depth_format,
            rasterizer_discard: false,
        }
    }
}

impl ComparePanel {
    /// The compared panel of `strategy`: its own palette source, a pipeline layout with that
    /// source's set 1, and the mesh pipeline `mesh_desc` describes with the source's vertex
    /// shader and the GPU-skinning vertex input (the first panel may be cpu-skinned).
    fn new(
        ctx: &Arc<Context>,
        strategy: UploadStrategy,
        palette_spec: PaletteSpec,
        frame_set: &DescriptorSetLayout,
        parts: &PipelineParts,
        mesh_desc: &GraphicsPipelineDesc<'_>,
    ) -> RenderResult<ComparePanel> {
        let source = palette::create(ctx, strategy, palette_spec)?;
        let layout = skinning_layout(
            ctx,
            "compared skinning layout",
            frame_set,
            Some(source.set_layout()),
        )?;
        let vert = ShaderModule::new(
            ctx,
            "compared skinning vertex shader",
            source.vertex_shader(),
        )?;
        let pipeline = Pipeline::graphics(
            ctx,
            &GraphicsPipelineDesc {
                name: "compared skinned mesh pipeline",
                layout: &layout,
                vertex: &vert,
                vertex_bindings: &parts.skin_input.0,
                vertex_attributes: &parts.skin_input.1,
                ..*mesh_desc
            },
        )?;
        Ok(ComparePanel {
            pipeline,
            layout,
            source,
        })
    }
}

/// The mesh pipeline with its shader's positions capture on, for `capture_positions`.
fn capture_pipeline(
    ctx: &Arc<Context>,
    deformation: &Deformation,
    mesh_desc: &GraphicsPipelineDesc<'_>,
) -> RenderResult<Option<Pipeline>> {
    // CAPTURE_POSITIONS (constant_id 0) = true: the same shader also stores its positions.
    // Only the GPU-skinning shaders have it; the CPU's positions are known on the host.
    Ok(match deformation {
        Deformation::Palette(_) => {
            let capture_on: vk::Bool32 = vk::TRUE;
            let spec_entries = [vk::SpecializationMapEntry {
                constant_id: 0,
                offset: 0,
                size: std::mem::size_of::<vk::Bool32>(),
            }];
            let spec_data = capture_on.to_ne_bytes();
            let spec = vk::SpecializationInfo::default()
                .map_entries(&spec_entries)
                .data(&spec_data);
            Some(Pipeline::graphics(
                ctx,
                &GraphicsPipelineDesc {
                    name: "skinned mesh capture pipeline",
                    vertex_specialization: Some(&spec),
                    ..*mesh_desc
                },
            )?)
        }
        Deformation::Cpu(_) => None,
    })
}

/// One panel's extent (the size the options ask for) and the whole target's: two panels side
/// by side with a compared panel, else one.
fn target_extents(
    options: &RendererOptions,
    compared: bool,
) -> RenderResult<(vk::Extent2D, vk::Extent2D)> {
    let panel = vk::Extent2D {
        width: options.width,
        height: options.height,
    };
    let panels = if compared { 2 } else { 1 };
    let extent = vk::Extent2D {
        width: options.width.checked_mul(panels).ok_or_else(|| {
            RenderError::Input(format!(
                "{panels} panels of width {} overflow",
                options.width
            ))
        })?,
        height: options.height,
    };
    Ok((panel, extent))
}

impl FrameSlot {
    /// Frame slot `slot`: its target and readback buffer at the whole target's `extent`, its
    /// timestamp pool (with `timestamps`), its command buffer and its fence.
    fn new(
        ctx: &Arc<Context>,
        pool: &CommandPool,
        slot: usize,
        extent: vk::Extent2D,
        timestamps: bool,
    ) -> RenderResult<FrameSlot> {
        let target = OffscreenTarget::new(
            ctx,
            &format!("frame {slot} target"),
            extent.width,
            extent.height,
        )?;
        let readback = Readback::new(ctx, &format!("frame {slot} readback"), target.extent())?;
        let timestamps = if timestamps {
            Some(TimestampPool::new(
                ctx,
                &format!("frame {slot} timestamps"),
                TIMESTAMPS,
            )?)
        } else {
            None
        };
        Ok(FrameSlot {
            cmd: pool.allocate(&format!("frame {slot} commands"))?,
            // Signalled at creation, so the first wait on each slot returns at once.
            fence: Fence::new(ctx, &format!("frame {slot} fence"), true)?,
            target,
            readback,
            timestamps,
            pending: None,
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
                self.frames[0].target.depth.format(),
                self.extent,
            )?)
        };
        Ok(())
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
                self.frames[0].target.depth.format(),
                FRAMES_IN_FLIGHT,
                capacity,
            )?),
        };
        Ok(())
    }

    pub fn bone_count(&self) -> usize {
        self.bone_count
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

    pub fn strategy(&self) -> UploadStrategy {
        match &self.deformation {
            Deformation::Palette(source) => source.strategy(),
            Deformation::Cpu(_) => UploadStrategy::CpuSkinning,
        }
    }

    /// The property flags of the memory the host writes each frame.
    pub fn upload_memory(&self) -> vk::MemoryPropertyFlags {
        match &self.deformation {
            Deformation::Palette(source) => source.memory_properties(),
            Deformation::Cpu(cpu) => cpu.stream.memory_properties(),
        }
    }

    /// Bytes the host writes per frame for `instances` instances (palettes or skinned vertices).
    pub fn bytes_per_frame(&self, instances: u32) -> u64 {
        match &self.deformation {
            Deformation::Palette(source) => source.bytes_per_frame(instances),
            Deformation::Cpu(cpu) => cpu.stream.bytes_per_frame(instances),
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
                self.prepare_and_submit(slot, i, false, |input| prepare(i, input))?;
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
        let mut timings = self.prepare_and_submit(slot, index, false, prepare)?;
        let started = Instant::now();
        self.frames[slot].fence.wait()?;
        timings.submit_wait += started.elapsed().as_secs_f64();
        self.frames[slot].pending = None;
        if let Some(pool) = &self.frames[slot].timestamps {
            let t = pool.read_nanoseconds()?;
            timings.gpu_transfer = Some((t[1] - t[0]).max(0.0) * 1e-9);
            timings.gpu_total = Some((t[2] - t[0]).max(0.0) * 1e-9);
        }
        Ok(timings)
    }

    /// Renders one frame with the capture pipeline and returns the skinned object-space positions
    /// the vertex shader computed, one per vertex (instance 0). With `cpu-skinning` they are the
    /// CPU's positions, the ones that are drawn.
    pub fn capture_positions(&mut self, palette: &[Mat4]) -> RenderResult<Vec<Vec4>> {
        if palette.len() != self.bone_count {
            return Err(RenderError::Input(format!(
                "{} palette entries for {} bones",
                palette.len(),
                self.bone_count
            )));
        }
        if let Deformation::Cpu(cpu) = &self.deformation {
            return Ok(cpu
                .rest
                .iter()
                .map(|v| Vec4::from_array(batch::skin_vertex_f32(v, palette).position))
                .collect());
        }
        let slot = 0;
        self.frames[slot].fence.wait()?;
        self.frames[slot].pending = None;
        self.prepare_and_submit(slot, 0, true, |input| {
            input.palette[..palette.len()].copy_from_slice(palette);
            input.instances = 1;
            input.view_proj = Mat4::IDENTITY;
            Ok(())
        })?;
        self.frames[slot].fence.wait()?;
        self.frames[slot].pending = None;
        let bytes = self.capture.read()?;
        let floats: &[f32] = bytemuck::cast_slice(bytes);
        Ok(floats.chunks_exact(4).map(Vec4::from_slice).collect())
    }

    /// Benchmark mode: the wall time (submit to fence, seconds) of drawing every vertex of the
    /// mesh `instances` times with rasterization discarded, so only vertex work counts. With
    /// `passthrough` the vertex shader is `mesh.vert` (no skinning) on the same vertex buffer.
    /// Needs a GPU-skinning strategy.
    pub fn time_vertex_stage(
        &mut self,
        passthrough: bool,
        instances: u32,
        repeats: usize,
    ) -> RenderResult<Vec<f64>> {
        let ctx = self.ctx.clone();
        let Deformation::Palette(source) = &mut self.deformation else {
            return Err(RenderError::Input(
                "vertex-stage timing compares GPU skinning with pass-through; cpu-skinning has no GPU skinning".into(),
            ));
        };
        let shader = if passthrough {
            ShaderModule::new(&ctx, "mesh.vert (timing)", shaders::MESH_VERT)?
        } else {
            ShaderModule::new(
                &ctx,
                "skinning vertex shader (timing)",
                source.vertex_shader(),
            )?
        };
        let frag = ShaderModule::new(&ctx, "shade.frag (timing)", shaders::SHADE_FRAG)?;
        let (bindings, skin_attributes) = skin_vertex_input(self.bone_count);
        let attributes: &[vk::VertexInputAttributeDescription] = if passthrough {
            &skin_attributes[..2]
        } else {
            &skin_attributes
        };
        let pipeline = Pipeline::graphics(
            &ctx,
            &GraphicsPipelineDesc {
                name: if passthrough {
                    "pass-through timing pipeline"
                } else {
                    "skinning timing pipeline"
                },
                layout: &self.pipeline_layout,
                vertex: &shader,
                fragment: &frag,
                vertex_specialization: None,
                vertex_bindings: &bindings,
                vertex_attributes: attributes,
                topology: vk::PrimitiveTopology::TRIANGLE_LIST,
                cull_mode: vk::CullModeFlags::NONE,
                depth_test: true,
                depth_write: true,
                color_format: COLOR_FORMAT,
                depth_format: self.frames[0].target.depth.format(),
                rasterizer_discard: true,
            },
        )?;
        let slot = 0;
        for frame in &mut self.frames {
            frame.fence.wait()?;
            frame.pending = None;
        }
        let ring_slot = slot as u32;
        source.write(ring_slot, &self.palette[..self.bone_count])?;
        let scene = SceneUniforms::lit(Mat4::IDENTITY, Mat4::IDENTITY);
        self.scene_ring
            .write(ring_slot, bytemuck::bytes_of(&scene))?;
        let scene_offset = [self.scene_ring.offset(ring_slot)];
        let mut seconds = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let frame = &self.frames[slot];
            frame.fence.reset()?;
            self.pool.record_with(frame.cmd, |rec| {
                source.record_transfers(rec, ring_slot)?;
                pass::begin_offscreen(rec.device(), rec.raw(), &frame.target, BACKGROUND);
                rec.bind_descriptor_sets(
                    &self.pipeline_layout,
                    0,
                    &[self.frame_set.set],
                    &scene_offset,
                );
                rec.bind_graphics_pipeline(&pipeline);
                self.mesh.bind_skinning_inputs(rec);
                source.bind_frame(rec, &self.pipeline_layout, ring_slot);
                source.bind_instance(rec, &self.pipeline_layout, ring_slot, 0)?;
                // Non-indexed: every vertex runs exactly once per instance.
                rec.draw(self.mesh.vertex_count, instances);
                pass::end_offscreen(rec.device(), rec.raw());
                Ok(())
            })?;
            let started = Instant::now();
            self.ctx.submit(frame.cmd, frame.fence.raw())?;
            frame.fence.wait()?;
            seconds.push(started.elapsed().as_secs_f64());
        }
        Ok(seconds)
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
        if let Some(index) = frame.pending.take() {
            if self.readback {
                let image = frame.readback.to_image()?;
                deliver(index, image)?;
            }
        }
        Ok(())
    }

    /// Lets `prepare` fill the frame's input, writes it for the GPU, records and submits.
    /// The slot's fence has signalled (the caller waited): its slices are free to overwrite.
    fn prepare_and_submit(
        &mut self,
        slot: usize,
        index: usize,
        capture: bool,
        prepare: impl FnOnce(&mut FrameInput<'_>) -> RenderResult<()>,
    ) -> RenderResult<FrameTimings> {
        let mut timings = FrameTimings::default();
        let started = Instant::now();
        self.overlay_geometry.clear();
        let mut input = FrameInput {
            palette: &mut self.palette,
            view_proj: Mat4::IDENTITY,
            ground: GroundPush::new(Vec3::ZERO, 0.0, 1.0, 1.0),
            draw_ground: true,
            instances: 1,
            overlay: &mut self.overlay_geometry,
        };
        prepare(&mut input)?;
        let (view_proj, ground, draw_ground) = (input.view_proj, input.ground, input.draw_ground);
        let instances = input.instances;
        if instances == 0 || instances > self.instances {
            return Err(RenderError::Input(format!(
                "a frame draws 1 to {} instances, not {instances}",
                self.instances
            )));
        }
        timings.prepare = started.elapsed().as_secs_f64();

        let ring_slot = slot as u32;
        self.write_deformation(ring_slot, instances, &mut timings)?;
        self.upload_seconds.push(timings.host_write);
        let mut scene = SceneUniforms::lit(view_proj, Mat4::IDENTITY);
        if self.colored {
            // A weight view: the vertex colours are the albedo, untinted.
            scene.base_color = glam::Vec4::ONE;
        }
        self.scene_ring
            .write(ring_slot, bytemuck::bytes_of(&scene))?;
        if let Some(overlay) = &mut self.overlay {
            if !capture {
                overlay.write(slot, &self.overlay_geometry)?;
            }
        }

        let recording = Instant::now();
        let frame = &self.frames[slot];
        frame.fence.reset()?;
        let draw = FrameDraw {
            slot,
            ring_slot,
            scene_offset: self.scene_ring.offset(ring_slot),
            ground,
            draw_ground,
            instances,
            capture,
        };
        self.pool
            .record_with(frame.cmd, |rec| self.record_frame(rec, index, &draw))?;
        timings.record = recording.elapsed().as_secs_f64();
        let submitting = Instant::now();
        self.ctx.submit(frame.cmd, frame.fence.raw())?;
        timings.submit_wait = submitting.elapsed().as_secs_f64();
        self.frames[slot].pending = Some(index);
        Ok(timings)
    }

    /// Writes the frame's palettes into `ring_slot` for the GPU (with cpu-skinning, skins the
    /// vertices and writes those instead), then the compared panel's, timing both.
    fn write_deformation(
        &mut self,
        ring_slot: u32,
        instances: u32,
        timings: &mut FrameTimings,
    ) -> RenderResult<()> {
        let palettes = &self.palette[..self.bone_count * instances as usize];
        match &mut self.deformation {
            Deformation::Palette(source) => {
                let upload = Instant::now();
                source.write(ring_slot, palettes)?;
                timings.host_write = upload.elapsed().as_secs_f64();
            }
            Deformation::Cpu(cpu) => {
                let skinning = Instant::now();
                let vertices = cpu.rest.len() * instances as usize;
                batch::skin_instances(
                    &cpu.rest,
                    palettes,
                    self.bone_count,
                    &mut cpu.skinned[..vertices],
                    batch::threads_for(vertices, cpu.threads),
                );
                timings.cpu_skinning = skinning.elapsed().as_secs_f64();
                let upload = Instant::now();
                cpu.stream
                    .write(ring_slot, bytemuck::cast_slice(&cpu.skinned[..vertices]))?;
                timings.host_write = upload.elapsed().as_secs_f64();
            }
        }
        if let Some(compare) = &mut self.compare {
            let upload = Instant::now();
            compare.source.write(ring_slot, palettes)?;
            timings.host_write += upload.elapsed().as_secs_f64();
        }
        Ok(())
    }
}

/// What recording one frame needs besides the renderer: the caller's input and the frame's
/// slot.
struct FrameDraw {
    slot: usize,
    /// The frame's slice of every ring (its slot).
    ring_slot: u32,
    /// The scene uniforms' dynamic offset: the frame's slice of the scene ring.
    scene_offset: u32,
    ground: GroundPush,
    draw_ground: bool,
    instances: u32,
    /// Recording for `capture_positions`: the capture pipeline, one panel, no ground, overlay,
    /// HUD or readback.
    capture: bool,
}

impl SkinnedRenderer {
    /// Records frame `index`: the palette transfers, the pass (each panel, then the HUD), the
    /// capture barrier or the readback copy, with timestamps around them when enabled.
    fn record_frame(
        &self,
        rec: &Recorder<'_>,
        index: usize,
        draw: &FrameDraw,
    ) -> Result<(), GpuError> {
        let frame = &self.frames[draw.slot];
        rec.begin_label(&format!("frame {index}"));
        if let Some(pool) = &frame.timestamps {
            rec.reset_queries(pool);
            rec.write_timestamp(vk::PipelineStageFlags2::TOP_OF_PIPE, pool, 0);
        }
        if let Deformation::Palette(source) = &self.deformation {
            rec.begin_label("palette transfers");
            source.record_transfers(rec, draw.ring_slot)?;
            rec.end_label();
        }
        if let Some(compare) = &self.compare {
            rec.begin_label("compared palette transfers");
            compare.source.record_transfers(rec, draw.ring_slot)?;
            rec.end_label();
        }
        if let Some(pool) = &frame.timestamps {
            rec.write_timestamp(vk::PipelineStageFlags2::ALL_COMMANDS, pool, 1);
        }
        pass::begin_offscreen(rec.device(), rec.raw(), &frame.target, BACKGROUND);
        let panels = if draw.capture { 1 } else { self.panels() };
        for panel in 0..panels {
            if panels > 1 {
                rec.begin_label(&format!("panel {panel}"));
                rec.set_viewport(self.panel_rect(panel));
            }
            self.record_panel(rec, panel, draw)?;
            if panels > 1 {
                rec.end_label();
            }
        }
        if let Some(hud) = &self.hud {
            if !draw.capture {
                rec.set_viewport(self.full_rect());
                hud.record(rec);
            }
        }
        pass::end_offscreen(rec.device(), rec.raw());
        if draw.capture {
            // The vertex shader's storage writes must reach the host after the fence.
            let barrier = [vk::BufferMemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::VERTEX_SHADER)
                .src_access_mask(vk::AccessFlags2::SHADER_STORAGE_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)
                .buffer(self.capture.raw())
                .offset(0)
                .size(vk::WHOLE_SIZE)];
            rec.buffer_barriers(&barrier);
        }
        if self.readback && !draw.capture {
            rec.begin_label("readback");
            frame
                .readback
                .record_copy(rec.device(), rec.raw(), &frame.target);
            rec.end_label();
        }
        if let Some(pool) = &frame.timestamps {
            rec.write_timestamp(vk::PipelineStageFlags2::ALL_COMMANDS, pool, 2);
        }
        rec.end_label();
        Ok(())
    }

    /// Records one panel, in the viewport the caller set: the ground grid, every instance of
    /// the mesh deformed by the renderer's deformation (panel 0) or the compared one (panel 1),
    /// and the overlay.
    fn record_panel(
        &self,
        rec: &Recorder<'_>,
        panel: u32,
        draw: &FrameDraw,
    ) -> Result<(), GpuError> {
        let compare = if panel == 0 {
            None
        } else {
            self.compare.as_ref()
        };
        let layout = compare.map_or(&self.pipeline_layout, |c| &c.layout);
        rec.bind_descriptor_sets(layout, 0, &[self.frame_set.set], &[draw.scene_offset]);
        rec.push_constants(layout, PUSH_STAGES, 0, bytemuck::bytes_of(&draw.ground));
        if !draw.capture && draw.draw_ground {
            rec.begin_label("ground grid");
            rec.bind_graphics_pipeline(&self.grid_pipeline);
            rec.draw(4, 1);
            rec.end_label();
        }
        rec.begin_label("skinned mesh");
        rec.bind_index_buffer(&self.mesh.indices, 0, vk::IndexType::UINT32);
        let pipeline = if draw.capture {
            self.capture_pipeline.as_ref().unwrap_or(&self.pipeline)
        } else {
            &self.pipeline
        };
        match (compare, &self.deformation) {
            (Some(compare), _) => {
                rec.bind_graphics_pipeline(&compare.pipeline);
                self.draw_palette_instances(rec, &*compare.source, layout, draw)?;
            }
            (None, Deformation::Palette(source)) => {
                rec.bind_graphics_pipeline(pipeline);
                self.draw_palette_instances(rec, &**source, layout, draw)?;
            }
            (None, Deformation::Cpu(cpu)) => {
                rec.bind_graphics_pipeline(pipeline);
                rec.bind_vertex_buffers(1, &[(&self.mesh.albedo, 0)]);
                for instance in 0..draw.instances {
                    cpu.stream.bind_instance(rec, 0, draw.ring_slot, instance);
                    rec.draw_indexed(self.mesh.index_count, 1);
                }
            }
        }
        rec.end_label();
        if let Some(overlay) = self.overlay.as_ref().filter(|_| !draw.capture) {
            overlay.record(rec, draw.slot);
        }
        Ok(())
    }

    /// Draws every instance with `source`'s palettes; the pipeline and index buffer are bound.
    fn draw_palette_instances(
        &self,
        rec: &Recorder<'_>,
        source: &dyn PaletteSource,
        layout: &PipelineLayout,
        draw: &FrameDraw,
    ) -> Result<(), GpuError> {
        self.mesh.bind_skinning_inputs(rec);
        source.bind_frame(rec, layout, draw.ring_slot);
        for instance in 0..draw.instances {
            source.bind_instance(rec, layout, draw.ring_slot, instance)?;
            rec.draw_indexed(self.mesh.index_count, 1);
        }
        Ok(())
    }

    /// Panel `panel`'s part of the target.
    fn panel_rect(&self, panel: u32) -> vk::Rect2D {
        vk::Rect2D {
            offset: vk::Offset2D {
                x: (panel * self.panel.width) as i32,
                y: 0,
            },
            extent: self.panel,
        }
    }

    fn full_rect(&self) -> vk::Rect2D {
        vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: self.extent,
        }
    }
}

/// Timestamps per frame: start, after the transfers, after the pass (and readback).
const TIMESTAMPS: u32 = 3;

impl Drop for SkinnedRenderer {
    fn drop(&mut self) {
        // Nothing may be destroyed while a frame is still in flight.
        let _ = self.ctx.wait_idle();
    }
}

fn attribute(
    location: u32,
    binding: u32,
    format: vk::Format,
    offset: usize,
) -> vk::VertexInputAttributeDescription {
    vk::VertexInputAttributeDescription {
        location,
        binding,
        format,
        offset: offset as u32,
    }
}
