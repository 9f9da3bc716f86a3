//! `glad map`: a map's summary (text or JSON), its ASP facts, a bird's-eye picture.

use std::path::PathBuf;

use anyhow::Result;
use glad::map::Map;

/// Options of `glad map`.
#[derive(clap::Args)]
pub struct MapArgs {
    /// OpenDRIVE file (default: the built-in town).
    #[arg(long)]
    map: Option<PathBuf>,
    /// Write a bird's-eye PNG of the map here.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Print the ASP facts of the lane graph (lane, leftof, lturn, rturn, passsignal, next).
    #[arg(long)]
    facts: bool,
}

/// Runs `glad map`.
pub fn run(a: MapArgs) -> Result<()> {
    let map = Map::load_or_builtin(a.map.as_deref())?;
    if a.facts {
        print!("{}", glad::map::facts::asp_facts(&map.graph));
        return Ok(());
    }
    let summary = map.summary();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{}", glad::report::map_summary(&map, &summary));
    }
    if let Some(png) = a.png {
        glad::picture::draw_map(&map, &png, 2000)?;
        eprintln!("wrote {}", png.display());
    }
    Ok(())
}
