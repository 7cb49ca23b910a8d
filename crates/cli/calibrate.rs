//! `skypol calibrate` (not implemented yet).

/// Arguments of `skypol calibrate`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `skypol calibrate`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol calibrate` is not implemented yet")
}
