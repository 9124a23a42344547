//! The HUD: what is drawn over the frame in pixel coordinates, last in the pass, by its own
//! pipeline (`hud.vert`, `hud.frag`): the colour-bar legend of `--view weights` and
//! `--view truncation`, and the panel labels of `--compare`.
//!
//! Everything is made of quads, two triangles each, in a static vertex buffer uploaded once per
//! run (`render`'s HUD does not change from frame to frame). The window's HUD changes every
//! frame (frame number, timings): it writes each frame's vertices into that frame slot's own
//! host-visible buffer (`HudPass::write_slot`), once the slot's fence has signalled, so no
//! other frame in flight is waited for.
//! - text is one quad per character, carrying its 8x8 glyph from the public-domain font of the
//!   `font8x8` crate as two flat `uint`s; the fragment shader discards the pixels whose bit is
//!   clear. Glyphs are drawn at a whole multiple of 8 pixels at whole-pixel positions, so every
//!   texel covers exactly `scale x scale` pixels on any rasterizer;
//! - a colour bar is one quad per pixel row, each in the colour the view gives that row's value,
//!   so the bar shows exactly the colours the mesh is painted with;
//! - solid quads (backings, ticks, the panel separator) have every glyph bit set.

use std::mem::offset_of;
use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::gpu::Context;
use crate::gpu::buffer::Buffer;
use crate::gpu::command::CommandPool;
use crate::gpu::image::TargetFormats;
use crate::gpu::pipeline::{
    GraphicsPipelineDesc, Pipeline, PipelineLayout, VertexStage, vertex_attribute, vertex_binding,
};
use crate::gpu::recorder::Recorder;
use crate::gpu::shaders::{self, ShaderModule};
use crate::gpu::upload::{StaticUse, as_bytes, upload_static};
use gpu_allocator::MemoryLocation;

use super::colors::{Legend, linear_rgba};
use super::error::RenderResult;

/// One HUD vertex, as `hud.vert` reads it (binding 0, 28 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct HudVertex {
    /// Pixels from the top left of the target.
    pub position: [f32; 2],
    /// Glyph texels: 0..8 across the character cell.
    pub texel: [f32; 2],
    /// Linear RGBA8.
    pub color: [u8; 4],
    /// The glyph's 8 rows, one byte each, row 0 in the low byte of `rows[0]`.
    pub rows: [u32; 2],
}

/// The rows of a solid quad: every texel lit.
const SOLID: [u32; 2] = [u32::MAX; 2];

/// Text colour (sRGB): light grey, legible on the backing and on the background.
pub const TEXT_COLOR: [u8; 3] = [235, 235, 235];
/// Backing of labels and legends (sRGB), a little darker than the scene's background.
pub const BACKING_COLOR: [u8; 3] = [24, 26, 30];

/// The HUD's geometry, in pixels of the whole target.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HudLayout {
    vertices: Vec<HudVertex>,
}

/// The glyph rows of `c` (printable ASCII; anything else is drawn as '?').
fn glyph_rows(c: char) -> [u32; 2] {
    let code = c as usize;
    let printable = (0x20..0x7f).contains(&code);
    let bytes = font8x8::legacy::BASIC_LEGACY[if printable { code } else { b'?' as usize }];
    let word = |b: &[u8]| {
        b.iter()
            .rev()
            .fold(0u32, |acc, &x| (acc << 8) | u32::from(x))
    };
    [word(&bytes[..4]), word(&bytes[4..])]
}

impl HudLayout {
    pub fn vertices(&self) -> &[HudVertex] {
        &self.vertices
    }

    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// A quad from `min` to `max` (pixels) whose texels run from `t0` to `t1`, coloured `top`
    /// along its upper edge and `bottom` along its lower one.
    fn quad(&mut self, min: [f32; 2], max: [f32; 2], rows: [u32; 2], colors: [[u8; 4]; 2]) {
        let [top, bottom] = colors;
        let v = |x: f32, y: f32, tx: f32, ty: f32, color| HudVertex {
            position: [x, y],
            texel: [tx, ty],
            color,
            rows,
        };
        let a = v(min[0], min[1], 0.0, 0.0, top);
        let b = v(max[0], min[1], 8.0, 0.0, top);
        let c = v(max[0], max[1], 8.0, 8.0, bottom);
        let d = v(min[0], max[1], 0.0, 8.0, bottom);
        self.vertices.extend_from_slice(&[a, b, c, a, c, d]);
    }

    /// A solid rectangle (sRGB colour).
    pub fn rect(&mut self, min: [f32; 2], max: [f32; 2], srgb: [u8; 3]) {
        let color = linear_rgba(srgb);
        self.quad(min, max, SOLID, [color, color]);
    }

