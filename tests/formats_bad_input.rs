//! Bad input: one test per error class of each reader. Each asserts the reported line
//! (counted by hand in the small texts below) and that the message names the file.
//! Limits (a 10 MB line, frame number 2^63, a billion declared bones) and the hints for a
//! file passed in the place of another are here too.

use std::path::Path;
use std::time::{Duration, Instant};

use glam::DVec3;
use marionette::formats::{
    Amc, Asf, Attachment, FittedSkeleton, FormatError, JointMap, ObjMesh, parse_input_skeleton,
};

/// A small skeleton; the line numbers in the tests below refer to it.
const ASF: &str = "\
:version 1.10
:name test
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
  free text: begin end dof (anything), until a line that starts with a colon
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    id 1
    name hip
    direction 0 -1 0
    length 2
    axis 0 0 20 XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 inf)
  end
  begin
    id 2
    name knee
    direction 0 -1 0
    length 3
    axis 0 0 0 XYZ
    dof rx
    limits (-10 170)
  end
  begin
    id 3
    name pelvis
    direction 1 0 0
    length 1
    axis 0 0 0 XYZ
  end
:hierarchy
  begin
    root hip pelvis
    hip knee
  end
";

/// A motion for [`ASF`].
const AMC: &str = "\
#!OML:ASF test.asf
:FULLY-SPECIFIED
:DEGREES
1
root 1 2 3 90 0 0
hip 10 20 30
knee 45
2
root 1 2 3 0 0 0
hip 0 0 0
knee 0
";

fn asf_path() -> &'static Path {
    Path::new("test.asf")
}

fn asf() -> Asf {
    Asf::parse(ASF, asf_path()).unwrap_or_else(|e| panic!("{e}"))
}

/// Replaces exactly one occurrence of `from`.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?} must occur once");
    text.replacen(from, to, 1)
}

/// The error is on `line`, prints as `file:line: ...`, and its message contains `needle`.
#[track_caller]
fn assert_error(
    result: Result<impl std::fmt::Debug, FormatError>,
    file: &str,
    line: usize,
    needle: &str,
) {
    let error = result.expect_err("expected an error");
    let text = error.to_string();
    assert_eq!(error.line, Some(line), "{text}");
    assert!(text.starts_with(&format!("{file}:{line}: ")), "{text}");
    assert!(text.contains(needle), "{text:?} should contain {needle:?}");
}

fn bad_asf(text: &str, line: usize, needle: &str) {
    assert_error(Asf::parse(text, asf_path()), "test.asf", line, needle);
}

fn bad_amc(text: &str, line: usize, needle: &str) {
    assert_error(
        Amc::parse(text, Path::new("test.amc"), &asf()),
        "test.amc",
        line,
        needle,
    );
}

// ---- ASF -------------------------------------------------------------------------------------

#[test]
fn asf_sample_parses_with_documentation_limits_and_inf() {
    let asf = asf();
    assert_eq!(asf.bones.len(), 3);
    assert_eq!(asf.bones[0].limits[2].1, f64::INFINITY);
    assert_eq!(asf.root_children, vec![0, 2]);
    assert_eq!(asf.bones[1].parent, Some(0));
    assert!(asf.warnings.is_empty(), "{:?}", asf.warnings);
}

#[test]
fn asf_fields_in_another_order_read_the_same() {
    let reordered = edit(
        ASF,
        "    name hip\n    direction 0 -1 0\n    length 2\n    axis 0 0 20 XYZ\n    dof rx ry rz\n    limits (-160.0 20.0)\n           (-70.0 70.0)\n           (-60.0 inf)\n",
        "    limits (-160.0, 20.0) (-70.0, 70.0)\n    (-60.0 inf)\n    length 2\n    dof rx ry rz\n    axis 0 0 20 XYZ\n    direction 0 -1 0 # a comment\n    name hip\n    bodymass 3\n",
    );
    let a = Asf::parse(&reordered, asf_path()).unwrap();
    let b = asf();
    assert_eq!(a.bones, b.bones);
    assert_eq!(
        a.warnings.len(),
        1,
        "only the unknown keyword: {:?}",
        a.warnings
    );
    assert!(a.warnings[0].message.contains("bodymass"));
}

