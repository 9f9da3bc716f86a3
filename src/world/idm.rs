//! The Intelligent Driver Model (Treiber et al. 2000) with highway-env's defaults: the longitudinal
//! acceleration of a vehicle from its speed, its desired speed and the vehicle it follows.

use serde::{Deserialize, Serialize};

/// IDM parameters. Distances are centre-to-centre along the lane, as highway-env measures them, so the
/// jam distance includes the vehicle's own length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IdmParams {
    /// Comfortable acceleration `a` (m/s²).
    pub comfort_acc: f32,
    /// Comfortable deceleration `b` (m/s², positive).
    pub comfort_dec: f32,
    /// Jam distance `s0` (m) on top of the own length: `d0 = s0 + length`.
    pub distance_wanted: f32,
    /// Safe time headway `T` (s).
    pub time_wanted: f32,
    /// Acceleration exponent `δ`.
    pub delta: f32,
    /// Hard limit on |acceleration| (m/s²).
    pub acc_max: f32,
}

impl Default for IdmParams {
    fn default() -> Self {
        Self {
            comfort_acc: 3.0,
            comfort_dec: 5.0,
            distance_wanted: 5.0,
            time_wanted: 1.5,
            delta: 4.0,
            acc_max: 6.0,
        }
    }
}

/// What a follower sees of its leader.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leader {
    /// Centre-to-centre distance (m) along the follower's lane.
    pub distance: f32,
    /// The leader's speed (m/s) along that lane.
    pub speed: f32,
}

impl IdmParams {
    /// Desired distance `d* = d0 + max(0, v·T + v·Δv / (2√(ab)))` (m) with `d0 = s0 + length`,
    /// `Δv = v − v_leader`.
    pub fn desired_distance(&self, own_length: f32, v: f32, leader_speed: f32) -> f32 {
        let ab = self.comfort_acc * self.comfort_dec;
        let dv = v - leader_speed;
        self.distance_wanted
            + own_length
            + (v * self.time_wanted + v * dv / (2.0 * ab.sqrt())).max(0.0)
    }

    /// Acceleration (m/s²): `a·[1 − (v/v0)^δ − (d*/d)²]`, clipped to `±acc_max`.
    ///
    /// `v` and `desired_speed` in m/s; `leader` is `None` on a free road.
    pub fn acceleration(
        &self,
        own_length: f32,
        v: f32,
        desired_speed: f32,
        leader: Option<Leader>,
    ) -> f32 {
        let v0 = desired_speed.max(0.1);
        let mut acc = self.comfort_acc * (1.0 - (v.max(0.0) / v0).powf(self.delta));
        if let Some(l) = leader {
            let d = l.distance.max(1e-3);
            let d_star = self.desired_distance(own_length, v, l.speed);
            acc -= self.comfort_acc * (d_star / d).powi(2);
        }
        acc.clamp(-self.acc_max, self.acc_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_road_acceleration_follows_the_formula() {
        let p = IdmParams::default();
        // a·(1 − (4/8)^4) = 3·(1 − 1/16)
        assert!((p.acceleration(4.5, 4.0, 8.0, None) - 3.0 * (15.0 / 16.0)).abs() < 1e-5);
        assert!(p.acceleration(4.5, 8.0, 8.0, None).abs() < 1e-6);
    }

    #[test]
    fn interaction_term_follows_the_formula() {
        let p = IdmParams::default();
        let (len, v, v0, d, vl) = (4.5, 6.0, 8.0, 30.0, 4.0);
        let d_star = 5.0 + len + v * 1.5 + v * (v - vl) / (2.0 * (15.0f32).sqrt());
        let expected = 3.0 * (1.0 - (v / v0).powi(4) - (d_star / d).powi(2));
        let got = p.acceleration(
            len,
            v,
            v0,
            Some(Leader {
                distance: d,
                speed: vl,
            }),
        );
        assert!((got - expected).abs() < 1e-5, "{got} vs {expected}");
        // A leader close ahead brakes at the hard limit.
        assert_eq!(
            p.acceleration(
                len,
                v,
                v0,
                Some(Leader {
                    distance: 5.0,
                    speed: 0.0
                })
            ),
            -6.0
        );
    }

    #[test]
    fn desired_distance_never_drops_below_the_jam_distance() {
        let p = IdmParams::default();
        assert_eq!(p.desired_distance(4.0, 2.0, 20.0), 9.0);
    }
}
