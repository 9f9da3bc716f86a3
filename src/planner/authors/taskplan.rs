//! The service layer of the authors' protocol, their `get_taskplan.py` line for line: from the
//! current lane, the milestones visited so far and the remembered lane risks, the best remaining
//! service plan.
//!
//! - The six orders of the three tasks (`g_taskplan`) are kept when consistent with the kinds
//!   visited so far (`utils.compatible`); the first milestone is the start, or the last visited POI
//!   (gas 1 before gas 2 when both were visited, `first_poi_2_lane`); the middle POIs are the
//!   product of the candidates (gas 1, gas 2 / grocery 1, grocery 2) in that order. When no middle
//!   POI is left the list of milestone sequences is replaced by the one sequence (their code
//!   assigns instead of appending; only one order can be left then anyway).
//! - The first leg's candidates are the library plans from the first milestone that **contain the
//!   current lane** anywhere (not plans that start there); their cost includes a prefix that may
//!   never have been driven. Later legs take all plans of their pair.
//! - Each leg is chosen by [`super::select::min_cost_risk`]. The plan's score is
//!   −(Σ cost + Σ risk + preference penalty), starting from −99,999, and a plan replaces the best when its score is
//!   **at least** the best's (`<=`): ties go to the later plan, and a plan scoring below −99,999 is
//!   never taken.
//! - The preference penalty is computed on the names of all milestones of the sequence, the first
//!   (already visited) one included.
//! - The plan returned is cut at the first occurrence of the current lane.
//!
//! Where their code would stop with an error (no compatible order, no plan scoring above
//! −99,999, a first milestone that was never visited), [`get_taskplan`] returns `None`.

use super::graph::{AuthorsRequest, LaneNo};
use super::library::{LegPlan, Library};
use super::select::{min_cost_risk, Pick, Selector, CAP};

/// The kind of a task's POI.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Pick up at school.
    School,
    /// Get gas.
    Gas,
    /// Buy groceries.
    Grocery,
}

/// Their `g_taskplan`: the six task orders, in their order.
pub const TASK_ORDERS: [[Kind; 3]; 6] = {
    use Kind::*;
    [
        [Gas, School, Grocery],
        [Gas, Grocery, School],
        [School, Gas, Grocery],
        [School, Grocery, Gas],
        [Grocery, School, Gas],
        [Grocery, Gas, School],
    ]
};

/// A name of their `POIs_name` (the preference check reads names, not lanes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoiName {
    /// The start lane.
    Init,
    /// The school.
    School,
    /// Gas station 1.
    Gas1,
    /// Gas station 2.
    Gas2,
    /// Grocery store 1.
    Grocery1,
    /// Grocery store 2.
    Grocery2,
    /// Home.
    Home,
}

impl PoiName {
    /// The name of `lane` in `req` (their `POIs_name[lane]`; later keys win as in a Python dict).
    pub fn of(req: &AuthorsRequest, lane: LaneNo) -> Option<PoiName> {
        let names = [
            (req.start, PoiName::Init),
            (req.school, PoiName::School),
            (req.gas[0], PoiName::Gas1),
            (req.gas[1], PoiName::Gas2),
            (req.grocery[0], PoiName::Grocery1),
            (req.grocery[1], PoiName::Grocery2),
            (req.home, PoiName::Home),
        ];
        names
            .iter()
            .rev()
            .find(|(l, _)| *l == lane)
            .map(|&(_, n)| n)
    }
}

/// Their `utils.compute_penalty`: `penalty` if the school comes before the gas station (gas 1's
/// name when present, else gas 2's), and `penalty` if it comes after the grocery store (first
/// occurrences).
pub fn compute_penalty(names: &[PoiName], penalty: u32) -> u32 {
    let pos = |n: PoiName| names.iter().position(|&m| m == n);
    let first_of = |a: PoiName, b: PoiName| pos(a).or_else(|| pos(b));
    let mut total = 0;
    if let (Some(s), Some(g)) = (pos(PoiName::School), first_of(PoiName::Gas1, PoiName::Gas2)) {
        if s < g {
            total += penalty;
        }
    }
    if let (Some(s), Some(g)) = (
        pos(PoiName::School),
        first_of(PoiName::Grocery1, PoiName::Grocery2),
    ) {
        if s > g {
            total += penalty;
        }
    }
    total
}

