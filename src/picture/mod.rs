//! Bird's-eye pictures drawn with plotters: a whole map (lanes, ids, junctions, merge roads, POIs) and
//! one merge trial (lanes, every vehicle's track, the ego's merge path, the moment of the smallest
//! gap, the outcome). Text uses the embedded DejaVu Sans font, so no system fonts are needed.
//!
//! One file per figure: `map`, `trial`, `plan` (a service plan) and `full_trip` (a trip of the full
//! simulation), all on the road layer of `roads` and the metres-to-pixels [`Canvas`]; beside them the
//! [`bars`] and [`lines`] charts, Table I as bars (`table_i`), the estimators' reliability on the world's merges (`reliability`)
//! and the montages of rendered instances ([`write_montage`]).

pub mod bars;
mod canvas;
#[cfg(all(feature = "planner", feature = "render"))]
mod full_trip;
pub mod lines;
mod map;
mod montage;
#[cfg(feature = "planner")]
mod plan;
#[cfg(all(feature = "planner", feature = "render"))]
mod reliability;
mod roads;
#[cfg(all(feature = "planner", feature = "render"))]
mod table_i;
mod trial;

use std::error::Error;
use std::path::{Path, PathBuf};

pub use canvas::Canvas;
#[cfg(all(feature = "planner", feature = "render"))]
pub use full_trip::draw_full_trip;
pub use map::draw_map;
pub use montage::write_montage;
#[cfg(feature = "planner")]
pub use plan::draw_plan;
#[cfg(all(feature = "planner", feature = "render"))]
pub use reliability::draw_world_reliability;
#[cfg(all(feature = "planner", feature = "render"))]
pub use table_i::draw_table_i;
pub use trial::{body_corners, draw_trial};

/// A picture that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {reason}")]
pub struct PictureError {
    /// The output file.
    pub path: PathBuf,
    /// Why: the step that failed, or what is wrong with the input.
    pub reason: String,
    /// The underlying error (plotters, `image`, I/O) where there is one.
    #[source]
    pub source: Option<Box<dyn Error + Send + Sync + 'static>>,
}

/// A picture of `path` that plotters failed to draw or to write (it writes the PNG on `present`).
fn drawing_failed(path: &Path, source: impl Error + Send + Sync + 'static) -> PictureError {
    PictureError {
        path: path.to_owned(),
        reason: "drawing or writing the PNG failed".into(),
        source: Some(Box::new(source)),
    }
}

/// A picture of `path` whose finished image could not be written.
fn writing_failed(path: &Path, source: impl Error + Send + Sync + 'static) -> PictureError {
    PictureError {
        path: path.to_owned(),
        reason: "writing the PNG failed".into(),
        source: Some(Box::new(source)),
    }
}

/// A picture of `path` that cannot be drawn from its input, for `reason`.
fn invalid(path: &Path, reason: impl Into<String>) -> PictureError {
    PictureError {
        path: path.to_owned(),
        reason: reason.into(),
        source: None,
    }
}
