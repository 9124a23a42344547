//! The HUD's frame statistics: frames per second and the median CPU and GPU frame times over
//! the last second of frames.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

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
        let mut cpu: Vec<f64> = self.samples.iter().map(|s| s.cpu).collect();
        let mut gpu: Vec<f64> = self.samples.iter().filter_map(|s| s.gpu).collect();
        Summary {
            // n samples span n - 1 intervals.
            fps: if span > 0.0 {
                (n - 1) as f64 / span
            } else {
                0.0
            },
            cpu: median(&mut cpu).unwrap_or(0.0),
            gpu: median(&mut gpu),
        }
    }
}

fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let mid = values.len() / 2;
    Some(if values.len() % 2 == 0 {
        0.5 * (values[mid - 1] + values[mid])
    } else {
        values[mid]
    })
}

#[cfg(test)]
mod tests {
    use super::FrameStats;
    use std::time::{Duration, Instant};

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
}