    /// `text` with its top left at (`x`, `y`), each glyph `8 * scale` pixels square; returns
    /// the width drawn.
    pub fn text(&mut self, x: f32, y: f32, scale: u32, text: &str, srgb: [u8; 3]) -> f32 {
        let color = linear_rgba(srgb);
        let cell = 8.0 * scale as f32;
        let mut pen = x;
        for c in text.chars() {
            if c != ' ' {
                self.quad([pen, y], [pen + cell, y + cell], glyph_rows(c), [color; 2]);
            }
            pen += cell;
        }
        pen - x
    }

    /// A vertical colour bar from `min` to `max`: one quad per pixel row, the row at height
    /// `t` (0 at the bottom edge, 1 at the top, taken at the row's centre) in `colormap(t)`.
    pub fn color_bar(&mut self, min: [f32; 2], max: [f32; 2], colormap: fn(f64) -> [u8; 3]) {
        let rows = (max[1] - min[1]).round().max(1.0) as u32;
        for r in 0..rows {
            let y = min[1] + r as f32;
            let t = 1.0 - (f64::from(r) + 0.5) / f64::from(rows);
            self.rect([min[0], y], [max[0], y + 1.0], colormap(t));
        }
    }
}

/// The width in pixels of `text` drawn at `scale`.
pub fn text_width(text: &str, scale: u32) -> f32 {
    (text.chars().count() as u32 * 8 * scale) as f32
}

/// The glyph scale for a panel of `width` x `height` pixels: 8-pixel glyphs while its smaller
/// side is under 512, 16 from 512, 24 from 768, and so on (so a narrow panel keeps small text).
pub fn scale_for(width: u32, height: u32) -> u32 {
    (width.min(height) / 256).max(1)
}

/// The HUD of a frame of `panels` panels of `width` x `height` side by side: each panel's label
/// (if any) at its top left, a separator between panels, and `legend` (if any) at the top
/// right of the whole image.
pub fn frame_hud(width: u32, height: u32, labels: &[&str], legend: Option<&Legend>) -> HudLayout {
    let mut hud = HudLayout::default();
    let s = scale_for(width, height);
    let sf = s as f32;
    let margin = 8.0 * sf;
    let pad = 4.0 * sf;
    let glyph = 8.0 * sf;
    for (p, label) in labels.iter().enumerate() {
        let left = (p as u32 * width) as f32;
        if p > 0 {
            // The seam between two panels: a dark band 2 * scale wide, centred on it.
            hud.rect([left - sf, 0.0], [left + sf, height as f32], BACKING_COLOR);
        }
        if !label.is_empty() {
            let (x, y) = (left + margin, margin);
            let w = text_width(label, s);
            hud.rect(
                [x - pad, y - pad],
                [x + w + pad, y + glyph + pad],
                BACKING_COLOR,
            );
            hud.text(x, y, s, label, TEXT_COLOR);
        }
    }
    if let Some(legend) = legend {
        let total_width = (width * labels.len().max(1) as u32) as f32;
        legend_block(&mut hud, total_width, height as f32, s, legend);
    }
    hud
}

/// The legend at the top right: the title, and under it the bar with its tick labels on its
/// left. Each sits on a backing of its own, as small as its text, so the legend hides little of
/// the frame.
fn legend_block(hud: &mut HudLayout, total_width: f32, height: f32, s: u32, legend: &Legend) {
    let sf = s as f32;
    let (margin, pad, glyph) = (8.0 * sf, 4.0 * sf, 8.0 * sf);
    let right = total_width - margin - pad;
    let bar_width = 8.0 * sf;
    let bar_height = (0.3 * height).round().max(2.0 * glyph);
    let title_y = margin + pad;
    // The title's backing ends where the column's begins.
    let bar_top = title_y + glyph + 2.0 * pad;
    let bar_bottom = bar_top + bar_height;
    let bar_left = right - bar_width;
    let tick = 3.0 * sf;
    let label_right = bar_left - tick - 2.0 * sf;
    let widest_label = legend
        .ticks
        .iter()
        .map(|(_, text)| text_width(text, s))
        .fold(0.0, f32::max);
    let title_width = text_width(&legend.title, s);
    hud.rect(
        [right - title_width - pad, margin],
        [right + pad, bar_top - pad],
        BACKING_COLOR,
    );
    hud.rect(
        [label_right - widest_label - pad, bar_top - pad],
        [right + pad, bar_bottom + glyph / 2.0 + pad],
        BACKING_COLOR,
    );
    hud.text(right - title_width, title_y, s, &legend.title, TEXT_COLOR);
    hud.color_bar([bar_left, bar_top], [right, bar_bottom], legend.colormap);
    for (t, text) in &legend.ticks {
        let t = t.clamp(0.0, 1.0) as f32;
        // The tick sits on the row boundary nearest to t; its label is centred on it.
        let y = (bar_bottom - t * bar_height).round();
        let tick_top = (y - sf / 2.0).floor().clamp(bar_top, bar_bottom - sf);
        hud.rect(
            [bar_left - tick, tick_top],
            [bar_left, tick_top + sf],
            TEXT_COLOR,
        );
        let w = text_width(text, s);
        hud.text(label_right - w, y - glyph / 2.0, s, text, TEXT_COLOR);
    }
}

