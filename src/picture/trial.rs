//! The trial figure: one forced merge around the ego's track, with every vehicle's track, the bodies
//! at the merge start and at the smallest gap, the ego's merge path and the verdict.

use std::path::Path;

use plotters::prelude::*;

use super::roads::{draw_figure, Area, DrawError};
use super::{invalid, Canvas, PictureError};
use crate::map::{Lane, Map, Vec2};
use crate::trial::{Track, TrialOutcome};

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
    let (lo, hi) = view(ego);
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
    let gap_tick = outcome.merge_tick + (outcome.min_gap_time_s / 0.1).round() as u32;
    draw_figure(out, &c, &lanes, |root| {
        draw_tracks(&c, root, outcome)?;
        draw_bodies(&c, root, outcome, gap_tick)?;
        draw_ego_path(&c, root, ego, outcome.merge_tick)?;
        draw_min_gap(&c, root, outcome, gap_tick)?;
        draw_verdict(&c, root, map, outcome)
    })
}

/// The box the picture shows: the ego's track with 25 m around it, widened to be at least as
/// wide as tall so that the title fits.
fn view(ego: &Track) -> (Vec2, Vec2) {
    let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
    for &(_, x, y, _) in &ego.poses {
        lo = [lo[0].min(x), lo[1].min(y)];
        hi = [hi[0].max(x), hi[1].max(y)];
    }
    let pad = 25.0;
    let (mut lo, mut hi) = ([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad]);
    let grow = ((hi[1] - lo[1]) - (hi[0] - lo[0])).max(0.0) / 2.0;
    (lo[0], hi[0]) = (lo[0] - grow, hi[0] + grow);
    (lo, hi)
}

/// Every other vehicle's track: a thin line, a dot each second.
fn draw_tracks(c: &Canvas, root: &Area<'_>, outcome: &TrialOutcome) -> Result<(), DrawError> {
    for tr in outcome.tracks.iter().skip(1) {
        let col = RGBColor(tr.colour[0], tr.colour[1], tr.colour[2]);
        let pts: Vec<(i32, i32)> = tr.poses.iter().map(|&(_, x, y, _)| c.px([x, y])).collect();
        root.draw(&PathElement::new(pts, col.mix(0.8).stroke_width(2)))?;
        for &(_, x, y, _) in tr.poses.iter().filter(|p| p.0 % 10 == 0) {
            root.draw(&Circle::new(c.px([x, y]), 2, col.filled()))?;
        }
    }
    Ok(())
}

/// Every body at the merge start (outlined) and at the smallest gap (filled).
fn draw_bodies(
    c: &Canvas,
    root: &Area<'_>,
    outcome: &TrialOutcome,
    gap_tick: u32,
) -> Result<(), DrawError> {
    for tr in &outcome.tracks {
        let col = RGBColor(tr.colour[0], tr.colour[1], tr.colour[2]);
        for (tick, filled) in [(outcome.merge_tick, false), (gap_tick, true)] {
            if let Some(&(_, x, y, yaw)) = tr.poses.iter().find(|p| p.0 == tick) {
                let corners: Vec<(i32, i32)> =
                    body_corners(x, y, yaw, tr.model.length, tr.model.width)
                        .iter()
                        .map(|&p| c.px(p))
                        .collect();
                if filled {
                    root.draw(&Polygon::new(corners.clone(), col.filled()))?;
                }
                let mut ring = corners.clone();
                ring.push(corners[0]);
                root.draw(&PathElement::new(ring, BLACK.stroke_width(1)))?;
            }
        }
    }
    Ok(())
}

/// The ego's path: before the merge a faint blue, the merge itself thick blue, labelled where it
/// starts.
fn draw_ego_path(
    c: &Canvas,
    root: &Area<'_>,
    ego: &Track,
    merge_tick: u32,
) -> Result<(), DrawError> {
    let ego_col = RGBColor(20, 70, 230);
    let (before, after): (Vec<_>, Vec<_>) = ego.poses.iter().partition(|p| p.0 <= merge_tick);
    root.draw(&PathElement::new(
        before
            .iter()
            .map(|&&(_, x, y, _)| c.px([x, y]))
            .collect::<Vec<_>>(),
        ego_col.mix(0.5).stroke_width(3),
    ))?;
    root.draw(&PathElement::new(
        after
            .iter()
            .map(|&&(_, x, y, _)| c.px([x, y]))
            .collect::<Vec<_>>(),
        ego_col.stroke_width(4),
    ))?;
    if let Some(&&(_, x, y, _)) = after.first() {
        root.draw(&Text::new(
            "merge starts",
            c.px([x, y + 3.0]),
            ("sans-serif", 16.0).into_font().color(&ego_col),
        ))?;
    }
    Ok(())
}

/// The smallest gap: a red line between the two bodies' centres, a ring and the gap's size.
fn draw_min_gap(
    c: &Canvas,
    root: &Area<'_>,
    outcome: &TrialOutcome,
    gap_tick: u32,
) -> Result<(), DrawError> {
    let Some(other) = outcome.min_gap_vehicle else {
        return Ok(());
    };
    let at = |id: crate::world::VehicleId| {
        outcome.tracks[id.index()]
            .poses
            .iter()
            .find(|p| p.0 == gap_tick)
            .map(|&(_, x, y, _)| [x, y])
    };
    // The ego is the first vehicle a trial spawns.
    if let (Some(a), Some(b)) = (at(crate::world::VehicleId::new(0)), at(other)) {
        root.draw(&PathElement::new(
            vec![c.px(a), c.px(b)],
            RED.stroke_width(3),
        ))?;
        root.draw(&Circle::new(c.px(b), 8, RED.stroke_width(3)))?;
        let label = format!(
            "min gap {:.2} m at t+{:.1} s",
            outcome.min_gap, outcome.min_gap_time_s
        );
        root.draw(&Text::new(
            label,
            (c.px(b).0 + 10, c.px(b).1 + 8),
            ("sans-serif", 16.0).into_font().color(&RED),
        ))?;
    }
    Ok(())
}

/// The title bar (map, road, side, seed and the verdict, red when unsafe) and the legend.
fn draw_verdict(
    c: &Canvas,
    root: &Area<'_>,
    map: &Map,
    outcome: &TrialOutcome,
) -> Result<(), DrawError> {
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
    ))?;
    root.draw(&Text::new(
        title,
        (8, 6),
        ("sans-serif", 18.0).into_font().color(&colour),
    ))?;
    let legend = "outlines: bodies at the merge start · filled: at the smallest gap · dots: 1 s apart · blue: ego";
    root.draw(&Text::new(
        legend,
        (8, c.height as i32 - 22),
        ("sans-serif", 14.0).into_font().color(&BLACK),
    ))
}
