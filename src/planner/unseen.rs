//! The price of a merge the planner has not looked at yet.
//!
//! A method that perceives looks at each merge as it comes due and replans: a merge it then finds
//! risky costs it the detour, a clear one almost nothing. So before it has looked, a merge is worth
//! what that look will cost it in expectation — over the forecasts P̂(unsafe) its perception gives
//! the world's merges, `E[min(P̂ · collision cost, the detour's extra cost from there)]`
//! ([`UnseenPricing::LookAhead`]). A sharp perception (the oracle: P̂ ∈ {0, 1}) then prices an
//! unseen merge at the share of unsafe merges times the detour, and keeps the safe merges; an
//! uninformative one (P̂ = the share, always) prices it exactly as it will price it once seen. The
//! paper's Algorithm 1 starts optimistic instead (μ = 1 for every merge, [`UnseenPricing::Free`]);
//! pricing every unseen merge at the share ([`UnseenPricing::Share`]) makes the planner drive
//! round merges it never looks at.
//!
//! The prices are computed by [`super::look_ahead`]. The detour is measured on the leg: from the merge's lane to the leg's goal, the best plan whose
//! first behavior does not enter the merge's target lane against the best one whose first
//! behavior does, under the method's own objective, with every other merge at the mean forecast.
//! That is what the detour costs an uninformative perception, which then plans exactly as with
//! every merge at the share: the look-ahead prices change nothing for it, and a merge it takes
//! and then leaves costs it the detour it was priced at. A replanning may also reorder the
//! remaining tasks, so the leg's detour is an upper bound of the service's.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::vocab::SafetyTable;
use crate::map::LaneIdx;

/// How the planner prices a merge it has not looked at yet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum UnseenPricing {
    /// What looking will cost in expectation: `E[min(P̂ · collision cost, detour)]` over the
    /// method's forecasts of the world's merges.
    #[default]
    LookAhead,
    /// The share of unsafe merges of the method's world calibration, times the collision cost,
    /// where it has one (a vision head calibrated on the world); free otherwise.
    Share,
    /// Free (μ = 1), as the paper's Algorithm 1 starts.
    Free,
}

/// What a method's perception forecasts for the world's merges: P̂(unsafe) with a weight each
/// (the weights sum to 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Forecasts {
    points: Vec<(f64, f64)>,
}

/// A forecast that is not a probability, or no forecast at all.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("forecasts must be probabilities with positive finite weights (got {0})")]
pub struct BadForecasts(String);

impl Forecasts {
    /// Forecasts `(P̂(unsafe), weight)`; refused when empty, when a P̂ is outside [0, 1] or when a
    /// weight is not positive and finite.
    pub fn weighted(points: &[(f64, f64)]) -> Result<Self, BadForecasts> {
        let total: f64 = points.iter().map(|p| p.1).sum();
        let bad = points
            .iter()
            .find(|&&(q, w)| !((0.0..=1.0).contains(&q) && w > 0.0 && w.is_finite()));
        if let Some(p) = bad {
            return Err(BadForecasts(format!("{p:?}")));
        }
        if points.is_empty() || !total.is_finite() {
            return Err(BadForecasts("no forecast".into()));
        }
        Ok(Self {
            points: points.iter().map(|&(q, w)| (q, w / total)).collect(),
        })
    }

    /// Equally weighted forecasts (a calibration's, one per merge).
    pub fn sample(qs: &[f64]) -> Result<Self, BadForecasts> {
        Self::weighted(&qs.iter().map(|&q| (q, 1.0)).collect::<Vec<_>>())
    }

    /// An uninformative perception: P̂ = `share` for every merge.
    pub fn constant(share: f64) -> Result<Self, BadForecasts> {
        Self::weighted(&[(share, 1.0)])
    }

    /// Perfect perception in a world where a share `share` of merges is unsafe: P̂ = 1 for those,
    /// 0 for the rest.
    pub fn perfect(share: f64) -> Result<Self, BadForecasts> {
        if share <= 0.0 {
            return Self::constant(0.0);
        }
        if share >= 1.0 {
            return Self::constant(1.0);
        }
        Self::weighted(&[(1.0, share), (0.0, 1.0 - share)])
    }

