//! The steps of `SkinnedRenderer::with_upload`, in the order it takes them: each creates one
//! group of Vulkan objects and says why.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::formats::gltf::{Filter, Filters, Wrap};
use crate::gpu::buffer::Buffer;
use crate::gpu::command::{CommandPool, Fence};
use crate::gpu::compute_skin::{ComputeSkin, SkinInputs};
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use crate::gpu::image::Scope;
use crate::gpu::image::{RenderTarget, TargetFormats};
use crate::gpu::palette::{self, Palette, PaletteSource, PaletteSpec, VertexStream};
use crate::gpu::pipeline::{GraphicsPipelineDesc, Pipeline, PipelineLayout, VertexStage};
use crate::gpu::query::TimestampPool;
use crate::gpu::readback::Readback;
use crate::gpu::recorder::Recorder;
use crate::gpu::ring::UniformRing;
use crate::gpu::shaders::{self, ShaderModule};
use crate::gpu::texture::{Sampling, Texture};
use crate::gpu::upload::{StaticUse, as_bytes, upload_static};
use crate::gpu::{Context, GpuError};
use crate::render::error::{RenderError, RenderResult};
use crate::render::layout::{
    BASE_COLOR_TEXTURE_BINDING, BONES_BINDING, CAPTURE_BINDING, INSTANCE_PUSH_OFFSET, MAX_BONES,
    PALETTE_SET, PUSH_CONSTANT_BYTES, SCENE_BINDING,
};
use crate::render::upload::UploadPath;
use crate::skin::batch::{self, SkinnedVertex};

use super::shadow::ShadowSetLayouts;
use super::{
    ComparePanel, CpuSkinning, Deformation, FRAMES_IN_FLIGHT, FrameSlot, OffscreenOutput,
    RendererOptions, SkinnedMesh, SurfaceVertex, TIMESTAMPS, UploadOptions, cpu_vertex_input,
    joint_format, skin_vertex_input,
};

/// The palettes the upload options name: the first panel's (none when the CPU skins) and the
/// compared panel's.
pub(super) struct Palettes {
    pub(super) first: Option<Palette>,
    pub(super) compared: Option<Palette>,
}

/// Rejects what the renderer cannot draw before any Vulkan object exists: an empty or
/// inconsistent mesh, a skeleton the palette cannot hold, no instances, a skinning method the
/// upload path cannot carry, and strategies or shader features the device lacks. Returns the
/// palettes to create.
pub(super) fn check_inputs(
    ctx: &Context,
    mesh: &SkinnedMesh,
    upload: &UploadOptions,
) -> RenderResult<Palettes> {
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
    // A uniform-block palette holds at most MAX_BONES (the palette sources refuse more, naming
    // the strategy); storage-buffer palettes have no such bound (docs/gltf.md, "Import": large
    // glTF rigs fall back to one).
    if mesh.bone_count == 0 {
        return Err(RenderError::Input(format!(
            "the skeleton has no bones; the palette holds 1 to {MAX_BONES} (MAX_BONES in shaders/layout.glsl) in a uniform block, more in a storage buffer"
        )));
    }
    if !mesh.second.is_empty() && mesh.second.len() != mesh.vertices.len() {
        return Err(RenderError::Input(format!(
            "{} second influence sets for {} vertices",
            mesh.second.len(),
            mesh.vertices.len()
        )));
    }
    if let Some(j) = mesh
        .joints
        .iter()
        .flatten()
        .chain(mesh.second.iter().flat_map(|s| &s.joints))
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
    if let Some(reason) = upload.upload.unsupported_reason(ctx) {
        return Err(RenderError::Gpu(GpuError::Unsupported(reason)));
    }
    let first = upload
        .upload
        .palette(upload.skinning)
        .map_err(RenderError::Input)?;
    // The compared panel travels the same upload path, checked against the device above.
    let compared = match upload.compare {
        None => None,
        Some(skinning) => Some(
            upload
                .upload
                .palette(skinning)
                .map_err(RenderError::Input)?
                .ok_or_else(|| {
                    RenderError::Input(
                        "the compared panel skins in the vertex shader; cpu-skinning and compute-skin cannot be compared"
                            .into(),
                    )
                })?,
        ),
    };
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
    if !mesh.uvs.is_empty() && mesh.uvs.len() != mesh.vertices.len() {
        return Err(RenderError::Input(format!(
            "{} texture coordinates for {} vertices",
            mesh.uvs.len(),
            mesh.vertices.len()
        )));
    }
    Ok(Palettes { first, compared })
}

