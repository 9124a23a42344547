//! The report of a run: the acceptance targets, a table for the terminal, JSON and CSV.

use std::fmt::Write as _;

use serde_json::{Value, json};

use super::Report;
use super::measure::{CellResult, Stats};
use super::plan::MeshKind;
use crate::gpu::palette::UploadStrategy;
use crate::render::upload::UploadPath;

/// ubo-dynamic's host write at 1024 bones x 128 instances reaches this share of memcpy.
pub const WRITE_TARGET: f64 = 0.5;
/// At 31 bones x 1 instance on the tiny mesh, the frame stays within this multiple of the floor.
pub const FLOOR_TARGET: f64 = 1.5;
/// Issue 18: on the tiny mesh at 31 bones, 128 and 1024 instances, `instanced`'s frame is at
/// most this share of the best per-draw path's (every other path draws one instance per call).
pub const INSTANCED_TARGET: f64 = 0.5;
/// The instance counts of that target.
pub const INSTANCED_TARGET_INSTANCES: [u32; 2] = [128, 1024];

/// The cell with the smallest median frame.
fn fastest<'a>(cells: impl Iterator<Item = &'a CellResult>) -> Option<&'a CellResult> {
    cells.min_by(|a, b| a.frame.median.total_cmp(&b.frame.median))
}

/// A cell's draw calls per frame, with its dispatches after a `+` when it has any.
fn draws_column(c: &CellResult) -> String {
    if c.dispatches == 0 {
        c.draw_calls.to_string()
    } else {
        format!("{}+{}", c.draw_calls, c.dispatches)
    }
}

/// What `--passes` drew, for the report's header.
fn passes_phrase(passes: u32) -> &'static str {
    if passes >= 2 {
        "passes 2: a shadow map's depth pass, then the main pass"
    } else {
        "passes 1: the main pass alone"
    }
}

/// The paths issue 18 compares on sveta with `--passes 2`: skinning in the vertex shader of each
/// pass, in a compute shader once, and on the CPU once.
pub const CROSSOVER_PATHS: [UploadPath; 3] = [
    UploadPath::Palette(UploadStrategy::UboDynamic),
    UploadPath::ComputeSkin,
    UploadPath::CpuSkinning,
];

/// One instance count of the crossover: each path's frame and skinning spans, fastest first.
#[derive(Clone, Debug)]
pub struct Crossover {
    pub bones: u32,
    pub instances: u32,
    pub ranked: Vec<CellResult>,
}

/// One acceptance target of the issue, as measured.
#[derive(Clone, Debug)]
pub struct Acceptance {
    pub name: String,
    pub measured: Option<f64>,
    pub target: String,
    pub passed: Option<bool>,
    pub detail: String,
}

impl Report {
    pub fn cell(
        &self,
        strategy: UploadPath,
        mesh: MeshKind,
        bones: u32,
        instances: u32,
    ) -> Option<&CellResult> {
        self.cells.iter().find(|c| {
            c.strategy == strategy && c.mesh == mesh && c.bones == bones && c.instances == instances
        })
    }

