//! The full-trip figure of the full simulation (the paper's Fig. 2, `fig:illustration`): first plan, driven route,
//! merges taken or refused with μ, the POIs and a caption.

use std::path::Path;

use plotters::prelude::*;

use super::roads::{draw_caption, draw_lanes, GROUND};
use super::{drawing_failed, Canvas, PictureError};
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
    let (lo, hi) = map.bounds();
    let c = Canvas::fit(lo, hi, size, 20.0);
    {
        let root = BitMapBackend::new(out, (c.width, c.height)).into_drawing_area();
        let e = |x| drawing_failed(out, x);
        root.fill(&GROUND).map_err(e)?;
        draw_lanes(&c, &root, &map.graph.lanes).map_err(|x| drawing_failed(out, x))?;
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
