//! Choosing one leg plan among a pair's candidates, as their `utils.min_cost_risk_2lanes` does.
//!
//! The score of a candidate is its cost plus `alpha` × the risk percent remembered for the source
//! lane of each of its merges, all its merges counted (a first-leg candidate's merges in the part
//! already driven too). Candidates are scanned in library order against a running minimum that
//! starts at the cap [`CAP`] = 9,999; a candidate replaces it only when strictly below, so ties keep
//! the earlier one. When no candidate is below the cap, the first candidate is returned **with cost
//! 0 and risk 0**: the capped leg then adds nothing to its service plan's score. This cap exists only
//! here, in the authors' protocol; the project's own planner has none.
//!
//! [`Selector::NoCost`] is MINI's `utils.min_cost_risk_2lanes_nocost`, reproduced as written: the test
//! is `80 × lanes + risk < running minimum`, but the running minimum is then set to the plan's real
//! `cost + risk`, and the leg's cost reported to the service layer is `80 × lanes`: later candidates
//! are compared in mixed units.

use super::graph::LaneNo;
use super::library::LegPlan;

/// The cap of the running minimum (their `min_cost_risk = 9999`).
pub const CAP: u64 = 9_999;

/// MINI's cost per lane of a plan (their `len(plan) * 80`).
pub const MINI_COST_PER_LANE: u64 = 80;

/// How a leg is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selector {
    /// `min_cost_risk_2lanes`: cost + risk.
    CostRisk,
    /// `min_cost_risk_2lanes_nocost` (MINI): 80 per lane + risk, in mixed units.
    NoCost,
}

/// The chosen candidate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pick {
    /// Its index among the candidates.
    pub index: usize,
    /// The running minimum at the end (their `min_cost_risk`; [`CAP`] when capped).
    pub score: u64,
    /// The cost the service layer adds (0 when capped; `80 × lanes` for [`Selector::NoCost`]).
    pub cost: u64,
    /// The risk the service layer adds (0 when capped).
    pub risk: u64,
    /// Whether no candidate was below the cap, so the first was taken with cost and risk 0.
    pub capped: bool,
}

/// `alpha` × Σ `lane_risk[source]` over the merges of `p`; `lane_risk` is indexed by lane number
/// (percent of risk, `int(100 p)`).
pub fn leg_risk(p: &LegPlan, lane_risk: &[u32], alpha: u64) -> u64 {
    p.merge_sources()
        .map(|l: LaneNo| alpha * u64::from(lane_risk[l as usize]))
        .sum()
}

/// Chooses among `cands` (library order) under `selector`; see the module doc. `None` when there
/// is no candidate.
pub fn min_cost_risk(
    cands: &[&LegPlan],
    lane_risk: &[u32],
    alpha: u64,
    cap: u64,
    selector: Selector,
) -> Option<Pick> {
    if cands.is_empty() {
        return None;
    }
    let mut pick = Pick {
        index: 0,
        score: cap,
        cost: 0,
        risk: 0,
        capped: true,
    };
    for (i, p) in cands.iter().enumerate() {
        let risk = leg_risk(p, lane_risk, alpha);
        let cost = u64::from(p.cost);
        let (test, cost_out) = match selector {
            Selector::CostRisk => (cost + risk, cost),
            Selector::NoCost => {
                let c = MINI_COST_PER_LANE * p.lanes.len() as u64;
                (c + risk, c)
            }
        };
        if test < pick.score {
            pick = Pick {
                index: i,
                score: cost + risk,
                cost: cost_out,
                risk,
                capped: false,
            };
        }
    }
    Some(pick)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(cost: u32, lanes: &[LaneNo], merge_at: &[usize]) -> LegPlan {
        let mut merge = vec![false; lanes.len()];
        for &i in merge_at {
            merge[i] = true;
        }
        LegPlan {
            lanes: lanes.to_vec(),
            merge,
            turns: 0,
            cost,
        }
    }

    #[test]
    fn the_cap() {
        let risk = vec![0u32; 157];
        let sel = |ps: &[LegPlan]| {
            let refs: Vec<&LegPlan> = ps.iter().collect();
            min_cost_risk(&refs, &risk, 500, CAP, Selector::CostRisk).unwrap()
        };
        // Every candidate at or above 9,999: the first, with cost 0 and risk 0.
        let p = sel(&[plan(9_999, &[1, 2], &[]), plan(12_000, &[1, 3], &[])]);
        assert_eq!((p.index, p.cost, p.risk, p.capped), (0, 0, 0, true));
        // 9,998 among higher ones wins.
        let p = sel(&[
            plan(10_000, &[1, 2], &[]),
            plan(9_998, &[1, 3], &[]),
            plan(20_000, &[1, 4], &[]),
        ]);
        assert_eq!((p.index, p.cost, p.capped), (1, 9_998, false));
        // A tie keeps the earlier.
        let p = sel(&[
            plan(500, &[1, 2], &[]),
            plan(400, &[1, 3], &[]),
            plan(400, &[1, 4], &[]),
        ]);
        assert_eq!(p.index, 1);
        assert!(min_cost_risk(&[], &risk, 500, CAP, Selector::CostRisk).is_none());
    }

    #[test]
    fn risk_is_charged_per_merge_source() {
        let mut risk = vec![0u32; 157];
        risk[5] = 9;
        risk[7] = 30;
        let p = plan(100, &[5, 6, 7, 8], &[0, 2]);
        assert_eq!(leg_risk(&p, &risk, 500), 500 * 39);
        // Cost 500 and one merge at 20 %: 10,500, capped; at 18 %: 9,500, not.
        let q = plan(500, &[5, 6], &[0]);
        risk[5] = 20;
        let p = min_cost_risk(&[&q], &risk, 500, CAP, Selector::CostRisk).unwrap();
        assert!(p.capped && p.cost == 0 && p.risk == 0);
        risk[5] = 18;
        let p = min_cost_risk(&[&q], &risk, 500, CAP, Selector::CostRisk).unwrap();
        assert!(!p.capped && p.cost == 500 && p.risk == 9_000);
    }

    #[test]
    fn mini_compares_in_mixed_units() {
        let risk = vec![0u32; 157];
        // First: 3 lanes → test 240 < 9,999, running minimum set to its real cost 3,000.
        // Second: 5 lanes → test 400 < 3,000: taken although dearer by both measures' first use.
        let a = plan(3_000, &[1, 2, 3], &[]);
        let b = plan(3_500, &[1, 2, 3, 4, 5], &[]);
        let p = min_cost_risk(&[&a, &b], &risk, 500, CAP, Selector::NoCost).unwrap();
        assert_eq!((p.index, p.cost, p.score), (1, 400, 3_500));
    }
}
