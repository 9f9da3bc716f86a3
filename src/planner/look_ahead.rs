//! Prices of the merges a method has not looked at yet ([`super::unseen`]), computed on the
//! planner's map: the detour a look may send the method on, and the look-ahead price of every
//! merge for every leg goal of a request.

use std::collections::BTreeMap;

use super::layered::Planner;
use super::service::ResolvedRequest;
use super::unseen::{Forecasts, UnseenPrices};
use super::vocab::{Objective, SafetyTable, SolveError, COLLISION_COST};
use crate::map::LaneIdx;

/// The extra objective cost of not taking merge `(from, to)` on a leg from its lane to `goal`,
/// the other merges at their prices in `others`: `Some(∞)` when every plan to the goal must take
/// it, `None` when no plan to the goal takes it (its price cannot matter), else the best plan
/// avoiding it minus the best taking it (≥ 0), its own risk left out.
pub fn detour_cost(
    planner: &Planner<'_>,
    merge: (LaneIdx, LaneIdx),
    goal: LaneIdx,
    objective: Objective,
    others: &SafetyTable,
) -> Result<Option<f64>, SolveError> {
    use super::vocab::FirstStep;
    let mut safety = others.clone();
    safety.remove(&merge);
    let value = |first| -> Result<Option<f64>, SolveError> {
        match planner.leg_first(merge.0, goal, &safety, objective, first) {
            Ok(steps) => {
                let cost = planner.solver().cost(&steps, &safety);
                Ok(Some(super::vocab::objective_value(objective, &cost)))
            }
            Err(SolveError::NoPlan { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    };
    let Some(take) = value(FirstStep::Enter(merge.1))? else {
        return Ok(None);
    };
    Ok(Some(match value(FirstStep::Avoid(merge.1))? {
        Some(avoid) => (avoid - take).max(0.0),
        None => f64::INFINITY,
    }))
}

/// [`UnseenPricing::LookAhead`] for a method of `objective` whose perception forecasts
/// `forecasts`: for every goal of `req`'s service plans and every merge of the map (both
/// ways), `μ = 1 − E[min(P̂ · C, detour)] / C` with C the collision cost, the detour's own
/// merges at the mean forecast (what they cost taken unchecked); a leg to a goal outside the
/// request prices a merge at the mean forecast.
pub fn look_ahead_prices(
    planner: &Planner<'_>,
    req: &ResolvedRequest,
    objective: Objective,
    forecasts: &Forecasts,
) -> Result<UnseenPrices, SolveError> {
    let mean = UnseenPrices::uniform(&planner.map().graph, 1.0 - forecasts.mean());
    let others = mean.otherwise();
    let merges: Vec<(LaneIdx, LaneIdx)> = others.keys().copied().collect();
    let mut by_goal = BTreeMap::new();
    let mut goals: Vec<LaneIdx> = req
        .service_plans()
        .iter()
        .flat_map(|sp| sp.waypoints[1..].iter().copied())
        .collect();
    goals.sort_unstable();
    goals.dedup();
    for goal in goals {
        let mut table = SafetyTable::new();
        for &merge in &merges {
            let mu = match detour_cost(planner, merge, goal, objective, others)? {
                None => 1.0,
                Some(detour) => {
                    1.0 - forecasts.expected_look_cost(COLLISION_COST, detour) / COLLISION_COST
                }
            };
            table.insert(merge, mu);
        }
        by_goal.insert(goal, table);
    }
    Ok(UnseenPrices::per_goal(by_goal, others.clone()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Map;
    use crate::planner::{LegSolver, Method, ServiceRequest};

    /// The built-in town's planner (exact search, the posterior pricing's 150 a percent) and the
    /// paper's request.
    fn town() -> (&'static Map, Planner<'static>, ResolvedRequest) {
        let map: &'static Map = Box::leak(Box::new(Map::builtin()));
        let planner = Planner::with_risk_price(map, 150).with_leg_solver(LegSolver::Search);
        let req = ServiceRequest::paper().resolve(map).unwrap();
        (map, planner, req)
    }

    /// An uninformative forecast (P̂ = the share for every merge) prices an unseen merge exactly as
    /// the planner will price it once seen — the share's expected collision cost, or the detour
    /// where that is cheaper — and never above the share's price, so its first plan is never
    /// worse than with every merge at the share. The oracle's forecasts leave most merges free.
    #[test]
    fn an_uninformative_forecast_gets_the_shares_price() {
        let (_, planner, req) = town();
        // Low enough that some of the town's detours (up to ≈ 630 m) cost more than its risk.
        let share = 0.02;
        let objective = Method::Glad.objective_with(150);
        let blind = look_ahead_prices(
            &planner,
            &req,
            objective,
            &Forecasts::constant(share).unwrap(),
        )
        .unwrap();
        let at_share = UnseenPrices::uniform(&planner.map().graph, 1.0 - share);
        let goal = req.destination;
        let (mut capped, mut at_detour) = (0, 0);
        for (&merge, &mu) in blind.for_goal(goal) {
            let price = (1.0 - mu) * COLLISION_COST;
            let others = at_share.for_goal(goal);
            let expected = match detour_cost(&planner, merge, goal, objective, others).unwrap() {
                None => 0.0,
                Some(d) => (share * COLLISION_COST).min(d),
            };
            assert!(
                (price - expected).abs() < 1e-6,
                "{merge:?}: {price} vs {expected}"
            );
            assert!(mu >= 1.0 - share - 1e-12);
            if (price - share * COLLISION_COST).abs() < 1e-6 {
                capped += 1;
            } else if price > 0.0 {
                at_detour += 1;
            }
        }
        assert!(
            capped > 0 && at_detour > 0,
            "{capped} at the share, {at_detour} at the detour"
        );
        let none = SafetyTable::new();
        let looked = planner
            .plan_with(&req, Method::Glad, &none, &blind)
            .unwrap();
        let shared = planner
            .plan_with(&req, Method::Glad, &none, &at_share)
            .unwrap();
        assert!(
            looked.objective <= shared.objective,
            "{} vs {}",
            looked.objective,
            shared.objective
        );

        let oracle = look_ahead_prices(
            &planner,
            &req,
            objective,
            &Forecasts::perfect(share).unwrap(),
        )
        .unwrap();
        let risky = oracle
            .for_goal(goal)
            .values()
            .filter(|&&mu| crate::planner::risk_percent(mu) > 0)
            .count();
        assert!(risky * 4 < oracle.for_goal(goal).len(), "{risky} risky");
        assert!(UnseenPrices::free().is_free() && !oracle.is_free());
    }
}
