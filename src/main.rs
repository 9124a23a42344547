//! The `marionette` command line: one subcommand per file under `src/commands/`, each a thin
//! layer over the library. Errors are reported with their context chain and exit code 1.

mod commands;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "marionette",
    version,
    about = "Offscreen Vulkan renderer for skeletal animation"
)]
struct Cli {
    /// More detail on stderr (repeat for more).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Show the chosen Vulkan device, the limits marionette depends on, and the memory types.
    Info(commands::info::Args),
    /// Render the built-in character's walk (no input files): out/demo/frame_*.png and demo.gif.
    Demo(Box<commands::demo::Args>),
    /// Render a mesh rigged by `rig` (or by Pinocchio) animated by an AMC clip to PNG frames (and a GIF).
    Render(Box<commands::render::Args>),
    /// Write the mesh skinned at one AMC frame as OBJ (CPU reference, or --gpu).
    Skin(Box<commands::skin::Args>),
    /// Print every joint position per frame (CSV or JSON), optionally adapted to a fitted skeleton.
    Pose(commands::pose::Args),
    /// Write the rigged, animated character as glTF 2.0 (.glb, or .gltf with a .bin).
    ExportGltf(Box<commands::export_gltf::Args>),
    /// Write the ASF rest pose as a Pinocchio input skeleton, with its joint map.
    ExportPinocchio(commands::export_pinocchio::Args),
    /// Fit a skeleton into a mesh and weight it: skeleton.out, attachment.out, joint_names.txt.
    Rig(commands::rig::Args),
    /// Compute bone heat weights for a mesh and a fitted skeleton (writes attachment.out).
    Weights(commands::weights::Args),
    /// Measure the palette upload strategies side by side (docs/profiling.md).
    Bench(Box<commands::bench::Args>),
    /// Show the character in a window, through a real swapchain (docs/viewer.md); the same
    /// inputs and look flags as `render`, the demo character without input files.
    View(Box<commands::view::Args>),
    /// Render the jobs of a manifest (jobs.toml), or this task's share of a job array, with
    /// resume (docs/batch.md).
    Batch(Box<commands::batch::Args>),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let globals = commands::Globals {
        verbose: cli.verbose,
    };
    let result = match cli.command {
        Command::Info(args) => commands::info::run(args, &globals),
        Command::Demo(args) => commands::demo::run(*args, &globals),
        Command::Render(args) => commands::render::run(*args, &globals),
        Command::Skin(args) => commands::skin::run(*args, &globals),
        Command::Pose(args) => commands::pose::run(args, &globals),
        Command::ExportGltf(args) => commands::export_gltf::run(*args, &globals),
        Command::ExportPinocchio(args) => commands::export_pinocchio::run(args, &globals),
        Command::Rig(args) => commands::rig::run(args, &globals),
        Command::Weights(args) => commands::weights::run(args, &globals),
        Command::Bench(args) => commands::bench::run(*args, &globals),
        Command::View(args) => commands::view::run(*args, &globals),
        Command::Batch(args) => commands::batch::run(*args, &globals),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