    /// `instanced`'s frame over the best per-draw path's in the same cell (tiny mesh, 31
    /// bones, `instances`), with what it was compared with.
    fn instanced_against_per_draw(&self, instances: u32) -> Option<(f64, String)> {
        let cell = |path| self.cell(path, MeshKind::Tiny, 31, instances);
        let instanced = cell(UploadPath::Palette(UploadStrategy::Instanced))?;
        // The per-draw paths: one draw call per instance, as measured (compute-skin draws its
        // whole crowd in one call too, so it is not one of them).
        let others: Vec<&CellResult> = UploadPath::ALL
            .into_iter()
            .filter_map(cell)
            .filter(|c| c.draw_calls == instances)
            .collect();
        let best = fastest(others.iter().copied())?;
        let best_vertex_shader =
            fastest(others.iter().copied().filter(|c| !c.strategy.pre_skinned()));
        let describe = |c: &CellResult| {
            format!(
                "{} {:.1} µs ({} draws)",
                c.strategy.name(),
                c.frame.median * 1e6,
                c.draw_calls
            )
        };
        Some((
            instanced.frame.median / best.frame.median.max(1e-12),
            format!(
                "instanced {:.1} µs ({} draw); best per-draw {}{}; fk {:.1} µs of instanced's frame",
                instanced.frame.median * 1e6,
                instanced.draw_calls,
                describe(best),
                best_vertex_shader
                    .filter(|c| c.strategy != best.strategy)
                    .map(|c| format!(
                        "; best vertex-shader skinning per draw {}, ratio {:.2}",
                        describe(c),
                        instanced.frame.median / c.frame.median.max(1e-12)
                    ))
                    .unwrap_or_default(),
                instanced.spans.prepare.median * 1e6
            ),
        ))
    }

    /// sveta's cells of `CROSSOVER_PATHS` at her own palette size (the smallest of the run),
    /// ranked by frame at each instance count: where each path wins.
    pub fn crossover(&self) -> Vec<Crossover> {
        let Some(bones) = self
            .cells
            .iter()
            .filter(|c| c.mesh == MeshKind::Character)
            .map(|c| c.bones)
            .min()
        else {
            return Vec::new();
        };
        let mut instance_counts: Vec<u32> = self
            .cells
            .iter()
            .filter(|c| c.mesh == MeshKind::Character && c.bones == bones)
            .map(|c| c.instances)
            .collect();
        instance_counts.sort_unstable();
        instance_counts.dedup();
        instance_counts
            .into_iter()
            .filter_map(|instances| {
                let mut ranked: Vec<CellResult> = CROSSOVER_PATHS
                    .iter()
                    .filter_map(|&p| self.cell(p, MeshKind::Character, bones, instances))
                    .cloned()
                    .collect();
                if ranked.len() < 2 {
                    return None;
                }
                ranked.sort_by(|a, b| a.frame.median.total_cmp(&b.frame.median));
                Some(Crossover {
                    bones,
                    instances,
                    ranked,
                })
            })
            .collect()
    }

    /// The targets, from this run's own figures.
    pub fn acceptance(&self) -> Vec<Acceptance> {
        let write = self
            .cell(
                UploadPath::Palette(UploadStrategy::UboDynamic),
                MeshKind::Tiny,
                1024,
                128,
            )
            .map(|c| {
                let ratio = c.write_vs_memcpy();
                (
                    ratio,
                    format!(
                        "host write {:.2} GB/s ({:.1} µs for {} KiB), memcpy {:.2} GB/s",
                        c.write_bandwidth() / 1e9,
                        c.spans.host_write.median * 1e6,
                        c.bytes_per_frame / 1024,
                        c.memcpy_bandwidth() / 1e9
                    ),
                )
            });
        let floor = self
            .cell(UploadPath::Palette(UploadStrategy::UboDynamic), MeshKind::Tiny, 31, 1)
            .map(|c| {
                (
                    c.frame_vs_floor(),
                    format!(
                        "frame {:.1} µs, floor (empty submit + fence, timed after each of its frames) {:.1} µs; the frame's GPU work alone {}; for reference, the empty pass (the same pass, no upload, no draws) {:.1} µs, frame / empty pass {:.2}",
                        c.frame.median * 1e6,
                        c.floor.median * 1e6,
                        c.spans.gpu_total
                            .map(|g| format!("{:.1} µs", g.median * 1e6))
                            .unwrap_or_else(|| "not timed".into()),
                        c.pass_floor.median * 1e6,
                        c.frame_vs_pass()
                    ),
                )
            });
        let make =
            |name: &str, target: String, m: Option<(f64, String)>, ok: &dyn Fn(f64) -> bool| {
                Acceptance {
                    name: name.into(),
                    measured: m.as_ref().map(|(r, _)| *r),
                    target,
                    passed: m.as_ref().map(|(r, _)| ok(*r)),
                    detail: m
                        .map(|(_, d)| d)
                        .unwrap_or_else(|| "not measured in this run".into()),
                }
            };
        let mut targets = vec![
            make(
                "ubo-dynamic 1024 bones x 128 instances: host write / memcpy",
                format!(">= {WRITE_TARGET}"),
                write,
                &|r| r >= WRITE_TARGET,
            ),
            make(
                "ubo-dynamic 31 bones x 1 instance, tiny mesh: frame / floor",
                format!("<= {FLOOR_TARGET}"),
                floor,
                &|r| r <= FLOOR_TARGET,
            ),
        ];
        for instances in INSTANCED_TARGET_INSTANCES {
            targets.push(make(
                &format!(
                    "instanced 31 bones x {instances} instances, tiny mesh: frame / best per-draw frame"
                ),
                format!("<= {INSTANCED_TARGET}"),
                self.instanced_against_per_draw(instances),
                &|r| r <= INSTANCED_TARGET,
            ));
        }
        targets
    }

