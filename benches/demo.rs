//! Benchmark: building the demo character, stage by stage.
//!
//! `cargo bench --bench demo`. Each figure is the median over repeated runs in milliseconds,
//! with the minimum beside it; the machine is noisy. The stages are those of
//! `DemoCharacter::build`, which also parses every file it writes; its total is timed too.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use marionette::demo::DemoCharacter;
use marionette::demo::body_plan::bone_plan;
use marionette::demo::body_shape::BodyShape;
use marionette::demo::mesh::body_mesh;
use marionette::demo::rig::rest_rig;
use marionette::demo::skeleton::demo_asf;
use marionette::demo::walk::demo_walk;
use marionette::demo::weights::falloff_weights;
use marionette::formats::{ObjMesh, write_attachment, write_obj};

const REPEATS: usize = 9;

/// Median and minimum in milliseconds over `REPEATS` runs (after one warm-up run).
fn time(mut run: impl FnMut()) -> (f64, f64) {
    run();
    let mut ms: Vec<f64> = (0..REPEATS)
        .map(|_| {
            let start = Instant::now();
            run();
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    (ms[ms.len() / 2], ms[0])
}

fn report(what: &str, (median, min): (f64, f64)) {
    println!("{what:<44} {median:8.1} ms  (min {min:.1})");
}

fn main() {
    let plan = bone_plan();
    let (_, asf) = demo_asf(&plan).expect("the demo ASF");
    let shape = BodyShape::around(&plan);
    let mesh = body_mesh(&shape).expect("the demo mesh");
    let rig = rest_rig(&asf).expect("the demo rig");
    println!(
        "demo character: {} vertices, {} triangles, {} frames",
        mesh.positions.len(),
        mesh.triangles.len(),
        demo_walk(&asf).expect("the walk").amc.frames.len()
    );

    report(
        "skeleton (plan, write_asf, Asf::parse)",
        time(|| {
            black_box(demo_asf(&plan).unwrap());
        }),
    );
    report(
        "walk (curves, FK grounding, write_amc, parse)",
        time(|| {
            black_box(demo_walk(&asf).unwrap());
        }),
    );
    report(
        "mesh (sample the field, surface nets)",
        time(|| {
            black_box(body_mesh(&shape).unwrap());
        }),
    );
    report(
        "OBJ text and ObjMesh::parse (normals)",
        time(|| {
            let text = write_obj(&mesh.positions, &mesh.triangles);
            black_box(ObjMesh::parse(&text, Path::new("demo.obj")).unwrap());
        }),
    );
    report(
        "weights (falloff + visibility, 28 bones)",
        time(|| {
            black_box(falloff_weights(
                &mesh.positions,
                &rig.segments,
                &rig.weight_groups,
                &shape,
            ));
        }),
    );
    let weights = falloff_weights(&mesh.positions, &rig.segments, &rig.weight_groups, &shape);
    report(
        "attachment text and Attachment::parse",
        time(|| {
            let text = write_attachment(&weights, rig.segments.len());
            black_box(
                marionette::formats::Attachment::parse(
                    &text,
                    Path::new("attachment.out"),
                    rig.joints.len(),
                )
                .unwrap(),
            );
        }),
    );
    report(
        "DemoCharacter::build (all of the above)",
        time(|| {
            black_box(DemoCharacter::build().unwrap());
        }),
    );
}
