//! `skypol render` (not implemented yet).

/// Arguments of `skypol render`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `skypol render`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol render` is not implemented yet")
}
