//! `marionette info`: the device, its driver, the limits this project depends on, memory types.

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args, _globals: &super::Globals) -> anyhow::Result<()> {
    anyhow::bail!("info: the gpu layer is not built yet")
}
