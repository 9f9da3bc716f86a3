//! The plan figure: a chosen service plan on the map, each leg in its own colour, with the POIs
//! visited and a caption.

use std::path::Path;

use plotters::prelude::*;

use super::roads::{draw_caption, draw_lanes, GROUND};
use super::{drawing_failed, Canvas, PictureError};
use crate::map::Map;

/// Draws a chosen service plan on the map: every leg's lanes in its own colour, merges as rings,
/// the POIs visited, and a caption with the order and cost terms.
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
        let e = |x| drawing_failed(out, x);
        root.fill(&GROUND).map_err(e)?;
        draw_lanes(&c, &root, &map.graph.lanes).map_err(|x| drawing_failed(out, x))?;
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
