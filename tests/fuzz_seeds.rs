//! The fuzzers' seed corpus (`fuzz/seeds/TARGET/`, docs/formats.md "Fuzzing"): every seed is
//! read by its target's reader here, so a seed that stops parsing (and would start the fuzzer
//! on the error path only) fails a normal test. Seeds named `bad-*` are meant to be refused.
//!
//! Part of the corpus is written by hand; the rest comes from the project's own generators
//! (the demo character's files, trimmed, and small glTF files built with `gltf-json`), never
//! from ../shared/data. `MARIONETTE_FUZZ_SEEDS=write cargo test --release --test fuzz_seeds`
//! (`make fuzz-seeds`) rewrites the generated ones.

mod common;
#[path = "common/gltf_build.rs"]
mod gltf_build;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use gltf_build::{Builder, Interpolation, Property, at, base64};
use gltf_json as json;
use marionette::batch::{Source, resolve};
use marionette::demo::DemoCharacter;
use marionette::formats::gltf::GltfAsset;
use marionette::formats::{
    Amc, Asf, Attachment, Bvh, FittedSkeleton, JointMap, ObjMesh, parse_input_skeleton, write_bvh,
};
use marionette::rig::bvh::bvh_from_motion;
use marionette::rig::{FrameRange, Motion, Skeleton};

/// The most bytes one target's seeds may hold: libFuzzer starts from them on every run, and
/// the repository keeps them small.
const TARGET_BUDGET: usize = 16 * 1024;

/// The fuzz targets (fuzz/Cargo.toml's `[[bin]]`s), each with its seed folder.
const TARGETS: [&str; 7] = ["asf", "amc", "bvh", "obj", "pinocchio", "gltf", "manifest"];

fn seeds_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds")
}

/// The fixed skeleton of the amc target, parsed.
fn fuzz_skeleton() -> Asf {
    let path = seeds_dir().join("asf/fuzz_skeleton.asf");
    Asf::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// A folder holding empty files under the names the manifest seeds use, as the manifest
/// target makes one (fuzz/fuzz_targets/manifest.rs).
fn manifest_folder() -> &'static Path {
    static FOLDER: OnceLock<PathBuf> = OnceLock::new();
    FOLDER.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz_seeds_manifest");
        std::fs::create_dir_all(&dir).unwrap();
        for name in [
            "a.obj",
            "b.obj",
            "s.asf",
            "walk.amc",
            "run.amc",
            "skeleton.out",
            "attachment.out",
            "joint_names.txt",
        ] {
            std::fs::write(dir.join(name), b"").unwrap();
        }
        dir
    })
}

/// What the target `target` makes of `bytes`: `Ok` when its reader accepts them. The
/// pinocchio target tries all four of Pinocchio's files; a seed is one of them, chosen by name.
fn read(target: &str, name: &str, bytes: &[u8]) -> Result<(), String> {
    let path = Path::new(name);
    let text = || std::str::from_utf8(bytes).map_err(|e| e.to_string());
    let e = |e: &dyn std::fmt::Display| e.to_string();
    match target {
        "asf" => Asf::parse(text()?, path).map(drop).map_err(|x| e(&x)),
        "amc" => Amc::parse(text()?, path, &fuzz_skeleton())
            .map(drop)
            .map_err(|x| e(&x)),
        "bvh" => Bvh::parse(text()?, path).map(drop).map_err(|x| e(&x)),
        "obj" => ObjMesh::parse(text()?, path).map(drop).map_err(|x| e(&x)),
        "pinocchio" => read_pinocchio(text()?, name),
        "gltf" => GltfAsset::parse(bytes, path).map(drop).map_err(|x| e(&x)),
        "manifest" => {
            let source = Source {
                path: manifest_folder().join(name),
                text: text()?.to_string(),
            };
            let manifest = source.parse().map_err(|x| e(&x))?;
            resolve(&source, &manifest).map(drop).map_err(|x| e(&x))
        }
        _ => Err(format!("no fuzz target {target}")),
    }
}

fn read_pinocchio(text: &str, name: &str) -> Result<(), String> {
    let path = Path::new(name);
    let e = |e: marionette::formats::FormatError| e.to_string();
    if name.contains("attachment") {
        let joints = Attachment::uniform_row_width(text).ok_or("rows of unequal width")? + 1;
        Attachment::parse(text, path, joints).map(drop).map_err(e)
    } else if name.contains("skeleton_in") {
        parse_input_skeleton(text, path).map(drop).map_err(e)
    } else if name.contains("joint_names") {
        JointMap::parse(text, path).map(drop).map_err(e)
    } else {
        FittedSkeleton::parse(text, path).map(drop).map_err(e)
    }
}

/// The files of one target's seed folder, sorted by name.
fn committed(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = seeds_dir().join(target);
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&path).unwrap())
        })
        .collect();
    files.sort();
    files
}

