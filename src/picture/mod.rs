//! Bird's-eye pictures drawn with plotters: a whole map (lanes, ids, junctions, merge roads, POIs) and
//! one merge trial (lanes, every vehicle's track, the ego's merge path, the moment of the smallest
//! gap, the outcome). Text uses the embedded DejaVu Sans font, so no system fonts are needed.

pub mod bars;
mod canvas;
pub mod lines;
mod montage;

use std::path::Path;

use plotters::prelude::*;

use crate::map::{Lane, Map, Vec2};
use crate::trial::TrialOutcome;
pub use canvas::Canvas;
pub use montage::write_montage;

/// A picture that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {reason}")]
pub struct PictureError {
    /// The output file.
    pub path: std::path::PathBuf,
    /// Why.
    pub reason: String,
}

fn err(path: &Path, e: impl std::fmt::Display) -> PictureError {
    PictureError {
        path: path.to_owned(),
        reason: e.to_string(),
    }
}

const ROAD: RGBColor = RGBColor(96, 96, 100);
const JUNCTION_ROAD: RGBColor = RGBColor(120, 120, 124);
const GROUND: RGBColor = RGBColor(214, 222, 204);
const MARK: RGBColor = RGBColor(235, 235, 235);

/// Draws the surface of each lane as a filled strip, and dashed centrelines on top.
fn draw_lanes(
    c: &Canvas,
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    lanes: &[Lane],
) -> Result<(), String> {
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
        ))
        .map_err(|e| e.to_string())?;
    }
    for lane in lanes.iter().filter(|l| l.junction.is_none()) {
        let pts: Vec<(i32, i32)> = lane.centre.points.iter().map(|&p| c.px(p)).collect();
        root.draw(&PathElement::new(pts, MARK.mix(0.35).stroke_width(1)))
            .map_err(|e| e.to_string())?;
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

/// Draws the whole map to a PNG of `size` pixels on its longer side.
pub fn draw_map(map: &Map, out: &Path, size: u32) -> Result<(), PictureError> {
    let (lo, hi) = map.bounds();
    let c = Canvas::fit(lo, hi, size, 20.0);
    {
        let root = BitMapBackend::new(out, (c.width, c.height)).into_drawing_area();
        root.fill(&GROUND).map_err(|e| err(out, e))?;
        draw_lanes(&c, &root, &map.graph.lanes).map_err(|e| err(out, e))?;
        let palette = [
            RGBColor(230, 120, 30),
            RGBColor(40, 150, 210),
            RGBColor(200, 60, 150),
            RGBColor(60, 170, 80),
        ];
        let label = c.font_px(1.8);
        for (k, road) in map.merge_roads.iter().enumerate() {
            let colour = palette[k % palette.len()];
            for &l in &road.lanes {
                let pts: Vec<(i32, i32)> = map.graph.lanes[l]
                    .centre
                    .points
                    .iter()
                    .map(|&p| c.px(p))
                    .collect();
                root.draw(&PathElement::new(
                    pts,
                    colour.stroke_width(c.metres_px(0.8).max(1)),
                ))
                .map_err(|e| err(out, e))?;
            }
            let mid = &map.graph.lanes[road.lanes[0]];
            let p = c.px(mid.centre.offset_point(mid.length / 2.0, mid.width + 1.0));
            root.draw(&Text::new(
                format!("M{}", road.index),
                p,
                ("sans-serif", label * 1.3).into_font().color(&colour),
            ))
            .map_err(|e| err(out, e))?;
        }
        for lane in map.graph.lanes.iter().filter(|l| l.junction.is_none()) {
            let p = c.px(lane.centre.point_at(lane.length * 0.3));
            root.draw(&Text::new(
                format!("{}", lane.id),
                p,
                ("sans-serif", label).into_font().color(&WHITE),
            ))
            .map_err(|e| err(out, e))?;
        }
        // Junctions: a ring around each one's lanes.
        let mut junctions: Vec<(&str, Vec2, Vec2)> = Vec::new();
        for lane in &map.graph.lanes {
            let Some(j) = lane.junction.as_deref() else {
                continue;
            };
            let idx = match junctions.iter().position(|x| x.0 == j) {
                Some(i) => i,
                None => {
                    junctions.push((j, [f32::INFINITY; 2], [f32::NEG_INFINITY; 2]));
                    junctions.len() - 1
                }
            };
            for p in &lane.centre.points {
                let e = &mut junctions[idx];
                e.1 = [e.1[0].min(p[0]), e.1[1].min(p[1])];
                e.2 = [e.2[0].max(p[0]), e.2[1].max(p[1])];
            }
        }
        for (name, a, b) in &junctions {
            let centre = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            let r = ((b[0] - a[0]).max(b[1] - a[1]) / 2.0 + 2.0).max(4.0);
            root.draw(&Circle::new(
                c.px(centre),
                c.metres_px(r),
                RGBColor(250, 250, 120).stroke_width(2),
            ))
            .map_err(|e| err(out, e))?;
            root.draw(&Text::new(
                format!("J{name}"),
                c.px([centre[0] - r * 0.5, centre[1]]),
                ("sans-serif", label).into_font().color(&BLACK),
            ))
            .map_err(|e| err(out, e))?;
        }
        for poi in &map.pois {
            let p = c.px(poi.position);
            root.draw(&Circle::new(
                p,
                c.metres_px(2.5).max(5),
                RGBColor(220, 30, 30).filled(),
            ))
            .map_err(|e| err(out, e))?;
            root.draw(&Text::new(
                poi.name.clone(),
                (p.0 + 8, p.1 - 18),
                ("sans-serif", label * 1.5)
                    .into_font()
                    .color(&RGBColor(150, 0, 0)),
            ))
            .map_err(|e| err(out, e))?;
        }
        let title = format!(
            "{}: {} roads, {} lanes, {} junctions, {} merge roads (M#), {} POIs",
            map.name,
            map.graph.roads,
            map.graph.lanes.len(),
            map.graph.junctions,
            map.merge_roads.len(),
            map.pois.len()
        );
        root.draw(&Text::new(
            title,
            (10, 8),
            ("sans-serif", 18.0).into_font().color(&BLACK),
        ))
        .map_err(|e| err(out, e))?;
        root.present().map_err(|e| err(out, e))?;
    }
    Ok(())
}

/// The corners of a `length × width` body at `(x, y, yaw)`.
pub fn body_corners(x: f32, y: f32, yaw: f32, length: f32, width: f32) -> [Vec2; 4] {
    let (c, s) = (yaw.cos(), yaw.sin());
    let (hl, hw) = (length / 2.0, width / 2.0);
    [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)]
        .map(|(a, b)| [x + a * c - b * s, y + a * s + b * c])
}

