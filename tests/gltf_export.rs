//! glTF 2.0 export (issue 17, docs/gltf.md): Khronos' validator accepts the files and catches
//! a broken one; the `gltf` crate's reading of a file, skinned from the glTF data alone,
//! matches `marionette skin`; Blender's importer agrees.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DMat4, DQuat, DVec3};
use marionette::character::{Character, CharacterParts, CharacterSpec};
use marionette::demo::DemoCharacter;
use marionette::render::skinned::SkinnedMesh;
use marionette::rig::{FrameRange, Retarget, RootMotion, Timing};

/// A fresh folder for one test under cargo's per-target scratch space.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("gltf_export")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn marionette() -> Command {
    Command::new(env!("CARGO_BIN_EXE_marionette"))
}

/// `marionette SUBCOMMAND` on `spec`'s input files and retarget mode.
fn on_inputs(subcommand: &str, spec: &CharacterSpec) -> Command {
    let mut cmd = common::character_command(subcommand, spec);
    cmd.arg("--retarget").arg(match spec.retarget {
        Retarget::Seed => "seed",
        Retarget::Absolute => "absolute",
        Retarget::Auto => "auto",
    });
    cmd
}

use common::run_ok;

/// Exports sveta walking (`spec`) at `fps` to `out`.
fn export_walk(spec: &CharacterSpec, fps: f64, out: &Path) {
    run_ok(
        on_inputs("export-gltf", spec)
            .arg("--fps")
            .arg(fps.to_string())
            .arg("--out")
            .arg(out)
            .arg("--quiet"),
    );
}

/// The demo character prepared as `demo` prepares it (all frames at 30 fps), without a GPU.
fn demo_character() -> Character {
    let demo = DemoCharacter::build().expect("the demo builds");
    let spec = CharacterSpec {
        mesh: "demo.obj".into(),
        weights: "attachment.out".into(),
        rig: "skeleton.out".into(),
        asf: "demo.asf".into(),
        amc: "demo.amc".into(),
        joint_map: Some("joint_names.txt".into()),
        retarget: Retarget::Seed,
        root_motion: RootMotion::Full,
        frames: FrameRange::ALL,
        timing: Timing::new(demo.source_fps, 30.0).unwrap(),
        up: Default::default(),
    };
    Character::from_parts(
        CharacterParts {
            obj: demo.obj.clone(),
            attachment: demo.attachment.clone(),
            fitted: demo.fitted.clone(),
            asf: demo.asf.clone(),
            amc: demo.amc.clone(),
            joint_map: Some((demo.joint_map.clone(), "joint_names.txt".into())),
        },
        &spec,
    )
    .expect("the demo character prepares")
}

// ---------------------------------------------------------------------------------------------
// Khronos glTF-Validator

/// The validator's summary and the codes of its messages.
#[derive(Debug)]
struct Report {
    errors: u64,
    warnings: u64,
    infos: u64,
    hints: u64,
    codes: Vec<(String, u64)>,
    /// The validator's own counts over the scene's draw calls (`info.totalVertexCount`,
    /// `info.totalTriangleCount`).
    vertices: u64,
    triangles: u64,
}

