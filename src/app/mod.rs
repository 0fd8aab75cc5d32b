//! The desktop app (being written).

/// Opens the app.
pub fn run(_args: crate::cli::AppArgs) -> anyhow::Result<()> {
    anyhow::bail!("the desktop app is not built yet; use the sub-commands (gonio --help)")
}
