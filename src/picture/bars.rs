//! Grouped bar charts with error bars, ours beside the authors' (the style of the paper's Fig. 5, the abstract simulation).

use std::path::Path;

use plotters::prelude::*;

use super::{drawing_failed, PictureError};

/// One bar group: a label and, per series, (mean, std or 0).
pub struct BarGroup {
    /// Group label (e.g. a method).
    pub label: String,
    /// Values per series.
    pub values: Vec<(f64, f64)>,
}

/// The bars' colours, one per series (in turn when there are more).
const COLOURS: [RGBColor; 4] = [
    RGBColor(40, 90, 200),
    RGBColor(150, 170, 220),
    RGBColor(210, 80, 40),
    RGBColor(235, 170, 140),
];

/// The value axis: from the lowest mean less its std (with a tenth more room, for the group
/// labels below the bars) to the highest mean plus its std, zero always included.
fn value_range(groups: &[BarGroup]) -> (f64, f64) {
    let lo = groups
        .iter()
        .flat_map(|g| g.values.iter().map(|(m, s)| m - s))
        .fold(0.0f64, f64::min)
        * 1.1;
    let hi = groups
        .iter()
        .flat_map(|g| g.values.iter().map(|(m, s)| m + s))
        .fold(0.0f64, f64::max)
        .max(0.0);
    (lo, hi)
}

/// The series' legend, a swatch and a name per line, from `x` px in the band right of the plot.
fn draw_legend(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    series: &[&str],
    x: i32,
    out: &Path,
) -> Result<(), PictureError> {
    for (s, name) in series.iter().enumerate() {
        let c = COLOURS[s % COLOURS.len()];
        let y = 40 + 22 * s as i32;
        root.draw(&Rectangle::new([(x, y), (x + 16, y + 14)], c.filled()))
            .map_err(|e| drawing_failed(out, e))?;
        root.draw(&Text::new(
            name.to_string(),
            (x + 22, y),
            ("sans-serif", 14).into_font(),
        ))
        .map_err(|e| drawing_failed(out, e))?;
    }
    Ok(())
}

/// Draws grouped bars (`series` names the bars within a group) to a PNG.
pub fn draw_bars(
    title: &str,
    y_label: &str,
    series: &[&str],
    groups: &[BarGroup],
    out: &Path,
) -> Result<(), PictureError> {
    super::canvas::register_font();
    let (lo, hi) = value_range(groups);
    // The legend sits in a band right of the plot, where no bar can reach it.
    let (width_px, legend_px) = (1240u32, 150u32);
    let root = BitMapBackend::new(out, (width_px, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| drawing_failed(out, e))?;
    let n = groups.len();
    let k = series.len().max(1);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .margin_right(legend_px)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..n as f64, lo..hi + (hi - lo) * 0.02)
        .map_err(|e| drawing_failed(out, e))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_desc(y_label)
        .draw()
        .map_err(|e| drawing_failed(out, e))?;
    let width = 0.8 / k as f64;
    for (g, group) in groups.iter().enumerate() {
        for (s, &(mean, std)) in group.values.iter().enumerate() {
            let x0 = g as f64 + 0.1 + s as f64 * width;
            let c = COLOURS[s % COLOURS.len()];
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, 0.0), (x0 + width * 0.9, mean)],
                    c.filled(),
                )))
                .map_err(|e| drawing_failed(out, e))?;
            if std > 0.0 {
                let xm = x0 + width * 0.45;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(xm, mean - std), (xm, (mean + std).min(0.0))],
                        BLACK.stroke_width(1),
                    )))
                    .map_err(|e| drawing_failed(out, e))?;
            }
        }
        chart
            .draw_series(std::iter::once(Text::new(
                group.label.clone(),
                (g as f64 + 0.3, lo * 0.97),
                ("sans-serif", 16).into_font(),
            )))
            .map_err(|e| drawing_failed(out, e))?;
    }
    draw_legend(&root, series, (width_px - legend_px + 16) as i32, out)?;
    root.present().map_err(|e| drawing_failed(out, e))
}
