//! `skypol simulate` (not implemented yet).

/// Arguments of `skypol simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `skypol simulate`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol simulate` is not implemented yet")
}
