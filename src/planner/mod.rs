//! The GLAD layered planner: the service layer chooses an order of the tasks and their POIs, the
//! behavior layer (ASP, solved by clingo) plans the driving behaviors of each leg, and merge safety
//! estimates enter the behavior layer's cost as risk. GLAD and its baselines differ only in what they
//! weigh ([`Method`]).

pub mod asp;
pub mod authors;
pub mod layered;
pub mod look_ahead;
pub mod method;
pub mod motion;
mod paths;
pub mod safety;
pub mod search;
pub mod service;
pub mod unseen;
pub mod vocab;

pub use asp::Solver;
pub use layered::{ChosenPlan, Planner};
pub use method::{LegCost, LegSolver, Method, MethodSpec, Perception, AUTHORS_RISK_PER_PERCENT};
pub use service::{RequestError, ResolvedRequest, ServicePlan, ServiceRequest};
pub use unseen::{Forecasts, UnseenPrices, UnseenPricing};
pub use vocab::{
    objective_value, risk_percent, Behavior, FirstStep, Objective, PlanCost, SafetyTable,
    SolveError, Step,
};
