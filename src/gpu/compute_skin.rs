//! `compute-skin`: linear blend skinning in a compute shader (shaders/skin.comp), once per
//! frame for every instance, into a device-local vertex buffer that any number of passes then
//! draw with a pass-through vertex shader (`cpu_skinned.vert`, as for `cpu-skinning`): skinned
//! once, drawn by the main pass and by a shadow pass alike. This is the GPU skin cache of real
//! engines (docs/profiling.md, "compute-skin's barriers").
//!
//! Per frame:
//! 1. the host writes every instance's palette, back to back, into the frame slot's slice of a
//!    persistently mapped storage ring (`PackedPalettes`, as `instanced` does);
//! 2. `record`: a barrier (the previous reads of this slot's output as vertex attributes → the
//!    compute shader's writes), one dispatch of `ceil(V / 64) x N` workgroups, and a barrier
//!    (compute shader writes → vertex attribute reads);
//! 3. each pass draws every instance's skinned vertices with one indexed draw (`draw`): the
//!    crowd's index buffer repeats the mesh's triangles once per instance, instance `i`'s
//!    indices offset by `i * V` (and its per-vertex colours repeat likewise), so the draws do not
//!    grow with the crowd either.
//!
//! The output holds one region per frame in flight, so that frame `f + 1` may skin while frame
//! `f` is still drawn; the palettes follow the ring rule (written after the fence of the frame
//! that last read them). The shader sees only its frame's region (a dynamic storage offset), so
//! each barrier covers exactly the bytes the dispatch may write. The blend is `skin_blend.glsl`'s, the one every vertex-shader strategy
//! includes, so the skinned positions are the vertex shaders' (the gate checks the pixels).

use std::sync::Arc;

use ash::vk;
use glam::Mat4;
use gpu_allocator::MemoryLocation;

use super::buffer::Buffer;
use super::command::CommandPool;
use super::context::Context;
use super::descriptor::{self, DescriptorPool, DescriptorSetLayout};
use super::error::{GpuError, GpuResult};
use super::image::Scope;
use super::palette::{PackedPalettes, PaletteLayout, PaletteSpec};
use super::pipeline::{Pipeline, PipelineLayout};
use super::recorder::Recorder;
use super::shaders::{self, ShaderModule};
use super::upload::{StaticUse, as_bytes, upload_static};

/// Bindings of the compute set (set 0 of the compute layout), as `skin.comp` declares them.
pub const REST_BINDING: u32 = 0;
pub const JOINTS_BINDING: u32 = 1;
pub const SKINNED_BINDING: u32 = 2;
/// The second influence set of `skin8.comp` (a mesh with a vertex of more than 4).
pub const SECOND_BINDING: u32 = 3;
/// The palette set of the compute layout: `PALETTE_SET` of shaders/layout.glsl, as in the
/// vertex shaders.
const PALETTE_SET: u32 = 1;
/// `local_size_x` of `skin.comp`: vertices per workgroup.
pub const WORKGROUP_SIZE: u32 = 64;
/// Bytes of one rest vertex as `skin.comp` reads it (10 floats: position, normal, weights).
pub const REST_VERTEX_BYTES: u64 = 40;
/// Bytes of one skinned vertex as `skin.comp` writes it (7 floats: position xyzw, normal xyz).
pub const SKINNED_VERTEX_BYTES: u64 = 28;
/// Bytes of one vertex's second influence set as `skin8.comp` reads it (4 float weights, 4
/// joints of 16 bits).
pub const SECOND_INFLUENCES_BYTES: u64 = 24;

/// The push constants of `skin.comp` (`Dispatch`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DispatchPush {
    vertex_count: u32,
    bones_per_instance: u32,
    joint_words: u32,
}

/// The mesh's vertex buffers the compute shader reads, created with `STORAGE_BUFFER` usage.
pub struct SkinInputs<'a> {
    /// The rest vertices, `REST_VERTEX_BYTES` each.
    pub rest: &'a Buffer,
    /// Four joint indices per vertex, 8 bits each (`joint_words` 1) or 16 bits (2).
    pub joints: &'a Buffer,
    pub vertex_count: u32,
    pub joint_words: u32,
    /// Each vertex's 5th to 8th influences, `SECOND_INFLUENCES_BYTES` each, for an
    /// 8-influence mesh (skinned by `skin8.comp`); `None` skins 4 (`skin.comp`).
    pub second: Option<&'a Buffer>,
    /// The mesh's triangles (indices below `vertex_count`).
    pub indices: &'a [u32],
    /// A per-vertex stream the pass-through draw reads beside the skinned vertices (the albedo),
    /// `vertex_count` records of equal size.
    pub companion: &'a [u8],
}

