//! `skypol reproduce table1, figure5, figure6`.

/// Runs one of table1, figure5, figure6.
pub fn run(args: &super::Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol reproduce {}` is not implemented yet", args.what)
}