/// The mesh's static buffers, uploaded once to device-local memory: the vertex streams the
/// GPU-skinning shaders read (rest vertices, joints, albedo) and the triangles.
pub(super) struct MeshBuffers {
    /// `SkinVertex`es: binding 0 of the GPU-skinning pipelines.
    pub(super) vertices: Buffer,
    /// The joint indices of each vertex, 8 or 16 bits each (`joint_format`): binding 1.
    pub(super) joints: Buffer,
    pub(super) indices: Buffer,
    /// Per-vertex albedo (white unless a weight view colours the mesh) and base-colour
    /// texture coordinate, `SurfaceVertex`es.
    pub(super) albedo: Buffer,
    /// The second influence set (`SecondInfluences`), binding 3, for an 8-influence mesh.
    pub(super) second: Option<Buffer>,
    pub(super) vertex_count: u32,
    pub(super) index_count: u32,
    /// 32-bit words of one vertex's joints: 1 (8-bit indices) or 2 (16-bit).
    pub(super) joint_words: u32,
}

/// Each vertex's albedo (the mesh's colours, or white) and texture coordinate (untextured
/// without any).
fn mesh_albedo(mesh: &SkinnedMesh) -> Vec<SurfaceVertex> {
    (0..mesh.vertices.len())
        .map(|v| SurfaceVertex {
            albedo: mesh.colors.get(v).copied().unwrap_or([255; 4]),
            uv: mesh.uvs.get(v).copied().unwrap_or([0.0; 3]),
        })
        .collect()
}

/// The mesh's base-colour texture on the GPU, with its mip chain; a 1×1 white one without a
/// texture, so the shading is the factor alone and one pipeline serves both.
pub(super) fn mesh_texture(
    ctx: &Arc<Context>,
    pool: &CommandPool,
    mesh: &SkinnedMesh,
) -> RenderResult<Texture> {
    let address = |w: Wrap| match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    let filter = |f: Filter| match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    };
    let mipmap = |f: Filter| match f {
        Filter::Nearest => vk::SamplerMipmapMode::NEAREST,
        Filter::Linear => vk::SamplerMipmapMode::LINEAR,
    };
    let sampling = |wrap: [Wrap; 2], filters: Filters| Sampling {
        address: wrap.map(address),
        magnify: filter(filters.magnify),
        minify: filter(filters.minify),
        mipmap: filters.mipmap.map(mipmap),
    };
    Ok(match &mesh.texture {
        Some(t) => Texture::upload(
            ctx,
            pool,
            &format!("base colour texture {}", t.name),
            (t.texels.width, t.texels.height),
            &t.texels.rgba,
            sampling(t.wrap, t.filters),
        )?,
        None => Texture::upload(
            ctx,
            pool,
            "white base colour texture",
            (1, 1),
            &[255; 4],
            sampling([Wrap::Repeat; 2], Filters::default()),
        )?,
    })
}

/// A device-local buffer of vertex data that the vertex input fetches and the compute
/// pre-skinning (compute-skin) reads as storage.
fn upload_skin_stream(
    ctx: &Arc<Context>,
    pool: &CommandPool,
    name: &str,
    bytes: &[u8],
) -> RenderResult<Buffer> {
    let used = StaticUse {
        usage: vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::STORAGE_BUFFER,
        reader: Scope(
            vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT
                | vk::PipelineStageFlags2::COMPUTE_SHADER,
            vk::AccessFlags2::VERTEX_ATTRIBUTE_READ | vk::AccessFlags2::SHADER_STORAGE_READ,
        ),
    };
    Ok(upload_static(ctx, pool, name, bytes, used)?)
}

