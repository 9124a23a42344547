//! 02_01 (walk) driving glTF skins of other skeletons (issue 24, "glTF skin as target";
//! docs/math.md §11.7, docs/gltf.md "Driven by a capture"): RobotExpressive, whose feet hang
//! from a floor root (an IK-style rig), and CesiumMan, whose joints are unnamed (`Bone_12`).
//! Per file: every matched bone's direction against the capture's own forward kinematics, the
//! feet against the capture's own figures (§11.5), the node matrices the skin is drawn with,
//! `render -v` on the command line, and frames rendered under validation against references.

mod common;

use std::path::Path;

use common::reference::{Tolerance, assert_matches_reference};
use common::stills::render_gltf_stills;
use glam::DVec3;
use image::RgbaImage;
use marionette::formats::amc::Amc;
use marionette::formats::asf::Asf;
use marionette::render::animation::FrameLook;
use marionette::render::framing::CameraMode;
use marionette::render::gltf_character::GltfCharacter;
use marionette::rig::contact::own_foot_report;
use marionette::rig::correspondence::{Chain, Found, JointTree};
use marionette::rig::mapping::angle_between;
use marionette::rig::plant::Feet;
use marionette::rig::{FrameRange, Motion, Rig, RootMotion, RootPlacement, Skeleton};

/// CMU's capture rate.
const SOURCE_FPS: f64 = 120.0;

/// `marionette` itself.
const MARIONETTE: &str = env!("CARGO_BIN_EXE_marionette");

/// The walk: 02.asf's skeleton and every frame of 02_01.
fn walk(data: &Path) -> (Skeleton, Motion) {
    let asf = Asf::load(&data.join("mocap/02.asf")).expect("02.asf");
    let skeleton = Skeleton::from_asf(&asf).expect("skeleton");
    let amc = Amc::load(&data.join("mocap/02_01.amc"), &asf).expect("02_01.amc");
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL).expect("motion");
    (skeleton, motion)
}

/// The driven rig's figures over the clip: the worst chord direction error (degrees) outside
/// the planting of a foot, the planted legs' angles apart, and the feet's height above the
/// floor over the leg and sliding over the stride during the capture's contacts, for the rig
/// (planted, docs/math.md §11.5) and for the capture's own ankles.
struct Figures {
    worst_degrees: f64,
    /// Outside planting, the largest angle between an attached joint's segment from its parent
    /// (where the drawn nodes put them) and its chord: 0 where the foot continues its shin.
    gap_degrees: f64,
    /// A planted leg's bones against their chords: median, 90th percentile and largest.
    planted_degrees: [f64; 3],
    chords: usize,
    contacts: usize,
    height: f64,
    own_height: f64,
    sliding: f64,
    own_sliding: f64,
}

