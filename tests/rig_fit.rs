//! Skeleton fitting acceptance (issue 14, docs/rigging.md "Figures"): joint error is the
//! distance from a fitted joint to the reference joint over the mesh's bounding-box height.
//! References: Pinocchio's own fit of sveta, and the demo characters' true rest skeletons.

mod common;

use std::path::Path;

use glam::DVec3;
use marionette::demo::{DemoCharacter, variants};
use marionette::fit::FitMesh;
use marionette::fit::embed::{Fit, FitOptions, SkeletonSource, fit_skeleton};
use marionette::fit::error::FitError;
use marionette::formats::pinocchio::{InputJoint, parse_input_skeleton};
use marionette::formats::{Asf, FittedSkeleton, JointMap, ObjMesh};
use marionette::rig::Skeleton;
use marionette::rig::export::{default_drops, drop_subtrees};

fn fit(mesh: &FitMesh, source: SkeletonSource) -> Result<Fit, FitError> {
    fit_skeleton(mesh, source, &FitOptions::default(), &mut |_, _| {})
}

fn fit_asf(mesh: &FitMesh, asf: &Asf, drops: &[String]) -> Result<Fit, FitError> {
    let skeleton = Skeleton::from_asf(asf).unwrap();
    let dropped = drop_subtrees(&skeleton, drops).unwrap();
    fit(
        mesh,
        SkeletonSource::Asf {
            skeleton: &skeleton,
            dropped: &dropped,
        },
    )
}

use common::fit::joint_errors as errors;

fn sveta(dir: &Path) -> (ObjMesh, FitMesh) {
    let obj = ObjMesh::load(&dir.join("mesh/sveta.obj")).unwrap();
    let mesh = FitMesh::from_obj(&obj).unwrap();
    (obj, mesh)
}

fn pinocchio_input(dir: &Path) -> Vec<InputJoint> {
    let path = dir.join("pinocchio/cmu02_nothumbs/skeleton_in.txt");
    parse_input_skeleton(&std::fs::read_to_string(&path).unwrap(), &path).unwrap()
}

#[test]
fn sveta_with_pinocchios_input_skeleton_lands_near_pinocchios_fit() {
    let dir =
        require_shared_data!("sveta_with_pinocchios_input_skeleton_lands_near_pinocchios_fit");
    let (_, mesh) = sveta(&dir);
    let pinocchio = dir.join("pinocchio/cmu02_nothumbs");
    let reference = FittedSkeleton::load(&pinocchio.join("skeleton.out")).unwrap();
    let map = JointMap::load(&pinocchio.join("joint_names.txt")).unwrap();
    let joints = pinocchio_input(&dir);
    let fitted = fit(
        &mesh,
        SkeletonSource::Input {
            joints: &joints,
            map: None,
        },
    )
    .unwrap();
    let height = mesh.mesh_height();
    let (mean, max, worst) = errors(&fitted.joints, &reference.joints, height);
    eprintln!(
        "sveta vs Pinocchio: mean {:.2} %, max {:.2} % ({})",
        mean * 100.0,
        max * 100.0,
        map.entries[worst].bone_name
    );
    assert!(mean <= 0.025, "mean {mean}");
    assert!(max <= 0.06, "max {max} at {}", map.entries[worst].bone_name);
    // No joint on the wrong side: where Pinocchio's joint is clearly off the midline (5 % of
    // the height), ours is on the same side of the root.
    let root = reference.joints[0].position.x;
    for (k, (a, b)) in fitted.joints.iter().zip(&reference.joints).enumerate() {
        if (b.position.x - root).abs() > 0.05 * height {
            assert_eq!(
                (a.position.x - root).signum(),
                (b.position.x - root).signum(),
                "{} is on the wrong side",
                map.entries[k].bone_name
            );
        }
    }
    // No joint on the wrong limb: each fitted joint's nearest reference joint is its own or
    // one of its own chain's neighbours.
    for (k, a) in fitted.joints.iter().enumerate() {
        let nearest = (0..reference.joints.len())
            .min_by(|&i, &j| {
                a.position
                    .distance(reference.joints[i].position)
                    .total_cmp(&a.position.distance(reference.joints[j].position))
            })
            .unwrap();
        let parent = reference.joints[k].parent;
        let child = reference.joints.iter().position(|j| j.parent == Some(k));
        assert!(
            nearest == k || Some(nearest) == parent || Some(nearest) == child,
            "{} lies nearest to {}",
            map.entries[k].bone_name,
            map.entries[nearest].bone_name
        );
    }
}