/// Their `utils.evaluate_plan_pref`: the penalty of the visited milestones, both gas stations
/// counting as one name and both grocery stores as another.
pub fn visited_penalty(req: &AuthorsRequest, visited: &[LaneNo], penalty: u32) -> u32 {
    let names: Vec<PoiName> = visited
        .iter()
        .filter_map(|&l| {
            if l == req.school {
                Some(PoiName::School)
            } else if req.gas.contains(&l) {
                Some(PoiName::Gas1)
            } else if req.grocery.contains(&l) {
                Some(PoiName::Grocery1)
            } else {
                None
            }
        })
        .collect();
    compute_penalty(&names, penalty)
}

/// A remaining service plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TaskPlan {
    /// The lanes from the current lane to home.
    pub lanes: Vec<LaneNo>,
    /// Per lane, whether a merge starts from it.
    pub merge: Vec<bool>,
    /// The milestone sequence (their `optm_milestone`): the first is the start or the last visited
    /// POI, the last is home.
    pub milestones: Vec<LaneNo>,
    /// Σ leg cost the service layer saw (0 for capped legs; 80 per lane for MINI).
    pub cost: u64,
    /// Σ leg risk it saw.
    pub risk: u64,
    /// The preference penalty of the milestone sequence.
    pub pref: u64,
    /// Legs taken at the cap (first candidate, counted 0).
    pub capped_legs: u32,
}

/// What a method weighs when planning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Weights {
    /// Price of one percent of remembered risk per merge (their `risk_alpha`, 500).
    pub alpha: u64,
    /// Price of one violated preference in planning (their `penalty`, 300).
    pub penalty: u32,
    /// How legs are chosen.
    pub selector: Selector,
}

/// The kinds visited so far (their `visited`), from the visited milestone lanes.
fn visited_kinds(req: &AuthorsRequest, visited: &[LaneNo]) -> Vec<Kind> {
    visited
        .iter()
        .filter_map(|&l| {
            if req.gas.contains(&l) {
                Some(Kind::Gas)
            } else if l == req.school {
                Some(Kind::School)
            } else if req.grocery.contains(&l) {
                Some(Kind::Grocery)
            } else {
                None
            }
        })
        .collect()
}

/// Their milestone sequences for the current state, in their order.
fn milestone_sequences(req: &AuthorsRequest, visited: &[LaneNo]) -> Vec<Vec<LaneNo>> {
    let kinds = visited_kinds(req, visited);
    let v = kinds.len();
    // (first stop: None = the start; middle kinds)
    let mut general: Vec<(Option<Kind>, Vec<Kind>)> = Vec::new();
    for o in &TASK_ORDERS {
        match v {
            0 => general.push((None, o.to_vec())),
            1..=3 if o[..v] == kinds[..] => general.push((Some(o[v - 1]), o[v..].to_vec())),
            _ => {}
        }
    }
    let first_lane = |k: Option<Kind>| -> Option<LaneNo> {
        let pick = |c: [LaneNo; 2]| c.into_iter().find(|l| visited.contains(l));
        match k {
            None => Some(req.start),
            Some(Kind::School) => Some(req.school),
            Some(Kind::Gas) => pick(req.gas),
            Some(Kind::Grocery) => pick(req.grocery),
        }
    };
    let options = |k: Kind| -> Vec<LaneNo> {
        match k {
            Kind::Gas => req.gas.to_vec(),
            Kind::Grocery => req.grocery.to_vec(),
            Kind::School => vec![req.school],
        }
    };
    let mut out: Vec<Vec<LaneNo>> = Vec::new();
    for (first, mid) in general {
        let first = first_lane(first);
        if mid.is_empty() {
            out = first.map(|f| vec![f, req.home]).into_iter().collect();
            continue;
        }
        let Some(first) = first else { continue };
        let mut combos: Vec<Vec<LaneNo>> = vec![vec![first]];
        for &k in &mid {
            combos = combos
                .into_iter()
                .flat_map(|c| {
                    options(k).into_iter().map(move |l| {
                        let mut c = c.clone();
                        c.push(l);
                        c
                    })
                })
                .collect();
        }
        for mut c in combos {
            c.push(req.home);
            out.push(c);
        }
    }
    out
}

