//! Every palette upload strategy renders the same pixels (the benchmark's correctness gate, run
//! under validation), the strategies with barriers or one range per frame (the transfers,
//! `instanced`, `compute-skin`'s dispatch) are clean under synchronization validation with two
//! frames in flight, with and without the shadow pass, `bench --quick` runs validation-clean and
//! reports every strategy, `bench --passes 2` draws every pass (and `compute-skin` skins once),
//! `bench` draws CesiumMan as its gltf mesh (and skips it, saying why, without the shared data),
//! and `render --upload` changes nothing in the frames.

mod common;

use std::path::Path;

use common::gpu::with_validated_context;
use marionette::character::CharacterSpec;
use marionette::gpu::Validation;
use marionette::gpu::palette::UploadStrategy;
use marionette::profiling::gate::{self, Verdict};
use marionette::render::upload::UploadPath;
use marionette::rig::{Retarget, RootMotion};

#[test]
fn every_strategy_renders_the_gate_scene_like_ubo_dynamic() {
    // 31 bones: 8-bit joints, small palettes; 1024: 16-bit joints, the largest uniform block.
    let outcomes = with_validated_context(Validation::On, "the gate", |ctx| {
        gate::run_gate(ctx, &UploadPath::ALL, &[31, 1024], false)
    });
    assert_eq!(outcomes.len(), UploadPath::ALL.len());
    for outcome in &outcomes {
        match (&outcome.strategy, &outcome.verdict) {
            (_, Verdict::Identical) => {}
            // CPU f32 skinning rounds differently from the GPU's (docs/profiling.md).
            (UploadPath::CpuSkinning, Verdict::WithinTolerance { .. }) => {}
            (UploadPath::Palette(UploadStrategy::PushDescriptor), Verdict::Skipped(reason)) => {
                eprintln!("push-descriptor skipped: {reason}");
            }
            (strategy, verdict) => panic!("{strategy}: {}", verdict.describe()),
        }
    }
}

#[test]
fn transfer_strategies_are_clean_under_synchronization_validation() {
    with_validated_context(
        Validation::Synchronization,
        "transfer strategies, synchronization validation",
        |ctx| {
            for strategy in [
                UploadPath::Palette(UploadStrategy::StagingCopy),
                UploadPath::Palette(UploadStrategy::UpdateBuffer),
                UploadPath::Palette(UploadStrategy::SsboIndexed),
                UploadPath::Palette(UploadStrategy::Instanced),
                UploadPath::CpuSkinning,
                UploadPath::ComputeSkin,
            ] {
                for shadows in [false, true] {
                    let frames =
                        gate::render_gate_frames(ctx, strategy, 64, shadows).expect("gate frames");
                    assert_eq!(frames.len(), gate::GATE_FRAMES, "{strategy}");
                }
            }
        },
    );
}

fn marionette() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/test-scratch")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Runs `marionette bench ARGS --quiet --json FILE` in scratch folder `name`, asserts it
/// succeeded with no validation message, and returns the JSON report and stdout (the table).
fn validated_bench(name: &str, args: &[&str]) -> (serde_json::Value, String) {
    let json = scratch(name).join("out.json");
    let output = marionette()
        .arg("bench")
        .args(args)
        .args(["--quiet", "--json"])
        .arg(&json)
        .output()
        .expect("run bench");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    let report = serde_json::from_str(&std::fs::read_to_string(&json).expect("json written"))
        .expect("valid JSON");
    (report, String::from_utf8_lossy(&output.stdout).into_owned())
}

/// Each `(strategy, instances, draw calls, dispatches)` cell of `report` has those counts.
fn assert_draw_counts(report: &serde_json::Value, expected: &[(&str, u32, u32, u32)]) {
    let cells = report["cells"].as_array().expect("cells");
    for &(strategy, instances, draws, dispatches) in expected {
        let cell = cells
            .iter()
            .find(|c| c["strategy"] == strategy && c["instances"] == instances)
            .unwrap_or_else(|| panic!("{strategy} x {instances} measured"));
        assert_eq!(cell["draw_calls"], draws, "{strategy} x {instances}");
        assert_eq!(cell["dispatches"], dispatches, "{strategy} x {instances}");
    }
}

#[test]
fn quick_bench_is_validation_clean_and_reports_every_strategy() {
    // The quick preset with fewer frames: the figures are not the point here, the report is.
    let (report, stdout) = validated_bench(
        "bench_quick",
        &["--quick", "--frames", "3", "--warmup", "1", "--validate"],
    );
    let gate = report["gate"].as_array().expect("gate");
    assert_eq!(
        gate.len(),
        UploadPath::ALL.len(),
        "every strategy went through the gate"
    );
    let cells = report["cells"].as_array().expect("cells");
    for strategy in UploadPath::ALL {
        let measured = cells
            .iter()
            .filter(|c| c["strategy"] == strategy.name())
            .count();
        let skipped = report["skipped"]
            .as_array()
            .expect("skipped")
            .iter()
            .any(|s| s["strategy"] == strategy.name());
        // bones {31, 1024} x instances {1, 128}, or skipped with its reason.
        assert!(
            measured == 4 || (measured == 0 && skipped),
            "{strategy}: {measured} cells"
        );
    }
    // The write and floor targets of issue 7, instanced at 128 and 1024 instances (issue 18).
    assert_eq!(report["acceptance"].as_array().map(Vec::len), Some(4));
    assert!(stdout.contains("acceptance targets"), "{stdout}");
}

