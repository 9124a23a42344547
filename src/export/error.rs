//! What can go wrong writing an export: a file name that names no format, an asset its
//! container cannot hold, or a file that cannot be written.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The output's extension names no glTF form.
    #[error(
        "{path}: expected a file name ending in .glb (binary glTF) or .gltf (JSON with a .bin beside it)"
    )]
    Extension { path: PathBuf },
    #[error("cannot encode {path}: {message}")]
    Encode { path: PathBuf, message: String },
    #[error("cannot write {path}")]
    Output {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

pub type ExportResult<T> = Result<T, ExportError>;
