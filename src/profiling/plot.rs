//! `bench --plot FILE.png`: frame time against bytes written per frame, one line per strategy,
//! one panel per mesh, log-log.
//!
//! Drawn with plotters' bitmap backend into memory and encoded with the `image` crate. Text goes
//! through plotters' pure-Rust `ab_glyph` feature, so nothing links fontconfig or FreeType; it
//! needs a TrueType file at run time, DejaVu Sans from the Debian package `fonts-dejavu-core`
//! (in the Makefile's DEBIAN_PACKAGES).

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

use super::Report;
use super::plan::MeshKind;
use crate::render::upload::UploadPath;

/// The font the plot's text is set in.
pub const FONT_PATH: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
const FONT: &str = "sans-serif";
const WIDTH: u32 = 1500;
const HEIGHT: u32 = 560;

/// Registers DejaVu Sans with plotters, once per process.
fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let bytes = std::fs::read(FONT_PATH).map_err(|e| {
                format!(
                    "cannot read the plot font {FONT_PATH}: {e}\n  hint: install the Debian package fonts-dejavu-core (`make deps` installs it)"
                )
            })?;
            // plotters keeps the font for the life of the process.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font(FONT, FontStyle::Normal, bytes)
                .map_err(|_| format!("{FONT_PATH} is not a usable TrueType font"))
        })
        .clone()
}

/// Decimal units: the axis ticks fall on powers of ten.
fn human_bytes(v: f64) -> String {
    if v >= 1e6 {
        format!("{:.0} MB", v / 1e6)
    } else if v >= 1e3 {
        format!("{:.0} kB", v / 1e3)
    } else {
        format!("{v:.0} B")
    }
}

/// The power of ten at or below `v` (v > 0).
fn decade_below(v: f64) -> f64 {
    10f64.powf(v.max(1e-9).log10().floor())
}

/// Writes the plot of `report` to `path` (PNG).
pub fn write_plot(report: &Report, path: &Path) -> Result<(), String> {
    ensure_font()?;
    let meshes: Vec<MeshKind> = report
        .plan
        .meshes
        .iter()
        .copied()
        .filter(|&m| report.cells.iter().any(|c| c.mesh == m))
        .collect();
    if meshes.is_empty() {
        return Err("no cell was measured, so there is nothing to plot".into());
    }
    let mut buffer = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    draw(report, &meshes, &mut buffer).map_err(|e| format!("drawing the plot: {e}"))?;
    let image = image::RgbImage::from_raw(WIDTH, HEIGHT, buffer)
        .ok_or_else(|| "the plot buffer has the wrong size".to_string())?;
    // Best compression: the plot is committed under docs/, so it should stay small.
    let file =
        std::fs::File::create(path).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        std::io::BufWriter::new(file),
        image::codecs::png::CompressionType::Best,
        image::codecs::png::FilterType::Adaptive,
    );
    image
        .write_with_encoder(encoder)
        .map_err(|e| format!("cannot encode {}: {e}", path.display()))
}

fn draw(
    report: &Report,
    meshes: &[MeshKind],
    buffer: &mut [u8],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = BitMapBackend::with_buffer(buffer, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!(
        "marionette bench: frame time against bytes per frame ({}; sveta {}x{}, tiny {}x{}; median of {} frames; one strand per instance count, through the palette sizes)",
        report.environment.device,
        report.environment.frame_width,
        report.environment.frame_height,
        report.environment.tiny_frame.0,
        report.environment.tiny_frame.1,
        report.plan.frames
    );
    let (top, body) = root.split_vertically(36);
    top.draw(&Text::new(title, (16, 10), (FONT, 15).into_font()))?;
    let panels = body.split_evenly((1, meshes.len()));
    for (panel, &mesh) in panels.iter().zip(meshes) {
        let cells: Vec<_> = report.cells.iter().filter(|c| c.mesh == mesh).collect();
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, 0f64, f64::MAX, 0f64);
        for c in &cells {
            x0 = x0.min(c.bytes_per_frame.max(1) as f64);
            x1 = x1.max(c.bytes_per_frame.max(1) as f64);
            y0 = y0.min(c.frame.median * 1e6);
            y1 = y1.max(c.frame.median * 1e6);
        }
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{} mesh", mesh.name()), (FONT, 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            // Ranges from a power of ten: plotters labels a log axis from its first decade.
            .build_cartesian_2d(
                (decade_below(x0)..x1 * 1.5).log_scale(),
                (decade_below(y0)..y1 * 1.3).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("bytes written per frame (palettes, or skinned vertices)")
            .y_desc("frame time, µs")
            .x_label_formatter(&|v| human_bytes(*v))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .light_line_style(RGBAColor(0, 0, 0, 0.04))
            .label_style((FONT, 12))
            .draw()?;
        for (k, strategy) in UploadPath::ALL.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            let mut instance_counts: Vec<u32> = cells
                .iter()
                .filter(|c| c.strategy == *strategy)
                .map(|c| c.instances)
                .collect();
            instance_counts.sort_unstable();
            instance_counts.dedup();
            // One strand per instance count, through the palette sizes: bytes grow with the
            // bones at a fixed number of draws. The strategy is named once in the legend.
            for (strand, &instances) in instance_counts.iter().enumerate() {
                let mut points: Vec<(f64, f64, u32)> = cells
                    .iter()
                    .filter(|c| c.strategy == *strategy && c.instances == instances)
                    .map(|c| {
                        (
                            c.bytes_per_frame.max(1) as f64,
                            c.frame.median * 1e6,
                            c.bones,
                        )
                    })
                    .collect();
                points.sort_by_key(|p| p.2);
                let series = chart.draw_series(LineSeries::new(
                    points.iter().map(|p| (p.0, p.1)),
                    color.stroke_width(2),
                ))?;
                if strand == 0 {
                    series.label(strategy.name()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                    });
                }
                chart.draw_series(
                    points
                        .iter()
                        .map(|p| Circle::new((p.0, p.1), 3, color.filled())),
                )?;
            }
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 12))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
    }
    root.present()?;
    Ok(())
}
