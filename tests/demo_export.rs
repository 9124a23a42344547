//! `DemoCharacter::export` (issue 6, "Export"): seven files that the formats readers parse to
//! exactly what the demo renders from, written atomically, the same on every build.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use marionette::demo::DemoCharacter;
use marionette::formats::{
    Amc, Asf, Attachment, FittedSkeleton, JointMap, ObjMesh, parse_input_skeleton,
};
use marionette::rig::{JointMapping, Retarget, Rig, Skeleton};

const FILES: [&str; 7] = [
    "demo.obj",
    "demo.asf",
    "demo.amc",
    "skeleton_in.txt",
    "skeleton.out",
    "attachment.out",
    "joint_names.txt",
];

fn character() -> &'static DemoCharacter {
    static CHARACTER: OnceLock<DemoCharacter> = OnceLock::new();
    CHARACTER.get_or_init(|| DemoCharacter::build().expect("the demo builds"))
}

/// A fresh folder for one test under cargo's per-target scratch space.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(test);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn writes_the_seven_files_and_nothing_else() {
    let dir = scratch("writes_the_seven_files").join("nested/out");
    let written = character().export(&dir).unwrap();
    let mut expected: Vec<String> = FILES.iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(listing(&dir), expected, "no temporary file may remain");
    assert_eq!(written.len(), 7);
    for path in written {
        assert!(path.starts_with(&dir), "{}", path.display());
    }
}

#[test]
fn files_hold_exactly_the_characters_texts() {
    let dir = scratch("files_hold_exactly");
    let c = character();
    c.export(&dir).unwrap();
    for (name, text) in c.files() {
        assert_eq!(
            std::fs::read_to_string(dir.join(name)).unwrap(),
            text,
            "{name}"
        );
    }
}

#[test]
fn exporting_again_replaces_the_files() {
    let dir = scratch("exporting_again");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("demo.obj"), "stale").unwrap();
    character().export(&dir).unwrap();
    character().export(&dir).unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.join("demo.obj")).unwrap(),
        character().obj_text
    );
    assert_eq!(listing(&dir).len(), 7);
}

#[test]
fn export_into_a_file_is_an_error_naming_it() {
    let dir = scratch("export_into_a_file");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("not-a-folder");
    std::fs::write(&file, "x").unwrap();
    let error = character().export(&file).unwrap_err().to_string();
    assert!(error.contains("not-a-folder"), "{error}");
}

#[test]
fn every_exported_file_parses_to_what_the_demo_renders_from() {
    let dir = scratch("every_exported_file_parses");
    let c = character();
    c.export(&dir).unwrap();

    let asf = Asf::load(&dir.join("demo.asf")).unwrap();
    assert_eq!(
        (&asf.bones, &asf.root, &asf.units),
        (&c.asf.bones, &c.asf.root, &c.asf.units)
    );
    let amc = Amc::load(&dir.join("demo.amc"), &asf).unwrap();
    assert_eq!(amc.frames, c.amc.frames);

    let obj = ObjMesh::load(&dir.join("demo.obj")).unwrap();
    assert_eq!(obj.positions, c.obj.positions);
    assert_eq!(obj.triangles, c.obj.triangles);
    assert_eq!(obj.indices, c.obj.indices);
    assert_eq!(obj.vertices, c.obj.vertices);
    assert!(obj.warnings.is_empty(), "{:?}", obj.warnings);
    // The mesh as generated is the mesh as read: positions exactly, triangles in order.
    assert_eq!(obj.positions, c.mesh.positions);
    assert_eq!(obj.triangles, c.mesh.triangles);

    let fitted = FittedSkeleton::load(&dir.join("skeleton.out")).unwrap();
    assert_eq!(fitted.joints, c.fitted.joints);
    let map = JointMap::load(&dir.join("joint_names.txt")).unwrap();
    assert_eq!(map, c.joint_map);
    let attachment = Attachment::load(&dir.join("attachment.out"), fitted.joints.len()).unwrap();
    assert_eq!(attachment.weights, c.attachment.weights);
    attachment.check_against(&obj).unwrap();

    let input = parse_input_skeleton(
        &std::fs::read_to_string(dir.join("skeleton_in.txt")).unwrap(),
        &dir.join("skeleton_in.txt"),
    )
    .unwrap();
    assert_eq!(input.len(), fitted.joints.len());
}

#[test]
fn rig_has_the_shared_datas_layout_root_plus_28_bones_without_thumbs() {
    let c = character();
    assert_eq!(c.fitted.joints.len(), 29);
    let names: Vec<&str> = c
        .joint_map
        .entries
        .iter()
        .map(|e| e.bone_name.as_str())
        .collect();
    assert_eq!(names[0], "root");
    assert!(!names.contains(&"lthumb") && !names.contains(&"rthumb"));
    for (j, (entry, joint)) in c.joint_map.entries.iter().zip(&c.fitted.joints).enumerate() {
        assert_eq!(entry.joint, j);
        assert_eq!(entry.parent, joint.parent, "joint {j}");
    }
}

#[test]
fn input_skeleton_fits_the_unit_cube() {
    // issue 4: the largest extent of the joints' bounding box is 1, centred on 0.5.
    let c = character();
    let input = parse_input_skeleton(&c.skeleton_in_text, Path::new("skeleton_in.txt")).unwrap();
    let (lo, hi) = input.iter().fold(
        (glam::DVec3::splat(f64::MAX), glam::DVec3::splat(f64::MIN)),
        |(lo, hi), j| (lo.min(j.position), hi.max(j.position)),
    );
    assert!(((hi - lo).max_element() - 1.0).abs() < 1e-9);
    assert!(((lo + hi) * 0.5 - glam::DVec3::splat(0.5)).length() < 1e-9);
}

#[test]
fn the_fitted_skeleton_is_the_rest_skeleton_so_adapting_to_it_changes_nothing() {
    // `render` adapts the ASF to skeleton.out. For the demo that must be the identity: every
    // bone keeps its direction and length, and the rest joints stay where they are.
    let c = character();
    let skeleton = Skeleton::from_asf(&c.asf).unwrap();
    let mapping =
        JointMapping::from_joint_map(&skeleton, &c.fitted, &c.joint_map, Path::new("map")).unwrap();
    let adapted = Rig::adapt(&skeleton, &c.fitted, &mapping, Retarget::Seed).unwrap();
    let plain = Rig::unadapted(&skeleton);
    let size = 1.8 / 0.0564444;
    for (k, (a, b)) in adapted
        .rest_pose()
        .ends
        .iter()
        .zip(&plain.rest_pose().ends)
        .enumerate()
    {
        assert!((*a - *b).length() < 1e-6 * size, "joint {k}: {a} vs {b}");
    }
    let (_, angle) = adapted.largest_adaptation().unwrap_or((0, 0.0));
    assert!(angle < 1e-6, "largest adaptation {angle} rad");
}

#[test]
fn building_twice_gives_the_same_bytes() {
    let again = DemoCharacter::build().unwrap();
    for ((name, a), (_, b)) in character().files().iter().zip(again.files()) {
        assert!(*a == b, "{name} differs between two builds");
    }
}
