//! What several subcommands share: the SE-ANN options (`curves`, `ceiling`, `export`), the splits
//! and fractions of a scoring run (`curves`, `ceiling`), and the heads' input and the ceiling's
//! affordance rows read for a features file (`curves`, `export`).

use anyhow::Result;
use trainer::features::Features;
use trainer::heads::AnnConfig;
use trainer::splits::SplitKind;

/// SE-ANN options shared by `curves` and `export`.
#[derive(clap::Args, Clone)]
pub struct AnnArgs {
    /// SE-ANN hidden units.
    #[arg(long, default_value_t = 1024)]
    hidden: usize,
    /// SE-ANN epochs.
    #[arg(long, default_value_t = 50)]
    epochs: usize,
    /// SE-ANN batch size.
    #[arg(long, default_value_t = 16)]
    batch: usize,
    /// Adadelta learning rate.
    #[arg(long, default_value_t = 0.05)]
    lr: f64,
}

impl AnnArgs {
    /// The SE-ANN configuration of these options, seeded with `seed`.
    pub fn config(&self, seed: u64) -> AnnConfig {
        AnnConfig {
            hidden: self.hidden,
            epochs: self.epochs,
            batch: self.batch,
            lr: self.lr,
            seed,
            ..AnnConfig::default()
        }
    }
}

/// The splits and fractions of D_train a scoring run covers, shared by `curves` and `ceiling`.
#[derive(clap::Args, Clone)]
pub struct ScoringArgs {
    /// Split seed (also seeds the heads).
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Fractions k of k/6 to run (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6")]
    pub sixths: Vec<usize>,
    /// Splits to run.
    #[arg(long, value_delimiter = ',', default_value = "same-road,cross-road")]
    pub splits: Vec<SplitKind>,
}

impl ScoringArgs {
    /// Refuses a fraction k/6 outside 1..=6.
    pub fn checked(self) -> Result<Self> {
        if let Some(k) = self.sixths.iter().find(|&&k| k == 0 || k > 6) {
            anyhow::bail!("--sixths: {k} is not in 1..=6");
        }
        Ok(self)
    }
}

/// The heads' input from a features file: with the merge direction appended (taking it from the
/// source dataset when the file predates `/behavior`), or the image features alone.
pub fn head_input(
    mut f: Features,
    no_direction: bool,
    source: &std::path::Path,
) -> Result<Features> {
    if no_direction {
        return Ok(f);
    }
    if f.behaviors.len() != f.n && source.exists() {
        f.fill_behaviors_from(source)?;
    }
    f.with_direction()
}

/// The ground-truth affordance rows of `source` for the perception ceiling beside the heads fed
/// `f`, checked to be the rows `f` came from; `None`, after printing `missing` with the path, when
/// `source` is not there.
pub fn ceiling_rows(
    source: &std::path::Path,
    f: &Features,
    missing: &str,
) -> Result<Option<Features>> {
    if !source.exists() {
        eprintln!("{missing}: {} not found", source.display());
        return Ok(None);
    }
    let aff = trainer::ceiling::affordance_features(&trainer::data::ImData::open(source)?)?;
    trainer::ceiling::check_rows_match(&aff, f, source)?;
    Ok(Some(aff))
}
