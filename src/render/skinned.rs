//! The skinned-mesh pass: the character, skinned in the vertex shader from a per-frame bone
//! palette, over a ground grid, with two frames in flight and overlapped readback.
//!
//! Per frame `i` (slot `i % 2`):
//! 1. wait for the slot's fence: the GPU is done with frame `i - 2`, so its palette slice, its
//!    target and its readback buffer may be reused;
//! 2. hand frame `i - 2`'s pixels, now in the slot's readback buffer, to the caller (who passes
//!    them to the PNG worker), so encoding overlaps rendering;
//! 3. write frame `i`'s palette and scene uniforms into the slot's ring slices;
//! 4. record the pass (grid, mesh) and the copy to the readback buffer, submit with the fence.

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use gpu_allocator::MemoryLocation;

use crate::gpu::buffer::Buffer;
use crate::gpu::command::{CommandPool, Fence};
use crate::gpu::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use crate::gpu::image::{COLOR_FORMAT, OffscreenTarget};
use crate::gpu::pass::{self, Readback};
use crate::gpu::pipeline::{GraphicsPipelineDesc, Pipeline, PipelineLayout};
use crate::gpu::ring::UniformRing;
use crate::gpu::shaders::{self, ShaderModule};
use crate::gpu::upload::{as_bytes, upload_static};
use crate::gpu::{Context, GpuError};

use super::error::{RenderError, RenderResult};
use super::layout::{BONES_BINDING, CAPTURE_BINDING, MAX_BONES, PALETTE_BYTES, SCENE_BINDING};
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
    /// Fill `palette[..bone_count]` with the skinning matrices of the frame.
    pub palette: &'a mut [Mat4],
    pub view_proj: Mat4,
    pub ground: GroundPush,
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
    /// The output frame whose pixels this slot's readback buffer will hold once the fence signals.
    pending: Option<usize>,
}

pub struct SkinnedRenderer {
    ctx: Arc<Context>,
    // Declared in creation order; Drop waits for the GPU, then fields drop top to bottom, which
    // is fine because none of them depends on a later one.
    frames: Vec<FrameSlot>,
    pipeline: Pipeline,
    capture_pipeline: Option<Pipeline>,
    grid_pipeline: Pipeline,
    pipeline_layout: PipelineLayout,
    set: vk::DescriptorSet,
    _descriptor_pool: DescriptorPool,
    _set_layout: DescriptorSetLayout,
    scene_ring: UniformRing,
    bones_ring: UniformRing,
    capture: Buffer,
    vertex_buffer: Buffer,
    joint_buffer: Buffer,
    index_buffer: Buffer,
    index_count: u32,
    vertex_count: u32,
    bone_count: usize,
    palette: Vec<Mat4>,
    pool: CommandPool,
    extent: vk::Extent2D,
    readback: bool,
    /// Seconds each frame's palette write (host copy + flush) took, for the benchmark.
    upload_seconds: Vec<f64>,
}

/// Options of a renderer.
#[derive(Clone, Copy, Debug)]
pub struct RendererOptions {
    pub width: u32,
    pub height: u32,
    /// Copy every frame back to the host (off only for render-only benchmarks).
    pub readback: bool,
}