fn measure(character: &GltfCharacter, skeleton: &Skeleton) -> Figures {
    let capture = character.capture.as_ref().expect("driven by the capture");
    let rig = &capture.drive.rig;
    let motion = &capture.motion;
    let chords = rig.cross_chords().expect("driven across skeletons");
    let plain = Rig::unadapted(skeleton);
    let plain_root = RootPlacement::new(&plain, motion, RootMotion::Full);
    let mut local = motion.new_local_pose();
    let (mut source, mut pose) = (plain.new_pose(), rig.new_pose());
    let mut nodes = character.asset.new_pose();
    let target = &capture.drive.target;
    // Per tree joint, the foot (0 left, 1 right) whose planting bends the bone ending there:
    // every leg joint below the hip.
    let mut leg_of = vec![None; target.tree.len()];
    for (chain, joints) in target.tree.chains() {
        let foot = match chain {
            Chain::LeftLeg => 0,
            Chain::RightLeg => 1,
            _ => continue,
        };
        for &j in joints.iter().skip(1) {
            leg_of[j] = Some(foot);
        }
    }
    let (mut worst, mut gap): (f64, f64) = (0.0, 0.0);
    let mut planted = Vec::new();
    for i in 0..motion.len() {
        motion.frame(i, &mut local);
        plain.pose(&local, &plain_root, &mut source);
        rig.pose(&local, &capture.root, &mut pose);
        let weights = [0, 1].map(|f| rig.planting_weight(f, local.frame));
        let in_planting = |j: usize| leg_of[j].is_some_and(|f: usize| weights[f] > 0.0);
        capture
            .drive
            .node_globals(&character.asset, &pose, &mut nodes);
        for (j, chord) in chords.iter().enumerate() {
            let (Some((from, to)), Some(p)) = (chord, target.tree.parents[j]) else {
                continue;
            };
            let want = source.ends[*to] - source.ends[*from];
            // In the tree's frame (the file's turned to face +z).
            let at = |k: usize| {
                target.facing * nodes.global[target.nodes[k]].transform_point3(DVec3::ZERO)
            };
            if !target.attached[j] {
                // Where the drawn nodes put the bone: from the parent node to the child node.
                let angle = angle_between(want, at(j) - at(p)).to_degrees();
                if in_planting(j) {
                    planted.push(angle);
                } else {
                    worst = worst.max(angle);
                }
                continue;
            }
            // A joint attached by the IK-style rule (docs/math.md §11.7.3): the parent node's
            // frame carries its rest bone along the chord, and the joint's own node should lie
            // at that bone's end, so the foot does not leave its shin.
            let (pn, jn) = (target.nodes[p], target.nodes[j]);
            let bind = |n: usize| target.bind(n).unwrap();
            let rest_bone =
                bind(jn).transform_point3(DVec3::ZERO) - bind(pn).transform_point3(DVec3::ZERO);
            let turn = glam::DMat3::from_mat4(nodes.global[pn])
                * glam::DMat3::from_mat4(bind(pn)).inverse();
            let carried = target.facing * (turn * rest_bone);
            let angle = angle_between(want, carried).to_degrees();
            if in_planting(j) {
                planted.push(angle);
            } else {
                worst = worst.max(angle);
                gap = gap.max(angle_between(want, at(j) - at(p)).to_degrees());
            }
        }
    }
    let source_tree = JointTree::from_skeleton(skeleton);
    let ankle = |name: &str| skeleton.bones.iter().position(|b| b.name == name).unwrap();
    let own = own_foot_report(
        &plain,
        motion,
        &plain_root,
        [ankle("ltibia"), ankle("rtibia")],
        source_tree.leg_length(),
        SOURCE_FPS,
    );
    let r = rig
        .cross_foot_report(motion, &capture.root)
        .expect("the feet are planted");
    planted.sort_by(f64::total_cmp);
    let at = |q: f64| {
        planted
            .get(((planted.len().max(1) - 1) as f64 * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    Figures {
        worst_degrees: worst,
        gap_degrees: gap,
        planted_degrees: [at(0.5), at(0.9), at(1.0)],
        chords: chords.iter().filter(|c| c.is_some()).count(),
        contacts: r.contacts,
        height: r.height_fraction(),
        own_height: own.height_fraction(),
        sliding: r.sliding_fraction(),
        own_sliding: own.sliding_fraction(),
    }
}

fn driven(data: &Path, file: &str, fps: f64) -> (GltfCharacter, Skeleton) {
    let (skeleton, motion) = walk(data);
    let mut character = GltfCharacter::load(&data.join(file), None, fps).expect("the model loads");
    character
        .drive_with(
            &skeleton,
            motion,
            None,
            RootMotion::Full,
            SOURCE_FPS,
            Feet::Plant,
        )
        .expect("driven by the walk");
    (character, skeleton)
}

/// `render --gltf`'s frames at 256x256 under validation, the fixed camera framed on the whole
/// walk, on output `frames` (at the character's rate).
fn stills(character: &mut GltfCharacter, frames: &[u64]) -> (Vec<RgbaImage>, String) {
    render_gltf_stills(
        character,
        frames,
        (256, 256),
        CameraMode::Fixed,
        &FrameLook::default(),
    )
}

fn report(name: &str, f: &Figures) {
    common::note(&format!(
        "{name}: {} chords, worst direction {:.1e}° outside planting (attached joints off their chord by up to {:.1e}°), a planted thigh or shin median {:.2}°, 90 % within {:.2}°, at most {:.2}°; over {} contacts, height above the floor {:.2} % of the leg (the capture's own ankles {:.2} %), sliding {:.2} % of the stride (capture {:.2} %)",
        f.chords,
        f.worst_degrees,
        f.gap_degrees,
        f.planted_degrees[0],
        f.planted_degrees[1],
        f.planted_degrees[2],
        f.contacts,
        100.0 * f.height,
        100.0 * f.own_height,
        100.0 * f.sliding,
        100.0 * f.own_sliding
    ));
}

/// Issue 24's acceptance: contact height at most 2 % of the leg and sliding at most 5 % of the
/// stride, over the capture's own contacts (the capture's ankles, measured against their own,
/// show 6.8 % and 4.7 %: a walking ankle rises with the heel before the toes leave the floor).
/// The planted feet hold them; every matched bone outside a planted leg keeps its chord, and a
/// planted leg's bones are off theirs by at most `planted` (median, 90 %, largest): a foot
/// planted alone is reached by moving the body (median 0), the IK bends a leg only in double
/// support and the blends (docs/math.md §11.5).
fn assert_figures(name: &str, f: &Figures, planted: [f64; 3]) {
    assert!(f.worst_degrees < 5.0, "{name}: {}°", f.worst_degrees);
    assert!(
        f.gap_degrees < 1e-6,
        "{name}: a foot {}° off its shin",
        f.gap_degrees
    );
    for (got, bound) in f.planted_degrees.iter().zip(planted) {
        assert!(*got < bound, "{name}: planted {:?}°", f.planted_degrees);
    }
    assert!(f.contacts >= 4, "{name}: {} contacts", f.contacts);
    assert!(f.height <= 0.02, "{name}: contact height {}", f.height);
    assert!(f.sliding <= 0.05, "{name}: sliding {}", f.sliding);
}

/// The figures of `character` on the walk, reported and asserted, then three frames under
/// validation against the references `PREFIX_02_01_FRAME`: mid-stride, the legs passing, the
/// other stride (output frames 10, 40, 70 at 30 fps).
fn measure_and_draw(
    character: &mut GltfCharacter,
    skeleton: &Skeleton,
    name: &str,
    prefix: &str,
    planted: [f64; 3],
) {
    let f = measure(character, skeleton);
    report(name, &f);
    assert_figures(name, &f, planted);
    let frames = [10, 40, 70];
    let (images, driver) = stills(character, &frames);
    for (frame, image) in frames.iter().zip(&images) {
        let reference = format!("{prefix}_02_01_{frame:03}");
        assert_matches_reference(&reference, image, &driver, Tolerance::default());
    }
}

#[test]
fn the_walk_drives_robot_expressive_with_ik_style_feet() {
    let data = require_shared_data!();
    let (mut character, skeleton) = driven(&data, "gltf/RobotExpressive.glb", 30.0);
    let capture = character.capture.as_ref().unwrap();
    let tree = &capture.drive.target.tree;
    let joint = |n: &str| tree.names.iter().position(|m| m == n).expect(n);
    // The floor root `Bone` and the pole targets are left out; the pelvis is `Body`; the feet,
    // which hang from `Bone` in the file, continue the legs and take the capture's ankles.
    assert_eq!(tree.names[0], "Body");
    let mut left_out: Vec<&str> = capture
        .drive
        .target
        .left_out
        .iter()
        .map(|&k| character.asset.nodes[k].name.as_str())
        .collect();
    left_out.sort_unstable();
    assert_eq!(left_out, ["Bone", "PoleTargetL", "PoleTargetR"]);
    assert_eq!(tree.parents[joint("FootL")], Some(joint("LowerLegL")));
    assert_eq!(tree.parents[joint("FootR")], Some(joint("LowerLegR")));
    let bone = |n: &str| skeleton.bones.iter().position(|b| b.name == n).unwrap();
    let source = &capture.drive.correspondence.source_of_target;
    // Joint names at segment starts against bone names at ends: the foot starts at the ankle,
    // where ltibia ends; the upper arm at the shoulder, where lclavicle ends.
    for (target, bone_name) in [
        ("FootL", "ltibia"),
        ("FootR", "rtibia"),
        ("LowerLegL", "lfemur"),
        ("UpperLegR", "rhipjoint"),
        ("UpperArmL", "lclavicle"),
        ("LowerArmR", "rhumerus"),
        ("Head", "upperneck"),
    ] {
        assert_eq!(source[joint(target)], Some(bone(bone_name)), "{target}");
    }
    // Measured: median 0.00°, 90 % within 3.48°, at most 4.50°. In double support both of
    // its short legs (the shin half again the thigh, CMU's the same) must turn to stand on
    // their places; the body moves to where the larger turn is least, within issue 24's 5°
    // (docs/math.md §11.5, §11.7.3).
    let planted = [0.01, 3.5, 5.0];
    measure_and_draw(
        &mut character,
        &skeleton,
        "RobotExpressive",
        "gltf_robot",
        planted,
    );
}

#[test]
fn the_walk_drives_cesium_man_of_unnamed_bones() {
    let data = require_shared_data!();
    let (mut character, skeleton) = driven(&data, "gltf/CesiumMan_with_light.glb", 30.0);
    let capture = character.capture.as_ref().unwrap();
    // Every joint is `Bone_N`: all 19 pair by geometry, in the frame where the man faces +z
    // (he faces +x in the file, told from where his toes point).
    let c = &capture.drive.correspondence;
    assert!(c.found.iter().all(|f| *f == Some(Found::Geometry)), "{c:?}");
    let facing = capture.drive.target.facing * DVec3::X;
    assert!(
        angle_between(facing, DVec3::Z).to_degrees() < 1.0,
        "{facing}"
    );
    let tree = &capture.drive.target.tree;
    let joint = |n: &str| tree.names.iter().position(|m| m == n).expect(n);
    let bone = |n: &str| skeleton.bones.iter().position(|b| b.name == n).unwrap();
    // His ankles (Bone_9, Bone_5: 0.09 above the floor, the toes at 0.02).
    assert_eq!(c.source_of_target[joint("Bone_9")], Some(bone("ltibia")));
    assert_eq!(c.source_of_target[joint("Bone_5")], Some(bone("rtibia")));
    // Measured: median 0.00°, 90 % within 1.15°, at most 4.23°: within issue 24's 5°.
    let planted = [0.01, 1.5, 5.0];
    measure_and_draw(
        &mut character,
        &skeleton,
        "CesiumMan",
        "gltf_cesiumman",
        planted,
    );
}

#[test]
fn render_drives_a_gltf_skin_from_the_command_line() {
    let data = require_shared_data!();
    let dir = common::batch::scratch("retarget_gltf");
    let glb = data.join("gltf/RobotExpressive.glb");
    // `marionette COMMAND --gltf FILE` driven by 02_01.
    let driven = |command: &str, file: &Path| {
        let mut cmd = std::process::Command::new(MARIONETTE);
        cmd.arg(command).arg("--gltf").arg(file);
        cmd.arg("--asf").arg(data.join("mocap/02.asf"));
        cmd.arg("--amc").arg(data.join("mocap/02_01.amc"));
        cmd
    };
    let render = |extra: &[&std::ffi::OsStr]| {
        driven("render", &glb)
            .arg("--frames")
            .arg("1..9")
            .arg("--size")
            .arg("32x32")
            .arg("--out")
            .arg(dir.join("frames"))
            .args(extra)
            .output()
            .unwrap()
    };
    let succeeds = |out: std::process::Output| {
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "{stderr}");
        stderr
    };
    let fails = |out: std::process::Output, expected: &str| {
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains(expected),
            "{stderr}"
        );
    };
    // One line says what drives the skin; -v adds the table and the feet.
    let stderr = succeeds(render(&["-v".as_ref()]));
    for line in [
        "retarget: the glTF skin (40 joints driven, 3 left at rest) follows",
        "FootL ltibia # joint 38, left leg, names",
        "feet (",
    ] {
        assert!(stderr.contains(line), "{line}: {stderr}");
    }
    assert_eq!(std::fs::read_dir(dir.join("frames")).unwrap().count(), 2);
    assert!(stderr.contains("feet (planted)"), "{stderr}");
    // --feet free leaves the feet where the clip's leg directions put them.
    let free = succeeds(render(&["-v".as_ref(), "--feet".as_ref(), "free".as_ref()]));
    assert!(free.contains("feet (free)"), "{free}");

    // The printed table, edited, reads back; a bone the clip does not have is an error
    // naming the file and the line.
    let printed = dir.join("map.txt");
    succeeds(render(&["--print-joint-map".as_ref(), printed.as_os_str()]));
    let table = std::fs::read_to_string(&printed).unwrap();
    let edited = dir.join("edited.txt");
    std::fs::write(&edited, table.replace("Head upperneck", "Head head")).unwrap();
    let stderr = succeeds(render(&[
        "-v".as_ref(),
        "--joint-map".as_ref(),
        edited.as_os_str(),
    ]));
    assert!(
        stderr.contains("Head head # joint 5, spine, joint map"),
        "{stderr}"
    );
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "# a typo on line 2\nFootL ltibiaa\n").unwrap();
    let expected = format!(
        "{}:2: the source skeleton has no bone `ltibiaa`",
        bad.display()
    );
    fails(
        render(&["--joint-map".as_ref(), bad.as_os_str()]),
        &expected,
    );

    // --animation picks one of the file's own clips, which the capture replaces.
    fails(
        render(&["--animation".as_ref(), "Walking".as_ref()]),
        "--animation: a capture",
    );

    // `skin` poses the driven figure at --time seconds into the capture, on the CPU (f64,
    // every influence) and through the drawing vertex shader (--gpu, under validation): the
    // two agree, and the pose is not the file's rest.
    let skin = |out: &Path, extra: &[&str]| {
        driven("skin", &glb)
            .arg("--out")
            .arg(out)
            .args(extra)
            .output()
            .unwrap()
    };
    let (cpu, gpu) = (dir.join("cpu.obj"), dir.join("gpu.obj"));
    succeeds(skin(&cpu, &["--time", "0.5"]));
    succeeds(skin(&gpu, &["--time", "0.5", "--gpu", "--validate"]));
    let (cpu, gpu) = (common::obj_positions(&cpu), common::obj_positions(&gpu));
    assert_eq!(cpu.len(), gpu.len());
    let worst = cpu
        .iter()
        .zip(&gpu)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(worst < 1e-4, "skin --gpu against the CPU: {worst}");
    let first = dir.join("first.obj");
    succeeds(skin(&first, &[]));
    let moved = common::obj_positions(&first)
        .iter()
        .zip(&cpu)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(moved > 0.1, "{moved}");
    fails(
        skin(&first, &["--time", "9"]),
        "--time 9 is outside the clip",
    );

    // A figure without a skin has no skeleton to drive: the error names the file.
    let kenney = data.join("gltf/kenney_character.glb");
    let out = driven("render", &kenney)
        .arg("--out")
        .arg(dir.join("kenney"))
        .output()
        .unwrap();
    fails(out, &format!("{}: the file has no skin", kenney.display()));
}
