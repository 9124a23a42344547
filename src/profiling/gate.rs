//! The correctness gate: before anything is timed, every strategy renders the same fixed scene,
//! and a strategy whose frames differ from the reference is refused with the reason.
//!
//! The scene: the gate torus (`crowd::gate_mesh`), each vertex on four bones spread over the
//! whole palette, `GATE_INSTANCES` instances in a grid, each with its own phase, over the
//! ground, for `GATE_FRAMES` frames (both frame slots of the rings), once per palette size of
//! the run. The reference is `ubo-dynamic`, itself checked first against the CPU skinning of the
//! same palette. GPU strategies must match it byte for byte, `compute-skin` too (its compute
//! shader includes the vertex shaders' blend, `skin_blend.glsl`). `cpu-skinning` computes the same
//! f32 formula on the CPU, where the compiler's choice of fused multiply-adds differs from the
//! GPU's, so its frames are compared with `CPU_SKINNING_TOLERANCE` (docs/profiling.md).

use std::sync::Arc;

use glam::{Mat4, Vec4};

use super::crowd::{self, Crowd};
use crate::gpu::Context;
use crate::gpu::palette::UploadStrategy;
use crate::render::camera::Camera;
use crate::render::light::LightView;
use crate::render::skinned::{GroundPush, RendererOptions, SkinnedRenderer, UploadOptions};
use crate::render::upload::UploadPath;
use crate::render::{RenderError, RenderResult};
use crate::skin::batch;

pub const GATE_INSTANCES: u32 = 4;
pub const GATE_FRAMES: usize = 3;
pub const GATE_SIZE: u32 = 256;
/// Grid spacing of the gate's instances (the torus is about 2.8 units across).
const GATE_SPACING: f32 = 3.2;

/// How far `cpu-skinning`'s frames may stray from the GPU's: a pixel differs when a channel
/// differs by more than `channel`; at most `pixel_fraction` of the pixels may differ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    pub channel: u8,
    pub pixel_fraction: f64,
}

pub const CPU_SKINNING_TOLERANCE: Tolerance = Tolerance {
    channel: 1,
    pixel_fraction: 0.002,
};

/// Skinned positions of the reference may differ from the CPU's f32 skinning by this fraction
/// of the mesh's size (f32 rounding over a 4-term blend and a matrix-vector product).
const POSITION_TOLERANCE: f32 = 1e-5;

/// How one strategy fared.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Every frame byte-identical to the reference.
    Identical,
    /// Not identical, within the strategy's documented tolerance (cpu-skinning).
    WithinTolerance {
        /// The largest share of differing pixels (beyond the channel tolerance) in a frame.
        worst_fraction: f64,
        /// Pixels differing in any way, over all frames, and the largest channel difference.
        any_difference: usize,
        max_channel: u8,
    },
    /// The strategy cannot be measured: the reason.
    Refused(String),
    /// The device lacks what the strategy needs.
    Skipped(String),
}

impl Verdict {
    pub fn passed(&self) -> bool {
        matches!(self, Verdict::Identical | Verdict::WithinTolerance { .. })
    }

    pub fn describe(&self) -> String {
        match self {
            Verdict::Identical => "byte-identical".into(),
            Verdict::WithinTolerance {
                worst_fraction,
                any_difference,
                max_channel,
            } => format!(
                "within tolerance: {any_difference} pixel(s) differ over all frames, by at most {max_channel}/255; worst frame {:.4}% beyond {}/255",
                worst_fraction * 100.0,
                CPU_SKINNING_TOLERANCE.channel
            ),
            Verdict::Refused(reason) => format!("refused: {reason}"),
            Verdict::Skipped(reason) => format!("skipped: {reason}"),
        }
    }
}

#[derive(Clone, Debug)]
pub struct GateOutcome {
    pub strategy: UploadPath,
    pub verdict: Verdict,
}

/// Renders the gate scene with `strategy` for a palette of `bones`; with `shadows`, a shadow
/// pass draws the instances first and the main pass samples it (`bench --passes 2`).
pub fn render_gate_frames(
    ctx: &Arc<Context>,
    strategy: UploadPath,
    bones: usize,
    shadows: bool,
) -> RenderResult<Vec<image::RgbaImage>> {
    let mesh = crowd::gate_mesh(bones);
    let (lo, hi) = crowd::mesh_bounds(&mesh);
    let n = GATE_INSTANCES as usize;
    let (min, max) = crowd::grid_bounds(lo, hi, n, GATE_SPACING);
    let camera = Camera::three_quarter(min, max, 1.0);
    let ground = GroundPush::new((min + max) * 0.5, lo.y, (max - min).length(), 0.5);
    let light = LightView::around(min, max);
    let mut renderer = SkinnedRenderer::with_upload(
        ctx,
        &mesh,
        RendererOptions {
            width: GATE_SIZE,
            height: GATE_SIZE,
            readback: true,
            shadows,
        },
        UploadOptions {
            upload: strategy,
            instances: GATE_INSTANCES,
            ..UploadOptions::default()
        },
    )?;
    let mut crowd = Crowd::synthetic(bones, GATE_SPACING, n);
    let mut images = Vec::new();
    renderer.render_frames(
        GATE_FRAMES,
        |i, input| {
            crowd.fill(i * 3, n, input.palette);
            input.instances = GATE_INSTANCES;
            input.view_proj = camera.view_proj(1.0);
            input.ground = ground;
            input.light = light;
            Ok(())
        },
        |_, image| {
            images.push(image);
            Ok(())
        },
    )?;
    Ok(images)
}

