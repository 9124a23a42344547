//! Reference-image comparison.
//!
//! References are PNGs under `tests/reference/`. A frame matches when at most `pixel_budget` of
//! its pixels differ from the reference by more than `channel_tolerance` in any channel
//! (default: 2/255 and 0.5%, see docs/architecture.md). On a mismatch the actual image and a
//! difference image are written under `target/reference-failures/` and their paths printed.
//! `MARIONETTE_BLESS=1` rewrites the references instead. A missing reference always fails.
//! `tests/reference/RENDERER.txt` records the driver the references were made with; a
//! failure message says when the driver in use differs. `tests/reference/CPU.txt` records the CPU
//! model they were made on: llvmpipe compiles every shader for the CPU it runs on, and on another
//! model (AMD EPYC with AVX2 against the Intel Xeon of the references) about 700 of a 256x256
//! frame's pixels move by one level. `assert_identical_to_reference` demands byte identity on the
//! references' driver and CPU, and on any other machine says so and checks the tolerance instead.

use std::path::PathBuf;

use image::RgbaImage;

#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Largest per-channel difference (0..=255) that still counts as equal.
    pub channel: u8,
    /// Fraction of pixels allowed to exceed `channel`.
    pub pixel_budget: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            channel: 2,
            pixel_budget: 0.005,
        }
    }
}

fn reference_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference"))
}

fn failure_dir() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/target/reference-failures"
    ))
}

fn renderer_file() -> PathBuf {
    reference_dir().join("RENDERER.txt")
}

fn cpu_file() -> PathBuf {
    reference_dir().join("CPU.txt")
}

/// The host CPU's model name (the bench's environment reads it the same way).
pub fn cpu_model() -> String {
    marionette::profiling::environment::cpu_model()
}

/// Why this run cannot reproduce the references bit for bit, or `None` when its driver (`driver`)
/// and CPU are the ones they were made with.
pub fn not_the_references_machine(driver: &str) -> Option<String> {
    let recorded = |path: PathBuf| {
        std::fs::read_to_string(path)
            .unwrap_or_default()
            .trim()
            .to_string()
    };
    let (ref_driver, ref_cpu, cpu) = (recorded(renderer_file()), recorded(cpu_file()), cpu_model());
    if ref_driver != driver {
        Some(format!(
            "the references were made with {ref_driver:?}, this run uses {driver:?}"
        ))
    } else if ref_cpu != cpu {
        Some(format!(
            "the references were made on {ref_cpu:?}, this run is on {cpu:?} (llvmpipe compiles shaders for the CPU it runs on)"
        ))
    } else {
        None
    }
}

/// `actual` equals `tests/reference/{name}.png` pixel for pixel, on the driver and CPU the
/// references were made with. On another machine byte identity cannot hold, so the frame is
/// checked within `Tolerance::default()` instead, and a note on stderr says so and why.
pub fn assert_identical_to_reference(name: &str, actual: &RgbaImage, driver: &str) {
    if blessing() {
        assert_matches_reference(name, actual, driver, Tolerance::default());
        return;
    }
    if let Some(why) = not_the_references_machine(driver) {
        super::note(&format!(
            "{name}: byte identity is checked only on the references' machine; {why}. Checked within the reference tolerance instead."
        ));
        assert_matches_reference(name, actual, driver, Tolerance::default());
        return;
    }
    let reference_path = reference_dir().join(format!("{name}.png"));
    let reference = image::open(&reference_path)
        .unwrap_or_else(|e| panic!("{}: {e}", reference_path.display()))
        .to_rgba8();
    assert_eq!(reference.dimensions(), actual.dimensions(), "{name}: size");
    let differing = reference
        .pixels()
        .zip(actual.pixels())
        .filter(|(r, a)| r != a)
        .count();
    if differing > 0 {
        let actual_path = write_failure(name, "actual", actual);
        panic!(
            "{name}: {differing} pixels differ from the reference, which must be reproduced byte for byte on this machine; actual image at {}",
            actual_path.display()
        );
    }
}

fn blessing() -> bool {
    std::env::var("MARIONETTE_BLESS").is_ok_and(|v| v == "1")
}

