//! The trial figure: one forced merge around the ego's track, with every vehicle's track, the bodies
//! at the merge start and at the smallest gap, the ego's merge path and the verdict.

use std::path::Path;

use plotters::prelude::*;

use super::roads::{draw_lanes, GROUND};
use super::{drawing_failed, invalid, Canvas, PictureError};
use crate::map::{Lane, Map, Vec2};
use crate::trial::TrialOutcome;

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
        .ok_or_else(|| invalid(out, "the trial has no tracks"))?;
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
        root.fill(&GROUND).map_err(|e| drawing_failed(out, e))?;
        draw_lanes(&c, &root, &lanes).map_err(|e| drawing_failed(out, e))?;
        let e = |x| drawing_failed(out, x);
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
