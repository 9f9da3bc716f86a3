//! The authors' abstract lane graph of Town05 (`maps/Town05.authors.toml`): 156 numbered lanes with
//! their Town05 (road, OpenDRIVE lane) and planning cost, the five actions between them, the POI
//! candidates and the fixed request of their figure.
//!
//! The file is the project's own re-expression of facts about CARLA's Town05 in the numbering of
//! the authors' repository (its header and `maps/README.md` give the provenance). Lanes are
//! numbered 1…N as in their ASP facts; [`LaneNo`] 0 is never a lane.

use std::path::{Path, PathBuf};

use serde::Deserialize;

/// A lane number of the authors' graph, 1…N (their ASP `lane(1..156)`).
pub type LaneNo = u16;

/// The built-in authors' graph (`maps/Town05.authors.toml`).
pub const BUILTIN_AUTHORS_GRAPH: &str = include_str!("../../../maps/Town05.authors.toml");

/// One action of a leg plan, in the order the depth-first enumerator tries them (their
/// `rulesDriving.asp`: `changeleft`, `changeright`, `forward`, `turnleft`, `turnright`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Action {
    /// Change to the lane on the left (`leftof(L2, L1)`): a merge.
    ChangeLeft,
    /// Change to the lane on the right (`leftof(L1, L2)`): a merge.
    ChangeRight,
    /// Go straight on (`passsignal`).
    Forward,
    /// Turn left (`lturn`).
    TurnLeft,
    /// Turn right (`rturn`).
    TurnRight,
}

impl Action {
    /// All actions in the enumerator's fixed order.
    pub const DFS_ORDER: [Action; 5] = [
        Action::ChangeLeft,
        Action::ChangeRight,
        Action::Forward,
        Action::TurnLeft,
        Action::TurnRight,
    ];

    /// Whether the action is a lane change (a merge).
    pub const fn is_change(self) -> bool {
        matches!(self, Action::ChangeLeft | Action::ChangeRight)
    }

    /// Whether the action is a turn (charged [`AuthorsGraph::turn_cost`] in planning).
    pub const fn is_turn(self) -> bool {
        matches!(self, Action::TurnLeft | Action::TurnRight)
    }

    /// The lane change that undoes this one, if it is a lane change.
    pub const fn opposite_change(self) -> Option<Action> {
        match self {
            Action::ChangeLeft => Some(Action::ChangeRight),
            Action::ChangeRight => Some(Action::ChangeLeft),
            _ => None,
        }
    }

    const fn index(self) -> usize {
        self as usize
    }
}

/// One lane of the authors' graph.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AuthorsLane {
    /// Its number.
    pub n: LaneNo,
    /// The Town05 OpenDRIVE `<road id>` it lies on.
    pub road: String,
    /// The OpenDRIVE `<lane id>` on that road.
    pub od_lane: i32,
    /// Planning and evaluation cost: the lane's waypoint count, about one per metre (m).
    pub cost: u32,
}

/// A service request on the authors' graph: start, home, a school and two candidate lanes each for
/// gas and groceries, and the price of a violated preference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AuthorsRequest {
    /// Where the car starts (their `init_lane`).
    pub start: LaneNo,
    /// Where it ends (their `home_lane`).
    pub home: LaneNo,
    /// The school.
    pub school: LaneNo,
    /// Gas station 1 and 2.
    pub gas: [LaneNo; 2],
    /// Grocery store 1 and 2.
    pub grocery: [LaneNo; 2],
    /// Cost of one violated preference (gas before school, groceries after school).
    pub penalty: u32,
}

impl AuthorsRequest {
    /// The seven lanes in their `POIs_lane.npy` order: start, home, school, gas 1, gas 2,
    /// grocery 1, grocery 2.
    pub fn lanes(&self) -> [LaneNo; 7] {
        [
            self.start,
            self.home,
            self.school,
            self.gas[0],
            self.gas[1],
            self.grocery[0],
            self.grocery[1],
        ]
    }
}

