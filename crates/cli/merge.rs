//! `skypol merge` (not implemented yet).

/// Arguments of `skypol merge`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `skypol merge`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol merge` is not implemented yet")
}
