//! Checks on output paths made before any work: an output that is an input, a folder that is
//! a file.

use std::path::{Path, PathBuf};

/// Whether `a` and `b` name the same file: the same inode when both exist, otherwise the same
/// absolute, lexically normalised path. `skin --out x.obj --mesh x.obj` is caught either way.
pub fn is_same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        return ma.dev() == mb.dev() && ma.ino() == mb.ino();
    }
    normalised(a) == normalised(b)
}

/// `path` made absolute and lexically normalised (no `.`, no `..`), without touching the disk:
/// the key `batch` compares output folders by before any of them exists.
pub fn normalised(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut out = PathBuf::new();
    for part in absolute.components() {
        match part {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Creates the output folder `dir` (and its parents). A path that exists as a file is refused
/// with that said, not with the system's "File exists".
pub fn prepare_output_folder(dir: &Path) -> std::io::Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            format!(
                "{} is a file, not a folder; --out takes the folder the frames go in",
                dir.display()
            ),
        ));
    }
    std::fs::create_dir_all(dir)
}

#[cfg(test)]
mod tests {
    use super::is_same_file;
    use std::path::Path;

    #[test]
    fn the_same_file_is_recognised_through_dots_and_links() {
        assert!(is_same_file(
            Path::new("/nonexistent/a/../b.obj"),
            Path::new("/nonexistent/./b.obj")
        ));
        assert!(!is_same_file(
            Path::new("/nonexistent/a.obj"),
            Path::new("/nonexistent/b.obj")
        ));
        let here = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
        let there = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/../Cargo.toml");
        assert!(is_same_file(&here, &there));
    }
}
