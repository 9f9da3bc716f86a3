//! How a trip through traffic prices the estimates it makes: the options `glad sim full` and
//! `glad plan --estimator` share, and the world calibration a bundle brings to that pricing.

use anyhow::Result;
use glad::estimator::bundle::EstimatorBundle;
use glad::estimator::world_calibration::WorldCalibration;
use glad::planner::safety::RiskPricing;

/// The pricing options of a trip through traffic.
#[derive(clap::Args)]
pub struct PricingArgs {
    /// How an estimate is priced: `posterior` — the estimator's P(unsafe) mapped to the world's
    /// merges by its world calibration (`glad sim calibrate`), or else moved from its training
    /// prior to the world's share of unsafe merges (a contact, or another body within 1.0 m)
    /// (`--merge-unsafe-prior`), at the collision cost (150 a percent); `authors` — μ as
    /// estimated, at 500 a percent.
    #[arg(long, value_enum, default_value = "posterior")]
    pub pricing: RiskPricing,
    /// How a merge not yet looked at is priced under the posterior pricing: `look-ahead` — what
    /// looking at it will cost in expectation, E[min(P̂ · 15000, the detour from there)] over what
    /// the method's perception forecasts for the world's merges; `share` — the world
    /// calibration's unsafe share (free without one); `free` — μ = 1, as the paper's Algorithm 1
    /// starts (the authors' pricing always).
    #[arg(long, value_enum, default_value = "look-ahead")]
    pub unseen: glad::planner::UnseenPricing,
    /// The world's share of unsafe merges (default: measured at 120 vehicles).
    #[arg(long, default_value_t = glad::sim::MERGE_UNSAFE_SHARE_120)]
    pub merge_unsafe_prior: f64,
    /// Price of one percent of merge risk in the planning objective, overriding the pricing's
    /// own (posterior: 150; authors: 500; the paper's Eq. 1: 5).
    #[arg(long)]
    pub risk_per_percent: Option<u32>,
}

impl PricingArgs {
    /// The price of one percent of merge risk: the option, or the pricing's own.
    pub fn risk_per_percent(&self) -> u32 {
        self.risk_per_percent
            .unwrap_or(self.pricing.default_risk_per_percent())
    }

    /// Refuses a prior that is not a share.
    pub fn check(&self) -> Result<()> {
        anyhow::ensure!(
            (0.0..1.0).contains(&self.merge_unsafe_prior),
            "--merge-unsafe-prior {}: a share in [0, 1)",
            self.merge_unsafe_prior
        );
        Ok(())
    }

    /// A bundle's world calibration for this map, traffic and seed (an error when it was fitted
    /// for another bundle or world, or on this seed), and with the posterior pricing a line on
    /// stderr saying how the bundle's estimates are priced (none when `quiet`).
    pub fn world_calibration(
        &self,
        map: &glad::map::Map,
        vehicles: usize,
        seed: u64,
        bundle: Option<&EstimatorBundle>,
        quiet: bool,
    ) -> Result<Option<WorldCalibration>> {
        let Some(b) = bundle else { return Ok(None) };
        let c = b.world_calibration((&map.name, vehicles), seed)?;
        self.note_calibration(b, c.as_ref(), quiet);
        Ok(c)
    }

    /// With the posterior pricing, a line on stderr saying how `bundle`'s estimates are priced
    /// with its world calibration `c` ([`glad::report::pricing_note`]); none when `quiet`.
    pub fn note_calibration(
        &self,
        bundle: &EstimatorBundle,
        c: Option<&WorldCalibration>,
        quiet: bool,
    ) {
        if self.pricing == RiskPricing::Posterior && !quiet {
            eprintln!(
                "{}",
                glad::report::pricing_note(bundle, c, self.merge_unsafe_prior)
            );
        }
    }
}