/// The authors' lane graph with its request data.
#[derive(Debug, Clone)]
pub struct AuthorsGraph {
    /// The lanes, `lanes[n - 1]` is lane `n`.
    pub lanes: Vec<AuthorsLane>,
    /// Per lane (index `n - 1`), the lane each [`Action`] leads to.
    next: Vec<[Option<LaneNo>; 5]>,
    /// The `leftof` facts as `[left, right]`, in file order.
    pub leftof: Vec<[LaneNo; 2]>,
    /// The `lturn` facts as `[from, to]`.
    pub lturn: Vec<[LaneNo; 2]>,
    /// The `rturn` facts.
    pub rturn: Vec<[LaneNo; 2]>,
    /// The `passsignal` facts.
    pub passsignal: Vec<[LaneNo; 2]>,
    /// Most actions of a leg plan (their `n`).
    pub horizon: u32,
    /// Planning cost of one turn.
    pub turn_cost: u32,
    /// The lanes a random request draws its POIs from, in order.
    pub candidates: Vec<LaneNo>,
    /// The fixed request of their figure.
    pub request: AuthorsRequest,
}

/// An authors' graph file that cannot be used. Each names the file and what is wrong with it.
#[derive(Debug, thiserror::Error)]
pub enum AuthorsGraphError {
    /// The file could not be read.
    #[error("cannot read authors' lane graph {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not TOML of the expected shape.
    #[error("authors' lane graph {path} is not the expected TOML (horizon, turn_cost, start, home, lanes, leftof, lturn, rturn, passsignal, poi_candidates, [request])")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// What the TOML parser said.
        source: toml::de::Error,
    },
    /// Parsed, but the content is inconsistent.
    #[error("authors' lane graph {path}: {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRequest {
    school: LaneNo,
    gas: [LaneNo; 2],
    grocery: [LaneNo; 2],
    penalty: u32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGraph {
    horizon: u32,
    turn_cost: u32,
    start: LaneNo,
    home: LaneNo,
    lanes: Vec<(LaneNo, String, i32, u32)>,
    leftof: Vec<[LaneNo; 2]>,
    lturn: Vec<[LaneNo; 2]>,
    rturn: Vec<[LaneNo; 2]>,
    passsignal: Vec<[LaneNo; 2]>,
    poi_candidates: Vec<LaneNo>,
    request: RawRequest,
}

/// The lane rows of a graph file, which must be numbered 1, 2, … in order, and at least one.
fn numbered_lanes(
    rows: Vec<(LaneNo, String, i32, u32)>,
    path: &Path,
) -> Result<Vec<AuthorsLane>, AuthorsGraphError> {
    let bad = |reason: String| AuthorsGraphError::Invalid {
        path: path.to_owned(),
        reason,
    };
    let mut lanes = Vec::with_capacity(rows.len());
    for (k, (n, road, od_lane, cost)) in rows.into_iter().enumerate() {
        if n as usize != k + 1 {
            return Err(bad(format!(
                "lanes must be numbered 1, 2, … in order; row {} has lane {n}",
                k + 1
            )));
        }
        lanes.push(AuthorsLane {
            n,
            road,
            od_lane,
            cost,
        });
    }
    if lanes.is_empty() {
        return Err(bad("no lanes".into()));
    }
    Ok(lanes)
}

/// The checks of a graph file's references to its `count` lanes.
struct Check<'p> {
    path: &'p Path,
    count: usize,
}

