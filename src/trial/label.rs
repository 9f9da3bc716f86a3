//! The labelling function of a merge: the one place that turns what was seen while a merge was
//! watched ([`MergeMonitor`]) into its label. The dataset's trials, the world-drawn collection,
//! the full simulation's merge watches, its oracle and `glad sim calibrate` all call
//! [`MergeRule::labels`], and a dataset stores the rule it was labelled with
//! ([`MergeRule::describe`]) so that an estimator trained on it is only used where merges are
//! labelled alike.

use serde::{Deserialize, Serialize};

use super::monitor::MergeMonitor;

/// Which rule turns a trial's outcome into its label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LabelRule {
    /// The paper: a collision, or another body within `near_miss_m` of the ego's.
    Paper,
    /// The authors' code: a collision, or another vehicle's centre within `centre_rule_m`.
    Centre5m,
}

/// How a watched merge is labelled: which rule decides, its two distances, and how long the
/// merge is watched from its beginning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MergeRule {
    /// The rule that gives the label.
    pub rule: LabelRule,
    /// Body gap (m) under which the paper's rule calls the merge unsafe.
    pub near_miss_m: f32,
    /// Centre distance (m) under which the authors' code rule calls it unsafe.
    pub centre_rule_m: f32,
    /// Seconds watched from the merge's beginning.
    pub window_s: f32,
}

/// Labels of a watched merge; true = unsafe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Labels {
    /// A contact happened.
    pub collision: bool,
    /// The paper: collision, or a body gap below `near_miss_m`.
    pub paper: bool,
    /// The authors' code: collision, or a centre within `centre_rule_m`.
    pub center5m: bool,
    /// The label under the rule in force ([`MergeRule::rule`]).
    pub label: bool,
}

impl MergeRule {
    /// The paper's rule: a contact, or another body within 1.0 m, in the 10 s from the merge's
    /// beginning (the authors' centre rule at 5 m recorded beside it).
    pub const PAPER: MergeRule = MergeRule {
        rule: LabelRule::Paper,
        near_miss_m: 1.0,
        centre_rule_m: 5.0,
        window_s: 10.0,
    };

    /// The labels of what `monitor` saw, under both rules and under this one.
    pub fn labels(&self, monitor: &MergeMonitor) -> Labels {
        let collision = monitor.collision_time.is_some();
        let paper = collision || monitor.min_gap < self.near_miss_m;
        let center5m = collision || monitor.min_centre < self.centre_rule_m;
        Labels {
            collision,
            paper,
            center5m,
            label: match self.rule {
                LabelRule::Paper => paper,
                LabelRule::Centre5m => center5m,
            },
        }
    }

    /// The rule in words, as a dataset stores it in its `label_rule` attribute and an estimator
    /// bundle in its provenance: two rules label alike exactly when their descriptions agree.
    pub fn describe(&self) -> String {
        match self.rule {
            LabelRule::Paper => format!(
                "paper: collision or body gap < {} m within {} s",
                self.near_miss_m, self.window_s
            ),
            LabelRule::Centre5m => format!(
                "centre: collision or a centre within {} m within {} s",
                self.centre_rule_m, self.window_s
            ),
        }
    }
}

impl Default for MergeRule {
    fn default() -> Self {
        Self::PAPER
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::VehicleId;

    fn seen(collision: Option<f32>, gap: f32, centre: f32) -> MergeMonitor {
        MergeMonitor {
            collision_time: collision,
            min_gap: gap,
            min_centre: centre,
            ..MergeMonitor::new(VehicleId::new(0))
        }
    }

    /// A contact is unsafe under both rules; a near miss only under the paper's; a centre within
    /// 5 m with a body gap of 1 m or more only under the centre rule; the label follows the rule
    /// in force, and the description names its distances.
    #[test]
    fn each_rule_labels_what_it_says() {
        let paper = MergeRule::PAPER;
        let centre = MergeRule {
            rule: LabelRule::Centre5m,
            ..paper
        };
        let hit = seen(Some(2.0), 0.0, 2.0);
        assert!(paper.labels(&hit).label && centre.labels(&hit).label);
        let near = seen(None, 0.9, 6.0);
        assert!(paper.labels(&near).label && !centre.labels(&near).label);
        let close_centres = seen(None, 1.2, 4.5);
        assert!(!paper.labels(&close_centres).label && centre.labels(&close_centres).label);
        let clear = seen(None, 1.0, 5.0);
        assert!(!paper.labels(&clear).label && !centre.labels(&clear).label);
        assert_eq!(
            paper.describe(),
            "paper: collision or body gap < 1 m within 10 s"
        );
        assert_ne!(paper.describe(), centre.describe());
        let wider = MergeRule {
            near_miss_m: 1.5,
            ..paper
        };
        assert_ne!(paper.describe(), wider.describe());
    }
}
