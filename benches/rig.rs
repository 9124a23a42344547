//! Benchmark: `marionette rig` stage by stage, on sveta (with 02.asf, all 31 joints) and on the
//! demo character.
//!
//! `cargo bench --bench rig`. Each figure is the median over repeated runs in milliseconds, with
//! the minimum beside it; the stages are those `fit::embed::rig_files` reports. sveta is read
//! from `../shared/data` and skipped, with a message, when it is absent.

use std::path::{Path, PathBuf};
use std::time::Duration;

use marionette::demo::DemoCharacter;
use marionette::fit::embed::{FitOptions, FitTimings, SkeletonSource, rig_files};
use marionette::formats::{Asf, ObjMesh};
use marionette::rig::Skeleton;
use marionette::rig::export::drop_subtrees;

const REPEATS: usize = 5;

/// Median and minimum of each stage over `REPEATS` runs.
fn bench(name: &str, obj: &ObjMesh, asf: &Asf) {
    let skeleton = Skeleton::from_asf(asf).expect("the skeleton");
    let dropped = drop_subtrees(&skeleton, &[]).expect("no drops");
    let source = SkeletonSource::Asf {
        skeleton: &skeleton,
        dropped: &dropped,
    };
    let runs: Vec<FitTimings> = (0..REPEATS)
        .map(|_| {
            rig_files(obj, source, &FitOptions::default(), &mut |_, _| {})
                .expect("the fit")
                .fit
                .timings
        })
        .collect();
    println!(
        "{name}: {} vertices, {} joints, {REPEATS} runs",
        obj.positions.len(),
        skeleton.len()
    );
    let stage = |what: &str, pick: &dyn Fn(&FitTimings) -> Duration| {
        let mut ms: Vec<f64> = runs.iter().map(|t| pick(t).as_secs_f64() * 1e3).collect();
        ms.sort_by(f64::total_cmp);
        println!(
            "  {what:<16} {:8.1} ms  (min {:.1})",
            ms[ms.len() / 2],
            ms[0]
        );
    };
    stage("distance field", &|t| t.distance_field);
    stage("spheres", &|t| t.spheres);
    stage("graph", &|t| t.graph);
    stage("mirror plane", &|t| t.symmetry);
    stage("search", &|t| t.search);
    stage("refinement", &|t| t.refine);
    stage("fit report", &|t| t.checks);
    stage("weights", &|t| t.weights);
    stage("total", &|t| t.total());
}

fn main() {
    let demo = DemoCharacter::build().expect("the demo character");
    bench("demo", &demo.obj, &demo.asf);

    let data = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data"));
    if !data.is_dir() {
        println!("sveta: skipped, ../shared/data not found");
        return;
    }
    let obj = ObjMesh::load(&data.join("mesh/sveta.obj")).expect("sveta.obj");
    let asf = Asf::load(&data.join(Path::new("mocap/02.asf"))).expect("02.asf");
    bench("sveta with 02.asf", &obj, &asf);
    // Issue 22's larger mesh (25k vertices or more): sveta with every triangle split in four.
    bench("sveta subdivided, 02.asf", &subdivided(&obj), &asf);
}

/// Every triangle split in four at its edges' midpoints (shared between neighbours), so a
/// closed mesh stays closed: 7 201 vertices become 28 800.
fn subdivided(obj: &ObjMesh) -> ObjMesh {
    let mut positions = obj.positions.clone();
    let mut middle = std::collections::HashMap::new();
    let mut mid = |a: u32, b: u32, positions: &mut Vec<glam::DVec3>| -> u32 {
        *middle.entry((a.min(b), a.max(b))).or_insert_with(|| {
            positions.push(0.5 * (positions[a as usize] + positions[b as usize]));
            (positions.len() - 1) as u32
        })
    };
    let mut triangles = Vec::with_capacity(obj.triangles.len() * 4);
    for &[a, b, c] in &obj.triangles {
        let (ab, bc, ca) = (
            mid(a, b, &mut positions),
            mid(b, c, &mut positions),
            mid(c, a, &mut positions),
        );
        triangles.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    let text = marionette::formats::write_obj(&positions, &triangles);
    ObjMesh::parse(&text, Path::new("sveta-subdivided.obj")).expect("the subdivided mesh")
}
