//! The skeleton overlay (`render --overlay skeleton|skeleton-depth`): every bone of the animated
//! skeleton as a line from its start to its end, its joints as round discs, drawn over the shaded
//! mesh in the same pass by a second pipeline (`lines.vert`, `lines.frag`).
//!
//! The host builds the frame's vertices from the frame's `GlobalPose` (the joint positions the
//! palette was made from) and writes them into a host-visible vertex buffer of the frame's slot,
//! after that slot's fence has signalled. Adapted bones (with a fitted joint) are cyan, bones the
//! adaptation dropped (no fitted joint, e.g. lthumb and rthumb on the shared rig) magenta.
//! `skeleton` draws with the depth test off, so bones inside the body stay visible;
//! `skeleton-depth` with it on (the mesh hides what is behind it).

use std::mem::offset_of;
use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use gpu_allocator::MemoryLocation;

use crate::gpu::buffer::Buffer;
use crate::gpu::image::TargetFormats;
use crate::gpu::pipeline::{
    GraphicsPipelineDesc, Pipeline, PipelineLayout, VertexStage, vertex_attribute, vertex_binding,
};
use crate::gpu::recorder::Recorder;
use crate::gpu::shaders::{self, ShaderModule};
use crate::gpu::{Context, GpuError};
use crate::rig::{GlobalPose, Rig};

use super::error::{RenderError, RenderResult};

/// What is drawn over the shaded mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Overlay {
    #[default]
    None,
    /// Bones and joints with the depth test off: visible through the body.
    Skeleton,
    /// Bones and joints with the depth test on: hidden where the mesh is in front.
    SkeletonDepth,
}

/// The colour of adapted bones and their joints (sRGB 8-bit; 0 and 255 are the same in linear).
pub const ADAPTED_COLOR: [u8; 3] = [0, 255, 255];
/// The colour of dropped bones (no fitted joint) and their joints.
pub const DROPPED_COLOR: [u8; 3] = [255, 0, 255];
/// The joint diameter asked for, in pixels (clamped to the device's `pointSizeRange`): joints
/// are round discs of this diameter, which joints.frag cuts from the point squares.
pub const JOINT_POINT_SIZE: f32 = 7.0;

/// One overlay vertex: a world-space position and a colour (`R8G8B8A8_UNORM`, linear).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct OverlayVertex {
    pub position: [f32; 3],
    pub color: [u8; 4],
}

/// One frame's overlay: line-list vertices (two per bone) and point-list vertices (one per joint).
#[derive(Clone, Debug, Default)]
pub struct OverlayGeometry {
    pub lines: Vec<OverlayVertex>,
    pub points: Vec<OverlayVertex>,
}

impl OverlayGeometry {
    pub fn clear(&mut self) {
        self.lines.clear();
        self.points.clear();
    }

    pub fn vertex_count(&self) -> usize {
        self.lines.len() + self.points.len()
    }
}

/// Overlay vertices a rig of `bones` bones needs: two per bone but the root, one point per bone.
pub fn skeleton_vertex_capacity(bones: usize) -> usize {
    2 * bones.saturating_sub(1) + bones
}

/// Fills `out` with `pose`'s bones (from `starts[k]` to `ends[k]`, the root skipped: it has no
/// length) and joints (`ends[k]`, the root included), coloured by whether the adaptation kept
/// each bone.
pub fn skeleton_geometry(rig: &Rig, pose: &GlobalPose, out: &mut OverlayGeometry) {
    out.clear();
    let dropped = |k: usize| {
        rig.mapping()
            .is_some_and(|m| m.joint_of_bone.get(k).is_some_and(|j| j.is_none()))
    };
    for (k, (start, end)) in pose.starts.iter().zip(&pose.ends).enumerate() {
        let [r, g, b] = if dropped(k) {
            DROPPED_COLOR
        } else {
            ADAPTED_COLOR
        };
        let color = [r, g, b, 255];
        let vertex = |p: glam::DVec3| OverlayVertex {
            position: p.as_vec3().to_array(),
            color,
        };
        if k > 0 {
            out.lines.push(vertex(*start));
            out.lines.push(vertex(*end));
        }
        out.points.push(vertex(*end));
    }
}