/// Draws one trial: a `size`-pixel picture around the ego's track.
pub fn draw_trial(
    map: &Map,
    outcome: &TrialOutcome,
    out: &Path,
    size: u32,
) -> Result<(), PictureError> {
    let ego = outcome
        .tracks
        .first()
        .ok_or_else(|| err(out, "the trial has no tracks"))?;
    let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
    for &(_, x, y, _) in &ego.poses {
        lo = [lo[0].min(x), lo[1].min(y)];
        hi = [hi[0].max(x), hi[1].max(y)];
    }
    let pad = 25.0;
    let (mut lo, mut hi) = ([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad]);
    // At least as wide as tall, so that the title fits.
    let grow = ((hi[1] - lo[1]) - (hi[0] - lo[0])).max(0.0) / 2.0;
    (lo[0], hi[0]) = (lo[0] - grow, hi[0] + grow);
    let c = Canvas::fit(lo, hi, size, 0.0);
    let near = |lane: &Lane| {
        lane.centre.points.iter().any(|p| {
            p[0] > lo[0] - 30.0 && p[0] < hi[0] + 30.0 && p[1] > lo[1] - 30.0 && p[1] < hi[1] + 30.0
        })
    };
    let lanes: Vec<Lane> = map
        .graph
        .lanes
        .iter()
        .filter(|l| near(l))
        .cloned()
        .collect();
    let merge_tick = outcome.merge_tick;
    let gap_tick = merge_tick + (outcome.min_gap_time_s / 0.1).round() as u32;
    {
        let root = BitMapBackend::new(out, (c.width, c.height)).into_drawing_area();
        root.fill(&GROUND).map_err(|e| err(out, e))?;
        draw_lanes(&c, &root, &lanes).map_err(|e| err(out, e))?;
        let e = |x| err(out, x);
        // Tracks: thin lines, dots each second.
        for tr in outcome.tracks.iter().skip(1) {
            let col = RGBColor(tr.colour[0], tr.colour[1], tr.colour[2]);
            let pts: Vec<(i32, i32)> = tr.poses.iter().map(|&(_, x, y, _)| c.px([x, y])).collect();
            root.draw(&PathElement::new(pts, col.mix(0.8).stroke_width(2)))
                .map_err(e)?;
            for &(_, x, y, _) in tr.poses.iter().filter(|p| p.0 % 10 == 0) {
                root.draw(&Circle::new(c.px([x, y]), 2, col.filled()))
                    .map_err(e)?;
            }
        }
        // Bodies at the merge start (outlined) and at the smallest gap (filled).
        for tr in &outcome.tracks {
            let col = RGBColor(tr.colour[0], tr.colour[1], tr.colour[2]);
            for (tick, filled) in [(merge_tick, false), (gap_tick, true)] {
                if let Some(&(_, x, y, yaw)) = tr.poses.iter().find(|p| p.0 == tick) {
                    let corners: Vec<(i32, i32)> =
                        body_corners(x, y, yaw, tr.model.length, tr.model.width)
                            .iter()
                            .map(|&p| c.px(p))
                            .collect();
                    if filled {
                        root.draw(&Polygon::new(corners.clone(), col.filled()))
                            .map_err(e)?;
                    }
                    let mut ring = corners.clone();
                    ring.push(corners[0]);
                    root.draw(&PathElement::new(ring, BLACK.stroke_width(1)))
                        .map_err(e)?;
                }
            }
        }
        // The ego's path: before the merge dashed grey-blue, the merge itself thick blue.
        let ego_col = RGBColor(20, 70, 230);
        let (before, after): (Vec<_>, Vec<_>) = ego.poses.iter().partition(|p| p.0 <= merge_tick);
        root.draw(&PathElement::new(
            before
                .iter()
                .map(|&&(_, x, y, _)| c.px([x, y]))
                .collect::<Vec<_>>(),
            ego_col.mix(0.5).stroke_width(3),
        ))
        .map_err(e)?;
        root.draw(&PathElement::new(
            after
                .iter()
                .map(|&&(_, x, y, _)| c.px([x, y]))
                .collect::<Vec<_>>(),
            ego_col.stroke_width(4),
        ))
        .map_err(e)?;
        if let Some(&&(_, x, y, _)) = after.first() {
            root.draw(&Text::new(
                "merge starts",
                c.px([x, y + 3.0]),
                ("sans-serif", 16.0).into_font().color(&ego_col),
            ))
            .map_err(e)?;
        }
        // The smallest gap: a red line between the two bodies' centres.
        if let Some(other) = outcome.min_gap_vehicle {
            let at = |id: usize| {
                outcome.tracks[id]
                    .poses
                    .iter()
                    .find(|p| p.0 == gap_tick)
                    .map(|&(_, x, y, _)| [x, y])
            };
            if let (Some(a), Some(b)) = (at(0), at(other)) {
                root.draw(&PathElement::new(
                    vec![c.px(a), c.px(b)],
                    RED.stroke_width(3),
                ))
                .map_err(e)?;
                root.draw(&Circle::new(c.px(b), 8, RED.stroke_width(3)))
                    .map_err(e)?;
                let label = format!(
                    "min gap {:.2} m at t+{:.1} s",
                    outcome.min_gap, outcome.min_gap_time_s
                );
                root.draw(&Text::new(
                    label,
                    (c.px(b).0 + 10, c.px(b).1 + 8),
                    ("sans-serif", 16.0).into_font().color(&RED),
                ))
                .map_err(e)?;
            }
        }
        let verdict = if outcome.collision {
            format!(
                "COLLISION at t+{:.1} s — UNSAFE",
                outcome.collision_time_s.unwrap_or(0.0)
            )
        } else if outcome.label_paper {
            format!("near miss {:.2} m < 1.0 m — UNSAFE", outcome.min_gap)
        } else {
            format!("closest {:.2} m — SAFE", outcome.min_gap)
        };
        let title = format!(
            "{} · road {} · {} · seed {} · {}",
            map.name,
            outcome.road,
            outcome.behavior.name(),
            outcome.seed,
            verdict
        );
        let colour = if outcome.label_paper {
            RGBColor(180, 0, 0)
        } else {
            RGBColor(0, 110, 0)
        };
        root.draw(&Rectangle::new(
            [(0, 0), (c.width as i32, 30)],
            WHITE.mix(0.85).filled(),
        ))
        .map_err(e)?;
        root.draw(&Text::new(
            title,
            (8, 6),
            ("sans-serif", 18.0).into_font().color(&colour),
        ))
        .map_err(e)?;
        let legend = "outlines: bodies at the merge start · filled: at the smallest gap · dots: 1 s apart · blue: ego";
        root.draw(&Text::new(
            legend,
            (8, c.height as i32 - 22),
            ("sans-serif", 14.0).into_font().color(&BLACK),
        ))
        .map_err(e)?;
        root.present().map_err(e)?;
    }
    Ok(())
}

