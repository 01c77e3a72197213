//! Headless log-log plot of speed against error: the error of K at each mesh of a convergence
//! study against the time it took (fold + homogenization), one line per series (e.g. per
//! bending operator).

use std::path::Path;

use plotters::prelude::*;

use super::plot::{FONT, PlotError, PlotFormat, write_atomically};

/// One line of the plot: a study's levels, coarsest first.
#[derive(Clone, Debug)]
pub struct ErrorSeries {
    /// Legend label.
    pub label: String,
    /// Time of each level \[s\] (x).
    pub time_s: Vec<f64>,
    /// Relative error of K at each level \[-\] (y).
    pub error: Vec<f64>,
}

const COLORS: [RGBColor; 4] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
];

/// Writes the plot (`.png` or `.svg`), atomically. Points with a non-positive or non-finite
/// time or error (a level that is its own reference) are left out.
pub fn write_error_time_plot(
    path: &Path,
    title: &str,
    series: &[ErrorSeries],
) -> Result<(), PlotError> {
    let all: Vec<(f64, f64)> = series.iter().flat_map(points).collect();
    if all.is_empty() {
        return Err(PlotError::BadProfiles);
    }
    let range = |f: fn(&(f64, f64)) -> f64| {
        let lo = all.iter().map(f).fold(f64::INFINITY, f64::min);
        let hi = all.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        (lo / 2.0, hi * 2.0)
    };
    let (x, y) = (range(|p| p.0), range(|p| p.1));
    let size = (1000u32, 700u32);
    write_atomically(path, |tmp, format| match format {
        PlotFormat::Png => draw(
            &BitMapBackend::new(tmp, size).into_drawing_area(),
            title,
            series,
            (x, y),
        ),
        PlotFormat::Svg => draw(
            &SVGBackend::new(tmp, size).into_drawing_area(),
            title,
            series,
            (x, y),
        ),
    })
}

/// The finite, positive (time, error) points of a series.
fn points(s: &ErrorSeries) -> Vec<(f64, f64)> {
    s.time_s
        .iter()
        .copied()
        .zip(s.error.iter().copied())
        .filter(|(t, e)| *t > 0.0 && *e > 0.0 && t.is_finite() && e.is_finite())
        .collect()
}

type Range = (f64, f64);

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    series: &[ErrorSeries],
    (x, y): (Range, Range),
) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Drawing(e.to_string());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 26))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(90)
        .build_cartesian_2d((x.0..x.1).log_scale(), (y.0..y.1).log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("wall time of fold + homogenization [s]")
        .y_desc("relative error of K (max over blocks A, B, D)")
        .label_style((FONT, 16))
        .x_label_formatter(&|v| format!("{v:.2}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|e| err(&e))?;
    for (i, s) in series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let pts = points(s);
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(3)))
            .map_err(|e| err(&e))?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 5, color.filled())))
            .map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
