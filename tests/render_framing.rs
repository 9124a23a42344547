//! Camera framing, measured on rendered frames (`tests/common/framing.rs`: the rows that hold
//! character pixels, found against the same frame rendered without the character): the follow
//! camera gives the character 65-75% of the height, the default camera is fixed only where the
//! whole root path fits with the character at 45% or more, and the camera depends only on the
//! clip.

mod common;

use std::path::{Path, PathBuf};

use common::framing::{every_tenth_output_frame, measured_fill, median};
use marionette::character::{Character, CharacterSpec};
use marionette::render::framing::{CameraChoice, CameraMode, Framing};
use marionette::rig::{Retarget, RootMotion};

/// The frames are measured at this size (the fill is a fraction; 256 rows resolve it to 0.4%).
const SIZE: u32 = 256;

/// sveta on the cmu02_nothumbs rig driven by another CMU clip, with `render`'s defaults; the
/// other subjects' skeletons share subject 02's bone names, so the joint map is inferred.
fn clip(data: &Path, asf: &str, amc: &str) -> Character {
    let spec = CharacterSpec {
        asf: data.join("mocap").join(asf),
        amc: data.join("mocap").join(amc),
        ..CharacterSpec::shared_walk(data, Retarget::Seed, RootMotion::Full)
    };
    Character::load(&spec).unwrap_or_else(|e| panic!("load sveta with {amc}: {e}"))
}

/// The demo character as `render` loads it from `demo --export` (the files and the frame range
/// that README.md gives for reproducing the demo).
fn demo_character() -> Character {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch"))
        .join("framing_demo");
    let _ = std::fs::remove_dir_all(&dir);
    let demo = marionette::demo::DemoCharacter::build().expect("build the demo");
    demo.export(&dir).expect("export the demo");
    let spec = CharacterSpec {
        mesh: dir.join("demo.obj"),
        weights: dir.join("attachment.out"),
        rig: dir.join("skeleton.out"),
        asf: dir.join("demo.asf"),
        amc: dir.join("demo.amc"),
        joint_map: Some(dir.join("joint_names.txt")),
        retarget: Retarget::Seed,
        root_motion: RootMotion::Full,
        frames: "1..262".parse().expect("range"),
        timing: Default::default(),
        up: Default::default(),
    };
    Character::load(&spec).expect("load the exported demo")
}

/// The median fill of every 10th output frame with `camera`.
fn median_fill(character: &mut Character, camera: CameraMode) -> f64 {
    let frames = every_tenth_output_frame(character);
    median(&measured_fill(character, camera, &frames, SIZE))
}

fn assert_follow_fills_65_to_75_percent(what: &str, character: &mut Character) {
    let fill = median_fill(character, CameraMode::Follow);
    eprintln!("{what}: follow fills {:.1}% of the height", fill * 100.0);
    assert!(
        (0.65..=0.75).contains(&fill),
        "{what}: following, the character fills {:.1}% of the height (want 65-75%)",
        fill * 100.0
    );
}

/// The default camera's rule, checked against the rendered fixed framing: fixed exactly when
/// the character, framed with the whole path, fills at least 45% of the height.
fn assert_default_obeys_the_45_percent_rule(what: &str, character: &mut Character) -> CameraMode {
    let choice = CameraChoice::for_character(character, SIZE, SIZE);
    let fixed = median_fill(character, CameraMode::Fixed);
    eprintln!(
        "{what}: fixed fills {:.1}% of the height; default {:?} ({choice})",
        fixed * 100.0,
        choice.mode
    );
    match choice.mode {
        CameraMode::Fixed => assert!(
            fixed >= 0.45,
            "{what}: the default is fixed, but the character fills only {:.1}% of the height",
            fixed * 100.0
        ),
        CameraMode::Follow => assert!(
            fixed < 0.45,
            "{what}: the default follows, but framed whole the character fills {:.1}% (>= 45%)",
            fixed * 100.0
        ),
    }
    choice.mode
}

#[test]
fn following_the_walk_the_character_fills_65_to_75_percent_of_the_height() {
    let data = require_shared_data!(
        "following_the_walk_the_character_fills_65_to_75_percent_of_the_height"
    );
    assert_follow_fills_65_to_75_percent("02_01", &mut clip(&data, "02.asf", "02_01.amc"));
}

#[test]
fn following_the_dance_the_character_fills_65_to_75_percent_of_the_height() {
    let data = require_shared_data!(
        "following_the_dance_the_character_fills_65_to_75_percent_of_the_height"
    );
    assert_follow_fills_65_to_75_percent("131_04", &mut clip(&data, "131.asf", "131_04.amc"));
}

#[test]
fn following_a_long_walk_the_character_fills_65_to_75_percent_of_the_height() {
    let data = require_shared_data!(
        "following_a_long_walk_the_character_fills_65_to_75_percent_of_the_height"
    );
    assert_follow_fills_65_to_75_percent("07_05", &mut clip(&data, "07.asf", "07_05.amc"));
}

#[test]
fn following_the_demo_the_character_fills_65_to_75_percent_of_the_height() {
    assert_follow_fills_65_to_75_percent("demo", &mut demo_character());
}