/// Checks the reference path itself: the positions ubo-dynamic's vertex shader computes for one
/// palette against the CPU's f32 skinning.
fn check_reference(ctx: &Arc<Context>, bones: usize) -> RenderResult<()> {
    let mesh = crowd::gate_mesh(bones);
    let (lo, hi) = crowd::mesh_bounds(&mesh);
    let size = (hi - lo).length();
    let mut renderer = SkinnedRenderer::new(
        ctx,
        &mesh,
        RendererOptions {
            width: 64,
            height: 64,
            readback: false,
            shadows: false,
        },
    )?;
    let mut palette = vec![Mat4::IDENTITY; bones];
    Crowd::synthetic(bones, GATE_SPACING, 1).fill(5, 1, &mut palette);
    let gpu = renderer.capture_positions(&palette)?;
    let rest = mesh.rest_vertices();
    let worst = rest
        .iter()
        .zip(&gpu)
        .map(|(v, g)| {
            let c = Vec4::from_array(batch::skin_vertex_f32(v, &palette).position);
            (c - *g).truncate().length()
        })
        .fold(0.0f32, f32::max);
    if worst > POSITION_TOLERANCE * size || gpu.len() != rest.len() {
        return Err(RenderError::Input(format!(
            "the reference (ubo-dynamic) skins {} positions up to {worst} away from the CPU's ({bones} bones), more than {POSITION_TOLERANCE} of the mesh size {size}",
            gpu.len()
        )));
    }
    Ok(())
}

/// Compares two frames: (pixels differing at all, pixels differing beyond `channel`, largest
/// channel difference).
pub fn compare(a: &image::RgbaImage, b: &image::RgbaImage, channel: u8) -> (usize, usize, u8) {
    let (mut any, mut beyond, mut largest) = (0, 0, 0u8);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let d =
            p.0.iter()
                .zip(q.0.iter())
                .map(|(x, y)| x.abs_diff(*y))
                .max()
                .unwrap_or(0);
        if d > 0 {
            any += 1;
        }
        if d > channel {
            beyond += 1;
        }
        largest = largest.max(d);
    }
    (any, beyond, largest)
}

/// Runs the gate for `strategies` over every palette size in `bone_counts`.
pub fn run_gate(
    ctx: &Arc<Context>,
    strategies: &[UploadPath],
    bone_counts: &[u32],
    shadows: bool,
) -> Vec<GateOutcome> {
    let mut verdicts: Vec<Verdict> = strategies
        .iter()
        .map(|s| match s.unsupported_reason(ctx) {
            Some(reason) => Verdict::Skipped(reason),
            None => Verdict::Identical,
        })
        .collect();
    for &bones in bone_counts {
        let bones = bones as usize;
        let reference = check_reference(ctx, bones).and_then(|()| {
            render_gate_frames(
                ctx,
                UploadPath::Palette(UploadStrategy::UboDynamic),
                bones,
                shadows,
            )
        });
        let reference = match reference {
            Ok(images) if images.len() == GATE_FRAMES => images,
            Ok(images) => {
                let reason = format!(
                    "the reference delivered {} of {GATE_FRAMES} frames",
                    images.len()
                );
                refuse_all(&mut verdicts, &reason);
                continue;
            }
            Err(e) => {
                refuse_all(
                    &mut verdicts,
                    &format!("the reference (ubo-dynamic) failed at {bones} bones: {e}"),
                );
                continue;
            }
        };
        for (strategy, verdict) in strategies.iter().zip(verdicts.iter_mut()) {
            if !verdict.passed() {
                continue;
            }
            let images = if *strategy == UploadPath::Palette(UploadStrategy::UboDynamic) {
                Ok(reference.clone())
            } else {
                render_gate_frames(ctx, *strategy, bones, shadows)
            };
            *verdict = judge(*strategy, verdict.clone(), &reference, images, bones);
        }
    }
    strategies
        .iter()
        .zip(verdicts)
        .map(|(&strategy, verdict)| GateOutcome { strategy, verdict })
        .collect()
}

fn refuse_all(verdicts: &mut [Verdict], reason: &str) {
    for v in verdicts.iter_mut().filter(|v| v.passed()) {
        *v = Verdict::Refused(reason.to_owned());
    }
}