impl MeshBuffers {
    /// Uploads `mesh` through `pool`'s transfers; the joints are narrowed to 8 bits where the
    /// palette allows it, and a mesh without colours gets white albedo.
    pub(super) fn upload(
        ctx: &Arc<Context>,
        pool: &CommandPool,
        mesh: &SkinnedMesh,
    ) -> RenderResult<Self> {
        let vertices = upload_skin_stream(ctx, pool, "skinned vertices", as_bytes(&mesh.vertices))?;
        let (_, joint_stride) = joint_format(mesh.bone_count);
        let joint_bytes: Vec<u8> = if joint_stride == 4 {
            mesh.joints
                .iter()
                .flat_map(|j| j.map(|x| x as u8))
                .collect()
        } else {
            as_bytes(&mesh.joints).to_vec()
        };
        let joints = upload_skin_stream(ctx, pool, "skinned joints", &joint_bytes)?;
        let albedo = upload_static(
            ctx,
            pool,
            "vertex albedo",
            as_bytes(&mesh_albedo(mesh)),
            StaticUse::VERTICES,
        )?;
        let second = if mesh.second.is_empty() {
            None
        } else {
            Some(upload_skin_stream(
                ctx,
                pool,
                "second influences",
                as_bytes(&mesh.second),
            )?)
        };
        let indices = upload_static(
            ctx,
            pool,
            "skinned indices",
            as_bytes(&mesh.indices),
            StaticUse::INDICES,
        )?;
        Ok(MeshBuffers {
            vertices,
            joints,
            indices,
            albedo,
            second,
            vertex_count: mesh.vertices.len() as u32,
            index_count: mesh.indices.len() as u32,
            joint_words: joint_stride / 4,
        })
    }

    /// Binds the vertex streams of the GPU-skinning shaders (`skin_vertex_input`): three, and
    /// the second influence set as the fourth for an 8-influence mesh.
    pub(super) fn bind_skinning_inputs(&self, rec: &Recorder<'_>) {
        let mut streams = vec![(&self.vertices, 0), (&self.joints, 0), (&self.albedo, 0)];
        if let Some(second) = &self.second {
            streams.push((second, 0));
        }
        rec.bind_vertex_buffers(0, &streams);
    }
}

/// The storage buffer the capture pipeline writes its skinned positions to (a `vec4` per
/// vertex), in host-readable memory so that `capture_positions` can read it after the fence.
pub(super) fn capture_buffer(ctx: &Arc<Context>, mesh: &SkinnedMesh) -> RenderResult<Buffer> {
    Ok(Buffer::new(
        ctx,
        "captured positions",
        (mesh.vertices.len() * 16) as u64,
        vk::BufferUsageFlags::STORAGE_BUFFER,
        MemoryLocation::GpuToCpu,
    )?)
}

/// The stages that read the push constants (the ground, then the instance's first bone).
pub(super) const PUSH_STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
);

/// What a palette source holds (the mesh's bones for each instance, a slice per frame in
/// flight) and where the shaders expect it (set 1, and the instance's first bone pushed at
/// `INSTANCE_PUSH_OFFSET`).
pub(super) fn palette_spec(mesh: &SkinnedMesh, upload: &UploadOptions) -> PaletteSpec {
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
    /// The deformation that uploads `palette` (GPU skinning); with none, the compute
    /// pre-skinning of `buffers` (`compute-skin`) or a ring of CPU-skinned vertices (one slice
    /// per instance and frame in flight) with the rest vertices it skins from (`cpu-skinning`).
    pub(super) fn new(
        ctx: &Arc<Context>,
        pool: &CommandPool,
        mesh: &SkinnedMesh,
        buffers: &MeshBuffers,
        upload: &UploadOptions,
        palette: Option<Palette>,
        palette_spec: PaletteSpec,
    ) -> RenderResult<Deformation> {
        Ok(if let Some(palette) = palette {
            Deformation::Palette(palette::create(ctx, palette, palette_spec)?)
        } else if upload.upload == UploadPath::ComputeSkin {
            let albedo = mesh_albedo(mesh);
            let inputs = SkinInputs {
                rest: &buffers.vertices,
                joints: &buffers.joints,
                vertex_count: buffers.vertex_count,
                joint_words: buffers.joint_words,
                second: buffers.second.as_ref(),
                indices: &mesh.indices,
                companion: as_bytes(&albedo),
            };
            Deformation::Compute(Box::new(ComputeSkin::new(
                ctx,
                pool,
                &inputs,
                &palette_spec,
            )?))
        } else {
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
        })
    }

    /// The palette source when the GPU skins; none for `cpu-skinning`.
    pub(super) fn palette_source(&self) -> Option<&dyn PaletteSource> {
        match self {
            Deformation::Palette(source) => Some(&**source),
            Deformation::Cpu(_) | Deformation::Compute(_) => None,
        }
    }
}

