//! The geometric half of skeleton fitting (`marionette::fit`): the mesh checks, the exact and
//! the octree distance, the medial spheres and their graph (docs/rigging.md).

mod common;

use marionette::demo::DemoCharacter;
use marionette::fit::{Discretization, DiscretizeOptions, FitMesh, discretize};

fn report(name: &str, d: &Discretization) {
    let o = d.octree_figures;
    let m = d.medial_figures;
    let t = d.timings;
    eprintln!(
        "{name}: cells {} leaves {} depth {} exact {} winding {} pruned {} | candidates {} samples {} spheres {} edges {}+{} | surface {:?} field {:?} samples {:?} spheres {:?} edges {:?} total {:?}",
        o.cells,
        o.leaves,
        o.depth,
        o.exact_evaluations,
        o.winding_evaluations,
        o.pruned_outside,
        m.candidates,
        m.samples,
        m.spheres,
        m.intersecting_edges,
        m.segment_edges,
        t.surface,
        t.field,
        t.samples,
        t.spheres,
        t.edges,
        t.total()
    );
}

/// Stage figures and times on sveta and the demo character (`--ignored --nocapture`).
#[test]
#[ignore = "prints stage times; speed is measured in benchmarks"]
fn stage_figures() {
    let data = require_shared_data!("stage_figures");
    let mesh = FitMesh::load(&data.join("mesh/sveta.obj")).unwrap();
    let d = discretize(&mesh, &DiscretizeOptions::default()).unwrap();
    report("sveta", &d);
    let demo = DemoCharacter::build().unwrap();
    let mesh = FitMesh::new(&demo.mesh.positions, &demo.mesh.triangles).unwrap();
    let d = discretize(&mesh, &DiscretizeOptions::default()).unwrap();
    report("demo", &d);
}