#[test]
fn the_demo_character_fits_its_true_rest_skeleton() {
    let demo = DemoCharacter::build().unwrap();
    let mesh = FitMesh::new(&demo.mesh.positions, &demo.mesh.triangles).unwrap();
    let skeleton = Skeleton::from_asf(&demo.asf).unwrap();
    let fitted = fit_asf(&mesh, &demo.asf, &default_drops(&skeleton)).unwrap();
    let (mean, max, worst) = errors(&fitted.joints, &demo.fitted.joints, mesh.mesh_height());
    eprintln!(
        "demo: mean {:.2} %, max {:.2} % ({})",
        mean * 100.0,
        max * 100.0,
        fitted.names[worst]
    );
    assert!(mean <= 0.015, "mean {mean}");
    assert!(max <= 0.03, "max {max} at {}", fitted.names[worst]);
}

/// The variants whose fit is within the bounds (mean 1.5 %, max 3 %) today, and those within
/// issue 22's (mean 1.5 %, max 4 %): every variant (short-wide since its head is held upright
/// and its clavicles stretch with its arms, the skirt since its hips are parted:
/// docs/rigging.md, "Anatomy").
const WITHIN_BOUNDS: [&str; 14] = [
    "t-pose",
    "a-pose",
    "tall-thin",
    "short-wide",
    "big-head",
    "big-ears",
    "round-ears",
    "short-legs",
    "eyes-teeth",
    "open-neck",
    "tail",
    "wide-stance",
    "arms-forward",
    "skirt",
];
const WITHIN_ISSUE_BOUNDS: [&str; 4] = ["gorilla", "big-belly", "arms-down", "thighs-together"];

#[test]
fn the_demo_variants_fit_their_true_rest_skeletons() {
    let mut misses = Vec::new();
    for variant in variants().unwrap() {
        let result =
            FitMesh::new(&variant.mesh.positions, &variant.mesh.triangles).and_then(|mesh| {
                let skeleton = Skeleton::from_asf(&variant.fit_asf).unwrap();
                let fitted = fit_asf(&mesh, &variant.fit_asf, &default_drops(&skeleton))?;
                Ok((mesh, fitted))
            });
        let (mesh, fitted) = match result {
            Ok(fit) => fit,
            Err(e) => {
                eprintln!("{}: not fitted: {e}", variant.name);
                misses.push(format!("{}: {e}", variant.name));
                continue;
            }
        };
        let (mean, max, worst) = errors(&fitted.joints, &variant.rest.joints, mesh.mesh_height());
        eprintln!(
            "{}: mean {:.2} %, max {:.2} % ({})",
            variant.name,
            mean * 100.0,
            max * 100.0,
            fitted.names[worst]
        );
        let max_bound = if WITHIN_ISSUE_BOUNDS.contains(&variant.name) {
            0.04
        } else {
            0.03
        };
        let held =
            WITHIN_BOUNDS.contains(&variant.name) || WITHIN_ISSUE_BOUNDS.contains(&variant.name);
        if held && (mean > 0.015 || max > max_bound) {
            misses.push(format!(
                "{}: mean {mean}, max {max} at {}",
                variant.name, fitted.names[worst]
            ));
        }
    }
    let expected: Vec<String> = misses
        .iter()
        .filter(|m| {
            WITHIN_BOUNDS
                .iter()
                .chain(&WITHIN_ISSUE_BOUNDS)
                .any(|n| m.starts_with(&format!("{n}:")))
        })
        .cloned()
        .collect();
    assert!(expected.is_empty(), "{expected:#?}");
}