#[test]
fn asf_unknown_bone_in_hierarchy() {
    bad_asf(
        &edit(ASF, "hip knee\n", "hip ankle\n"),
        45,
        "unknown bone `ankle`",
    );
}

#[test]
fn asf_duplicate_bone_name() {
    bad_asf(
        &edit(ASF, "name pelvis", "name hip"),
        37,
        "found `hip` again",
    );
}

#[test]
fn asf_hierarchy_with_a_cycle_is_not_a_tree() {
    let text = edit(
        ASF,
        "    root hip pelvis\n    hip knee\n",
        "    root hip\n    knee pelvis\n    pelvis knee\n",
    );
    // knee (the first unreachable bone) gets its parent on line 46.
    bad_asf(&text, 46, "cycle");
}

#[test]
fn asf_hierarchy_must_be_rooted_at_root() {
    bad_asf(
        &edit(ASF, "hip knee\n", "hip knee root\n"),
        45,
        "`root` as a child",
    );
}

#[test]
fn asf_bone_with_two_parents() {
    bad_asf(&edit(ASF, "hip knee\n", "hip knee pelvis\n"), 45, "second");
}

#[test]
fn asf_hierarchy_missing_a_bone() {
    // pelvis begins on line 35.
    bad_asf(&edit(ASF, "root hip pelvis", "root hip"), 35, "`pelvis`");
}

#[test]
fn asf_limits_count_differs_from_dof_count() {
    bad_asf(
        &edit(ASF, "dof rx ry rz", "dof rx ry"),
        22,
        "expected 2 limits",
    );
}

#[test]
fn asf_unknown_angle_unit() {
    bad_asf(&edit(ASF, "angle deg", "angle grad"), 6, "`grad`");
}

#[test]
fn asf_non_numeric_value() {
    bad_asf(&edit(ASF, "length 3", "length three"), 30, "`three`");
}

#[test]
fn asf_nan_and_infinite_values() {
    bad_asf(&edit(ASF, "length 3", "length NaN"), 30, "`NaN`");
    bad_asf(
        &edit(ASF, "direction 1 0 0", "direction 1e400 0 0"),
        38,
        "`1e400`",
    );
}

#[test]
fn asf_bone_without_end() {
    // Found when the next bone begins, on line 34.
    bad_asf(
        &edit(
            ASF,
            "    limits (-10 170)\n  end\n",
            "    limits (-10 170)\n",
        ),
        34,
        "expected `end` for the bone that begins on line 26",
    );
}

#[test]
fn asf_zero_direction() {
    bad_asf(
        &edit(ASF, "direction 1 0 0", "direction 0 0 0"),
        38,
        "non-zero direction",
    );
}

#[test]
fn asf_direction_not_unit_is_normalised_with_a_warning() {
    let asf = Asf::parse(&edit(ASF, "direction 1 0 0", "direction 2 0 0"), asf_path()).unwrap();
    assert_eq!(asf.bones[2].direction, DVec3::X);
    assert_eq!(asf.warnings.len(), 1);
    assert_eq!(asf.warnings[0].line, Some(38));
    assert!(asf.warnings[0].to_string().starts_with("test.asf:38: "));
}

#[test]
fn asf_radians_are_kept_and_degrees_converted() {
    let rad = Asf::parse(&edit(ASF, "angle deg", "angle rad"), asf_path()).unwrap();
    assert_eq!(rad.bones[0].axis.z, 20.0);
    assert!((asf().bones[0].axis.z - 20f64.to_radians()).abs() < 1e-15);
}

#[test]
fn asf_reader_given_an_amc_hints_at_swapped_files() {
    let error = Asf::parse(AMC, Path::new("walk.amc")).unwrap_err();
    assert_eq!(error.line, Some(2), "`:FULLY-SPECIFIED`");
    assert!(error.to_string().starts_with("walk.amc:2: "), "{error}");
    let hint = error.hint.unwrap_or_default();
    assert!(
        hint.contains("this looks like an AMC file; did you swap --asf and --amc?"),
        "{hint}"
    );
}

