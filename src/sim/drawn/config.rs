//! The settings of a world-drawn collection: the world (as the full simulation's), its egos,
//! the warm-up, and how merges are kept.

use serde::{Deserialize, Serialize};

/// How world-drawn merges are collected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrawConfig {
    /// Vehicles in the world besides one ego, as in a trip of the full simulation: an episode with
    /// `egos` egos spawns `vehicles + 1 − egos` of traffic, so the world holds as many bodies.
    pub vehicles: usize,
    /// Egos driving at once, each on its own route; each is the others' traffic.
    pub egos: usize,
    /// The egos' cruise speed (m/s), the full simulation's.
    pub ego_speed_mps: f32,
    /// Range of the traffic's desired speeds (m/s), the full simulation's.
    pub traffic_speeds_mps: (f32, f32),
    /// Simulated seconds driven before merges are watched (traffic spawns at random places).
    pub warmup_s: f32,
    /// Simulated seconds of a world's life: merges begin only before it (a world then steps on
    /// until the last one's window closes), and the episode goes on in a fresh world.
    pub world_life_s: f32,
    /// Merges kept per episode.
    pub per_episode: usize,
    /// Probability that a safe merge is kept.
    pub keep_safe: f64,
    /// Probability that an unsafe merge is kept.
    pub keep_unsafe: f64,
    /// Simulated seconds, over all its worlds, after which an episode that has not kept
    /// `per_episode` merges fails.
    pub max_episode_s: f64,
}

impl Default for DrawConfig {
    fn default() -> Self {
        Self {
            vehicles: crate::sim::WORLD_VEHICLES,
            egos: 8,
            ego_speed_mps: crate::sim::EGO_SPEED_MPS,
            traffic_speeds_mps: crate::sim::TRAFFIC_SPEEDS_MPS,
            warmup_s: 20.0,
            world_life_s: 300.0,
            per_episode: 16,
            keep_safe: 0.065,
            keep_unsafe: 1.0,
            max_episode_s: 7200.0,
        }
    }
}

impl DrawConfig {
    /// Checks the ranges: at least one ego and no more than the world's bodies, a warm-up long
    /// enough for the first IM's frames, keeping probabilities in (0, 1].
    pub fn validate(&self) -> Result<(), String> {
        if self.egos == 0 || self.egos > self.vehicles + 1 {
            return Err(format!(
                "draw.egos must be between 1 and draw.vehicles + 1 ({}), not {}",
                self.vehicles + 1,
                self.egos
            ));
        }
        if self.per_episode == 0 {
            return Err("draw.per_episode must be at least 1".into());
        }
        for (name, p) in [
            ("keep_safe", self.keep_safe),
            ("keep_unsafe", self.keep_unsafe),
        ] {
            if !(p > 0.0 && p <= 1.0) {
                return Err(format!("draw.{name} must be in (0, 1], not {p}"));
            }
        }
        if self.warmup_s.is_nan() || self.warmup_s < 1.0 {
            return Err(
                "draw.warmup_s must be at least 1 s (the IM's frames reach 10 ticks back)".into(),
            );
        }
        let (lo, hi) = self.traffic_speeds_mps;
        if !(self.ego_speed_mps > 0.0 && lo > 0.0 && lo < hi) {
            return Err(
                "draw.ego_speed_mps must be > 0 and draw.traffic_speeds_mps an increasing pair of positive speeds"
                    .into(),
            );
        }
        if self.world_life_s.is_nan() || self.world_life_s <= self.warmup_s {
            return Err("draw.world_life_s must exceed draw.warmup_s".into());
        }
        if self.max_episode_s.is_nan() || self.max_episode_s <= f64::from(self.world_life_s) {
            return Err("draw.max_episode_s must exceed draw.world_life_s".into());
        }
        Ok(())
    }

    /// The sampling weight of a kept merge: 1 / P(kept | its label).
    pub fn weight(&self, unsafe_merge: bool) -> f32 {
        (1.0 / self.keep_probability(unsafe_merge)) as f32
    }

    /// P(kept | its label).
    pub fn keep_probability(&self, unsafe_merge: bool) -> f64 {
        if unsafe_merge {
            self.keep_unsafe
        } else {
            self.keep_safe
        }
    }
}
