//! Simulations of the planners: the abstract simulation (perception drawn from confusion matrices,
//! jammed merges with probability λ) and the full simulation in the world (rendered IMs and exported
//! estimators; feature `render`). One simulated service run of a method is a *trip*; the text tables
//! of their results are `crate::report`'s.

pub mod abstract_sim;
pub mod drawn;
#[cfg(feature = "render")]
pub mod full;
pub mod paired;
pub mod stats;
pub mod watch;

/// Share of unsafe merges in the full simulation at 120 vehicles on the built-in town, by the
/// paper's label (a contact, or another body within 1.0 m, in the 10 s from the merge's
/// beginning), over the map's merges, as `glad sim calibrate` measures it (BENCHMARKS.md *Full
/// simulation* has the run). `--merge-unsafe-prior` takes a new measurement. Only the fallback for
/// a bundle without a world calibration uses it.
pub const MERGE_UNSAFE_SHARE_120: f64 = 0.033;

/// Traffic vehicles over the map in the world the simulations drive (the paper: σ = 120).
pub const WORLD_VEHICLES: usize = 120;
/// The ego's cruise speed (m/s) under the motion layer.
pub const EGO_SPEED_MPS: f32 = 8.0;
/// Range of the traffic's desired speeds (m/s): below 30 km/h, as the paper's autopilot cars.
pub const TRAFFIC_SPEEDS_MPS: (f32, f32) = (5.0, 8.3);
/// The ego's body: a sedan ([`crate::world::CAR_MODELS`]'s third), in every world it drives.
pub const EGO_MODEL: crate::world::CarModel = crate::world::CAR_MODELS[2];
/// The ego's colour (sRGB), as its cameras see it: red.
pub const EGO_COLOUR: [u8; 3] = [200, 30, 30];
