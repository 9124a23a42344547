//! Production meshes through `rig` and `render` (issue 22, docs/rigging.md "Several pieces and
//! open meshes"): a character of several closed pieces and one with an open neck seam are
//! rigged by `render` itself and drawn under validation; the shared multi-piece characters
//! load and fit.

mod common;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

use marionette::demo::DemoCharacter;
use marionette::demo::variants::variant;
use marionette::fit::FitError;
use marionette::fit::FitMesh;
use marionette::fit::embed::{FitOptions, RigFiles, SkeletonSource, fit_skeleton, rig_files};
use marionette::fit::orient::{Axis, Up};
use marionette::formats::{Asf, ObjMesh, write_obj};
use marionette::rig::Skeleton;

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("rig_pieces")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Renders variant `name` with the demo walk, no `--rig`/`--weights`, under validation.
fn render_variant(name: &str) -> String {
    let out = scratch(name);
    let v = variant(name).unwrap();
    let demo = DemoCharacter::build().unwrap();
    let mesh = out.join(format!("{name}.obj"));
    std::fs::write(&mesh, write_obj(&v.mesh.positions, &v.mesh.triangles)).unwrap();
    std::fs::write(out.join("demo.asf"), &v.asf_text).unwrap();
    std::fs::write(out.join("demo.amc"), &demo.amc_text).unwrap();
    let frames = out.join("frames");
    let mut args: Vec<OsString> = ["render", "--validate", "--quiet", "--size", "128x128"]
        .map(OsString::from)
        .to_vec();
    args.extend([
        "--mesh".into(),
        mesh.into(),
        "--asf".into(),
        out.join("demo.asf").into(),
        "--amc".into(),
        out.join("demo.amc").into(),
        "--frames".into(),
        "1..17".into(),
        "--out".into(),
        frames.clone().into(),
    ]);
    let output = Command::new(env!("CARGO_BIN_EXE_marionette"))
        .args(&args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).to_string();
    assert!(output.status.success(), "{name}: {stderr}");
    let count = std::fs::read_dir(&frames)
        .unwrap()
        .filter(|e| {
            let e = e.as_ref().unwrap();
            e.file_name().to_string_lossy().starts_with("frame_")
        })
        .count();
    // 16 capture frames at 120 fps make 4 at 30 fps.
    assert_eq!(count, 4, "{name}");
    stderr
}