/// Runs `tests/gltf/validate.mjs` (the npm package pinned in tests/gltf/package.json) on `path`.
fn validate(path: &Path) -> Report {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/gltf");
    assert!(
        dir.join("node_modules/gltf-validator").is_dir(),
        "the glTF validator is not installed: run `make deps` (npm ci in tests/gltf)"
    );
    let output = Command::new("node")
        .arg(dir.join("validate.mjs"))
        .arg(path)
        .output()
        .expect("node runs (make deps installs it)");
    assert!(
        output.status.success(),
        "the validator failed on {}:\n{}",
        path.display(),
        String::from_utf8_lossy(&output.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).expect("a JSON report");
    let issues = &json["issues"];
    let count = |key: &str| issues[key].as_u64().expect("a count");
    let codes = issues["messages"]
        .as_array()
        .expect("messages")
        .iter()
        .map(|m| {
            (
                m["code"].as_str().unwrap_or("").to_string(),
                m["severity"].as_u64().unwrap_or(99),
            )
        })
        .collect();
    let report = Report {
        errors: count("numErrors"),
        warnings: count("numWarnings"),
        infos: count("numInfos"),
        hints: count("numHints"),
        codes,
        vertices: json["info"]["totalVertexCount"].as_u64().unwrap_or(0),
        triangles: json["info"]["totalTriangleCount"].as_u64().unwrap_or(0),
    };
    eprintln!(
        "validator on {}: {} errors, {} warnings, {} infos, {} hints",
        path.display(),
        report.errors,
        report.warnings,
        report.infos,
        report.hints
    );
    report
}

fn assert_clean(report: &Report, what: &str) {
    assert_eq!(
        (report.errors, report.warnings),
        (0, 0),
        "{what}: {:?}",
        report.codes
    );
}

#[test]
fn the_validator_accepts_the_demo_glb() {
    let dir = scratch("demo");
    let export = dir.join("export");
    run_ok(
        marionette()
            .args([
                "demo", "--frames", "3", "--size", "64x64", "--quiet", "--out",
            ])
            .arg(dir.join("frames"))
            .arg("--export")
            .arg(&export),
    );
    let glb = export.join("demo.glb");
    assert_clean(&validate(&glb), "demo.glb");
    // The file holds the 3 frames rendered, at the demo's 30 fps: key i at i / 30 s.
    let skinned = Skinned::read(&glb);
    let expected: Vec<f32> = (0..3).map(|i| (i as f64 / 30.0) as f32).collect();
    assert_eq!(skinned.times, expected);
}

#[test]
fn the_validator_accepts_sveta_walking_in_both_retarget_modes() {
    let data = require_shared_data!("the_validator_accepts_sveta_walking_in_both_retarget_modes");
    let dir = scratch("sveta");
    for (retarget, name) in [(Retarget::Seed, "seed"), (Retarget::Absolute, "absolute")] {
        let spec = CharacterSpec::shared_walk(&data, retarget, RootMotion::Full);
        let glb = dir.join(format!("sveta_02_01_{name}.glb"));
        export_walk(&spec, 30.0, &glb);
        assert_clean(&validate(&glb), name);
    }
}

#[test]
fn the_validator_catches_weights_that_do_not_sum_to_one() {
    let dir = scratch("broken");
    let glb = dir.join("demo.glb");
    marionette::export::write_gltf(&demo_character(), &glb).unwrap();
    assert_clean(&validate(&glb), "the unbroken file");

    // Halve every weight in the binary chunk: each vertex's weights then sum to 0.5.
    let mut bytes = std::fs::read(&glb).unwrap();
    let glb_file = gltf::Gltf::from_slice(&bytes).unwrap();
    let primitive = glb_file
        .meshes()
        .next()
        .unwrap()
        .primitives()
        .next()
        .unwrap();
    let weights = primitive
        .get(&gltf::Semantic::Weights(0))
        .expect("WEIGHTS_0");
    let view = weights.view().expect("a buffer view");
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let bin_start = 12 + 8 + json_len + 8;
    let start = bin_start + view.offset() + weights.offset();
    for i in 0..weights.count() * 4 {
        let at = start + 4 * i;
        let w = f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        bytes[at..at + 4].copy_from_slice(&(0.5 * w).to_le_bytes());
    }
    let broken = dir.join("broken.glb");
    std::fs::write(&broken, &bytes).unwrap();
    let report = validate(&broken);
    assert!(report.errors > 0, "{report:?}");
    assert!(
        report
            .codes
            .iter()
            .any(|(code, severity)| code == "ACCESSOR_WEIGHTS_NON_NORMALIZED" && *severity == 0),
        "expected the validator's non-normalised weights error: {:?}",
        report.codes
    );
}

#[test]
fn the_gltf_form_holds_the_glb_s_document_and_buffer() {
    let dir = scratch("json_form");
    let character = demo_character();
    let glb = dir.join("walk.glb");
    let gltf_path = dir.join("my walk.gltf");
    marionette::export::write_gltf(&character, &glb).unwrap();
    let summary = marionette::export::write_gltf(&character, &gltf_path).unwrap();
    assert_eq!(
        summary.files,
        vec![dir.join("my walk.bin"), gltf_path.clone()]
    );
    assert_clean(&validate(&gltf_path), "my walk.gltf");
    let from_glb = Skinned::read(&glb);
    let from_json = Skinned::read(&gltf_path);
    assert_eq!(from_glb.buffer, from_json.buffer);
    assert_eq!(from_glb.times, from_json.times);
    // Nothing but the three files: no temporary file is left behind.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["my walk.bin", "my walk.gltf", "walk.glb"]);
}

#[test]
fn joints_and_weights_are_the_gpu_s_four_largest() {
    let dir = scratch("influences");
    let character = demo_character();
    let glb = dir.join("demo.glb");
    marionette::export::write_gltf(&character, &glb).unwrap();
    let skinned = Skinned::read(&glb);
    let gpu = SkinnedMesh::of(&character);
    assert_eq!(skinned.joints.len(), gpu.vertices.len());
    for (i, vertex) in gpu.vertices.iter().enumerate() {
        assert_eq!(skinned.joints[i], gpu.joints[i], "vertex {i}");
        for c in 0..4 {
            assert!(
                (skinned.weights[i][c] - vertex.weights[c]).abs() <= 2.0 * f32::EPSILON,
                "vertex {i}"
            );
        }
        assert_eq!(skinned.positions[i], vertex.position);
    }
}

#[test]
fn frames_rate_root_motion_and_names_follow_render_s_flags() {
    let data = require_shared_data!("frames_rate_root_motion_and_names_follow_render_s_flags");
    let dir = scratch("flags");
    let spec = CharacterSpec::shared_walk(&data, Retarget::Seed, RootMotion::InPlace);
    let glb = dir.join("walk.glb");
    run_ok(
        on_inputs("export-gltf", &spec)
            .args([
                "--frames",
                "100..110",
                "--fps",
                "120",
                "--root-motion",
                "in-place",
            ])
            .arg("--out")
            .arg(&glb)
            .arg("--quiet"),
    );
    let file = gltf::Gltf::open(&glb).unwrap();
    let animation = file.animations().next().unwrap();
    assert_eq!(animation.name(), Some("02_01"));
    assert_eq!(file.meshes().next().unwrap().name(), Some("sveta"));
    // CMU's 02.asf: the root and 30 bones, named as in the file.
    let names: Vec<&str> = file.nodes().filter_map(|n| n.name()).collect();
    assert_eq!(names.len(), 32, "31 joints and the mesh node");
    assert_eq!(&names[..4], ["root", "lhipjoint", "lfemur", "ltibia"]);
    // Frames 100 to 109 at the capture's rate: 10 keys, 1/120 s apart.
    let skinned = Skinned::read(&glb);
    let expected: Vec<f32> = (0..10).map(|i| (i as f64 / 120.0) as f32).collect();
    assert_eq!(skinned.times, expected);
    // In place: the root's x and z keys never move.
    let root = skinned
        .channels
        .iter()
        .find(|c| c.node == 0 && !c.rotation)
        .expect("the root's translation channel");
    for key in &root.values {
        assert_eq!((key[0], key[2]), (root.values[0][0], root.values[0][2]));
    }
    assert!(
        root.values.iter().any(|k| k[1] != root.values[0][1]),
        "y still moves"
    );
}

// ---------------------------------------------------------------------------------------------
// Bad input and output

#[test]
fn bad_input_gets_the_same_error_as_render() {
    let dir = scratch("bad_input");
    let character = DemoCharacter::build().unwrap();
    let files = character.export(&dir).unwrap();
    // An AMC frame with a missing bone value.
    let amc = dir.join("demo.amc");
    let text = std::fs::read_to_string(&amc).unwrap();
    let broken: String = text
        .lines()
        .enumerate()
        .map(|(i, line)| {
            if i == 12 {
                line.rsplit_once(' ')
                    .map_or(line, |(head, _)| head)
                    .to_string()
            } else {
                line.to_string()
            }
        })
        .map(|line| line + "\n")
        .collect();
    std::fs::write(&amc, broken).unwrap();
    let spec = CharacterSpec {
        mesh: files[0].clone(),
        asf: files[1].clone(),
        amc: amc.clone(),
        rig: files[4].clone(),
        weights: files[5].clone(),
        joint_map: Some(files[6].clone()),
        retarget: Retarget::Seed,
        root_motion: RootMotion::Full,
        frames: FrameRange::ALL,
        timing: Timing::default(),
        up: Default::default(),
    };
    let out = dir.join("walk.glb");
    let export = on_inputs("export-gltf", &spec)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let render = on_inputs("render", &spec)
        .arg("--out")
        .arg(dir.join("frames"))
        .output()
        .unwrap();
    assert!(!export.status.success() && !render.status.success());
    let error = |o: &std::process::Output| {
        String::from_utf8_lossy(&o.stderr)
            .lines()
            .filter(|l| l.starts_with("error"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert!(error(&export).contains("demo.amc:13"), "{}", error(&export));
    assert_eq!(error(&export), error(&render));
    assert!(!out.exists());
}

#[test]
fn an_output_name_without_glb_or_gltf_is_refused_before_reading_input() {
    let dir = scratch("bad_extension");
    let output = marionette()
        .args([
            "export-gltf",
            "--mesh",
            "absent.obj",
            "--weights",
            "a",
            "--rig",
            "r",
        ])
        .args(["--asf", "a.asf", "--amc", "a.amc", "--out"])
        .arg(dir.join("walk.fbx"))
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("walk.fbx") && stderr.contains(".glb") && !stderr.contains("absent.obj"),
        "{stderr}"
    );
}

// ---------------------------------------------------------------------------------------------
// Round trip through the `gltf` crate

/// A glTF asset read back with the `gltf` crate: enough to skin its mesh at any keyframe time
/// with nothing but glTF's own rules (glTF 2.0 §3.7.3: `J_k = N_k IBM_k`).
struct Skinned {
    buffer: Vec<u8>,
    positions: Vec<[f32; 3]>,
    joints: Vec<[u16; 4]>,
    weights: Vec<[f32; 4]>,
    /// Per node its parent.
    parents: Vec<Option<usize>>,
    /// Per node its rest translation, rotation and scale.
    rest: Vec<(DVec3, DQuat, DVec3)>,
    skin_joints: Vec<usize>,
    inverse_bind: Vec<DMat4>,
    times: Vec<f32>,
    channels: Vec<Channel>,
}

/// One animation channel: its node, whether it animates the rotation (else the translation),
/// its key times and its values (3 or 4 components each).
struct Channel {
    node: usize,
    rotation: bool,
    times: Vec<f32>,
    values: Vec<Vec<f64>>,
}

impl Skinned {
    fn read(path: &Path) -> Skinned {
        let file = gltf::Gltf::open(path).expect("the gltf crate reads the file");
        let buffer_source = file.buffers().next().expect("one buffer").source();
        let buffer = match buffer_source {
            gltf::buffer::Source::Bin => file.blob.clone().expect("a GLB binary chunk"),
            gltf::buffer::Source::Uri(uri) => {
                let name = uri.replace("%20", " ").replace("%23", "#");
                std::fs::read(path.parent().unwrap().join(name)).unwrap()
            }
        };
        let get = |_: gltf::Buffer| Some(buffer.as_slice());
        let mesh = file.meshes().next().expect("one mesh");
        let primitive = mesh.primitives().next().expect("one primitive");
        let reader = primitive.reader(get);
        let positions = reader.read_positions().expect("POSITION").collect();
        let joints = reader
            .read_joints(0)
            .expect("JOINTS_0")
            .into_u16()
            .collect();
        let weights = reader
            .read_weights(0)
            .expect("WEIGHTS_0")
            .into_f32()
            .collect();

        let node_count = file.nodes().len();
        let mut parents = vec![None; node_count];
        let mut rest = Vec::with_capacity(node_count);
        for node in file.nodes() {
            for child in node.children() {
                parents[child.index()] = Some(node.index());
            }
            let (t, r, s) = node.transform().decomposed();
            rest.push((
                DVec3::from(t.map(f64::from)),
                DQuat::from_array(r.map(f64::from)),
                DVec3::from(s.map(f64::from)),
            ));
        }
        let skin = file.skins().next().expect("one skin");
        let skin_joints = skin.joints().map(|j| j.index()).collect();
        let inverse_bind = skin
            .reader(get)
            .read_inverse_bind_matrices()
            .expect("inverse bind matrices")
            .map(|m| DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from))))
            .collect();
        let animation = file.animations().next().expect("one animation");
        let mut channels = Vec::new();
        let mut times = Vec::new();
        for channel in animation.channels() {
            let reader = channel.reader(get);
            let inputs: Vec<f32> = reader.read_inputs().expect("inputs").collect();
            assert_eq!(
                channel.sampler().interpolation(),
                gltf::animation::Interpolation::Linear
            );
            let node = channel.target().node().index();
            let (rotation, values): (bool, Vec<Vec<f64>>) =
                match reader.read_outputs().expect("outputs") {
                    gltf::animation::util::ReadOutputs::Translations(t) => {
                        (false, t.map(|v| v.map(f64::from).to_vec()).collect())
                    }
                    gltf::animation::util::ReadOutputs::Rotations(r) => (
                        true,
                        r.into_f32().map(|v| v.map(f64::from).to_vec()).collect(),
                    ),
                    _ => panic!("only translations and rotations are exported"),
                };
            times = inputs.clone();
            channels.push(Channel {
                node,
                rotation,
                times: inputs,
                values,
            });
        }
        Skinned {
            buffer,
            positions,
            joints,
            weights,
            parents,
            rest,
            skin_joints,
            inverse_bind,
            times,
            channels,
        }
    }

    /// The mesh skinned at `time` (glTF 2.0 §3.11: LINEAR is lerp for translations and slerp
    /// for rotations between the neighbouring keys).
    fn skin_at(&self, time: f32) -> Vec<DVec3> {
        let mut local = self.rest.clone();
        for Channel {
            node,
            rotation,
            times: inputs,
            values,
        } in &self.channels
        {
            let i = inputs.partition_point(|&t| t <= time).saturating_sub(1);
            let j = (i + 1).min(inputs.len() - 1);
            let u = if j > i {
                f64::from((time - inputs[i]) / (inputs[j] - inputs[i])).clamp(0.0, 1.0)
            } else {
                0.0
            };
            if *rotation {
                let a = DQuat::from_slice(&values[i]);
                let b = DQuat::from_slice(&values[j]);
                local[*node].1 = a.slerp(b, u);
            } else {
                let a = DVec3::from_slice(&values[i]);
                let b = DVec3::from_slice(&values[j]);
                local[*node].0 = a.lerp(b, u);
            }
        }
        let mut global = vec![None::<DMat4>; local.len()];
        fn resolve(
            k: usize,
            parents: &[Option<usize>],
            local: &[(DVec3, DQuat, DVec3)],
            global: &mut [Option<DMat4>],
        ) -> DMat4 {
            if let Some(m) = global[k] {
                return m;
            }
            let (t, r, s) = local[k];
            let own = DMat4::from_scale_rotation_translation(s, r, t);
            let m = match parents[k] {
                Some(p) => resolve(p, parents, local, global) * own,
                None => own,
            };
            global[k] = Some(m);
            m
        }
        let palette: Vec<DMat4> = self
            .skin_joints
            .iter()
            .zip(&self.inverse_bind)
            .map(|(&node, ibm)| resolve(node, &self.parents, &local, &mut global) * *ibm)
            .collect();
        self.positions
            .iter()
            .zip(&self.joints)
            .zip(&self.weights)
            .map(|((p, j), w)| {
                let p = DVec3::from(p.map(f64::from));
                (0..4)
                    .map(|c| f64::from(w[c]) * palette[j[c] as usize].transform_point3(p))
                    .sum()
            })
            .collect()
    }
}

