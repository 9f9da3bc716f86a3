//! Trajectory tracking as CARLA's `BasicAgent` does it (its `LocalPlanner` and
//! `VehiclePIDController`): a queue of waypoints along the trajectory, the first one farther than
//! `3 m + 0.5 s × speed` as the target, a lateral PID on the angle between the heading and the
//! direction to that target (K_P 1.95, K_I 0.05, K_D 0.2) and a longitudinal PID on the speed error
//! in km/h (K_P 1.0, K_I 0.05, K_D 0), both at 20 Hz (the world's substep). Outputs are CARLA's
//! normalised controls (steer in [−1, 1], throttle ≤ 0.75, brake ≤ 0.3, steer changing by at most
//! 0.1 a step), mapped onto the kinematic bicycle: steer × [`MAX_STEER_RAD`], throttle × 4 m/s²,
//! brake × 8 m/s². Unlike `BasicAgent`, the tracker slows down towards the end of its trajectory
//! (at most [`STOP_DECEL`] to stop on the last point), so that a park ends where it should.

use std::collections::VecDeque;

use super::vehicle::{KinematicState, MAX_STEER_RAD};
use crate::map::geometry::wrap_angle;

/// A PID controller over a window of the last ten errors, as CARLA's.
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    /// Proportional gain.
    pub k_p: f32,
    /// Integral gain.
    pub k_i: f32,
    /// Derivative gain.
    pub k_d: f32,
    /// Control period (s).
    pub dt: f32,
    errors: VecDeque<f32>,
}

impl Pid {
    /// A controller with these gains at period `dt`.
    pub fn new(k_p: f32, k_i: f32, k_d: f32, dt: f32) -> Self {
        Self {
            k_p,
            k_i,
            k_d,
            dt,
            errors: VecDeque::with_capacity(10),
        }
    }

    /// CARLA's `BasicAgent` lateral gains (error in rad).
    pub fn carla_lateral(dt: f32) -> Self {
        Self::new(1.95, 0.05, 0.2, dt)
    }

    /// CARLA's `BasicAgent` longitudinal gains (error in km/h).
    pub fn carla_longitudinal(dt: f32) -> Self {
        Self::new(1.0, 0.05, 0.0, dt)
    }

    /// The control for `error`, clipped to [−1, 1].
    pub fn step(&mut self, error: f32) -> f32 {
        if self.errors.len() == 10 {
            self.errors.pop_front();
        }
        self.errors.push_back(error);
        let (de, ie) = if self.errors.len() >= 2 {
            let prev = self.errors[self.errors.len() - 2];
            (
                (error - prev) / self.dt,
                self.errors.iter().sum::<f32>() * self.dt,
            )
        } else {
            (0.0, 0.0)
        };
        (self.k_p * error + self.k_d * de + self.k_i * ie).clamp(-1.0, 1.0)
    }
}

/// Throttle 1 as acceleration (m/s²).
pub const THROTTLE_ACCEL: f32 = 4.0;
/// Brake 1 as deceleration (m/s²).
pub const BRAKE_DECEL: f32 = 8.0;

/// Deceleration (m/s²) planned for stopping at the end of a trajectory.
pub const STOP_DECEL: f32 = 1.5;

/// Follows a trajectory at a target speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracker {
    /// Waypoints still ahead (m), in driving order.
    waypoints: VecDeque<[f32; 2]>,
    /// Distance (m) along the trajectory from each waypoint ahead to the last one.
    to_end: VecDeque<f32>,
    /// Speed to hold (m/s); the caller may change it between steps.
    pub target_speed: f32,
    lateral: Pid,
    longitudinal: Pid,
    last_steer: f32,
    /// Number of waypoints passed so far.
    pub passed: usize,
}

impl Tracker {
    /// A tracker along `waypoints` (m, spaced ~1–2 m) holding `target_speed` (m/s), run every `dt`
    /// seconds.
    pub fn new(waypoints: impl IntoIterator<Item = [f32; 2]>, target_speed: f32, dt: f32) -> Self {
        let waypoints: VecDeque<[f32; 2]> = waypoints.into_iter().collect();
        let mut to_end = VecDeque::from(vec![0.0f32; waypoints.len()]);
        for i in (0..waypoints.len().saturating_sub(1)).rev() {
            let (a, b) = (waypoints[i], waypoints[i + 1]);
            to_end[i] = to_end[i + 1] + (b[0] - a[0]).hypot(b[1] - a[1]);
        }
        Self {
            waypoints,
            to_end,
            target_speed,
            lateral: Pid::carla_lateral(dt),
            longitudinal: Pid::carla_longitudinal(dt),
            last_steer: 0.0,
            passed: 0,
        }
    }

    /// Whether every waypoint has been passed.
    pub fn finished(&self) -> bool {
        self.waypoints.is_empty()
    }

    /// Waypoints still ahead.
    pub fn remaining(&self) -> usize {
        self.waypoints.len()
    }

    /// `(acceleration m/s², front steering angle rad)` for the next period from state `s`.
    pub fn control(&mut self, s: &KinematicState) -> (f32, f32) {
        let min_distance = 3.0 + 0.5 * s.speed;
        while let Some(w) = self.waypoints.front() {
            if (w[0] - s.x).hypot(w[1] - s.y) < min_distance {
                self.waypoints.pop_front();
                self.to_end.pop_front();
                self.passed += 1;
            } else {
                break;
            }
        }
        let Some(&target) = self.waypoints.front() else {
            // Past the last waypoint: full brake to a stop, wheels straight.
            self.last_steer = 0.0;
            return (-BRAKE_DECEL, 0.0);
        };
        let angle = wrap_angle((target[1] - s.y).atan2(target[0] - s.x) - s.yaw);
        let steer = self
            .lateral
            .step(angle)
            .clamp(self.last_steer - 0.1, self.last_steer + 0.1)
            .clamp(-0.8, 0.8);
        self.last_steer = steer;
        // Metres left to the end, and the speed from which STOP_DECEL stops there.
        let left = (target[0] - s.x).hypot(target[1] - s.y) + self.to_end[0];
        let speed = self.target_speed.min((2.0 * STOP_DECEL * left).sqrt());
        let u = self.longitudinal.step((speed - s.speed) * 3.6);
        let acc = if u >= 0.0 {
            u.min(0.75) * THROTTLE_ACCEL
        } else {
            -(-u).min(0.3) * BRAKE_DECEL
        };
        (acc, steer * MAX_STEER_RAD)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pid_matches_carla_formula() {
        let mut p = Pid::new(1.0, 0.5, 0.1, 0.05);
        assert_eq!(p.step(0.2), 0.2);
        // second step: P 0.3, D 0.1·(0.1/0.05) = 0.2, I 0.5·(0.5·0.05) = 0.0125
        assert!((p.step(0.3) - 0.5125).abs() < 1e-6);
        assert_eq!(p.step(10.0), 1.0);
    }

    #[test]
    fn tracker_holds_a_straight_line_and_speed() {
        let mut s = KinematicState {
            x: 0.0,
            y: 1.0,
            yaw: 0.0,
            speed: 0.0,
        };
        let mut t = Tracker::new((0..400).map(|i| [i as f32, 0.0]), 8.0, 0.05);
        for _ in 0..600 {
            let (acc, steer) = t.control(&s);
            s.advance(2.7, acc, steer, 0.05);
        }
        assert!(s.y.abs() < 0.1, "lateral error {}", s.y);
        assert!((s.speed - 8.0).abs() < 0.5, "speed {}", s.speed);
    }
}