#[test]
fn full_cmu_skeletons_with_thumbs_fit_sveta() {
    let dir = require_shared_data!("full_cmu_skeletons_with_thumbs_fit_sveta");
    let (_, mesh) = sveta(&dir);
    for subject in ["02", "07", "09", "131"] {
        let asf = Asf::load(&dir.join(format!("mocap/{subject}.asf"))).unwrap();
        let fitted = fit_asf(&mesh, &asf, &[]).unwrap_or_else(|e| panic!("{subject}: {e}"));
        assert_eq!(fitted.joints.len(), 31, "{subject}");
        // The thumbs, placed after the search, start at the hand and stay inside the hand's
        // reach: within the hand-to-fingertip distance of it.
        for side in ["l", "r"] {
            let at = |name: &str| {
                fitted.joints[fitted.names.iter().position(|n| n == name).unwrap()].position
            };
            let hand = at(&format!("{side}hand"));
            let thumb = at(&format!("{side}thumb"));
            let wrist = at(&format!("{side}wrist"));
            assert!(
                thumb.distance(hand) <= 2.0 * hand.distance(wrist),
                "{subject} {side}thumb at {thumb:?}, hand {hand:?}"
            );
        }
    }
}

#[test]
fn a_scaled_and_moved_copy_of_sveta_gets_the_same_fit_scaled_and_moved() {
    let dir =
        require_shared_data!("a_scaled_and_moved_copy_of_sveta_gets_the_same_fit_scaled_and_moved");
    let (obj, mesh) = sveta(&dir);
    let joints = pinocchio_input(&dir);
    let source = SkeletonSource::Input {
        joints: &joints,
        map: None,
    };
    let offset = DVec3::new(12.5, -3.0, 40.0);
    let moved: Vec<DVec3> = obj.positions.iter().map(|&p| p * 100.0 + offset).collect();
    let copy = FitMesh::new(&moved, &obj.triangles).unwrap();
    let a = fit(&mesh, source).unwrap();
    let b = fit(&copy, source).unwrap();
    let height = copy.mesh_height();
    for (k, (p, q)) in a.joints.iter().zip(&b.joints).enumerate() {
        let gap = (p.position * 100.0 + offset).distance(q.position) / height;
        assert!(gap <= 1e-6, "joint {k}: {gap} of the height apart");
    }
}

#[test]
fn a_skeleton_without_legs_is_refused_for_having_no_feet() {
    let dir = require_shared_data!("a_skeleton_without_legs_is_refused_for_having_no_feet");
    let (_, mesh) = sveta(&dir);
    let asf = Asf::load(&dir.join("mocap/02.asf")).unwrap();
    let drops = ["lhipjoint".to_string(), "rhipjoint".to_string()];
    let error = fit_asf(&mesh, &asf, &drops).unwrap_err();
    assert_eq!(error, FitError::NoFeet);
    assert!(error.to_string().contains("no feet"), "{error}");
}

/// A closed box `w × h × d`, outward-facing triangles.
fn box_obj(size: DVec3) -> String {
    boxes_obj(&[(DVec3::ZERO, size)])
}

/// An OBJ of axis-aligned boxes `(lowest corner, size)`, each a closed piece of its own.
fn boxes_obj(boxes: &[(DVec3, DVec3)]) -> String {
    let mut text = String::new();
    for (n, &(lo, size)) in boxes.iter().enumerate() {
        for i in 0..8 {
            let c = DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
            let c = lo + c * size;
            text += &format!("v {} {} {}\n", c.x, c.y, c.z);
        }
        // Faces as quads split in two, counter-clockwise seen from outside.
        for face in [
            [1, 3, 4, 2],
            [5, 6, 8, 7],
            [1, 2, 6, 5],
            [3, 7, 8, 4],
            [1, 5, 7, 3],
            [2, 4, 8, 6],
        ] {
            let [a, b, c, d] = face.map(|v| v + 8 * n);
            text += &format!("f {a} {b} {c}\nf {a} {c} {d}\n");
        }
    }
    text
}

