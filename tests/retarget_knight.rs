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
use marionette::rig::contact::own_foot_report;
use marionette::rig::correspondence::JointTree;
use marionette::rig::mapping::angle_between;
use marionette::rig::plant::Feet;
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
    assert!(
        stderr.contains("feet (planted): over ") && stderr.contains("% of the stride"),
        "{stderr}"
    );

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
    let out = quick(&["-v".as_ref(), "--feet".as_ref(), "free".as_ref()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("feet (free): over "), "{stderr}");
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

    let mut character = Character::load(&spec).expect("load");
    let chords = character
        .rig
        .cross_chords()
        .expect("driven across skeletons");
    assert_eq!(
        chords.iter().filter(|c| c.is_some()).count(),
        16,
        "{chords:?}"
    );

    // Directions against the capture's own FK: every matched bone within 5° outside the
    // planting of its foot; a planted leg's thigh and shin are bent by the IK, by design, and
    // measured apart. MY17's joints 1-3 are the left leg, 4-6 the right.
    let leg_of = |j: usize| match j {
        1..=3 => Some(0),
        4..=6 => Some(1),
        _ => None,
    };
    let skeleton = marionette::rig::Skeleton::from_asf(
        &marionette::formats::asf::Asf::load(&spec.asf).unwrap(),
    )
    .unwrap();
    let plain = Rig::unadapted(&skeleton);
    let plain_root = RootPlacement::new(&plain, &character.motion, RootMotion::Full);
    let rig = &character.rig;
    let mut local = character.motion.new_local_pose();
    let (mut source, mut pose) = (plain.new_pose(), rig.new_pose());
    let (mut worst, mut worst_planted): (f64, f64) = (0.0, 0.0);
    let mut planted_angles = Vec::new();
    for i in 0..character.motion.len() {
        character.motion.frame(i, &mut local);
        plain.pose(&local, &plain_root, &mut source);
        rig.pose(&local, &character.root, &mut pose);
        let weights = [0, 1].map(|f| rig.planting_weight(f, local.frame));
        for (j, chord) in chords.iter().enumerate() {
            if let Some((from, to)) = chord {
                let want = source.ends[*to] - source.ends[*from];
                let angle = angle_between(want, pose.ends[j] - pose.starts[j]).to_degrees();
                match leg_of(j) {
                    Some(f) if weights[f] > 0.0 => {
                        worst_planted = worst_planted.max(angle);
                        planted_angles.push(angle);
                    }
                    _ => worst = worst.max(angle),
                }
            }
        }
    }
    assert!(worst < 5.0, "{worst}°");
    planted_angles.sort_by(f64::total_cmp);
    let planted_at =
        |q: f64| planted_angles[((planted_angles.len() - 1) as f64 * q).round() as usize];
    eprintln!(
        "knight: a planted thigh or shin against its chord: median {:.2}°, 90 % within {:.2}°, {:.1} % of them within 5°",
        planted_at(0.5),
        planted_at(0.9),
        100.0 * planted_angles.iter().filter(|&&a| a <= 5.0).count() as f64
            / planted_angles.len() as f64
    );
    // A foot planted alone is reached by moving the body, so its leg keeps the capture's
    // directions; the IK turns it only where both feet weigh, in height: at toe-off the shin
    // tilts the foot's sole toe-down, and standing it on the floor needs the rear ankle higher
    // than the front leg, nearly straight, can follow. The body then moves to where the larger
    // of the two legs' turns is least (both turn as a whole rather than the rear knee
    // bending), each foot free to stand up to 1 % of the leg off its place where that keeps
    // the turn within 4.5° (docs/math.md §11.5; measured median 0.00°, 90 % within 3.97°, at
    // most 4.50°: issue 24's 5° for every matched bone).
    assert!(planted_at(0.5) < 0.01, "median {}°", planted_at(0.5));
    assert!(planted_at(0.9) < 4.5, "90 % {}°", planted_at(0.9));
    assert!(worst_planted < 5.0, "{worst_planted}°");

    // The feet (docs/math.md §11.5): the capture's own ankles against their own contacts, and
    // the knight's, free and planted, against the capture's contacts and the drawn floor.
    let source_tree = JointTree::from_skeleton(&skeleton);
    let ankles = ["ltibia", "rtibia"]
        .map(|name| skeleton.bones.iter().position(|b| b.name == name).unwrap());
    let own = own_foot_report(
        &plain,
        &character.motion,
        &plain_root,
        ankles,
        source_tree.leg_length(),
        120.0,
    );
    let planted = rig
        .cross_foot_report(&character.motion, &character.root)
        .unwrap();
    character.set_feet(Feet::Free);
    let free = character
        .rig
        .cross_foot_report(&character.motion, &character.root)
        .unwrap();
    character.set_feet(Feet::Plant);
    eprintln!(
        "knight: worst direction {worst:.1e}° outside planting, {worst_planted:.2}° for a planted thigh or shin; \
         over {} contacts, height above the floor {:.2} % of the leg (free {:.2} %, the capture's own ankles {:.2} %), \
         sliding {:.2} % of the stride (free {:.2} %, the capture's {:.2} %)",
        planted.contacts,
        100.0 * planted.height_fraction(),
        100.0 * free.height_fraction(),
        100.0 * own.height_fraction(),
        100.0 * planted.sliding_fraction(),
        100.0 * free.sliding_fraction(),
        100.0 * own.sliding_fraction(),
    );
    assert!(planted.contacts >= 4, "{planted:?}");
    assert!(planted.height_fraction() <= 0.02, "{planted:?}");
    assert!(planted.sliding_fraction() <= 0.05, "{planted:?}");

    // An independent check on the mesh: in every 4th frame of each contact, the knight skinned
    // on the CPU has the lowest vertex of the planted foot (the mesh below the rest ankle that
    // the weights give mostly to that leg's shin) within 2 % of the leg of the drawn floor.
    let rig = &character.rig;
    let ankle_joints = rig.ankles().unwrap();
    let contacts = rig.foot_contacts().unwrap().clone();
    let leg = planted.leg_length;
    let floor = character.floor_height();
    let feet = ankle_joints.map(|a| {
        let below = rig.rest_pose().ends[a].y;
        let mut feet: Vec<usize> = character
            .obj
            .vertices
            .iter()
            .zip(&character.influences)
            .filter(|(v, inf)| {
                let top = (0..4).max_by(|&i, &j| inf.weights[i].total_cmp(&inf.weights[j]));
                top.is_some_and(|i| usize::from(inf.bones[i]) == a)
                    && character.obj.positions[v.position_index as usize].y < below
            })
            .map(|(v, _)| v.position_index as usize)
            .collect();
        feet.sort_unstable();
        feet.dedup();
        feet
    });
    assert!(feet.iter().all(|f| !f.is_empty()));
    // The lowest vertex of foot f skinned on the CPU at AMC frame `number`, above the floor
    // in leg lengths.
    let mut palette = vec![glam::DMat4::IDENTITY; rig.len()];
    let mut foot_bottom = |character: &Character, number: u64, f: usize| {
        let mut animator = character.animator();
        animator.pose_amc_frame(number).unwrap();
        animator.current_palette_f64(&mut palette);
        let skinned = character.skin_cpu(&palette);
        let low = feet[f]
            .iter()
            .map(|&k| skinned[k].y)
            .fold(f64::INFINITY, f64::min);
        (low - floor) / leg
    };
    let (mut lowest_above, mut highest_above): (f64, f64) = (f64::INFINITY, f64::NEG_INFINITY);
    for (f, runs) in contacts.iter().enumerate() {
        for run in runs {
            for i in run.clone().step_by(4) {
                let above = foot_bottom(&character, character.motion.frame_numbers()[i], f);
                lowest_above = lowest_above.min(above);
                highest_above = highest_above.max(above);
            }
        }
    }
    eprintln!(
        "knight mesh: in contact the lowest foot vertex lies {:.2} % to {:.2} % of the leg above the floor",
        100.0 * lowest_above,
        100.0 * highest_above
    );
    assert!(
        lowest_above >= -0.02 && highest_above <= 0.02,
        "{lowest_above} .. {highest_above}"
    );
    // A swinging foot (weight 0) is left to the retarget: the foot rides rigidly with the
    // shin, which tilts ahead of it at toe-off, so it dips below the floor with the feet free
    // too; the body's drop may add at most 2 % of the leg to that.
    let swinging: Vec<(u64, usize)> = character
        .motion
        .frame_numbers()
        .iter()
        .step_by(2)
        .flat_map(|&n| (0..2).map(move |f| (n, f)))
        .filter(|&(n, f)| rig.planting_weight(f, n as f64) == 0.0)
        .collect();
    let mut swing_lowest = |character: &Character| {
        swinging
            .iter()
            .map(|&(number, f)| foot_bottom(character, number, f))
            .fold(f64::INFINITY, f64::min)
    };
    let planted_swing = swing_lowest(&character);
    character.set_feet(Feet::Free);
    let free_swing = swing_lowest(&character);
    character.set_feet(Feet::Plant);
    eprintln!(
        "knight mesh: a swinging foot's lowest vertex comes down to {:.2} % of the leg from the floor (feet free: {:.2} %)",
        100.0 * planted_swing,
        100.0 * free_swing
    );
    assert!(
        planted_swing >= free_swing - 0.02,
        "{planted_swing} against {free_swing}"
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
