//! `skypol reproduce` (not implemented yet).

/// Arguments of `skypol reproduce`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `skypol reproduce`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol reproduce` is not implemented yet")
}
