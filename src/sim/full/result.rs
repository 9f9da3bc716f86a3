//! The outcome of a full trip: the merges it met and what followed each, the ego's contacts, its
//! track and its utility, which charges each unsafe event apart.

use serde::{Deserialize, Serialize};

use crate::planner::Step;
use crate::sim::abstract_sim::UtilityWeights;

/// A merge met on the trip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MergeEvent {
    /// Where the ego was when it decided (m).
    pub at: [f32; 2],
    /// Simulated time (s) of the decision (the merge begins then when taken).
    pub time_s: f64,
    /// The merge.
    pub step: Step,
    /// μ, when estimated.
    pub mu: Option<f64>,
    /// Whether the ego took it.
    pub taken: bool,
    /// What followed it, watched for the merge window from its beginning (`None` when not taken).
    pub outcome: Option<MergeOutcome>,
}

pub use crate::sim::watch::MergeOutcome;

/// A contact of the ego with another vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CollisionEvent {
    /// Where the ego was (m).
    pub at: [f32; 2],
    /// Simulated time (s).
    pub time_s: f64,
    /// The other vehicle.
    pub other: crate::world::VehicleId,
    /// Whether it came within 10 s of the ego beginning a merge (the paper's window).
    pub after_merge: bool,
    /// Whether the ego was in a junction.
    pub in_junction: bool,
}

/// The scalar outcome of one trip: what its utility and the summaries need, and all a shard file
/// keeps of it (`Default`: nothing driven, nothing met).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TripTotals {
    /// Metres driven.
    pub distance: f64,
    /// Preferences violated by the order driven.
    pub violations: u32,
    /// Whether the ego touched another vehicle within 10 s of beginning a merge.
    pub collision: bool,
    /// Whether a merge it took was unsafe by the paper's rule (a contact, or another body within
    /// 1.0 m, in the 10 s from its beginning): the safety term charges this. Includes
    /// [`TripTotals::collision`].
    pub unsafe_behavior: bool,
    /// Merges taken that were unsafe by that rule: each is charged.
    pub unsafe_merges: u32,
    /// Contacts of the ego outside those windows (junction traffic).
    pub other_contacts: u32,
    /// Merges taken.
    pub merges: u32,
    /// Times a plan changed after an estimate.
    pub replans: u32,
    /// Simulated seconds.
    pub seconds: f64,
    /// Whether the trip was abandoned at
    /// [`FullConfig::max_seconds`](super::FullConfig::max_seconds); it is then charged the
    /// metres its plan had left, as if it had driven them.
    pub timed_out: bool,
}

impl TripTotals {
    /// The events the safety term charges, each on its own (the paper: "each collision or
    /// unsafe behavior incurred a penalty"): every unsafe merge (a contact in its window is part
    /// of it) and every contact of the ego outside a merge window.
    pub fn safety_events(&self) -> u32 {
        self.unsafe_merges + self.other_contacts
    }

    /// The utility under `w`: −metres − a violation's penalty each − the collision cost per
    /// [`safety event`](Self::safety_events).
    pub fn utility(&self, w: &UtilityWeights) -> f64 {
        -w.distance * self.distance
            - w.violation * self.violations as f64
            - w.collision * self.safety_events() as f64
    }
}

/// The outcome of one full trip of one method (`Default`: nothing driven, nothing met).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FullTripResult {
    /// Its scalar outcome, written as keys of this object.
    #[serde(flatten)]
    pub totals: TripTotals,
    /// The merges met, in order.
    pub merge_events: Vec<MergeEvent>,
    /// The ego's contacts, in order.
    pub collisions: Vec<CollisionEvent>,
    /// The ego's positions, one a second (m).
    pub track: Vec<[f32; 2]>,
    /// The first service plan's trajectory, every leg (m), for pictures.
    pub first_trajectory: Vec<[f32; 2]>,
    /// Calibration trips only ([`super::FullPerception::Probe`]): what the probe saw at each
    /// merge event, in order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<MergeProbe>,
}

/// What the calibration probe saw at one merge as it began: each probed estimator's raw
/// P(unsafe) of the IM, and the ground truth a perfect encoder would have read from it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MergeProbe {
    /// Each probed estimator's raw P(unsafe) of the IM, in the probe's order.
    pub p_unsafe: Vec<f64>,
    /// The ego's affordances at that moment, towards the merge's target lane (the dataset's
    /// ground truth of its newest frame).
    pub affordance: crate::trial::Affordance,
}

impl FullTripResult {
    /// [`TripTotals::safety_events`] of its totals.
    pub fn safety_events(&self) -> u32 {
        self.totals.safety_events()
    }

    /// [`TripTotals::utility`] of its totals.
    pub fn utility(&self, w: &UtilityWeights) -> f64 {
        self.totals.utility(w)
    }
}
