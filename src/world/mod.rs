//! The traffic world: vehicles on a map's lane graph, moved by the kinematic bicycle model, driven by
//! IDM and MOBIL, with rapier2d bodies for contacts and gaps.

mod grid;
pub mod idm;
mod junction;
mod junction_path;
mod lane_change;
pub mod mobil;
pub mod physics;
mod queries;
mod route;
mod spawn;
mod step;
mod touching;
pub mod tracking;
pub mod traffic;
pub mod vehicle;

pub use junction::{APPROACH_M, JUNCTION_GAP_S};
pub use queries::Neighbour;
pub use spawn::{random_colour, SpawnSpec};
pub use touching::ContactLog;
pub use tracking::{Pid, Tracker};
pub use traffic::{Contact, Driver, Vehicle, VehicleId, World, WorldConfig};
pub use vehicle::{CarModel, KinematicState, LaneChange, CAR_MODELS, LANE_CHANGE_FULL_PACE_MPS};
