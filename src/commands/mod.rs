//! Subcommands. Each file holds a clap `Args` struct and a `run` function.

pub mod args;
pub mod batch;
pub mod bench;
pub mod capture;
pub mod character;
pub mod convert;
pub mod demo;
pub mod export_gltf;
pub mod export_pinocchio;
pub mod gltf_capture;
pub mod info;
pub mod inspect;
pub mod pose;
pub mod render;
pub mod retarget_args;
pub mod rig;
pub mod skin;
pub mod view;
pub mod weights;
pub mod window;

use marionette::gpu::{ContextOptions, Validation};

/// Options shared by every subcommand.
pub struct Globals {
    pub verbose: u8,
}

/// The GPU options every Vulkan subcommand takes.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct GpuArgs {
    /// Turn on VK_LAYER_KHRONOS_validation (also: MARIONETTE_VALIDATION=1); any message then makes
    /// the run fail after reporting how many there were.
    #[arg(long)]
    pub validate: bool,
    /// Add synchronization validation to --validate (also: MARIONETTE_VALIDATION=sync).
    #[arg(long)]
    pub validate_sync: bool,
    /// Use the first Vulkan device whose name contains this text (case-insensitive).
    #[arg(long, value_name = "SUBSTRING")]
    pub device: Option<String>,
}

impl GpuArgs {
    pub fn validation(&self) -> Validation {
        let env = std::env::var("MARIONETTE_VALIDATION").unwrap_or_default();
        if self.validate_sync || env.eq_ignore_ascii_case("sync") {
            Validation::Synchronization
        } else if self.validate || matches!(env.as_str(), "1" | "true" | "on" | "yes") {
            Validation::On
        } else {
            Validation::Off
        }
    }

    pub fn options(&self) -> ContextOptions {
        ContextOptions {
            validation: self.validation(),
            device: self.device.clone(),
        }
    }
}

/// `WxH`, for every command's `--size` (in the library, where `batch`'s manifest parses it too).
pub use marionette::render::animation::parse_size;

/// With `--validate`, any validation message fails the run (after saying how many there were).
pub fn finish_validation(
    counter: &marionette::gpu::ValidationCounter,
    gpu: &GpuArgs,
) -> anyhow::Result<()> {
    if gpu.validation().enabled() {
        let count = counter.count();
        eprintln!("validation: {count} message(s)");
        if count > 0 {
            anyhow::bail!("the validation layer reported {count} message(s); see the log above");
        }
    }
    Ok(())
}
