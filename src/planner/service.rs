//! The service layer: a request (start, destination, tasks each doable at one of several POIs,
//! ordering preferences with penalties), the service plans it admits (task orders × POI choices), and
//! their evaluation on top of the behavior layer.
//!
//! ```toml
//! start = "start"
//! destination = "home"
//! [[task]]
//! name = "get gas"
//! at = ["gas station 1", "gas station 2"]
//! [[preference]]          # "get gas" should come before "pick up the kid"
//! first = "get gas"
//! then = "pick up the kid"
//! penalty = 300
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::map::{LaneIdx, Map};

/// A request as written in TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServiceRequest {
    /// Where the ego starts: a POI name.
    pub start: String,
    /// Where it must end: a POI name.
    pub destination: String,
    /// What it must do on the way, in any order.
    #[serde(rename = "task", default)]
    pub tasks: Vec<Task>,
    /// Soft ordering constraints.
    #[serde(rename = "preference", default)]
    pub preferences: Vec<Preference>,
}

/// One task: done at any one of its POIs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Its name.
    pub name: String,
    /// POIs where it can be done.
    pub at: Vec<String>,
}

/// `first` should be done before `then`; otherwise `penalty` is paid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preference {
    /// The task wanted earlier.
    pub first: String,
    /// The task wanted later.
    pub then: String,
    /// Cost of violating it.
    pub penalty: f64,
    /// Why (free text).
    #[serde(default)]
    pub reason: String,
}

/// A request that cannot be served.
#[derive(Debug, thiserror::Error)]
pub enum RequestError {
    /// The file cannot be read.
    #[error("cannot read service request {path}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not TOML of a request's shape.
    #[error("service request {path} is not a request in TOML")]
    Syntax {
        /// The file.
        path: String,
        /// What the TOML parser said.
        source: toml::de::Error,
    },
    /// A POI the map does not have.
    #[error("service request: unknown POI `{name}` (the map has: {known})")]
    UnknownPoi {
        /// The name.
        name: String,
        /// The map's POIs.
        known: String,
    },
    /// Something else inconsistent.
    #[error("service request: {0}")]
    Invalid(String),
}

/// The paper's request: pick up the kid at school, get gas, buy groceries, go home; gas before
/// school (the kid dislikes the smell) and groceries after school (the kid likes shopping).
pub const PAPER_REQUEST: &str = r#"start = "start"
destination = "home"

[[task]]
name = "pick up the kid"
at = ["school"]

[[task]]
name = "get gas"
at = ["gas station 1", "gas station 2"]

[[task]]
name = "buy groceries"
at = ["grocery store 1", "grocery store 2"]

[[preference]]
first = "get gas"
then = "pick up the kid"
penalty = 300
reason = "the kid dislikes the smell of gas"

[[preference]]
first = "pick up the kid"
then = "buy groceries"
penalty = 300
reason = "the kid likes shopping"
"#;

/// A request resolved on a map: lanes instead of names.
#[derive(Debug, Clone)]
pub struct ResolvedRequest {
    /// The request.
    pub request: ServiceRequest,
    /// Start lane.
    pub start: LaneIdx,
    /// Destination lane.
    pub destination: LaneIdx,
    /// Per task, its POIs as (name, lane).
    pub tasks: Vec<Vec<(String, LaneIdx)>>,
    /// Preferences as (first task, then task, penalty).
    pub preferences: Vec<(usize, usize, f64)>,
    /// The service plans, listed on first use (the simulations replan thousands of times).
    plans: std::sync::OnceLock<Vec<ServicePlan>>,
}

/// One service plan: an order of the tasks and a POI for each.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ServicePlan {
    /// Task indices in visiting order.
    pub order: Vec<usize>,
    /// For each visit (in order), the chosen POI name.
    pub pois: Vec<String>,
    /// Lanes to reach in order, the start first and the destination last.
    pub waypoints: Vec<LaneIdx>,
}

impl ServiceRequest {
    /// Parses TOML; `path` names the source in errors.
    pub fn from_toml(text: &str, path: &str) -> Result<Self, RequestError> {
        toml::from_str(text).map_err(|source| RequestError::Syntax {
            path: path.to_owned(),
            source,
        })
    }

