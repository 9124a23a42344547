//! Timing one cell of the matrix: one strategy, one mesh, one palette size, one instance count.
//!
//! Frames run one at a time (`SkinnedRenderer::timed_frame`: prepare, write, record, submit,
//! wait), so each span is the cost of its own step and the frame is their sum. `warmup` frames,
//! and at least `MIN_WARMUP_SECONDS`, are thrown away (caches, first-touch page faults,
//! lavapipe's lazily compiled shader variants and sleeping threads), then `frames` are kept.
//! After each kept frame the two references are timed (`floor`). Beside them, a plain `memcpy`
//! of the same byte count, measured the same number of times, gives the physical limit the host
//! write is compared with.
//!
//! The host spans come from frames that write no GPU timestamps (`measure_cell`); the
//! timestamps come from as many frames of their own (`measure_gpu`), because on lavapipe
//! writing and reading them back costs as much as a small frame itself.

use std::hint::black_box;
use std::time::Instant;

use glam::Mat4;

use super::crowd::Crowd;
use super::floor::EmptyPass;
use super::plan::MeshKind;
use crate::gpu::command::EmptySubmission;
use crate::render::RenderResult;
use crate::render::light::LightView;
use crate::render::silhouette::median;
use crate::render::skinned::{FrameSpans, FrameTimings, SkinnedRenderer};
use crate::render::upload::UploadPath;

/// Median and 90th percentile of a set of samples (seconds).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub median: f64,
    pub p90: f64,
}

impl Stats {
    /// The median is the crate's one (`render::silhouette::median`: the middle sample, the upper
    /// one of an even count); p90 the sample at rank ceil(0.9 n). Empty input gives zeros.
    pub fn of(samples: &[f64]) -> Stats {
        if samples.is_empty() {
            return Stats::default();
        }
        let mut sorted = samples.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let p90_rank = ((n as f64 * 0.9).ceil() as usize).clamp(1, n);
        Stats {
            median: median(samples.iter().copied()).unwrap_or(0.0),
            p90: sorted[p90_rank - 1],
        }
    }
}

/// Every figure of one cell.
#[derive(Clone, Debug)]
pub struct CellResult {
    pub strategy: UploadPath,
    pub mesh: MeshKind,
    pub bones: u32,
    pub instances: u32,
    pub frames: usize,
    /// Bytes the host writes per frame: palettes (or skinned vertices for cpu-skinning).
    pub bytes_per_frame: u64,
    /// Draw commands a frame records (every pass), and compute dispatches (compute-skin):
    /// the same in every frame of a cell.
    pub draw_calls: u32,
    pub dispatches: u32,
    /// The frame's spans: `prepare` is the CPU palette computation (FK of every instance plus
    /// its placement in the grid); the GPU's are none when the device has no timestamps.
    pub spans: FrameSpans<Stats>,
    /// The whole frame on the host: from before FK to after the fence.
    pub frame: Stats,
    /// Whether the host spans above come from frames that also wrote the timestamps (and so
    /// include their cost). The run keeps them only for cells slower than `plan::RETIME_BELOW`.
    pub host_timestamped: bool,
    /// A `memcpy` of `bytes_per_frame` bytes between two ordinary host buffers.
    pub memcpy: Stats,
    /// The floor: an empty command buffer's submit + fence, timed after each frame of the cell
    /// (so it sees the same machine load as the frames).
    pub floor: Stats,
    /// The empty pass: the frame's rendering pass alone (no upload, no draws) into a target of
    /// the same size, timed after each frame of the cell like `floor`.
    pub pass_floor: Stats,
}

impl CellResult {
    /// Effective host-write bandwidth, bytes per second (median).
    pub fn write_bandwidth(&self) -> f64 {
        self.bytes_per_frame as f64 / self.spans.host_write.median.max(1e-12)
    }

    pub fn memcpy_bandwidth(&self) -> f64 {
        self.bytes_per_frame as f64 / self.memcpy.median.max(1e-12)
    }