impl SkinnedRenderer {
    pub fn new(
        ctx: &Arc<Context>,
        mesh: &SkinnedMesh,
        options: RendererOptions,
    ) -> RenderResult<SkinnedRenderer> {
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
        let range = ctx.limits().max_uniform_buffer_range as usize;
        if PALETTE_BYTES > range {
            return Err(RenderError::Gpu(GpuError::Unsupported(format!(
                "the bone palette needs {PALETTE_BYTES} bytes of uniform range, but this device's maxUniformBufferRange is {range}"
            ))));
        }
        if !ctx.info().vertex_stores {
            return Err(RenderError::Gpu(GpuError::Unsupported(
                "the device lacks vertexPipelineStoresAndAtomics, which the skinning shader's capture path needs".into(),
            )));
        }
        let pool = CommandPool::new(ctx, "skinned renderer commands")?;
        let vertex_buffer = upload_static(
            ctx,
            &pool,
            "skinned vertices",
            as_bytes(&mesh.vertices),
            vk::BufferUsageFlags::VERTEX_BUFFER,
            vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT,
            vk::AccessFlags2::VERTEX_ATTRIBUTE_READ,
        )?;
        let (joint_format, joint_stride) = joint_format(mesh.bone_count);
        let joint_bytes: Vec<u8> = if joint_stride == 4 {
            mesh.joints
                .iter()
                .flat_map(|j| j.map(|x| x as u8))
                .collect()
        } else {
            as_bytes(&mesh.joints).to_vec()
        };
        let joint_buffer = upload_static(
            ctx,
            &pool,
            "skinned joints",
            &joint_bytes,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT,
            vk::AccessFlags2::VERTEX_ATTRIBUTE_READ,
        )?;
        let index_buffer = upload_static(
            ctx,
            &pool,
            "skinned indices",
            as_bytes(&mesh.indices),
            vk::BufferUsageFlags::INDEX_BUFFER,
            vk::PipelineStageFlags2::INDEX_INPUT,
            vk::AccessFlags2::INDEX_READ,
        )?;
        let capture = Buffer::new(
            ctx,
            "captured positions",
            (mesh.vertices.len() * 16) as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            MemoryLocation::GpuToCpu,
        )?;
        let slots = FRAMES_IN_FLIGHT as u32;
        let scene_ring = UniformRing::new(
            ctx,
            "scene uniforms ring",
            std::mem::size_of::<SceneUniforms>() as u64,
            slots,
            vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
        )?;
        let bones_ring = UniformRing::new(
            ctx,
            "bone palette ring",
            PALETTE_BYTES as u64,
            slots,
            vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
        )?;

        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let set_layout = DescriptorSetLayout::new(
            ctx,
            "skinning set layout",
            &[
                vk::DescriptorSetLayoutBinding::default()
                    .binding(SCENE_BINDING)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC)
                    .descriptor_count(1)
                    .stage_flags(stages),
                vk::DescriptorSetLayoutBinding::default()
                    .binding(BONES_BINDING)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::VERTEX),
                vk::DescriptorSetLayoutBinding::default()
                    .binding(CAPTURE_BINDING)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::VERTEX),
            ],
            vk::DescriptorSetLayoutCreateFlags::empty(),
        )?;
        let descriptor_pool = DescriptorPool::new(
            ctx,
            "skinning descriptors",
            1,
            &[
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
                    descriptor_count: 2,
                },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::STORAGE_BUFFER,
                    descriptor_count: 1,
                },
            ],
        )?;
        let set = descriptor_pool.allocate("skinning set", &set_layout)?;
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
            BONES_BINDING,
            vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
            bones_ring.buffer().raw(),
            0,
            bones_ring.slice_size(),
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
        let push_range = [vk::PushConstantRange {
            stage_flags: stages,
            offset: 0,
            size: std::mem::size_of::<GroundPush>() as u32,
        }];
        let pipeline_layout =
            PipelineLayout::new(ctx, "skinning layout", &[set_layout.raw()], &push_range)?;

        let skin_vert = ShaderModule::new(ctx, "skin.vert", shaders::SKIN_VERT)?;
        let shade_frag = ShaderModule::new(ctx, "shade.frag", shaders::SHADE_FRAG)?;
        let grid_vert = ShaderModule::new(ctx, "grid.vert", shaders::GRID_VERT)?;
        let grid_frag = ShaderModule::new(ctx, "grid.frag", shaders::GRID_FRAG)?;
        let depth_format = crate::gpu::image::depth_format(ctx)?;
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
        ];
        let cull_mode = if mesh.cull_back_faces {
            vk::CullModeFlags::BACK
        } else {
            vk::CullModeFlags::NONE
        };
        let skin_desc = |name, specialization| GraphicsPipelineDesc {
            name,
            layout: &pipeline_layout,
            vertex: &skin_vert,
            fragment: &shade_frag,
            vertex_specialization: specialization,
            vertex_bindings: &bindings,
            vertex_attributes: &attributes,
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            cull_mode,
            depth_test: true,
            depth_write: true,
            color_format: COLOR_FORMAT,
            depth_format,
            rasterizer_discard: false,
        };
        let pipeline = Pipeline::graphics(ctx, &skin_desc("skinned mesh pipeline", None))?;
        // CAPTURE_POSITIONS (constant_id 0) = true: the same shader also stores its positions.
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
        let capture_pipeline = Some(Pipeline::graphics(
            ctx,
            &skin_desc("skinned mesh capture pipeline", Some(&spec)),
        )?);
        let grid_pipeline = Pipeline::graphics(
            ctx,
            &GraphicsPipelineDesc {
                name: "ground grid pipeline",
                layout: &pipeline_layout,
                vertex: &grid_vert,
                fragment: &grid_frag,
                vertex_specialization: None,
                vertex_bindings: &[],
                vertex_attributes: &[],
                topology: vk::PrimitiveTopology::TRIANGLE_STRIP,
                cull_mode: vk::CullModeFlags::NONE,
                depth_test: true,
                depth_write: true,
                color_format: COLOR_FORMAT,
                depth_format,
                rasterizer_discard: false,
            },
        )?;

        let mut frames = Vec::with_capacity(FRAMES_IN_FLIGHT);
        for slot in 0..FRAMES_IN_FLIGHT {
            let target = OffscreenTarget::new(
                ctx,
                &format!("frame {slot} target"),
                options.width,
                options.height,
            )?;
            let readback = Readback::new(ctx, &format!("frame {slot} readback"), target.extent())?;
            frames.push(FrameSlot {
                cmd: pool.allocate(&format!("frame {slot} commands"))?,
                // Signalled at creation, so the first wait on each slot returns at once.
                fence: Fence::new(ctx, &format!("frame {slot} fence"), true)?,
                target,
                readback,
                pending: None,
            });
        }
        Ok(SkinnedRenderer {
            ctx: ctx.clone(),
            frames,
            pipeline,
            capture_pipeline,
            grid_pipeline,
            pipeline_layout,
            set,
            _descriptor_pool: descriptor_pool,
            _set_layout: set_layout,
            scene_ring,
            bones_ring,
            capture,
            vertex_buffer,
            joint_buffer,
            index_buffer,
            index_count: mesh.indices.len() as u32,
            vertex_count: mesh.vertices.len() as u32,
            bone_count: mesh.bone_count,
            palette: vec![Mat4::IDENTITY; mesh.bone_count],
            pool,
            extent: vk::Extent2D {
                width: options.width,
                height: options.height,
            },
            readback: options.readback,
            upload_seconds: Vec::new(),
        })
    }

    pub fn bone_count(&self) -> usize {
        self.bone_count
    }

    pub fn extent(&self) -> vk::Extent2D {
        self.extent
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
                let mut input = FrameInput {
                    palette: &mut self.palette,
                    view_proj: Mat4::IDENTITY,
                    ground: GroundPush::new(Vec3::ZERO, 0.0, 1.0, 1.0),
                };
                prepare(i, &mut input)?;
                let (view_proj, ground) = (input.view_proj, input.ground);
                self.submit_frame(slot, view_proj, ground, i, false)?;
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

    /// Renders one frame with the capture pipeline and returns the skinned object-space positions
    /// the vertex shader computed, one per vertex.
    pub fn capture_positions(&mut self, palette: &[Mat4]) -> RenderResult<Vec<Vec4>> {
        if palette.len() != self.bone_count {
            return Err(RenderError::Input(format!(
                "{} palette entries for {} bones",
                palette.len(),
                self.bone_count
            )));
        }
        self.palette.copy_from_slice(palette);
        let slot = 0;
        self.frames[slot].fence.wait()?;
        self.frames[slot].pending = None;
        let ground = GroundPush::new(Vec3::ZERO, 0.0, 1.0, 1.0);
        self.submit_frame(slot, Mat4::IDENTITY, ground, 0, true)?;
        self.frames[slot].fence.wait()?;
        self.frames[slot].pending = None;
        let bytes = self.capture.read()?;
        let floats: &[f32] = bytemuck::cast_slice(bytes);
        Ok(floats.chunks_exact(4).map(Vec4::from_slice).collect())
    }

    /// Benchmark mode: the wall time (submit to fence, seconds) of drawing every vertex of the
    /// mesh `instances` times with rasterization discarded, so only vertex work counts. With
    /// `passthrough` the vertex shader is `mesh.vert` (no skinning) on the same vertex buffer.
    pub fn time_vertex_stage(
        &mut self,
        passthrough: bool,
        instances: u32,
        repeats: usize,
    ) -> RenderResult<Vec<f64>> {
        let ctx = self.ctx.clone();
        let shader = if passthrough {
            ShaderModule::new(&ctx, "mesh.vert (timing)", shaders::MESH_VERT)?
        } else {
            ShaderModule::new(&ctx, "skin.vert (timing)", shaders::SKIN_VERT)?
        };
        let frag = ShaderModule::new(&ctx, "shade.frag (timing)", shaders::SHADE_FRAG)?;
        let (joint_format, joint_stride) = joint_format(self.bone_count);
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
        ];
        let skin_attributes = [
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
        ];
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
        self.bones_ring.write(
            ring_slot,
            bytemuck::cast_slice(&self.palette[..self.bone_count]),
        )?;
        let scene = SceneUniforms::lit(Mat4::IDENTITY, Mat4::IDENTITY);
        self.scene_ring
            .write(ring_slot, bytemuck::bytes_of(&scene))?;
        let offsets = [
            self.scene_ring.offset(ring_slot),
            self.bones_ring.offset(ring_slot),
        ];
        let mut seconds = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let frame = &self.frames[slot];
            frame.fence.reset()?;
            self.pool.record(frame.cmd, |device, cmd| {
                pass::begin_offscreen(device, cmd, &frame.target, BACKGROUND);
                // SAFETY: recording inside the pass; every object outlives the fence wait below.
                unsafe {
                    device.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        self.pipeline_layout.raw(),
                        0,
                        &[self.set],
                        &offsets,
                    );
                    device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw());
                    device.cmd_bind_vertex_buffers(
                        cmd,
                        0,
                        &[self.vertex_buffer.raw(), self.joint_buffer.raw()],
                        &[0, 0],
                    );
                    // Non-indexed: every vertex runs exactly once per instance.
                    device.cmd_draw(cmd, self.vertex_count, instances, 0, 0);
                }
                pass::end_offscreen(device, cmd);
                Ok(())
            })?;
            let started = std::time::Instant::now();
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
        self.vertex_count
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

    fn submit_frame(
        &mut self,
        slot: usize,
        view_proj: Mat4,
        ground: GroundPush,
        index: usize,
        capture: bool,
    ) -> RenderResult<()> {
        // The slot's fence has signalled (retire waited): its ring slices are free to overwrite.
        let ring_slot = slot as u32;
        let upload = std::time::Instant::now();
        self.bones_ring.write(
            ring_slot,
            bytemuck::cast_slice(&self.palette[..self.bone_count]),
        )?;
        self.upload_seconds.push(upload.elapsed().as_secs_f64());
        let scene = SceneUniforms::lit(view_proj, Mat4::IDENTITY);
        self.scene_ring
            .write(ring_slot, bytemuck::bytes_of(&scene))?;
        let frame = &self.frames[slot];
        frame.fence.reset()?;
        let offsets = [
            self.scene_ring.offset(ring_slot),
            self.bones_ring.offset(ring_slot),
        ];
        let ctx = &self.ctx;
        let pipeline = if capture {
            self.capture_pipeline.as_ref().unwrap_or(&self.pipeline)
        } else {
            &self.pipeline
        };
        let readback = self.readback && !capture;
        self.pool.record(frame.cmd, |device, cmd| {
            ctx.begin_label(cmd, &format!("frame {index}"));
            pass::begin_offscreen(device, cmd, &frame.target, BACKGROUND);
            // SAFETY: cmd is recording inside the pass; all bound objects live in `self` and
            // outlive the submission (render_frames and Drop wait for the fences).
            unsafe {
                device.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    self.pipeline_layout.raw(),
                    0,
                    &[self.set],
                    &offsets,
                );
                device.cmd_push_constants(
                    cmd,
                    self.pipeline_layout.raw(),
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                    0,
                    bytemuck::bytes_of(&ground),
                );
                if !capture {
                    ctx.begin_label(cmd, "ground grid");
                    device.cmd_bind_pipeline(
                        cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        self.grid_pipeline.raw(),
                    );
                    device.cmd_draw(cmd, 4, 1, 0, 0);
                    ctx.end_label(cmd);
                }
                ctx.begin_label(cmd, "skinned mesh");
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw());
                device.cmd_bind_vertex_buffers(
                    cmd,
                    0,
                    &[self.vertex_buffer.raw(), self.joint_buffer.raw()],
                    &[0, 0],
                );
                device.cmd_bind_index_buffer(
                    cmd,
                    self.index_buffer.raw(),
                    0,
                    vk::IndexType::UINT32,
                );
                device.cmd_draw_indexed(cmd, self.index_count, 1, 0, 0, 0);
                ctx.end_label(cmd);
            }
            pass::end_offscreen(device, cmd);
            if capture {
                // The vertex shader's storage writes must reach the host after the fence.
                let barrier = [vk::BufferMemoryBarrier2::default()
                    .src_stage_mask(vk::PipelineStageFlags2::VERTEX_SHADER)
                    .src_access_mask(vk::AccessFlags2::SHADER_STORAGE_WRITE)
                    .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                    .dst_access_mask(vk::AccessFlags2::HOST_READ)
                    .buffer(self.capture.raw())
                    .offset(0)
                    .size(vk::WHOLE_SIZE)];
                // SAFETY: recording outside the pass; the buffer is live.
                unsafe {
                    device.cmd_pipeline_barrier2(
                        cmd,
                        &vk::DependencyInfo::default().buffer_memory_barriers(&barrier),
                    )
                };
            }
            if readback {
                ctx.begin_label(cmd, "readback");
                frame.readback.record_copy(device, cmd, &frame.target);
                ctx.end_label(cmd);
            }
            ctx.end_label(cmd);
            Ok(())
        })?;
        self.ctx.submit(frame.cmd, frame.fence.raw())?;
        self.frames[slot].pending = Some(index);
        Ok(())
    }
}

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
