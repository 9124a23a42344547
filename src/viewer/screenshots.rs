//! Which presented frames are saved, and where: `--screenshot-at K=path` (the tests) and `P`
//! (the next `view_NNNNN.png` in `--screenshot-dir`). Each is read back from its swapchain
//! image and written through the atomic-write helper (docs/viewer.md, "Test-only flags").

use std::path::{Path, PathBuf};

use crate::render::output::write_atomic;
use crate::render::{RenderError, RenderResult};

/// A frame to save.
#[derive(Clone, Debug, PartialEq)]
pub struct Shot {
    pub path: PathBuf,
    /// Asked for by `P`: counts as taken once it is saved.
    by_key: bool,
}

#[derive(Debug)]
pub struct Screenshots {
    /// `--screenshot-at`: presented frame K to the path.
    at: Vec<(usize, PathBuf)>,
    /// Where `P` saves.
    dir: PathBuf,
    /// `P` screenshots saved so far.
    taken: usize,
    /// `P` was pressed: the next presented frame is saved.
    requested: bool,
}

impl Screenshots {
    pub fn new(at: Vec<(usize, PathBuf)>, dir: PathBuf) -> Screenshots {
        Screenshots {
            at,
            dir,
            taken: 0,
            requested: false,
        }
    }

    /// `P`: saves the next presented frame.
    pub fn request(&mut self) {
        self.requested = true;
    }

    /// Where presented frame `index` is saved, if it is: a `--screenshot-at` path, or the next
    /// view_NNNNN.png after `P`.
    pub fn for_frame(&self, index: usize) -> Option<Shot> {
        if let Some((_, path)) = self.at.iter().find(|(k, _)| *k == index) {
            return Some(Shot {
                path: path.clone(),
                by_key: false,
            });
        }
        self.requested.then(|| Shot {
            path: self.dir.join(format!("view_{:05}.png", self.taken + 1)),
            by_key: true,
        })
    }

    /// Writes `image` for `shot`, and counts a `P` screenshot as taken.
    pub fn save(&mut self, shot: &Shot, image: &image::RgbaImage) -> RenderResult<()> {
        save_screenshot(&shot.path, image)?;
        if shot.by_key {
            self.requested = false;
            self.taken += 1;
        }
        Ok(())
    }
}

/// Encodes a screenshot in the format its extension names (as `image::save` would) and writes
/// it through the atomic-write helper, so an interrupted run never leaves half a file.
fn save_screenshot(path: &Path, image: &image::RgbaImage) -> RenderResult<()> {
    let encode = |e: image::ImageError| RenderError::Encode {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let format = image::ImageFormat::from_path(path).map_err(encode)?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.write_to(&mut bytes, format).map_err(encode)?;
    write_atomic(path, bytes.get_ref())
}

#[cfg(test)]
mod tests {
    use super::Screenshots;
    use std::path::PathBuf;

    #[test]
    fn a_listed_frame_keeps_its_path_and_p_numbers_the_saved_ones() {
        let mut shots = Screenshots::new(vec![(5, PathBuf::from("five.png"))], "dir".into());
        assert_eq!(shots.for_frame(4), None);
        assert_eq!(shots.for_frame(5).unwrap().path, PathBuf::from("five.png"));
        shots.request();
        let first = shots.for_frame(6).unwrap();
        assert_eq!(first.path, PathBuf::from("dir/view_00001.png"));
        // The listed frame wins over `P`, which waits for the next frame.
        assert_eq!(shots.for_frame(5).unwrap().path, PathBuf::from("five.png"));
        let dir = std::env::temp_dir().join(format!("marionette-shots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let saved = super::Shot {
            path: dir.join("view_00001.png"),
            by_key: true,
        };
        shots.save(&saved, &image::RgbaImage::new(2, 3)).unwrap();
        assert_eq!(shots.for_frame(7), None, "taken: nothing more is asked");
        shots.request();
        assert_eq!(
            shots.for_frame(7).unwrap().path,
            PathBuf::from("dir/view_00002.png")
        );
        let back = image::open(dir.join("view_00001.png")).unwrap();
        assert_eq!((back.width(), back.height()), (2, 3));
        std::fs::remove_dir_all(&dir).ok();
    }
}
