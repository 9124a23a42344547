//! 02_01 onto the knight rigged with a hand-made 17-joint skeleton (issue 24, "Onto other
//! rigs"; docs/math.md §11): `rig --skeleton` fits it, `render -v` drives it across skeletons
//! and reports the feet, and the frames, rendered under validation, match their references.
//! Every matched bone's direction is checked against the capture's own forward kinematics, and
//! the feet against the capture's own figures (§11.5).

mod common;

use std::path::{Path, PathBuf};

use common::gpu::with_validated_context;
use common::reference::{Tolerance, assert_matches_reference, driver_string};
use common::stills::render_stills;
use marionette::character::{Character, CharacterSpec};
use marionette::gpu::Validation;
use marionette::render::animation::FrameLook;
use marionette::render::framing::CameraMode;
use marionette::rig::contact::foot_report;
use marionette::rig::correspondence::JointTree;
use marionette::rig::mapping::angle_between;
use marionette::rig::{Retarget, Rig, RootMotion, RootPlacement};

/// A Human3.6M-like 17-joint skeleton in the knight's coordinates (its hips at 196, knees at
/// 85, shoulders at 365 and wrists at x 273, from `knight.joints.txt` read by eye): pelvis,
/// left leg, right leg, spine, chest, neck, head top, left arm, right arm.
const MY17: &str = "\
pelvis 0 196 0 -1
hip_l 53 180 -7 pelvis
knee_l 53 85 5 hip_l
ankle_l 53 15 -10 knee_l
hip_r -53 180 -7 pelvis
knee_r -53 85 5 hip_r
ankle_r -53 15 -10 knee_r
spine 0 234 -8 pelvis
chest 0 330 -8 spine
neck 0 380 -2 chest
head 0 530 0 neck
shoulder_l 62 365 -12 chest
elbow_l 164 365 -22 shoulder_l
wrist_l 273 368 -24 elbow_l
shoulder_r -62 365 -12 chest
elbow_r -164 365 -22 shoulder_r
wrist_r -273 368 -24 elbow_r
";

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn marionette() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
}

/// Fits MY17 into the knight; the spec of 02_01 on it.
fn knight_rig(data: &Path, dir: &Path) -> CharacterSpec {
    let skeleton = dir.join("my17.txt");
    std::fs::write(&skeleton, MY17).unwrap();
    let out = dir.join("rig");
    let mesh = data.join("mesh/knight.obj");
    let status = marionette()
        .arg("rig")
        .arg("--mesh")
        .arg(&mesh)
        .arg("--skeleton")
        .arg(&skeleton)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let mut spec = CharacterSpec::shared_walk(data, Retarget::Auto, RootMotion::Full);
    spec.mesh = mesh;
    spec.rig = out.join("skeleton.out");
    spec.weights = out.join("attachment.out");
    spec
}