/// Descriptor set 0, the renderer's, with the layout and pool it comes from: the scene
/// uniforms (a dynamic uniform buffer: each frame in flight picks its slice of the ring by the
/// dynamic offset, so one set serves both), the captured positions and the base-colour texture.
pub(super) struct FrameSet {
    // The pool (which frees the set) drops before the layout the set was allocated with.
    pub(super) set: vk::DescriptorSet,
    pub(super) _pool: DescriptorPool,
    pub(super) layout: DescriptorSetLayout,
}

impl FrameSet {
    pub(super) fn new(
        ctx: &Arc<Context>,
        scene_ring: &UniformRing,
        capture: &Buffer,
        texture: &Texture,
    ) -> RenderResult<Self> {
        let (set, pool, layout) = descriptor::single_set(
            ctx,
            "frame",
            &[
                descriptor::layout_binding(
                    SCENE_BINDING,
                    vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                ),
                descriptor::layout_binding(
                    CAPTURE_BINDING,
                    vk::DescriptorType::STORAGE_BUFFER,
                    vk::ShaderStageFlags::VERTEX,
                ),
                descriptor::layout_binding(
                    BASE_COLOR_TEXTURE_BINDING,
                    vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    vk::ShaderStageFlags::FRAGMENT,
                ),
            ],
        )?;
        descriptor::write_sampled_image(
            ctx,
            set,
            BASE_COLOR_TEXTURE_BINDING,
            texture.view(),
            texture.sampler(),
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        );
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
/// cpu-skinning), with shadows set 2 the shadow map's, and the push constants (the ground, then
/// the instance's first bone).
pub(super) fn skinning_layout(
    ctx: &Arc<Context>,
    name: &str,
    frame_set: &DescriptorSetLayout,
    palette_set: Option<vk::DescriptorSetLayout>,
    shadow: Option<&ShadowSetLayouts>,
) -> RenderResult<PipelineLayout> {
    let push_range = [vk::PushConstantRange {
        stage_flags: PUSH_STAGES,
        offset: 0,
        size: PUSH_CONSTANT_BYTES,
    }];
    // Set 0 is the renderer's, set 1 the palette's (none for cpu-skinning: an empty layout
    // holds its place when set 2 follows), set 2 the shadow map's.
    let mut set_layouts = vec![frame_set.raw()];
    match (palette_set, shadow) {
        (Some(palette), _) => set_layouts.push(palette),
        (None, Some(shadow)) => set_layouts.push(shadow.placeholder.raw()),
        (None, None) => {}
    }
    if let Some(shadow) = shadow {
        set_layouts.push(shadow.shadow.raw());
    }
    Ok(PipelineLayout::new(ctx, name, &set_layouts, &push_range)?)
}

/// What the pass's own pipelines are made of: its shader modules, both vertex inputs (GPU
/// skinning's and cpu-skinning's), the mesh's cull mode and the target's formats. The modules may
/// be destroyed once the pipelines exist, so this lives only through `with_upload`.
pub(super) struct PipelineParts {
    /// The deformation's vertex shader: the palette source's, or `cpu_skinned.vert`.
    pub(super) skin_vert: ShaderModule,
    pub(super) shade_frag: ShaderModule,
    pub(super) grid_vert: ShaderModule,
    pub(super) grid_frag: ShaderModule,
    /// With shadows, the fragment shaders that sample the shadow map (`shade_shadowed.frag`,
    /// `grid_shadowed.frag`), in place of `shade_frag` and `grid_frag`.
    pub(super) shadowed_frags: Option<(ShaderModule, ShaderModule)>,
    /// The attachment formats of the target the pipelines draw into.
    pub(super) formats: TargetFormats,
    pub(super) skin_input: (
        Vec<vk::VertexInputBindingDescription>,
        Vec<vk::VertexInputAttributeDescription>,
    ),
    pub(super) cpu_input: (
        [vk::VertexInputBindingDescription; 2],
        [vk::VertexInputAttributeDescription; 4],
    ),
    pub(super) cull_mode: vk::CullModeFlags,
}

/// The vertex shader that skins with `source`'s palette: its 8-influence variant for a mesh
/// with a second influence set (`UploadOptions::influences` sent every other mesh to the
/// 4-influence paths before this).
fn skin_shader(source: &dyn PaletteSource, eight: bool) -> RenderResult<&'static [u8]> {
    if !eight {
        return Ok(source.vertex_shader());
    }
    let props = source.palette().properties();
    props.shader8.ok_or_else(|| {
        RenderError::Input(format!(
            "{} blends 4 influences a vertex; the mesh holds 8",
            props.name
        ))
    })
}

impl PipelineParts {
    pub(super) fn new(
        ctx: &Arc<Context>,
        mesh: &SkinnedMesh,
        deformation: &Deformation,
        formats: TargetFormats,
        shadows: bool,
    ) -> RenderResult<PipelineParts> {
        let eight = !mesh.second.is_empty();
        let vertex_spirv = match deformation {
            Deformation::Palette(source) => skin_shader(&**source, eight)?,
            Deformation::Cpu(_) | Deformation::Compute(_) => shaders::CPU_SKINNED_VERT,
        };
        let skin_vert = ShaderModule::new(ctx, "skinning vertex shader", vertex_spirv)?;
        let shade_frag =
            ShaderModule::new(ctx, "shade_textured.frag", shaders::SHADE_TEXTURED_FRAG)?;
        let grid_vert = ShaderModule::new(ctx, "grid.vert", shaders::GRID_VERT)?;
        let grid_frag = ShaderModule::new(ctx, "grid.frag", shaders::GRID_FRAG)?;
        let shadowed_frags = if shadows {
            Some((
                ShaderModule::new(ctx, "shade_shadowed.frag", shaders::SHADE_SHADOWED_FRAG)?,
                ShaderModule::new(ctx, "grid_shadowed.frag", shaders::GRID_SHADOWED_FRAG)?,
            ))
        } else {
            None
        };
        Ok(PipelineParts {
            skin_vert,
            shade_frag,
            grid_vert,
            grid_frag,
            shadowed_frags,
            formats,
            skin_input: skin_vertex_input(mesh.bone_count, eight),
            cpu_input: cpu_vertex_input(),
            cull_mode: if mesh.cull_back_faces {
                vk::CullModeFlags::BACK
            } else {
                vk::CullModeFlags::NONE
            },
        })
    }

