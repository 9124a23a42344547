//! A clip retargeted onto a BVH's rest pose (docs/math.md §11.8): made-up targets (Mixamo
//! names in an A pose, and unnamed `Bone_N` joints in a T pose) driven by CMU's walk 02_01 and
//! read back with the BVH reader and an FK written here (`common::bvh`); the community BVH of
//! 02_03 driven by the same take's ASF/AMC; and bad input through `marionette convert --onto`.

mod common;

use std::fmt::Write as _;
use std::path::Path;
use std::process::{Command, Output};

use common::bvh::{BvhPose, bvh_pose};
use glam::DVec3;
use marionette::formats::bvh::{Bvh, write_bvh};
use marionette::formats::{Amc, Asf};
use marionette::rig::onto_bvh::{Follow, OntoBvh, onto_bvh};
use marionette::rig::{FrameRange, GlobalPose, Motion, Rig, RootMotion, RootPlacement, Skeleton};

fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// `marionette convert SOURCE... --onto TARGET --out OUT EXTRA...`.
fn convert_onto(source: &[&str], target: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_marionette"))
        .arg("convert")
        .args(source)
        .args(["--onto", s(target), "--out", s(out)])
        .args(extra)
        .output()
        .unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// One joint of a made-up BVH: name, parent (index into the list), OFFSET, CHANNELS and the
/// End Site offset of a leaf.
struct Spec {
    name: String,
    parent: Option<usize>,
    offset: [f64; 3],
    channels: &'static str,
    end: Option<[f64; 3]>,
}

fn spec(name: &str, parent: Option<usize>, offset: [f64; 3], channels: &'static str) -> Spec {
    Spec {
        name: name.to_string(),
        parent,
        offset,
        channels,
        end: None,
    }
}

/// The BVH text of `joints` (parents first) with `frames` frames of zeros.
fn bvh_text(joints: &[Spec], frames: usize) -> String {
    fn write(joints: &[Spec], j: usize, depth: usize, out: &mut String) {
        let pad = "  ".repeat(depth);
        let keyword = if joints[j].parent.is_none() {
            "ROOT"
        } else {
            "JOINT"
        };
        let [x, y, z] = joints[j].offset;
        let n = joints[j].channels.split_whitespace().count();
        let _ = writeln!(out, "{pad}{keyword} {}\n{pad}{{", joints[j].name);
        let _ = writeln!(out, "{pad}  OFFSET {x} {y} {z}");
        let _ = writeln!(out, "{pad}  CHANNELS {n} {}", joints[j].channels);
        for c in (0..joints.len()).filter(|&c| joints[c].parent == Some(j)) {
            write(joints, c, depth + 1, out);
        }
        if let Some([x, y, z]) = joints[j].end {
            let _ = writeln!(
                out,
                "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {x} {y} {z}\n{pad}  }}"
            );
        }
        let _ = writeln!(out, "{pad}}}");
    }
    let mut out = String::from("HIERARCHY\n");
    write(joints, 0, 0, &mut out);
    let count: usize = joints
        .iter()
        .map(|j| j.channels.split_whitespace().count())
        .sum();
    let _ = writeln!(out, "MOTION\nFrames: {frames}\nFrame Time: 0.0333333");
    for _ in 0..frames {
        let _ = writeln!(out, "{}", vec!["0"; count].join(" "));
    }
    out
}

const ROOT: &str = "Xposition Yposition Zposition Zrotation Xrotation Yrotation";
const ZXY: &str = "Zrotation Xrotation Yrotation";

/// A Mixamo-named skeleton in centimetres, facing +z, arms 40° below the horizontal (an A
/// pose), long legs and a short back next to CMU's; the left arm carries position channels
/// too (as some exporters write every joint with six).
fn mixamo() -> Vec<Spec> {
    let m = |n: &str| format!("mixamorig:{n}");
    let down = 40f64.to_radians();
    let arm = |len: f64, side: f64| [side * len * down.cos(), -len * down.sin(), 0.0];
    let mut j = vec![spec(&m("Hips"), None, [0.0, 104.0, 0.0], ROOT)];
    for (side, s) in [("Left", 1.0), ("Right", -1.0)] {
        let up = j.len();
        j.push(spec(
            &m(&format!("{side}UpLeg")),
            Some(0),
            [s * 10.0, -6.0, 0.0],
            ZXY,
        ));
        j.push(spec(
            &m(&format!("{side}Leg")),
            Some(up),
            [0.0, -47.0, 1.0],
            ZXY,
        ));
        j.push(spec(
            &m(&format!("{side}Foot")),
            Some(up + 1),
            [0.0, -44.0, -2.0],
            ZXY,
        ));
        j.push(spec(
            &m(&format!("{side}ToeBase")),
            Some(up + 2),
            [0.0, -6.0, 12.0],
            ZXY,
        ));
        let mut end = spec(
            &m(&format!("{side}Toe_End")),
            Some(up + 3),
            [0.0, 0.0, 7.0],
            ZXY,
        );
        end.end = Some([0.0, 0.0, 1.0]);
        j.push(end);
    }
    let spine = j.len();
    j.push(spec(&m("Spine"), Some(0), [0.0, 9.0, 0.5], ZXY));
    j.push(spec(&m("Spine1"), Some(spine), [0.0, 10.0, 0.0], ZXY));
    j.push(spec(&m("Spine2"), Some(spine + 1), [0.0, 11.0, -0.5], ZXY));
    j.push(spec(&m("Neck"), Some(spine + 2), [0.0, 15.0, 1.0], ZXY));
    j.push(spec(&m("Head"), Some(spine + 3), [0.0, 9.0, 2.0], ZXY));
    let mut top = spec(&m("HeadTop_End"), Some(spine + 4), [0.0, 19.0, 1.0], ZXY);
    top.end = Some([0.0, 0.0, 0.0]);
    j.push(top);
    for (side, s) in [("Left", 1.0), ("Right", -1.0)] {
        let shoulder = j.len();
        j.push(spec(
            &m(&format!("{side}Shoulder")),
            Some(spine + 2),
            [s * 6.0, 11.0, 0.0],
            ZXY,
        ));
        let channels = if s > 0.0 {
            "Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        } else {
            ZXY
        };
        j.push(spec(
            &m(&format!("{side}Arm")),
            Some(shoulder),
            [s * 12.0, 0.0, 0.0],
            channels,
        ));
        j.push(spec(
            &m(&format!("{side}ForeArm")),
            Some(shoulder + 1),
            arm(30.0, s),
            ZXY,
        ));
        j.push(spec(
            &m(&format!("{side}Hand")),
            Some(shoulder + 2),
            arm(27.0, s),
            ZXY,
        ));
        let mut tip = spec(
            &m(&format!("{side}HandMiddle1")),
            Some(shoulder + 3),
            arm(9.0, s),
            ZXY,
        );
        tip.end = Some(arm(4.0, s));
        j.push(tip);
    }
    j
}

/// A child's build with unnamed joints (`Bone_N`), in metres, T pose, YXZ channels: a big
/// head on a short neck, short legs with toes, three back joints and arms hanging from the
/// upper back without clavicles.
fn unnamed() -> Vec<Spec> {
    // (parent, rest position, End Site offset) per joint.
    let mut at: Vec<[f64; 3]> = Vec::new();
    let mut joints: Vec<Spec> = Vec::new();
    let mut add = |parent: Option<usize>, p: [f64; 3], end: Option<[f64; 3]>| {
        let base = parent.map_or([0.0; 3], |q| at[q]);
        let k = at.len();
        let channels = if k == 0 {
            "Xposition Yposition Zposition Yrotation Xrotation Zrotation"
        } else {
            "Yrotation Xrotation Zrotation"
        };
        let offset = [p[0] - base[0], p[1] - base[1], p[2] - base[2]];
        let mut s = spec(&format!("Bone_{k}"), parent, offset, channels);
        s.end = end;
        joints.push(s);
        at.push(p);
        k
    };
    let root = add(None, [0.0, 0.55, 0.0], None);
    for x in [0.09, -0.09] {
        let hip = add(Some(root), [x, 0.5, 0.0], None);
        let knee = add(Some(hip), [x * 1.1, 0.28, 0.02], None);
        let ankle = add(Some(knee), [x * 1.1, 0.06, 0.0], None);
        add(Some(ankle), [x * 1.1, 0.0, 0.09], Some([0.0, 0.0, 0.03]));
    }
    let low = add(Some(root), [0.0, 0.68, 0.0], None);
    let high = add(Some(low), [0.0, 0.8, 0.01], None);
    let neck = add(Some(high), [0.0, 0.92, 0.0], None);
    add(Some(neck), [0.0, 0.98, 0.02], Some([0.0, 0.24, 0.0]));
    for x in [1.0, -1.0] {
        let shoulder = add(Some(high), [0.15 * x, 0.9, 0.0], None);
        let elbow = add(Some(shoulder), [0.36 * x, 0.9, 0.0], None);
        add(
            Some(elbow),
            [0.55 * x, 0.9, 0.0],
            Some([0.08 * x, 0.0, 0.0]),
        );
    }
    joints
}

/// 02.asf with a clip, every frame posed by the source's own FK (the root where the capture
/// puts it).
struct Clip {
    skeleton: Skeleton,
    motion: Motion,
    poses: Vec<GlobalPose>,
}

fn clip(dir: &Path, amc: &str) -> Clip {
    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let amc = Amc::load(&dir.join("mocap").join(amc), &asf).unwrap();
    let skeleton = Skeleton::from_asf(&asf).unwrap();
    let motion = Motion::from_amc(&skeleton, &amc, FrameRange::ALL).unwrap();
    // Unadapted, the placement puts the root at the ASF position plus the AMC translation.
    let rig = Rig::unadapted(&skeleton);
    let root = RootPlacement::new(&rig, &motion, RootMotion::Full);
    let mut local = motion.new_local_pose();
    let mut poses = vec![rig.new_pose(); motion.len()];
    for (i, pose) in poses.iter_mut().enumerate() {
        motion.frame(i, &mut local);
        rig.pose(&local, &root, pose);
    }
    Clip {
        skeleton,
        motion,
        poses,
    }
}

/// The clip retargeted onto `target` at its 120 fps, the correspondence inferred.
fn drive(clip: &Clip, target: &Bvh) -> OntoBvh {
    let out = Path::new("out.bvh");
    onto_bvh(&clip.skeleton, &clip.motion, target, None, 1.0 / 120.0, out).unwrap()
}

/// The root's rest height above the lowest joint or End Site: the legs' length (§11.4).
fn bvh_leg_length(bvh: &Bvh) -> f64 {
    let rest = bvh_pose(bvh, None);
    let lowest = rest
        .positions
        .iter()
        .chain(rest.end_sites.iter().flatten())
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min);
    rest.positions[0].y - lowest
}

