//! Errors of the render layer: what went wrong in the GPU, in an input file, or in the output.

use std::path::PathBuf;

use crate::formats::FormatError;
use crate::gpu::GpuError;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error(transparent)]
    Format(#[from] FormatError),
    #[error(transparent)]
    Rig(#[from] crate::rig::RigError),
    #[error(transparent)]
    Character(#[from] crate::character::CharacterError),
    #[error("interrupted after {frames} complete frame(s)")]
    Interrupted { frames: usize },
    #[error("cannot write {path}")]
    Output {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot encode {path}: {message}")]
    Encode { path: PathBuf, message: String },
    #[error("{0}")]
    Input(String),
    /// The window or its event loop (`marionette view`).
    #[error("{0}")]
    Window(String),
}

pub type RenderResult<T> = Result<T, RenderError>;
