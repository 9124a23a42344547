//! Parse throughput of the readers on the real data, in MB/s (10^6 bytes per second).
//!
//! `cargo bench --bench parse`. The headline figure is the largest AMC, `131_04.amc`
//! (837 KB); the aim is at least 100 MB/s, so that parsing is never the slow part of loading.
//! Each reader runs repeatedly and the median is printed (the machine is noisy). Only the
//! parse is timed: the file is read into memory once.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use marionette::formats::{Amc, Asf, Attachment, FittedSkeleton, ObjMesh};

/// Repeats per reader, and the least time spent on each.
const MIN_RUNS: usize = 15;
const MIN_TIME: Duration = Duration::from_secs(2);

fn median_seconds(mut run: impl FnMut()) -> (f64, usize) {
    run(); // warm the caches and the allocator
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < MIN_RUNS || start.elapsed() < MIN_TIME {
        let t = Instant::now();
        run();
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], times.len())
}

fn report(name: &str, bytes: usize, run: impl FnMut()) {
    let (seconds, runs) = median_seconds(run);
    println!(
        "{name:<28} {:>8.1} KB  median {:>8.3} ms  {:>7.1} MB/s  ({runs} runs)",
        bytes as f64 / 1e3,
        seconds * 1e3,
        bytes as f64 / seconds / 1e6
    );
}

fn read(dir: &Path, name: &str) -> (PathBuf, String) {
    let path = dir.join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (path, text)
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if !dir.is_dir() {
        println!("SKIPPED parse bench: ../shared/data not found");
        return;
    }
    let (asf_path, asf_text) = read(&dir, "mocap/131.asf");
    let asf = Asf::parse(&asf_text, &asf_path).expect("131.asf parses");
    let (amc_path, amc_text) = read(&dir, "mocap/131_04.amc");
    let frames = Amc::parse(&amc_text, &amc_path, &asf)
        .expect("131_04.amc parses")
        .frames
        .len();
    println!("131_04.amc: {frames} frames");
    report("AMC 131_04.amc", amc_text.len(), || {
        std::hint::black_box(Amc::parse(&amc_text, &amc_path, &asf).ok());
    });
    let (path, text) = read(&dir, "mocap/02_01.amc");
    let asf_02 = Asf::load(&dir.join("mocap/02.asf")).expect("02.asf parses");
    report("AMC 02_01.amc (CRLF)", text.len(), || {
        std::hint::black_box(Amc::parse(&text, &path, &asf_02).ok());
    });
    report("ASF 131.asf", asf_text.len(), || {
        std::hint::black_box(Asf::parse(&asf_text, &asf_path).ok());
    });
    let (path, text) = read(&dir, "pinocchio/cmu02_nothumbs/attachment.out");
    report("attachment.out", text.len(), || {
        std::hint::black_box(Attachment::parse(&text, &path, 29).ok());
    });
    let (path, text) = read(&dir, "pinocchio/cmu02_nothumbs/skeleton.out");
    report("skeleton.out", text.len(), || {
        std::hint::black_box(FittedSkeleton::parse(&text, &path).ok());
    });
    let (path, text) = read(&dir, "mesh/sveta.obj");
    report("OBJ sveta.obj (with tobj)", text.len(), || {
        std::hint::black_box(ObjMesh::parse(&text, &path).ok());
    });
    gltf_loading(&dir);
}

/// Loading a glTF character, excluding the GPU upload (issue 23: CesiumMan in at most 50 ms):
/// the parse alone, and everything up to the GPU-ready mesh (the file read, the parse, the
/// flattened figure and the packed `SkinnedMesh`).
fn gltf_loading(dir: &Path) {
    use marionette::formats::gltf::{Figure, GltfAsset};
    use marionette::render::gltf_character::GltfCharacter;
    for name in ["CesiumMan_with_light.glb", "RobotExpressive.glb"] {
        let path = dir.join("gltf").join(name);
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        report(&format!("glTF {name} parse"), bytes.len(), || {
            std::hint::black_box(GltfAsset::parse(&bytes, &path).ok());
        });
        report(&format!("glTF {name} to the GPU mesh"), bytes.len(), || {
            let character = GltfCharacter::load_untextured(&path, None, 30.0).ok();
            std::hint::black_box(character.map(|c| c.mesh.vertices.len()));
        });
        let asset = GltfAsset::parse(&bytes, &path).expect("the shared glTF parses");
        report(&format!("glTF {name} flatten only"), bytes.len(), || {
            std::hint::black_box(Figure::from_asset(&asset).positions.len());
        });
    }
}