pub struct ComputeSkin {
    // Drop order: the pipeline before its layout, the set's pool before the set layout; the
    // owner waits for the device first.
    pipeline: Pipeline,
    pipeline_layout: PipelineLayout,
    set: vk::DescriptorSet,
    _pool: DescriptorPool,
    _set_layout: DescriptorSetLayout,
    palettes: PackedPalettes,
    /// Every frame slot's skinned vertices: region `frame % frames` (on the storage offset
    /// alignment) holds instance `i`'s `vertex_count` vertices from vertex `i * vertex_count` on.
    skinned: Buffer,
    /// The mesh's indices once per instance, instance `i`'s offset by `i * vertex_count`, and
    /// the companion stream once per instance, so that one draw covers the crowd.
    crowd_indices: Buffer,
    crowd_companion: Buffer,
    mesh_index_count: u32,
    /// One entry per frame slot: all its instances' vertices.
    frame_regions: PaletteLayout,
    vertex_count: u32,
    joint_words: u32,
}

impl ComputeSkin {
    /// Skins `inputs` for `spec.instances` instances of `spec.entries`-bone palettes, with
    /// `spec.frames` frames in flight. The palette is read at `spec.binding` of set 1.
    pub fn new(
        ctx: &Arc<Context>,
        pool: &CommandPool,
        inputs: &SkinInputs<'_>,
        spec: &PaletteSpec,
    ) -> GpuResult<ComputeSkin> {
        check(ctx, inputs, spec)?;
        let crowd: Vec<u32> = (0..spec.instances)
            .flat_map(|i| {
                let base = i * inputs.vertex_count;
                inputs.indices.iter().map(move |&k| base + k)
            })
            .collect();
        let crowd_indices = upload_static(
            ctx,
            pool,
            "compute-skin crowd indices",
            as_bytes(&crowd),
            StaticUse::INDICES,
        )?;
        let crowd_companion = upload_static(
            ctx,
            pool,
            "compute-skin crowd albedo",
            &inputs.companion.repeat(spec.instances as usize),
            StaticUse::VERTICES,
        )?;
        let palettes =
            PackedPalettes::new(ctx, "compute-skin", spec, vk::ShaderStageFlags::COMPUTE)?;
        let instance_bytes = u64::from(inputs.vertex_count) * SKINNED_VERTEX_BYTES;
        let frame_regions = PaletteLayout::new(
            spec.frames,
            1,
            1,
            instance_bytes * u64::from(spec.instances),
            ctx.limits().min_storage_buffer_offset_alignment,
        );
        // Device-local: only the device writes and reads it (on a discrete GPU, VRAM).
        let skinned = Buffer::new(
            ctx,
            "compute-skinned vertices",
            frame_regions.buffer_bytes(),
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::GpuOnly,
        )?;
        let storage = |binding: u32, kind: vk::DescriptorType| {
            descriptor::layout_binding(binding, kind, vk::ShaderStageFlags::COMPUTE)
        };
        let mut bindings = vec![
            storage(REST_BINDING, vk::DescriptorType::STORAGE_BUFFER),
            storage(JOINTS_BINDING, vk::DescriptorType::STORAGE_BUFFER),
            storage(SKINNED_BINDING, vk::DescriptorType::STORAGE_BUFFER_DYNAMIC),
        ];
        let mut read = vec![(REST_BINDING, inputs.rest), (JOINTS_BINDING, inputs.joints)];
        if let Some(second) = inputs.second {
            bindings.push(storage(SECOND_BINDING, vk::DescriptorType::STORAGE_BUFFER));
            read.push((SECOND_BINDING, second));
        }
        let (set, pool, set_layout) = descriptor::single_set(ctx, "compute-skin", &bindings)?;
        for (binding, buffer) in read {
            descriptor::write_buffer(
                ctx,
                set,
                binding,
                vk::DescriptorType::STORAGE_BUFFER,
                buffer.raw(),
                0,
                buffer.size(),
            );
        }
        // One frame slot's region; the dynamic offset picks the slot.
        descriptor::write_buffer(
            ctx,
            set,
            SKINNED_BINDING,
            vk::DescriptorType::STORAGE_BUFFER_DYNAMIC,
            skinned.raw(),
            0,
            frame_regions.palette_bytes(),
        );
        let pipeline_layout = PipelineLayout::new(
            ctx,
            "compute-skin layout",
            &[set_layout.raw(), palettes.set_layout()],
            &[vk::PushConstantRange {
                stage_flags: vk::ShaderStageFlags::COMPUTE,
                offset: 0,
                size: std::mem::size_of::<DispatchPush>() as u32,
            }],
        )?;
        let shader = match inputs.second {
            None => ShaderModule::new(ctx, "skin.comp", shaders::SKIN_COMP)?,
            Some(_) => ShaderModule::new(ctx, "skin8.comp", shaders::SKIN8_COMP)?,
        };
        let pipeline = Pipeline::compute(ctx, "compute-skin pipeline", &pipeline_layout, &shader)?;
        Ok(ComputeSkin {
            pipeline,
            pipeline_layout,
            set,
            _pool: pool,
            _set_layout: set_layout,
            palettes,
            skinned,
            crowd_indices,
            crowd_companion,
            mesh_index_count: inputs.indices.len() as u32,
            frame_regions,
            vertex_count: inputs.vertex_count,
            joint_words: inputs.joint_words,
        })
    }