#[test]
fn the_default_camera_of_the_walk_obeys_the_45_percent_rule() {
    let data = require_shared_data!("the_default_camera_of_the_walk_obeys_the_45_percent_rule");
    assert_default_obeys_the_45_percent_rule("02_01", &mut clip(&data, "02.asf", "02_01.amc"));
}

#[test]
fn the_default_camera_of_the_demo_obeys_the_45_percent_rule() {
    assert_default_obeys_the_45_percent_rule("demo", &mut demo_character());
}

#[test]
fn the_default_camera_of_a_long_walk_obeys_the_45_percent_rule() {
    let data = require_shared_data!("the_default_camera_of_a_long_walk_obeys_the_45_percent_rule");
    // 07_05's root travels 4.2 m (AMC root tz over the clip, x 0.0564444 m a unit), mostly
    // along the view's depth, where the 3/4 view foreshortens it.
    assert_default_obeys_the_45_percent_rule("07_05", &mut clip(&data, "07.asf", "07_05.amc"));
}

/// 02_01 with the root's horizontal travel (AMC root tx and tz) multiplied by `factor`: the
/// same steps over a path `factor` times as long.
fn stretched_walk(data: &Path, factor: f64) -> Character {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch"))
        .join("framing_stretched");
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let text = std::fs::read_to_string(data.join("mocap/02_01.amc")).expect("read 02_01.amc");
    let stretched: String = text
        .lines()
        .map(|line| match line.strip_prefix("root ") {
            // 02.asf's root order is TX TY TZ RX RY RZ.
            Some(values) => {
                let mut v: Vec<f64> = values
                    .split_whitespace()
                    .map(|x| x.parse().expect("root value"))
                    .collect();
                v[0] *= factor;
                v[2] *= factor;
                let v: Vec<String> = v.iter().map(f64::to_string).collect();
                format!("root {}\n", v.join(" "))
            }
            None => format!("{line}\n"),
        })
        .collect();
    let amc = dir.join(format!("02_01_x{factor}.amc"));
    std::fs::write(&amc, stretched).expect("write the stretched walk");
    let spec = CharacterSpec {
        amc,
        ..CharacterSpec::shared_walk(data, Retarget::Seed, RootMotion::Full)
    };
    Character::load(&spec).expect("load the stretched walk")
}

#[test]
fn the_default_camera_follows_a_walk_whose_path_is_long() {
    let data = require_shared_data!("the_default_camera_follows_a_walk_whose_path_is_long");
    // Three times 02_01's 3.4 m: 10 m, over five times the character's height.
    let mut character = stretched_walk(&data, 3.0);
    let mode = assert_default_obeys_the_45_percent_rule("02_01 x3", &mut character);
    assert_eq!(mode, CameraMode::Follow);
    assert_follow_fills_65_to_75_percent("02_01 x3", &mut character);
}

#[test]
fn the_default_camera_stays_fixed_for_a_clip_that_stays_in_place() {
    let data =
        require_shared_data!("the_default_camera_stays_fixed_for_a_clip_that_stays_in_place");
    // 02_04 (jump and balance): the root moves 0.24 m at most (AMC root tx, tz).
    let mode =
        assert_default_obeys_the_45_percent_rule("02_04", &mut clip(&data, "02.asf", "02_04.amc"));
    assert_eq!(mode, CameraMode::Fixed);
}

#[test]
fn the_camera_depends_only_on_the_clip() {
    let data = require_shared_data!("the_camera_depends_only_on_the_clip");
    let character = clip(&data, "02.asf", "02_01.amc");
    for mode in [CameraMode::Fixed, CameraMode::Follow] {
        let (a, b) = (
            Framing::new(&character, SIZE, SIZE, mode),
            Framing::new(&character, SIZE, SIZE, mode),
        );
        assert_eq!(
            a.camera, b.camera,
            "{mode:?}: the same clip, the same camera"
        );
    }
    // A frame rendered alone is the frame rendered among others, in any order.
    let mut character = character;
    let alone = measured_fill(&mut character, CameraMode::Follow, &[201], SIZE);
    let among = measured_fill(&mut character, CameraMode::Follow, &[301, 201, 1], SIZE);
    assert_eq!(alone[0], among[1]);
}

#[test]
fn render_says_which_camera_it_chose_and_why() {
    let data = require_shared_data!("render_says_which_camera_it_chose_and_why");
    let spec = CharacterSpec::shared_walk(&data, Retarget::Seed, RootMotion::Full);
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch"))
        .join("camera_choice");
    let run = |extra: &[&str]| {
        let output = common::render_command(&spec)
            .args(["--frames", "1..5", "--size", "128x128", "--quiet", "--out"])
            .arg(&dir)
            .args(extra)
            .output()
            .expect("run render");
        let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
        assert!(output.status.success(), "{stderr}");
        stderr
            .lines()
            .filter(|l| l.starts_with("camera: "))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let chosen = run(&[]);
    assert_eq!(chosen.len(), 1, "one line: {chosen:?}");
    let line = &chosen[0];
    assert!(
        (line.starts_with("camera: fixed (") || line.starts_with("camera: follow ("))
            && line.contains("root path spans")
            && line.contains("% of the height"),
        "{line}"
    );
    assert!(
        run(&["--camera", "fixed"]).is_empty(),
        "an explicit --camera is not explained"
    );
}
