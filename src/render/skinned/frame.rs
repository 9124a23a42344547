//! One frame of `SkinnedRenderer`: the caller's input written for the GPU, then the command
//! buffer recorded into a render target (transfers, the pass with each panel and the HUD, the
//! copy out of the target) and submitted.

use std::time::Instant;

use ash::vk;
use glam::{Mat4, Vec3};

use crate::gpu::GpuError;
use crate::gpu::buffer::Buffer;
use crate::gpu::image::RenderTarget;
use crate::gpu::palette::{FrameBinding, PaletteSource};
use crate::gpu::pass;
use crate::gpu::pipeline::PipelineLayout;
use crate::gpu::recorder::Recorder;
use crate::gpu::submit::Semaphores;
use crate::render::error::{RenderError, RenderResult};
use crate::render::light::{LightView, SHADOW_SET};
use crate::render::scene::{BACKGROUND, SceneUniforms};
use crate::skin::batch;

use super::setup::PUSH_STAGES;
use super::shadow::ShadowPass;
use super::{
    ComparePanel, Deformation, FRAMES_IN_FLIGHT, FrameInput, FramePurpose, FrameTimings,
    GroundPush, SkinnedRenderer, TS_END, TS_PASS_END,
};

impl SkinnedRenderer {
    /// Lets `prepare` fill the frame's input, writes it for the GPU, records the frame into the
    /// slot's offscreen target (copying it to the slot's readback buffer when readback is on) and
    /// submits. The slot's fence has signalled (the caller waited): its slices are free to
    /// overwrite.
    pub(super) fn prepare_and_submit(
        &mut self,
        slot: usize,
        index: usize,
        purpose: FramePurpose,
        prepare: impl FnOnce(&mut FrameInput<'_>) -> RenderResult<()>,
    ) -> RenderResult<FrameTimings> {
        let (draw, mut timings) = self.write_frame_input(slot, purpose, prepare)?;
        let output = &self.outputs[slot];
        let copy_out = self.readback && purpose == FramePurpose::Picture;
        let finish = |rec: &Recorder<'_>| {
            if copy_out {
                rec.begin_label("readback");
                output.readback.record_copy(rec, &output.target);
                rec.end_label();
            }
        };
        self.record_and_submit(
            index,
            &draw,
            &output.target,
            &finish,
            &Semaphores::default(),
            &mut timings,
        )?;
        self.frames[slot].pending = Some(index);
        self.frames[slot].submitted = true;
        Ok(timings)
    }

