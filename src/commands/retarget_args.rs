//! The flags of driving a rig fitted for another skeleton (docs/math.md §11), kept apart from
//! `args.rs` and flattened into the character inputs.

use std::path::PathBuf;

/// `--print-joint-map`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct RetargetArgs {
    /// For a rig fitted for another skeleton: write the inferred joint correspondence to FILE,
    /// in the format `--joint-map` reads (`target_joint source_bone` lines, docs/math.md §11.2),
    /// to edit and pass back.
    #[arg(long, value_name = "FILE")]
    pub print_joint_map: Option<PathBuf>,
}