#[test]
fn instanced_and_compute_skin_pass_the_gate_under_synchronization_validation_with_their_draw_counts()
 {
    let (report, _) = validated_bench(
        "bench_crowd_sync",
        &[
            "--strategies",
            "ubo-dynamic,instanced,compute-skin",
            "--mesh",
            "tiny",
            "--bones",
            "31",
            "--instances",
            "1,16",
            "--frames",
            "2",
            "--warmup",
            "1",
            "--validate-sync",
        ],
    );
    for g in report["gate"].as_array().expect("gate") {
        assert_eq!(g["verdict"], "byte-identical", "{g}");
    }
    // Per frame, by construction: one draw per instance, one draw for all with instancing, and
    // compute-skin's one dispatch before one pass-through draw of the whole crowd.
    let expected = [
        ("ubo-dynamic", 16, 16, 0),
        ("instanced", 16, 1, 0),
        ("compute-skin", 16, 1, 1),
        ("instanced", 1, 1, 0),
        ("compute-skin", 1, 1, 1),
    ];
    assert_draw_counts(&report, &expected);
}

#[test]
fn passes_2_draws_every_pass_and_skins_once_in_compute_skin_under_synchronization_validation() {
    let (report, stdout) = validated_bench(
        "bench_passes_2",
        &[
            "--strategies",
            "ubo-dynamic,instanced,compute-skin,cpu-skinning",
            "--mesh",
            "tiny",
            "--bones",
            "31",
            "--instances",
            "1,16",
            "--passes",
            "2",
            "--frames",
            "2",
            "--warmup",
            "1",
            "--validate-sync",
        ],
    );
    assert_eq!(report["passes"], 2);
    assert!(stdout.contains("passes 2"), "{stdout}");
    // The gate renders its scene with the shadow pass too: the GPU paths stay byte-identical
    // to ubo-dynamic, cpu-skinning within its tolerance.
    for g in report["gate"].as_array().expect("gate") {
        let expected = if g["strategy"] == "cpu-skinning" {
            "within tolerance"
        } else {
            "byte-identical"
        };
        assert!(
            g["verdict"]
                .as_str()
                .is_some_and(|v| v.starts_with(expected)),
            "{g}"
        );
    }
    // Per frame, by construction: the shadow pass draws what the main pass draws, so every
    // draw count doubles; compute-skin still skins once (one dispatch) for both passes.
    let expected = [
        ("ubo-dynamic", 16, 32, 0),
        ("instanced", 16, 2, 0),
        ("compute-skin", 16, 2, 1),
        ("cpu-skinning", 16, 32, 0),
        ("ubo-dynamic", 1, 2, 0),
        ("compute-skin", 1, 2, 1),
    ];
    assert_draw_counts(&report, &expected);
}

#[test]
fn passes_2_on_sveta_ranks_the_three_ways_to_skin() {
    let data = require_shared_data!();
    let (report, stdout) = validated_bench(
        "bench_crossover",
        &[
            "--data",
            data.to_str().expect("a UTF-8 path"),
            "--strategies",
            "ubo-dynamic,compute-skin,cpu-skinning",
            "--mesh",
            "sveta",
            "--bones",
            "31",
            "--instances",
            "1",
            "--passes",
            "2",
            "--frames",
            "2",
            "--warmup",
            "1",
            "--validate",
        ],
    );
    let crossover = report["crossover"].as_array().expect("crossover");
    assert_eq!(crossover.len(), 1, "one instance count: {crossover:?}");
    assert_eq!(crossover[0]["instances"], 1);
    assert_eq!(crossover[0]["bones"], 31);
    let ranked = crossover[0]["fastest_first"].as_array().expect("ranked");
    let mut names: Vec<&str> = ranked
        .iter()
        .filter_map(|r| r["strategy"].as_str())
        .collect();
    let frames: Vec<f64> = ranked
        .iter()
        .filter_map(|r| r["frame_median_s"].as_f64())
        .collect();
    assert!(frames.windows(2).all(|w| w[0] <= w[1]), "{frames:?}");
    // The ranking is the cells' own frame medians, fastest first.
    let cells = report["cells"].as_array().expect("cells");
    for (name, frame) in names.iter().zip(&frames) {
        let cell = cells
            .iter()
            .find(|c| c["strategy"] == *name)
            .unwrap_or_else(|| panic!("{name} measured"));
        assert_eq!(cell["frame"]["median_s"].as_f64(), Some(*frame), "{name}");
    }
    names.sort_unstable();
    assert_eq!(names, ["compute-skin", "cpu-skinning", "ubo-dynamic"]);
    assert!(stdout.contains("wins"), "{stdout}");
}