/// Compares `actual` with `tests/reference/{name}.png`. `driver` names the driver that rendered
/// it (e.g. "llvmpipe: Mesa 22.3.6 (LLVM 15.0.6)").
pub fn assert_matches_reference(
    name: &str,
    actual: &RgbaImage,
    driver: &str,
    tolerance: Tolerance,
) {
    let reference_path = reference_dir().join(format!("{name}.png"));
    if blessing() {
        std::fs::create_dir_all(reference_dir()).expect("create tests/reference");
        actual.save(&reference_path).expect("write reference");
        std::fs::write(renderer_file(), format!("{driver}\n")).expect("write RENDERER.txt");
        std::fs::write(cpu_file(), format!("{}\n", cpu_model())).expect("write CPU.txt");
        return;
    }
    let recorded = std::fs::read_to_string(renderer_file()).unwrap_or_default();
    let recorded = recorded.trim();
    let driver_note = if recorded == driver {
        String::new()
    } else {
        format!(
            "\nnote: the references were made with {recorded:?}, but this run used {driver:?}; \
             a different Mesa/LLVM can shift pixels. Re-bless with MARIONETTE_BLESS=1 if the change is expected."
        )
    };
    let reference = match image::open(&reference_path) {
        Ok(img) => img.to_rgba8(),
        Err(e) => {
            let actual_path = write_failure(name, "actual", actual);
            panic!(
                "reference {} is missing or unreadable ({e}); the actual image is at {}.\n\
                 Run with MARIONETTE_BLESS=1 to create it after checking the image.{driver_note}",
                reference_path.display(),
                actual_path.display()
            );
        }
    };
    if reference.dimensions() != actual.dimensions() {
        let actual_path = write_failure(name, "actual", actual);
        panic!(
            "{name}: size {:?} differs from the reference's {:?}; actual image at {}{driver_note}",
            actual.dimensions(),
            reference.dimensions(),
            actual_path.display()
        );
    }
    let (width, height) = actual.dimensions();
    let mut diff = RgbaImage::new(width, height);
    let mut bad = 0u64;
    let mut worst = 0u8;
    for (x, y, a) in actual.enumerate_pixels() {
        let r = reference.get_pixel(x, y);
        let delta = (0..4).map(|c| a[c].abs_diff(r[c])).max().unwrap_or(0);
        worst = worst.max(delta);
        if delta > tolerance.channel {
            bad += 1;
            diff.put_pixel(x, y, image::Rgba([255, 0, 255, 255]));
        } else {
            // Faded reference, so the differing pixels stand out in context.
            let g = (u16::from(r[0]) + u16::from(r[1]) + u16::from(r[2])) / 12;
            diff.put_pixel(x, y, image::Rgba([g as u8, g as u8, g as u8, 255]));
        }
    }
    let total = u64::from(width) * u64::from(height);
    let fraction = bad as f64 / total as f64;
    if fraction > tolerance.pixel_budget {
        let actual_path = write_failure(name, "actual", actual);
        let diff_path = write_failure(name, "diff", &diff);
        panic!(
            "{name}: {bad} of {total} pixels ({:.3}%) differ by more than {}/255 (budget {:.3}%), worst {worst}/255.\n\
             actual: {}\ndiff:   {}\nreference: {}{driver_note}",
            fraction * 100.0,
            tolerance.channel,
            tolerance.pixel_budget * 100.0,
            actual_path.display(),
            diff_path.display(),
            reference_path.display()
        );
    }
}

fn write_failure(name: &str, kind: &str, image: &RgbaImage) -> PathBuf {
    let dir = failure_dir();
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("{name}.{kind}.png"));
    let _ = image.save(&path);
    path
}

/// "driverName: driverInfo", the string recorded in RENDERER.txt.
pub fn driver_string(info: &marionette::gpu::DeviceInfo) -> String {
    format!("{}: {}", info.driver_name, info.driver_info)
}

/// The pixels of `a` and `b` (of one size) that differ by more than `channel` in some channel.
pub fn pixels_beyond(a: &RgbaImage, b: &RgbaImage, channel: u8) -> usize {
    assert_eq!(a.dimensions(), b.dimensions(), "images of different sizes");
    a.pixels()
        .zip(b.pixels())
        .filter(|(x, y)| {
            x.0.iter()
                .zip(y.0.iter())
                .any(|(p, q)| p.abs_diff(*q) > channel)
        })
        .count()
}

/// Whether `a` and `b` agree within `tolerance` (at most `pixel_budget` of the pixels beyond
/// `channel`); the count beyond, for the message.
pub fn within_tolerance(a: &RgbaImage, b: &RgbaImage, tolerance: Tolerance) -> (bool, usize) {
    let beyond = pixels_beyond(a, b, tolerance.channel);
    let total = f64::from(a.width()) * f64::from(a.height());
    (beyond as f64 <= tolerance.pixel_budget * total, beyond)
}