    /// The first half of a frame: `prepare` fills the input, which is checked and written into
    /// the slot's slices of the rings (palettes or skinned vertices, scene uniforms, overlay).
    pub(super) fn write_frame_input(
        &mut self,
        slot: usize,
        purpose: FramePurpose,
        prepare: impl FnOnce(&mut FrameInput<'_>) -> RenderResult<()>,
    ) -> RenderResult<(FrameDraw, FrameTimings)> {
        let mut timings = FrameTimings::default();
        let started = Instant::now();
        self.overlay_geometry.clear();
        let mut input = FrameInput {
            palette: &mut self.palette,
            view_proj: Mat4::IDENTITY,
            ground: GroundPush::new(Vec3::ZERO, 0.0, 1.0, 1.0),
            draw_ground: true,
            instances: 1,
            light: LightView::default(),
            overlay: &mut self.overlay_geometry,
        };
        prepare(&mut input)?;
        let (view_proj, ground, draw_ground) = (input.view_proj, input.ground, input.draw_ground);
        let light = input.light;
        let instances = input.instances;
        if instances == 0 || instances > self.instances {
            return Err(RenderError::Input(format!(
                "a frame draws 1 to {} instances, not {instances}",
                self.instances
            )));
        }
        timings.spans.prepare = started.elapsed().as_secs_f64();

        let ring_slot = slot as u32;
        self.write_deformation(ring_slot, instances, &mut timings)?;
        self.upload_seconds.push(timings.spans.host_write);
        let mut scene = SceneUniforms::lit(view_proj, Mat4::IDENTITY);
        if self.colored {
            // A weight view: the vertex colours are the albedo, untinted.
            scene.base_color = glam::Vec4::ONE;
        }
        self.scene_ring
            .write(ring_slot, bytemuck::bytes_of(&scene))?;
        // With shadows the ring holds a second slice per slot: the light's view, which the
        // shadow pass draws with.
        let light_slot = ring_slot + FRAMES_IN_FLIGHT as u32;
        if let Some(shadow) = &mut self.shadow {
            let light_scene = SceneUniforms::lit(light.view_proj, Mat4::IDENTITY);
            self.scene_ring
                .write(light_slot, bytemuck::bytes_of(&light_scene))?;
            shadow.write(ring_slot, &light)?;
        }
        if let Some(overlay) = &mut self.overlay
            && purpose == FramePurpose::Picture
        {
            overlay.write(slot, &self.overlay_geometry)?;
        }
        let draw = FrameDraw {
            slot,
            ring_slot,
            scene_offset: self.scene_ring.offset(ring_slot),
            light_scene_offset: self.scene_ring.offset(light_slot),
            ground,
            draw_ground,
            instances,
            purpose,
        };
        Ok((draw, timings))
    }

    /// The second half of a frame: resets the slot's fence, records the frame into `target`
    /// followed by `finish` (the copy to wherever the frame goes), and submits it with
    /// `semaphores`; the fence signals when it completes.
    pub(super) fn record_and_submit(
        &self,
        index: usize,
        draw: &FrameDraw,
        target: &RenderTarget,
        finish: &dyn Fn(&Recorder<'_>),
        semaphores: &Semaphores<'_>,
        timings: &mut FrameTimings,
    ) -> RenderResult<()> {
        let recording = Instant::now();
        let frame = &self.frames[draw.slot];
        frame.fence.reset()?;
        self.pool.record_with(frame.cmd, |rec| {
            self.record_frame(rec, index, draw, target, finish)?;
            timings.draw_calls = rec.draw_calls();
            timings.dispatches = rec.dispatches();
            Ok(())
        })?;
        timings.spans.record = recording.elapsed().as_secs_f64();
        let submitting = Instant::now();
        self.ctx
            .submit_with(frame.cmd, semaphores, frame.fence.raw())?;
        timings.spans.submit_wait = submitting.elapsed().as_secs_f64();
        Ok(())
    }

    /// Writes the frame's palettes into `ring_slot` for the GPU (with cpu-skinning, skins the
    /// vertices and writes those instead), then the compared panel's, timing both.
    pub(super) fn write_deformation(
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
                timings.spans.host_write = upload.elapsed().as_secs_f64();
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
                timings.spans.cpu_skinning = skinning.elapsed().as_secs_f64();
                let upload = Instant::now();
                cpu.stream
                    .write(ring_slot, bytemuck::cast_slice(&cpu.skinned[..vertices]))?;
                timings.spans.host_write = upload.elapsed().as_secs_f64();
            }
            Deformation::Compute(compute) => {
                let upload = Instant::now();
                compute.write(ring_slot, palettes)?;
                timings.spans.host_write = upload.elapsed().as_secs_f64();
            }
        }
        if let Some(compare) = &mut self.compare {
            let upload = Instant::now();
            compare.source.write(ring_slot, palettes)?;
            timings.spans.host_write += upload.elapsed().as_secs_f64();
        }
        Ok(())
    }
}

/// What recording one frame needs besides the renderer: the caller's input and the frame's
/// slot.
pub(super) struct FrameDraw {
    pub(super) slot: usize,
    /// The frame's slice of every ring (its slot).
    pub(super) ring_slot: u32,
    /// The scene uniforms' dynamic offset: the frame's slice of the scene ring.
    pub(super) scene_offset: u32,
    /// The light's slice of the scene ring (with shadows; the shadow pass's set 0 offset).
    pub(super) light_scene_offset: u32,
    pub(super) ground: GroundPush,
    pub(super) draw_ground: bool,
    pub(super) instances: u32,
    pub(super) purpose: FramePurpose,
}

