//! Headless figure of one analysed pattern, laid out like a row of paper Fig. 9:
//! the folded geometry (when given; module `folded`), the crease pattern, then polar plots of
//! membrane stiffness, membrane Poisson ratio, bending stiffness, bending Poisson ratio and
//! stretch-bend coupling.
//!
//! - Polar plots use the pattern frame: alpha counter-clockwise from the x axis (to the right),
//!   90 degrees up. The radius is the value; rings are labelled in the panel's unit (a power of
//!   ten is factored out into the panel subtitle when values are very large or small).
//! - Poisson ratios are drawn as |nu|: non-negative values solid blue, negative values dashed
//!   vermillion (legend in the panel), so profiles down to -12 (paper Fig. 10) stay readable.
//! - Creases are clipped to the unit cell parallelogram: mountain solid vermillion, valley
//!   dashed blue (colour-blind-safe Okabe-Ito colours, and a line style for grey-scale).
//! - An optional `previous` profile set is drawn faded underneath for comparison.
//!
//! Text uses DejaVu Sans, embedded in the binary (`assets/DejaVuSans.ttf`) and registered with
//! plotters at first use, so no system fonts are needed.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use glam::DVec2;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::polar::Profiles;
use crate::mesh::obj::TiledMesh;
use crate::pattern::lattice::Lattice;

mod folded;
use crate::pattern::Assignment;

/// One crease of the pattern panel: a polyline in pattern coordinates \[m\] (it may leave the
/// cell; it is wrapped and clipped to the cell) and its assignment.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotCrease {
    /// Polyline vertices \[m\].
    pub points: Vec<DVec2>,
    /// Mountain or valley.
    pub assignment: Assignment,
}

/// What to draw.
#[derive(Clone, Copy, Debug)]
pub struct PlotInput<'a> {
    /// Title written above the row (e.g. the pattern name and folding magnitude).
    pub title: Option<&'a str>,
    /// The unit cell; without it the crease pattern panel is left out.
    pub lattice: Option<Lattice>,
    /// Creases of the pattern panel.
    pub creases: &'a [PlotCrease],
    /// The profiles to plot.
    pub profiles: &'a Profiles,
    /// Optional profiles drawn faded for comparison (e.g. the previous run).
    pub previous: Option<&'a Profiles>,
    /// A tiled patch of the folded sheet for the first panel, and what it shows (e.g. "2 x 2
    /// cells"); without it the panel is left out.
    pub folded: Option<(&'a TiledMesh, &'a str)>,
}

/// Problems writing a plot.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The extension is neither `.png` nor `.svg`.
    #[error("plot file {0:?} must end in .png or .svg")]
    UnsupportedExtension(PathBuf),
    /// The profiles are empty or their columns have different lengths.
    #[error("the profiles to plot are empty or inconsistent")]
    BadProfiles,
    /// Drawing failed.
    #[error("drawing the plot failed: {0}")]
    Drawing(String),
    /// Writing or renaming the file failed.
    #[error("writing plot file {path:?}: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
pub(crate) const FONT: &str = "sans-serif";

pub(crate) fn register_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Drawing(
            "the embedded font could not be loaded".into(),
        ))
    }
}

// Okabe-Ito colours.
const VERMILLION: RGBColor = RGBColor(213, 94, 0);
const BLUE_OI: RGBColor = RGBColor(0, 114, 178);
const TEXT: RGBColor = RGBColor(30, 30, 30);
const SUBTLE: RGBColor = RGBColor(110, 110, 110);
const GRID: RGBColor = RGBColor(215, 215, 215);
const FRAME: RGBColor = RGBColor(150, 150, 150);
const PREVIOUS: RGBColor = RGBColor(175, 175, 175);
const CELL_FILL: RGBColor = RGBColor(246, 246, 246);

/// Base panel size in pixels at scale 1.
const PANEL_W: f64 = 300.0;
const PANEL_H: f64 = 360.0;
const TITLE_H: f64 = 34.0;

/// Size of the figure at scale 1 for the given input.
fn figure_size(input: &PlotInput) -> (f64, f64) {
    let panels = 5 + usize::from(input.lattice.is_some()) + usize::from(input.folded.is_some());
    let title = if input.title.is_some() { TITLE_H } else { 0.0 };
    (panels as f64 * PANEL_W, PANEL_H + title)
}

/// Image format of a plot file, from its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PlotFormat {
    /// `.png`
    Png,
    /// `.svg`
    Svg,
}

