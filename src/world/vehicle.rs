//! Vehicles: a catalogue of car models, the kinematic bicycle model that moves them, and the pure
//! pursuit steering that keeps them on a lane centreline.

use serde::Serialize;

use crate::map::geometry::wrap_angle;
use crate::map::LaneIdx;

/// A car model: its footprint, for the collider and for the renderer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CarModel {
    /// Model name.
    pub name: &'static str,
    /// Body length (m).
    pub length: f32,
    /// Body width (m).
    pub width: f32,
    /// Body height (m), for the renderer.
    pub height: f32,
}

/// The catalogue vehicles are drawn from, 3.7–5.2 m long and 1.6–2.1 m wide.
pub const CAR_MODELS: [CarModel; 6] = [
    CarModel {
        name: "city",
        length: 3.7,
        width: 1.6,
        height: 1.5,
    },
    CarModel {
        name: "hatchback",
        length: 4.1,
        width: 1.75,
        height: 1.45,
    },
    CarModel {
        name: "sedan",
        length: 4.6,
        width: 1.8,
        height: 1.45,
    },
    CarModel {
        name: "wagon",
        length: 4.8,
        width: 1.85,
        height: 1.5,
    },
    CarModel {
        name: "suv",
        length: 4.9,
        width: 2.0,
        height: 1.75,
    },
    CarModel {
        name: "van",
        length: 5.2,
        width: 2.1,
        height: 2.0,
    },
];

/// Position, heading and speed of a body's centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KinematicState {
    /// Centre x (m).
    pub x: f32,
    /// Centre y (m).
    pub y: f32,
    /// Heading (rad).
    pub yaw: f32,
    /// Forward speed (m/s), never negative.
    pub speed: f32,
}

impl KinematicState {
    /// Centre position (m).
    pub fn position(&self) -> [f32; 2] {
        [self.x, self.y]
    }

    /// Advances the kinematic bicycle model (centre of gravity, `l_f = l_r = wheelbase / 2`) by `dt`
    /// seconds with acceleration `acc` (m/s²) and front steering angle `steer` (rad).
    pub fn advance(&mut self, wheelbase: f32, acc: f32, steer: f32, dt: f32) {
        let beta = (0.5 * steer.tan()).atan();
        let v = self.speed;
        self.x += v * (self.yaw + beta).cos() * dt;
        self.y += v * (self.yaw + beta).sin() * dt;
        self.yaw = wrap_angle(self.yaw + v / (wheelbase / 2.0) * beta.sin() * dt);
        self.speed = (v + acc * dt).max(0.0);
    }
}

/// Largest front steering angle (rad).
pub const MAX_STEER_RAD: f32 = 0.6;

/// Wheelbase (m) of a body of this length.
pub fn wheelbase(length: f32) -> f32 {
    0.6 * length
}

/// Pure pursuit: the steering angle (rad) that brings a bicycle with this wheelbase onto `target`.
pub fn pure_pursuit(state: &KinematicState, wheelbase: f32, target: [f32; 2]) -> f32 {
    let dx = target[0] - state.x;
    let dy = target[1] - state.y;
    let ld = (dx * dx + dy * dy).sqrt().max(0.5);
    let alpha = wrap_angle(dy.atan2(dx) - state.yaw);
    (2.0 * wheelbase * alpha.sin() / ld)
        .atan()
        .clamp(-MAX_STEER_RAD, MAX_STEER_RAD)
}

/// Look-ahead distance (m) of pure pursuit at speed `v` (m/s).
pub fn lookahead(v: f32) -> f32 {
    (1.2 * v).max(4.0)
}

/// Quintic smoothstep `10u³ − 15u⁴ + 6u⁵` on `[0, 1]`: zero velocity and acceleration at both ends.
pub fn quintic(u: f32) -> f32 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catalogue_spans_the_size_range() {
        assert!(CAR_MODELS
            .iter()
            .all(|m| (3.7..=5.2).contains(&m.length) && (1.6..=2.1).contains(&m.width)));
    }

    #[test]
    fn bicycle_goes_straight_without_steering_and_turns_left_with_it() {
        let mut s = KinematicState {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
            speed: 5.0,
        };
        s.advance(2.7, 0.0, 0.0, 1.0);
        assert!((s.x - 5.0).abs() < 1e-5 && s.y == 0.0);
        s.advance(2.7, 0.0, 0.3, 0.5);
        assert!(s.yaw > 0.0 && s.y > 0.0);
    }

    #[test]
    fn quintic_is_smooth_at_the_ends() {
        assert_eq!(quintic(0.0), 0.0);
        assert_eq!(quintic(1.0), 1.0);
        assert!((quintic(0.5) - 0.5).abs() < 1e-6);
        assert!(quintic(0.01) < 1e-5);
    }
}

/// A lane change in progress: the vehicle already belongs to the target lane and its lateral offset
/// from that lane's centre decays from `start_offset` to 0 along a quintic profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LaneChange {
    /// The lane it leaves.
    pub from: LaneIdx,
    /// Lateral offset (m, left positive) from the target lane's centre when the change began.
    pub start_offset: f32,
    /// Seconds of the change done since it began: the clock runs at the pace of the vehicle's
    /// motion, fully from [`LANE_CHANGE_FULL_PACE_MPS`] up and not at all at a standstill (a car
    /// moves sideways only by driving on), so a change that began at speed and stalled in a queue
    /// resumes where it was instead of ending with the car still in the lane it left.
    pub elapsed: f32,
    /// Total duration (s).
    pub duration: f32,
}

/// Speed (m/s) from which a lane change's clock runs at full pace; below it, in proportion.
pub const LANE_CHANGE_FULL_PACE_MPS: f32 = 2.0;

impl LaneChange {
    /// Advances the change's clock by `dt` seconds at speed `speed` (m/s).
    pub fn advance(&mut self, dt: f32, speed: f32) {
        self.elapsed += dt * (speed / LANE_CHANGE_FULL_PACE_MPS).clamp(0.0, 1.0);
    }

    /// Desired lateral offset (m) from the target lane's centre `dt` seconds from now.
    pub fn offset_in(&self, dt: f32) -> f32 {
        self.start_offset * (1.0 - quintic((self.elapsed + dt) / self.duration))
    }
}
