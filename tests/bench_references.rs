//! How `marionette bench` times a cell: the GPU column from frames that write timestamps, the
//! host spans of fast cells from frames that write none (on lavapipe the timestamps cost as much
//! as a small frame), and every cell is compared with two references, the bare submit and the
//! empty pass, all validation-clean.

mod common;

use common::gpu::with_validated_context;
use marionette::gpu::Validation;
use marionette::gpu::command::EmptySubmission;
use marionette::gpu::palette::UploadStrategy;
use marionette::profiling::Characters;
use marionette::profiling::crowd::{self, Crowd};
use marionette::profiling::floor::EmptyPass;
use marionette::profiling::measure::{self, CellSettings};
use marionette::profiling::plan::{MeshKind, Plan};
use marionette::render::light::LightView;
use marionette::render::skinned::{RendererOptions, SkinnedRenderer, UploadOptions};
use marionette::render::upload::UploadPath;

const TINY: (u32, u32) = (64, 64);

fn tiny_renderer(
    ctx: &std::sync::Arc<marionette::gpu::Context>,
    timestamps: bool,
) -> SkinnedRenderer {
    SkinnedRenderer::with_upload(
        ctx,
        &crowd::tiny_mesh(31),
        RendererOptions {
            width: TINY.0,
            height: TINY.1,
            readback: false,
            shadows: false,
        },
        UploadOptions {
            upload: UploadPath::Palette(UploadStrategy::UboDynamic),
            instances: 1,
            timestamps,
            ..UploadOptions::default()
        },
    )
    .expect("tiny renderer")
}

fn settings() -> CellSettings {
    CellSettings {
        mesh: MeshKind::Tiny,
        instances: 1,
        warmup: 1,
        frames: 3,
        view_proj: glam::Mat4::IDENTITY,
        light: LightView::default(),
    }
}

#[test]
fn a_cell_timed_with_timestamps_says_its_host_spans_include_them() {
    with_validated_context(Validation::On, "timestamped and plain frames", |ctx| {
        let empty = EmptySubmission::new(ctx).expect("empty submission");
        let pass = EmptyPass::new(ctx, TINY.0, TINY.1).expect("empty pass");
        let mut crowd = Crowd::synthetic(31, 1.0, 1);
        let mut frame = 0;
        let has_timestamps = ctx.info().timestamp_valid_bits > 0;
        let mut timed = tiny_renderer(ctx, true);
        let cell = measure::measure_cell(
            &mut timed,
            &mut crowd,
            &settings(),
            &empty,
            &pass,
            &mut frame,
        )
        .expect("timestamped frames");
        assert_eq!(cell.frames, 3);
        assert_eq!(cell.spans.gpu_total.is_some(), has_timestamps);
        assert_eq!(cell.spans.gpu_transfer.is_some(), has_timestamps);
        assert_eq!(cell.host_timestamped, has_timestamps);
        let mut plain = tiny_renderer(ctx, false);
        let cell = measure::measure_cell(
            &mut plain,
            &mut crowd,
            &settings(),
            &empty,
            &pass,
            &mut frame,
        )
        .expect("plain frames");
        assert_eq!(
            cell.spans.gpu_total, None,
            "frames without timestamps carry no GPU figures"
        );
        assert!(!cell.host_timestamped);
    });
}

#[test]
fn a_run_reports_both_references_for_every_cell() {
    let plan = Plan {
        name: "test".into(),
        strategies: vec![UploadPath::Palette(UploadStrategy::UboDynamic)],
        bones: vec![31],
        instances: vec![1],
        meshes: vec![MeshKind::Tiny],
        warmup: 1,
        frames: 3,
        // Every cell is timed again without timestamps, however loaded the machine is (a tiny
        // cell is far below the 2 ms default, but a busy machine can push it past).
        retime_below: f64::INFINITY,
        ..Plan::quick()
    };
    let report = with_validated_context(Validation::On, "a run with both references", |ctx| {
        marionette::profiling::run(ctx, &plan, &Characters::none("no character"), &mut |_| {})
            .expect("run")
    });
    assert!(report.floor.median > 0.0);
    assert!(report.pass_floor.median > 0.0);
    assert_eq!(report.cells.len(), 1);
    let cell = &report.cells[0];
    assert!(cell.floor.median > 0.0 && cell.pass_floor.median > 0.0);
    // Timed again: its host spans come from frames without timestamps, its GPU column (where
    // the device has timestamps) from frames with them.
    assert!(!cell.host_timestamped);
    assert_eq!(
        cell.spans.gpu_total.is_some(),
        report.environment.timestamp_valid_bits > 0
    );
    // The two ratios are the frame over each reference, nothing else.
    assert_eq!(cell.frame_vs_floor(), cell.frame.median / cell.floor.median);
    assert_eq!(
        cell.frame_vs_pass(),
        cell.frame.median / cell.pass_floor.median
    );
    let floor_target = report
        .acceptance()
        .into_iter()
        .find(|a| a.name.contains("31 bones x 1 instance"))
        .expect("the floor target");
    assert_eq!(floor_target.measured, Some(cell.frame_vs_floor()));
    assert!(
        floor_target.detail.contains("empty pass"),
        "{}",
        floor_target.detail
    );
}
