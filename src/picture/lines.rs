//! Line charts: learning curves (ours solid, the authors' dashed, in the style of the paper's
//! Fig. 4) and loss curves.

use std::path::Path;

use plotters::prelude::*;

use super::{drawing_failed, PictureError};

/// One line of a chart.
pub struct LineSeries {
    /// Legend entry.
    pub name: String,
    /// `(x, y)` points in order.
    pub points: Vec<(f64, f64)>,
    /// Index into the palette (series of one family share it).
    pub colour: usize,
    /// Dashed (reference values) or solid (ours).
    pub dashed: bool,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(40, 90, 200),
    RGBColor(210, 80, 40),
    RGBColor(40, 150, 70),
    RGBColor(150, 60, 170),
    RGBColor(120, 120, 120),
    RGBColor(200, 160, 20),
];

/// Draws `series` to a PNG of `size` px, with axis labels and a legend; the y range is fitted to
/// the data unless `y_range` is given.
pub fn draw_lines(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[LineSeries],
    y_range: Option<(f64, f64)>,
    size: (u32, u32),
    out: &Path,
) -> Result<(), PictureError> {
    super::canvas::register_font();
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let (y0, y1) = y_range.unwrap_or_else(|| {
        let pad = ((y1 - y0) * 0.08).max(1e-3);
        (y0 - pad, y1 + pad)
    });
    let root = BitMapBackend::new(out, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| drawing_failed(out, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| drawing_failed(out, e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()
        .map_err(|e| drawing_failed(out, e))?;
    for s in series {
        let colour = PALETTE[s.colour % PALETTE.len()];
        let style = ShapeStyle::from(&colour).stroke_width(2);
        let anno = if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(s.points.iter().copied(), 8, 5, style))
                .map_err(|e| drawing_failed(out, e))?
        } else {
            chart
                .draw_series(LineSeries_::new(s.points.iter().copied(), style))
                .map_err(|e| drawing_failed(out, e))?
        };
        anno.label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        if s.points.len() <= 12 {
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| drawing_failed(out, e))?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|e| drawing_failed(out, e))?;
    root.present().map_err(|e| drawing_failed(out, e))?;
    Ok(())
}

use plotters::series::LineSeries as LineSeries_;
