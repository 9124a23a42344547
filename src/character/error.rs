//! What can be wrong with a character's inputs: a file that does not parse, a rig that does not
//! fit the motion, or files that do not belong together.

use crate::formats::FormatError;
use crate::rig::RigError;

#[derive(Debug, thiserror::Error)]
pub enum CharacterError {
    #[error(transparent)]
    Format(#[from] FormatError),
    #[error(transparent)]
    Rig(#[from] RigError),
    /// Files that parse on their own but do not go together (a weight row missing).
    #[error("{0}")]
    Input(String),
}

pub type CharacterResult<T> = Result<T, CharacterError>;
