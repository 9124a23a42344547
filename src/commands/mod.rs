//! Subcommands. Each file holds a clap `Args` struct and a `run` function.

pub mod info;
pub mod weights;

/// Options shared by every subcommand.
pub struct Globals {
    pub verbose: u8,
}