    /// The skinned mesh pipeline: the deformation's vertex shader and vertex input, lit by
    /// `shade.frag` (`shade_shadowed.frag` with shadows), depth tested and written. The capture,
    /// compared and shadow pipelines are variants.
    pub(super) fn mesh_desc<'a>(
        &'a self,
        layout: &'a PipelineLayout,
        deformation: &Deformation,
    ) -> GraphicsPipelineDesc<'a> {
        let (bindings, attributes): (
            &[vk::VertexInputBindingDescription],
            &[vk::VertexInputAttributeDescription],
        ) = match deformation {
            Deformation::Palette(_) => (&self.skin_input.0, &self.skin_input.1),
            Deformation::Cpu(_) | Deformation::Compute(_) => (&self.cpu_input.0, &self.cpu_input.1),
        };
        GraphicsPipelineDesc {
            name: "skinned mesh pipeline",
            layout,
            vertex: VertexStage {
                shader: &self.skin_vert,
                specialization: None,
                bindings,
                attributes,
            },
            fragment: self
                .shadowed_frags
                .as_ref()
                .map_or(&self.shade_frag, |f| &f.0),
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            cull_mode: self.cull_mode,
            depth_test: true,
            depth_write: true,
            color_format: self.formats.color,
            depth_format: self.formats.depth,
            rasterizer_discard: false,
        }
    }

    /// The ground grid pipeline: a strip of 4 vertices made in `grid.vert` from the ground push
    /// constants, so it has no vertex input.
    pub(super) fn grid_desc<'a>(&'a self, layout: &'a PipelineLayout) -> GraphicsPipelineDesc<'a> {
        GraphicsPipelineDesc {
            name: "ground grid pipeline",
            layout,
            vertex: VertexStage {
                shader: &self.grid_vert,
                specialization: None,
                bindings: &[],
                attributes: &[],
            },
            fragment: self
                .shadowed_frags
                .as_ref()
                .map_or(&self.grid_frag, |f| &f.1),
            topology: vk::PrimitiveTopology::TRIANGLE_STRIP,
            cull_mode: vk::CullModeFlags::NONE,
            depth_test: true,
            depth_write: true,
            color_format: self.formats.color,
            depth_format: self.formats.depth,
            rasterizer_discard: false,
        }
    }
}