    /// The readable table: environment, floor, gate, one table per mesh, targets.
    pub fn table(&self) -> String {
        let mut out = String::new();
        self.write_environment(&mut out);
        self.write_gate(&mut out);
        for &mesh in &self.plan.meshes {
            let cells: Vec<&CellResult> = self.cells.iter().filter(|c| c.mesh == mesh).collect();
            if !cells.is_empty() {
                write_mesh_table(&mut out, mesh, &cells);
            }
        }
        self.write_notes(&mut out);
        self.write_crossover(&mut out);
        self.write_acceptance(&mut out);
        out
    }

    /// The run, the device, the host and the two floors the cells are measured against.
    fn write_environment(&self, out: &mut String) {
        let e = &self.environment;
        let _ = writeln!(
            out,
            "marionette bench ({} preset, {:.1} s)",
            self.plan.name, self.seconds
        );
        let _ = writeln!(
            out,
            "  device          {} ({}), Vulkan {}",
            e.device, e.device_type, e.api_version
        );
        let _ = writeln!(out, "  driver          {}", e.driver);
        let _ = writeln!(out, "  upload memory   {}", e.upload_memory);
        let _ = writeln!(out, "  memory types    {}", e.memory_types.join("; "));
        let _ = writeln!(
            out,
            "  alignment       uniform offset {} B, storage offset {} B, non-coherent atom {} B; maxUniformBufferRange {} B",
            e.min_uniform_offset_alignment,
            e.min_storage_offset_alignment,
            e.non_coherent_atom_size,
            e.max_uniform_buffer_range
        );
        let _ = writeln!(
            out,
            "  timestamps      {} valid bits, period {} ns; push descriptors {}",
            e.timestamp_valid_bits,
            e.timestamp_period_ns,
            if e.push_descriptor { "yes" } else { "no" }
        );
        let _ = writeln!(
            out,
            "  host            {} ({} threads), LP_NUM_THREADS={}",
            e.cpu_model,
            e.cpu_threads,
            e.lp_num_threads.as_deref().unwrap_or("unset")
        );
        let _ = writeln!(
            out,
            "  frame           {}x{} (sveta, gltf), {}x{} (tiny); {} timed frames after {} warm-up, one at a time; {}",
            e.frame_width,
            e.frame_height,
            e.tiny_frame.0,
            e.tiny_frame.1,
            self.plan.frames,
            self.plan.warmup,
            passes_phrase(self.plan.passes)
        );
        if let Some(gltf) = &e.gltf_mesh {
            let _ = writeln!(out, "  gltf mesh       {gltf}");
        }
        let _ = writeln!(
            out,
            "  load average    {} at the start, {} at the end",
            e.load_before, e.load_after
        );
        let _ = writeln!(
            out,
            "  floor           empty submit + fence {:.1} µs median, {:.1} µs p90",
            self.floor.median * 1e6,
            self.floor.p90 * 1e6
        );
        let _ = writeln!(
            out,
            "  empty pass      the tiny mesh's pass alone, no draws: {:.1} µs median, {:.1} µs p90",
            self.pass_floor.median * 1e6,
            self.pass_floor.p90 * 1e6
        );
    }