#[test]
fn bench_refuses_a_third_pass() {
    let output = marionette()
        .args(["bench", "--quick", "--passes", "3"])
        .output()
        .expect("run bench");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("--passes"), "{stderr}");
}

#[test]
fn render_upload_changes_no_pixel() {
    let data = require_shared_data!();
    let render = |upload: &str, dir: &Path| {
        let output = common::render_command(&CharacterSpec::shared_walk(
            &data,
            Retarget::Seed,
            RootMotion::Full,
        ))
        .args([
            "--frames",
            "1..13",
            "--size",
            "256x256",
            "--quiet",
            "--validate",
            "--upload",
            upload,
            "--out",
        ])
        .arg(dir)
        .output()
        .expect("run render");
        assert!(
            output.status.success(),
            "{upload}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    };
    let reference = scratch("upload_default");
    render("ubo-dynamic", &reference);
    for upload in [
        "ssbo-indexed",
        "staging-copy",
        "ubo-mat3x4",
        "instanced",
        "compute-skin",
    ] {
        let dir = scratch(&format!("upload_{upload}"));
        render(upload, &dir);
        for frame in ["frame_00000.png", "frame_00001.png", "frame_00002.png"] {
            let a = std::fs::read(reference.join(frame)).expect("reference frame");
            let b = std::fs::read(dir.join(frame)).expect("frame");
            assert!(a == b, "{upload}: {frame} differs from ubo-dynamic's");
        }
    }
}

#[test]
fn bench_draws_cesium_man_as_a_character_of_the_matrix_under_synchronization_validation() {
    let data = require_shared_data!();
    let (report, stdout) = validated_bench(
        "bench_gltf",
        &[
            "--data",
            data.to_str().expect("a UTF-8 path"),
            "--strategies",
            "ubo-dynamic,instanced,compute-skin",
            "--mesh",
            "gltf",
            "--bones",
            "31",
            "--instances",
            "1,4",
            "--frames",
            "2",
            "--warmup",
            "1",
            "--validate-sync",
        ],
    );
    // CesiumMan by default: its skin's 19 joints (the issue) and one entry for each of its 3
    // unskinned primitives (4 draw calls, the validator's info); 5709 vertices and 4678
    // triangles, as the validator counts them.
    let described = report["environment"]["gltf_mesh"]
        .as_str()
        .expect("the gltf mesh is described");
    assert!(
        described.starts_with(
            "CesiumMan_with_light.glb: 22 palette entries, 5709 vertices, 4678 triangles"
        ),
        "{described}"
    );
    let cells = report["cells"].as_array().expect("cells");
    assert_eq!(cells.len(), 3 * 2, "every strategy at 1 and 4 instances");
    assert!(
        cells
            .iter()
            .all(|c| c["mesh"] == "gltf" && c["bones"] == 31),
        "{cells:?}"
    );
    // One figure per instance, as for sveta: a draw each, one for all with instancing, one
    // dispatch and one draw for compute-skin.
    let expected = [
        ("ubo-dynamic", 4, 4, 0),
        ("instanced", 4, 1, 0),
        ("compute-skin", 4, 1, 1),
    ];
    assert_draw_counts(&report, &expected);
    assert!(stdout.contains("gltf mesh: medians"), "{stdout}");
    assert!(
        stdout.contains("gltf mesh       CesiumMan_with_light.glb"),
        "{stdout}"
    );
}

#[test]
fn bench_without_the_shared_data_skips_the_gltf_cells_and_says_so() {
    let (report, _) = validated_bench(
        "bench_gltf_absent",
        &[
            "--data",
            "/nonexistent/shared-data",
            "--mesh",
            "gltf",
            "--strategies",
            "ubo-dynamic",
            "--bones",
            "31",
            "--frames",
            "1",
            "--validate",
        ],
    );
    assert_eq!(report["cells"].as_array().map(Vec::len), Some(0));
    let skipped = report["skipped"].as_array().expect("skipped");
    let reason = skipped
        .iter()
        .find(|s| s["mesh"] == "gltf")
        .and_then(|s| s["reason"].as_str())
        .unwrap_or_else(|| panic!("the gltf cells are skipped: {skipped:?}"));
    assert!(
        reason.ends_with(
            "CesiumMan_with_light.glb not found, so the gltf (CesiumMan) cells are skipped"
        ),
        "{reason}"
    );
}

#[test]
fn bench_gltf_needs_the_gltf_mesh_in_the_plan() {
    let output = marionette()
        .args(["bench", "--mesh", "tiny", "--gltf", "x.glb"])
        .output()
        .expect("run bench");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("--gltf x.glb"), "{stderr}");
    assert!(stderr.contains("which --mesh leaves out"), "{stderr}");
    let output = marionette()
        .args(["bench", "--gltf", "/nonexistent/x.glb", "--mesh", "gltf"])
        .output()
        .expect("run bench");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("/nonexistent/x.glb"), "{stderr}");
}
