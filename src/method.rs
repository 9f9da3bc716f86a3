//! The planning methods — GLAD, GLAD-SVM and the baselines TPAD, TMPUD and MINI — and what each one
//! is ([`Method::spec`]): its label, how it prices a leg, what it perceives merge risk with, whether
//! it weighs preferences, and whether its authors' code is published.
//!
//! Free of the planner (and of clingo) so that [`crate::paper`], the trainer and every other part
//! that only names a method reach it without the `planner` feature; the planner re-exports it as
//! `planner::Method` and adds the behavior layer's objective of each method.

use serde::{Deserialize, Serialize};

/// A planning method. What each one is — its label, how it prices a leg, what it perceives merge
/// risk with — is [`Method::spec`], the one place to add a method; its numbers in the paper are
/// [`crate::paper`]'s, keyed by it.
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
    /// Whether the authors published its code; `false` for the baselines, which are this project's
    /// readings of the paper's text (approximations).
    pub authors_code: bool,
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
        match self {
            Method::Glad => MethodSpec {
                label: "GLAD",
                cost: LegCost::Distance,
                perceives: Some(Perception::SeAnn),
                uses_preferences: true,
                authors_code: true,
            },
            Method::GladSvm => MethodSpec {
                label: "GLAD-SVM",
                cost: LegCost::Distance,
                perceives: Some(Perception::SeSvm),
                uses_preferences: true,
                authors_code: true,
            },
            Method::Tpad => MethodSpec {
                label: "TPAD",
                cost: LegCost::Distance,
                perceives: None,
                uses_preferences: true,
                authors_code: false,
            },
            Method::Tmpud => MethodSpec {
                label: "TMPUD",
                cost: LegCost::Distance,
                perceives: Some(Perception::TargetLaneGap),
                uses_preferences: false,
                authors_code: false,
            },
            Method::Mini => MethodSpec {
                label: "MINI",
                cost: LegCost::Behaviors { per_behavior: 80 },
                perceives: Some(Perception::SeAnn),
                uses_preferences: true,
                authors_code: false,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_reads_back_from_its_label() {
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