    /// The mean forecast.
    pub fn mean(&self) -> f64 {
        self.points.iter().map(|&(q, w)| q * w).sum()
    }

    /// `E[min(P̂ · cost, detour)]`: what a merge costs a method that looks at it before it merges,
    /// with `cost` for an unsafe merge and `detour` for not taking it.
    pub fn expected_look_cost(&self, cost: f64, detour: f64) -> f64 {
        self.points
            .iter()
            .map(|&(q, w)| w * (q * cost).min(detour))
            .sum()
    }
}

/// μ of every merge not yet looked at, per leg goal: what [`Planner::replan_service`] adds to the
/// merges remembered when it solves a leg.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UnseenPrices {
    /// μ per merge for legs ending at a goal.
    by_goal: BTreeMap<LaneIdx, SafetyTable>,
    /// μ per merge for a leg to any other goal.
    otherwise: SafetyTable,
}

impl UnseenPrices {
    /// Every unseen merge free (μ = 1): the paper's Algorithm 1, and a method that never looks.
    pub fn free() -> Self {
        Self::default()
    }

    /// Every merge of `graph`, both ways, at `mu`, whatever the leg.
    pub fn uniform(graph: &crate::map::LaneGraph, mu: f64) -> Self {
        let mut otherwise = SafetyTable::new();
        for (lane, left) in graph.merge_pairs() {
            otherwise.insert((lane, left), mu);
            otherwise.insert((left, lane), mu);
        }
        Self {
            by_goal: BTreeMap::new(),
            otherwise,
        }
    }

    /// Per leg goal the prices in `by_goal`, for any other goal those in `otherwise`.
    pub fn per_goal(by_goal: BTreeMap<LaneIdx, SafetyTable>, otherwise: SafetyTable) -> Self {
        Self { by_goal, otherwise }
    }

    /// Whether every unseen merge is free.
    pub fn is_free(&self) -> bool {
        self.otherwise.is_empty() && self.by_goal.is_empty()
    }

    /// μ of the unseen merges on a leg to a goal without prices of its own.
    pub fn otherwise(&self) -> &SafetyTable {
        &self.otherwise
    }

    /// μ of the unseen merges on a leg to `goal`.
    pub fn for_goal(&self, goal: LaneIdx) -> &SafetyTable {
        self.by_goal.get(&goal).unwrap_or(&self.otherwise)
    }

    /// What a leg to `goal` is solved under: the unseen prices, with the merges in `seen` at
    /// their estimates.
    pub fn leg_memory(&self, goal: LaneIdx, seen: &SafetyTable) -> SafetyTable {
        let mut memory = self.for_goal(goal).clone();
        memory.extend(seen.iter().map(|(&k, &mu)| (k, mu)));
        memory
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    /// The oracle pays the share of the detour, an uninformative forecast the smaller of its
    /// expected collision cost and the detour, and bad forecasts are refused.
    #[test]
    fn the_look_cost_is_the_expected_smaller_of_risk_and_detour() {
        let oracle = Forecasts::perfect(0.05).unwrap();
        assert!((oracle.expected_look_cost(15_000.0, 300.0) - 15.0).abs() < 1e-9);
        assert!((oracle.mean() - 0.05).abs() < 1e-12);
        let blind = Forecasts::constant(0.05).unwrap();
        assert_eq!(blind.expected_look_cost(15_000.0, 300.0), 300.0);
        assert_eq!(blind.expected_look_cost(15_000.0, 1_000.0), 750.0);
        assert_eq!(blind.expected_look_cost(15_000.0, f64::INFINITY), 750.0);
        let two = Forecasts::weighted(&[(0.2, 1.0), (0.0, 3.0)]).unwrap();
        assert!((two.expected_look_cost(1_000.0, 100.0) - 25.0).abs() < 1e-9);
        assert!(Forecasts::sample(&[]).is_err());
        assert!(Forecasts::sample(&[1.5]).is_err());
        assert!(Forecasts::weighted(&[(0.5, 0.0)]).is_err());
        assert!(Forecasts::weighted(&[(f64::NAN, 1.0)]).is_err());
    }
}