impl Check<'_> {
    /// The file's error with `reason`.
    fn bad(&self, reason: String) -> AuthorsGraphError {
        AuthorsGraphError::Invalid {
            path: self.path.to_owned(),
            reason,
        }
    }

    /// `l` when it is one of the lanes; `what` names the reference in the error.
    fn known(&self, l: LaneNo, what: &str) -> Result<LaneNo, AuthorsGraphError> {
        if l >= 1 && l as usize <= self.count {
            Ok(l)
        } else {
            Err(self.bad(format!(
                "{what} names lane {l}, not one of 1…{}",
                self.count
            )))
        }
    }

    /// Each lane's successor per action, from the `leftof`, `lturn`, `rturn` and `passsignal`
    /// pairs: an action may lead to one lane only.
    fn successors(&self, raw: &RawGraph) -> Result<Vec<[Option<LaneNo>; 5]>, AuthorsGraphError> {
        let mut next = vec![[None; 5]; self.count];
        let mut link = |from: LaneNo, to: LaneNo, a: Action, what: &str| {
            self.known(from, what)?;
            self.known(to, what)?;
            let slot = &mut next[from as usize - 1][a.index()];
            match *slot {
                Some(old) if old != to => Err(self.bad(format!(
                    "{what}: lane {from} has two {a:?} successors, {old} and {to}"
                ))),
                _ => {
                    *slot = Some(to);
                    Ok(())
                }
            }
        };
        for &[l, r] in &raw.leftof {
            link(r, l, Action::ChangeLeft, "leftof")?;
            link(l, r, Action::ChangeRight, "leftof")?;
        }
        for &[a, b] in &raw.lturn {
            link(a, b, Action::TurnLeft, "lturn")?;
        }
        for &[a, b] in &raw.rturn {
            link(a, b, Action::TurnRight, "rturn")?;
        }
        for &[a, b] in &raw.passsignal {
            link(a, b, Action::Forward, "passsignal")?;
        }
        Ok(next)
    }

    /// The POI candidates: lanes of the graph, each once, neither the start nor home.
    fn candidates(
        &self,
        candidates: &[LaneNo],
        request: &AuthorsRequest,
    ) -> Result<(), AuthorsGraphError> {
        let mut seen = std::collections::HashSet::new();
        for &c in candidates {
            self.known(c, "poi_candidates")?;
            if c == request.start || c == request.home {
                return Err(self.bad(format!(
                    "poi_candidates holds lane {c}, the start or home lane"
                )));
            }
            if !seen.insert(c) {
                return Err(self.bad(format!("poi_candidates holds lane {c} twice")));
            }
        }
        Ok(())
    }
}

impl AuthorsGraph {
    /// The built-in graph (`maps/Town05.authors.toml`, embedded in the binary).
    pub fn builtin() -> Self {
        Self::parse(
            BUILTIN_AUTHORS_GRAPH,
            Path::new("<built-in Town05.authors.toml>"),
        )
        .expect("the built-in authors' graph is valid")
    }