/// The angle between two directions in degrees, accurate near 0 (where `acos` of the dot
/// product is not: it cannot tell angles under about 1e-6° from 0).
fn degrees_between(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// Where the segment a joint's rotation follows ends.
fn segment_end(pose: &BvhPose, j: usize, follow: &Follow) -> DVec3 {
    match follow.child {
        Some(c) => pose.positions[c],
        None => pose.end_sites[j].unwrap(),
    }
}

/// `made` read back through the text, then checked frame by frame against the source's own FK:
/// returns the largest angle (degrees) between a following segment and its source chord, and
/// the largest local rotation (degrees) of a joint that follows nothing.
fn check_against_the_clip(made: &OntoBvh, source: &Clip, target: &Bvh) -> (f64, f64) {
    let back = Bvh::parse(&write_bvh(&made.bvh), Path::new("out.bvh")).unwrap();
    assert_eq!(back.frame_count(), source.motion.len());
    assert!((back.frame_time - 1.0 / 120.0).abs() < 1e-15);
    assert_eq!(back.joints.len(), target.joints.len());
    for (a, b) in back.joints.iter().zip(&target.joints) {
        assert_eq!((&a.name, a.parent, a.offset), (&b.name, b.parent, b.offset));
        assert_eq!((&a.channels, a.end_site), (&b.channels, b.end_site));
    }
    // The root travels s times the capture's root, s the legs' ratio measured here.
    let s = bvh_leg_length(target) / source.skeleton.rest_root_height();
    let (mut worst_direction, mut worst_rest) = (0.0f64, 0.0f64);
    for (i, src) in source.poses.iter().enumerate() {
        let pose = bvh_pose(&back, Some(i));
        let root = src.ends[0] * s;
        assert!(
            (pose.positions[0] - root).length() < 1e-9 * root.length().max(1.0),
            "frame {i}: root {} against s r(t) = {root}",
            pose.positions[0]
        );
        for (j, follow) in made.follows.iter().enumerate().skip(1) {
            match follow {
                Some(f) => {
                    let chord = src.ends[f.to] - src.ends[f.from];
                    let segment = segment_end(&pose, j, f) - pose.positions[j];
                    let angle = degrees_between(segment, chord);
                    worst_direction = worst_direction.max(angle);
                }
                None => {
                    let angle = 2.0 * pose.locals[j].xyz().length().atan2(pose.locals[j].w.abs());
                    worst_rest = worst_rest.max(angle.to_degrees());
                }
            }
        }
    }
    (worst_direction, worst_rest)
}

/// The joint named `name` follows the chord from the end of source bone `from` to the end of
/// `to` (a correspondence written by hand).
fn assert_follows(made: &OntoBvh, clip: &Clip, name: &str, from: &str, to: &str) {
    let j = made.bvh.joint_index(name).unwrap();
    let bone = |n: &str| clip.skeleton.bone_index(n).unwrap();
    let f = made.follows[j].unwrap_or_else(|| panic!("{name} follows nothing"));
    assert_eq!(
        (f.from, f.to),
        (bone(from), bone(to)),
        "{name}: {} to {}",
        clip.skeleton.bones[f.from].name,
        clip.skeleton.bones[f.to].name
    );
}

/// The largest angle between a following segment and its chord. The rule makes it 0; what is
/// left is rounding: f64 through the Euler angles (written in the shortest exact form) over
/// chains of up to ten joints, about 1e-13°, and glam's `from_rotation_arc`, which takes two
/// directions whose dot product exceeds 1 - 2 eps as parallel, so that `A_j` (§11.3) drops
/// turns under sqrt(4 eps) ≈ 3e-8 rad ≈ 1.7e-6° (CMU's toes point 4.5e-11 rad off +z: 2.6e-9°
/// is measured). 1e-5° is six times that, and five orders under the 5°.
const DIRECTION_BOUND_DEGREES: f64 = 1e-5;
/// A joint that follows nothing has `R = G_p^T G_p`: the identity up to rounding.
const REST_BOUND_DEGREES: f64 = 1e-9;

/// 02_01 onto `target`: the joints listed in `expected` (`joint from to`, comma-separated, the
/// joint's name after `prefix`) follow the chords between the ends of the source bones given
/// by hand, every following segment points along its chord and every other joint keeps its
/// rest turn; `following` joints follow a chord.
fn walk_onto(
    dir: &Path,
    target: &[Spec],
    name: &str,
    (prefix, expected): (&str, &str),
    following: usize,
) {
    let walk = clip(dir, "02_01.amc");
    let target = Bvh::parse(&bvh_text(target, 1), Path::new(name)).unwrap();
    let made = drive(&walk, &target);
    eprint!("{}", made.table);
    for entry in expected.split(',') {
        let [joint, from, to] = entry.split_whitespace().collect::<Vec<_>>()[..] else {
            panic!("expected `joint from to`, found `{entry}`");
        };
        assert_follows(&made, &walk, &format!("{prefix}{joint}"), from, to);
    }
    let (direction, rest) = check_against_the_clip(&made, &walk, &target);
    let count = made.follows.iter().filter(|f| f.is_some()).count();
    // The largest change of a rotation channel from one frame to the next.
    let bvh = &made.bvh;
    let mut step = 0.0f64;
    for joint in &bvh.joints {
        for (k, c) in joint.channels.iter().enumerate() {
            let v = |i: usize| bvh.frame(i)[joint.first_value + k];
            for i in (1..bvh.frame_count()).filter(|_| c.is_rotation()) {
                step = step.max((v(i) - v(i - 1)).abs());
            }
        }
    }
    let others: Vec<&str> = (1..target.joints.len())
        .filter(|&j| made.follows[j].is_none())
        .map(|j| target.joints[j].name.as_str())
        .collect();
    common::note(&format!(
        "02_01 onto {name}: {count} of {} joints follow a chord, largest angle to it over 343 frames {direction:.2e}°; \
         the joints that follow nothing (the root and {others:?}) turn at most {rest:.2e}° from their parent; s = {:.6}; no rotation channel moves more than {step:.2}° a frame",
        target.joints.len(),
        made.scale
    ));
    assert!(direction < DIRECTION_BOUND_DEGREES, "{direction}°");
    assert!(rest < REST_BOUND_DEGREES, "{rest}°");
    assert_eq!(count, following, "{others:?}");
    // A walk at 120 fps turns no joint by more than a few degrees a frame (6.7° measured); a
    // channel that flipped by 180° or wrapped by 360° would show here.
    assert!(step < 30.0, "{step}°");
}

#[test]
fn a_walk_drives_a_mixamo_a_pose_within_rounding() {
    let dir = require_shared_data!();
    // Legs, back, neck and arms by their names (docs/math.md §11.1). Spine2 has no CMU point:
    // the neck and the clavicles measure from the thorax's end, where CMU's start (§11.3).
    let expected = "LeftUpLeg lhipjoint lfemur, LeftLeg lfemur ltibia, LeftFoot ltibia lfoot, \
        RightUpLeg rhipjoint rfemur, RightLeg rfemur rtibia, LeftArm lclavicle lhumerus, \
        LeftForeArm lhumerus lradius, RightArm rclavicle rhumerus, RightForeArm rhumerus rradius, \
        Neck thorax lowerneck, LeftShoulder thorax lclavicle, RightShoulder thorax rclavicle";
    // All but the root, Spine2, and the toe and head ends (End Sites with no source point).
    walk_onto(&dir, &mixamo(), "mixamo.bvh", ("mixamorig:", expected), 22);
}

#[test]
fn a_walk_drives_unnamed_bones_by_geometry() {
    let dir = require_shared_data!();
    // Hip to knee, knee to ankle, shoulder to elbow, elbow to wrist: by geometry alone. The
    // source's arm is measured to its named wrist and this one to its hand's tip (§11.2), so
    // the wrists lie a little apart in the chains' places; leaving a joint out costs more than
    // any pair (§11.7.4), so they pair.
    let expected = "Bone_1 lhipjoint lfemur, Bone_2 lfemur ltibia, Bone_5 rhipjoint rfemur, \
        Bone_6 rfemur rtibia, Bone_13 lclavicle lhumerus, Bone_14 lhumerus lradius, \
        Bone_16 rclavicle rhumerus, Bone_17 rhumerus rradius";
    // All but the root (docs/math.md §11.8).
    walk_onto(&dir, &unnamed(), "unnamed.bvh", ("", expected), 18);
}

/// The community BVH of 02_03 as the target of the same take's ASF/AMC: the output should land
/// where the BVH's own frames put every joint (its frame k + 1 is AMC frame k; docs/formats.md,
/// "The community conversion of CMU 02_03").
#[test]
fn the_same_take_onto_its_community_bvh_lands_on_its_frames() {
    let dir = require_shared_data!();
    let run = clip(&dir, "02_03.amc");
    let target = Bvh::load(&dir.join("mocap/02_03.bvh")).unwrap();
    let made = drive(&run, &target);
    let (direction, rest) = check_against_the_clip(&made, &run, &target);
    assert!(direction < DIRECTION_BOUND_DEGREES, "{direction}°");
    assert!(rest < REST_BOUND_DEGREES, "{rest}°");
    let height = {
        let rest = bvh_pose(&target, None);
        let ys: Vec<f64> = rest
            .positions
            .iter()
            .chain(rest.end_sites.iter().flatten())
            .map(|p| p.y)
            .collect();
        ys.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
            - ys.iter().fold(f64::INFINITY, |a, &b| a.min(b))
    };
    // Positions of every joint; directions of every segment with a length (to the first child
    // or the End Site), apart for the joints that follow a chord and those that do not.
    let (mut worst_position, mut worst_following, mut worst_other) = (0.0f64, 0.0f64, 0.0f64);
    let mut others = Vec::new();
    for i in 0..made.bvh.frame_count() {
        let ours = bvh_pose(&made.bvh, Some(i));
        let theirs = bvh_pose(&target, Some(i + 1));
        for (j, joint) in target.joints.iter().enumerate() {
            worst_position =
                worst_position.max((ours.positions[j] - theirs.positions[j]).length() / height);
            let end = |p: &BvhPose| match joint.children.first() {
                Some(&c) => p.positions[c],
                None => p.end_sites[j].unwrap_or(p.positions[j]),
            };
            let (a, b) = (
                end(&ours) - ours.positions[j],
                end(&theirs) - theirs.positions[j],
            );
            if b.length() <= 1e-9 * height {
                continue;
            }
            let angle = degrees_between(a, b);
            if made.follows[j].is_some() || j == 0 {
                worst_following = worst_following.max(angle);
            } else {
                worst_other = worst_other.max(angle);
                if !others.contains(&joint.name.as_str()) {
                    others.push(joint.name.as_str());
                }
            }
        }
    }
    common::note(&format!(
        "02_03.amc onto 02_03.bvh over {} frames, {} of {} joints following a chord: every joint within {worst_position:.2e} of the height ({height:.3} units) \
         of the BVH's own frame; every segment that follows a chord within {worst_following:.2e}° of the BVH's (and \
         {direction:.2e}° of the chord; the joints that follow nothing turn {rest:.2e}° from their parent); the segments of {others:?}, on no chain (§11.2), keep their rest turn and differ \
         by up to {worst_other:.1}°; s = {:.7}",
        made.bvh.frame_count(),
        made.follows.iter().filter(|f| f.is_some()).count(),
        target.joints.len(),
        made.scale
    ));
    // Thumbs lie on no chain: unmatched by design (docs/math.md §11.2).
    assert_eq!(others, ["LThumb", "RThumb"]);
    // The two conversions agree within 3.7e-4° in direction and 3.2e-6 of the height in
    // position (docs/formats.md, tests/formats_bvh.rs); the output inherits that gap, plus
    // s - 1 (the BVH's offsets are rounded to 5 decimals, 1e-7 of the legs here) times the
    // root's travel. Bounds: 1e-3° and 1e-5 of the height, a factor of 3 over the gap.
    assert!(worst_following < 1e-3, "{worst_following}°");
    assert!(worst_position < 1e-5, "{worst_position}");
}

/// `marionette convert` with `--onto`: the same file as the library writes, the table with -v
/// and in `--print-joint-map`.
#[test]
fn convert_onto_writes_the_retargeted_bvh() {
    let dir = require_shared_data!();
    let out = common::batch::scratch("retarget-bvh-cli");
    let target = out.join("mixamo.bvh");
    std::fs::write(&target, bvh_text(&mixamo(), 3)).unwrap();
    let (asf, amc) = (dir.join("mocap/02.asf"), dir.join("mocap/02_01.amc"));
    let acclaim = ["--asf", s(&asf), "--amc", s(&amc)];
    let result = out.join("walk_on_mixamo.bvh");
    let table = out.join("map.txt");
    let run = convert_onto(
        &acclaim,
        &target,
        &result,
        &["-v", "--print-joint-map", s(&table)],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    let written = Bvh::load(&result).unwrap();
    assert_eq!(written.frame_count(), 343);
    assert_eq!(written.frame_rate(), 120.0);
    let map = std::fs::read_to_string(&table).unwrap();
    assert!(map.contains("mixamorig:LeftUpLeg lfemur"), "{map}");
    assert!(stderr(&run).contains("mixamorig:LeftUpLeg lfemur"));
    // The map read back changes nothing.
    let again = out.join("again.bvh");
    let rerun = convert_onto(&acclaim, &target, &again, &["--joint-map", s(&table)]);
    assert!(rerun.status.success(), "{}", stderr(&rerun));
    assert_eq!(
        std::fs::read_to_string(&again).unwrap(),
        std::fs::read_to_string(&result).unwrap()
    );
    // A BVH source: 02_01 converted to BVH, then onto the target, gives the same frames.
    let as_bvh = out.join("02_01.bvh");
    let convert = Command::new(env!("CARGO_BIN_EXE_marionette"))
        .args([
            "convert",
            "--asf",
            s(&asf),
            "--amc",
            s(&amc),
            "--out",
            s(&as_bvh),
        ])
        .output()
        .unwrap();
    assert!(convert.status.success(), "{}", stderr(&convert));
    let from_bvh = out.join("from_bvh.bvh");
    let run = convert_onto(&["--bvh", s(&as_bvh)], &target, &from_bvh, &[]);
    assert!(run.status.success(), "{}", stderr(&run));
    let from_bvh = Bvh::load(&from_bvh).unwrap();
    assert_eq!(from_bvh.frame_count(), 343);
    let mut worst = 0.0f64;
    for i in 0..343 {
        let (a, b) = (bvh_pose(&written, Some(i)), bvh_pose(&from_bvh, Some(i)));
        for (p, q) in a.positions.iter().zip(&b.positions) {
            worst = worst.max((*p - *q).length());
        }
    }
    // The BVH route scales by the same legs; positions in centimetres, rounding only.
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn convert_onto_refuses_a_target_without_legs_and_a_bad_map_line() {
    let dir = require_shared_data!();
    let out = common::batch::scratch("retarget-bvh-bad");
    let (asf, amc) = (dir.join("mocap/02.asf"), dir.join("mocap/02_01.amc"));
    let result = out.join("o.bvh");
    let convert = |target: &Path, extra: &[&str]| {
        let run = convert_onto(
            &["--asf", s(&asf), "--amc", s(&amc)],
            target,
            &result,
            extra,
        );
        assert_eq!(run.status.code(), Some(1), "{}", stderr(&run));
        stderr(&run)
    };
    // The child's build without its legs (joints 1 to 8): a torso with arms.
    let torso: Vec<Spec> = unnamed()
        .into_iter()
        .enumerate()
        .filter(|(k, _)| !(1..=8).contains(k))
        .map(|(_, mut s)| {
            s.parent = s.parent.map(|p| if p == 0 { 0 } else { p - 8 });
            s
        })
        .collect();
    let legless = out.join("legless.bvh");
    std::fs::write(&legless, bvh_text(&torso, 1)).unwrap();
    let e = convert(&legless, &[]);
    assert!(
        e.contains("legless.bvh") && e.contains("no left leg found"),
        "{e}"
    );

    let target = out.join("mixamo.bvh");
    std::fs::write(&target, bvh_text(&mixamo(), 1)).unwrap();
    let map = out.join("map.txt");
    std::fs::write(
        &map,
        "# fixes\nmixamorig:LeftUpLeg lfemur\nmixamorig:Tail lfemur\n",
    )
    .unwrap();
    let e = convert(&target, &["--joint-map", s(&map)]);
    assert!(
        e.contains("map.txt:3") && e.contains("no joint `mixamorig:Tail`"),
        "{e}"
    );
    let e = convert(&target, &["--print-joint-map", s(&result)]);
    assert!(
        e.contains("--print-joint-map and --out name the same file"),
        "{e}"
    );
    std::fs::write(&map, "mixamorig:LeftUpLeg lfemurr\n").unwrap();
    let e = convert(&target, &["--joint-map", s(&map)]);
    assert!(
        e.contains("map.txt:1") && e.contains("no bone `lfemurr`"),
        "{e}"
    );

    // Two rotation channels cannot carry a rotation: the file and the joint's line.
    let text = bvh_text(&mixamo(), 1).replacen(
        "CHANNELS 3 Zrotation Xrotation Yrotation",
        "CHANNELS 2 Zrotation Xrotation",
        1,
    );
    let text = {
        // The first joint with ZXY channels lost one value a frame.
        let (head, motion) = text.split_once("MOTION").unwrap();
        let frame_line = motion.lines().last().unwrap();
        let shorter = frame_line.rsplit_once(' ').unwrap().0;
        format!("{head}MOTION{}", motion.replace(frame_line, shorter))
    };
    let two = out.join("two.bvh");
    std::fs::write(&two, &text).unwrap();
    let line = text
        .lines()
        .position(|l| l.contains("JOINT mixamorig:LeftUpLeg"))
        .unwrap()
        + 1;
    let e = convert(&two, &[]);
    assert!(
        e.contains(&format!("two.bvh:{line}")) && e.contains("Zrotation Xrotation"),
        "{e}"
    );
    assert!(!result.exists());
}

/// A joint without rotation channels cannot turn: it keeps its rest turn, with a warning naming
/// its line, and its children's rotations are written relative to it as it is.
#[test]
fn a_joint_without_rotation_channels_keeps_its_rest_turn_with_a_warning() {
    let dir = require_shared_data!();
    let walk = clip(&dir, "02_01.amc");
    let mut joints = unnamed();
    joints[2].channels = "";
    let text = bvh_text(&joints, 1);
    let target = Bvh::parse(&text, Path::new("fixed.bvh")).unwrap();
    let made = drive(&walk, &target);
    let line = text
        .lines()
        .position(|l| l.contains("JOINT Bone_2"))
        .unwrap()
        + 1;
    assert_eq!(made.warnings.len(), 1, "{:?}", made.warnings);
    let warning = made.warnings[0].to_string();
    assert!(
        warning.contains(&format!("fixed.bvh:{line}")) && warning.contains("`Bone_2`"),
        "{warning}"
    );
    assert_eq!(made.follows[2], None);
    let (direction, rest) = check_against_the_clip(&made, &walk, &target);
    assert!(direction < DIRECTION_BOUND_DEGREES, "{direction}°");
    assert!(rest < REST_BOUND_DEGREES, "{rest}°");
}

/// `joints` with `child` listed right after joint `parent`, its first child: the joints after
/// it move one place down, and so do the parents that name them.
fn insert_first_child(joints: &mut Vec<Spec>, parent: usize, child: Spec) {
    for j in joints.iter_mut() {
        j.parent = j.parent.map(|p| if p > parent { p + 1 } else { p });
    }
    joints.insert(parent + 1, child);
}

/// A helper listed first under the upper back (a prop pointing forward, on no chain): the
/// joint's rotation then follows its first matched connector, the one to the neck, and the
/// helper turns with it.
#[test]
fn a_joint_whose_first_child_is_a_helper_follows_a_connector() {
    let dir = require_shared_data!();
    let walk = clip(&dir, "02_01.amc");
    let mut joints = unnamed();
    let back = joints.iter().position(|j| j.name == "Bone_10").unwrap();
    let mut helper = spec(
        "Helper",
        Some(back),
        [0.0, 0.02, 0.12],
        "Yrotation Xrotation Zrotation",
    );
    helper.end = Some([0.0, 0.0, 0.05]);
    insert_first_child(&mut joints, back, helper);
    let target = Bvh::parse(&bvh_text(&joints, 1), Path::new("helper.bvh")).unwrap();
    let made = drive(&walk, &target);
    let neck = target.joint_index("Bone_11").unwrap();
    let follow = made.follows[back].expect("the upper back follows a chord");
    assert_eq!(follow.child, Some(neck), "{follow:?}");
    let (direction, rest) = check_against_the_clip(&made, &walk, &target);
    common::note(&format!(
        "02_01 onto the child's build with a helper first under its upper back: {} of {} joints follow a chord, \
         largest angle to it {direction:.2e}°, unmatched joints' turn {rest:.2e}°",
        made.follows.iter().filter(|f| f.is_some()).count(),
        target.joints.len()
    ));
    assert!(direction < DIRECTION_BOUND_DEGREES, "{direction}°");
    assert!(rest < REST_BOUND_DEGREES, "{rest}°");
}

/// A twist helper listed first under the forearm, at the elbow itself: the forearm's own bone
/// has no length, so the segment its name stands for is the connector to the hand, which
/// takes the name and follows the source's forearm.
#[test]
fn a_twist_helper_listed_first_leaves_the_forearm_to_its_hand() {
    let dir = require_shared_data!();
    let walk = clip(&dir, "02_01.amc");
    let mut joints = mixamo();
    let fore = joints
        .iter()
        .position(|j| j.name == "mixamorig:LeftForeArm")
        .unwrap();
    let mut twist = spec("mixamorig:LeftForeArmTwist", Some(fore), [0.0; 3], ZXY);
    twist.end = Some([5.0, -4.0, 0.0]);
    insert_first_child(&mut joints, fore, twist);
    let target = Bvh::parse(&bvh_text(&joints, 1), Path::new("twist.bvh")).unwrap();
    let made = drive(&walk, &target);
    assert_follows(&made, &walk, "mixamorig:LeftForeArm", "lhumerus", "lradius");
    assert_follows(&made, &walk, "mixamorig:LeftHand", "lradius", "lwrist");
    let hand = target.joint_index("mixamorig:LeftHand").unwrap();
    assert_eq!(made.follows[fore].unwrap().child, Some(hand));
    let (direction, rest) = check_against_the_clip(&made, &walk, &target);
    assert!(direction < DIRECTION_BOUND_DEGREES, "{direction}°");
    assert!(rest < REST_BOUND_DEGREES, "{rest}°");
}
