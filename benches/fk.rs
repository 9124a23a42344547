//! Benchmark: forward kinematics plus skinning matrices for the 31-bone CMU skeleton, and the
//! bench's crowd palettes (docs/profiling.md, "FK for crowds").
//!
//! `cargo bench --bench fk`. The crowd rows come first and need no data: 128 synthetic rigs of
//! 1024 bones, by the reference evaluation (`baseline`, what `Crowd::fill` was) and the fast one
//! on one thread, on the crowd's threads, and as `Crowd::fill` chooses between them, with the
//! cost of starting a scoped thread. The rest
//! reads subject 02, its 02_01 walk and the shared Pinocchio rig from `../shared/data` (skips
//! with a message when absent), and ends with sveta's crowd padded to 1024 bones. Each figure is the median over
//! repeated runs of the per-frame (or per-batch) time, with the minimum beside it; the
//! machine is noisy.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use glam::{DMat4, Mat4};
use marionette::character::{Character, CharacterSpec};
use marionette::formats::pinocchio::FittedSkeleton;
use marionette::formats::{amc::Amc, asf::Asf};
use marionette::profiling::crowd::Crowd;
use marionette::rig::{
    FrameRange, JointMapping, LocalPose, Motion, Retarget, Rig, RootMotion, RootPlacement,
    Skeleton, Timing,
};

const REPEATS: usize = 501;
const CHARACTERS: usize = 1000;

/// The crowd case of issue 18: the bench's largest tiny-mesh cell that is FK-bound.
const CROWD_BONES: usize = 1024;
const CROWD_INSTANCES: usize = 128;
/// Repeats of the crowd rows (a baseline frame is about 10 ms).
const CROWD_REPEATS: usize = 101;

/// Median and minimum of a set of timings.
#[derive(Clone, Copy)]
struct Figure {
    median: f64,
    min: f64,
}

impl Figure {
    /// `median (min)` in the unit given by `scale` (1e6 for microseconds).
    fn show(self, scale: f64) -> String {
        format!("{:.3} (min {:.3})", self.median * scale, self.min * scale)
    }
}

/// Over `REPEATS` runs of `run`, which does `per_run` units of work: seconds per unit. The
/// median is the figure to report; the minimum shows what a quiet machine gives.
fn time_per_unit(per_run: usize, run: impl FnMut()) -> Figure {
    time_repeated(REPEATS, per_run, run)
}

