//! `skypol solve` (not implemented yet).

/// Arguments of `skypol solve`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `skypol solve`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol solve` is not implemented yet")
}