#[test]
fn every_seed_is_read_as_its_name_says_and_each_target_stays_small() {
    for target in TARGETS {
        let seeds = committed(target);
        assert!(seeds.len() >= 2, "{target}: {} seeds", seeds.len());
        let bytes: usize = seeds.iter().map(|(_, b)| b.len()).sum();
        assert!(
            bytes <= TARGET_BUDGET,
            "{target}: {bytes} bytes of seeds (at most {TARGET_BUDGET})"
        );
        for (name, bytes) in &seeds {
            let result = read(target, name, bytes);
            if name.starts_with("bad-") {
                assert!(result.is_err(), "{target}/{name} is read, but named bad-");
            } else if let Err(e) = result {
                panic!("{target}/{name}: {e}");
            }
        }
    }
}

/// The generated seeds: the demo character's files (the Pinocchio ones trimmed to a few
/// rows), its walk's first frames as BVH, and two small skinned, animated glTF files.
fn generated() -> Vec<(&'static str, &'static str, Vec<u8>)> {
    let demo = DemoCharacter::build().unwrap();
    let first_rows = |text: &str, rows: usize| -> Vec<u8> {
        text.split_inclusive('\n')
            .take(rows)
            .collect::<String>()
            .into_bytes()
    };
    let skeleton = Skeleton::from_asf(&demo.asf).unwrap();
    let first = demo.amc.frames[0].number;
    let frames = FrameRange {
        start: Some(first),
        end: Some(first + 2),
    };
    let motion = Motion::from_amc(&skeleton, &demo.amc, frames).unwrap();
    let bvh = bvh_from_motion(
        &skeleton,
        &motion,
        1.0 / demo.source_fps,
        Path::new("demo.bvh"),
    );
    let (glb, gltf) = small_gltf();
    vec![
        ("asf", "demo.asf", demo.asf_text.clone().into_bytes()),
        ("bvh", "demo.bvh", write_bvh(&bvh).into_bytes()),
        (
            "pinocchio",
            "demo_skeleton.out",
            demo.skeleton_out_text.clone().into_bytes(),
        ),
        (
            "pinocchio",
            "demo_skeleton_in.txt",
            demo.skeleton_in_text.clone().into_bytes(),
        ),
        (
            "pinocchio",
            "demo_joint_names.txt",
            demo.joint_names_text.clone().into_bytes(),
        ),
        (
            "pinocchio",
            "demo_attachment.out",
            first_rows(&demo.attachment_text, 8),
        ),
        ("gltf", "skinned.glb", glb),
        ("gltf", "skinned_data_uri.gltf", gltf),
    ]
}

/// A triangle skinned to a two-joint chain whose second joint turns and moves in a clip with
/// one channel of each interpolation: as a `.glb`, and as `.gltf` JSON with a data URI.
fn small_gltf() -> (Vec<u8>, Vec<u8>) {
    let build = || {
        let mut b = Builder::new();
        let influences = b.rigid_influences(&[0, 1, 1]);
        let mesh = b.mesh(
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[influences],
        );
        let root = b.node(at([0.0, 0.0, 0.0]));
        let tip = b.node(at([0.0, 1.0, 0.0]));
        b.set_children(root, &[tip]);
        let skin = b.skin(&[root, tip], None, Some(root));
        b.node(json::Node {
            mesh: Some(mesh),
            skin: Some(skin),
            ..Default::default()
        });
        let s = std::f32::consts::FRAC_1_SQRT_2;
        b.clip(
            "bend",
            &[
                (
                    tip,
                    Property::Rotation,
                    Interpolation::Linear,
                    &[0.0, 1.0],
                    &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, s, s],
                ),
                (
                    tip,
                    Property::Translation,
                    Interpolation::Step,
                    &[0.0, 0.5],
                    &[0.0, 1.0, 0.0, 0.0, 2.0, 0.0],
                ),
                (
                    root,
                    Property::Scale,
                    Interpolation::CubicSpline,
                    &[0.0, 1.0],
                    &[
                        0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, //
                        0.0, 0.0, 0.0, 2.0, 2.0, 2.0, 0.0, 0.0, 0.0,
                    ],
                ),
            ],
        );
        b
    };
    let (_, bin) = build().gltf("x");
    let uri = format!("data:application/octet-stream;base64,{}", base64(&bin));
    let (text, _) = build().gltf(&uri);
    (build().glb(), text)
}

#[test]
fn the_generated_seeds_are_read_and_written_on_request() {
    let write = std::env::var("MARIONETTE_FUZZ_SEEDS").is_ok_and(|v| v == "write");
    for (target, name, bytes) in generated() {
        if let Err(e) = read(target, name, &bytes) {
            panic!("generated seed {target}/{name}: {e}");
        }
        if write {
            let path = seeds_dir().join(target).join(name);
            marionette::files::write_atomic(&path, &bytes).unwrap();
            common::note(&format!("wrote {} ({} bytes)", path.display(), bytes.len()));
        }
    }
}