/// `time_per_unit` over `repeats` runs.
fn time_repeated(repeats: usize, per_run: usize, mut run: impl FnMut()) -> Figure {
    run(); // warm up
    let mut samples: Vec<f64> = (0..repeats)
        .map(|_| {
            let start = Instant::now();
            run();
            start.elapsed().as_secs_f64() / per_run as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    Figure {
        median: samples[samples.len() / 2],
        min: samples[0],
    }
}

/// One crowd's palettes, `CROWD_INSTANCES` of `crowd.bones()`, by the baseline and the fast
/// path (one thread, the crowd's threads, `fill`'s choice), all timed in this run; `ns/bone` is
/// per matrix.
fn crowd_rows(label: &str, crowd: &mut Crowd<'_>) {
    let bones = crowd.bones() * CROWD_INSTANCES;
    let threads = crowd.threads();
    let mut out = vec![Mat4::IDENTITY; bones];
    let mut frame = 0;
    let mut row = |name: &str, fill: &mut dyn FnMut(&mut Crowd<'_>, usize, &mut [Mat4])| {
        let figure = time_repeated(CROWD_REPEATS, bones, || {
            frame += 1;
            fill(crowd, frame, &mut out);
            black_box(&out);
        });
        println!(
            "  {label} {name:<28} {} ns/bone, {:.3} ms/frame",
            figure.show(1e9),
            figure.median * bones as f64 * 1e3
        );
    };
    row("baseline (Mat4, 1 thread)", &mut |c, f, o| {
        c.fill_mat4(f, CROWD_INSTANCES, o)
    });
    row("fast, 1 thread", &mut |c, f, o| {
        c.fill_on(f, CROWD_INSTANCES, o, 1)
    });
    row(&format!("fast, {threads} threads"), &mut |c, f, o| {
        c.fill_on(f, CROWD_INSTANCES, o, threads)
    });
    row("fast, fill (its choice)", &mut |c, f, o| {
        c.fill(f, CROWD_INSTANCES, o)
    });
}

/// The crowd rows that need no data, and what a scoped thread costs to start and join.
fn synthetic_crowd() {
    println!(
        "crowd: {CROWD_INSTANCES} instances x {CROWD_BONES} bones ({} matrices), median of {CROWD_REPEATS} frames",
        CROWD_INSTANCES * CROWD_BONES
    );
    crowd_rows(
        "synthetic",
        &mut Crowd::synthetic(CROWD_BONES, 1.0, CROWD_INSTANCES),
    );
    let spawn = time_per_unit(1, || {
        std::thread::scope(|scope| {
            scope.spawn(|| black_box(0));
        });
    });
    println!(
        "  std::thread::scope with one spawned thread (start + join): {} us",
        spawn.show(1e6)
    );
}

/// sveta's crowd as the bench's 1024-bone character cells compute it: her 31-bone rig (f64 FK,
/// the f32 palette) and synthetic bones after it.
fn character_crowd(data: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    let spec = CharacterSpec::shared_walk(data, Retarget::Seed, RootMotion::InPlace);
    let character = Character::load(&spec)?;
    crowd_rows(
        "sveta    ",
        &mut Crowd::character(&character, CROWD_BONES, 1.0, CROWD_INSTANCES),
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    synthetic_crowd();
    let data = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data"));
    if !data.is_dir() {
        eprintln!("SKIPPED fk benchmark: ../shared/data not found");
        return Ok(());
    }
    let asf = Asf::load(&data.join("mocap/02.asf"))?;
    let amc = Amc::load(&data.join("mocap/02_01.amc"), &asf)?;
    let fitted = FittedSkeleton::load(&data.join("pinocchio/cmu02_nothumbs/skeleton.out"))?;
    let skeleton = Skeleton::from_asf(&asf)?;
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL)?;
    let mapping = JointMapping::infer(&skeleton, &fitted)?;
    let frames: Vec<LocalPose> = (0..motion.len())
        .map(|i| {
            let mut local = motion.new_local_pose();
            motion.frame(i, &mut local);
            local
        })
        .collect();
    println!(
        "fk: {} bones, {} frames of 02_01, median of {REPEATS} runs",
        skeleton.len(),
        frames.len()
    );

    for (label, rig) in [
        ("unadapted", Rig::unadapted(&skeleton)),
        (
            "seed",
            Rig::adapt(&skeleton, &fitted, &mapping, Retarget::Seed)?,
        ),
        (
            "absolute",
            Rig::adapt(&skeleton, &fitted, &mapping, Retarget::Absolute)?,
        ),
    ] {
        let root = RootPlacement::new(&rig, &motion, RootMotion::Full);
        let mut pose = rig.new_pose();
        let mut matrices = vec![DMat4::IDENTITY; rig.len()];
        let fk_only = time_per_unit(frames.len(), || {
            for local in &frames {
                rig.pose(black_box(local), &root, &mut pose);
                black_box(&pose);
            }
        });
        let fk_skin = time_per_unit(frames.len(), || {
            for local in &frames {
                rig.pose(black_box(local), &root, &mut pose);
                rig.skinning_matrices(&pose, &mut matrices);
                black_box(&matrices);
            }
        });
        println!(
            "{label:>9}: FK {} us/frame, FK + {} skinning matrices (f64) {} us/frame",
            fk_only.show(1e6),
            rig.len(),
            fk_skin.show(1e6)
        );
    }

    // The renderer's path: sample at 30 fps, FK, and the f32 palette in weight-column order,
    // for 1000 characters each on its own frame.
    let rig = Rig::adapt(&skeleton, &fitted, &mapping, Retarget::Seed)?;
    let root = RootPlacement::new(&rig, &motion, RootMotion::Full);
    let timing = Timing::default();
    let samples = motion.sample_count(&timing);
    let columns = rig.attachment_bones().len();
    let mut palette = vec![Mat4::IDENTITY; CHARACTERS * columns];
    let mut local = motion.new_local_pose();
    let mut pose = rig.new_pose();
    let batch = time_per_unit(1, || {
        for (c, out) in palette.chunks_exact_mut(columns).enumerate() {
            motion.sample((c * 7) % samples, &timing, &mut local);
            rig.pose(&local, &root, &mut pose);
            rig.attachment_palette(&pose, out);
        }
        black_box(&palette);
    });
    println!(
        "{CHARACTERS} characters (sample + FK + {columns}-matrix f32 palette each): {} ms per batch",
        batch.show(1e3),
    );
    let fractional = Timing::new(120.0, 25.0)?;
    let sample_time = time_per_unit(motion.sample_count(&fractional), || {
        for i in 0..motion.sample_count(&fractional) {
            motion.sample(i, &fractional, &mut local);
            black_box(&local);
        }
    });
    println!(
        "sampling at 25 fps (slerp of {} rotations): {} us/frame",
        skeleton.len(),
        sample_time.show(1e6)
    );
    character_crowd(&data)
}