impl ComparePanel {
    /// The compared panel of `palette`: its own palette source, a pipeline layout with that
    /// source's set 1, and the mesh pipeline `mesh_desc` describes with the source's vertex
    /// shader and the GPU-skinning vertex input (the first panel may be cpu-skinned).
    pub(super) fn new(
        ctx: &Arc<Context>,
        palette: Palette,
        palette_spec: PaletteSpec,
        frame_set: &DescriptorSetLayout,
        parts: &PipelineParts,
        mesh_desc: &GraphicsPipelineDesc<'_>,
        shadow: Option<&ShadowSetLayouts>,
    ) -> RenderResult<ComparePanel> {
        let source = palette::create(ctx, palette, palette_spec)?;
        let layout = skinning_layout(
            ctx,
            "compared skinning layout",
            frame_set,
            Some(source.set_layout()),
            shadow,
        )?;
        // The second set of the vertex input is there only for an 8-influence shader.
        let eight = parts.skin_input.0.len() > 3;
        let vert = ShaderModule::new(
            ctx,
            "compared skinning vertex shader",
            skin_shader(&*source, eight)?,
        )?;
        let desc = GraphicsPipelineDesc {
            name: "compared skinned mesh pipeline",
            layout: &layout,
            vertex: VertexStage {
                shader: &vert,
                bindings: &parts.skin_input.0,
                attributes: &parts.skin_input.1,
                ..mesh_desc.vertex
            },
            ..*mesh_desc
        };
        let pipeline = Pipeline::graphics(ctx, &desc)?;
        let shadow_pipeline = match shadow {
            None => None,
            Some(shadow) => Some(shadow.pipeline(ctx, "compared shadow map pipeline", &desc)?),
        };
        Ok(ComparePanel {
            pipeline,
            shadow_pipeline,
            layout,
            source,
        })
    }
}

/// The mesh pipeline with its shader's positions capture on, for `capture_positions`. It is
/// shaded without shadows whatever the options: a capture draws no shadow pass.
pub(super) fn capture_pipeline(
    ctx: &Arc<Context>,
    deformation: &Deformation,
    mesh_desc: &GraphicsPipelineDesc<'_>,
    parts: &PipelineParts,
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
                    vertex: VertexStage {
                        specialization: Some(&spec),
                        ..mesh_desc.vertex
                    },
                    fragment: &parts.shade_frag,
                    ..*mesh_desc
                },
            )?)
        }
        Deformation::Cpu(_) | Deformation::Compute(_) => None,
    })
}

/// One panel's extent (the size the options ask for) and the whole target's: two panels side
/// by side with a compared panel, else one.
pub(super) fn target_extents(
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
    /// Frame slot `slot`: its timestamp pool (with `timestamps`), its command buffer and its
    /// fence.
    pub(super) fn new(
        ctx: &Arc<Context>,
        pool: &CommandPool,
        slot: usize,
        timestamps: bool,
    ) -> RenderResult<FrameSlot> {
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
            timestamps,
            pending: None,
            submitted: false,
        })
    }
}

impl OffscreenOutput {
    /// Slot `slot`'s offscreen target and readback buffer, at the whole target's `extent`.
    pub(super) fn new(
        ctx: &Arc<Context>,
        slot: usize,
        extent: vk::Extent2D,
    ) -> RenderResult<OffscreenOutput> {
        let target = RenderTarget::offscreen(
            ctx,
            &format!("frame {slot} target"),
            extent.width,
            extent.height,
        )?;
        let readback = Readback::new(ctx, &format!("frame {slot} readback"), target.extent())?;
        Ok(OffscreenOutput { target, readback })
    }
}