    /// Writes frame slot `frame`'s palettes: 1 to `instances` palettes, back to back.
    pub fn write(&mut self, frame: u32, palettes: &[Mat4]) -> GpuResult<()> {
        self.palettes.write(frame, palettes)
    }

    /// Records the skinning of frame `frame`'s `instances` instances, outside a rendering pass,
    /// with the barriers that order it against the reads of its output.
    pub fn record(&self, rec: &Recorder<'_>, frame: u32, instances: u32) -> GpuResult<()> {
        // The barriers cover the frame slot's whole region, the range the dispatch's descriptor
        // gives it (fewer instances than the capacity write less of it).
        let offset = self.frame_regions.offset(frame, 0);
        let size = self.frame_regions.palette_bytes();
        let region = |scopes| self.skinned.barrier(offset, size, scopes);
        let (attribute_stage, shader_stage) = (
            vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT,
            vk::PipelineStageFlags2::COMPUTE_SHADER,
        );
        // Write after read: this frame slot's vertices were last read as vertex attributes by
        // the passes of the frame two submissions ago. Its fence has signalled on the host, but
        // only a barrier orders the device's new writes after those reads.
        let storage_writes = Scope(shader_stage, vk::AccessFlags2::SHADER_STORAGE_WRITE);
        rec.buffer_barriers(&[region((
            Scope(attribute_stage, vk::AccessFlags2::NONE),
            storage_writes,
        ))]);
        rec.bind_compute_pipeline(&self.pipeline);
        let compute = vk::PipelineBindPoint::COMPUTE;
        rec.bind_descriptor_sets_at(
            compute,
            &self.pipeline_layout,
            0,
            &[self.set],
            &[offset as u32],
        );
        rec.bind_descriptor_sets_at(
            compute,
            &self.pipeline_layout,
            PALETTE_SET,
            &[self.palettes.set()],
            &[self.palettes.dynamic_offset(frame)],
        );
        let push = DispatchPush {
            vertex_count: self.vertex_count,
            bones_per_instance: self.palettes.layout().entries(),
            joint_words: self.joint_words,
        };
        rec.push_constants(
            &self.pipeline_layout,
            vk::ShaderStageFlags::COMPUTE,
            0,
            bytemuck::bytes_of(&push),
        );
        rec.dispatch([self.vertex_count.div_ceil(WORKGROUP_SIZE), instances, 1]);
        // Read after write: every pass of this frame (a shadow pass, the main pass) fetches the
        // skinned vertices as vertex attributes; the compute shader's writes must be visible
        // there. One barrier covers all of them, since they all come after it.
        rec.buffer_barriers(&[region((
            storage_writes,
            Scope(attribute_stage, vk::AccessFlags2::VERTEX_ATTRIBUTE_READ),
        ))]);
        Ok(())
    }

    /// Draws frame `frame`'s `instances` skinned instances with one indexed draw, their
    /// vertices bound as vertex buffer `binding` and the companion stream as `binding + 1`
    /// (after `record` in the same command buffer, inside a pass whose pipeline reads them; any
    /// number of passes may).
    pub fn draw(&self, rec: &Recorder<'_>, binding: u32, frame: u32, instances: u32) {
        let offset = self.frame_regions.offset(frame, 0);
        rec.bind_vertex_buffers(
            binding,
            &[(&self.skinned, offset), (&self.crowd_companion, 0)],
        );
        rec.bind_index_buffer(&self.crowd_indices, 0, vk::IndexType::UINT32);
        rec.draw_indexed(self.mesh_index_count * instances, 1);
    }

