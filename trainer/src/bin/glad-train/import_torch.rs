//! `glad-train import-torch`: imports the encoder from a PyTorch state_dict (`.pt` / `.pth`) of
//! the same architecture into a burnpack record.

use std::path::PathBuf;

use anyhow::Result;

// The arguments of `glad-train import-torch`.
#[derive(clap::Args)]
pub struct ImportTorchArgs {
    /// `.pt` / `.pth` file.
    #[arg(long)]
    state_dict: PathBuf,
    /// Nested key holding the state_dict, if any.
    #[arg(long)]
    key: Option<String>,
    /// Output encoder record (burnpack).
    #[arg(long)]
    out: PathBuf,
}

/// Runs `glad-train import-torch`.
pub fn run(a: ImportTorchArgs) -> Result<()> {
    let ImportTorchArgs {
        state_dict,
        key,
        out,
    } = a;
    trainer::torch::import_torch(&state_dict, key.as_deref(), &out)?;
    println!("encoder: {}", out.display());
    Ok(())
}