    /// Whether every strategy drew the reference image.
    fn write_gate(&self, out: &mut String) {
        let _ = writeln!(
            out,
            "\ngate (same scene, every strategy; reference ubo-dynamic)"
        );
        for g in &self.gate {
            let _ = writeln!(out, "  {:<16} {}", g.strategy.name(), g.verdict.describe());
        }
    }

    /// The footnote on host-timestamped cells and the cells not measured.
    fn write_notes(&self, out: &mut String) {
        if self.cells.iter().any(|c| c.host_timestamped) {
            let _ = writeln!(
                out,
                "\n  * host spans from the frames that also wrote the GPU timestamps, so they include their cost: the cells slower than {:.0} ms, and any faster one whose second timing without them could not run (its progress line says why); the others were timed again without them",
                self.plan.retime_below * 1e3
            );
        }
        if !self.skipped.is_empty() {
            let _ = writeln!(out, "\nnot measured");
            for s in &self.skipped {
                let _ = writeln!(
                    out,
                    "  {} {} {}: {}",
                    s.strategy.map(|x| x.name()).unwrap_or("every strategy"),
                    s.mesh.map(|m| m.name()).unwrap_or("every mesh"),
                    s.bones
                        .map(|b| format!("{b} bones"))
                        .unwrap_or_else(|| "every size".into()),
                    s.reason
                );
            }
        }
    }

    /// Where compute or CPU pre-skinning overtakes skinning in every pass.
    fn write_crossover(&self, out: &mut String) {
        let crossover = self.crossover();
        if !crossover.is_empty() {
            let _ = writeln!(
                out,
                "\nskinning in each pass, once in a compute shader, or once on the CPU: sveta, {} (frame; skinning span: fk + cpuskin on the host, gpu timestamps)",
                passes_phrase(self.plan.passes)
            );
            for x in &crossover {
                let ranked: Vec<String> = x
                    .ranked
                    .iter()
                    .map(|c| {
                        format!(
                            "{} {:.1} µs (cpuskin {:.1}, gpu {})",
                            c.strategy.name(),
                            c.frame.median * 1e6,
                            c.spans.cpu_skinning.median * 1e6,
                            c.spans
                                .gpu_total
                                .map(|g| format!("{:.1}", g.median * 1e6))
                                .unwrap_or_else(|| "-".into())
                        )
                    })
                    .collect();
                let _ = writeln!(
                    out,
                    "  {:>4} instances, {} bones: {} wins; {}",
                    x.instances,
                    x.bones,
                    x.ranked[0].strategy.name(),
                    ranked.join(" < ")
                );
            }
        }
    }

    /// The acceptance targets as this run measured them.
    fn write_acceptance(&self, out: &mut String) {
        let _ = writeln!(out, "\nacceptance targets (this run)");
        for a in self.acceptance() {
            let verdict = match a.passed {
                Some(true) => "PASS",
                Some(false) => "FAIL",
                None => "n/a ",
            };
            let _ = writeln!(
                out,
                "  {verdict} {}: {} (target {}); {}",
                a.name,
                a.measured
                    .map(|m| format!("{m:.2}"))
                    .unwrap_or_else(|| "-".into()),
                a.target,
                a.detail
            );
        }
    }