// ---- AMC -------------------------------------------------------------------------------------

#[test]
fn amc_sample_reads_values_in_dof_order_and_radians() {
    let amc = Amc::parse(AMC, Path::new("test.amc"), &asf()).unwrap();
    assert_eq!(amc.frames.len(), 2);
    assert_eq!(amc.frames[0].root[..3], [1.0, 2.0, 3.0]);
    assert!((amc.frames[0].root[3] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    assert!((amc.frames[0].bones[1][0] - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    assert!(amc.frames[0].bones[2].is_empty(), "pelvis has no dof");
    assert_eq!(amc.frames[1].line, 8);
}

#[test]
fn amc_radians_are_kept() {
    let amc = Amc::parse(
        &edit(AMC, ":DEGREES", ":RADIANS"),
        Path::new("t.amc"),
        &asf(),
    )
    .unwrap();
    assert_eq!(amc.frames[0].bones[1], vec![45.0]);
}

#[test]
fn amc_unknown_bone() {
    bad_amc(&edit(AMC, "knee 45", "ankle 45"), 7, "unknown bone `ankle`");
}

#[test]
fn amc_wrong_number_of_values() {
    bad_amc(&edit(AMC, "knee 45", "knee 45 46"), 7, "expected 1 values");
    bad_amc(&edit(AMC, "hip 10 20 30", "hip 10 20"), 6, "found 2");
    bad_amc(
        &edit(AMC, "root 1 2 3 90 0 0", "root 1 2 3 90 0"),
        5,
        "expected 6 values",
    );
}

#[test]
fn amc_non_numeric_value() {
    bad_amc(&edit(AMC, "knee 45", "knee forty"), 7, "`forty`");
}

#[test]
fn amc_nan_value() {
    bad_amc(&edit(AMC, "knee 45", "knee nan"), 7, "finite");
}

#[test]
fn amc_infinite_value() {
    bad_amc(&edit(AMC, "knee 45", "knee 1e400"), 7, "`1e400`");
    bad_amc(&edit(AMC, "knee 45", "knee -inf"), 7, "`-inf`");
}

#[test]
fn amc_frame_numbers_must_increase() {
    bad_amc(&edit(AMC, "\n2\n", "\n1\n"), 8, "must increase");
}

#[test]
fn amc_bone_repeated_within_a_frame() {
    bad_amc(
        &edit(AMC, "knee 45", "hip 1 2 3"),
        7,
        "again (first on line 6",
    );
}

#[test]
fn amc_bone_missing_from_a_frame_is_zero_with_a_warning() {
    let amc = Amc::parse(&edit(AMC, "knee 45\n", ""), Path::new("t.amc"), &asf()).unwrap();
    assert_eq!(amc.frames[0].bones[1], vec![0.0]);
    assert_eq!(amc.warnings.len(), 1);
    let warning = &amc.warnings[0];
    assert_eq!(warning.line, Some(4), "the frame's line");
    assert!(warning.to_string().starts_with("t.amc:4: "), "{warning}");
    assert!(
        warning
            .message
            .contains("`knee` is missing from 1 of 2 frames")
    );
}

#[test]
fn amc_values_before_the_first_frame() {
    bad_amc(
        &edit(AMC, ":DEGREES\n", ":DEGREES\nknee 3\n"),
        4,
        "frame number",
    );
}

#[test]
fn amc_frame_number_two_to_the_63_fails_cleanly() {
    bad_amc(
        &edit(AMC, "\n2\n", "\n9223372036854775808\n"),
        8,
        "frame number",
    );
}

#[test]
fn amc_reader_given_an_asf_hints_at_swapped_files() {
    let error = Amc::parse(ASF, Path::new("skel.asf"), &asf()).unwrap_err();
    assert!(error.to_string().starts_with("skel.asf:"), "{error}");
    let hint = error.hint.unwrap_or_default();
    assert!(
        hint.contains("this looks like an ASF file; did you swap --asf and --amc?"),
        "{hint}"
    );
}

// ---- Pinocchio -------------------------------------------------------------------------------

const FITTED: &str = "0 0 0 0 -1\n1 0 1 0 0\n2 0 2 0 1\n";

fn bad_fitted(text: &str, line: usize, needle: &str) {
    assert_error(
        FittedSkeleton::parse(text, Path::new("skeleton.out")),
        "skeleton.out",
        line,
        needle,
    );
}

#[test]
fn fitted_indices_must_run_in_order() {
    bad_fitted(
        &edit(FITTED, "2 0 2 0 1", "3 0 2 0 1"),
        3,
        "expected joint index 2",
    );
}

#[test]
fn fitted_has_exactly_one_root_which_is_joint_0() {
    bad_fitted(&edit(FITTED, "2 0 2 0 1", "2 0 2 0 -1"), 3, "second root");
    bad_fitted(
        &edit(FITTED, "0 0 0 0 -1", "0 0 0 0 1"),
        1,
        "parent -1 for joint 0",
    );
}

#[test]
fn fitted_parent_must_come_before_its_child() {
    bad_fitted(
        &edit(FITTED, "1 0 1 0 0", "1 0 1 0 2"),
        2,
        "an earlier joint",
    );
}

#[test]
fn fitted_numbers_must_be_finite() {
    bad_fitted(&edit(FITTED, "1 0 1 0 0", "1 0 inf 0 0"), 2, "`inf`");
}

#[test]
fn fitted_a_billion_declared_joints_fail_cleanly() {
    let start = Instant::now();
    bad_fitted("999999999 0 0 0 -1\n", 1, "expected joint index 0");
    assert!(start.elapsed() < Duration::from_secs(1));
}

const WEIGHTS: &str = "1 0 \n0.5 0.5 \n";

fn bad_weights(text: &str, line: usize, needle: &str) {
    assert_error(
        Attachment::parse(text, Path::new("attachment.out"), 3),
        "attachment.out",
        line,
        needle,
    );
}

#[test]
fn attachment_rows_must_have_joints_minus_one_values() {
    bad_weights(
        &edit(WEIGHTS, "0.5 0.5 ", "0.5 0.25 0.25 "),
        2,
        "expected 2 weights",
    );
    bad_weights(&edit(WEIGHTS, "0.5 0.5 ", "1 "), 2, "found 1");
}

#[test]
fn attachment_values_must_be_finite() {
    bad_weights(&edit(WEIGHTS, "0.5 0.5 ", "0.5 NaN "), 2, "`NaN`");
}

#[test]
fn attachment_values_must_not_be_negative() {
    bad_weights(&edit(WEIGHTS, "0.5 0.5 ", "1.5 -0.5 "), 2, "0 or more");
}

#[test]
fn attachment_tiny_negatives_are_clamped() {
    let weights = Attachment::parse(
        &edit(WEIGHTS, "0.5 0.5 ", "1 -0.00001 "),
        Path::new("a.out"),
        3,
    )
    .unwrap();
    assert_eq!(weights.row(1), &[1.0, 0.0]);
    assert_eq!(weights.warnings.len(), 1);
    assert_eq!(weights.warnings[0].line, Some(2));
}

#[test]
fn attachment_a_billion_declared_bones_fail_cleanly() {
    let start = Instant::now();
    bad_weights_with_joints(1_000_000_001);
    assert!(
        start.elapsed() < Duration::from_secs(1),
        "no allocation sized by the declared count"
    );
}

fn bad_weights_with_joints(joints: usize) {
    assert_error(
        Attachment::parse(WEIGHTS, Path::new("attachment.out"), joints),
        "attachment.out",
        1,
        "expected 1000000000 weights",
    );
}

#[test]
fn attachment_reader_given_skeleton_out_hints_at_swapped_files() {
    let error = Attachment::parse(FITTED, Path::new("skeleton.out"), 29).unwrap_err();
    assert_eq!(error.line, Some(1));
    let hint = error.hint.unwrap_or_default();
    assert!(
        hint.contains("did you swap skeleton.out and attachment.out?"),
        "{hint}"
    );
}

#[test]
fn input_skeleton_unknown_parent_is_an_error_not_joint_0() {
    assert_error(
        parse_input_skeleton("hips 0 0 0 -1\nknee 0 1 0 hip\n", Path::new("skel.txt")),
        "skel.txt",
        2,
        "unknown parent `hip`",
    );
}

#[test]
fn joint_map_entries_must_run_in_order_from_root() {
    let text = "# comment\n0 root 0 -1\n1 lhipjoint 1 0\n3 lfemur 2 1\n";
    assert_error(
        JointMap::parse(text, Path::new("joints.txt")),
        "joints.txt",
        4,
        "expected joint index 2",
    );
    let text = "0 lhipjoint 1 -1\n";
    assert_error(
        JointMap::parse(text, Path::new("joints.txt")),
        "joints.txt",
        1,
        "`root`",
    );
}

// ---- OBJ -------------------------------------------------------------------------------------

fn bad_obj(text: &str, line: usize, needle: &str) {
    assert_error(
        ObjMesh::parse(text, Path::new("mesh.obj")),
        "mesh.obj",
        line,
        needle,
    );
}

const OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

#[test]
fn obj_out_of_range_indices() {
    bad_obj(&edit(OBJ, "f 1 2 3", "f 1 2 4"), 4, "from 1 to 3");
    bad_obj(&edit(OBJ, "f 1 2 3", "f 0 1 2"), 4, "`0`");
    bad_obj(&edit(OBJ, "f 1 2 3", "f -4 1 2"), 4, "`-4`");
    bad_obj(&edit(OBJ, "f 1 2 3", "f 1//1 2 3"), 4, "`vn`");
}

#[test]
fn obj_indices_must_name_earlier_vertices() {
    bad_obj("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n", 3, "from 1 to 2");
}

#[test]
fn obj_non_finite_coordinates() {
    bad_obj(&edit(OBJ, "v 1 0 0", "v 1 nan 0"), 2, "`nan`");
    bad_obj(&edit(OBJ, "v 1 0 0", "v 1 1e400 0"), 2, "`1e400`");
}

#[test]
fn obj_without_faces() {
    bad_obj("v 0 0 0\n", 1, "expected faces");
}

// ---- Limits ----------------------------------------------------------------------------------

const TEN_MB: usize = 10 * 1024 * 1024;

#[test]
fn a_10_mb_line_fails_cleanly_in_every_reader() {
    let long = "7".repeat(TEN_MB);
    let start = Instant::now();
    let errors = [
        Asf::parse(
            &edit(ASF, "    id 2\n", &format!("    id 2\n{long}\n")),
            asf_path(),
        )
        .unwrap_err(),
        Amc::parse(
            &edit(AMC, "knee 45", &format!("knee 45 {long}")),
            Path::new("t.amc"),
            &asf(),
        )
        .unwrap_err(),
        Amc::parse(&format!("{AMC}{long}\n"), Path::new("t.amc"), &asf()).unwrap_err(),
        FittedSkeleton::parse(&format!("{FITTED}{long}\n"), Path::new("s.out")).unwrap_err(),
        Attachment::parse(&format!("{WEIGHTS}{long}\n"), Path::new("a.out"), 3).unwrap_err(),
        ObjMesh::parse(&format!("{OBJ}v {long} 0 0\n"), Path::new("m.obj")).unwrap_err(),
    ];
    for error in &errors {
        assert!(error.line.is_some(), "{error}");
        assert!(
            error.to_string().len() < 400,
            "messages quote long tokens cut short"
        );
    }
    let spaced = format!("knee {}", "1 ".repeat(TEN_MB / 2));
    let error = Amc::parse(&edit(AMC, "knee 45", &spaced), Path::new("t.amc"), &asf()).unwrap_err();
    assert_eq!(error.line, Some(7));
    assert!(start.elapsed() < Duration::from_secs(20));
}