/// `marionette skin` at AMC frame `frame` (the f64 CPU reference), written into `dir`.
fn posed_obj(spec: &CharacterSpec, frame: u64, dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let posed = dir.join(format!("posed_{frame}.obj"));
    run_ok(
        on_inputs("skin", spec)
            .arg("--frame")
            .arg(frame.to_string())
            .arg("--out")
            .arg(&posed),
    );
    posed
}

fn diagonal(points: &[DVec3]) -> f64 {
    let min = points.iter().fold(DVec3::INFINITY, |m, p| m.min(*p));
    let max = points.iter().fold(DVec3::NEG_INFINITY, |m, p| m.max(*p));
    (max - min).length()
}

fn round_trip(retarget: Retarget, name: &str) {
    let data = require_shared_data!("round_trip");
    let dir = scratch(&format!("round_trip_{name}"));
    let spec = CharacterSpec::shared_walk(&data, retarget, RootMotion::Full);
    // At the capture's 120 fps every AMC frame is a keyframe: frame F is at (F - 1) / 120 s.
    let glb = dir.join("walk.glb");
    export_walk(&spec, 120.0, &glb);
    let skinned = Skinned::read(&glb);
    let obj = marionette::formats::obj::ObjMesh::load(&spec.mesh).unwrap();
    let tolerance = 1e-5 * diagonal(&obj.positions);
    for frame in [1u64, 100, 300] {
        let time = (frame - 1) as f32 / 120.0;
        assert!(skinned.times.contains(&time), "frame {frame} is a keyframe");
        let expected = common::obj_positions(&posed_obj(&spec, frame, &dir));
        let actual = skinned.skin_at(time);
        // glTF vertex i is the OBJ's GPU vertex i: the position it was made from.
        let worst = obj
            .vertices
            .iter()
            .zip(&actual)
            .map(|(v, p)| p.distance(expected[v.position_index as usize]))
            .fold(0.0, f64::max);
        eprintln!(
            "round trip {name} frame {frame}: max error {worst:.3e} (tolerance {tolerance:.3e} = 1e-5 of the diagonal)"
        );
        assert!(
            worst <= tolerance,
            "{name} frame {frame}: {worst} > {tolerance}"
        );
    }
}

