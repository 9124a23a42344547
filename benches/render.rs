//! Render throughput of the sveta walk on the current device (`cargo bench --bench render`).
//!
//! Measured side by side in one run, medians of repeated runs:
//! - frames/s rendering only, with readback, and with readback plus PNG encoding;
//! - vertex throughput of the skinning shader against a pass-through shader on the same mesh
//!   (rasterization discarded, so only vertex work counts);
//! - the palette upload per frame, in µs and as a share of the render-only frame.
//!
//! Needs `../shared/data`; says so and exits when it is absent.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use marionette::character::{Character, CharacterSpec};
use marionette::gpu::{Context, ContextOptions};
use marionette::render::framing::{CameraMode, Framing};
use marionette::render::output::{FrameWriter, OutputPlan};
use marionette::render::sink::{Discard, FrameSink};
use marionette::render::skinned::{RendererOptions, SkinnedMesh, SkinnedRenderer};
use marionette::rig::{Retarget, RootMotion};

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

#[derive(Clone, Copy, PartialEq)]
enum Capture {
    RenderOnly,
    Readback,
    ReadbackPng,
}

fn run(
    ctx: &Arc<Context>,
    character: &Character,
    size: u32,
    capture: Capture,
) -> (f64, Vec<f64>, f64) {
    let framing = Framing::new(character, size, size, CameraMode::Fixed);
    let mut renderer = SkinnedRenderer::new(
        ctx,
        &SkinnedMesh::of(character),
        RendererOptions {
            width: size,
            height: size,
            readback: capture != Capture::RenderOnly,
            shadows: false,
        },
    )
    .expect("renderer");
    let dir = std::env::temp_dir().join("marionette-bench-render");
    let mut writer = (capture == Capture::ReadbackPng).then(|| {
        FrameWriter::spawn(OutputPlan {
            png_dir: Some(dir.clone()),
            gif: None,
        })
        .expect("writer")
    });
    // Each finished frame goes to a sink, as in `render`: the PNG writer, or nowhere.
    let mut discard = Discard;
    let sink: &mut dyn FrameSink = match writer.as_mut() {
        Some(w) => w,
        None => &mut discard,
    };
    let mut animator = character.animator();
    let frames = character.frame_count();
    let started = Instant::now();
    renderer
        .render_frames(
            frames,
            |i, input| {
                animator.palette_f32(i, input.palette);
                input.view_proj = framing.camera.view_proj(framing.aspect());
                input.ground = framing.ground;
                Ok(())
            },
            |i, image| sink.take(i, image),
        )
        .expect("render");
    let encode = writer
        .map(|w| w.finish().expect("finish").encode_seconds / frames as f64)
        .unwrap_or(0.0);
    let seconds = started.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    (
        frames as f64 / seconds,
        renderer.upload_seconds().to_vec(),
        encode,
    )
}

fn main() {
    let data = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data"));
    if !data.is_dir() {
        eprintln!("SKIPPED: ../shared/data not found; the render benchmark needs the sveta walk");
        return;
    }
    let spec = CharacterSpec::shared_walk(&data, Retarget::Seed, RootMotion::Full);
    let character = Character::load(&spec).expect("load sveta");
    let ctx = Context::new(&ContextOptions::default()).expect("vulkan");
    let info = ctx.info();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "device: {} ({}), LP_NUM_THREADS={}, load average {}",
        info.name,
        info.driver_info,
        std::env::var("LP_NUM_THREADS").unwrap_or_else(|_| "unset".into()),
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    let size = 512;
    let repeats = 7;
    let frames = character.frame_count();
    println!(
        "sveta walk 02_01: {frames} frames at {size}x{size}, {} GPU vertices, {} bones; median of {repeats} runs",
        character.obj.vertices.len(),
        character.rig.len()
    );
    // The three modes take turns within each repeat, so load changes on the shared machine
    // hit all of them alike and the ratios stay fair.
    let modes = [Capture::RenderOnly, Capture::Readback, Capture::ReadbackPng];
    let mut fps: Vec<Vec<f64>> = vec![Vec::new(); modes.len()];
    let mut uploads = Vec::new();
    let mut encodes = Vec::new();
    for _ in 0..repeats {
        for (m, &capture) in modes.iter().enumerate() {
            let (f, up, encode) = run(&ctx, &character, size, capture);
            fps[m].push(f);
            if capture == Capture::ReadbackPng {
                encodes.push(encode);
            }
            if capture == Capture::RenderOnly {
                uploads.extend(up);
            }
        }
    }
    let results: Vec<f64> = fps.iter_mut().map(|v| median(v)).collect();
    let labels = ["render only", "with readback", "readback + PNG"];
    for (label, fps) in labels.iter().zip(&results) {
        println!(
            "  {label:<16} {fps:7.1} frames/s  ({:5.2} ms/frame, {:+5.1}% vs render only)",
            1000.0 / fps,
            100.0 * (results[0] / fps - 1.0)
        );
    }
    println!(
        "  PNG encoding     {:7.2} ms/frame on the writer thread (overlaps rendering when a core is free)",
        median(&mut encodes) * 1e3
    );
    let upload = median(&mut uploads);
    println!(
        "  palette upload   {:7.2} µs/frame ({} bytes), {:.3}% of the render-only frame",
        upload * 1e6,
        character.rig.len() * 64,
        100.0 * upload * results[0]
    );

    let mut renderer = SkinnedRenderer::new(
        &ctx,
        &SkinnedMesh::of(&character),
        RendererOptions {
            width: 256,
            height: 256,
            readback: false,
            shadows: false,
        },
    )
    .expect("renderer");
    let instances = 40;
    let vertices = f64::from(renderer.vertex_count()) * f64::from(instances);
    let mut skin = renderer
        .time_vertex_stage(false, instances, 15)
        .expect("skin timing");
    let mut pass = renderer
        .time_vertex_stage(true, instances, 15)
        .expect("pass-through timing");
    let (skin, pass) = (median(&mut skin), median(&mut pass));
    println!(
        "  vertex stage     skinning {:6.1} M vertices/s, pass-through {:6.1} M vertices/s (ratio {:.2})",
        vertices / skin / 1e6,
        vertices / pass / 1e6,
        skin / pass
    );
}
