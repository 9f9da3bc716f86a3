//! What pretraining optimises: the weights of its three targets (segmentation, the affordance
//! regression, the optional merge label) and whether the affordance head sees the merge direction.
//! One record, kept in the run's options (`state.toml`, checked on `--resume`) and in the
//! encoder's provenance (`encoder.toml`); a record from before a field existed reads as the
//! authors' objective.

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

/// The pretraining objective.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Objective {
    /// Weight of the merge-label loss beside segmentation and affordances (0 = the authors'
    /// objective, no label).
    #[serde(default)]
    pub label_weight: f64,
    /// Weight of the segmentation loss (1 = the authors'; 0 = affordances only, no decoder).
    #[serde(default = "unit_weight")]
    pub segmentation_weight: f64,
    /// Weight of the affordance regression loss (1 = the authors').
    #[serde(default = "unit_weight")]
    pub affordance_weight: f64,
    /// The affordance head takes the merge direction beside the features (false = the authors').
    #[serde(default)]
    pub affordance_direction: bool,
}

/// The authors' weight of a loss term, for records made before the weights existed.
fn unit_weight() -> f64 {
    1.0
}

impl Default for Objective {
    /// The authors': segmentation + affordances, weights 1 and 1, no label, no direction.
    fn default() -> Self {
        Self {
            label_weight: 0.0,
            segmentation_weight: 1.0,
            affordance_weight: 1.0,
            affordance_direction: false,
        }
    }
}

impl Objective {
    /// Checks the weights: finite, ≥ 0, and something to train the encoder on.
    pub fn check(&self) -> Result<()> {
        for (flag, w) in [
            ("--segmentation-weight", self.segmentation_weight),
            ("--affordance-weight", self.affordance_weight),
            ("--label-weight", self.label_weight),
        ] {
            if !(w >= 0.0 && w.is_finite()) {
                bail!("pretrain: {flag} must be a finite number ≥ 0 (got {w})");
            }
        }
        if self.segmentation_weight == 0.0
            && self.affordance_weight == 0.0
            && self.label_weight == 0.0
        {
            bail!("pretrain: every loss weight is 0: nothing to train the encoder on");
        }
        Ok(())
    }

    /// Whether the segmentation decoder is in the graph.
    pub fn segments(&self) -> bool {
        self.segmentation_weight > 0.0
    }

    /// Whether the merge-label head is in the graph.
    pub fn labels(&self) -> bool {
        self.label_weight > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_checked() {
        assert!(Objective::default().check().is_ok());
        let none = Objective {
            segmentation_weight: 0.0,
            affordance_weight: 0.0,
            ..Default::default()
        };
        assert!(none
            .check()
            .unwrap_err()
            .to_string()
            .contains("every loss weight is 0"));
        let nan = Objective {
            affordance_weight: f64::NAN,
            ..Default::default()
        };
        assert!(nan
            .check()
            .unwrap_err()
            .to_string()
            .contains("--affordance-weight"));
    }
}
