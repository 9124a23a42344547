//! The HUD's frame statistics: frames per second and the median CPU and GPU frame times over
//! the last second of frames; the closing summary's bounded series; and [`RunStats`], what a
//! run has done so far.

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::gpu::ValidationCounter;
use crate::render::silhouette::median;

/// One presented frame's numbers.
#[derive(Clone, Copy, Debug)]
struct Sample {
    at: Instant,
    cpu: f64,
    gpu: Option<f64>,
}

#[derive(Debug, Default)]
pub struct FrameStats {
    samples: VecDeque<Sample>,
}

/// What the HUD prints.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Summary {
    pub fps: f64,
    /// Median seconds of CPU work per frame (from the wait for the frame slot to the present).
    pub cpu: f64,
    /// Median GPU seconds per frame (timestamps), when the device has them.
    pub gpu: Option<f64>,
}

const WINDOW: Duration = Duration::from_secs(1);

impl FrameStats {
    pub fn push(&mut self, at: Instant, cpu: f64, gpu: Option<f64>) {
        self.samples.push_back(Sample { at, cpu, gpu });
        while let Some(first) = self.samples.front() {
            if at.duration_since(first.at) > WINDOW {
                self.samples.pop_front();
            } else {
                break;
            }
        }
    }

    pub fn summary(&self) -> Summary {
        let n = self.samples.len();
        let span = match (self.samples.front(), self.samples.back()) {
            (Some(a), Some(b)) if n > 1 => b.at.duration_since(a.at).as_secs_f64(),
            _ => 0.0,
        };
        Summary {
            // n samples span n - 1 intervals.
            fps: if span > 0.0 {
                (n - 1) as f64 / span
            } else {
                0.0
            },
            cpu: median(self.samples.iter().map(|s| s.cpu)).unwrap_or(0.0),
            gpu: median(self.samples.iter().filter_map(|s| s.gpu)),
        }
    }
}

/// How many frames the closing summary's medians cover: the latest ones. A bound, so a window
/// left open for hours holds the same memory as one open for a minute (about a minute of
/// frames at 60 Hz, 8 bytes each per series).
pub const SUMMARY_FRAMES: usize = 4096;

/// One span's seconds (acquire, present, CPU, GPU, copy) over the latest [`SUMMARY_FRAMES`]
/// frames.
#[derive(Debug, Default)]
pub struct Series {
    values: VecDeque<f64>,
}

impl Series {
    pub fn push(&mut self, seconds: f64) {
        if self.values.len() == SUMMARY_FRAMES {
            self.values.pop_front();
        }
        self.values.push_back(seconds);
    }

    pub fn last(&self) -> Option<f64> {
        self.values.back().copied()
    }

    /// The median of the frames held (the crate's one, `render::silhouette::median`), `None`
    /// when none was pushed.
    pub fn median(&self) -> Option<f64> {
        median(self.values.iter().copied())
    }
}

/// The closing summary's five spans of a frame: a series of each while the window runs
/// (`FrameTimes<Series>`), their medians at the end (`FrameTimes<Option<f64>>`, `None` for a
/// span no frame timed).
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameTimes<T> {
    /// CPU seconds spent in vkAcquireNextImageKHR and in vkQueuePresentKHR.
    pub acquire: T,
    pub present: T,
    /// CPU frame time (from the wait for the frame slot to the present) and GPU frame time
    /// (timestamps).
    pub cpu: T,
    pub gpu: T,
    /// GPU seconds of each frame's copy (or blit) into its swapchain image (timestamps), part
    /// of `gpu`.
    pub copy: T,
}

impl<T> FrameTimes<T> {
    /// `f` of each span.
    pub fn map<U>(&self, f: impl Fn(&T) -> U) -> FrameTimes<U> {
        FrameTimes {
            acquire: f(&self.acquire),
            present: f(&self.present),
            cpu: f(&self.cpu),
            gpu: f(&self.gpu),
            copy: f(&self.copy),
        }
    }
}

/// What a run has done so far: the frames presented, the swapchains made, the HUD's last
/// second of frames and the closing summary's series.
#[derive(Debug)]
pub struct RunStats {
    pub presented: usize,
    pub swapchains_created: usize,
    /// The device's validation messages (`--validate`), counted up to the end of the run,
    /// destruction included.
    pub validation: Option<Arc<ValidationCounter>>,
    pub times: FrameTimes<Series>,
    recent: FrameStats,
    started: Instant,
    last_frame: Instant,
}