/// Writes a plot atomically: `render(tmp, format)` draws into a temporary file of the same
/// folder (format from `path`'s extension), which is then renamed into place, so readers never
/// see a half-written plot; the temporary file is removed on failure.
pub(crate) fn write_atomically(
    path: &Path,
    render: impl FnOnce(&Path, PlotFormat) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    let format = match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("png") => PlotFormat::Png,
        Some("svg") => PlotFormat::Svg,
        _ => return Err(PlotError::UnsupportedExtension(path.to_path_buf())),
    };
    register_font()?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "plot".into());
    let ext = match format {
        PlotFormat::Png => "png",
        PlotFormat::Svg => "svg",
    };
    let tmp = dir.join(format!(".{name}.tmp-{}.{ext}", std::process::id()));
    let result = render(&tmp, format).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|source| PlotError::Io {
            path: path.to_path_buf(),
            source,
        })
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes the figure to `path`: PNG (twice the base resolution) or SVG by extension, atomically
/// (see `write_atomically`).
pub fn write_plot(path: &Path, input: &PlotInput) -> Result<(), PlotError> {
    check_profiles(input.profiles)?;
    if let Some(p) = input.previous {
        check_profiles(p)?;
    }
    write_atomically(path, |tmp, format| match format {
        PlotFormat::Png => render_png(tmp, input),
        PlotFormat::Svg => render_svg(tmp, input),
    })
}

fn check_profiles(p: &Profiles) -> Result<(), PlotError> {
    let n = p.alpha_deg.len();
    let same = [&p.k_mem, &p.k_bend, &p.nu_mem, &p.nu_bend, &p.eta]
        .iter()
        .all(|c| c.len() == n);
    if n < 2 || !same {
        Err(PlotError::BadProfiles)
    } else {
        Ok(())
    }
}

fn render_png(tmp: &Path, input: &PlotInput) -> Result<(), PlotError> {
    let scale = 2.0;
    let (w, h) = figure_size(input);
    let size = ((w * scale).round() as u32, (h * scale).round() as u32);
    let root = BitMapBackend::new(tmp, size).into_drawing_area();
    draw_figure(&root, input, scale)?;
    root.present()
        .map_err(|e| PlotError::Drawing(e.to_string()))?;
    Ok(())
}

/// SVG coordinates are whole numbers in plotters, so the drawing is made at 4x and the
/// `width`/`height` attributes are set back to the base size (the `viewBox` keeps the 4x
/// coordinates): a quarter-pixel resolution for smooth curves.
const SVG_OVERSAMPLE: f64 = 4.0;

fn render_svg(tmp: &Path, input: &PlotInput) -> Result<(), PlotError> {
    let (w, h) = figure_size(input);
    let (w, h) = (w.round() as u32, h.round() as u32);
    let k = SVG_OVERSAMPLE;
    let (sw, sh) = ((w as f64 * k) as u32, (h as f64 * k) as u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (sw, sh)).into_drawing_area();
        draw_figure(&root, input, k)?;
        root.present()
            .map_err(|e| PlotError::Drawing(e.to_string()))?;
    }
    let header = format!("<svg width=\"{sw}\" height=\"{sh}\"");
    if !svg.starts_with(&header) {
        return Err(PlotError::Drawing(
            "unexpected SVG header from plotters".into(),
        ));
    }
    let svg = format!("<svg width=\"{w}\" height=\"{h}\"{}", &svg[header.len()..]);
    std::fs::write(tmp, svg).map_err(|source| PlotError::Io {
        path: tmp.to_path_buf(),
        source,
    })
}

/// Pixel-space drawing helper for one figure.
struct Painter<'a, DB: DrawingBackend> {
    area: &'a DrawingArea<DB, Shift>,
    scale: f64,
}

type Pt = (f64, f64);

fn err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Drawing(e.to_string())
}

