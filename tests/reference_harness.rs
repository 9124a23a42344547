//! The reference-image harness explains itself when a frame does not match: a missing
//! reference fails (never silently created), and a mismatch writes the actual and a difference
//! image and names them. Small images made here, so the checks need no GPU.

mod common;

use common::reference::{Tolerance, assert_matches_reference};
use image::{Rgba, RgbaImage};

fn failure_message(f: impl FnOnce() + std::panic::UnwindSafe) -> String {
    let payload = std::panic::catch_unwind(f).expect_err("the comparison must fail");
    payload
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

#[test]
fn a_missing_reference_fails_and_is_not_created() {
    if std::env::var("MARIONETTE_BLESS").is_ok_and(|v| v == "1") {
        return; // blessing writes references by design
    }
    let name = "harness_self_test_missing";
    let reference =
        std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference"))
            .join(format!("{name}.png"));
    assert!(!reference.exists());
    let image = RgbaImage::from_pixel(8, 8, Rgba([10, 20, 30, 255]));
    let message = failure_message(|| {
        assert_matches_reference(name, &image, "test driver", Tolerance::default())
    });
    assert!(message.contains("missing"), "{message}");
    assert!(message.contains("MARIONETTE_BLESS=1"), "{message}");
    assert!(
        !reference.exists(),
        "a missing reference is never created by a normal run"
    );
}

#[test]
fn a_mismatch_writes_actual_and_diff_images_and_names_them() {
    if std::env::var("MARIONETTE_BLESS").is_ok_and(|v| v == "1") {
        return;
    }
    // tests/reference/first_scene.png is 256x256; a flat image differs almost everywhere.
    let image = RgbaImage::from_pixel(256, 256, Rgba([255, 0, 0, 255]));
    let message = failure_message(|| {
        assert_matches_reference(
            "first_scene",
            &image,
            "some other driver",
            Tolerance::default(),
        )
    });
    for needle in [
        "first_scene.actual.png",
        "first_scene.diff.png",
        "pixels",
        "some other driver",
    ] {
        assert!(message.contains(needle), "{needle:?} in: {message}");
    }
    let dir = std::path::PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/target/reference-failures"
    ));
    let diff = image::open(dir.join("first_scene.diff.png"))
        .expect("diff image written")
        .to_rgba8();
    let magenta = diff.pixels().filter(|p| p.0 == [255, 0, 255, 255]).count();
    assert!(
        magenta > 256 * 256 / 2,
        "differing pixels are marked ({magenta})"
    );
}