impl SkinnedRenderer {
    /// Records frame `index` into `target`: the palette transfers, the pass (each panel, then
    /// the HUD), then the capture barrier or `finish` (the copy out of the target), with
    /// timestamps around them when enabled.
    pub(super) fn record_frame(
        &self,
        rec: &Recorder<'_>,
        index: usize,
        draw: &FrameDraw,
        target: &RenderTarget,
        finish: &dyn Fn(&Recorder<'_>),
    ) -> Result<(), GpuError> {
        let capture = draw.purpose == FramePurpose::CapturePositions;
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
        if let Deformation::Compute(compute) = &self.deformation {
            // Skinned once here, before every pass that draws the vertices.
            rec.begin_label("compute skinning");
            compute.record(rec, draw.ring_slot, draw.instances)?;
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
        if let Some(shadow) = self.shadow.as_ref().filter(|_| !capture) {
            rec.begin_label("shadow pass");
            self.record_shadow_maps(rec, shadow, draw)?;
            rec.end_label();
        }
        pass::begin_pass(rec, target, BACKGROUND);
        let panels = if capture { 1 } else { self.panels() };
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
        if let Some(hud) = &self.hud
            && !capture
        {
            rec.set_viewport(self.full_rect());
            hud.record(rec, draw.slot);
        }
        pass::end_pass(rec);
        // Written out of index order: the pass's end (3) comes before the frame's end (2), so
        // the copy out is `t[2] - t[3]` and the readers of 0..=2 are unchanged.
        if let Some(pool) = &frame.timestamps {
            rec.write_timestamp(vk::PipelineStageFlags2::ALL_COMMANDS, pool, TS_PASS_END);
        }
        if capture {
            // The vertex shader's storage writes must reach the host after the fence.
            rec.host_read_barrier(
                &self.capture,
                vk::PipelineStageFlags2::VERTEX_SHADER,
                vk::AccessFlags2::SHADER_STORAGE_WRITE,
            );
        }
        if !capture {
            finish(rec);
        }
        if let Some(pool) = &frame.timestamps {
            rec.write_timestamp(vk::PipelineStageFlags2::ALL_COMMANDS, pool, TS_END);
        }
        rec.end_label();
        Ok(())
    }

    /// Records one panel, in the viewport the caller set: the ground grid, every instance of
    /// the mesh deformed by the renderer's deformation (panel 0) or the compared one (panel 1),
    /// and the overlay.
    pub(super) fn record_panel(
        &self,
        rec: &Recorder<'_>,
        panel: u32,
        draw: &FrameDraw,
    ) -> Result<(), GpuError> {
        let capture = draw.purpose == FramePurpose::CapturePositions;
        let compare = if panel == 0 {
            None
        } else {
            self.compare.as_ref()
        };
        let layout = compare.map_or(&self.pipeline_layout, |c| &c.layout);
        rec.bind_descriptor_sets(layout, 0, &[self.frame_set.set], &[draw.scene_offset]);
        if let Some(shadow) = self.shadow.as_ref().filter(|_| !capture) {
            // The map this frame's shadow pass drew, for the grid's and the mesh's shading.
            rec.bind_descriptor_sets(layout, SHADOW_SET, &[shadow.set(draw.slot, panel)], &[]);
        }
        rec.push_constants(layout, PUSH_STAGES, 0, bytemuck::bytes_of(&draw.ground));
        if !capture && draw.draw_ground {
            rec.begin_label("ground grid");
            rec.bind_graphics_pipeline(&self.grid_pipeline);
            rec.draw(4, 1);
            rec.end_label();
        }
        rec.begin_label("skinned mesh");
        let pipeline = match compare {
            Some(compare) => &compare.pipeline,
            None if capture => self.capture_pipeline.as_ref().unwrap_or(&self.pipeline),
            None => &self.pipeline,
        };
        rec.bind_graphics_pipeline(pipeline);
        self.draw_mesh(rec, compare, layout, draw)?;
        rec.end_label();
        if let Some(overlay) = self.overlay.as_ref().filter(|_| !capture) {
            overlay.record(rec, draw.slot);
        }
        Ok(())
    }

    /// Draws every instance of the mesh as deformed for the compared panel (`compare`) or the
    /// first: with the palette source's palettes, or from the pre-skinned vertex stream. The
    /// pipeline is bound; the main pass and the shadow pass draw the same calls.
    pub(super) fn draw_mesh(
        &self,
        rec: &Recorder<'_>,
        compare: Option<&ComparePanel>,
        layout: &PipelineLayout,
        draw: &FrameDraw,
    ) -> Result<(), GpuError> {
        rec.bind_index_buffer(&self.mesh.indices, 0, vk::IndexType::UINT32);
        match (compare, &self.deformation) {
            (Some(compare), _) => self.draw_palette_instances(rec, &*compare.source, layout, draw),
            (None, Deformation::Palette(source)) => {
                self.draw_palette_instances(rec, &**source, layout, draw)
            }
            (None, Deformation::Cpu(cpu)) => {
                self.draw_pre_skinned(rec, draw, |instance| {
                    cpu.stream.instance_vertices(draw.ring_slot, instance)
                });
                Ok(())
            }
            (None, Deformation::Compute(compute)) => {
                // Skinned once before the passes (`record_frame`); every pass draws the whole
                // crowd from those vertices in one call, with the crowd's own index buffer.
                compute.draw(rec, 0, draw.ring_slot, draw.instances);
                Ok(())
            }
        }
    }

    /// Draws every instance from vertices skinned before the draw: `vertices(i)` is where
    /// instance `i`'s lie (a vertex buffer and byte offset, `SkinnedVertex` records), bound as
    /// binding 0 of the pass-through vertex input (`cpu_vertex_input`) beside the mesh's albedo.
    /// `cpu-skinning`'s stream is one such source; any other pre-skinned deformation draws
    /// through here too, in the main pass and the shadow pass alike. The pipeline is bound.
    pub(super) fn draw_pre_skinned<'b>(
        &'b self,
        rec: &Recorder<'_>,
        draw: &FrameDraw,
        vertices: impl Fn(u32) -> (&'b Buffer, u64),
    ) {
        rec.bind_vertex_buffers(1, &[(&self.mesh.albedo, 0)]);
        for instance in 0..draw.instances {
            rec.bind_vertex_buffers(0, &[vertices(instance)]);
            rec.draw_indexed(self.mesh.index_count, 1);
        }
    }

    /// Draws every instance with `source`'s palettes; the pipeline and index buffer are bound.
    pub(super) fn draw_palette_instances(
        &self,
        rec: &Recorder<'_>,
        source: &dyn PaletteSource,
        layout: &PipelineLayout,
        draw: &FrameDraw,
    ) -> Result<(), GpuError> {
        self.mesh.bind_skinning_inputs(rec);
        let at = FrameBinding {
            rec,
            layout,
            frame: draw.ring_slot,
        };
        source.bind_frame(at);
        if source.draws_every_instance_at_once() {
            // One call for the crowd: gl_InstanceIndex finds each instance's palette.
            rec.draw_indexed(self.mesh.index_count, draw.instances);
            return Ok(());
        }
        for instance in 0..draw.instances {
            source.bind_instance(at, instance)?;
            rec.draw_indexed(self.mesh.index_count, 1);
        }
        Ok(())
    }

    /// Panel `panel`'s part of the target.
    pub(super) fn panel_rect(&self, panel: u32) -> vk::Rect2D {
        vk::Rect2D {
            offset: vk::Offset2D {
                x: (panel * self.panel.width) as i32,
                y: 0,
            },
            extent: self.panel,
        }
    }

    pub(super) fn full_rect(&self) -> vk::Rect2D {
        vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: self.extent,
        }
    }
}

impl SkinnedRenderer {
    /// Records every panel's shadow pass for `draw` (docs/architecture.md, "Shadows"): its map
    /// cleared and drawn, depth only, by the panel's shadow pipeline with the draws of its main
    /// pass, set 0 at the light's slice of the scene ring.
    pub(super) fn record_shadow_maps(
        &self,
        rec: &Recorder<'_>,
        shadow: &ShadowPass,
        draw: &FrameDraw,
    ) -> Result<(), GpuError> {
        for panel in 0..self.panels() {
            let compare = if panel == 0 {
                None
            } else {
                self.compare.as_ref()
            };
            let layout = compare.map_or(&self.pipeline_layout, |c| &c.layout);
            let pipeline = compare
                .and_then(|c| c.shadow_pipeline.as_ref())
                .unwrap_or(&shadow.pipeline);
            let map = shadow.map(draw.slot, panel);
            rec.begin_label(&format!("shadow map, panel {panel}"));
            map.begin_pass(rec);
            rec.bind_descriptor_sets(layout, 0, &[self.frame_set.set], &[draw.light_scene_offset]);
            rec.bind_graphics_pipeline(pipeline);
            self.draw_mesh(rec, compare, layout, draw)?;
            map.end_pass(rec);
            rec.end_label();
        }
        Ok(())
    }
}