/// The HUD's pipeline and its vertex buffer: drawn last in the pass, over the whole target.
pub(crate) struct HudPass {
    pipeline: Pipeline,
    layout: PipelineLayout,
    vertices: Buffer,
    count: u32,
    target: [f32; 2],
    /// Per frame slot, once `write_slot` has been called for it: a host-visible buffer that
    /// replaces `vertices` for that slot's frames.
    slots: Vec<Option<SlotVertices>>,
}

/// One frame slot's own HUD vertices (`HudPass::write_slot`).
struct SlotVertices {
    buffer: Buffer,
    /// Vertices the buffer holds room for.
    capacity: usize,
    count: u32,
}

impl HudPass {
    pub(crate) fn new(
        ctx: &Arc<Context>,
        pool: &CommandPool,
        hud: &HudLayout,
        formats: TargetFormats,
        target: vk::Extent2D,
    ) -> RenderResult<HudPass> {
        let push = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::VERTEX,
            offset: 0,
            size: std::mem::size_of::<[f32; 2]>() as u32,
        }];
        let layout = PipelineLayout::new(ctx, "hud layout", &[], &push)?;
        let vert = ShaderModule::new(ctx, "hud.vert", shaders::HUD_VERT)?;
        let frag = ShaderModule::new(ctx, "hud.frag", shaders::HUD_FRAG)?;
        let bindings = [vertex_binding(0, std::mem::size_of::<HudVertex>())];
        let attribute = |location, format, offset| vertex_attribute(location, 0, format, offset);
        let attributes = [
            attribute(
                0,
                vk::Format::R32G32_SFLOAT,
                offset_of!(HudVertex, position),
            ),
            attribute(1, vk::Format::R32G32_SFLOAT, offset_of!(HudVertex, texel)),
            attribute(2, vk::Format::R8G8B8A8_UNORM, offset_of!(HudVertex, color)),
            attribute(3, vk::Format::R32G32_UINT, offset_of!(HudVertex, rows)),
        ];
        let pipeline = Pipeline::graphics(
            ctx,
            &GraphicsPipelineDesc {
                name: "hud pipeline",
                layout: &layout,
                vertex: VertexStage {
                    shader: &vert,
                    specialization: None,
                    bindings: &bindings,
                    attributes: &attributes,
                },
                fragment: &frag,
                topology: vk::PrimitiveTopology::TRIANGLE_LIST,
                cull_mode: vk::CullModeFlags::NONE,
                // Over everything, and leaving depth alone.
                depth_test: false,
                depth_write: false,
                color_format: formats.color,
                depth_format: formats.depth,
                rasterizer_discard: false,
            },
        )?;
        let vertices = upload_static(
            ctx,
            pool,
            "hud vertices",
            as_bytes(hud.vertices()),
            StaticUse::VERTICES,
        )?;
        Ok(HudPass {
            pipeline,
            layout,
            vertices,
            count: hud.vertices().len() as u32,
            target: [target.width as f32, target.height as f32],
            slots: Vec::new(),
        })
    }

    /// From now on frame slot `slot` draws `hud` instead of the HUD the pass was made with.
    /// The caller has waited for the slot's fence, so the GPU no longer reads the slot's
    /// buffer: it is written in place (host-coherent or flushed by `Buffer::write`), or replaced
    /// by a larger one when `hud` has more vertices than it holds.
    pub(crate) fn write_slot(
        &mut self,
        ctx: &Arc<Context>,
        slot: usize,
        hud: &HudLayout,
    ) -> RenderResult<()> {
        if self.slots.len() <= slot {
            self.slots.resize_with(slot + 1, || None);
        }
        let bytes = as_bytes(hud.vertices());
        let needed = hud.vertices().len().max(1);
        let entry = &mut self.slots[slot];
        if entry.as_ref().is_none_or(|v| v.capacity < needed) {
            // Room for growth, so a longer line does not make a new buffer every frame.
            let capacity = needed.next_power_of_two().max(1024);
            let buffer = Buffer::new(
                ctx,
                &format!("frame {slot} hud vertices"),
                (capacity * std::mem::size_of::<HudVertex>()) as u64,
                vk::BufferUsageFlags::VERTEX_BUFFER,
                MemoryLocation::CpuToGpu,
            )?;
            *entry = Some(SlotVertices {
                buffer,
                capacity,
                count: 0,
            });
        }
        let Some(vertices) = entry.as_mut() else {
            return Ok(());
        };
        vertices.buffer.write(0, bytes)?;
        vertices.count = hud.vertices().len() as u32;
        Ok(())
    }

    /// Records the HUD's draw for a frame in slot `slot`; the viewport must cover the whole
    /// target.
    pub(crate) fn record(&self, rec: &Recorder<'_>, slot: usize) {
        let (buffer, count) = match self.slots.get(slot) {
            Some(Some(own)) => (&own.buffer, own.count),
            _ => (&self.vertices, self.count),
        };
        if count == 0 {
            return;
        }
        rec.begin_label("hud");
        rec.bind_graphics_pipeline(&self.pipeline);
        rec.push_constants(
            &self.layout,
            vk::ShaderStageFlags::VERTEX,
            0,
            bytemuck::bytes_of(&self.target),
        );
        rec.bind_vertex_buffers(0, &[(buffer, 0)]);
        rec.draw(count, 1);
        rec.end_label();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hud_vertex_is_the_28_bytes_hud_vert_reads() {
        // locations 0, 1: R32G32_SFLOAT at 0 and 8; 2: R8G8B8A8_UNORM at 16; 3: R32G32_UINT at 20.
        assert_eq!(std::mem::size_of::<HudVertex>(), 28);
        assert_eq!(offset_of!(HudVertex, texel), 8);
        assert_eq!(offset_of!(HudVertex, color), 16);
        assert_eq!(offset_of!(HudVertex, rows), 20);
    }

    #[test]
    fn glyph_rows_pack_the_font_rows_low_byte_first() {
        // 'A' in the font: rows 0x0C, 0x1E, 0x33, 0x33, 0x3F, 0x33, 0x33, 0x00.
        assert_eq!(glyph_rows('A'), [0x3333_1E0C, 0x0033_333F]);
    }

    #[test]
    fn characters_outside_printable_ascii_draw_as_a_question_mark() {
        assert_eq!(glyph_rows('é'), glyph_rows('?'));
        assert_eq!(glyph_rows('\u{7}'), glyph_rows('?'));
    }

    #[test]
    fn text_is_one_quad_per_visible_character() {
        let mut hud = HudLayout::default();
        let width = hud.text(0.0, 0.0, 2, "a b", TEXT_COLOR);
        assert_eq!(width, 48.0);
        assert_eq!(hud.vertices().len(), 2 * 6);
        // The second glyph starts two 16-pixel cells in.
        assert_eq!(hud.vertices()[6].position, [32.0, 0.0]);
    }

    #[test]
    fn a_colour_bar_has_one_row_per_pixel_in_the_colour_of_its_centre() {
        let mut hud = HudLayout::default();
        // A map that returns t * 100 in red: row r of 4 is at t = 1 - (r + 0.5) / 4.
        fn map(t: f64) -> [u8; 3] {
            [(t * 100.0).round() as u8, 0, 0]
        }
        hud.color_bar([0.0, 10.0], [5.0, 14.0], map);
        assert_eq!(hud.vertices().len(), 4 * 6);
        let reds: Vec<u8> = hud.vertices().chunks(6).map(|q| q[0].color[0]).collect();
        let expected: Vec<u8> = [88.0, 63.0, 38.0, 13.0]
            .iter()
            .map(|&r| linear_rgba([r as u8, 0, 0])[0])
            .collect();
        assert_eq!(reds, expected);
    }

    #[test]
    fn the_glyph_scale_grows_by_one_every_256_pixels_of_the_smaller_side() {
        assert_eq!(scale_for(64, 64), 1);
        assert_eq!(scale_for(511, 511), 1);
        assert_eq!(scale_for(512, 512), 2);
        assert_eq!(scale_for(768, 1024), 3);
        assert_eq!(scale_for(100, 2048), 1);
    }

    #[test]
    fn a_single_panel_without_legend_has_no_hud() {
        assert!(frame_hud(256, 256, &[], None).is_empty());
        assert!(frame_hud(256, 256, &[""], None).is_empty());
    }

    #[test]
    fn the_legend_stays_inside_the_image() {
        let legend = Legend {
            title: "lfemur weight".into(),
            colormap: crate::render::colors::viridis,
            ticks: vec![(0.0, "0".into()), (0.5, "0.5".into()), (1.0, "1".into())],
        };
        for (w, h) in [(256, 256), (512, 512), (640, 360), (160, 2048)] {
            let hud = frame_hud(w, h, &["LBS", "DQS"], Some(&legend));
            for v in hud.vertices() {
                assert!((0.0..=(2 * w) as f32).contains(&v.position[0]), "{v:?}");
                assert!((0.0..=h as f32).contains(&v.position[1]), "{v:?}");
            }
        }
    }
}