/// `rig` of the boxes, written to `work/NAME`, with the demo's ASF exported there first, into
/// `work/rig`: the command's output and its stderr.
fn rig_boxes_with_the_demo_skeleton(
    work: &Path,
    name: &str,
    boxes: &[(DVec3, DVec3)],
) -> (std::process::Output, String) {
    let _ = std::fs::remove_dir_all(work);
    DemoCharacter::build().unwrap().export(work).unwrap();
    let mesh = work.join(name);
    std::fs::write(&mesh, boxes_obj(boxes)).unwrap();
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
        .arg("rig")
        .arg("--mesh")
        .arg(&mesh)
        .arg("--asf")
        .arg(work.join("demo.asf"))
        .arg("--out")
        .arg(work.join("rig"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    (output, stderr)
}

/// A torso with a head floating 7 cm above it: one character of two pieces (their boxes,
/// grown by 2 % of the diagonal, touch), whose inside no path of medial spheres crosses, and
/// no bridge either (the gap is 4 % of the height, over the 2 % a bridge may run outside).
/// The search cannot place a skeleton in it, and the error says why: two parts, the head's
/// above the torso's, rather than only "no embedding".
#[test]
fn a_body_cut_into_parts_by_a_gap_is_refused_naming_the_parts() {
    let work = std::env::temp_dir().join(format!("rig_fit_parts_{}", std::process::id()));
    let torso = (DVec3::new(-0.2, 0.0, -0.15), DVec3::new(0.4, 1.4, 0.3));
    let head = (DVec3::new(-0.15, 1.47, -0.15), DVec3::new(0.3, 0.3, 0.3));
    let (output, stderr) = rig_boxes_with_the_demo_skeleton(&work, "parts.obj", &[torso, head]);
    assert!(!output.status.success(), "{stderr}");
    assert!(stderr.contains("parts.obj"), "{stderr}");
    assert!(
        stderr.contains("the mesh's inside falls into 2 parts"),
        "{stderr}"
    );
    assert!(stderr.contains("join the pieces"), "{stderr}");
    // The parts' boxes (every `A..B` of the message, x, y and z per part), largest (the torso)
    // first, each inside its own box of the mesh.
    let ranges: Vec<(f64, f64)> = stderr
        .split([' ', ',', ';', ')'])
        .filter_map(|w| w.split_once(".."))
        .filter_map(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)))
        .collect();
    assert_eq!(ranges.len(), 6, "{stderr}");
    for (part, (lo, size)) in ranges.chunks(3).zip([torso, head]) {
        let hi = lo + size;
        for (axis, &(from, to)) in part.iter().enumerate() {
            assert!(from >= lo[axis] - 1e-3 && to <= hi[axis] + 1e-3, "{stderr}");
        }
    }
    assert!(!work.join("rig/skeleton.out").exists());
    std::fs::remove_dir_all(&work).ok();
}

#[test]
fn a_mesh_too_thin_for_the_skeleton_fails_with_a_message_and_a_nonzero_exit() {
    let dir = require_shared_data!(
        "a_mesh_too_thin_for_the_skeleton_fails_with_a_message_and_a_nonzero_exit"
    );
    let work = std::env::temp_dir().join(format!("rig_fit_thin_{}", std::process::id()));
    std::fs::create_dir_all(&work).unwrap();
    // A pole: 2 high, 0.05 across. Its medial axis is one line, no place for legs and arms.
    let mesh = work.join("pole.obj");
    std::fs::write(&mesh, box_obj(DVec3::new(0.05, 2.0, 0.05))).unwrap();
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
        .arg("rig")
        .arg("--mesh")
        .arg(&mesh)
        .arg("--asf")
        .arg(dir.join("mocap/02.asf"))
        .arg("--out")
        .arg(&work)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{stderr}");
    assert!(
        stderr.contains("no embedding places joint") || stderr.contains("too thin"),
        "{stderr}"
    );
    assert!(!work.join("skeleton.out").exists());
    std::fs::remove_dir_all(&work).ok();
}