    /// The property flags of the memory the host writes (the palette ring).
    pub fn memory_properties(&self) -> vk::MemoryPropertyFlags {
        self.palettes.buffer().memory_properties()
    }

    /// Bytes the host writes for `instances` palettes (payload, no padding).
    pub fn bytes_per_frame(&self, instances: u32) -> u64 {
        self.palettes.bytes_per_frame(instances)
    }
}

/// What the dispatch and the buffers need: the palette in set 1, vertices and instances within
/// the device's workgroup counts, joints of 8 or 16 bits, buffers as large as they claim.
fn check(ctx: &Context, inputs: &SkinInputs<'_>, spec: &PaletteSpec) -> GpuResult<()> {
    let groups = ctx.limits().max_compute_work_group_count;
    let x = inputs.vertex_count.div_ceil(WORKGROUP_SIZE);
    let joint_bytes = u64::from(inputs.vertex_count) * 4 * u64::from(inputs.joint_words);
    let region = u64::from(inputs.vertex_count) * SKINNED_VERTEX_BYTES * u64::from(spec.instances);
    let max_range = u64::from(ctx.limits().max_storage_buffer_range);
    let highest_index = (u64::from(inputs.vertex_count) * u64::from(spec.instances)).max(1) - 1;
    let max_index = u64::from(ctx.limits().max_draw_indexed_index_value);
    let problem = if spec.set != PALETTE_SET {
        Some(format!(
            "the palette must be set {PALETTE_SET} (skin.comp), not {}",
            spec.set
        ))
    } else if inputs.vertex_count == 0 || x > groups[0] {
        Some(format!(
            "{} vertices: 1 to {} workgroups of {WORKGROUP_SIZE} vertices",
            inputs.vertex_count, groups[0]
        ))
    } else if spec.instances > groups[1] {
        Some(format!(
            "{} instances exceed the device's {} workgroups in y",
            spec.instances, groups[1]
        ))
    } else if region > max_range || region * u64::from(spec.frames) > u64::from(u32::MAX) {
        Some(format!(
            "{} instances of {} skinned vertices take {region} bytes a frame, beyond this device's storage range ({max_range} bytes) or a 32-bit dynamic offset",
            spec.instances, inputs.vertex_count
        ))
    } else if highest_index > max_index {
        Some(format!(
            "{} instances of {} vertices need index {highest_index}, beyond this device's maxDrawIndexedIndexValue {max_index}",
            spec.instances, inputs.vertex_count
        ))
    } else if inputs.indices.is_empty() || inputs.indices.iter().any(|&k| k >= inputs.vertex_count)
    {
        Some(format!(
            "the mesh's {} indices must be some, each below its {} vertices",
            inputs.indices.len(),
            inputs.vertex_count
        ))
    } else if inputs.companion.is_empty()
        || !inputs
            .companion
            .len()
            .is_multiple_of(inputs.vertex_count as usize)
    {
        Some(format!(
            "a companion stream of {} bytes is not one record per vertex of {}",
            inputs.companion.len(),
            inputs.vertex_count
        ))
    } else if !matches!(inputs.joint_words, 1 | 2) {
        Some(format!(
            "joints of {} words a vertex; 1 (8-bit) or 2 (16-bit)",
            inputs.joint_words
        ))
    } else if inputs.rest.size() < u64::from(inputs.vertex_count) * REST_VERTEX_BYTES
        || inputs.joints.size() < joint_bytes
        || inputs
            .second
            .is_some_and(|b| b.size() < u64::from(inputs.vertex_count) * SECOND_INFLUENCES_BYTES)
    {
        Some(format!(
            "the rest vertices ({} bytes), joints ({} bytes) or second influences ({} bytes) are smaller than {} vertices need",
            inputs.rest.size(),
            inputs.joints.size(),
            inputs.second.map_or(0, |b| b.size()),
            inputs.vertex_count
        ))
    } else {
        None
    };
    match problem {
        Some(p) => Err(GpuError::Unsupported(format!("compute-skin: {p}"))),
        None => Ok(()),
    }
}
