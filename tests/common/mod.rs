//! What several of the library's integration tests build the same way.

use glad::sim::full::RunSettings;

/// The settings of an oracle run with `vehicles` other vehicles, as a shard file records them.
pub fn oracle_settings(vehicles: usize) -> RunSettings {
    RunSettings {
        estimator: "oracle".into(),
        image_size: None,
        map: "glad-town".into(),
        max_seconds: 300.0,
        merge_unsafe_prior: 0.3,
        pricing: Default::default(),
        renderer: None,
        risk_per_percent: 150,
        seed: 9,
        solver: Default::default(),
        speed: 8.0,
        unseen: Default::default(),
        vehicles,
        world_calibration: [None, None],
    }
}
