//! `glad make-town`: writes the built-in town's OpenDRIVE and POI files into a folder.

use std::path::PathBuf;

use anyhow::{Context, Result};

/// Options of `glad make-town`.
#[derive(clap::Args)]
pub struct MakeTownArgs {
    /// Output folder.
    #[arg(long, default_value = "maps")]
    out_dir: PathBuf,
}

/// Runs `glad make-town`.
pub fn run(a: MakeTownArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("cannot create {}", a.out_dir.display()))?;
    let spec = glad::map::town::TownSpec::default();
    for (name, text) in [
        ("glad-town.xodr", glad::map::town::generate(&spec)),
        ("glad-town.pois.toml", glad::map::town::pois_toml()),
    ] {
        let path = a.out_dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
