//! The motion-capture inputs every character command shares: `--asf S.asf --amc M.amc`, or
//! `--bvh M.bvh` (skeleton and motion in one, read as the same ASF/AMC model; docs/formats.md,
//! "BVH"). Loading lives here so that `render`, `skin`, `view`, `pose`, `export-gltf`,
//! `export-pinocchio` and `rig` read a capture the same way.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use marionette::formats::amc::Amc;
use marionette::formats::asf::Asf;
use marionette::formats::bvh::Bvh;
use marionette::rig::bvh::{acclaim_from_bvh, guess_meters_per_unit};
use marionette::rig::motion::DEFAULT_SOURCE_FPS;

/// A capture as read: the skeleton, the motion when one was named, and the rate the file
/// records (a BVH's `Frame Time`; AMC files record none).
pub struct Capture {
    pub asf: Asf,
    pub amc: Option<Amc>,
    pub recorded_fps: Option<f64>,
}

impl Capture {
    /// The source rate: `--source-fps` when given, else the file's, else CMU's 120.
    pub fn source_fps(&self, given: Option<f64>) -> f64 {
        given.or(self.recorded_fps).unwrap_or(DEFAULT_SOURCE_FPS)
    }
}

/// Reads `--asf` (and `--amc`), or `--bvh`; prints the readers' warnings on stderr.
/// `bvh_scale` is metres per BVH unit (default: guessed from the rest height).
pub fn load_capture(
    asf: Option<&Path>,
    amc: Option<&Path>,
    bvh: Option<&Path>,
    bvh_scale: Option<f64>,
) -> anyhow::Result<Capture> {
    let capture = match (asf, bvh) {
        (Some(asf_path), None) => {
            let asf = Asf::load(asf_path).context("reading the skeleton (--asf)")?;
            let amc = match amc {
                Some(path) => Some(Amc::load(path, &asf).context("reading the motion (--amc)")?),
                None => None,
            };
            Capture {
                asf,
                amc,
                recorded_fps: None,
            }
        }
        (None, Some(path)) => {
            if let Some(s) = bvh_scale
                && !(s.is_finite() && s > 0.0)
            {
                bail!("--bvh-scale: expected a positive number of metres per BVH unit, found {s}");
            }
            let bvh = Bvh::load(path).context("reading the skeleton and motion (--bvh)")?;
            let unit = bvh_scale.unwrap_or_else(|| guess_meters_per_unit(&bvh).0);
            let (mut asf, amc) = acclaim_from_bvh(&bvh, Some(unit));
            asf.warnings.splice(0..0, bvh.warnings.iter().cloned());
            Capture {
                asf,
                amc: Some(amc),
                recorded_fps: Some(bvh.frame_rate()),
            }
        }
        (Some(_), Some(_)) => {
            bail!("--bvh holds the skeleton and the motion: it replaces --asf and --amc")
        }
        (None, None) => bail!("expected a capture: --asf S.asf --amc M.amc, or --bvh M.bvh"),
    };
    Ok(capture)
}

/// `--bvh` and `--bvh-scale`, for the commands whose ASF/AMC flags are their own.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct BvhArgs {
    /// A BVH clip: skeleton and motion in one, in place of --asf and --amc (docs/formats.md,
    /// "BVH"). Its Frame Time gives the source rate.
    #[arg(long, value_name = "M.bvh", conflicts_with_all = ["asf", "amc"])]
    pub bvh: Option<PathBuf>,
    /// Metres per BVH unit (BVH has no units; default: the unit that makes the rest pose a
    /// person's height).
    #[arg(long, value_name = "METRES", requires = "bvh")]
    pub bvh_scale: Option<f64>,
}

impl BvhArgs {
    /// Reads the capture with `--asf` and `--amc` beside these flags, as `load_capture` does.
    pub fn load_with(&self, asf: Option<&Path>, amc: Option<&Path>) -> anyhow::Result<Capture> {
        load_capture(asf, amc, self.bvh.as_deref(), self.bvh_scale)
    }
}
