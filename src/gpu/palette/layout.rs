//! Where a source's palettes sit in its buffer: the one place that turns (frame, instance) into
//! a slot and a byte offset, and entries into byte sizes. Every strategy addresses its memory
//! through a `PaletteLayout`, so they cannot disagree on the arithmetic.
//!
//! The buffer holds `frames` frame slots of `instances` palettes each, slot
//! `(frame % frames) * instances + instance`. A palette is `entries` entries of the encoding's
//! size, and each starts `stride` bytes after the one before: its size rounded up to the device's
//! offset alignment, so that a dynamic offset or a descriptor's offset can select it.

use ash::vk;
use glam::Mat4;

use super::PaletteSpec;
use super::encoding::Encoding;
use crate::gpu::error::{GpuError, GpuResult};
use crate::gpu::ring::{UniformRing, align_up};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PaletteLayout {
    entries: u32,
    instances: u32,
    frames: u32,
    entry_bytes: u64,
    stride: u64,
}

/// The offset alignment a buffer range of descriptor type `kind` must start on.
pub fn offset_alignment(limits: &vk::PhysicalDeviceLimits, kind: vk::DescriptorType) -> u64 {
    match kind {
        vk::DescriptorType::STORAGE_BUFFER | vk::DescriptorType::STORAGE_BUFFER_DYNAMIC => {
            limits.min_storage_buffer_offset_alignment
        }
        _ => limits.min_uniform_buffer_offset_alignment,
    }
}

impl PaletteLayout {
    /// `frames` x `instances` slices of `entries` entries of `entry_bytes` each, every slice
    /// starting on `alignment` (a power of two; 0 or 1 for none).
    pub fn new(
        frames: u32,
        instances: u32,
        entries: u32,
        entry_bytes: u64,
        alignment: u64,
    ) -> PaletteLayout {
        let palette_bytes = u64::from(entries) * entry_bytes;
        PaletteLayout {
            entries,
            instances,
            frames,
            entry_bytes,
            stride: align_up(palette_bytes, alignment),
        }
    }

    /// The palettes `spec` asks for, `encoding`'s entries, each palette on `alignment`.
    pub fn of(spec: &PaletteSpec, encoding: Encoding, alignment: u64) -> PaletteLayout {
        PaletteLayout::new(
            spec.frames,
            spec.instances,
            spec.entries,
            encoding.entry_bytes() as u64,
            alignment,
        )
    }

    pub fn entries(&self) -> u32 {
        self.entries
    }

    pub fn instances(&self) -> u32 {
        self.instances
    }

    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// Bytes of one palette (payload, no padding).
    pub fn palette_bytes(&self) -> u64 {
        u64::from(self.entries) * self.entry_bytes
    }

    /// Distance between consecutive palettes: one palette rounded up to the alignment.
    pub fn stride(&self) -> u64 {
        self.stride
    }

    /// Palettes in the whole buffer: every instance of every frame slot.
    pub fn slots(&self) -> u32 {
        self.frames * self.instances
    }

    /// The frame slot that frame `frame` writes (frames in flight take turns).
    pub fn frame_slot(&self, frame: u32) -> u32 {
        frame % self.frames
    }

    /// The slot of palette `instance` of frame `frame`.
    pub fn slot(&self, frame: u32, instance: u32) -> u32 {
        self.frame_slot(frame) * self.instances + instance
    }

    /// Byte offset of palette `instance` of frame `frame`.
    pub fn offset(&self, frame: u32, instance: u32) -> u64 {
        u64::from(self.slot(frame, instance)) * self.stride
    }

    /// Bytes from a frame slot's first palette to the end of its `instances`-th: the range a
    /// copy or a barrier covers (the padding between palettes included, none after the last).
    pub fn frame_span(&self, instances: u32) -> u64 {
        u64::from(instances.saturating_sub(1)) * self.stride + self.palette_bytes()
    }

    /// Bytes the host writes for `instances` palettes (payload, no padding).
    pub fn payload(&self, instances: u32) -> u64 {
        u64::from(instances) * self.palette_bytes()
    }