impl Default for RunStats {
    fn default() -> RunStats {
        RunStats {
            presented: 0,
            swapchains_created: 0,
            validation: None,
            times: FrameTimes::default(),
            recent: FrameStats::default(),
            started: Instant::now(),
            last_frame: Instant::now(),
        }
    }
}

impl RunStats {
    /// The clock starts when the window is up and its GPU objects are made.
    pub fn start_clock(&mut self) {
        self.started = Instant::now();
        self.last_frame = self.started;
    }

    /// Seconds since [`RunStats::start_clock`].
    pub fn seconds(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// A presented frame's CPU spans; the GPU's arrive later, when its slot is waited for.
    pub fn push_frame(&mut self, acquire: f64, present: f64, cpu: f64) {
        self.times.acquire.push(acquire);
        self.times.present.push(present);
        self.times.cpu.push(cpu);
        self.recent.push(Instant::now(), cpu, self.times.gpu.last());
    }

    /// The HUD's figures over the last second of frames.
    pub fn recent(&self) -> Summary {
        self.recent.summary()
    }

    /// Counts a presented frame; returns the seconds since the previous one (or since the
    /// clock started), which moves playback when it follows the clock.
    pub fn count_presented(&mut self) -> f64 {
        self.presented += 1;
        let elapsed = self.last_frame.elapsed().as_secs_f64();
        self.last_frame = Instant::now();
        elapsed
    }
}

#[cfg(test)]
mod tests {
    use super::{FrameStats, FrameTimes, SUMMARY_FRAMES, Series};
    use std::time::{Duration, Instant};

    #[test]
    fn a_series_keeps_only_the_latest_frames() {
        let mut series = Series::default();
        assert_eq!(series.median(), None);
        // 0, 1, ..., 2 * SUMMARY_FRAMES - 1: the window holds the upper half, whose median is
        // the upper of its middle two, SUMMARY_FRAMES * 1.5.
        for i in 0..2 * SUMMARY_FRAMES {
            series.push(i as f64);
        }
        assert_eq!(series.values.len(), SUMMARY_FRAMES);
        assert_eq!(series.last(), Some((2 * SUMMARY_FRAMES - 1) as f64));
        assert_eq!(series.median(), Some(SUMMARY_FRAMES as f64 * 1.5));
    }

    #[test]
    fn eleven_frames_a_tenth_of_a_second_apart_are_ten_fps_with_the_middle_time() {
        let start = Instant::now();
        let mut stats = FrameStats::default();
        for i in 0..11u32 {
            // CPU times 0, 1, ..., 10 ms: the median is 5 ms.
            stats.push(
                start + Duration::from_millis(100) * i,
                f64::from(i) * 1e-3,
                None,
            );
        }
        let s = stats.summary();
        assert!((s.fps - 10.0).abs() < 1e-9);
        assert!((s.cpu - 5e-3).abs() < 1e-12);
        assert_eq!(s.gpu, None);
        // A sample 2 s later leaves only itself and those within the last second.
        stats.push(start + Duration::from_secs(3), 1.0, Some(2e-3));
        assert_eq!(stats.summary().gpu, Some(2e-3));
    }

    #[test]
    fn the_summary_is_each_series_median_and_none_for_a_span_no_frame_timed() {
        let mut times = FrameTimes::<Series>::default();
        for (k, seconds) in [3.0, 1.0, 2.0].into_iter().enumerate() {
            times.acquire.push(seconds);
            times.present.push(10.0 * seconds);
            times.cpu.push(k as f64);
        }
        times.copy.push(0.5);
        let medians = times.map(Series::median);
        // Sorted 1, 2, 3: the middle is 2; the CPU's 0, 1, 2: 1.
        assert_eq!(medians.acquire, Some(2.0));
        assert_eq!(medians.present, Some(20.0));
        assert_eq!(medians.cpu, Some(1.0));
        assert_eq!(medians.gpu, None);
        assert_eq!(medians.copy, Some(0.5));
    }
}