    /// Reads a TOML file.
    pub fn load(path: &Path) -> Result<Self, RequestError> {
        let text = std::fs::read_to_string(path).map_err(|source| RequestError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The paper's request.
    pub fn paper() -> Self {
        Self::from_toml(PAPER_REQUEST, "<built-in paper request>").expect("built-in request parses")
    }

    /// Resolves POI names to lanes of `map`.
    pub fn resolve(&self, map: &Map) -> Result<ResolvedRequest, RequestError> {
        let known = || {
            map.pois
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let lane = |name: &str| {
            map.poi(name)
                .map(|p| p.lane)
                .ok_or_else(|| RequestError::UnknownPoi {
                    name: name.to_owned(),
                    known: known(),
                })
        };
        let start = lane(&self.start)?;
        let destination = lane(&self.destination)?;
        let mut tasks = Vec::new();
        for t in &self.tasks {
            if t.at.is_empty() {
                return Err(RequestError::Invalid(format!(
                    "task `{}` has no POI to be done at",
                    t.name
                )));
            }
            tasks.push(
                t.at.iter()
                    .map(|n| Ok((n.clone(), lane(n)?)))
                    .collect::<Result<Vec<_>, RequestError>>()?,
            );
        }
        let task_index = |name: &str| {
            self.tasks
                .iter()
                .position(|t| t.name == name)
                .ok_or_else(|| {
                    RequestError::Invalid(format!("a preference names the unknown task `{name}`"))
                })
        };
        let preferences = self
            .preferences
            .iter()
            .map(|p| Ok((task_index(&p.first)?, task_index(&p.then)?, p.penalty)))
            .collect::<Result<Vec<_>, RequestError>>()?;
        if tasks.len() > 7 {
            return Err(RequestError::Invalid(format!(
                "{} tasks: at most 7 are supported (the plans are enumerated)",
                tasks.len()
            )));
        }
        Ok(ResolvedRequest {
            request: self.clone(),
            start,
            destination,
            tasks,
            preferences,
            plans: std::sync::OnceLock::new(),
        })
    }
}

impl ResolvedRequest {
    /// Every service plan: each order of the tasks with each choice of POI (listed once, on the
    /// first call).
    pub fn service_plans(&self) -> &[ServicePlan] {
        self.plans.get_or_init(|| self.list_service_plans())
    }

    fn list_service_plans(&self) -> Vec<ServicePlan> {
        let n = self.tasks.len();
        let mut orders = Vec::new();
        permutations(&mut (0..n).collect::<Vec<_>>(), 0, &mut orders);
        let mut plans = Vec::new();
        for order in orders {
            let mut choices: Vec<Vec<usize>> = vec![Vec::new()];
            for &t in &order {
                choices = choices
                    .into_iter()
                    .flat_map(|c| {
                        (0..self.tasks[t].len()).map(move |k| [c.clone(), vec![k]].concat())
                    })
                    .collect();
            }
            for choice in choices {
                let mut waypoints = vec![self.start];
                let mut pois = Vec::new();
                for (&t, &k) in order.iter().zip(&choice) {
                    let (name, lane) = &self.tasks[t][k];
                    pois.push(name.clone());
                    waypoints.push(*lane);
                }
                waypoints.push(self.destination);
                plans.push(ServicePlan {
                    order: order.clone(),
                    pois,
                    waypoints,
                });
            }
        }
        plans
    }

    /// Total penalty of the preferences a task order violates.
    pub fn violations(&self, order: &[usize]) -> (u32, f64) {
        // A task not in the order ranks after every task in it.
        let pos = |t: usize| order.iter().position(|&x| x == t).unwrap_or(order.len());
        // Summed in preference order from −0.0, as `Iterator::sum` does, without a list
        // (replanning asks at every merge).
        self.preferences
            .iter()
            .filter(|(a, b, _)| pos(*a) > pos(*b))
            .fold((0, -0.0), |(n, sum), p| (n + 1, sum + p.2))
    }
}

fn permutations(items: &mut Vec<usize>, k: usize, out: &mut Vec<Vec<usize>>) {
    if k == items.len() {
        out.push(items.clone());
        return;
    }
    for i in k..items.len() {
        items.swap(k, i);
        permutations(items, k + 1, out);
        items.swap(k, i);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_request_has_24_service_plans() {
        let map = Map::builtin();
        let r = ServiceRequest::paper().resolve(&map).unwrap();
        let plans = r.service_plans();
        assert_eq!(plans.len(), 24);
        // gas, kid, groceries violates nothing; groceries, kid, gas violates both.
        let t = |name: &str| r.request.tasks.iter().position(|x| x.name == name).unwrap();
        assert_eq!(
            r.violations(&[t("get gas"), t("pick up the kid"), t("buy groceries")])
                .0,
            0
        );
        assert_eq!(
            r.violations(&[t("buy groceries"), t("pick up the kid"), t("get gas")]),
            (2, 600.0)
        );
    }

    #[test]
    fn unknown_pois_and_tasks_are_refused() {
        let map = Map::builtin();
        let mut req = ServiceRequest::paper();
        req.tasks[0].at = vec!["library".into()];
        assert!(matches!(
            req.resolve(&map),
            Err(RequestError::UnknownPoi { .. })
        ));
        let mut req = ServiceRequest::paper();
        req.preferences[0].first = "walk the dog".into();
        assert!(req
            .resolve(&map)
            .unwrap_err()
            .to_string()
            .contains("walk the dog"));
        assert!(ServiceRequest::from_toml("start = 3", "x.toml")
            .unwrap_err()
            .to_string()
            .contains("x.toml"));
    }
}
