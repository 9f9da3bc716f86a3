//! `glad-train checksums`: rewrites DIR/SHA256SUMS over every file under DIR (after adding to a
//! shipped directory) and prints how many files it lists.

use std::path::PathBuf;

use anyhow::Result;

// The arguments of `glad-train checksums`.
#[derive(clap::Args)]
pub struct ChecksumsArgs {
    /// The directory.
    dir: PathBuf,
}

/// Runs `glad-train checksums`.
pub fn run(a: ChecksumsArgs) -> Result<()> {
    let n = trainer::ship::write_all_checksums(&a.dir)?;
    println!("{}: {n} files", a.dir.join("SHA256SUMS").display());
    Ok(())
}