    /// The frame's median over the floor's.
    pub fn frame_vs_floor(&self) -> f64 {
        self.frame.median / self.floor.median.max(1e-12)
    }

    /// The frame's median over the empty pass's: what the upload and the draws add over the
    /// pass no strategy can remove.
    pub fn frame_vs_pass(&self) -> f64 {
        self.frame.median / self.pass_floor.median.max(1e-12)
    }

    /// `upload GB/s / memcpy GB/s`.
    pub fn write_vs_memcpy(&self) -> f64 {
        self.write_bandwidth() / self.memcpy_bandwidth().max(1e-12)
    }
}

/// Warm-up lasts at least this long as well as `warmup` frames: a few frames of a 100 µs cell
/// are too short for lavapipe's worker threads and the caches to settle.
pub const MIN_WARMUP_SECONDS: f64 = 0.02;

/// What a cell needs besides the renderer.
pub struct CellSettings {
    pub mesh: MeshKind,
    pub instances: u32,
    pub warmup: usize,
    pub frames: usize,
    pub view_proj: Mat4,
    /// The light's view, for the shadow pass of `--passes 2`.
    pub light: LightView,
}

/// Renders `settings.warmup` frames (and at least `MIN_WARMUP_SECONDS` of them), then
/// `settings.frames` more; `after` hears about each frame with its host wall time and whether it
/// is kept (past the warm-up). `first_frame` numbers the frames (it advances, so that
/// consecutive cells keep moving).
fn run_frames(
    renderer: &mut SkinnedRenderer,
    crowd: &mut Crowd<'_>,
    settings: &CellSettings,
    first_frame: &mut usize,
    mut after: impl FnMut(usize, FrameTimings, f64, bool) -> RenderResult<()>,
) -> RenderResult<()> {
    let instances = settings.instances;
    let warming = Instant::now();
    let mut warm_frames = 0;
    let mut kept = 0;
    loop {
        let warm =
            warm_frames >= settings.warmup && warming.elapsed().as_secs_f64() >= MIN_WARMUP_SECONDS;
        if warm && kept == settings.frames {
            return Ok(());
        }
        let index = *first_frame;
        *first_frame += 1;
        let started = Instant::now();
        let timings = renderer.timed_frame(index, |input| {
            crowd.fill(index, instances as usize, input.palette);
            input.instances = instances;
            input.view_proj = settings.view_proj;
            input.light = settings.light;
            input.draw_ground = false;
            Ok(())
        })?;
        let frame = started.elapsed().as_secs_f64();
        after(index, timings, frame, warm)?;
        if warm {
            kept += 1;
        } else {
            warm_frames += 1;
        }
    }
}

/// Times `settings.frames` frames of `renderer` drawing `crowd`, each followed by the two
/// references (`empty`, `empty_pass`). When `renderer` writes timestamps, the cell's GPU
/// figures come from the same frames, and its host spans include the timestamps' cost
/// (`CellResult::host_timestamped`).
pub fn measure_cell(
    renderer: &mut SkinnedRenderer,
    crowd: &mut Crowd<'_>,
    settings: &CellSettings,
    empty: &EmptySubmission,
    empty_pass: &EmptyPass,
    first_frame: &mut usize,
) -> RenderResult<CellResult> {
    let instances = settings.instances;
    let mut kept: Vec<(FrameTimings, f64)> = Vec::with_capacity(settings.frames);
    let mut floor = Vec::with_capacity(settings.frames);
    let mut pass_floor = Vec::with_capacity(settings.frames);
    run_frames(
        renderer,
        crowd,
        settings,
        first_frame,
        |index, timings, frame, warm| {
            // Both references right after the frame, in alternating order so that neither
            // always follows the frame's own tail.
            let (empty_submit, pass) = if index % 2 == 0 {
                let e = empty.time()?;
                (e, empty_pass.time()?)
            } else {
                let p = empty_pass.time()?;
                (empty.time()?, p)
            };
            if warm {
                kept.push((timings, frame));
                floor.push(empty_submit);
                pass_floor.push(pass);
            }
            Ok(())
        },
    )?;
    let bytes = renderer.bytes_per_frame(instances);
    let spans = kept.iter().map(|(t, _)| t.spans).collect::<Vec<_>>();
    let spans = FrameSpans::over(&spans, Stats::of);
    Ok(CellResult {
        strategy: renderer.upload(),
        mesh: settings.mesh,
        bones: renderer.bone_count() as u32,
        instances,
        frames: kept.len(),
        bytes_per_frame: bytes,
        draw_calls: kept.iter().map(|(t, _)| t.draw_calls).max().unwrap_or(0),
        dispatches: kept.iter().map(|(t, _)| t.dispatches).max().unwrap_or(0),
        frame: Stats::of(&kept.iter().map(|(_, f)| *f).collect::<Vec<_>>()),
        host_timestamped: spans.gpu_total.is_some(),
        spans,
        memcpy: time_memcpy(bytes as usize, settings.frames.max(1)),
        floor: Stats::of(&floor),
        pass_floor: Stats::of(&pass_floor),
    })
}