#[test]
fn the_walk_drives_the_knight_of_another_skeleton() {
    let data = require_shared_data!();
    let dir = scratch("retarget_knight");
    let spec = knight_rig(&data, &dir);

    // The command line: one line says the rig is driven across skeletons, -v adds the table
    // and the feet.
    let output = common::render_command(&spec)
        .arg("-v")
        .arg("--frames")
        .arg("1..3")
        .arg("--size")
        .arg("64x64")
        .arg("--out")
        .arg(dir.join("frames"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("retarget: the rig's skeleton (17 joints) is not the clip's"),
        "{stderr}"
    );
    assert!(
        stderr.contains("joint_13 lradius # joint 13, left arm"),
        "{stderr}"
    );
    assert!(stderr.contains("feet: contact height"), "{stderr}");

    // --print-joint-map writes the table; edited, --joint-map reads it back; a bone the clip
    // does not have is an error naming the file and line.
    let printed = dir.join("map.txt");
    let quick = |extra: &[&std::ffi::OsStr]| {
        let mut cmd = common::render_command(&spec);
        cmd.arg("--frames")
            .arg("1..2")
            .arg("--size")
            .arg("32x32")
            .arg("--out")
            .arg(dir.join("quick"))
            .args(extra);
        cmd.output().unwrap()
    };
    let out = quick(&["--print-joint-map".as_ref(), printed.as_os_str()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = std::fs::read_to_string(&printed).unwrap();
    assert!(table.contains("joint_13 lradius"), "{table}");
    let edited = dir.join("edited.txt");
    std::fs::write(
        &edited,
        table.replace("joint_13 lradius", "joint_13 lwrist"),
    )
    .unwrap();
    let out = quick(&["-v".as_ref(), "--joint-map".as_ref(), edited.as_os_str()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("joint_13 lwrist # joint 13, left arm, joint map"),
        "{stderr}"
    );
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "# a typo on line 2\njoint_2 lfemurr\n").unwrap();
    let out = quick(&["--joint-map".as_ref(), bad.as_os_str()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains(&format!(
            "{}:2: the source skeleton has no bone `lfemurr`",
            bad.display()
        )),
        "{stderr}"
    );

    // `pose` prints the 17 target joints per frame.
    let out = marionette()
        .arg("pose")
        .arg("--asf")
        .arg(&spec.asf)
        .arg("--amc")
        .arg(&spec.amc)
        .arg("--frames")
        .arg("1..2")
        .arg("--rig")
        .arg(&spec.rig)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<&str> = stdout.lines().filter(|l| l.starts_with("1,")).collect();
    assert_eq!(rows.len(), 17, "{stdout}");
    assert!(rows[16].starts_with("1,joint_16,"), "{stdout}");

    let character = Character::load(&spec).expect("load");
    let rig = &character.rig;
    let chords = rig.cross_chords().expect("driven across skeletons");
    assert_eq!(
        chords.iter().filter(|c| c.is_some()).count(),
        16,
        "{chords:?}"
    );

    // Directions against the capture's own FK.
    let skeleton = marionette::rig::Skeleton::from_asf(
        &marionette::formats::asf::Asf::load(&spec.asf).unwrap(),
    )
    .unwrap();
    let plain = Rig::unadapted(&skeleton);
    let plain_root = RootPlacement::new(&plain, &character.motion, RootMotion::Full);
    let mut local = character.motion.new_local_pose();
    let (mut source, mut pose) = (plain.new_pose(), rig.new_pose());
    let mut worst: f64 = 0.0;
    for i in 0..character.motion.len() {
        character.motion.frame(i, &mut local);
        plain.pose(&local, &plain_root, &mut source);
        rig.pose(&local, &character.root, &mut pose);
        for (j, chord) in chords.iter().enumerate() {
            if let Some((from, to)) = chord {
                let want = source.ends[*to] - source.ends[*from];
                worst = worst.max(angle_between(want, pose.ends[j] - pose.starts[j]).to_degrees());
            }
        }
    }
    assert!(worst < 5.0, "{worst}°");

    // The feet against the capture's own ankles, measured the same way.
    let source_tree = JointTree::from_skeleton(&skeleton);
    let own = foot_report(
        &plain,
        &character.motion,
        &plain_root,
        [3, 8],
        source_tree.leg_length(),
    );
    let (_, feet, leg) = rig.cross_report().unwrap();
    let r = foot_report(rig, &character.motion, &character.root, feet.unwrap(), leg);
    let (height, own_height) = (r.contact_height / leg, own.contact_height / own.leg_length);
    let (sliding, own_sliding) = (r.sliding / r.stride, own.sliding / own.stride);
    eprintln!(
        "knight: worst direction {worst:.1e}°, contact height {:.2} % of the leg (capture {:.2} %), sliding {:.2} % of the stride (capture {:.2} %)",
        100.0 * height,
        100.0 * own_height,
        100.0 * sliding,
        100.0 * own_sliding
    );
    assert!(height <= own_height + 0.01, "{height} against {own_height}");
    assert!(
        sliding <= own_sliding + 0.02,
        "{sliding} against {own_sliding}"
    );

    // The reference frames, under validation.
    let frames = [1, 100, 200, 300];
    let (images, driver) = with_validated_context(Validation::On, "knight frames", |ctx| {
        let images = render_stills(
            ctx,
            &character,
            &frames,
            (256, 256),
            CameraMode::Fixed,
            &FrameLook::default(),
        );
        (images, driver_string(ctx.info()))
    });
    for (frame, image) in frames.iter().zip(&images) {
        assert_matches_reference(
            &format!("knight_my17_02_01_{frame:03}"),
            image,
            &driver,
            Tolerance::default(),
        );
    }
}
