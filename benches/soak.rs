//! Memory soak (`cargo bench --bench soak`): 10,000 frames of the sveta walk through the one
//! frame loop `render` uses, with readback, checking that resident memory stays flat.
//!
//! The walk (343 capture frames at 120 fps) is sampled at 3,600 fps, which interpolates it
//! into over 10,000 output frames of one run: every per-frame path (palette upload, draw,
//! readback, the hand-over to the sink) runs 10,000 times against one set of resources.
//! RSS is read from /proc/self/statm every 500 frames. After a warm-up of 1,000 frames
//! (allocator pools, driver caches) it may not grow by more than 8 MiB, far below one frame
//! per 500 leaked (64x64 RGBA is 16 KiB, so 18 leaked frames per sample would already show).
//!
//! Needs `../shared/data` and a Vulkan driver (lavapipe will do); says so and exits when the
//! data is absent. Exits with status 1 when the memory grows.

use std::sync::atomic::AtomicBool;

use marionette::character::{Character, CharacterSpec};
use marionette::gpu::{Context, ContextOptions};
use marionette::render::RenderResult;
use marionette::render::animation::{
    AnimationOptions, FrameLook, FrameSelection, render_animation,
};
use marionette::render::framing::CameraMode;
use marionette::render::sink::FrameSink;
use marionette::rig::{Retarget, RootMotion, Timing};

const SAMPLE_EVERY: usize = 500;
const WARM_UP_FRAMES: usize = 1_000;
const ALLOWED_GROWTH_BYTES: u64 = 8 << 20;

/// Resident set size in bytes (Linux: the second field of /proc/self/statm, in pages).
fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse().ok())
        .unwrap_or(0);
    pages * 4096
}

/// Drops each frame after touching it, and samples RSS.
struct RssSampler {
    samples: Vec<(usize, u64)>,
}

impl FrameSink for RssSampler {
    fn take(&mut self, index: usize, image: image::RgbaImage) -> RenderResult<()> {
        std::hint::black_box(image.as_raw().first());
        if index.is_multiple_of(SAMPLE_EVERY) {
            self.samples.push((index, rss_bytes()));
        }
        Ok(())
    }
}

fn main() {
    let data = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data"));
    if !data.is_dir() {
        eprintln!(
            "soak: ../shared/data not found (third-party data lives beside the repository); skipped"
        );
        return;
    }
    let mut spec = CharacterSpec::shared_walk(&data, Retarget::Seed, RootMotion::Full);
    spec.timing = Timing {
        source_fps: 120.0,
        fps: 3_600.0,
    };
    let character = Character::load(&spec).expect("load the shared walk");
    let frames = character.frame_count();
    assert!(frames >= 10_000, "{frames} frames");
    let ctx = Context::new(&ContextOptions::default()).expect("Vulkan");
    let mut sampler = RssSampler {
        samples: Vec::new(),
    };
    let started = std::time::Instant::now();
    render_animation(
        &ctx,
        &character,
        &AnimationOptions {
            width: 64,
            height: 64,
            camera: CameraMode::Fixed,
            frames: FrameSelection::Output,
            progress: false,
            look: FrameLook::default(),
        },
        &mut sampler,
        &AtomicBool::new(false),
    )
    .expect("render");
    let seconds = started.elapsed().as_secs_f64();
    let mib = |b: u64| b as f64 / (1 << 20) as f64;
    for (frame, rss) in &sampler.samples {
        println!("frame {frame:>6}: RSS {:7.1} MiB", mib(*rss));
    }
    let after_warm_up: Vec<u64> = sampler
        .samples
        .iter()
        .filter(|(f, _)| *f >= WARM_UP_FRAMES)
        .map(|&(_, r)| r)
        .collect();
    let (first, max) = (
        after_warm_up.first().copied().unwrap_or(0),
        after_warm_up.iter().copied().max().unwrap_or(0),
    );
    println!(
        "soak: {frames} frames in {seconds:.1} s; RSS {:.1} MiB after {WARM_UP_FRAMES} frames, at most {:.1} MiB after (growth {:.1} MiB, allowed {:.1})",
        mib(first),
        mib(max),
        mib(max.saturating_sub(first)),
        mib(ALLOWED_GROWTH_BYTES)
    );
    if max.saturating_sub(first) > ALLOWED_GROWTH_BYTES {
        eprintln!("soak: resident memory grew over the run");
        std::process::exit(1);
    }
}
