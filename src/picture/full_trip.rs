//! The full-trip figure of the full simulation (the paper's Fig. 2, `fig:illustration`): first plan, driven route,
//! merges taken or refused with μ, the POIs and a caption.

use std::path::Path;

use plotters::prelude::*;

use super::roads::{draw_caption, draw_figure, draw_poi, Area, DrawError};
use super::{Canvas, PictureError};
use crate::map::Map;

/// Draws one trip of the full simulation in the style of the paper's Fig. 2: the first plan's
/// trajectory (blue), the route the ego drove after replanning (orange), each merge it met (a green
/// ring where it merged, a red cross where it replanned instead, with μ), the POIs, and a caption.
pub fn draw_full_trip(
    map: &Map,
    trip: &crate::sim::full::FullTripResult,
    caption: &str,
    out: &Path,
    size: u32,
) -> Result<(), PictureError> {
    let c = Canvas::of_map(map, size);
    draw_figure(out, &c, &map.graph.lanes, |root| {
        let plan: Vec<(i32, i32)> = trip.first_trajectory.iter().map(|&p| c.px(p)).collect();
        root.draw(&PathElement::new(
            plan,
            RGBColor(30, 90, 230).stroke_width(c.metres_px(2.4).max(5)),
        ))?;
        let track: Vec<(i32, i32)> = trip.track.iter().map(|&p| c.px(p)).collect();
        root.draw(&PathElement::new(
            track,
            RGBColor(240, 130, 20).stroke_width(c.metres_px(1.0).max(2)),
        ))?;
        for m in &trip.merge_events {
            draw_merge(&c, root, m)?;
        }
        for poi in &map.pois {
            draw_poi(&c, root, poi, RGBColor(220, 30, 30), RGBColor(120, 20, 20))?;
        }
        draw_caption(root, caption)
    })
}

/// A merge the ego met: a green ring where it merged, a red cross where it replanned instead,
/// with μ beside it when one was estimated.
fn draw_merge(
    c: &Canvas,
    root: &Area<'_>,
    m: &crate::sim::full::MergeEvent,
) -> Result<(), DrawError> {
    let p = c.px(m.at);
    let r = c.metres_px(3.5).max(7) as i32;
    if m.taken {
        root.draw(&Circle::new(p, r, RGBColor(20, 160, 60).stroke_width(3)))?;
    } else {
        let red = RGBColor(210, 20, 20).stroke_width(3);
        root.draw(&PathElement::new(
            vec![(p.0 - r, p.1 - r), (p.0 + r, p.1 + r)],
            red,
        ))?;
        root.draw(&PathElement::new(
            vec![(p.0 - r, p.1 + r), (p.0 + r, p.1 - r)],
            red,
        ))?;
    }
    if let Some(mu) = m.mu {
        root.draw(&Text::new(
            format!("μ {mu:.2}"),
            (p.0 + r + 2, p.1 - 8),
            ("sans-serif", 15.0).into_font().color(&BLACK),
        ))?;
    }
    Ok(())
}