/// A robot of six boxes, each a closed piece 1 cm from the next (torso, head, two legs, two
/// arms in a T-pose): the medial spheres of one box never meet another's, so the graph falls
/// into six parts, and the bridges across the gaps (1 cm, 0.6 % of the height) join them. The
/// demo's skeleton then fits: each key joint lies in the box of its part, by the boxes' own
/// coordinates, left on +x; and fit_report.json names the parts and the bridges.
#[test]
fn a_robot_of_boxes_a_centimetre_apart_fits_across_the_gaps() {
    let work = std::env::temp_dir().join(format!("rig_fit_boxbot_{}", std::process::id()));
    let corners = |lo: [f64; 3], hi: [f64; 3]| (DVec3::from(lo), DVec3::from(hi) - DVec3::from(lo));
    let torso = corners([-0.2, 0.8, -0.12], [0.2, 1.45, 0.12]);
    let head = corners([-0.15, 1.46, -0.15], [0.15, 1.76, 0.15]);
    let left_leg = corners([0.04, 0.0, -0.07], [0.17, 0.79, 0.07]);
    let right_leg = corners([-0.17, 0.0, -0.07], [-0.04, 0.79, 0.07]);
    let left_arm = corners([0.21, 1.3, -0.05], [0.85, 1.4, 0.05]);
    let right_arm = corners([-0.85, 1.3, -0.05], [-0.21, 1.4, 0.05]);
    let boxes = [torso, head, left_leg, right_leg, left_arm, right_arm];
    let (output, stderr) = rig_boxes_with_the_demo_skeleton(&work, "boxbot.obj", &boxes);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("fell into 6 parts") && stderr.contains("5 bridges"),
        "{stderr}"
    );
    let rig = FittedSkeleton::load(&work.join("rig/skeleton.out")).unwrap();
    let map = JointMap::load(&work.join("rig/joint_names.txt")).unwrap();
    let at = |bone: &str| {
        let entry = map.entries.iter().find(|e| e.bone_name == bone).unwrap();
        rig.joints[entry.joint].position
    };
    let inside = |p: DVec3, (lo, size): (DVec3, DVec3)| {
        (p - lo).cmpge(DVec3::ZERO).all() && (lo + size - p).cmpge(DVec3::ZERO).all()
    };
    for (bone, part) in [
        ("lfemur", left_leg),
        ("rfemur", right_leg),
        ("ltibia", left_leg),
        ("rtibia", right_leg),
        ("lradius", left_arm),
        ("rradius", right_arm),
        ("lhumerus", left_arm),
        ("rhumerus", right_arm),
        ("thorax", torso),
        ("head", head),
    ] {
        assert!(
            inside(at(bone), part),
            "{bone} at {} outside its box",
            at(bone)
        );
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.join("rig/fit_report.json")).unwrap())
            .unwrap();
    assert_eq!(report["bridges"]["parts"], 6, "{report}");
    assert_eq!(report["bridges"]["ends"].as_array().unwrap().len(), 5);
    std::fs::remove_dir_all(&work).ok();
}