impl<DB: DrawingBackend> Painter<'_, DB> {
    fn px(&self, p: Pt) -> (i32, i32) {
        (
            (p.0 * self.scale).round() as i32,
            (p.1 * self.scale).round() as i32,
        )
    }

    fn width(&self, w: f64) -> u32 {
        ((w * self.scale).round() as u32).max(1)
    }

    fn line(&self, pts: &[Pt], color: RGBColor, w: f64) -> Result<(), PlotError> {
        let v: Vec<(i32, i32)> = pts.iter().map(|&p| self.px(p)).collect();
        self.area
            .draw(&PathElement::new(v, color.stroke_width(self.width(w))))
            .map_err(err)
    }

    fn dashed(&self, pts: &[Pt], color: RGBColor, w: f64, dash: f64) -> Result<(), PlotError> {
        let v: Vec<(i32, i32)> = pts.iter().map(|&p| self.px(p)).collect();
        let d = (dash * self.scale).round() as i32;
        self.area
            .draw(&DashedPathElement::new(
                v,
                d,
                (0.7 * d as f64).round() as i32,
                color.stroke_width(self.width(w)),
            ))
            .map_err(err)
    }

    fn polygon(&self, pts: &[Pt], color: RGBColor) -> Result<(), PlotError> {
        let v: Vec<(i32, i32)> = pts.iter().map(|&p| self.px(p)).collect();
        self.area
            .draw(&Polygon::new(v, color.filled()))
            .map_err(err)
    }

    fn circle(&self, c: Pt, r: f64, color: RGBColor, w: f64) -> Result<(), PlotError> {
        // A polyline circle: the same look in PNG and SVG, and exact pixel radius.
        let n = 180;
        let pts: Vec<Pt> = (0..=n)
            .map(|i| {
                let t = i as f64 / n as f64 * std::f64::consts::TAU;
                (c.0 + r * t.cos(), c.1 + r * t.sin())
            })
            .collect();
        self.line(&pts, color, w)
    }

    /// Width of a text at `size` in scale-1 units.
    fn text_width(&self, s: &str, size: f64) -> f64 {
        let style = TextStyle::from((FONT, size * self.scale).into_font());
        match self.area.estimate_text_size(s, &style) {
            Ok((w, _)) => w as f64 / self.scale,
            Err(_) => 0.6 * size * s.chars().count() as f64,
        }
    }

    /// A panel's title and, below it, its subtitle (unit or what is shown), centred.
    fn panel_header(&self, origin: Pt, title: &str, subtitle: &str) -> Result<(), PlotError> {
        let cx = origin.0 + PANEL_W / 2.0;
        self.text(
            title,
            (cx, origin.1 + 16.0),
            14.5,
            TEXT,
            HPos::Center,
            VPos::Center,
        )?;
        self.text(
            subtitle,
            (cx, origin.1 + 35.0),
            12.0,
            SUBTLE,
            HPos::Center,
            VPos::Center,
        )
    }

    fn text(
        &self,
        s: &str,
        at: Pt,
        size: f64,
        color: RGBColor,
        h: HPos,
        v: VPos,
    ) -> Result<(), PlotError> {
        let style = TextStyle::from((FONT, size * self.scale).into_font())
            .color(&color)
            .pos(Pos::new(h, v));
        self.area
            .draw(&Text::new(s.to_string(), self.px(at), style))
            .map_err(err)
    }
}

fn draw_figure<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    input: &PlotInput,
    scale: f64,
) -> Result<(), PlotError> {
    area.fill(&WHITE).map_err(err)?;
    let p = Painter { area, scale };
    let mut y0 = 0.0;
    if let Some(title) = input.title {
        p.text(
            title,
            (14.0, TITLE_H * 0.55),
            17.0,
            TEXT,
            HPos::Left,
            VPos::Center,
        )?;
        y0 = TITLE_H;
    }
    let mut x0 = 0.0;
    if let Some((mesh, subtitle)) = input.folded {
        folded::draw_folded(&p, (x0, y0), mesh, subtitle)?;
        x0 += PANEL_W;
    }
    if let Some(lattice) = input.lattice {
        draw_pattern(&p, (x0, y0), &lattice, input.creases)?;
        x0 += PANEL_W;
    }
    let cur = input.profiles;
    let prev = input.previous;
    let panels: [(&str, &str, Selector, bool); 5] = [
        ("Membrane stiffness k*", "N/m", |q| &q.k_mem, false),
        ("Membrane Poisson ratio \u{3bd}", "-", |q| &q.nu_mem, true),
        ("Bending stiffness k*", "N m", |q| &q.k_bend, false),
        ("Bending Poisson ratio \u{3bd}", "-", |q| &q.nu_bend, true),
        ("Stretch-bend coupling \u{3b7}", "1/m", |q| &q.eta, false),
    ];
    for (title, unit, sel, signed) in panels {
        draw_polar(&p, (x0, y0), title, unit, cur, prev, sel, signed)?;
        x0 += PANEL_W;
    }
    Ok(())
}

type Selector = fn(&Profiles) -> &Vec<f64>;