/// The verdict after one more palette size, given the verdict so far.
fn judge(
    strategy: UploadPath,
    so_far: Verdict,
    reference: &[image::RgbaImage],
    images: RenderResult<Vec<image::RgbaImage>>,
    bones: usize,
) -> Verdict {
    let images = match images {
        Ok(images) => images,
        Err(e) => {
            return Verdict::Refused(format!(
                "rendering the gate scene at {bones} bones failed: {e}"
            ));
        }
    };
    if images.len() != reference.len() {
        return Verdict::Refused(format!(
            "{} frames delivered at {bones} bones, {} expected",
            images.len(),
            reference.len()
        ));
    }
    let (mut any_total, mut worst, mut largest) = match so_far {
        Verdict::WithinTolerance {
            worst_fraction,
            any_difference,
            max_channel,
        } => (any_difference, worst_fraction, max_channel),
        _ => (0, 0.0, 0),
    };
    for (frame, (a, b)) in reference.iter().zip(&images).enumerate() {
        if a.dimensions() != b.dimensions() {
            return Verdict::Refused(format!("frame {frame} has the wrong size"));
        }
        let (any, beyond, max_channel) = compare(a, b, CPU_SKINNING_TOLERANCE.channel);
        if any == 0 {
            continue;
        }
        let fraction = beyond as f64 / (a.width() * a.height()) as f64;
        if strategy != UploadPath::CpuSkinning {
            return Verdict::Refused(format!(
                "frame {frame} at {bones} bones differs from ubo-dynamic in {any} pixel(s), by up to {max_channel}/255"
            ));
        }
        if fraction > CPU_SKINNING_TOLERANCE.pixel_fraction {
            return Verdict::Refused(format!(
                "frame {frame} at {bones} bones: {:.3}% of the pixels differ from the GPU's by more than {}/255 (tolerance {:.3}%)",
                fraction * 100.0,
                CPU_SKINNING_TOLERANCE.channel,
                CPU_SKINNING_TOLERANCE.pixel_fraction * 100.0
            ));
        }
        any_total += any;
        worst = worst.max(fraction);
        largest = largest.max(max_channel);
    }
    if any_total == 0 {
        Verdict::Identical
    } else {
        Verdict::WithinTolerance {
            worst_fraction: worst,
            any_difference: any_total,
            max_channel: largest,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames(value: u8) -> Vec<image::RgbaImage> {
        (0..GATE_FRAMES)
            .map(|_| {
                image::RgbaImage::from_pixel(100, 100, image::Rgba([value, value, value, 255]))
            })
            .collect()
    }

    /// The verdict on `images` against a reference of grey 10 with nothing judged before.
    fn judged(
        strategy: UploadPath,
        images: RenderResult<Vec<image::RgbaImage>>,
        bones: usize,
    ) -> Verdict {
        judge(strategy, Verdict::Identical, &frames(10), images, bones)
    }

    #[test]
    fn identical_frames_pass_as_identical() {
        let verdict = judged(
            UploadPath::Palette(UploadStrategy::SsboDynamic),
            Ok(frames(10)),
            31,
        );
        assert_eq!(verdict, Verdict::Identical);
    }

    #[test]
    fn one_pixel_off_refuses_a_gpu_strategy() {
        let mut images = frames(10);
        images[1].put_pixel(3, 4, image::Rgba([11, 10, 10, 255]));
        let verdict = judged(
            UploadPath::Palette(UploadStrategy::StagingCopy),
            Ok(images),
            64,
        );
        assert!(
            matches!(verdict, Verdict::Refused(ref r) if r.contains("frame 1") && r.contains("1 pixel")),
            "{verdict:?}"
        );
    }

    #[test]
    fn cpu_skinning_may_differ_by_one_level_on_a_few_pixels() {
        let mut images = frames(10);
        images[0].put_pixel(0, 0, image::Rgba([11, 10, 10, 255]));
        let verdict = judged(UploadPath::CpuSkinning, Ok(images), 31);
        assert_eq!(
            verdict,
            Verdict::WithinTolerance {
                worst_fraction: 0.0,
                any_difference: 1,
                max_channel: 1
            }
        );
    }

    #[test]
    fn cpu_skinning_beyond_its_tolerance_is_refused() {
        // 0.2% of 10000 pixels is 20: 21 pixels off by 2 exceed it.
        let mut images = frames(10);
        for x in 0..21 {
            images[2].put_pixel(x, 0, image::Rgba([12, 10, 10, 255]));
        }
        let verdict = judged(UploadPath::CpuSkinning, Ok(images), 31);
        assert!(matches!(verdict, Verdict::Refused(_)), "{verdict:?}");
    }

    #[test]
    fn a_missing_frame_is_refused() {
        let mut images = frames(10);
        images.pop();
        let verdict = judged(
            UploadPath::Palette(UploadStrategy::UboMat3x4),
            Ok(images),
            31,
        );
        assert!(matches!(verdict, Verdict::Refused(_)));
    }
}
