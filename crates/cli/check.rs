//! `skypol check` (not implemented yet).

/// Arguments of `skypol check`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `skypol check`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol check` is not implemented yet")
}