    /// Reads a graph file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, AuthorsGraphError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| AuthorsGraphError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses graph text; `path` only labels errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, AuthorsGraphError> {
        let mut raw: RawGraph =
            toml::from_str(text).map_err(|source| AuthorsGraphError::Syntax {
                path: path.to_owned(),
                source,
            })?;
        let lanes = numbered_lanes(std::mem::take(&mut raw.lanes), path)?;
        let check = Check {
            path,
            count: lanes.len(),
        };
        let next = check.successors(&raw)?;
        let request = AuthorsRequest {
            start: check.known(raw.start, "start")?,
            home: check.known(raw.home, "home")?,
            school: check.known(raw.request.school, "request.school")?,
            gas: [
                check.known(raw.request.gas[0], "request.gas")?,
                check.known(raw.request.gas[1], "request.gas")?,
            ],
            grocery: [
                check.known(raw.request.grocery[0], "request.grocery")?,
                check.known(raw.request.grocery[1], "request.grocery")?,
            ],
            penalty: raw.request.penalty,
        };
        check.candidates(&raw.poi_candidates, &request)?;
        if raw.horizon == 0 {
            return Err(check.bad("horizon must be at least 1".into()));
        }
        Ok(Self {
            lanes,
            next,
            leftof: raw.leftof,
            lturn: raw.lturn,
            rturn: raw.rturn,
            passsignal: raw.passsignal,
            horizon: raw.horizon,
            turn_cost: raw.turn_cost,
            candidates: raw.poi_candidates,
            request,
        })
    }

    /// Number of lanes.
    pub fn lane_count(&self) -> usize {
        self.lanes.len()
    }

    /// Whether `lane` is one of the graph's lanes.
    pub fn has_lane(&self, lane: LaneNo) -> bool {
        lane >= 1 && lane as usize <= self.lanes.len()
    }

    /// The lane `a` leads to from `lane`, if any.
    pub fn step(&self, lane: LaneNo, a: Action) -> Option<LaneNo> {
        self.next
            .get((lane as usize).wrapping_sub(1))
            .and_then(|n| n[a.index()])
    }

    /// The cost of `lane` (waypoints, ≈ m).
    pub fn cost(&self, lane: LaneNo) -> u32 {
        self.lanes[lane as usize - 1].cost
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_counts() {
        let g = AuthorsGraph::builtin();
        assert_eq!(g.lane_count(), 156);
        assert_eq!(g.leftof.len(), 78);
        assert_eq!(g.lturn.len(), 63);
        assert_eq!(g.rturn.len(), 68);
        assert_eq!(g.passsignal.len(), 142);
        assert_eq!((g.request.start, g.request.home), (37, 47));
        assert_eq!(g.request.lanes(), [37, 47, 17, 107, 60, 72, 138]);
        assert_eq!(g.request.penalty, 300);
        assert_eq!((g.horizon, g.turn_cost), (10, 25));
        assert_eq!(g.candidates.len(), 76);
        assert_eq!(&g.candidates[..4], &[103, 106, 1, 4]);
        let distinct: std::collections::HashSet<_> = g.candidates.iter().collect();
        assert_eq!(distinct.len(), 76);
        assert!(!g.candidates.contains(&37) && !g.candidates.contains(&47));
        // Every lane appears in some fact.
        for n in 1..=156u16 {
            assert!(
                Action::DFS_ORDER.iter().any(|&a| g.step(n, a).is_some())
                    || g.passsignal
                        .iter()
                        .chain(&g.lturn)
                        .chain(&g.rturn)
                        .any(|p| p[1] == n),
                "lane {n} in no fact"
            );
        }
    }

    #[test]
    fn leftof_pairs_are_adjacent_same_direction_lanes_of_one_road() {
        let g = AuthorsGraph::builtin();
        for &[l, r] in &g.leftof {
            let (a, b) = (&g.lanes[l as usize - 1], &g.lanes[r as usize - 1]);
            assert_eq!(a.road, b.road, "leftof({l}, {r})");
            assert_eq!(a.od_lane.signum(), b.od_lane.signum(), "leftof({l}, {r})");
            assert_eq!((a.od_lane - b.od_lane).abs(), 1, "leftof({l}, {r})");
            assert_eq!(g.step(r, Action::ChangeLeft), Some(l));
            assert_eq!(g.step(l, Action::ChangeRight), Some(r));
        }
    }

    #[test]
    fn bad_files_are_named() {
        let text = BUILTIN_AUTHORS_GRAPH.replace("start = 37", "start = 999");
        let e = AuthorsGraph::parse(&text, Path::new("x.toml")).unwrap_err();
        assert!(
            e.to_string().contains("x.toml") && e.to_string().contains("999"),
            "{e}"
        );
        let e = AuthorsGraph::parse("lanes = 3", Path::new("y.toml")).unwrap_err();
        assert!(e.to_string().contains("y.toml"), "{e}");
        let text =
            BUILTIN_AUTHORS_GRAPH.replacen("passsignal = [\n", "passsignal = [\n  [37, 1],\n", 1);
        let e = AuthorsGraph::parse(&text, Path::new("z.toml")).unwrap_err();
        assert!(e.to_string().contains("two Forward successors"), "{e}");
    }
}