#[test]
fn a_body_with_separate_eyes_and_teeth_renders_rigged_under_validation() {
    let stderr = render_variant("eyes-teeth");
    assert!(stderr.contains("rig: fitted 31 joints"), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
}

#[test]
fn a_body_with_an_open_neck_seam_renders_rigged_under_validation() {
    let stderr = render_variant("open-neck");
    assert!(stderr.contains("rig: fitted 31 joints"), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
}

/// The shared characters of several pieces with small holes load (before issue 22: "the mesh
/// is open") and fit: the alien directly, the robot's 63 pieces once bridges join the parts its
/// inside falls into (thin upper arms, a gap under the head; docs/rigging.md, "Several pieces
/// and open meshes"). Both characters' accuracy is tests/rig_report.rs's to hold.
#[test]
fn the_shared_multi_piece_characters_load_and_fit() {
    let data = require_shared_data!();
    let asf = Asf::load(&data.join("mocap/02.asf")).unwrap();
    let skeleton = Skeleton::from_asf(&asf).unwrap();
    let dropped = vec![false; skeleton.len()];
    for name in ["alien", "robotexpressive"] {
        let obj = ObjMesh::load(&data.join(format!("mesh/{name}.obj"))).unwrap();
        let mesh = FitMesh::from_obj(&obj).unwrap_or_else(|e| panic!("{name}: {e}"));
        let f = mesh.figures;
        eprintln!(
            "{name}: {} pieces ({} open, {} turned outward), {} boundary edges, boundary {:.3} of \
             the height, {} inner triangles",
            f.pieces,
            f.open_pieces,
            f.reversed_pieces,
            f.boundary_edges,
            f.boundary_length,
            f.inner_triangles
        );
        assert!(f.pieces > 1 && f.boundary_edges > 0, "{name}");
        let source = SkeletonSource::Asf {
            skeleton: &skeleton,
            dropped: &dropped,
        };
        match fit_skeleton(&mesh, source, &FitOptions::default(), &mut |_, _| {}) {
            Ok(fit) => {
                eprintln!("{name}: fitted {} joints", fit.joints.len());
                assert_eq!(fit.joints.len(), 31, "{name}");
                if name == "robotexpressive" {
                    let bridges = fit.report.bridges.as_ref().expect("the robot's bridges");
                    assert!(bridges.parts >= 5, "{name}: {bridges:?}");
                }
            }
            Err(e) => panic!("{name}: {e}"),
        }
    }
}

/// `obj` turned to stand along +Z, as a Z-up export would have it.
fn z_up(obj: ObjMesh) -> ObjMesh {
    moved(obj, |p| Up::Z.from_y_up(p))
}

/// `obj` with every position moved by `f`.
fn moved(mut obj: ObjMesh, f: impl Fn(glam::DVec3) -> glam::DVec3) -> ObjMesh {
    for p in &mut obj.positions {
        *p = f(*p);
    }
    obj
}

/// `obj` rigged with CMU subject 02's skeleton at the default options.
fn rigged(data: &Path, obj: &ObjMesh) -> RigFiles {
    rigged_standing(data, obj, Up::Y)
}

/// [`rigged`], the mesh standing as `up` says (`rig --up --front`).
fn rigged_standing(data: &Path, obj: &ObjMesh, up: Up) -> RigFiles {
    let (skeleton, dropped) = cmu02(data);
    let source = SkeletonSource::Asf {
        skeleton: &skeleton,
        dropped: &dropped,
    };
    let options = FitOptions {
        up,
        ..FitOptions::default()
    };
    rig_files(obj, source, &options, &mut |_, _| {}).unwrap()
}

/// attachment.out's rows, one per vertex.
fn weight_rows(attachment: &str) -> Vec<Vec<f64>> {
    attachment
        .lines()
        .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
        .collect()
}

/// The column of a row's largest weight (column i: the bone ending at joint i + 1).
fn heaviest(row: &[f64]) -> Option<usize> {
    (0..row.len()).max_by(|&a, &b| row[a].total_cmp(&row[b]))
}

/// CMU subject 02's skeleton, nothing dropped.
fn cmu02(data: &Path) -> (Skeleton, Vec<bool>) {
    let asf = Asf::load(&data.join("mocap/02.asf")).unwrap();
    let skeleton = Skeleton::from_asf(&asf).unwrap();
    let dropped = vec![false; skeleton.len()];
    (skeleton, dropped)
}

/// sveta turned Z-up is refused with the axis and the flag that fixes it, and fits with it.
#[test]
fn a_z_up_sveta_names_its_axis_and_fits_with_up_z() {
    let data = require_shared_data!();
    let obj = z_up(ObjMesh::load(&data.join("mesh/sveta.obj")).unwrap());
    let (skeleton, dropped) = cmu02(&data);
    let source = SkeletonSource::Asf {
        skeleton: &skeleton,
        dropped: &dropped,
    };
    let e = rig_files(&obj, source, &FitOptions::default(), &mut |_, _| {}).unwrap_err();
    let message = e.to_string();
    eprintln!("{message}");
    assert!(matches!(e, FitError::LyingDown { axis: "z", .. }), "{e:?}");
    assert!(message.contains("--up z"), "{message}");
    let options = FitOptions {
        up: Up::Z,
        ..FitOptions::default()
    };
    let files = rig_files(&obj, source, &options, &mut |_, _| {}).unwrap();
    // The head joint (highest in the fit's frame) is highest along +Z in the mesh's frame.
    let top = files
        .fit
        .joints
        .iter()
        .map(|j| j.position.z)
        .fold(f64::MIN, f64::max);
    let head = &files.fit.joints[files.fit.names.iter().position(|n| n == "head").unwrap()];
    assert!((head.position.z - top).abs() < 1e-9 || head.position.z > 0.8 * top);
    assert_eq!(files.fit.joints.len(), 31);
}

/// The shared robot, whose inside the bridges join, fitted standing and turned Z-up with
/// `--up z`: the two fits are the same (the turn is exact), and the report's bridge ends are
/// the standing fit's, turned into the mesh's own coordinates like the joints.
#[test]
fn the_reports_points_follow_the_mesh_turned_by_up() {
    let data = require_shared_data!();
    let standing = ObjMesh::load(&data.join("mesh/robotexpressive.obj")).unwrap();
    let lying = z_up(standing.clone());
    let (a, b) = (
        rigged(&data, &standing).fit,
        rigged_standing(&data, &lying, Up::Z).fit,
    );
    let ends = |f: &marionette::fit::embed::Fit| f.report.bridges.clone().expect("bridged").ends;
    let (a_ends, b_ends) = (ends(&a), ends(&b));
    assert!(!a_ends.is_empty());
    assert_eq!(a_ends.len(), b_ends.len());
    for ((p, q), (r, s)) in a_ends.iter().zip(&b_ends) {
        assert!((Up::Z.from_y_up(*p) - *r).length() < 1e-9, "{p} {r}");
        assert!((Up::Z.from_y_up(*q) - *s).length() < 1e-9, "{q} {s}");
    }
    for (j, k) in a.joints.iter().zip(&b.joints) {
        assert!((Up::Z.from_y_up(j.position) - k.position).length() < 1e-9);
    }
}

/// sveta turned about the vertical to face -Z, or +X, fits with its toes in its own toes,
/// which the adaptation would turn round under a body facing back: the verdict fails on
/// `feet_forward`, naming where the mesh faces, the skeleton's +Z and the `--front` that
/// turns it; with that flag each fits as sveta standing does, turned to the last bit. sveta as
/// she stands (facing +Z, Pinocchio's convention) passes it.
#[test]
fn a_mesh_facing_away_from_the_skeleton_fails_feet_forward() {
    let data = require_shared_data!();
    let standing = ObjMesh::load(&data.join("mesh/sveta.obj")).unwrap();
    let fit = |obj: &ObjMesh, up: Up| rigged_standing(&data, obj, up);
    let facing = |obj: &ObjMesh| {
        let report = fit(obj, Up::Y).fit.report;
        let check = report
            .checks
            .iter()
            .find(|c| c.name == "feet_forward")
            .cloned()
            .unwrap();
        (report.passed(), check)
    };
    let (passed, check) = facing(&standing);
    assert!(passed && check.passed && check.value < 30.0, "{check:?}");
    // Half a turn about +Y: facing -Z.
    let back = moved(standing.clone(), |p| glam::DVec3::new(-p.x, p.y, -p.z));
    // A quarter turn about +Y takes +Z to +X: facing +X.
    let side = moved(standing.clone(), |p| glam::DVec3::new(p.z, p.y, -p.x));
    let own = fit(&standing, Up::Y).fit.joints;
    for (obj, faces, front) in [(back, "-z", Axis::NegZ), (side, "+x", Axis::X)] {
        let (passed, check) = facing(&obj);
        let up = Up::Y.facing(front).unwrap();
        assert!(
            check.detail.contains(&format!("pass `--front {front}`")),
            "{}",
            check.detail
        );
        let turned = fit(&obj, up);
        assert!(turned.fit.report.passed());
        for (j, k) in own.iter().zip(&turned.fit.joints) {
            assert_eq!(up.from_y_up(j.position), k.position);
        }
        eprintln!("{}", check.detail);
        assert!(!passed && !check.passed && check.value > 60.0, "{check:?}");
        assert!(
            check.detail.contains(&format!(
                "the mesh seems to face {faces} where the skeleton faces +z"
            )),
            "{}",
            check.detail
        );
    }
    // The same side-facing sveta written Z-up: the message names the file's axes (Z-up's
    // front is -Y) and both flags.
    let side_z_up = z_up(moved(standing, |p| glam::DVec3::new(p.z, p.y, -p.x)));
    let report = fit(&side_z_up, Up::Z).fit.report;
    let check = report
        .checks
        .iter()
        .find(|c| c.name == "feet_forward")
        .unwrap();
    assert!(!check.passed);
    assert!(
        check
            .detail
            .contains("the mesh seems to face +x where the skeleton faces -y")
            && check.detail.contains("pass `--up z --front x`"),
        "{}",
        check.detail
    );
}

/// sveta with six hair cards (open quads, no volume) standing 10 cm above her head: the cards
/// bound nothing and are left out of the fit, which is sveta's own to the last bit, with a
/// good verdict, also when they are double-sided; their vertices are weighted, mostly to the
/// head and neck.
#[test]
fn hair_cards_are_left_out_of_the_fit_and_weighted() {
    let data = require_shared_data!();
    let sveta = ObjMesh::load(&data.join("mesh/sveta.obj")).unwrap();
    let mut hair = sveta.clone();
    let first = hair.positions.len() as u32;
    for k in 0..6 {
        let a = std::f64::consts::TAU * f64::from(k) / 6.0;
        let (c, d) = (
            glam::DVec3::new(0.012 + 0.09 * a.cos(), 0.0, 0.09 * a.sin()),
            glam::DVec3::new(-0.04 * a.sin(), 0.0, 0.04 * a.cos()),
        );
        for (side, y) in [(-1.0, 0.95), (1.0, 0.95), (1.0, 0.70), (-1.0, 0.70)] {
            hair.positions.push(c + side * d + glam::DVec3::Y * y);
        }
        let b = first + 4 * k;
        hair.triangles
            .extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
    }
    hair.referenced = (0..hair.positions.len() as u32).collect();
    let (alone, with) = (rigged(&data, &sveta), rigged(&data, &hair));
    assert!(
        with.fit.report.passed(),
        "{}",
        with.fit.report.verdict_line()
    );
    assert_eq!((with.fit.report.sheets, alone.fit.report.sheets), (6, 0));
    assert_eq!(with.fit.joints, alone.fit.joints);
    // The cards exported double-sided, each side with its own vertices (a back wound the
    // other way): joined, each face counts once, and the fit is the same.
    let mut double = hair.clone();
    let cards = first as usize..hair.positions.len();
    let back = double.positions.len() as u32 - first;
    double.positions.extend_from_within(cards);
    let fronts = double.triangles[sveta.triangles.len()..].to_vec();
    double.triangles.extend(
        fronts
            .iter()
            .map(|t| [t[0] + back, t[2] + back, t[1] + back]),
    );
    double.referenced = (0..double.positions.len() as u32).collect();
    let doubled = rigged(&data, &double);
    let report = &doubled.fit.report;
    assert_eq!(
        (
            report.sheets,
            report.mesh.welded,
            report.mesh.repeated_faces
        ),
        (6, 24, 12)
    );
    assert_eq!(doubled.fit.joints, alone.fit.joints);
    assert_eq!(doubled.attachment.lines().count(), double.positions.len());
    // One weight row per vertex: the cards' rows sum to 1, their largest weight on a bone of
    // the neck or head.
    let rows = weight_rows(&with.attachment);
    assert_eq!(rows.len(), hair.positions.len());
    let names = &with.fit.names;
    for row in &rows[first as usize..] {
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-3, "{row:?}");
        let top = heaviest(row).unwrap();
        // Column i is the bone ending at joint i + 1.
        let bone = &names[top + 1];
        assert!(
            ["lowerneck", "upperneck", "head"].contains(&bone.as_str()),
            "{bone}"
        );
    }
}

/// Vertices per ring of [`append_tube`].
const AROUND: u32 = 48;

/// Appends an open tube about the vertical through `(x, z)` to `obj`: `rings` + 1 rings of
/// [`AROUND`] vertices, ring `t` (0 to 1) at the height and radius `at(t)`, `depth` times as
/// deep (z) as wide. Returns a vertex index by ring and place round it.
fn append_tube<F: Fn(f64) -> (f64, f64)>(
    obj: &mut ObjMesh,
    (x, z): (f64, f64),
    depth: f64,
    rings: u32,
    at: F,
) -> impl Fn(u32, u32) -> u32 + use<F> {
    let first = obj.positions.len() as u32;
    for i in 0..=rings {
        let (y, r) = at(f64::from(i) / f64::from(rings));
        for j in 0..AROUND {
            let a = std::f64::consts::TAU * f64::from(j) / f64::from(AROUND);
            obj.positions.push(glam::DVec3::new(
                x + r * a.cos(),
                y,
                z + depth * r * a.sin(),
            ));
        }
    }
    let index = move |i: u32, j: u32| first + i * AROUND + j % AROUND;
    for i in 0..rings {
        for j in 0..AROUND {
            obj.triangles.extend([
                [index(i, j), index(i, j + 1), index(i + 1, j + 1)],
                [index(i, j), index(i + 1, j + 1), index(i + 1, j)],
            ]);
        }
    }
    obj.referenced = (0..obj.positions.len() as u32).collect();
    index
}

/// sveta in an open tube dress from her waist to mid-thigh (single-sided, rims not closed):
/// her body passes through it, so it is a garment, left out of the fit, which is hers to the
/// last bit with a good verdict. Read through, it filled the space about her legs and the fit
/// failed `mirror_pairs` with a hip in the dress's wall (docs/rigging.md). Its vertices are
/// weighted, from the pelvis and the thighs.
#[test]
fn a_dress_is_left_out_of_the_fit_and_weighted_from_the_thighs() {
    let data = require_shared_data!();
    let sveta = ObjMesh::load(&data.join("mesh/sveta.obj")).unwrap();
    let mut dressed = sveta.clone();
    let first = dressed.positions.len() as u32;
    let _ = append_tube(&mut dressed, (0.0123, 0.015), 0.75, 12, |t| {
        (0.02 - 0.47 * t, 0.19 + 0.11 * t)
    });
    let (alone, with) = (rigged(&data, &sveta), rigged(&data, &dressed));
    let report = &with.fit.report;
    assert!(report.passed(), "{}", report.verdict_line());
    assert_eq!((report.sheets, report.mesh.garment_pieces), (1, 1));
    assert_eq!(with.fit.joints, alone.fit.joints);
    // A hat (an open cup over her head) is no garment: her head enters it and does not come
    // out; the fit is into the union, as with a closed hat.
    let mut hatted = sveta.clone();
    let ring = append_tube(&mut hatted, (0.0123, 0.02), 1.0, 8, |t| {
        (0.72 + 0.26 * t, 0.13)
    });
    let top = hatted.positions.len() as u32;
    hatted.positions.push(glam::DVec3::new(0.0123, 0.98, 0.02));
    hatted
        .triangles
        .extend((0..AROUND).map(|j| [top, ring(8, j), ring(8, j + 1)]));
    hatted.referenced = (0..hatted.positions.len() as u32).collect();
    let hat = rigged(&data, &hatted).fit.report;
    assert_eq!(
        (hat.sheets, hat.mesh.garment_pieces, hat.mesh.pieces),
        (0, 0, 2)
    );
    let rows = weight_rows(&with.attachment);
    assert_eq!(rows.len(), dressed.positions.len());
    let names = &with.fit.names;
    for row in &rows[first as usize..] {
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-3, "{row:?}");
        // Column i is the bone ending at joint i + 1.
        let bone = &names[heaviest(row).unwrap() + 1];
        assert!(
            ["lhipjoint", "rhipjoint", "lfemur", "rfemur"].contains(&bone.as_str()),
            "{bone}"
        );
    }
}

