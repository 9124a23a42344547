//! Where each finished frame goes. `render` and `demo` hand their frames to the PNG/GIF
//! writer, the reference tests keep them in memory; both run the one frame loop,
//! `render_animation`, so a reference image is exactly what `render` would write
//! (docs/architecture.md, "Reference images").

use image::RgbaImage;

use super::error::RenderResult;

/// Receives the frames of a run, each once and in order.
pub trait FrameSink {
    /// Takes output frame `index` (0-based, counting the frames of this run). An error stops
    /// the run: no further frame is rendered.
    fn take(&mut self, index: usize, image: RgbaImage) -> RenderResult<()>;
}

/// Drops every frame: for runs that time the readback and want nothing kept (`cargo bench
/// --bench render`).
pub struct Discard;

impl FrameSink for Discard {
    fn take(&mut self, _index: usize, _image: RgbaImage) -> RenderResult<()> {
        Ok(())
    }
}

/// Keeps every frame in memory, in the order rendered.
impl FrameSink for Vec<RgbaImage> {
    fn take(&mut self, _index: usize, image: RgbaImage) -> RenderResult<()> {
        self.push(image);
        Ok(())
    }
}
