//! MOBIL lane changes (Kesting, Treiber, Helbing 2007) with highway-env's defaults: change when the
//! own acceleration gain, plus politeness times the followers' gains, beats a threshold, and the new
//! follower is not made to brake harder than a limit.

use serde::{Deserialize, Serialize};

/// MOBIL parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MobilParams {
    /// Politeness factor `p`.
    pub politeness: f32,
    /// Acceleration gain threshold `Δa_th` (m/s²).
    pub min_acc_gain: f32,
    /// Largest deceleration (m/s², positive) the change may impose on the new follower, `b_safe`.
    pub max_braking_imposed: f32,
    /// Seconds between two lane-change decisions of one vehicle.
    pub decision_period_s: f32,
    /// Duration (s) of a traffic vehicle's lane change.
    pub change_duration_s: f32,
}

impl Default for MobilParams {
    fn default() -> Self {
        Self {
            politeness: 0.0,
            min_acc_gain: 0.2,
            max_braking_imposed: 2.0,
            decision_period_s: 1.0,
            change_duration_s: 3.0,
        }
    }
}

/// The IDM accelerations (m/s²) MOBIL weighs for one candidate change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MobilAccelerations {
    /// The vehicle's acceleration in its current lane, `a_c`.
    pub own_now: f32,
    /// Its acceleration after the change, behind the new leader, `ã_c`.
    pub own_after: f32,
    /// The new follower's acceleration now, `a_n`.
    pub new_follower_now: f32,
    /// The new follower's acceleration behind the changing vehicle, `ã_n`.
    pub new_follower_after: f32,
    /// The old follower's acceleration now, `a_o`.
    pub old_follower_now: f32,
    /// The old follower's acceleration once the vehicle has left, `ã_o`.
    pub old_follower_after: f32,
}

impl MobilParams {
    /// The MOBIL incentive `ã_c − a_c + p·(ã_n − a_n + ã_o − a_o)` (m/s²).
    pub fn incentive(&self, a: &MobilAccelerations) -> f32 {
        a.own_after - a.own_now
            + self.politeness
                * (a.new_follower_after - a.new_follower_now + a.old_follower_after
                    - a.old_follower_now)
    }

    /// The safety criterion `ã_n ≥ −b_safe`.
    pub fn is_safe(&self, a: &MobilAccelerations) -> bool {
        a.new_follower_after >= -self.max_braking_imposed
    }

    /// Change lanes: safe and an incentive of at least the threshold.
    pub fn should_change(&self, a: &MobilAccelerations) -> bool {
        self.is_safe(a) && self.incentive(a) >= self.min_acc_gain
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn accs(own_now: f32, own_after: f32, new_follower_after: f32) -> MobilAccelerations {
        MobilAccelerations {
            own_now,
            own_after,
            new_follower_now: 0.5,
            new_follower_after,
            old_follower_now: -0.5,
            old_follower_after: 1.0,
        }
    }

    #[test]
    fn selfish_driver_changes_on_own_gain_only() {
        let p = MobilParams::default();
        assert!(p.should_change(&accs(-1.0, 0.0, 0.0)));
        assert!(!p.should_change(&accs(-1.0, -0.85, 0.0))); // gain 0.15 < 0.2
        assert!(!p.should_change(&accs(-3.0, 1.0, -2.5))); // would make the new follower brake at 2.5
    }

    #[test]
    fn politeness_weighs_the_followers() {
        let p = MobilParams {
            politeness: 0.5,
            ..MobilParams::default()
        };
        let a = accs(0.0, 0.3, -1.0);
        // 0.3 + 0.5·((−1 − 0.5) + (1 + 0.5)) = 0.3
        assert!((p.incentive(&a) - 0.3).abs() < 1e-6);
        assert!(p.should_change(&a));
    }
}