#[test]
fn round_trip_matches_marionette_skin_in_seed_mode() {
    round_trip(Retarget::Seed, "seed");
}

#[test]
fn round_trip_matches_marionette_skin_in_absolute_mode() {
    round_trip(Retarget::Absolute, "absolute");
}

// ---------------------------------------------------------------------------------------------
// Blender

#[test]
fn blender_imports_the_bones_the_frames_and_the_posed_mesh() {
    let data = require_shared_data!("blender_imports_the_bones_the_frames_and_the_posed_mesh");
    if Command::new("blender").arg("--version").output().is_err() {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr().lock(),
            "SKIPPED blender_imports_the_bones_the_frames_and_the_posed_mesh: blender not found (make deps installs it)"
        );
        return;
    }
    let dir = scratch("blender");
    let tolerance = 1e-4 * diagonal(&common::obj_positions(&data.join("mesh/sveta.obj")));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/gltf/blender_check.py");
    for (retarget, name) in [(Retarget::Seed, "seed"), (Retarget::Absolute, "absolute")] {
        let spec = CharacterSpec::shared_walk(&data, retarget, RootMotion::Full);
        let glb = dir.join(format!("walk_{name}.glb"));
        export_walk(&spec, 120.0, &glb);
        // AMC frame 100 is output frame 99 at the capture's rate; 02_01 has 343 frames.
        let frame = 100u64;
        let posed = posed_obj(&spec, frame, &dir.join(name));
        let output = Command::new("blender")
            .args([
                "-b",
                "--factory-startup",
                "--python-exit-code",
                "1",
                "--python",
            ])
            .arg(&script)
            .arg("--")
            .arg(&glb)
            .args(["120", "31", "343"])
            .arg((frame - 1).to_string())
            .arg(&posed)
            .arg(tolerance.to_string())
            .output()
            .expect("blender runs");
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(
            output.status.success(),
            "blender's check failed ({name}):\n{stdout}\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let line = stdout
            .lines()
            .find(|l| l.starts_with("blender check:"))
            .expect("the script's summary line");
        eprintln!("{name}: {line}");
    }
}

