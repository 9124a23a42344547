//! The flags of driving a rig fitted for another skeleton (docs/math.md §11), kept apart from
//! `args.rs` and flattened into the character inputs.

use std::path::PathBuf;

/// `--print-joint-map` and `--feet`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct RetargetArgs {
    /// For a rig fitted for another skeleton: write the inferred joint correspondence to FILE,
    /// in the format `--joint-map` reads (`target_joint source_bone` lines, docs/math.md §11.2),
    /// to edit and pass back.
    #[arg(long, value_name = "FILE")]
    pub print_joint_map: Option<PathBuf>,
    /// For a rig fitted for another skeleton: `plant` holds each foot still on the floor while
    /// the capture's foot is planted (two-bone IK on the leg, docs/math.md §11.5); `free` leaves
    /// the feet where the clip's leg directions put them.
    #[arg(long, value_enum, default_value_t)]
    pub feet: FeetArg,
}

/// `--feet`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FeetArg {
    /// The feet follow the clip's leg directions and may slide.
    Free,
    /// The feet are held on the floor during the capture's foot contacts.
    #[default]
    Plant,
}

impl FeetArg {
    pub fn feet(self) -> marionette::rig::plant::Feet {
        match self {
            FeetArg::Free => marionette::rig::plant::Feet::Free,
            FeetArg::Plant => marionette::rig::plant::Feet::Plant,
        }
    }
}
