//! The map figure: every lane, lane ids, junction rings, the merge roads (M#) and the POIs.

use std::path::Path;

use plotters::prelude::*;

use super::roads::{draw_figure, Area, DrawError};
use super::{Canvas, PictureError};
use crate::map::{Map, Vec2};

/// Draws the whole map to a PNG of `size` pixels on its longer side.
pub fn draw_map(map: &Map, out: &Path, size: u32) -> Result<(), PictureError> {
    let c = Canvas::of_map(map, size);
    draw_figure(out, &c, &map.graph.lanes, |root| {
        let label = c.font_px(1.8);
        draw_merge_roads(&c, root, map, label)?;
        for lane in map.graph.lanes.iter().filter(|l| l.junction.is_none()) {
            let p = c.px(lane.centre.point_at(lane.length * 0.3));
            root.draw(&Text::new(
                format!("{}", lane.id),
                p,
                ("sans-serif", label).into_font().color(&WHITE),
            ))?;
        }
        draw_junctions(&c, root, map, label)?;
        for poi in &map.pois {
            let p = c.px(poi.position);
            root.draw(&Circle::new(
                p,
                c.metres_px(2.5).max(5),
                RGBColor(220, 30, 30).filled(),
            ))?;
            root.draw(&Text::new(
                poi.name.clone(),
                (p.0 + 8, p.1 - 18),
                ("sans-serif", label * 1.5)
                    .into_font()
                    .color(&RGBColor(150, 0, 0)),
            ))?;
        }
        let title = format!(
            "{}: {} roads, {} lanes, {} junctions, {} merge roads (M#), {} POIs",
            map.name,
            map.graph.roads,
            map.graph.lanes.len(),
            map.graph.junction_ids.len(),
            map.merge_roads.len(),
            map.pois.len()
        );
        root.draw(&Text::new(
            title,
            (10, 8),
            ("sans-serif", 18.0).into_font().color(&BLACK),
        ))
    })
}

/// Each merge road's lanes in its own colour, labelled M<index> beside its first lane.
fn draw_merge_roads(c: &Canvas, root: &Area<'_>, map: &Map, label: f64) -> Result<(), DrawError> {
    let palette = [
        RGBColor(230, 120, 30),
        RGBColor(40, 150, 210),
        RGBColor(200, 60, 150),
        RGBColor(60, 170, 80),
    ];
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
            ))?;
        }
        let mid = &map.graph.lanes[road.lanes[0]];
        let p = c.px(mid.centre.offset_point(mid.length / 2.0, mid.width + 1.0));
        root.draw(&Text::new(
            format!("M{}", road.index),
            p,
            ("sans-serif", label * 1.3).into_font().color(&colour),
        ))?;
    }
    Ok(())
}

/// A ring around each junction's lanes (their bounding box), labelled J<name>.
fn draw_junctions(c: &Canvas, root: &Area<'_>, map: &Map, label: f64) -> Result<(), DrawError> {
    let mut junctions: Vec<(&str, Vec2, Vec2)> = Vec::new();
    for lane in &map.graph.lanes {
        let Some(j) = lane.junction.map(|j| map.graph.junction_ids[j].as_str()) else {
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
        ))?;
        root.draw(&Text::new(
            format!("J{name}"),
            c.px([centre[0] - r * 0.5, centre[1]]),
            ("sans-serif", label).into_font().color(&BLACK),
        ))?;
    }
    Ok(())
}
