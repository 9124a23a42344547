//! Files on disk, below every other layer: atomic writes, the temporary names they use, and the
//! lock that keeps two runs out of one output folder (docs/formats.md, "Output files").
//!
//! Every command that writes a file goes through [`write_atomic`] or the same temporary names,
//! so that an interrupted, killed or failed run never leaves a half-written file under a final
//! name.

mod atomic;
mod lock;
mod paths;

pub use atomic::{
    PartialName, partial_path, remove_stale_partials, write_atomic, write_atomic_creating_folder,
};
pub use lock::FolderLock;
pub use paths::{is_same_file, normalised, prepare_output_folder};