#[test]
fn the_rig_command_writes_files_that_pinocchios_readers_take() {
    let dir = require_shared_data!("the_rig_command_writes_files_that_pinocchios_readers_take");
    let work = std::env::temp_dir().join(format!("rig_fit_cli_{}", std::process::id()));
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
        .arg("rig")
        .arg("--mesh")
        .arg(dir.join("mesh/sveta.obj"))
        .arg("--asf")
        .arg(dir.join("mocap/02.asf"))
        .arg("--out")
        .arg(&work)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    for stage in [
        "distance field",
        "embedding search",
        "refinement",
        "bone heat weights",
    ] {
        assert!(
            stderr.contains(stage),
            "no progress line for {stage}: {stderr}"
        );
    }
    let rig = FittedSkeleton::load(&work.join("skeleton.out")).unwrap();
    assert_eq!(rig.joints.len(), 31);
    let map = JointMap::load(&work.join("joint_names.txt")).unwrap();
    assert_eq!(map.entries.len(), 31);
    let obj = ObjMesh::load(&dir.join("mesh/sveta.obj")).unwrap();
    let weights =
        marionette::formats::Attachment::load(&work.join("attachment.out"), rig.joints.len())
            .unwrap();
    weights.check_against(&obj).unwrap();
    std::fs::remove_dir_all(&work).ok();
}

/// Issue 14's cartoon case (docs/rigging.md, "Cartoon protrusions"): the big-ears variant is
/// the A-pose body with ears longer than half an arm, level, exactly along the T-pose arms'
/// rest direction, while the real arms hang 40° below it. The ears' tips are on offer to the
/// finger tips (ends of limb-like runs), and the embedding that takes them costs more than the
/// one the search returns, which puts the finger tips in the hands.
#[test]
fn big_ears_offer_a_worse_pair_of_arms_than_the_arms() {
    use marionette::demo::body_plan::METRES_PER_ASF_UNIT;
    use marionette::demo::variants::{EAR_LENGTH, EAR_ROOT, variant};
    use marionette::fit::discretize::{DiscretizeOptions, discretize};
    use marionette::fit::graph::SphereGraph;
    use marionette::fit::reduce::ReducedSkeleton;
    use marionette::fit::search::{Search, SearchOptions};
    use marionette::fit::skeleton::FitSkeleton;

    let ears = variant("big-ears").unwrap();
    let mesh = FitMesh::new(&ears.mesh.positions, &ears.mesh.triangles).unwrap();
    let geometry = discretize(&mesh, &DiscretizeOptions::default()).unwrap();
    let skeleton = Skeleton::from_asf(&ears.asf).unwrap();
    let dropped = drop_subtrees(&skeleton, &default_drops(&skeleton)).unwrap();
    let unit_height = mesh.mesh_height() * mesh.normalisation.scale;
    let fit_skeleton = FitSkeleton::from_asf(&skeleton, &dropped, unit_height).unwrap();
    let reduced = ReducedSkeleton::new(&fit_skeleton);
    let graph = SphereGraph::new(&geometry.medial);
    let search = Search::new(&graph, &fit_skeleton, &reduced, SearchOptions::default());
    let found = search.run().unwrap();

    let nearest = |p: DVec3| {
        (0..graph.len())
            .min_by(|&a, &b| {
                graph
                    .centre(a)
                    .distance(p)
                    .total_cmp(&graph.centre(b).distance(p))
            })
            .unwrap()
    };
    let reduced_of = |name: &str| {
        reduced
            .joints
            .iter()
            .position(|j| fit_skeleton.names[j.joint] == name)
            .unwrap()
    };
    let true_joint = |name: &str| {
        let k = ears
            .rest
            .joint_map
            .entries
            .iter()
            .position(|e| e.bone_name == name);
        mesh.normalisation
            .to_unit(ears.rest.joints[k.unwrap()].position)
    };
    let mut wrong = found.vertices.clone();
    for (side, mirror) in [("l", 1.0), ("r", -1.0)] {
        let tip = EAR_ROOT + DVec3::X * EAR_LENGTH;
        let tip = DVec3::new(mirror * tip.x, tip.y, tip.z) / METRES_PER_ASF_UNIT;
        let ear = nearest(mesh.normalisation.to_unit(tip));
        let fingers = reduced_of(&format!("{side}fingers"));
        assert!(
            search.candidates(fingers).contains(&ear),
            "the {side} ear's tip is a candidate for the {side} finger tips"
        );
        wrong[fingers] = ear;
        let parent = reduced.joints[fingers].parent.unwrap();
        eprintln!(
            "big ears: {side} finger tips at the ear: local cost {:?}, at the hand {:?}",
            search.local_cost(fingers, ear, found.vertices[parent]),
            search.local_cost(fingers, found.vertices[fingers], found.vertices[parent])
        );
        // The search's finger tips are in the hand: nearer the true finger tips than the
        // hand's length (fingers to wrist at rest).
        let hand =
            true_joint(&format!("{side}fingers")).distance(true_joint(&format!("{side}wrist")));
        let gap = graph
            .centre(found.vertices[fingers])
            .distance(true_joint(&format!("{side}fingers")));
        assert!(gap < hand, "{side} finger tips {gap} from the truth");
    }
    match search.total_cost(&wrong) {
        None => eprintln!("big ears: the ears-for-arms embedding is rejected"),
        Some(cost) => {
            eprintln!(
                "big ears: ears for arms cost {cost:.4}, the arms {:.4}",
                found.cost
            );
            assert!(cost > found.cost);
        }
    }
}

