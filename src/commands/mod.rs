//! Subcommands. Each file holds a clap `Args` struct and a `run` function.

pub mod export_pinocchio;
pub mod info;
pub mod pose;

/// Options shared by every subcommand.
pub struct Globals {
    pub verbose: u8,
}
