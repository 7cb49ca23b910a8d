//! `skypol reproduce table2, table3, figure7, figure8`.

/// Runs one of table2, table3, figure7, figure8.
pub fn run(args: &super::Args) -> anyhow::Result<()> {
    anyhow::bail!("`skypol reproduce {}` is not implemented yet", args.what)
}