// ---------------------------------------------------------------------------------------------
// Round trip through `render --gltf` (issue 23, "Round trip")

/// The demo's frames as `demo` renders them, and the frames of its exported `demo.glb` read back
/// as a glTF character, both drawn under the demo's camera, ground and light: they agree within
/// the reference tolerance. The file carries marionette's clay albedo as its material (without
/// it a reader draws glTF's default white), and its 30 fps keys are the demo's output frames.
///
/// The framing is shared on purpose: `render --gltf` frames a glTF file on what the file holds,
/// its lowest skinned point as the floor and the skin's box for the ground's extent, while
/// `demo` puts the ground at the capture's floor (y = 0 of the AMC, mapped) sized on the joints'
/// box, bone ends included; neither is in a glTF file (docs/gltf.md, "Round trip").
#[test]
fn the_demo_glb_read_back_draws_the_demo_s_frames() {
    use image::RgbaImage;
    use marionette::gpu::Validation;
    use marionette::render::animation::{
        AnimationOptions, FrameLook, FrameSelection, play_frames, render_animation, renderer_for,
    };
    use marionette::render::framing::{CameraMode, Framing};
    use marionette::render::gltf_character::GltfCharacter;
    use std::sync::atomic::AtomicBool;

    let dir = scratch("render_round_trip");
    let character = demo_character();
    let glb = dir.join("demo.glb");
    marionette::export::write_gltf(&character, &glb).expect("demo.glb is written");
    let gltf = GltfCharacter::load(&glb, None, character.timing.fps).expect("demo.glb loads");
    let frames = character.frame_count();
    assert_eq!(gltf.clip_frames(), frames, "one key per output frame");
    let (width, height) = (256, 256);
    // The demo's look: every output frame, the fixed camera, shadows on.
    let look = FrameLook {
        shadows: true,
        ..FrameLook::default()
    };
    let options = AnimationOptions {
        width,
        height,
        camera: CameraMode::Fixed,
        frames: FrameSelection::Output,
        progress: false,
        look,
    };
    let (demo, read_back) =
        common::gpu::with_validated_context(Validation::On, "demo.glb round trip", |ctx| {
            let interrupt = AtomicBool::new(false);
            let mut demo: Vec<RgbaImage> = Vec::new();
            render_animation(ctx, &character, &options, &mut demo, &interrupt).expect("demo");
            let framing = Framing::new(&character, width, height, options.camera);
            let renderer = renderer_for(ctx, &gltf.mesh, &options).expect("renderer");
            let mut animator = character.animator();
            let mut pose = gltf.asset.new_pose();
            let mut palette = vec![glam::Mat4::IDENTITY; gltf.figure.palette.len()];
            let mut read_back: Vec<RgbaImage> = Vec::new();
            play_frames(
                renderer,
                frames,
                &options,
                &mut read_back,
                &interrupt,
                |i, input| {
                    gltf.palette_f32_at(gltf.frame_time(i), &mut pose, &mut palette);
                    input.palette.copy_from_slice(&palette);
                    // The demo's camera, ground and light at the same output frame.
                    animator.pose(i);
                    let root = animator.root_position();
                    input.view_proj = framing.camera_for(root).view_proj(framing.aspect());
                    input.ground = framing.ground_for(root);
                    input.light = framing.light.view(animator.current_pose().joints());
                    Ok(())
                },
            )
            .expect("demo.glb frames");
            (demo, read_back)
        });
    let tolerance = common::reference::Tolerance::default();
    // The first, the last and three between.
    for frame in [0, frames / 4, frames / 2, 3 * frames / 4, frames - 1] {
        let (within, beyond) =
            common::reference::within_tolerance(&demo[frame], &read_back[frame], tolerance);
        common::note(&format!(
            "demo.glb round trip, frame {frame} of {frames}: {beyond} of {} pixels beyond {}/255",
            width * height,
            tolerance.channel
        ));
        assert!(
            within,
            "frame {frame}: {beyond} pixels differ by more than {}/255 from demo's",
            tolerance.channel
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Re-export of a glTF character (issue 23, "Every command")

/// The CPU skin (every influence, f64) of `file`'s clip `clip` at `times` seconds into it.
fn gltf_skin(file: &Path, clip: usize, times: &[f64]) -> Vec<Vec<DVec3>> {
    use marionette::formats::gltf::{Figure, GltfAsset};
    let asset = GltfAsset::load(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let figure = Figure::from_asset(&asset);
    let start = asset.clips[clip].start;
    let mut pose = asset.new_pose();
    let mut palette = vec![DMat4::IDENTITY; figure.palette.len()];
    times
        .iter()
        .map(|&t| {
            asset.pose_at(Some(clip), start + t, &mut pose);
            figure.palette(&pose, &mut palette);
            figure.skin_cpu(&palette)
        })
        .collect()
}

/// `export-gltf --gltf` on CesiumMan (as `.glb`) and RobotExpressive's `Dance` (as `.gltf` +
/// `.bin`): the validator reports 0 errors and 0 warnings, and the file read back skins, vertex
/// for vertex, to the input's positions at five times of the clip within 1e-5 of the posed
/// bounding box's diagonal (the file stores f32, the reading is f64).
#[test]
fn export_gltf_re_exports_a_gltf_character_that_skins_as_the_input() {
    let data = require_shared_data!();
    let dir = scratch("re_export");
    let cases = [
        ("CesiumMan_with_light.glb", "0", "cesium.glb", 2.0),
        ("RobotExpressive.glb", "Dance", "robot dance.gltf", 3.333),
    ];
    for (input, animation, output, length) in cases {
        let input = data.join("gltf").join(input);
        let out = dir.join(output);
        let printed = run_ok(
            marionette()
                .arg("export-gltf")
                .arg("--gltf")
                .arg(&input)
                .args(["--animation", animation, "--out"])
                .arg(&out),
        );
        eprintln!("{}", String::from_utf8_lossy(&printed.stdout).trim());
        let written = validate(&out);
        assert_clean(&written, output);
        // The validator counts the same vertices and triangles in both files.
        let read = validate(&input);
        assert_eq!(
            (written.vertices, written.triangles),
            (read.vertices, read.triangles),
            "{output}: vertices and triangles against the input's"
        );
        let input_clip = marionette::formats::gltf::GltfAsset::load(&input)
            .expect("the input loads")
            .clip_index(animation)
            .expect("the clip");
        let times: Vec<f64> = [0.0, 0.2, 0.45, 0.7, 1.0].map(|f| f * length).to_vec();
        let expected = gltf_skin(&input, input_clip, &times);
        // The output holds the one clip written.
        let actual = gltf_skin(&out, 0, &times);
        for ((t, want), got) in times.iter().zip(&expected).zip(&actual) {
            assert_eq!(want.len(), got.len(), "{output}: vertex count");
            let diag = diagonal(want);
            let worst = want
                .iter()
                .zip(got)
                .map(|(a, b)| (*a - *b).length())
                .fold(0.0, f64::max);
            common::note(&format!(
                "{output} at {t:.3} s: largest vertex error {worst:.2e} ({:.2e} of the diagonal {diag:.3})",
                worst / diag
            ));
            assert!(
                worst <= 1e-5 * diag,
                "{output} at {t} s: {worst} > 1e-5 of {diag}"
            );
        }
    }
}

/// `export-gltf --gltf` copies the clip's keys, so `--frames` is refused, and an unknown clip
/// is an error naming it; neither writes a file.
#[test]
fn export_gltf_from_gltf_refuses_frames_and_an_unknown_clip() {
    let data = require_shared_data!();
    let dir = scratch("re_export_refusals");
    let input = data.join("gltf/CesiumMan_with_light.glb");
    let out = dir.join("x.glb");
    for (args, expected) in [
        (["--frames", "0..3"], "--frames"),
        (["--animation", "NoSuchClip"], "NoSuchClip"),
    ] {
        let output = marionette()
            .arg("export-gltf")
            .arg("--gltf")
            .arg(&input)
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .expect("marionette runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}
