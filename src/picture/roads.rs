//! The road layer under every bird's-eye figure: the figure's set-up ([`draw_figure`]: ground,
//! lanes, then the figure's own layers, then the PNG), lane surfaces with their centrelines, the POI
//! markers and the caption block.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{drawing_failed, Canvas, PictureError};
use crate::map::{Lane, Vec2};

/// The drawing area of a bird's-eye figure.
pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
/// A failure to draw on an [`Area`].
pub(super) type DrawError =
    DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;

/// Draws a figure into the PNG `out` of `c`'s size: the ground, `lanes`, then the figure's own
/// layers (`layers`), then writes the file.
pub(super) fn draw_figure(
    out: &Path,
    c: &Canvas,
    lanes: &[Lane],
    layers: impl FnOnce(&Area<'_>) -> Result<(), DrawError>,
) -> Result<(), PictureError> {
    let root = BitMapBackend::new(out, (c.width, c.height)).into_drawing_area();
    let e = |x| drawing_failed(out, x);
    root.fill(&GROUND).map_err(e)?;
    draw_lanes(c, &root, lanes).map_err(e)?;
    layers(&root).map_err(e)?;
    root.present().map_err(e)
}

/// A point of interest as the plan and trip figures mark it: a filled `dot` and its name beside
/// it in `text`.
#[cfg(feature = "planner")]
pub(super) fn draw_poi(
    c: &Canvas,
    root: &Area<'_>,
    poi: &crate::map::Poi,
    dot: RGBColor,
    text: RGBColor,
) -> Result<(), DrawError> {
    let p = c.px(poi.position);
    root.draw(&Circle::new(p, c.metres_px(2.5).max(6), dot.filled()))?;
    root.draw(&Text::new(
        poi.name.clone(),
        (p.0 + 8, p.1 - 20),
        ("sans-serif", 18.0).into_font().color(&text),
    ))
}

/// A lane outside junctions.
const ROAD: RGBColor = RGBColor(96, 96, 100);
/// A lane inside a junction.
const JUNCTION_ROAD: RGBColor = RGBColor(120, 120, 124);
/// The ground between the roads.
pub(super) const GROUND: RGBColor = RGBColor(214, 222, 204);
/// Centreline marks.
const MARK: RGBColor = RGBColor(235, 235, 235);

/// Draws the surface of each lane as a filled strip, and faint centrelines on top (outside
/// junctions).
pub(super) fn draw_lanes<DB: DrawingBackend>(
    c: &Canvas,
    root: &DrawingArea<DB, plotters::coord::Shift>,
    lanes: &[Lane],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for lane in lanes {
        let colour = if lane.junction.is_some() {
            JUNCTION_ROAD
        } else {
            ROAD
        };
        let strip = lane_strip(lane);
        root.draw(&Polygon::new(
            strip.iter().map(|&p| c.px(p)).collect::<Vec<_>>(),
            colour.filled(),
        ))?;
    }
    for lane in lanes.iter().filter(|l| l.junction.is_none()) {
        let pts: Vec<(i32, i32)> = lane.centre.points.iter().map(|&p| c.px(p)).collect();
        root.draw(&PathElement::new(pts, MARK.mix(0.35).stroke_width(1)))?;
    }
    Ok(())
}

/// The outline of a lane's surface: left border forward, right border back.
fn lane_strip(lane: &Lane) -> Vec<Vec2> {
    let c = &lane.centre;
    let half = lane.width / 2.0;
    let mut pts: Vec<Vec2> = c.s.iter().map(|&s| c.offset_point(s, half)).collect();
    pts.extend(c.s.iter().rev().map(|&s| c.offset_point(s, -half)));
    pts
}

/// Writes `caption` top left, a line every 22 px.
#[cfg(feature = "planner")]
pub(super) fn draw_caption<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (k, line) in caption.lines().enumerate() {
        root.draw(&Text::new(
            line.to_owned(),
            (10, 8 + 22 * k as i32),
            ("sans-serif", 18.0).into_font().color(&BLACK),
        ))?;
    }
    Ok(())
}
