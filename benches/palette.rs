//! CPU side of the upload path (`cargo bench --bench palette`), medians of repeated runs:
//! - FK: the synthetic rig at each palette size of the matrix, and the real 31-bone CMU rig
//!   adapted to sveta when `../shared/data` is there;
//! - palette fill: 128 instances' palettes (FK at each instance's phase plus its grid
//!   position), as the benchmark's frames compute them;
//! - encoding into the upload layouts: mat4 (a copy) and the 48-byte affine rows;
//! - memcpy of the palette bytes, the limit the host write is measured against.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use glam::Mat4;
use marionette::character::{Character, CharacterSpec};
use marionette::gpu::palette::Encoding;
use marionette::profiling::crowd::{Crowd, SyntheticRig};
use marionette::render::skinned::SkinnedMesh;
use marionette::rig::{Retarget, RootMotion};
use marionette::skin::batch::{self, SkinnedVertex};

const REPEATS: usize = 201;
const INSTANCES: usize = 128;

/// Median seconds per run of `run` over `REPEATS` runs (after one warm-up run).
fn median_seconds(mut run: impl FnMut()) -> f64 {
    run();
    let mut samples: Vec<f64> = (0..REPEATS)
        .map(|_| {
            let started = Instant::now();
            run();
            started.elapsed().as_secs_f64()
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}

fn main() {
    println!("palette: CPU side of the upload path, median of {REPEATS} runs");
    for bones in [31usize, 64, 256, 1024] {
        let mut rig = SyntheticRig::new(bones);
        let mut palette = vec![Mat4::IDENTITY; bones];
        let mut frame = 0;
        let fk = median_seconds(|| {
            frame += 1;
            rig.palette(frame, &mut palette);
            black_box(&palette);
        });
        let mut crowd = Crowd::synthetic(bones, 1.0, INSTANCES);
        let mut palettes = vec![Mat4::IDENTITY; bones * INSTANCES];
        let fill = median_seconds(|| {
            frame += 1;
            crowd.fill(frame, INSTANCES, &mut palettes);
            black_box(&palettes);
        });
        let bytes = palettes.len() * 64;
        let mut mat4 = vec![0u8; bytes];
        let mut rows = vec![0u8; palettes.len() * 48];
        let encode_mat4 = median_seconds(|| {
            Encoding::Mat4.encode(black_box(&palettes), &mut mat4);
            black_box(&mat4);
        });
        let encode_rows = median_seconds(|| {
            Encoding::AffineRows.encode(black_box(&palettes), &mut rows);
            black_box(&rows);
        });
        let source = mat4.clone();
        let mut copy = vec![0u8; bytes];
        let memcpy = median_seconds(|| {
            copy.copy_from_slice(black_box(&source));
            black_box(&copy);
        });
        println!(
            "  {bones:>4} bones: FK {:8.2} µs/palette; {INSTANCES} instances ({:6} KiB): fill {:9.1} µs, encode mat4 {:8.1} µs, affine rows {:8.1} µs, memcpy {:8.1} µs ({:5.1} GB/s)",
            fk * 1e6,
            bytes / 1024,
            fill * 1e6,
            encode_mat4 * 1e6,
            encode_rows * 1e6,
            memcpy * 1e6,
            bytes as f64 / memcpy / 1e9
        );
    }
    let data = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data"));
    if !data.is_dir() {
        println!("  the CMU rig: SKIPPED (../shared/data not found)");
        return;
    }
    let spec = CharacterSpec::shared_walk(&data, Retarget::Seed, RootMotion::InPlace);
    let character = match Character::load(&spec) {
        Ok(c) => c,
        Err(e) => {
            println!("  the CMU rig: SKIPPED ({e})");
            return;
        }
    };
    let bones = character.rig.len();
    let mut animator = character.animator();
    let mut palette = vec![Mat4::IDENTITY; bones];
    let frames = character.frame_count();
    let mut frame = 0;
    let fk = median_seconds(|| {
        frame = (frame + 1) % frames;
        animator.palette_f32(frame, &mut palette);
        black_box(&palette);
    });
    let mut crowd = Crowd::character(&character, bones, 1.0, INSTANCES);
    let mut palettes = vec![Mat4::IDENTITY; bones * INSTANCES];
    let fill = median_seconds(|| {
        frame += 1;
        crowd.fill(frame, INSTANCES, &mut palettes);
        black_box(&palettes);
    });
    println!(
        "  CMU rig on sveta ({bones} bones): sample + FK + f32 palette {:.2} µs/palette; {INSTANCES} instances: fill {:.1} µs",
        fk * 1e6,
        fill * 1e6
    );
    // cpu-skinning's CPU half: where does a second thread pay?
    let rest = SkinnedMesh::of(&character).rest_vertices();
    let available = batch::default_threads();
    for copies in [1usize, 2, 4, 16] {
        let mut out = vec![SkinnedVertex::default(); rest.len() * copies];
        let mut line = format!(
            "  f32 skinning of {copies:>2} sveta ({:>6} vertices):",
            rest.len() * copies
        );
        for threads in 1..=available.min(4) {
            let t = median_seconds(|| {
                batch::skin_instances(&rest, &palettes, bones, &mut out, threads);
                black_box(&out);
            });
            line += &format!(
                " {threads} thread(s) {:8.1} µs ({:4.1} ns/vertex)",
                t * 1e6,
                t * 1e9 / (rest.len() * copies) as f64
            );
        }
        println!("{line}");
    }
}
