//! Writing frames: every file goes to a temporary name first and is renamed into place, so an
//! interrupted run leaves only complete files; the frame folder is locked for the run.

use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::files::{self, FolderLock, partial_path};

use super::error::{RenderError, RenderResult};
use super::sink::FrameSink;

/// Writes `bytes` to `path` atomically through the one helper every command uses.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> RenderResult<()> {
    files::write_atomic(path, bytes).map_err(|source| RenderError::Output {
        path: path.to_path_buf(),
        source,
    })
}

/// Encodes an RGBA image as PNG and writes it atomically.
///
/// Fast (fdeflate) compression with the Sub filter: several times quicker than the default
/// at a modest size cost, which keeps PNG encoding from dominating a capture (docs/performance.md).
/// The pixels are the same either way; only the compressed bytes differ. Frames are written
/// as RGB: the renderer's alpha is always 1.
pub fn write_png(path: &Path, image: &image::RgbaImage) -> RenderResult<()> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    // Frames are opaque: dropping the alpha channel saves a quarter of the bytes to encode.
    let rgb: Vec<u8> = image
        .as_raw()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut bytes = Vec::with_capacity(rgb.len() / 4);
    PngEncoder::new_with_quality(&mut bytes, CompressionType::Fast, FilterType::Sub)
        .write_image(
            &rgb,
            image.width(),
            image.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| RenderError::Encode {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    write_atomic(path, &bytes)
}

/// The name of output frame `index` inside the output folder.
pub fn frame_file_name(index: usize) -> String {
    format!("frame_{index:05}.png")
}

/// Whether `name` is an output frame's name: `frame_` then five or more digits then `.png`.
pub fn is_frame_file_name(name: &str) -> bool {
    name.len() >= "frame_00000.png".len()
        && name.starts_with("frame_")
        && name.ends_with(".png")
        && name["frame_".len()..name.len() - 4]
            .bytes()
            .all(|b| b.is_ascii_digit())
}

/// The index of a frame file's name (`frame_00042.png` is 42), `None` for any other name.
pub fn frame_index(name: &str) -> Option<usize> {
    if is_frame_file_name(name) {
        name["frame_".len()..name.len() - 4].parse().ok()
    } else {
        None
    }
}

/// GIF frame delays are whole centiseconds: `fps` is rounded to the nearest representable delay
/// (30 fps gives 3 cs, i.e. 33.3 fps on playback; GIF cannot say 3.33 cs).
pub fn gif_delay_centiseconds(fps: f64) -> u16 {
    (100.0 / fps).round().clamp(1.0, u16::MAX as f64) as u16
}

/// Removes `frame_NNNNN.png` files (exactly that pattern) from `dir`, so that a run never
/// leaves frames of an earlier, longer run beside its own. Returns how many it removed.
pub fn remove_earlier_frames(dir: &Path) -> RenderResult<usize> {
    remove_frame_files(dir, |_| true)
}

/// Removes the frame files numbered `first` and up from `dir`: what an earlier, longer run of
/// a split job left past its end.
fn remove_frames_from(dir: &Path, first: usize) -> RenderResult<usize> {
    remove_frame_files(dir, |name| frame_index(name).is_none_or(|i| i >= first))
}

/// Removes the frame files of `dir` whose name `which` accepts.
fn remove_frame_files(dir: &Path, which: impl Fn(&str) -> bool) -> RenderResult<usize> {
    let io = |source| RenderError::Output {
        path: dir.to_path_buf(),
        source,
    };
    let mut removed = 0;
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if is_frame_file_name(&name) && which(&name) && path.is_file() {
            std::fs::remove_file(&path).map_err(|source| RenderError::Output { path, source })?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// What the writer did, for the run's summary.
#[derive(Clone, Debug, Default)]
pub struct WriterStats {
    pub pngs: usize,
    pub gif_frames: usize,
    /// Seconds the worker spent encoding and writing.
    pub encode_seconds: f64,
}

enum Job {
    Frame(usize, image::RgbaImage),
    /// The run was interrupted: write no more, and do not publish the GIF (it would hold only
    /// part of the clip under the final name).
    Abandon,
}

/// Encodes frames on a worker thread, so PNG (and GIF) encoding overlaps rendering.
///
/// The channel holds at most two frames: if encoding is slower than rendering, the renderer
/// waits instead of queueing unbounded memory.
pub struct FrameWriter {
    sender: Option<std::sync::mpsc::SyncSender<Job>>,
    worker: Option<std::thread::JoinHandle<RenderResult<WriterStats>>>,
    /// Held while frames are written; dropped after the worker has finished.
    _lock: Option<FolderLock>,
    /// Added to each frame's index to name its file: the first frame of a part (`spawn_part`).
    index_offset: usize,
}

/// Where the frames go.
#[derive(Clone, Debug)]
pub struct OutputPlan {
    /// Folder for `frame_NNNNN.png`; `None` writes no PNGs.
    pub png_dir: Option<PathBuf>,
    /// Animated GIF path and playback rate.
    pub gif: Option<(PathBuf, f64)>,
}

impl FrameWriter {
    pub fn spawn(plan: OutputPlan) -> RenderResult<FrameWriter> {
        // The GIF first: if its path is unusable, nothing in the frame folder has been touched.
        if let Some((gif, _)) = &plan.gif {
            let parent = gif
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            std::fs::create_dir_all(parent).map_err(|source| RenderError::Output {
                path: parent.to_path_buf(),
                source,
            })?;
            let gif_name = gif.file_name().map(|n| n.to_string_lossy().into_owned());
            report_stale(
                parent,
                files::remove_stale_partials(parent, |n| Some(n) == gif_name.as_deref()),
            )?;
        }
        let gif = match &plan.gif {
            Some((path, fps)) => Some(GifOut::create(path, *fps)?),
            None => None,
        };
        let lock = match &plan.png_dir {
            Some(dir) => match prepare_frame_folder(dir) {
                Ok(lock) => Some(lock),
                Err(e) => {
                    if let Some(gif) = gif {
                        gif.abandon();
                    }
                    return Err(e);
                }
            },
            None => None,
        };
        FrameWriter::start(plan.png_dir.clone(), gif, lock, 0)
    }

    /// Writes frames `frames` of a run of `total` into `dir`, beside the other parts of the
    /// same run: `batch`'s job split by frames (docs/batch.md, "Sharding"). The sink's frame `i`
    /// becomes `frame_{frames.start + i}.png`. The part's own lock keeps a second writer of the
    /// same part out, not the other parts; only frames from `total` on (an earlier, longer
    /// run's) are removed, and only by the last part, so no part removes another's frames.
    pub fn spawn_part(dir: &Path, frames: Range<usize>, total: usize) -> RenderResult<FrameWriter> {
        let io = |source| RenderError::Output {
            path: dir.to_path_buf(),
            source,
        };
        files::prepare_output_folder(dir).map_err(io)?;
        let lock_name = format!(".marionette.{:05}-{:05}.lock", frames.start, frames.end);
        let lock = FolderLock::acquire_named(dir, &lock_name).map_err(io)?;
        let ours = |name: &str| frame_index(name).is_some_and(|i| frames.contains(&i));
        report_stale(dir, files::remove_stale_partials(dir, ours))?;
        if frames.end == total {
            remove_frames_from(dir, total)?;
        }
        FrameWriter::start(Some(dir.to_path_buf()), None, Some(lock), frames.start)
    }

    fn start(
        png_dir: Option<PathBuf>,
        gif: Option<GifOut>,
        lock: Option<FolderLock>,
        index_offset: usize,
    ) -> RenderResult<FrameWriter> {
        let (sender, receiver) = std::sync::mpsc::sync_channel::<Job>(2);
        let worker = std::thread::Builder::new()
            .name("frame writer".into())
            .spawn(move || write_frames(png_dir, gif, receiver))
            .map_err(|source| RenderError::Output {
                path: PathBuf::from("(frame writer thread)"),
                source,
            })?;
        Ok(FrameWriter {
            sender: Some(sender),
            worker: Some(worker),
            _lock: lock,
            index_offset,
        })
    }

    /// Waits for the frames already queued to be written as PNGs, then removes the GIF's
    /// partial file instead of publishing it: an interrupted run's GIF would hold only part of
    /// the clip (README, "Signals").
    pub fn abandon(mut self) -> RenderResult<WriterStats> {
        if let Some(sender) = &self.sender {
            let _ = sender.send(Job::Abandon);
        }
        self.join()
    }

    /// Queues frame `index`; blocks while two frames are already waiting.
    pub fn send(&mut self, index: usize, image: image::RgbaImage) -> RenderResult<()> {
        let sent = self
            .sender
            .as_ref()
            .map(|s| s.send(Job::Frame(index + self.index_offset, image)).is_ok())
            .unwrap_or(false);
        if sent {
            Ok(())
        } else {
            // The worker stopped early: its error says why.
            Err(self
                .join()
                .err()
                .unwrap_or_else(|| RenderError::Input("the frame writer stopped".into())))
        }
    }

    /// Waits for every queued frame to be written and returns the totals.
    pub fn finish(mut self) -> RenderResult<WriterStats> {
        self.join()
    }

    fn join(&mut self) -> RenderResult<WriterStats> {
        self.sender = None;
        match self.worker.take() {
            Some(worker) => worker.join().unwrap_or_else(|_| {
                Err(RenderError::Input(
                    "the frame writer thread panicked".into(),
                ))
            }),
            None => Ok(WriterStats::default()),
        }
    }
}

/// `render` and `demo`: each frame is queued for the writer thread.
impl FrameSink for FrameWriter {
    fn take(&mut self, index: usize, image: image::RgbaImage) -> RenderResult<()> {
        self.send(index, image)
    }
}

impl Drop for FrameWriter {
    fn drop(&mut self) {
        let _ = self.join();
    }
}

/// Locks the frame folder (creating it), then removes what earlier runs left there: partial
/// files of runs that were killed, and frames of an earlier, longer run.
fn prepare_frame_folder(dir: &Path) -> RenderResult<FolderLock> {
    let io = |source| RenderError::Output {
        path: dir.to_path_buf(),
        source,
    };
    files::prepare_output_folder(dir).map_err(io)?;
    let lock = FolderLock::acquire(dir).map_err(io)?;
    report_stale(dir, files::remove_stale_partials(dir, is_frame_file_name))?;
    match remove_earlier_frames(dir)? {
        0 => {}
        removed => eprintln!(
            "note: removed {removed} frame_*.png of an earlier run from {}",
            dir.display()
        ),
    }
    Ok(lock)
}

/// Says which stale partial files were removed from `dir`.
fn report_stale(dir: &Path, removed: std::io::Result<Vec<String>>) -> RenderResult<()> {
    let removed = removed.map_err(|source| RenderError::Output {
        path: dir.to_path_buf(),
        source,
    })?;
    if !removed.is_empty() {
        eprintln!(
            "note: removed {} partial file(s) left in {} by a run that was killed: {}",
            removed.len(),
            dir.display(),
            removed.join(", ")
        );
    }
    Ok(())
}

/// The GIF being written: its encoder over the partial file, the final path, the delay.
struct GifOut {
    encoder: image::codecs::gif::GifEncoder<std::io::BufWriter<std::fs::File>>,
    path: PathBuf,
    partial: PathBuf,
    delay_cs: u16,
}

impl GifOut {
    /// Creates the partial file now, so that a bad GIF path fails before any frame is rendered.
    fn create(path: &Path, fps: f64) -> RenderResult<GifOut> {
        use image::codecs::gif::{GifEncoder, Repeat};
        if path.is_dir() {
            return Err(RenderError::Output {
                path: path.to_path_buf(),
                source: std::io::Error::new(
                    std::io::ErrorKind::IsADirectory,
                    "is a folder; --gif takes a file name such as walk.gif",
                ),
            });
        }
        let partial = partial_path(path);
        let file = std::fs::File::create(&partial).map_err(|source| RenderError::Output {
            path: path.to_path_buf(),
            source,
        })?;
        // Speed 10 of 1..=30 is the gif crate's default quantiser setting: good colours for
        // the shaded gradients at a cost the worker thread hides behind rendering.
        let mut encoder = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 10);
        if let Err(e) = encoder.set_repeat(Repeat::Infinite) {
            let _ = std::fs::remove_file(&partial);
            return Err(RenderError::Encode {
                path: path.to_path_buf(),
                message: e.to_string(),
            });
        }
        Ok(GifOut {
            encoder,
            path: path.to_path_buf(),
            partial,
            delay_cs: gif_delay_centiseconds(fps),
        })
    }

    fn add(&mut self, image: image::RgbaImage) -> RenderResult<()> {
        let delay = image::Delay::from_numer_denom_ms(u32::from(self.delay_cs) * 10, 1);
        self.encoder
            .encode_frame(image::Frame::from_parts(image, 0, 0, delay))
            .map_err(|e| RenderError::Encode {
                path: self.path.clone(),
                message: e.to_string(),
            })
    }

    /// Writes the trailer and renames the finished file into place.
    fn finish(self) -> RenderResult<()> {
        let GifOut {
            encoder,
            path,
            partial,
            ..
        } = self;
        // Dropping the encoder writes the GIF trailer.
        drop(encoder);
        std::fs::rename(&partial, &path).map_err(|source| {
            let _ = std::fs::remove_file(&partial);
            RenderError::Output { path, source }
        })
    }

    /// Gives up: the partial file is removed.
    fn abandon(self) {
        let partial = self.partial.clone();
        drop(self);
        let _ = std::fs::remove_file(partial);
    }
}

fn write_frames(
    png_dir: Option<PathBuf>,
    mut gif: Option<GifOut>,
    receiver: std::sync::mpsc::Receiver<Job>,
) -> RenderResult<WriterStats> {
    let mut stats = WriterStats::default();
    let result = (|| {
        for job in receiver {
            let Job::Frame(index, image) = job else {
                return Ok(false);
            };
            let started = std::time::Instant::now();
            if let Some(dir) = &png_dir {
                write_png(&dir.join(frame_file_name(index)), &image)?;
                stats.pngs += 1;
            }
            if let Some(gif) = &mut gif {
                gif.add(image)?;
                stats.gif_frames += 1;
            }
            stats.encode_seconds += started.elapsed().as_secs_f64();
        }
        Ok(true)
    })();
    match (result, gif) {
        (Ok(true), Some(gif)) => gif.finish()?,
        (Ok(false), Some(gif)) => gif.abandon(),
        (Ok(_), None) => {}
        (Err(e), gif) => {
            if let Some(gif) = gif {
                gif.abandon();
            }
            return Err(e);
        }
    }
    Ok(stats)
}