/// Draws a chosen service plan on the map: every leg's lanes in its own colour, merges as rings,
/// the POIs visited, and a caption with the order and cost terms.
#[cfg(feature = "planner")]
pub fn draw_plan(
    map: &Map,
    plan: &crate::planner::ChosenPlan,
    caption: &str,
    out: &Path,
    size: u32,
) -> Result<(), PictureError> {
    let (lo, hi) = map.bounds();
    let c = Canvas::fit(lo, hi, size, 20.0);
    {
        let root = BitMapBackend::new(out, (c.width, c.height)).into_drawing_area();
        let e = |x| err(out, x);
        root.fill(&GROUND).map_err(e)?;
        draw_lanes(&c, &root, &map.graph.lanes).map_err(|x| err(out, x))?;
        let palette = [
            RGBColor(30, 90, 230),
            RGBColor(230, 120, 20),
            RGBColor(20, 160, 70),
            RGBColor(200, 30, 160),
            RGBColor(120, 60, 200),
        ];
        let width = c.metres_px(1.6).max(3);
        for (k, leg) in plan.legs.iter().enumerate() {
            let colour = palette[k % palette.len()];
            for step in leg {
                let lane = &map.graph.lanes[step.to];
                if step.behavior.is_merge() {
                    let p = c.px(lane.centre.point_at(lane.length / 2.0));
                    root.draw(&Circle::new(
                        p,
                        c.metres_px(3.0).max(6),
                        colour.stroke_width(3),
                    ))
                    .map_err(e)?;
                    continue;
                }
                // The junction lanes between `from` and `to`, then the lane entered.
                for &j in &map.graph.lanes[step.from].successors {
                    if map.graph.lanes[j].successors.contains(&step.to) {
                        let pts: Vec<(i32, i32)> = map.graph.lanes[j]
                            .centre
                            .points
                            .iter()
                            .map(|&p| c.px(p))
                            .collect();
                        root.draw(&PathElement::new(pts, colour.stroke_width(width)))
                            .map_err(e)?;
                    }
                }
                let pts: Vec<(i32, i32)> = lane.centre.points.iter().map(|&p| c.px(p)).collect();
                root.draw(&PathElement::new(pts, colour.stroke_width(width)))
                    .map_err(e)?;
            }
        }
        let visited: Vec<&str> = plan.service.pois.iter().map(|s| s.as_str()).collect();
        for poi in &map.pois {
            let on_route =
                visited.contains(&poi.name.as_str()) || poi.name == "start" || poi.name == "home";
            let p = c.px(poi.position);
            let colour = if on_route {
                RGBColor(220, 30, 30)
            } else {
                RGBColor(140, 140, 140)
            };
            root.draw(&Circle::new(p, c.metres_px(2.5).max(6), colour.filled()))
                .map_err(e)?;
            root.draw(&Text::new(
                poi.name.clone(),
                (p.0 + 8, p.1 - 20),
                ("sans-serif", 18.0).into_font().color(&colour),
            ))
            .map_err(e)?;
        }
        draw_caption(&root, caption).map_err(e)?;
        root.present().map_err(e)?;
    }
    Ok(())
}