    /// Every figure, seconds throughout.
    pub fn json(&self) -> Value {
        let stats = |s: Stats| json!({ "median_s": s.median, "p90_s": s.p90 });
        let e = &self.environment;
        json!({
            "preset": self.plan.name,
            "passes": self.plan.passes,
            "seconds": self.seconds,
            "environment": {
                "device": e.device,
                "device_type": e.device_type,
                "driver": e.driver,
                "api_version": e.api_version,
                "memory_types": e.memory_types,
                "upload_memory": e.upload_memory,
                "min_uniform_buffer_offset_alignment": e.min_uniform_offset_alignment,
                "min_storage_buffer_offset_alignment": e.min_storage_offset_alignment,
                "non_coherent_atom_size": e.non_coherent_atom_size,
                "max_uniform_buffer_range": e.max_uniform_buffer_range,
                "timestamp_period_ns": e.timestamp_period_ns,
                "timestamp_valid_bits": e.timestamp_valid_bits,
                "push_descriptor": e.push_descriptor,
                "lp_num_threads": e.lp_num_threads,
                "cpu_threads": e.cpu_threads,
                "cpu_model": e.cpu_model,
                "frame_size": [e.frame_width, e.frame_height],
                "tiny_frame_size": [e.tiny_frame.0, e.tiny_frame.1],
                "gltf_mesh": e.gltf_mesh,
                "load_average_start": e.load_before,
                "load_average_end": e.load_after,
                "warmup_frames": self.plan.warmup,
                "timed_frames": self.plan.frames,
            },
            "floor": stats(self.floor),
            "pass_floor": stats(self.pass_floor),
            "gate": self.gate.iter().map(|g| json!({
                "strategy": g.strategy.name(),
                "passed": g.verdict.passed(),
                "verdict": g.verdict.describe(),
            })).collect::<Vec<_>>(),
            "cells": self.cells.iter().map(|c| json!({
                "strategy": c.strategy.name(),
                "mesh": c.mesh.name(),
                "bones": c.bones,
                "instances": c.instances,
                "frames": c.frames,
                "bytes_per_frame": c.bytes_per_frame,
                "draw_calls": c.draw_calls,
                "dispatches": c.dispatches,
                "fk": stats(c.spans.prepare),
                "cpu_skinning": stats(c.spans.cpu_skinning),
                "host_write": stats(c.spans.host_write),
                "record": stats(c.spans.record),
                "submit_wait": stats(c.spans.submit_wait),
                "frame": stats(c.frame),
                "gpu_transfer": c.spans.gpu_transfer.map(stats),
                "gpu_total": c.spans.gpu_total.map(stats),
                "host_spans_timestamped": c.host_timestamped,
                "memcpy": stats(c.memcpy),
                "floor": stats(c.floor),
                "frame_over_floor": c.frame_vs_floor(),
                "pass_floor": stats(c.pass_floor),
                "frame_over_pass_floor": c.frame_vs_pass(),
                "write_gb_per_s": c.write_bandwidth() / 1e9,
                "memcpy_gb_per_s": c.memcpy_bandwidth() / 1e9,
                "write_over_memcpy": c.write_vs_memcpy(),
            })).collect::<Vec<_>>(),
            "skipped": self.skipped.iter().map(|s| json!({
                "strategy": s.strategy.map(|x| x.name()),
                "mesh": s.mesh.map(|m| m.name()),
                "bones": s.bones,
                "reason": s.reason,
            })).collect::<Vec<_>>(),
            "crossover": self.crossover().iter().map(|x| json!({
                "bones": x.bones,
                "instances": x.instances,
                "fastest_first": x.ranked.iter().map(|c| json!({
                    "strategy": c.strategy.name(),
                    "frame_median_s": c.frame.median,
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "acceptance": self.acceptance().iter().map(|a| json!({
                "name": a.name,
                "measured": a.measured,
                "target": a.target,
                "passed": a.passed,
                "detail": a.detail,
            })).collect::<Vec<_>>(),
        })
    }

    /// One row per cell; times in microseconds.
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "strategy,mesh,bones,instances,frames,bytes_per_frame,draw_calls,dispatches,fk_us,fk_p90_us,cpu_skinning_us,host_write_us,host_write_p90_us,record_us,submit_wait_us,frame_us,frame_p90_us,gpu_transfer_us,gpu_total_us,memcpy_us,write_gb_s,memcpy_gb_s,write_over_memcpy,floor_us,pass_floor_us,host_spans_timestamped\n",
        );
        let opt = |s: Option<Stats>| {
            s.map(|s| format!("{:.3}", s.median * 1e6))
                .unwrap_or_default()
        };
        for c in &self.cells {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{},{},{:.3},{:.4},{:.4},{:.4},{:.3},{:.3},{}",
                c.strategy.name(),
                c.mesh.name(),
                c.bones,
                c.instances,
                c.frames,
                c.bytes_per_frame,
                c.draw_calls,
                c.dispatches,
                c.spans.prepare.median * 1e6,
                c.spans.prepare.p90 * 1e6,
                c.spans.cpu_skinning.median * 1e6,
                c.spans.host_write.median * 1e6,
                c.spans.host_write.p90 * 1e6,
                c.spans.record.median * 1e6,
                c.spans.submit_wait.median * 1e6,
                c.frame.median * 1e6,
                c.frame.p90 * 1e6,
                opt(c.spans.gpu_transfer),
                opt(c.spans.gpu_total),
                c.memcpy.median * 1e6,
                c.write_bandwidth() / 1e9,
                c.memcpy_bandwidth() / 1e9,
                c.write_vs_memcpy(),
                c.floor.median * 1e6,
                c.pass_floor.median * 1e6,
                c.host_timestamped
            );
        }
        out
    }
}

/// One mesh's table: a row per cell, medians in µs, bandwidths in GB/s.
fn write_mesh_table(out: &mut String, mesh: MeshKind, cells: &[&CellResult]) {
    let _ = writeln!(
        out,
        "\n{} mesh: medians in µs (frame also p90); draws = draw calls per frame (+ compute dispatches); write and memcpy in GB/s; ratio = write / memcpy; pass = the empty pass",
        mesh.name()
    );
    let _ = writeln!(
        out,
        "  {:<16} {:>5} {:>5} {:>7} {:>10} {:>8} {:>8} {:>8} {:>8} {:>9} {:>9} {:>9} {:>8} {:>7} {:>7} {:>7} {:>7} {:>6} {:>6} {:>6}",
        "strategy",
        "bones",
        "inst",
        "draws",
        "KiB/frame",
        "fk",
        "cpuskin",
        "write",
        "record",
        "sub+wait",
        "frame",
        "p90",
        "gpu",
        "floor",
        "pass",
        "write",
        "memcpy",
        "ratio",
        "/floor",
        "/pass"
    );
    for c in cells {
        let us = |s: Stats| s.median * 1e6;
        let _ = writeln!(
            out,
            "  {:<16} {:>5} {:>5} {:>7} {:>10.1} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>9.1} {:>9} {:>9.1} {:>8} {:>7.1} {:>7.1} {:>7.2} {:>7.2} {:>6.2} {:>6.1} {:>6.1}",
            c.strategy.name(),
            c.bones,
            c.instances,
            draws_column(c),
            c.bytes_per_frame as f64 / 1024.0,
            us(c.spans.prepare),
            us(c.spans.cpu_skinning),
            us(c.spans.host_write),
            us(c.spans.record),
            us(c.spans.submit_wait),
            format!(
                "{:.1}{}",
                us(c.frame),
                if c.host_timestamped { "*" } else { "" }
            ),
            c.frame.p90 * 1e6,
            c.spans
                .gpu_total
                .map(|g| format!("{:.1}", g.median * 1e6))
                .unwrap_or_else(|| "-".into()),
            c.floor.median * 1e6,
            c.pass_floor.median * 1e6,
            c.write_bandwidth() / 1e9,
            c.memcpy_bandwidth() / 1e9,
            c.write_vs_memcpy(),
            c.frame_vs_floor(),
            c.frame_vs_pass()
        );
    }
}
