//! The plan figure: a chosen service plan on the map, each leg in its own colour, with the POIs
//! visited and a caption.

use std::path::Path;

use plotters::prelude::*;

use super::roads::{draw_caption, draw_figure, draw_poi, Area, DrawError};
use super::{Canvas, PictureError};
use crate::map::{LaneIdx, Map};

/// Draws a chosen service plan on the map: every leg's lanes in its own colour, merges as rings,
/// the POIs visited, and a caption with the order and cost terms.
pub fn draw_plan(
    map: &Map,
    plan: &crate::planner::ChosenPlan,
    caption: &str,
    out: &Path,
    size: u32,
) -> Result<(), PictureError> {
    let c = Canvas::of_map(map, size);
    draw_figure(out, &c, &map.graph.lanes, |root| {
        let palette = [
            RGBColor(30, 90, 230),
            RGBColor(230, 120, 20),
            RGBColor(20, 160, 70),
            RGBColor(200, 30, 160),
            RGBColor(120, 60, 200),
        ];
        for (k, leg) in plan.legs.iter().enumerate() {
            draw_leg(&c, root, map, leg, palette[k % palette.len()])?;
        }
        let visited: Vec<&str> = plan.service.pois.iter().map(|s| s.as_str()).collect();
        for poi in &map.pois {
            let on_route =
                visited.contains(&poi.name.as_str()) || poi.name == "start" || poi.name == "home";
            let colour = if on_route {
                RGBColor(220, 30, 30)
            } else {
                RGBColor(140, 140, 140)
            };
            draw_poi(&c, root, poi, colour, colour)?;
        }
        draw_caption(root, caption)
    })
}

/// One leg of the plan in `colour`: each lane it enters, the junction lanes between, and a ring
/// at each merge.
fn draw_leg(
    c: &Canvas,
    root: &Area<'_>,
    map: &Map,
    leg: &[crate::planner::Step],
    colour: RGBColor,
) -> Result<(), DrawError> {
    let width = c.metres_px(1.6).max(3);
    let centreline = |lane: LaneIdx| -> Vec<(i32, i32)> {
        map.graph.lanes[lane]
            .centre
            .points
            .iter()
            .map(|&p| c.px(p))
            .collect()
    };
    for step in leg {
        let lane = &map.graph.lanes[step.to];
        if step.behavior.is_merge() {
            let p = c.px(lane.centre.point_at(lane.length / 2.0));
            root.draw(&Circle::new(
                p,
                c.metres_px(3.0).max(6),
                colour.stroke_width(3),
            ))?;
            continue;
        }
        for &j in &map.graph.lanes[step.from].successors {
            if map.graph.lanes[j].successors.contains(&step.to) {
                root.draw(&PathElement::new(centreline(j), colour.stroke_width(width)))?;
            }
        }
        root.draw(&PathElement::new(
            centreline(step.to),
            colour.stroke_width(width),
        ))?;
    }
    Ok(())
}
