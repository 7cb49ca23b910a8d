//! `skypol run` (not implemented yet).

/// Arguments of `skypol run`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `skypol run`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol run` is not implemented yet")
}
