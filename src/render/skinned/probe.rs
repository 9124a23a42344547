//! Two probes of a `SkinnedRenderer` that are not frames: the skinned positions the vertex
//! shader computed (`capture_positions`, for the CPU-reference tests and `skin --gpu`), and the
//! vertex stage timed with rasterization discarded (`time_vertex_stage`, `cargo bench --bench
//! render`).

use std::time::Instant;

use ash::vk;
use glam::{Mat4, Vec4};

use crate::gpu::palette::FrameBinding;
use crate::gpu::pass;
use crate::gpu::pipeline::{GraphicsPipelineDesc, Pipeline, VertexStage};
use crate::gpu::shaders::{self, ShaderModule};
use crate::skin::batch;

use crate::render::error::{RenderError, RenderResult};
use crate::render::scene::{BACKGROUND, SceneUniforms};

use super::{Deformation, FramePurpose, SkinnedRenderer};

impl SkinnedRenderer {
    /// Renders one frame with the capture pipeline and returns the skinned object-space positions
    /// the vertex shader computed, one per vertex (instance 0). With `cpu-skinning` they are the
    /// CPU's positions, the ones that are drawn; `compute-skin` has no capture.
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
        if let Deformation::Compute(_) = &self.deformation {
            return Err(RenderError::Input(
                "capturing skinned positions reads the vertex shader's; compute-skin skins in a compute shader (capture with ubo-dynamic)".into(),
            ));
        }
        let slot = 0;
        self.frames[slot].fence.wait()?;
        self.frames[slot].pending = None;
        self.prepare_and_submit(slot, 0, FramePurpose::CapturePositions, |input| {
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
        let not_vertex_skinning = || {
            RenderError::Input(
                "vertex-stage timing compares GPU skinning with pass-through; cpu-skinning and compute-skin draw pre-skinned vertices".into(),
            )
        };
        let Deformation::Palette(source) = &self.deformation else {
            return Err(not_vertex_skinning());
        };
        if source.draws_every_instance_at_once() {
            // Its shader would read one palette per instance, and only one is written here.
            return Err(RenderError::Input(
                "vertex-stage timing draws every instance from one palette; instanced reads one palette per instance".into(),
            ));
        }
        // The mesh pipeline's description, drawing nothing: the rasteriser discards every
        // primitive, so only the vertex stage is timed, with the skinning shader or without it.
        // mesh.vert passes no texture coordinate on, so it pairs with the untextured shade.frag.
        let passthrough_shaders = if passthrough {
            Some((
                ShaderModule::new(&ctx, "mesh.vert (timing)", shaders::MESH_VERT)?,
                ShaderModule::new(&ctx, "shade.frag (timing)", shaders::SHADE_FRAG)?,
            ))
        } else {
            None
        };
        let mesh = self
            .parts
            .mesh_desc(&self.pipeline_layout, &self.deformation);
        let pipeline = Pipeline::graphics(
            &ctx,
            &GraphicsPipelineDesc {
                name: if passthrough {
                    "pass-through timing pipeline"
                } else {
                    "skinning timing pipeline"
                },
                vertex: VertexStage {
                    shader: passthrough_shaders
                        .as_ref()
                        .map_or(mesh.vertex.shader, |s| &s.0),
                    // The pass-through shader reads the position and normal alone.
                    attributes: if passthrough {
                        &mesh.vertex.attributes[..2]
                    } else {
                        mesh.vertex.attributes
                    },
                    ..mesh.vertex
                },
                fragment: passthrough_shaders
                    .as_ref()
                    .map_or(&self.parts.shade_frag, |s| &s.1),
                cull_mode: vk::CullModeFlags::NONE,
                rasterizer_discard: true,
                ..mesh
            },
        )?;
        let Deformation::Palette(source) = &mut self.deformation else {
            return Err(not_vertex_skinning());
        };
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
            let target = &self.outputs[slot].target;
            frame.fence.reset()?;
            self.pool.record_with(frame.cmd, |rec| {
                source.record_transfers(rec, ring_slot)?;
                pass::begin_pass(rec, target, BACKGROUND);
                rec.bind_descriptor_sets(
                    &self.pipeline_layout,
                    0,
                    &[self.frame_set.set],
                    &scene_offset,
                );
                rec.bind_graphics_pipeline(&pipeline);
                self.mesh.bind_skinning_inputs(rec);
                let at = FrameBinding {
                    rec,
                    layout: &self.pipeline_layout,
                    frame: ring_slot,
                };
                source.bind_frame(at);
                source.bind_instance(at, 0)?;
                // Non-indexed: every vertex runs exactly once per instance.
                rec.draw(self.mesh.vertex_count, instances);
                pass::end_pass(rec);
                Ok(())
            })?;
            let started = Instant::now();
            self.ctx.submit(frame.cmd, frame.fence.raw())?;
            frame.fence.wait()?;
            seconds.push(started.elapsed().as_secs_f64());
        }
        Ok(seconds)
    }
}