/// sveta written as a triangle soup (each face its own three vertices, as STL-derived and
/// seam-split exports give): without joining it would be 14 406 open patches enclosing
/// nothing. Joined (`mesh::weld`), it fits as sveta does, within 1 % of the height (the
/// welded mesh is hers with its vertices in face order), and bone heat on the soup gives
/// every one of its vertices sveta's own row at that place, for the same joints.
#[test]
fn a_triangle_soup_fits_and_weights_as_the_welded_mesh() {
    let data = require_shared_data!();
    let sveta = ObjMesh::load(&data.join("mesh/sveta.obj")).unwrap();
    let mut soup = sveta.clone();
    soup.positions = sveta
        .triangles
        .iter()
        .flatten()
        .map(|&v| sveta.positions[v as usize])
        .collect();
    soup.triangles = (0..sveta.triangles.len() as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    soup.referenced = (0..soup.positions.len() as u32).collect();
    let (welded, alone) = (rigged(&data, &soup), rigged(&data, &sveta));
    let report = &welded.fit.report;
    assert!(report.passed(), "{}", report.verdict_line());
    assert_eq!(
        report.mesh.welded,
        soup.positions.len() - sveta.positions.len()
    );
    assert_eq!(report.sheets, 0);
    let height = 1.83;
    for (a, b) in welded.fit.joints.iter().zip(&alone.fit.joints) {
        assert!(
            a.position.distance(b.position) < 0.01 * height,
            "{a:?} {b:?}"
        );
    }
    let joints: Vec<glam::DVec3> = alone.fit.joints.iter().map(|j| j.position).collect();
    let parents: Vec<Option<usize>> = alone.fit.joints.iter().map(|j| j.parent).collect();
    let heat = |obj: &ObjMesh| {
        let options = marionette::skin::heat::HeatOptions::default();
        marionette::skin::heat::bone_heat_weights(
            &obj.positions,
            &obj.triangles,
            &joints,
            &parents,
            &options,
        )
        .unwrap()
    };
    let (from_soup, own) = (heat(&soup), heat(&sveta));
    assert_eq!(from_soup.rows.len(), soup.positions.len());
    assert!(
        from_soup
            .warnings
            .iter()
            .any(|w| w.to_string().contains("lie exactly where another does"))
    );
    for (r, &v) in from_soup.rows.iter().enumerate() {
        let corner = sveta.triangles[v as usize / 3][v as usize % 3];
        let row = own.rows.binary_search(&corner).unwrap();
        assert_eq!(from_soup.row(r), own.row(row), "soup vertex {v}");
    }
}

/// sveta with every 1000th face wound the wrong way (15 faces, as a careless export leaves
/// them; "recalculate normals" in a modeller fixes them) fits and weights to the last bit as
/// she does: each is turned round to agree with its piece, and the report counts them.
#[test]
fn faces_wound_against_their_neighbours_are_turned_round() {
    let data = require_shared_data!();
    let sveta = ObjMesh::load(&data.join("mesh/sveta.obj")).unwrap();
    let mut flipped = sveta.clone();
    for t in flipped.triangles.iter_mut().step_by(1000) {
        t.swap(1, 2);
    }
    let count = sveta.triangles.len().div_ceil(1000);
    let (own, turned) = (rigged(&data, &sveta), rigged(&data, &flipped));
    assert_eq!(turned.fit.report.mesh.rewound, count);
    assert_eq!(own.fit.report.mesh.rewound, 0);
    assert_eq!(turned.fit.joints, own.fit.joints);
    assert_eq!(turned.attachment, own.attachment);
}

/// sveta with a fin, a third triangle on one of her edges (as a collar or skirt sewn onto a
/// body puts on a whole edge loop), fits to the last bit as she does, with a good verdict and
/// the edge counted in the report, and every vertex is weighted.
#[test]
fn an_edge_of_three_triangles_is_accepted() {
    let data = require_shared_data!();
    let sveta = ObjMesh::load(&data.join("mesh/sveta.obj")).unwrap();
    let mut finned = sveta.clone();
    let [a, b, _] = sveta.triangles[100];
    let tip = sveta.positions[a as usize] + glam::DVec3::new(0.02, 0.0, 0.02);
    finned.positions.push(tip);
    finned
        .triangles
        .push([b, a, finned.positions.len() as u32 - 1]);
    finned.referenced = (0..finned.positions.len() as u32).collect();
    let (own, with) = (rigged(&data, &sveta), rigged(&data, &finned));
    assert_eq!(with.fit.report.mesh.non_manifold_edges, 1);
    assert!(
        with.fit.report.passed(),
        "{}",
        with.fit.report.verdict_line()
    );
    assert_eq!(with.fit.joints, own.fit.joints);
    // Every vertex weighted; the fin's tip (open, it is weighted with visibility seeing
    // through the fin's free edges) goes with the bone its base is on.
    let rows = weight_rows(&with.attachment);
    assert_eq!(rows.len(), finned.positions.len());
    for row in &rows {
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-3);
    }
    assert_eq!(heaviest(&rows[rows.len() - 1]), heaviest(&rows[a as usize]));
}
