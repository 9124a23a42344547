//! Bone heat weights on the real data: sveta.obj with Pinocchio's fitted skeleton, compared
//! with Pinocchio's own attachment.out (issue 8 acceptance figures, docs/weights.md).

mod common;

use glam::DVec3;
use marionette::formats::{Attachment, FittedSkeleton, ObjMesh};
use marionette::skin::heat::{BoneHeatWeights, HeatOptions, VisibilityRule, bone_heat_weights};
use std::path::Path;
use std::sync::OnceLock;
use std::time::Instant;

struct Inputs {
    mesh: ObjMesh,
    rig: FittedSkeleton,
    reference: Attachment,
}

fn inputs(dir: &Path) -> Inputs {
    let mesh = ObjMesh::load(&dir.join("mesh/sveta.obj")).unwrap();
    let pinocchio = dir.join("pinocchio/cmu02_nothumbs");
    let rig = FittedSkeleton::load(&pinocchio.join("skeleton.out")).unwrap();
    let reference = Attachment::load(&pinocchio.join("attachment.out"), rig.joints.len()).unwrap();
    reference.check_against(&mesh).unwrap();
    Inputs {
        mesh,
        rig,
        reference,
    }
}

/// The inputs and the default weights, computed once per test binary: a debug build of the
/// solver (faer's generic code is compiled with this crate) takes seconds.
fn shared(dir: &Path) -> &'static (Inputs, BoneHeatWeights) {
    static SHARED: OnceLock<(Inputs, BoneHeatWeights)> = OnceLock::new();
    SHARED.get_or_init(|| {
        let inputs = inputs(dir);
        let weights = heat(&inputs, &HeatOptions::default());
        (inputs, weights)
    })
}

fn heat(inputs: &Inputs, options: &HeatOptions) -> BoneHeatWeights {
    let joints: Vec<DVec3> = inputs.rig.joints.iter().map(|j| j.position).collect();
    let parents: Vec<Option<usize>> = inputs.rig.joints.iter().map(|j| j.parent).collect();
    bone_heat_weights(
        &inputs.mesh.positions,
        &inputs.mesh.triangles,
        &joints,
        &parents,
        options,
    )
    .unwrap()
}

/// How far our rows are from Pinocchio's.
#[derive(Debug)]
struct Comparison {
    /// Fraction of vertices whose largest weight is on the same bone (ties: lower index).
    dominant_agreement: f64,
    mean_l1: f64,
    p95_l1: f64,
    max_l1: f64,
}

fn dominant(row: &[f64]) -> usize {
    (0..row.len()).fold(0, |best, b| if row[b] > row[best] { b } else { best })
}

fn compare(ours: &BoneHeatWeights, reference: &Attachment) -> Comparison {
    assert_eq!(ours.rows.len(), reference.rows());
    assert_eq!(ours.bones, reference.bones);
    let n = ours.rows.len();
    let agree = (0..n)
        .filter(|&r| dominant(ours.row(r)) == dominant(reference.row(r)))
        .count();
    let mut l1: Vec<f64> = (0..n)
        .map(|r| {
            ours.row(r)
                .iter()
                .zip(reference.row(r))
                .map(|(a, b)| (a - b).abs())
                .sum()
        })
        .collect();
    l1.sort_by(f64::total_cmp);
    Comparison {
        dominant_agreement: agree as f64 / n as f64,
        mean_l1: l1.iter().sum::<f64>() / n as f64,
        p95_l1: l1[(n * 95).div_ceil(100) - 1],
        max_l1: l1[n - 1],
    }
}

fn report(name: &str, c: &Comparison, w: &BoneHeatWeights) {
    eprintln!(
        "{name}: dominant bone agrees on {:.2}% of vertices; row L1 mean {:.4}, 95th percentile \
         {:.4}, max {:.4}; {} vertices see no bone",
        100.0 * c.dominant_agreement,
        c.mean_l1,
        c.p95_l1,
        c.max_l1,
        w.unseen_vertices
    );
}

#[test]
fn sveta_weights_agree_with_pinocchio() {
    let dir = require_shared_data!();
    let (inputs, ours) = shared(&dir);
    assert_eq!(ours.rows, inputs.mesh.referenced);
    assert!(ours.warnings.is_empty(), "{:?}", ours.warnings);
    let c = compare(ours, &inputs.reference);
    report("nearest visible bone (default)", &c, ours);
    // Issue 8 acceptance thresholds.
    assert!(c.dominant_agreement >= 0.90, "{c:?}");
    assert!(c.mean_l1 <= 0.15, "{c:?}");
}

#[test]
fn sveta_weights_with_pinocchio_visibility_rule_agree_more_closely() {
    let dir = require_shared_data!();
    let (inputs, default) = shared(&dir);
    let options = HeatOptions {
        visibility: VisibilityRule::NearestIfVisible,
        ..HeatOptions::default()
    };
    let ours = heat(inputs, &options);
    let c = compare(&ours, &inputs.reference);
    report("Pinocchio's rule (nearest bone if visible)", &c, &ours);
    assert!(c.dominant_agreement >= 0.90, "{c:?}");
    assert!(c.mean_l1 <= 0.15, "{c:?}");
    let default = compare(default, &inputs.reference);
    assert!(c.mean_l1 < default.mean_l1, "{c:?} vs {default:?}");
}

#[test]
fn sveta_weights_take_under_two_seconds() {
    let dir = require_shared_data!();
    let clock = Instant::now();
    let inputs = inputs(&dir);
    let read = clock.elapsed();
    // The median of 5 runs in release (the machine is shared); one in debug, which only
    // reports.
    let count = if cfg!(debug_assertions) { 1 } else { 5 };
    let mut runs: Vec<BoneHeatWeights> = (0..count)
        .map(|_| heat(&inputs, &HeatOptions::default()))
        .collect();
    runs.sort_by_key(|w| w.timings.total());
    let t = runs[count / 2].timings;
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    eprintln!(
        "sveta ({} build), median of {count}: read {:.1} ms (with the reference), topology {:.1} ms, \
         laplacian {:.1} ms, visibility {:.1} ms, factorisation {:.1} ms, solves {:.1} ms, \
         weights total {:.1} ms",
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
        ms(read),
        ms(t.topology),
        ms(t.laplacian),
        ms(t.visibility),
        ms(t.factorisation),
        ms(t.solves),
        ms(t.total())
    );
    // The target applies to release builds; debug builds only report.
    if !cfg!(debug_assertions) {
        assert!(t.total().as_secs_f64() < 2.0);
    }
}