/// The point size the device can draw: `wanted` clamped to `pointSizeRange`, 1 without
/// `largePoints` (only 1.0 is then valid).
pub fn device_point_size(ctx: &Context, wanted: f32) -> f32 {
    let info = ctx.info();
    if !info.large_points {
        return 1.0;
    }
    let [lo, hi] = info.limits.point_size_range;
    wanted.clamp(lo.max(1.0), hi.max(1.0))
}

/// The overlay's pipelines and its per-frame-in-flight vertex buffers.
pub(crate) struct SkeletonOverlay {
    lines: Pipeline,
    points: Pipeline,
    /// One per frame slot, host-visible; slot `s`'s is written only after its fence signalled.
    buffers: Vec<Buffer>,
    capacity: usize,
    /// Vertices written into each slot's buffer (lines first, then points).
    counts: Vec<(u32, u32)>,
}

impl SkeletonOverlay {
    pub(crate) fn new(
        ctx: &Arc<Context>,
        overlay: Overlay,
        layout: &PipelineLayout,
        formats: TargetFormats,
        slots: usize,
        capacity: usize,
    ) -> RenderResult<SkeletonOverlay> {
        let depth_test = match overlay {
            Overlay::None => {
                return Err(RenderError::Input(
                    "no overlay to create for --overlay none".into(),
                ));
            }
            Overlay::Skeleton => false,
            Overlay::SkeletonDepth => true,
        };
        let capacity = capacity.max(1);
        let vert = ShaderModule::new(ctx, "lines.vert", shaders::LINES_VERT)?;
        let line_frag = ShaderModule::new(ctx, "lines.frag", shaders::LINES_FRAG)?;
        let joint_frag = ShaderModule::new(ctx, "joints.frag", shaders::JOINTS_FRAG)?;
        let bindings = [vertex_binding(0, std::mem::size_of::<OverlayVertex>())];
        let attributes = [
            vertex_attribute(
                0,
                0,
                vk::Format::R32G32B32_SFLOAT,
                offset_of!(OverlayVertex, position),
            ),
            vertex_attribute(
                1,
                0,
                vk::Format::R8G8B8A8_UNORM,
                offset_of!(OverlayVertex, color),
            ),
        ];
        // POINT_SIZE (constant_id 0 of lines.vert).
        let point_size = device_point_size(ctx, JOINT_POINT_SIZE);
        let spec_entries = [vk::SpecializationMapEntry {
            constant_id: 0,
            offset: 0,
            size: std::mem::size_of::<f32>(),
        }];
        let spec_data = point_size.to_ne_bytes();
        let spec = vk::SpecializationInfo::default()
            .map_entries(&spec_entries)
            .data(&spec_data);
        // The lines and the joints differ only in their topology and fragment shader.
        let pipeline = |name, topology, fragment| {
            Pipeline::graphics(
                ctx,
                &GraphicsPipelineDesc {
                    name,
                    layout,
                    vertex: VertexStage {
                        shader: &vert,
                        specialization: Some(&spec),
                        bindings: &bindings,
                        attributes: &attributes,
                    },
                    fragment,
                    topology,
                    cull_mode: vk::CullModeFlags::NONE,
                    depth_test,
                    // The overlay is the last thing drawn; it leaves the depth buffer to the scene.
                    depth_write: false,
                    color_format: formats.color,
                    depth_format: formats.depth,
                    rasterizer_discard: false,
                },
            )
        };
        let lines = pipeline(
            "skeleton overlay lines",
            vk::PrimitiveTopology::LINE_LIST,
            &line_frag,
        )?;
        let points = pipeline(
            "skeleton overlay joints",
            vk::PrimitiveTopology::POINT_LIST,
            &joint_frag,
        )?;
        let bytes = (capacity * std::mem::size_of::<OverlayVertex>()) as u64;
        let buffers = (0..slots)
            .map(|slot| {
                Buffer::new(
                    ctx,
                    &format!("frame {slot} overlay vertices"),
                    bytes,
                    vk::BufferUsageFlags::VERTEX_BUFFER,
                    MemoryLocation::CpuToGpu,
                )
            })
            .collect::<Result<Vec<_>, GpuError>>()?;
        Ok(SkeletonOverlay {
            lines,
            points,
            buffers,
            capacity,
            counts: vec![(0, 0); slots],
        })
    }