/// A "nice" ring step and the number of rings covering `max` (3 to 6 rings).
fn nice_rings(max: f64) -> (f64, usize) {
    if !(max.is_finite() && max > 0.0) {
        return (0.25, 4);
    }
    let e = max.log10().floor();
    let base = 10f64.powf(e);
    let mut best = (base, usize::MAX);
    for m in [0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0] {
        let step = m * base;
        let n = (max / step * (1.0 - 1e-9)).ceil() as usize;
        if (3..=6).contains(&n) {
            best = (step, n);
            break;
        }
    }
    if best.1 == usize::MAX {
        best = (base, (max / base).ceil().max(1.0) as usize);
    }
    best
}

/// Decimal exponent factored out of ring labels (multiple of 3 from 1e3 / 1e-3 on), or 0.
fn label_exponent(max: f64) -> i32 {
    if !(max.is_finite() && max > 0.0) {
        return 0;
    }
    let e = max.log10().floor() as i32;
    if (-2..=2).contains(&e) { 0 } else { e }
}

fn superscript(n: i32) -> String {
    let digits = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        s.push(digits[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

fn format_tick(v: f64) -> String {
    let mut s = format!("{v:.3}");
    while s.contains('.') && (s.ends_with('0') || s.ends_with('.')) {
        s.pop();
    }
    s
}

#[allow(clippy::too_many_arguments)]
fn draw_polar<DB: DrawingBackend>(
    p: &Painter<DB>,
    origin: Pt,
    title: &str,
    unit: &str,
    cur: &Profiles,
    prev: Option<&Profiles>,
    sel: Selector,
    signed: bool,
) -> Result<(), PlotError> {
    let (ox, oy) = origin;
    let cx = ox + PANEL_W / 2.0;
    let cy = oy + 58.0 + (PANEL_H - 58.0 - 40.0) / 2.0;
    let radius = (PANEL_W / 2.0 - 34.0).min((PANEL_H - 58.0 - 40.0) / 2.0);

    let magnitude = |q: &Profiles| -> f64 {
        sel(q)
            .iter()
            .filter(|v| v.is_finite())
            .fold(0.0, |m: f64, v| m.max(v.abs()))
    };
    let mut max = magnitude(cur);
    if let Some(q) = prev {
        max = max.max(magnitude(q));
    }
    let all_zero = max == 0.0;
    let exp = label_exponent(max);
    let (step, rings) = nice_rings(max);
    let r_max = step * rings as f64;

    let sub = match (exp, unit) {
        (0, "-") => "[-]".to_string(),
        (0, u) => format!("[{u}]"),
        (e, "-") => format!("[\u{d7}10{}]", superscript(e)),
        (e, u) => format!("[\u{d7}10{} {u}]", superscript(e)),
    };
    p.panel_header(origin, title, &sub)?;

    // Grid: spokes every 30 degrees, rings.
    for k in 0..12 {
        let a = (k as f64 * 30.0).to_radians();
        p.line(
            &[(cx, cy), (cx + radius * a.cos(), cy - radius * a.sin())],
            GRID,
            0.8,
        )?;
    }
    for i in 1..=rings {
        let r = radius * i as f64 / rings as f64;
        let color = if i == rings { FRAME } else { GRID };
        p.circle((cx, cy), r, color, if i == rings { 1.0 } else { 0.8 })?;
    }
    // Ring labels along the 75 degree spoke, angle labels outside.
    let la = 75f64.to_radians();
    let div = 10f64.powi(exp);
    for i in 1..=rings {
        let r = radius * i as f64 / rings as f64;
        let v = step * i as f64 / div;
        p.text(
            &format_tick(v),
            (cx + r * la.cos() + 2.0, cy - r * la.sin()),
            10.0,
            SUBTLE,
            HPos::Left,
            VPos::Bottom,
        )?;
    }
    for (deg, h, v) in [
        (0.0, HPos::Left, VPos::Center),
        (90.0, HPos::Center, VPos::Bottom),
        (180.0, HPos::Right, VPos::Center),
        (270.0, HPos::Center, VPos::Top),
    ] {
        let a = f64::to_radians(deg);
        let r = radius + 5.0;
        p.text(
            &format!("{deg:.0}\u{b0}"),
            (cx + r * a.cos(), cy - r * a.sin()),
            10.5,
            SUBTLE,
            h,
            v,
        )?;
    }

    let to_xy = |alpha_deg: f64, val: f64| {
        let a = alpha_deg.to_radians();
        let r = radius * (val.abs() / r_max).min(1.05);
        (cx + r * a.cos(), cy - r * a.sin())
    };

    // Curves: previous (faded) first, then current. Negative runs of a signed quantity are
    // dashed; `colors` are (non-negative, negative).
    let curve = |q: &Profiles, colors: (RGBColor, RGBColor), width: f64, dash: f64| {
        if signed {
            for (run, negative) in signed_runs(&q.alpha_deg, sel(q)) {
                let pts: Vec<Pt> = run.iter().map(|&(a, v)| to_xy(a, v)).collect();
                if negative {
                    p.dashed(&pts, colors.1, width, dash)?;
                } else {
                    p.line(&pts, colors.0, width)?;
                }
            }
            Ok(())
        } else {
            p.line(&closed_curve(&q.alpha_deg, sel(q), to_xy), colors.0, width)
        }
    };
    if let Some(q) = prev {
        curve(q, (PREVIOUS, PREVIOUS), 1.3, 4.0)?;
    }
    curve(cur, (BLUE_OI, VERMILLION), 2.0, 5.0)?;
    if all_zero {
        p.text(
            "\u{3b7} = 0 (no coupling)",
            (cx, cy + 14.0),
            11.0,
            SUBTLE,
            HPos::Center,
            VPos::Top,
        )?;
    }

    // Legend under the plot.
    let ly = oy + PANEL_H - 22.0;
    let mut items: Vec<(&str, RGBColor, bool)> = Vec::new();
    if signed {
        items.push(("\u{3bd} \u{2265} 0", BLUE_OI, false));
        items.push(("\u{3bd} < 0 (|\u{3bd}| shown)", VERMILLION, true));
    }
    if prev.is_some() {
        items.push(("previous", PREVIOUS, false));
    }
    let item_w = |s: &str| 25.0 + p.text_width(s, 10.5);
    let total: f64 = items.iter().map(|(s, _, _)| item_w(s) + 10.0).sum::<f64>() - 10.0;
    let mut lx = cx - total / 2.0;
    for (label, color, dashed) in items {
        let seg = [(lx, ly), (lx + 20.0, ly)];
        if dashed {
            p.dashed(&seg, color, 2.0, 4.0)?;
        } else {
            p.line(&seg, color, 2.0)?;
        }
        p.text(label, (lx + 25.0, ly), 10.5, TEXT, HPos::Left, VPos::Center)?;
        lx += item_w(label) + 10.0;
    }
    Ok(())
}

/// Closed polyline through `(alpha, |value|)` points (non-finite values skipped).
fn closed_curve(alpha: &[f64], vals: &[f64], to_xy: impl Fn(f64, f64) -> Pt) -> Vec<Pt> {
    let mut pts: Vec<Pt> = alpha
        .iter()
        .zip(vals)
        .filter(|(_, v)| v.is_finite())
        .map(|(&a, &v)| to_xy(a, v))
        .collect();
    if let Some(&first) = pts.first() {
        pts.push(first);
    }
    pts
}

/// Splits a periodic signed profile into runs of one sign, as `(alpha, value)` lists. Each run
/// ends at the interpolated zero crossing (value 0), so the runs join at the origin; the
/// profile is treated as closed (the last point connects to the first at alpha + 360).
fn signed_runs(alpha: &[f64], vals: &[f64]) -> Vec<(Vec<(f64, f64)>, bool)> {
    let n = alpha.len().min(vals.len());
    let mut runs: Vec<(Vec<(f64, f64)>, bool)> = Vec::new();
    if n == 0 {
        return runs;
    }
    let pt = |i: usize| {
        if i < n {
            (alpha[i], vals[i])
        } else {
            (alpha[i - n] + 360.0, vals[i - n])
        }
    };
    let mut current: Vec<(f64, f64)> = vec![pt(0)];
    let mut neg = vals[0] < 0.0;
    for i in 1..=n {
        let (a1, v1) = pt(i);
        let (a0, v0) = pt(i - 1);
        let neg1 = v1 < 0.0;
        if neg1 != neg && v0.is_finite() && v1.is_finite() {
            let t = if v0 != v1 { v0 / (v0 - v1) } else { 0.5 };
            let z = (a0 + t * (a1 - a0), 0.0);
            current.push(z);
            runs.push((std::mem::take(&mut current), neg));
            current.push(z);
            neg = neg1;
        }
        current.push((a1, v1));
    }
    runs.push((current, neg));
    runs
}

/// Liang-Barsky clip of the segment `p0 p1` to the unit square; parameters `(t0, t1)`.
fn clip_unit_square(p0: DVec2, p1: DVec2) -> Option<(f64, f64)> {
    let d = p1 - p0;
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [
        (-d.x, p0.x),
        (d.x, 1.0 - p0.x),
        (-d.y, p0.y),
        (d.y, 1.0 - p0.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 < t1).then_some((t0, t1))
}

/// Polylines of a crease wrapped into the cell: pieces in lattice coordinates (u, v) in the
/// unit square, for every lattice translate that meets the cell.
fn wrapped_pieces(lattice: &Lattice, crease: &PlotCrease) -> Vec<Vec<DVec2>> {
    let uv: Vec<DVec2> = crease
        .points
        .iter()
        .map(|&q| lattice.to_lattice(q))
        .collect();
    if uv.len() < 2 {
        return Vec::new();
    }
    let (mut lo, mut hi) = (uv[0], uv[0]);
    for &q in &uv {
        lo = lo.min(q);
        hi = hi.max(q);
    }
    let mut pieces = Vec::new();
    for i in (-hi.x.ceil() as i32)..=(1 - lo.x.floor() as i32) {
        for j in (-hi.y.ceil() as i32)..=(1 - lo.y.floor() as i32) {
            let shift = DVec2::new(i as f64, j as f64);
            let mut piece: Vec<DVec2> = Vec::new();
            for w in uv.windows(2) {
                let (a, b) = (w[0] + shift, w[1] + shift);
                match clip_unit_square(a, b) {
                    Some((t0, t1)) => {
                        let s = a + (b - a) * t0;
                        let e = a + (b - a) * t1;
                        let joins = piece.last().is_some_and(|l| l.distance(s) < 1e-12);
                        if !joins && piece.len() >= 2 {
                            pieces.push(std::mem::take(&mut piece));
                        }
                        if !joins {
                            piece.clear();
                            piece.push(s);
                        }
                        piece.push(e);
                    }
                    None => {
                        if piece.len() >= 2 {
                            pieces.push(std::mem::take(&mut piece));
                        }
                        piece.clear();
                    }
                }
            }
            if piece.len() >= 2 {
                pieces.push(piece);
            }
        }
    }
    pieces
}

fn draw_pattern<DB: DrawingBackend>(
    p: &Painter<DB>,
    origin: Pt,
    lattice: &Lattice,
    creases: &[PlotCrease],
) -> Result<(), PlotError> {
    let (ox, oy) = origin;
    let la = lattice.a.length();
    let lb = lattice.b.length();
    p.panel_header(
        origin,
        "Crease pattern",
        &format!("cell |a| = {} mm, |b| = {} mm", fmt_mm(la), fmt_mm(lb)),
    )?;
    let corners = [DVec2::ZERO, lattice.a, lattice.a + lattice.b, lattice.b];
    let (mut lo, mut hi) = (corners[0], corners[0]);
    for &c in &corners {
        lo = lo.min(c);
        hi = hi.max(c);
    }
    let ext = hi - lo;
    let box_w = PANEL_W - 40.0;
    let box_h = PANEL_H - 58.0 - 40.0;
    let s = if ext.x > 0.0 && ext.y > 0.0 {
        (box_w / ext.x).min(box_h / ext.y)
    } else {
        1.0
    };
    let cx = ox + PANEL_W / 2.0;
    let cy = oy + 58.0 + box_h / 2.0;
    let mid = (lo + hi) * 0.5;
    let map = |q: DVec2| (cx + (q.x - mid.x) * s, cy - (q.y - mid.y) * s);
    let outline: Vec<Pt> = corners.iter().map(|&c| map(c)).collect();
    p.polygon(&outline, CELL_FILL)?;
    let mut closed = outline.clone();
    closed.push(outline[0]);
    p.line(&closed, FRAME, 1.0)?;

    for crease in creases {
        for piece in wrapped_pieces(lattice, crease) {
            let pts: Vec<Pt> = piece
                .iter()
                .map(|&q| map(lattice.from_lattice(q)))
                .collect();
            match crease.assignment {
                Assignment::Mountain => p.line(&pts, VERMILLION, 2.0)?,
                Assignment::Valley => p.dashed(&pts, BLUE_OI, 2.0, 6.0)?,
            }
        }
    }

    // Legend.
    let ly = oy + PANEL_H - 22.0;
    let lx = cx - 85.0;
    p.line(&[(lx, ly), (lx + 22.0, ly)], VERMILLION, 2.0)?;
    p.text(
        "mountain",
        (lx + 27.0, ly),
        10.5,
        TEXT,
        HPos::Left,
        VPos::Center,
    )?;
    let lx = lx + 95.0;
    p.dashed(&[(lx, ly), (lx + 22.0, ly)], BLUE_OI, 2.0, 5.0)?;
    p.text(
        "valley",
        (lx + 27.0, ly),
        10.5,
        TEXT,
        HPos::Left,
        VPos::Center,
    )?;
    Ok(())
}

fn fmt_mm(m: f64) -> String {
    format_tick((m * 1e3 * 100.0).round() / 100.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_split_at_sign_changes() {
        let alpha: Vec<f64> = (0..8).map(|i| i as f64 * 45.0).collect();
        let vals = [1.0, 1.0, -1.0, -1.0, 1.0, 1.0, -1.0, -1.0];
        let runs = signed_runs(&alpha, &vals);
        assert_eq!(runs.len(), 5);
        assert!(!runs[0].1 && runs[1].1 && !runs[2].1 && runs[3].1 && !runs[4].1);
        // Zero crossing interpolated half way.
        assert_eq!(runs[0].0.last().copied(), Some((67.5, 0.0)));
    }

    #[test]
    fn crease_is_wrapped_into_cell() {
        let lattice = Lattice {
            a: DVec2::new(1.0, 0.0),
            b: DVec2::new(0.0, 1.0),
        };
        let crease = PlotCrease {
            points: vec![DVec2::new(0.5, -0.5), DVec2::new(0.5, 0.5)],
            assignment: Assignment::Mountain,
        };
        let pieces = wrapped_pieces(&lattice, &crease);
        let total: f64 = pieces
            .iter()
            .map(|p| p.windows(2).map(|w| w[0].distance(w[1])).sum::<f64>())
            .sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
    }

    /// A Miura-like cell with an auxetic, coupled stiffness: exercises every panel.
    fn sample_input_parts() -> (Lattice, Vec<PlotCrease>, Profiles, Profiles) {
        use crate::analysis::symmetry::rotate_material;
        use crate::stiffness::PlateStiffness;
        let lattice = Lattice {
            a: DVec2::new(0.03, 0.0),
            b: DVec2::new(0.008, 0.025),
        };
        // Miura-ori on a sheared cell: two zigzag creases along a, and the two crease lines
        // along b split into segments of alternating assignment. The zigzag starts at a
        // negative x so that the wrapping into the cell is exercised.
        let (a, b) = (lattice.a, lattice.b);
        let zig = |t: f64| {
            (0..=4)
                .map(|i| {
                    let u = -0.25 + 0.5 * i as f64 / 2.0;
                    let bump = if i % 2 == 0 { 0.0 } else { 0.12 };
                    a * u + b * (t + bump)
                })
                .collect::<Vec<_>>()
        };
        let mut creases = vec![
            PlotCrease {
                points: zig(0.2),
                assignment: Assignment::Mountain,
            },
            PlotCrease {
                points: zig(0.7),
                assignment: Assignment::Valley,
            },
        ];
        for (k, (v0, v1)) in [(0.2, 0.7), (0.7, 1.2)].into_iter().enumerate() {
            for (j, u) in [0.25, 0.75].into_iter().enumerate() {
                creases.push(PlotCrease {
                    points: vec![a * u + b * v0, a * u + b * v1],
                    assignment: if (j + k) % 2 == 0 {
                        Assignment::Mountain
                    } else {
                        Assignment::Valley
                    },
                });
            }
        }
        let a = rotate_material(
            &[[4e4, -6e4, 0.0], [-6e4, 1.2e5, 0.0], [0.0, 0.0, 2e4]],
            10.0,
        );
        let d = rotate_material(
            &[[2e-3, -2e-4, 0.0], [-2e-4, 6e-4, 0.0], [0.0, 0.0, 4e-4]],
            10.0,
        );
        let b = [[1.5, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 0.5]];
        let k = PlateStiffness::from_blocks(a, b, d);
        let cur = crate::analysis::polar::profiles(&k, 1.0, 1e-12).unwrap();
        let a0 = [[6e4, -4e4, 0.0], [-4e4, 1.0e5, 0.0], [0.0, 0.0, 2.5e4]];
        let d0 = [[1.6e-3, -1e-4, 0.0], [-1e-4, 5e-4, 0.0], [0.0, 0.0, 3e-4]];
        let k0 = PlateStiffness::from_blocks(a0, [[0.0; 3]; 3], d0);
        let prev = crate::analysis::polar::profiles(&k0, 1.0, 1e-12).unwrap();
        (lattice, creases, cur, prev)
    }

    /// The folded-geometry panel adds one panel to the row and draws the shaded sheet: the
    /// SVG holds one filled polygon per triangle of the patch (none is degenerate here).
    #[test]
    fn folded_panel_draws_every_triangle() {
        use glam::DVec3;
        let (lattice, creases, cur, _) = sample_input_parts();
        let mesh = crate::mesh::PeriodicMesh::regular(lattice, 4, 4).unwrap();
        let x: Vec<DVec3> = mesh
            .rest_positions
            .iter()
            .map(|p| DVec3::new(p.x, p.y, 2e-3 * (std::f64::consts::TAU * p.x / 0.02).sin()))
            .collect();
        let patch = crate::mesh::obj::tile(
            &mesh,
            &x,
            lattice.a.extend(0.0),
            lattice.b.extend(0.0),
            [2, 2],
        );
        let with = PlotInput {
            title: None,
            lattice: Some(lattice),
            creases: &creases,
            profiles: &cur,
            previous: None,
            folded: Some((&patch, "2 x 2 cells")),
        };
        let without = PlotInput {
            folded: None,
            ..with
        };
        assert_eq!(figure_size(&with).0, figure_size(&without).0 + PANEL_W);
        let dir = std::env::temp_dir().join(format!("foldmat-plot-folded-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let count_polygons = |input: &PlotInput| {
            let svg = dir.join("row.svg");
            write_plot(&svg, input).unwrap();
            let text = std::fs::read_to_string(&svg).unwrap();
            text.matches("<polygon").count()
        };
        let extra = count_polygons(&with) - count_polygons(&without);
        assert_eq!(extra, patch.triangles.len());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn writes_png_and_svg() {
        let (lattice, creases, cur, prev) = sample_input_parts();
        assert!(cur.nu_mem.iter().any(|&v| v < -1.0));
        let input = PlotInput {
            title: Some("test pattern: Miura-like cell, folding magnitude 40\u{b0}"),
            lattice: Some(lattice),
            creases: &creases,
            profiles: &cur,
            previous: Some(&prev),
            folded: None,
        };
        let dir = std::env::temp_dir().join(format!("foldmat-plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let png = dir.join("analysis.png");
        let svg = dir.join("analysis.svg");
        write_plot(&png, &input).unwrap();
        write_plot(&svg, &input).unwrap();

        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        let (fw, fh) = figure_size(&input);
        assert_eq!((w, h), ((2.0 * fw) as u32, (2.0 * fh) as u32));
        assert!(bytes.len() > 10_000);

        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("<svg") && text.trim_end().ends_with("</svg>"));
        assert!(text.contains("Membrane Poisson ratio"));
        assert!(text.starts_with(&format!(
            "<svg width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\"",
            fw as u32,
            fh as u32,
            4 * fw as u32,
            4 * fh as u32
        )));
        // No temporary files are left behind.
        let leftovers = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .map(|e| e.file_name().to_string_lossy().contains(".tmp-"))
                    .unwrap_or(false)
            })
            .count();
        assert_eq!(leftovers, 0);
        // Keep a copy for looking at when FOLDMAT_PLOT_KEEP names a directory.
        if let Some(keep) = std::env::var_os("FOLDMAT_PLOT_KEEP") {
            let keep = std::path::PathBuf::from(keep);
            std::fs::copy(&png, keep.join("analysis.png")).unwrap();
            std::fs::copy(&svg, keep.join("analysis.svg")).unwrap();
        }
        std::fs::remove_dir_all(&dir).unwrap();

        assert!(matches!(
            write_plot(Path::new("x.pdf"), &input),
            Err(PlotError::UnsupportedExtension(_))
        ));
    }

    #[test]
    fn nice_ring_steps() {
        assert_eq!(nice_rings(4.5e5), (1e5, 5));
        let (s, n) = nice_rings(0.3);
        assert!((s * n as f64 - 0.3).abs() < 1e-12 || s * n as f64 >= 0.3);
        assert!((3..=6).contains(&n));
        assert_eq!(superscript(-4), "⁻⁴");
    }
}
