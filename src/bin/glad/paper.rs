//! `glad paper`: the authors' reference numbers of `glad::paper` — F1 per head and split with the
//! learning curves, Fig. 5 per method and λ, Table I per method — as a readable table, or as JSON
//! with stable keys for other tools (`--json`).

use anyhow::Result;

/// Options of `glad paper`.
#[derive(clap::Args)]
pub struct PaperArgs {
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs `glad paper`.
pub fn run(a: PaperArgs) -> Result<()> {
    let r = glad::paper::reference();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        print!("{}", glad::report::paper_tables(&r));
    }
    Ok(())
}
