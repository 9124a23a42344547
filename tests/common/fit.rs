//! Figures of a fitted skeleton against a reference one, shared by the rig tests.

use marionette::formats::pinocchio::FittedJoint;

/// (mean, max, index of the max) joint error as a fraction of `height`: the issue's
/// "distance to the true joint, divided by the mesh's height".
pub fn joint_errors(
    fitted: &[FittedJoint],
    reference: &[FittedJoint],
    height: f64,
) -> (f64, f64, usize) {
    assert_eq!(fitted.len(), reference.len());
    let e: Vec<f64> = fitted
        .iter()
        .zip(reference)
        .map(|(a, b)| a.position.distance(b.position) / height)
        .collect();
    let (worst, max) = e
        .iter()
        .copied()
        .enumerate()
        .fold((0, 0.0), |a, (i, v)| if v > a.1 { (i, v) } else { a });
    (e.iter().sum::<f64>() / e.len() as f64, max, worst)
}

/// Where a test that draws a docs picture writes `docs/NAME`: there itself with
/// `MARIONETTE_BLESS=1` (the command the docs cite remakes it), otherwise Cargo's scratch
/// folder for integration tests (`target/tmp/docs-pictures/NAME`, overwritten by the next run),
/// so that a test run leaves the tree as it was.
pub fn docs_picture_path(name: &str) -> std::path::PathBuf {
    if std::env::var("MARIONETTE_BLESS").is_ok_and(|v| v == "1") {
        return std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("docs")
            .join(name);
    }
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("docs-pictures");
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    dir.join(name)
}

/// What `fit::picture::front_view` promises of a picture, read back from `path`: a PNG `size`
/// pixels square with the spheres (blue), the graph (orange), the bones (red) and the joints
/// (near black) drawn (docs/rigging.md, "Medial spheres and graph"), and everything inside
/// the frame: the outermost rows and columns are the background.
pub fn assert_front_view_png(path: &std::path::Path, size: u32) {
    let image = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    assert_eq!(image.dimensions(), (size, size), "{}", path.display());
    for (what, colour) in [
        ("spheres", [68, 119, 170]),
        ("graph", [238, 119, 51]),
        ("bones", [170, 20, 60]),
        ("joints", [20, 20, 20]),
    ] {
        let count = image.pixels().filter(|p| p.0 == colour).count();
        assert!(count > 0, "no {what} pixel in {}", path.display());
    }
    let background = [250, 250, 250];
    for i in 0..size {
        for (x, y) in [(i, 0), (i, size - 1), (0, i), (size - 1, i)] {
            assert_eq!(
                image.get_pixel(x, y).0,
                background,
                "({x}, {y}) of {}",
                path.display()
            );
        }
    }
}
