//! The planning methods — GLAD, GLAD-SVM and the baselines TPAD, TMPUD and MINI — and what each
//! weighs; who solves a leg ([`LegSolver`]); the authors' price of merge risk.

use serde::Serialize;

use super::vocab::Objective;

/// Who solves a leg's behavior plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum LegSolver {
    /// clingo, on the ASP program (`behaviors.lp`) and the map's facts.
    #[default]
    Clingo,
    /// The exact search of [`search`] over the same model: the same optimum, thousands of times
    /// faster (no grounding), for simulations that replan at every merge.
    Search,
}

/// A planning method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// GLAD with the SE-ANN estimator: cost + risk + preferences.
    Glad,
    /// GLAD with the SE-SVM estimator.
    GladSvm,
    /// Ignores safety: cost + preferences.
    Tpad,
    /// Ignores preferences; risk from a non-visual model of the target lane's vehicles.
    Tmpud,
    /// Cost = behaviors × 80, keeps safety and preferences.
    Mini,
}

impl Method {
    /// All methods, GLAD first.
    pub const ALL: [Method; 5] = [
        Method::Glad,
        Method::GladSvm,
        Method::Tpad,
        Method::Tmpud,
        Method::Mini,
    ];

    /// Display name.
    pub fn label(self) -> &'static str {
        match self {
            Method::Glad => "GLAD",
            Method::GladSvm => "GLAD-SVM",
            Method::Tpad => "TPAD",
            Method::Tmpud => "TMPUD",
            Method::Mini => "MINI",
        }
    }

    /// The behavior layer's objective with the authors' price of risk
    /// ([`AUTHORS_RISK_PER_PERCENT`]).
    pub fn objective(self) -> Objective {
        self.objective_with(AUTHORS_RISK_PER_PERCENT)
    }

    /// The behavior layer's objective with `risk_per_percent` per percent of merge risk.
    pub fn objective_with(self, risk_per_percent: u32) -> Objective {
        match self {
            Method::Tpad => Objective::Distance {
                risk_per_percent: 0,
            },
            Method::Mini => Objective::Behaviors {
                per_behavior: 80,
                risk_per_percent,
            },
            _ => Objective::Distance { risk_per_percent },
        }
    }

    /// Whether it weighs the preferences.
    pub fn uses_preferences(self) -> bool {
        self != Method::Tmpud
    }

    /// Whether it estimates merge safety at all.
    pub fn uses_safety(self) -> bool {
        self != Method::Tpad
    }
}

/// The authors' price of merge risk, [`crate::paper::RISK_PER_PERCENT`]: 500 per percent
/// (`risk_alpha × int(100 p)` in their code; the paper's Eq. 1 reads α₂ = 500 per unit of μ, i.e.
/// 5 a percent).
pub const AUTHORS_RISK_PER_PERCENT: u32 = crate::paper::RISK_PER_PERCENT;