    /// Bytes of a buffer that holds every slot.
    pub fn buffer_bytes(&self) -> u64 {
        u64::from(self.slots()) * self.stride
    }

    /// Writes `palettes` (encoded as `encoding`) into frame slot `frame`'s slices of `ring`
    /// and flushes them to the device; returns how many instances that was.
    pub fn write_ring(
        &self,
        ring: &mut UniformRing,
        frame: u32,
        encoding: Encoding,
        palettes: &[Mat4],
    ) -> GpuResult<u32> {
        let instances = self.count(palettes)?;
        let first = self.slot(frame, 0);
        self.scatter(encoding, palettes, ring.slices_mut(first, instances)?);
        ring.flush_slices(first, instances)?;
        Ok(instances)
    }

    /// Writes palette `i` of `palettes` at slot `i` of `dst` (a frame slot's bytes), each entry
    /// as `encoding` lays it out.
    pub fn scatter(&self, encoding: Encoding, palettes: &[Mat4], dst: &mut [u8]) {
        debug_assert_eq!(encoding.entry_bytes() as u64, self.entry_bytes);
        let entries = self.entries as usize;
        let bytes = self.palette_bytes() as usize;
        let stride = self.stride as usize;
        if stride == bytes {
            // No alignment padding between palettes: one copy for the whole frame.
            let total = palettes.len() / entries * bytes;
            encoding.encode(
                &palettes[..total / encoding.entry_bytes()],
                &mut dst[..total],
            );
            return;
        }
        for (i, palette) in palettes.chunks_exact(entries).enumerate() {
            let at = i * stride;
            encoding.encode(palette, &mut dst[at..at + bytes]);
        }
    }

    /// The number of palettes in `palettes`: a whole number of palettes, 1 to `instances`.
    pub fn count<T>(&self, palettes: &[T]) -> GpuResult<u32> {
        let entries = self.entries as usize;
        let instances = palettes.len() / entries.max(1);
        if entries == 0
            || !palettes.len().is_multiple_of(entries)
            || instances == 0
            || instances > self.instances as usize
        {
            return Err(GpuError::Unsupported(format!(
                "{} matrices are not 1 to {} palettes of {} entries",
                palettes.len(),
                self.instances,
                self.entries
            )));
        }
        Ok(instances as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::PaletteLayout;

    // 3 frames x 4 instances of 31 mat4 (1984 bytes), aligned to 256: stride 2048 (8 x 256).
    fn layout() -> PaletteLayout {
        PaletteLayout::new(3, 4, 31, 64, 256)
    }

    #[test]
    fn slots_run_frame_by_frame_and_wrap_with_the_frames_in_flight() {
        let l = layout();
        assert_eq!(l.palette_bytes(), 1984);
        assert_eq!(l.stride(), 2048);
        assert_eq!(l.slots(), 12);
        assert_eq!(l.slot(0, 0), 0);
        assert_eq!(l.slot(1, 2), 6);
        // Frame 4 reuses frame 1's slot (4 % 3 = 1).
        assert_eq!(l.slot(4, 3), 7);
        assert_eq!(l.offset(4, 3), 7 * 2048);
        assert_eq!(l.buffer_bytes(), 12 * 2048);
    }

    #[test]
    fn a_frame_span_includes_the_padding_between_palettes_but_not_after_the_last() {
        let l = layout();
        assert_eq!(l.frame_span(1), 1984);
        assert_eq!(l.frame_span(3), 2 * 2048 + 1984);
        assert_eq!(l.payload(3), 3 * 1984);
    }

    #[test]
    fn no_alignment_packs_the_palettes() {
        let l = PaletteLayout::new(2, 5, 12, 48, 1);
        assert_eq!(l.stride(), 576);
        assert_eq!(l.frame_span(5), l.payload(5));
    }

    #[test]
    fn count_accepts_whole_palettes_up_to_the_instances() {
        let l = layout();
        assert_eq!(l.count(&[0u8; 62]).ok(), Some(2));
        assert!(l.count(&[0u8; 0]).is_err());
        assert!(l.count(&[0u8; 63]).is_err());
        assert!(l.count(&[0u8; 31 * 5]).is_err());
    }
}
