//! Headless plot of a parameter sweep (paper Figs. 4 and 5): principal membrane and bending
//! stiffness (largest and smallest directional stiffness) against the swept value.

use std::path::Path;

use plotters::prelude::*;

use super::plot::{FONT, PlotError, PlotFormat, write_atomically};

/// One column of a sweep plot.
#[derive(Clone, Debug)]
pub struct SweepSeries {
    /// Swept values (x).
    pub x: Vec<f64>,
    /// Largest and smallest directional membrane stiffness \[N/m\].
    pub membrane: (Vec<f64>, Vec<f64>),
    /// Largest and smallest directional bending stiffness \[N m\].
    pub bending: (Vec<f64>, Vec<f64>),
}

const BLUE: RGBColor = RGBColor(0, 114, 178);
const VERMILLION: RGBColor = RGBColor(213, 94, 0);

/// Writes the two-panel sweep plot (`.png` or `.svg`), atomically.
pub fn write_sweep_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    s: &SweepSeries,
) -> Result<(), PlotError> {
    if s.x.len() < 2 {
        return Err(PlotError::BadProfiles);
    }
    let size = (1600u32, 640u32);
    write_atomically(path, |tmp, format| match format {
        PlotFormat::Png => draw(
            &BitMapBackend::new(tmp, size).into_drawing_area(),
            title,
            x_label,
            s,
        ),
        PlotFormat::Svg => draw(
            &SVGBackend::new(tmp, size).into_drawing_area(),
            title,
            x_label,
            s,
        ),
    })
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    s: &SweepSeries,
) -> Result<(), PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError::Drawing(e.to_string());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root.titled(title, (FONT, 28)).map_err(|e| err(&e))?;
    let panels = root.split_evenly((1, 2));
    let xmin = s.x.iter().copied().fold(f64::INFINITY, f64::min);
    let xmax = s.x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for (panel, (name, unit, (hi, lo))) in panels.iter().zip([
        ("membrane stiffness", "N/m", &s.membrane),
        ("bending stiffness", "N m", &s.bending),
    ]) {
        let all: Vec<f64> = hi
            .iter()
            .chain(lo.iter())
            .copied()
            .filter(|v| *v > 0.0 && v.is_finite())
            .collect();
        if all.is_empty() {
            continue;
        }
        let ymin = all.iter().copied().fold(f64::INFINITY, f64::min) / 1.5;
        let ymax = all.iter().copied().fold(f64::NEG_INFINITY, f64::max) * 1.5;
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("principal {name} [{unit}]"), (FONT, 22))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d(xmin..xmax, (ymin..ymax).log_scale())
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(format!("{name} [{unit}]"))
            .label_style((FONT, 16))
            .y_label_formatter(&|v| format!("{v:.2e}"))
            .draw()
            .map_err(|e| err(&e))?;
        for (label, ys, color) in [
            ("largest (stiff direction)", hi, BLUE),
            ("smallest (soft direction)", lo, VERMILLION),
        ] {
            let pts: Vec<(f64, f64)> = s.x.iter().copied().zip(ys.iter().copied()).collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(3)))
                .map_err(|e| err(&e))?
                .label(label)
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
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
