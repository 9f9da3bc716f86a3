//! The planning methods — GLAD, GLAD-SVM and the baselines TPAD, TMPUD and MINI — and what each
//! weighs; who solves a leg ([`LegSolver`]); the authors' price of merge risk.

use serde::{Deserialize, Serialize};

use super::vocab::Objective;

/// Who solves a leg's behavior plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum LegSolver {
    /// clingo, on the ASP program (`behaviors.lp`) and the map's facts.
    #[default]
    Clingo,
    /// The exact search (`planner::search`) over the same model: the same optimum, thousands of times
    /// faster (no grounding), for simulations that replan at every merge.
    Search,
}

/// A planning method. What each one is — its label, how it prices a leg, what it perceives merge
/// risk with, its entry in the paper — is [`Method::spec`], the one place to add a method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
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

/// What a method estimates merge risk with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Perception {
    /// The SE-ANN estimator on the onboard cameras.
    SeAnn,
    /// The SE-SVM estimator on the onboard cameras.
    SeSvm,
    /// A non-visual rule: a vehicle in the target lane within a gap.
    TargetLaneGap,
}

/// How a method prices a leg's behaviors, before risk and preferences.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegCost {
    /// The distance driven.
    Distance,
    /// A fixed price per behavior, whatever its length.
    Behaviors {
        /// The price of one behavior.
        per_behavior: u32,
    },
}

/// Everything a planner method is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MethodSpec {
    /// Display name (tables, JSON, pictures).
    pub label: &'static str,
    /// How it prices a leg.
    pub cost: LegCost,
    /// What it perceives merge risk with; `None`: it never estimates, so it neither weighs risk
    /// nor replans.
    pub perceives: Option<Perception>,
    /// Whether it weighs the request's preferences.
    pub uses_preferences: bool,
    /// Its name in the paper's results ([`crate::paper`]); `None` for a method the paper has not.
    pub paper: Option<crate::paper::Method>,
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

    /// What the method is.
    pub const fn spec(self) -> MethodSpec {
        use crate::paper::Method as Paper;
        match self {
            Method::Glad => MethodSpec {
                label: "GLAD",
                cost: LegCost::Distance,
                perceives: Some(Perception::SeAnn),
                uses_preferences: true,
                paper: Some(Paper::Glad),
            },
            Method::GladSvm => MethodSpec {
                label: "GLAD-SVM",
                cost: LegCost::Distance,
                perceives: Some(Perception::SeSvm),
                uses_preferences: true,
                paper: Some(Paper::GladSvm),
            },
            Method::Tpad => MethodSpec {
                label: "TPAD",
                cost: LegCost::Distance,
                perceives: None,
                uses_preferences: true,
                paper: Some(Paper::Tpad),
            },
            Method::Tmpud => MethodSpec {
                label: "TMPUD",
                cost: LegCost::Distance,
                perceives: Some(Perception::TargetLaneGap),
                uses_preferences: false,
                paper: Some(Paper::Tmpud),
            },
            Method::Mini => MethodSpec {
                label: "MINI",
                cost: LegCost::Behaviors { per_behavior: 80 },
                perceives: Some(Perception::SeAnn),
                uses_preferences: true,
                paper: Some(Paper::Mini),
            },
        }
    }

    /// Display name.
    pub fn label(self) -> &'static str {
        self.spec().label
    }

    /// The method whose [`label`](Self::label) is `label`.
    pub fn from_label(label: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.label() == label)
    }

    /// The behavior layer's objective with the authors' price of risk
    /// ([`AUTHORS_RISK_PER_PERCENT`]).
    pub fn objective(self) -> Objective {
        self.objective_with(AUTHORS_RISK_PER_PERCENT)
    }

    /// The behavior layer's objective with `risk_per_percent` per percent of merge risk (0 for a
    /// method that does not estimate risk).
    pub fn objective_with(self, risk_per_percent: u32) -> Objective {
        let spec = self.spec();
        let risk_per_percent = if spec.perceives.is_some() {
            risk_per_percent
        } else {
            0
        };
        match spec.cost {
            LegCost::Distance => Objective::Distance { risk_per_percent },
            LegCost::Behaviors { per_behavior } => Objective::Behaviors {
                per_behavior,
                risk_per_percent,
            },
        }
    }

    /// Whether it weighs the preferences.
    pub fn uses_preferences(self) -> bool {
        self.spec().uses_preferences
    }

    /// Whether it estimates merge safety at all (and so replans on what it perceives).
    pub fn uses_safety(self) -> bool {
        self.spec().perceives.is_some()
    }

    /// What it perceives merge risk with.
    pub fn perception(self) -> Option<Perception> {
        self.spec().perceives
    }
}

/// A method prints as its label (padding and alignment apply).
impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.label())
    }
}

/// A method is written by its label ("GLAD", "GLAD-SVM", …) in results, JSON and shard files, as
/// the tables print it.
impl Serialize for Method {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.label())
    }
}

/// Reads a label; an unknown one is an error naming it.
impl<'de> Deserialize<'de> for Method {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let label = String::deserialize(d)?;
        Method::from_label(&label)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown method `{label}`")))
    }
}

/// The authors' price of merge risk, [`crate::paper::RISK_PER_PERCENT`]: 500 per percent
/// (`risk_alpha × int(100 p)` in their code; the paper's Eq. 1 reads α₂ = 500 per unit of μ, i.e.
/// 5 a percent).
pub const AUTHORS_RISK_PER_PERCENT: u32 = crate::paper::RISK_PER_PERCENT;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_keeps_its_objective() {
        let r = 150;
        assert_eq!(
            Method::Glad.objective_with(r),
            Objective::Distance {
                risk_per_percent: r
            }
        );
        assert_eq!(
            Method::Tpad.objective_with(r),
            Objective::Distance {
                risk_per_percent: 0
            }
        );
        assert_eq!(
            Method::Mini.objective_with(r),
            Objective::Behaviors {
                per_behavior: 80,
                risk_per_percent: r
            }
        );
        assert!(!Method::Tmpud.uses_preferences() && Method::Tmpud.uses_safety());
        assert!(!Method::Tpad.uses_safety());
        for m in Method::ALL {
            assert_eq!(Method::from_label(m.label()), Some(m));
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(json, format!("\"{}\"", m.label()));
            assert_eq!(serde_json::from_str::<Method>(&json).unwrap(), m);
        }
        let e = serde_json::from_str::<Method>("\"GLAD-X\"").unwrap_err();
        assert!(e.to_string().contains("unknown method `GLAD-X`"), "{e}");
    }
}
