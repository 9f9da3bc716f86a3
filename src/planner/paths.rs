//! The path relaxation (`paths.lp`) grounded once and solved leg after leg (clingo multi-shot).
//!
//! A [`PathControl`] holds one clingo control with the action rules, the path encoding and the
//! whole town's facts, grounded once for one objective. Everything that changes between legs —
//! start, goal, the behaviors a plan within the horizon can take (the corridor's windows), the
//! first-step constraint and the merge risks — is an external atom, switched by
//! `assign_external` before each solve; nothing is grounded again. Per thread, each solver keeps
//! its controls in a small cache ([`with_control`]): a control is not shared between threads.

use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};

use clingo::{
    control, ClingoError, Control, Part, ShowType, SolveMode, SolverLiteral, Symbol, TruthValue,
};

use super::vocab::{risk_percent, FirstStep, Objective};
use crate::map::facts::lane_of_atom;
use crate::map::LaneIdx;

/// The path encoding (joined with the action rules and the town's facts).
pub const PATH_RULES: &str = include_str!("paths.lp");

/// Bits of a merge's risk in percent (0–100) as `riskbit/3` atoms.
const RISK_BITS: usize = 7;

/// clingo's options for the path programs: the optimum proven by core-guided optimisation
/// (`usc,oll`), which on these shortest-path programs proves optimality far sooner than branch
/// and bound, with stratification (`stratify`: the heaviest cost level first), which keeps the
/// long legs of a large map (Town05's ≈ 1,100 lanes) from searching the light levels first.
/// `cargo bench --bench planner` measures both maps (BENCHMARKS.md, planner speed).
const OPTIONS: [&str; 2] = ["--opt-mode=opt", "--opt-strategy=usc,oll,stratify"];

/// What a leg asks of the relaxation: lanes, windows, first-step constraint and risks.
pub(crate) struct PathLeg<'a> {
    /// Start lane.
    pub from: LaneIdx,
    /// Goal lane.
    pub to: LaneIdx,
    /// Per lane, the steps `(lo, hi)` at which a plan within the horizon can be in it (`None`:
    /// never).
    pub windows: &'a [Option<(u32, u32)>],
    /// The first behavior must enter (`true`) or must not enter (`false`) this lane.
    pub first: Option<FirstStep>,
    /// μ per merge (from lane, to lane).
    pub safety: &'a BTreeMap<(LaneIdx, LaneIdx), f64>,
}

/// One grounded path program for one objective, with the literals of its external atoms.
pub(crate) struct PathControl {
    /// `None` while a solve holds it (clingo's solve takes the control by value).
    ctl: Option<Control>,
    /// Every external atom's literal, and whether it is set true now.
    literals: Vec<SolverLiteral>,
    on: Vec<bool>,
    /// Indices into `literals` by lane (`None`: no such atom).
    start: Vec<Option<usize>>,
    goal: Vec<Option<usize>>,
    first: Vec<Option<usize>>,
    notfirst: Vec<Option<usize>>,
    /// `(from lane, to lane, index)` of every `ok/2` atom.
    ok: Vec<(LaneIdx, LaneIdx, usize)>,
    /// Per merge (from lane, to lane), the indices of its risk bits.
    risk_bits: HashMap<(LaneIdx, LaneIdx), [Option<usize>; RISK_BITS]>,
    /// Scratch: the externals to set true for the leg at hand.
    wanted: Vec<bool>,
}

impl PathControl {
    /// Grounds `rules` (the action rules and [`PATH_RULES`]) and `facts` (the town's) for
    /// `objective` on `lanes` lanes.
    pub(crate) fn ground(
        rules: &str,
        facts: &str,
        lanes: usize,
        objective: Objective,
    ) -> Result<Self, ClingoError> {
        let ctl = grounded(rules, facts, objective)?;
        let none = vec![None; lanes];
        let mut pc = Self {
            ctl: None,
            literals: Vec::new(),
            on: Vec::new(),
            start: none.clone(),
            goal: none.clone(),
            first: none.clone(),
            notfirst: none,
            ok: Vec::new(),
            risk_bits: HashMap::new(),
            wanted: Vec::new(),
        };
        for atom in ctl.symbolic_atoms()?.iter()? {
            if !atom.is_external()? {
                continue;
            }
            let symbol = atom.symbol()?;
            let args = symbol.arguments()?;
            let i = pc.literals.len();
            // The lane an argument names, when it is one of the graph's.
            let lane = |k: usize| -> Result<Option<LaneIdx>, ClingoError> {
                Ok(lane_of_atom(args[k].name()?).filter(|&l| l.index() < lanes))
            };
            let slot = match symbol.name()? {
                "start" => Some(&mut pc.start),
                "goal" => Some(&mut pc.goal),
                "first" => Some(&mut pc.first),
                "notfirst" => Some(&mut pc.notfirst),
                _ => None,
            };
            match slot {
                Some(v) => {
                    let Some(l) = lane(0)? else {
                        continue;
                    };
                    v[l.index()] = Some(i);
                }
                None => {
                    let name = symbol.name()?;
                    if name != "ok" && name != "riskbit" {
                        continue;
                    }
                    let (Some(a), Some(b)) = (lane(0)?, lane(1)?) else {
                        continue;
                    };
                    if name == "ok" {
                        pc.ok.push((a, b, i));
                    } else {
                        let bit = args[2].number()? as usize;
                        pc.risk_bits.entry((a, b)).or_insert([None; RISK_BITS])[bit] = Some(i);
                    }
                }
            }
            pc.literals.push(atom.literal()?);
        }
        pc.on = vec![false; pc.literals.len()];
        pc.wanted = vec![false; pc.literals.len()];
        pc.ctl = Some(ctl);
        Ok(pc)
    }