/// `repeats` copies of `bytes` bytes between ordinary host buffers, in the upload's access
/// pattern: the source is rewritten before each copy (as FK rewrites the palettes), and the
/// copies go to one of two destination slots in turn (as the ring's frame slots do). Both are
/// touched beforehand, so no page fault is timed.
pub fn time_memcpy(bytes: usize, repeats: usize) -> Stats {
    let bytes = bytes.max(1);
    let mut src: Vec<u8> = (0..bytes).map(|i| i as u8).collect();
    let mut slots = [vec![0u8; bytes], vec![0u8; bytes]];
    let samples: Vec<f64> = (0..repeats + 2)
        .map(|k| {
            src.fill(k as u8);
            black_box(&mut src);
            let dst = &mut slots[k % 2];
            let started = Instant::now();
            dst.copy_from_slice(black_box(&src));
            black_box(dst);
            started.elapsed().as_secs_f64()
        })
        .collect();
    // The first copy into each slot is its warm-up.
    Stats::of(&samples[2..])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_p90_of_ten_samples() {
        let samples: Vec<f64> = (1..=10).rev().map(f64::from).collect();
        // Sorted 1..10: the median is the upper middle (6), p90 the 9th (9).
        assert_eq!(
            Stats::of(&samples),
            Stats {
                median: 6.0,
                p90: 9.0
            }
        );
    }

    #[test]
    fn one_sample_is_its_own_median_and_p90() {
        assert_eq!(
            Stats::of(&[2.5]),
            Stats {
                median: 2.5,
                p90: 2.5
            }
        );
    }

    #[test]
    fn a_cells_spans_summarise_each_span_and_keep_a_gpu_span_only_when_every_frame_has_it() {
        let frame = |k: f64, gpu: Option<f64>| FrameSpans {
            prepare: k,
            cpu_skinning: 10.0 * k,
            host_write: 100.0 * k,
            record: -k,
            submit_wait: 0.5,
            gpu_transfer: gpu,
            gpu_total: Some(k),
        };
        let frames = [
            frame(3.0, Some(1.0)),
            frame(1.0, None),
            frame(2.0, Some(1.0)),
        ];
        let cell = FrameSpans::over(&frames, Stats::of);
        // Three samples: the median is the middle one, p90 the 3rd (rank ceil(2.7)).
        let stats = |median, p90| Stats { median, p90 };
        assert_eq!(cell.prepare, stats(2.0, 3.0));
        assert_eq!(cell.cpu_skinning, stats(20.0, 30.0));
        assert_eq!(cell.host_write, stats(200.0, 300.0));
        assert_eq!(cell.record, stats(-2.0, -1.0));
        assert_eq!(cell.submit_wait, stats(0.5, 0.5));
        assert_eq!(cell.gpu_transfer, None);
        assert_eq!(cell.gpu_total, Some(stats(2.0, 3.0)));
    }
}