    /// Writes `geometry` into `slot`'s buffer (flushed if non-coherent). The caller has waited
    /// for the slot's fence: the GPU no longer reads that buffer.
    pub(crate) fn write(&mut self, slot: usize, geometry: &OverlayGeometry) -> RenderResult<()> {
        if geometry.vertex_count() > self.capacity {
            return Err(RenderError::Input(format!(
                "{} overlay vertices, but the overlay buffers hold {}",
                geometry.vertex_count(),
                self.capacity
            )));
        }
        let (Some(buffer), Some(count)) = (self.buffers.get_mut(slot), self.counts.get_mut(slot))
        else {
            return Err(RenderError::Input(format!(
                "no overlay buffer for slot {slot}"
            )));
        };
        let line_bytes: &[u8] = bytemuck::cast_slice(&geometry.lines);
        let point_bytes: &[u8] = bytemuck::cast_slice(&geometry.points);
        buffer.write(0, line_bytes)?;
        buffer.write(line_bytes.len() as u64, point_bytes)?;
        *count = (geometry.lines.len() as u32, geometry.points.len() as u32);
        Ok(())
    }

    /// Records the overlay's draws inside the pass, after the mesh (the scene's descriptor set is
    /// bound: `lines.vert` reads `view_proj`).
    pub(crate) fn record(&self, rec: &Recorder<'_>, slot: usize) {
        let (Some(buffer), Some(&(lines, points))) =
            (self.buffers.get(slot), self.counts.get(slot))
        else {
            return;
        };
        rec.begin_label("skeleton overlay");
        if lines > 0 {
            rec.bind_graphics_pipeline(&self.lines);
            rec.bind_vertex_buffers(0, &[(buffer, 0)]);
            rec.draw(lines, 1);
        }
        if points > 0 {
            rec.bind_graphics_pipeline(&self.points);
            let offset = u64::from(lines) * std::mem::size_of::<OverlayVertex>() as u64;
            rec.bind_vertex_buffers(0, &[(buffer, offset)]);
            rec.draw(points, 1);
        }
        rec.end_label();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_overlay_vertex_is_the_16_bytes_lines_vert_reads() {
        // location 0: R32G32B32_SFLOAT at 0 (12 bytes); location 1: R8G8B8A8_UNORM at 12.
        assert_eq!(std::mem::size_of::<OverlayVertex>(), 16);
        assert_eq!(offset_of!(OverlayVertex, position), 0);
        assert_eq!(offset_of!(OverlayVertex, color), 12);
    }

    #[test]
    fn a_skeleton_needs_two_line_vertices_per_bone_but_the_root_and_a_point_per_joint() {
        // 31 CMU bones: 30 lines (60 vertices) and 31 points.
        assert_eq!(skeleton_vertex_capacity(31), 91);
        assert_eq!(skeleton_vertex_capacity(1), 1);
    }

    #[test]
    fn the_overlay_colours_survive_srgb_encoding_unchanged() {
        // Every channel is 0 or 255, the two values linear and sRGB share, so the rendered
        // pixels carry exactly these values (the tests count them).
        for c in ADAPTED_COLOR.iter().chain(&DROPPED_COLOR) {
            assert!(*c == 0 || *c == 255);
        }
        assert_ne!(ADAPTED_COLOR, DROPPED_COLOR);
    }
}
