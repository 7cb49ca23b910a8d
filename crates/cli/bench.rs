//! `skypol bench` (not implemented yet).

/// Arguments of `skypol bench`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `skypol bench`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol bench` is not implemented yet")
}