/// Draws one trip of the full simulation in the style of the paper's Fig. 5: the first plan's
/// trajectory (blue), the route the ego drove after replanning (orange), each merge it met (a green
/// ring where it merged, a red cross where it replanned instead, with μ), the POIs, and a caption.
#[cfg(all(feature = "planner", feature = "render"))]
pub fn draw_full_trip(
    map: &Map,
    trip: &crate::sim::full::FullTripResult,
    caption: &str,
    out: &Path,
    size: u32,
) -> Result<(), PictureError> {
    let (lo, hi) = map.bounds();
    let c = Canvas::fit(lo, hi, size, 20.0);
    {
        let root = BitMapBackend::new(out, (c.width, c.height)).into_drawing_area();
        let e = |x| err(out, x);
        root.fill(&GROUND).map_err(e)?;
        draw_lanes(&c, &root, &map.graph.lanes).map_err(|x| err(out, x))?;
        let plan: Vec<(i32, i32)> = trip.first_trajectory.iter().map(|&p| c.px(p)).collect();
        root.draw(&PathElement::new(
            plan,
            RGBColor(30, 90, 230).stroke_width(c.metres_px(2.4).max(5)),
        ))
        .map_err(e)?;
        let track: Vec<(i32, i32)> = trip.track.iter().map(|&p| c.px(p)).collect();
        root.draw(&PathElement::new(
            track,
            RGBColor(240, 130, 20).stroke_width(c.metres_px(1.0).max(2)),
        ))
        .map_err(e)?;
        for m in &trip.merge_events {
            let p = c.px(m.at);
            let r = c.metres_px(3.5).max(7) as i32;
            if m.taken {
                root.draw(&Circle::new(p, r, RGBColor(20, 160, 60).stroke_width(3)))
                    .map_err(e)?;
            } else {
                let red = RGBColor(210, 20, 20).stroke_width(3);
                root.draw(&PathElement::new(
                    vec![(p.0 - r, p.1 - r), (p.0 + r, p.1 + r)],
                    red,
                ))
                .map_err(e)?;
                root.draw(&PathElement::new(
                    vec![(p.0 - r, p.1 + r), (p.0 + r, p.1 - r)],
                    red,
                ))
                .map_err(e)?;
            }
            if let Some(mu) = m.mu {
                root.draw(&Text::new(
                    format!("μ {mu:.2}"),
                    (p.0 + r + 2, p.1 - 8),
                    ("sans-serif", 15.0).into_font().color(&BLACK),
                ))
                .map_err(e)?;
            }
        }
        for poi in &map.pois {
            let p = c.px(poi.position);
            root.draw(&Circle::new(
                p,
                c.metres_px(2.5).max(6),
                RGBColor(220, 30, 30).filled(),
            ))
            .map_err(e)?;
            root.draw(&Text::new(
                poi.name.clone(),
                (p.0 + 8, p.1 - 20),
                ("sans-serif", 18.0)
                    .into_font()
                    .color(&RGBColor(120, 20, 20)),
            ))
            .map_err(e)?;
        }
        draw_caption(&root, caption).map_err(e)?;
        root.present().map_err(e)?;
    }
    Ok(())
}

/// Writes `caption` top left, a line every 22 px.
fn draw_caption<DB: DrawingBackend>(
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