/// A chosen leg: the selector's verdict and the plan.
type Chosen<'a> = (Pick, &'a LegPlan);

/// The best remaining service plan from `curr` (see the module doc); `lane_risk` is indexed by
/// lane number, in percent.
pub fn get_taskplan(
    lib: &Library,
    req: &AuthorsRequest,
    curr: LaneNo,
    visited: &[LaneNo],
    lane_risk: &[u32],
    w: &Weights,
) -> Option<TaskPlan> {
    // Picks per (from, to, first leg), shared by the sequences of this call.
    let mut memo: Vec<((LaneNo, LaneNo, bool), Option<Chosen<'_>>)> = Vec::new();
    let mut pick_leg = |a: LaneNo, b: LaneNo, first: bool| -> Option<Chosen<'_>> {
        if let Some((_, p)) = memo.iter().find(|(k, _)| *k == (a, b, first)) {
            return *p;
        }
        let cands: Vec<&LegPlan> = lib
            .leg(a, b)
            .iter()
            .filter(|p| !first || p.lanes.contains(&curr))
            .collect();
        let r = min_cost_risk(&cands, lane_risk, w.alpha, CAP, w.selector)
            .map(|pick| (pick, cands[pick.index]));
        memo.push(((a, b, first), r));
        r
    };
    let mut best_value: i64 = -99_999;
    // (milestones, legs, preference penalty)
    let mut best: Option<(Vec<LaneNo>, Vec<Chosen<'_>>, u64)> = None;
    for ms in milestone_sequences(req, visited) {
        let mut legs = Vec::with_capacity(ms.len() - 1);
        for k in 0..ms.len() - 1 {
            match pick_leg(ms[k], ms[k + 1], k == 0) {
                Some(l) => legs.push(l),
                None => break,
            }
        }
        if legs.len() != ms.len() - 1 {
            continue;
        }
        let cost: u64 = legs.iter().map(|(p, _)| p.cost).sum();
        let risk: u64 = legs.iter().map(|(p, _)| p.risk).sum();
        let pref = if ms.len() == 2 {
            0
        } else {
            let names: Vec<PoiName> = ms.iter().filter_map(|&l| PoiName::of(req, l)).collect();
            u64::from(compute_penalty(&names, w.penalty))
        };
        let value = -((cost + risk + pref) as i64);
        if best_value <= value {
            best_value = value;
            best = Some((ms, legs, pref));
        }
    }
    let (milestones, legs, pref) = best?;
    let mut lanes: Vec<LaneNo> = Vec::new();
    let mut merge: Vec<bool> = Vec::new();
    for (k, (_, p)) in legs.iter().enumerate() {
        let skip = usize::from(k > 0);
        lanes.extend_from_slice(&p.lanes[skip..]);
        if k > 0 {
            // The flag of a leg's last lane gives way to the next leg's first.
            merge.pop();
        }
        merge.extend_from_slice(&p.merge);
    }
    let cut = lanes.iter().position(|&l| l == curr)?;
    Some(TaskPlan {
        lanes: lanes[cut..].to_vec(),
        merge: merge[cut..].to_vec(),
        milestones,
        cost: legs.iter().map(|(p, _)| p.cost).sum(),
        risk: legs.iter().map(|(p, _)| p.risk).sum(),
        pref,
        capped_legs: legs.iter().filter(|(p, _)| p.capped).count() as u32,
    })
}

#[cfg(test)]
mod tests {
    use super::super::graph::AuthorsGraph;
    use super::*;

    fn lanes(s: &str) -> Vec<LaneNo> {
        s.split_whitespace().map(|x| x.parse().unwrap()).collect()
    }

    fn flags(s: &str) -> Vec<bool> {
        s.split_whitespace().map(|x| x == "1").collect()
    }

    const GLAD: Weights = Weights {
        alpha: 500,
        penalty: 300,
        selector: Selector::CostRisk,
    };

    // References: their get_taskplan.py run on a library in our enumerator's order.
    #[test]
    fn reference_plans_in_our_order() {
        let g = AuthorsGraph::builtin();
        let req = g.request;
        let lib = Library::build(&g, &req);
        let mut risk = vec![0u32; 157];
        let p = get_taskplan(&lib, &req, 37, &[], &risk, &GLAD).unwrap();
        assert_eq!(
            p.lanes,
            lanes("37 21 22 136 135 107 53 54 58 57 119 120 124 123 32 17 18 147 55 109 110 138 24 23 83 139 47")
        );
        assert_eq!(
            p.merge,
            flags("0 1 0 1 0 0 1 0 1 0 1 0 1 0 0 1 0 0 0 1 0 0 1 0 0 0 0")
        );
        assert_eq!(p.milestones, vec![37, 107, 17, 138, 47]);
        risk[21] = 9;
        let p = get_taskplan(&lib, &req, 21, &[], &risk, &GLAD).unwrap();
        assert_eq!(
            p.lanes,
            lanes("21 25 26 18 7 8 107 53 54 58 57 119 120 124 123 32 17 18 147 55 109 110 138 24 23 83 139 47")
        );
        assert_eq!(
            p.merge,
            flags("0 1 0 0 1 0 0 1 0 1 0 1 0 1 0 0 1 0 0 0 1 0 0 1 0 0 0 0")
        );
        risk[136] = 30;
        risk[17] = 70;
        let p = get_taskplan(&lib, &req, 17, &[107], &risk, &GLAD).unwrap();
        assert_eq!(p.lanes, lanes("17 148 147 55 109 110 138 24 23 83 139 47"));
        assert_eq!(p.merge, flags("0 1 0 0 1 0 0 1 0 0 0 0"));
        assert_eq!(p.milestones, vec![107, 17, 138, 47]);
        // Without the preference term (their penalty 0).
        let risk = vec![0u32; 157];
        let w = Weights { penalty: 0, ..GLAD };
        let p = get_taskplan(&lib, &req, 37, &[], &risk, &w).unwrap();
        assert_eq!(
            p.lanes,
            lanes("37 38 42 41 1 138 137 133 154 153 17 18 7 8 107 108 51 52 77 139 47")
        );
        assert_eq!(p.milestones, vec![37, 138, 17, 107, 47]);
    }

    #[test]
    fn penalties() {
        use PoiName::*;
        assert_eq!(
            compute_penalty(&[Init, Gas1, School, Grocery2, Home], 300),
            0
        );
        assert_eq!(
            compute_penalty(&[Init, School, Gas2, Grocery1, Home], 300),
            300
        );
        assert_eq!(
            compute_penalty(&[Init, Grocery1, Gas1, School, Home], 300),
            300
        );
        assert_eq!(
            compute_penalty(&[Init, Grocery1, School, Gas1, Home], 300),
            600
        );
        let req = AuthorsGraph::builtin().request;
        assert_eq!(visited_penalty(&req, &[60, 17, 138], 300), 0);
        assert_eq!(visited_penalty(&req, &[17, 72, 107], 300), 300);
    }

    #[test]
    fn milestone_sequences_in_their_order() {
        // g_taskplan order, then gas 1 before gas 2, grocery 1 before grocery 2.
        let req = AuthorsGraph::builtin().request;
        let seqs = milestone_sequences(&req, &[]);
        assert_eq!(seqs.len(), 24);
        assert_eq!(seqs[0], vec![37, 107, 17, 72, 47]);
        assert_eq!(seqs[1], vec![37, 107, 17, 138, 47]);
        let seqs = milestone_sequences(&req, &[60]);
        assert_eq!(seqs[0], vec![60, 17, 72, 47]);
        assert_eq!(seqs.len(), 4);
        let seqs = milestone_sequences(&req, &[60, 17, 138]);
        assert_eq!(seqs, vec![vec![138, 47]]);
        assert!(milestone_sequences(&req, &[60, 60]).is_empty());
    }
}
