//! Inputs that parse but cannot be right (docs/formats.md, "Plausibility"), and errors that
//! must name the file that is actually wrong.

mod common;

use std::path::{Path, PathBuf};

use marionette::character::{Character, CharacterSpec};
use marionette::formats::asf::Asf;
use marionette::formats::{Attachment, FittedSkeleton};
use marionette::rig::{Retarget, RootMotion};

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/test-scratch"))
        .join(format!("reliability-inputs-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

#[test]
fn a_weight_row_whose_sum_overflows_is_an_error_on_its_line() {
    // Two bones (three joints); 1e308 + 1e308 is beyond f64.
    let text = "0.5 0.5\n1e308 1e308\n";
    let error = Attachment::parse(text, Path::new("attachment.out"), 3).unwrap_err();
    let message = error.to_string();
    assert!(message.starts_with("attachment.out:2:"), "{message}");
    assert!(message.contains("finite sum"), "{message}");
}

#[test]
fn an_all_zero_row_is_kept_as_pinocchios_no_bone_visible() {
    let attachment = Attachment::parse("0 0\n1 0\n", Path::new("attachment.out"), 3).unwrap();
    assert_eq!(attachment.row(0), &[0.0, 0.0]);
    assert!(attachment.warnings.is_empty(), "{:?}", attachment.warnings);
}

#[test]
fn rows_far_from_one_are_renormalised_with_one_summary_warning() {
    let text = "0.5 0.5\n0.005 0.005\n6 4\n0.4999 0.5\n";
    let attachment = Attachment::parse(text, Path::new("attachment.out"), 3).unwrap();
    assert_eq!(attachment.warnings.len(), 1, "{:?}", attachment.warnings);
    let warning = attachment.warnings[0].to_string();
    assert!(
        warning.contains("2 rows of attachment.out do not sum to 1 (min 0.01, max 10")
            && warning.contains("renormalised"),
        "{warning}"
    );
    // By hand: (0.005, 0.005) / 0.01 and (6, 4) / 10; the rounding-noise row is kept as read.
    assert_eq!(attachment.row(1), &[0.5, 0.5]);
    assert_eq!(attachment.row(2), &[0.6, 0.4]);
    assert_eq!(attachment.row(3), &[0.4999, 0.5]);
}

#[test]
fn a_fitted_joint_at_1e30_is_an_error_naming_line_and_value() {
    let text = "0 0 0 0 -1\n1 0 1e30 0 0\n";
    let error = FittedSkeleton::parse(text, Path::new("skeleton.out")).unwrap_err();
    let message = error.to_string();
    assert!(message.starts_with("skeleton.out:2:"), "{message}");
    assert!(message.contains("`1e30`"), "{message}");
}

#[test]
fn an_asf_bone_length_of_1e300_is_an_error_naming_line_and_value() {
    let data =
        require_shared_data!("an_asf_bone_length_of_1e300_is_an_error_naming_line_and_value");
    let text = std::fs::read_to_string(data.join("mocap/02.asf")).expect("asf");
    // Line 22 is the first bone's `length 2.52691`.
    let mutated: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 == 22 {
                assert!(l.trim_start().starts_with("length"), "line 22 is {l:?}");
                "     length 1e300".to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    let error = Asf::parse(&mutated.join("\n"), Path::new("02.asf")).unwrap_err();
    let message = error.to_string();
    assert!(message.starts_with("02.asf:22:"), "{message}");
    assert!(message.contains("`1e300`"), "{message}");
}

fn spec(data: &Path) -> CharacterSpec {
    CharacterSpec::shared_walk(data, Retarget::Seed, RootMotion::Full)
}

/// The shared walk with one of its files replaced by `text` (written to a scratch folder).
fn load_with(
    test: &str,
    data: &Path,
    replace: impl Fn(&mut CharacterSpec) -> &mut PathBuf,
    text: String,
) -> (String, CharacterSpec) {
    let dir = scratch(test);
    let mut spec = spec(data);
    let slot = replace(&mut spec);
    let path = dir.join(slot.file_name().expect("file name"));
    std::fs::write(&path, text).expect("write");
    *slot = path;
    let error = match Character::load(&spec) {
        Ok(_) => panic!("{test}: the mutated input loaded"),
        Err(e) => e.to_string(),
    };
    (error, spec)
}

#[test]
fn a_skeleton_with_a_joint_too_many_is_blamed_on_skeleton_out_with_both_counts() {
    let data = require_shared_data!(
        "a_skeleton_with_a_joint_too_many_is_blamed_on_skeleton_out_with_both_counts"
    );
    let mut text = std::fs::read_to_string(data.join("pinocchio/cmu02_nothumbs/skeleton.out"))
        .expect("skeleton.out");
    // 29 joints in the file (29 lines); one more, a child of joint 28.
    text.push_str("29 0.1 0.2 0.3 28\n");
    let (error, spec) = load_with("joints", &data, |s| &mut s.rig, text);
    let rig = spec.rig.display().to_string();
    assert!(error.starts_with(&format!("{rig}:")), "{error}");
    assert!(error.contains("expected 29 joints"), "{error}");
    assert!(error.contains("found 30"), "{error}");
}

#[test]
fn a_truncated_attachment_says_how_many_rows_it_has_and_needs() {
    let data = require_shared_data!("a_truncated_attachment_says_how_many_rows_it_has_and_needs");
    let text = std::fs::read_to_string(data.join("pinocchio/cmu02_nothumbs/attachment.out"))
        .expect("attachment.out");
    let kept: String = text.lines().take(5000).map(|l| format!("{l}\n")).collect();
    let (error, _) = load_with("truncated", &data, |s| &mut s.weights, kept);
    // 7201 lines, one row per referenced vertex of sveta.obj.
    let rows = text.lines().filter(|l| !l.trim().is_empty()).count();
    assert!(
        error.contains(&format!(
            "the file holds 5000 rows and {rows} were expected"
        )),
        "{error}"
    );
    assert!(error.contains("cut short"), "{error}");
}

#[test]
fn a_changed_parent_in_skeleton_out_names_skeleton_out() {
    let data = require_shared_data!("a_changed_parent_in_skeleton_out_names_skeleton_out");
    let text = std::fs::read_to_string(data.join("pinocchio/cmu02_nothumbs/skeleton.out"))
        .expect("skeleton.out");
    // Joint 2's parent 1 becomes 0: still a valid skeleton.out, no longer the map's.
    let changed: String = text
        .lines()
        .map(|l| {
            if l.starts_with("2 ") {
                l.rsplit_once(' ').unwrap().0.to_string() + " 0"
            } else {
                l.to_string()
            }
        })
        .map(|l| l + "\n")
        .collect();
    let dir = scratch("parent");
    let rig = dir.join("skeleton.out");
    std::fs::write(&rig, changed).expect("write");
    let mut spec = spec(&data);
    spec.rig = rig.clone();
    spec.joint_map = Some(data.join("pinocchio/cmu02_nothumbs/joint_names.txt"));
    let error = match Character::load(&spec) {
        Ok(_) => panic!("loaded"),
        Err(e) => e.to_string(),
    };
    assert!(error.contains(&rig.display().to_string()), "{error}");
}

#[test]
fn an_obj_coordinate_beyond_f32_is_an_error_on_its_line() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1e308 0\nf 1 2 3\n";
    let error = marionette::formats::ObjMesh::parse(text, Path::new("m.obj")).unwrap_err();
    let message = error.to_string();
    assert!(message.starts_with("m.obj:3:"), "{message}");
    assert!(message.contains("`1e308`"), "{message}");
    assert!(!message.contains("internal"), "{message}");
}

#[test]
fn an_amc_root_translation_of_1e30_and_a_lost_bone_name_are_clear_errors() {
    let data = require_shared_data!(
        "an_amc_root_translation_of_1e30_and_a_lost_bone_name_are_clear_errors"
    );
    let asf = Asf::load(&data.join("mocap/02.asf")).expect("asf");
    let text = std::fs::read_to_string(data.join("mocap/02_01.amc")).expect("amc");
    let lines: Vec<&str> = text.lines().collect();
    let root = lines
        .iter()
        .position(|l| l.starts_with("root "))
        .expect("a root line");
    let with = |index: usize, replacement: String| {
        let mut changed: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        changed[index] = replacement;
        changed.join("\n")
    };
    let path = Path::new("02_01.amc");
    let far = with(root, "root 1e30 17.0 -20.0 -1.0 2.0 3.0".into());
    let error = marionette::formats::Amc::parse(&far, path, &asf)
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with(&format!("02_01.amc:{}:", root + 1)),
        "{error}"
    );
    assert!(error.contains("`1e30`"), "{error}");
    // The line after the root names a bone; without its name it starts with a number.
    let bone_line = lines[root + 1];
    let (_, values) = bone_line.split_once(' ').expect("bone values");
    let lost = with(root + 1, values.to_string());
    let error = marionette::formats::Amc::parse(&lost, path, &asf)
        .unwrap_err()
        .to_string();
    assert!(error.contains("expected a bone name"), "{error}");
    assert!(error.contains("found the number"), "{error}");
}

#[test]
fn one_far_root_translation_does_not_reframe_the_clip_and_is_warned_about() {
    let data = require_shared_data!(
        "one_far_root_translation_does_not_reframe_the_clip_and_is_warned_about"
    );
    let clean = Character::load(&spec(&data)).expect("the shared walk");
    let text = std::fs::read_to_string(data.join("mocap/02_01.amc")).expect("amc");
    // Frame 21's root line: its x translation becomes 1e4.
    let mut in_frame_21 = false;
    let changed: String = text
        .lines()
        .map(|l| {
            if l.trim().bytes().all(|b| b.is_ascii_digit()) && !l.trim().is_empty() {
                in_frame_21 = l.trim() == "21";
            }
            if in_frame_21 && l.starts_with("root ") {
                let mut values: Vec<&str> = l.split_whitespace().collect();
                values[1] = "1e4";
                values.join(" ") + "\n"
            } else {
                l.to_string() + "\n"
            }
        })
        .collect();
    let dir = scratch("outlier");
    let amc = dir.join("02_01.amc");
    std::fs::write(&amc, changed).expect("write");
    let mut outlier_spec = spec(&data);
    outlier_spec.amc = amc.clone();
    let outlier = Character::load(&outlier_spec).expect("loads, with a warning");
    let warnings: Vec<String> = outlier.warnings.iter().map(|w| w.to_string()).collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.starts_with(&amc.display().to_string())
                && w.contains("the first is frame 21")),
        "{warnings:?}"
    );
    // The framed box leaves frame 21 out: it is the clean clip's box, or inside it.
    let (a, b) = (clean.joint_bounds(), outlier.joint_bounds());
    assert!(
        b.min.cmpge(a.min - 1e-9).all() && b.max.cmple(a.max + 1e-9).all(),
        "{a:?} vs {b:?}"
    );
    assert!(
        (b.size() - a.size()).abs().max_element() < 0.05 * a.size().max_element(),
        "{a:?} vs {b:?}"
    );
    assert!(
        clean
            .warnings
            .iter()
            .all(|w| !w.to_string().contains("root path"))
    );
}