    /// The optimal model's shown atoms for `leg` (`None`: no path exists).
    pub(crate) fn solve(&mut self, leg: &PathLeg<'_>) -> Result<Option<Vec<Symbol>>, ClingoError> {
        self.wanted.iter_mut().for_each(|w| *w = false);
        let mut want = |i: Option<usize>| {
            if let Some(i) = i {
                self.wanted[i] = true;
            }
        };
        want(self.start[leg.from.index()]);
        want(self.goal[leg.to.index()]);
        match leg.first {
            Some(FirstStep::Enter(l)) => want(self.first[l.index()]),
            Some(FirstStep::Avoid(l)) => want(self.notfirst[l.index()]),
            None => {}
        }
        for &(a, b, i) in &self.ok {
            if let (Some(Some((lo, _))), Some(Some((_, hi)))) =
                (leg.windows.get(a.index()), leg.windows.get(b.index()))
            {
                if lo < hi {
                    want(Some(i));
                }
            }
        }
        for (pair, &mu) in leg.safety {
            if let Some(bits) = self.risk_bits.get(pair) {
                let risk = risk_percent(mu) as usize;
                for (b, &i) in bits.iter().enumerate() {
                    if risk >> b & 1 == 1 {
                        want(i);
                    }
                }
            }
        }
        let mut ctl = self.ctl.take().expect("a control between solves");
        for (i, (&w, on)) in self.wanted.iter().zip(self.on.iter_mut()).enumerate() {
            if w != *on {
                let value = if w {
                    TruthValue::True
                } else {
                    TruthValue::False
                };
                ctl.assign_external(self.literals[i], value)?;
                *on = w;
            }
        }
        let mut handle = ctl.solve(SolveMode::YIELD, &[])?;
        let mut best = None;
        loop {
            handle.resume()?;
            match handle.model()? {
                Some(model) => best = Some(model.symbols(ShowType::SHOWN)?),
                None => break,
            }
        }
        self.ctl = Some(handle.close()?);
        Ok(best)
    }
}

/// Which control: the solver that owns it and the objective it was grounded for.
type ControlKey = (u64, u8, u32, u32);

fn control_key(solver: u64, objective: Objective) -> ControlKey {
    match objective {
        Objective::Distance { risk_per_percent } => (solver, 1, risk_per_percent, 0),
        Objective::Behaviors {
            per_behavior,
            risk_per_percent,
        } => (solver, 2, risk_per_percent, per_behavior),
    }
}

/// Controls kept per thread (least recently used first out beyond this many).
const CONTROLS_PER_THREAD: usize = 8;

thread_local! {
    /// This thread's grounded path programs, most recently used last.
    static CONTROLS: RefCell<Vec<(ControlKey, PathControl)>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` on this thread's control of solver `solver` for `objective`, grounding it with
/// `ground` on first use. A control that failed is dropped (the next use grounds a new one).
pub(crate) fn with_control<T>(
    solver: u64,
    objective: Objective,
    ground: impl FnOnce() -> Result<PathControl, ClingoError>,
    f: impl FnOnce(&mut PathControl) -> Result<T, ClingoError>,
) -> Result<T, ClingoError> {
    let key = control_key(solver, objective);
    let taken = CONTROLS.with_borrow_mut(|controls| {
        controls
            .iter()
            .position(|(k, _)| *k == key)
            .map(|i| controls.remove(i).1)
    });
    let mut pc = match taken {
        Some(pc) => pc,
        None => ground()?,
    };
    let out = f(&mut pc)?;
    CONTROLS.with_borrow_mut(|controls| {
        if controls.len() >= CONTROLS_PER_THREAD {
            controls.remove(0);
        }
        controls.push((key, pc));
    });
    Ok(out)
}
/// A clingo control with the path program (`rules`, then `facts`) grounded, its constants
/// (`objective`, `rpp`, `pb`, `tc`) set from `objective` and the turn cost.
fn grounded(rules: &str, facts: &str, objective: Objective) -> Result<Control, ClingoError> {
    let (kind, rpp, pb) = match objective {
        Objective::Distance { risk_per_percent } => (1, risk_per_percent, 0),
        Objective::Behaviors {
            per_behavior,
            risk_per_percent,
        } => (2, risk_per_percent, per_behavior),
    };
    let mut args: Vec<String> = OPTIONS.iter().map(|s| s.to_string()).collect();
    for (name, value) in [
        ("objective", kind),
        ("rpp", rpp),
        ("pb", pb),
        ("tc", super::vocab::TURN_COST),
    ] {
        args.push(format!("-c {name}={value}"));
    }
    let mut ctl = control(args)?;
    let mut program = String::with_capacity(rules.len() + facts.len());
    program.push_str(rules);
    program.push_str(facts);
    ctl.add("base", &[], &program)?;
    ctl.ground(&[Part::new("base", vec![])?])?;
    Ok(ctl)
}