/// `marionette rig --debug-picture` writes a PNG of the asked size with the spheres (blue),
/// the graph (orange) and the skeleton (red) drawn over the mesh.
#[test]
fn the_debug_picture_is_a_png_with_spheres_graph_and_skeleton() {
    let work = std::env::temp_dir().join(format!("rig_fit_picture_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    DemoCharacter::build().unwrap().export(&work).unwrap();
    let picture = work.join("fit.png");
    let rig = |size: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_marionette"))
            .arg("rig")
            .arg("--mesh")
            .arg(work.join("demo.obj"))
            .arg("--asf")
            .arg(work.join("demo.asf"))
            .arg("--out")
            .arg(work.join("rig"))
            .arg("--debug-picture")
            .arg(&picture)
            .args(["--debug-picture-size", size])
            .output()
            .unwrap()
    };
    let output = rig("300");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let image = image::open(&picture).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), (300, 300));
    // The colours docs/rigging.md names: sphere blue, graph orange, bone red.
    for (what, colour) in [
        ("spheres", [68, 119, 170]),
        ("graph", [238, 119, 51]),
        ("bones", [170, 20, 60]),
    ] {
        assert!(
            image.pixels().any(|p| p.0 == colour),
            "no {what} pixel in the picture"
        );
    }
    // A size the picture cannot have is refused before the fit.
    let small = rig("4");
    assert!(!small.status.success());
    assert!(String::from_utf8_lossy(&small.stderr).contains("--debug-picture-size"));
    std::fs::remove_dir_all(&work).ok();
}

/// docs/rigging.md's picture of the cartoon case, drawn and checked (a PNG of its size with
/// spheres, graph, bones and joints); `MARIONETTE_BLESS=1 cargo test --release --test rig_fit
/// -- --exact draw_the_big_ears_picture` writes it into docs/.
#[test]
fn draw_the_big_ears_picture() {
    let ears = marionette::demo::variants::variant("big-ears").unwrap();
    let mesh = FitMesh::new(&ears.mesh.positions, &ears.mesh.triangles).unwrap();
    let skeleton = Skeleton::from_asf(&ears.asf).unwrap();
    let fitted = fit_asf(&mesh, &ears.asf, &default_drops(&skeleton)).unwrap();
    let picture = marionette::fit::picture::front_view(
        &ears.mesh.positions,
        &ears.mesh.triangles,
        &fitted,
        512,
    );
    let path = common::fit::docs_picture_path("rigging_big_ears.png");
    marionette::render::output::write_png(&path, &picture).unwrap();
    common::fit::assert_front_view_png(&path, 512);
    eprintln!(
        "big ears: {} spheres, {} joints drawn to {}",
        fitted.medial.spheres.len(),
        fitted.joints.len(),
        path.display()
    );
}
