//! SVG crease patterns in the colour convention of Origami Simulator: reading (any SVG with
//! stroked paths, lines, polylines, polygons and rectangles) and writing a tiled pattern for
//! fabrication.
//!
//! Read: `path` (lines, cubic and quadratic Beziers, arcs as cubics, by `svgtypes`), `line`,
//! `polyline`, `polygon`, `rect`, `circle` and `ellipse` (as four cubics); `transform`s of the element and its groups, the root
//! `viewBox` with `width` / `height` (so coordinates come out in CSS px, 96 per inch); the
//! stroke colour (attribute, `style`, or a `.class` rule of a `<style>` element; inherited
//! from groups) gives the kind: red `#ff0000` mountain, blue `#0000ff` valley, black boundary,
//! yellow `#ffff00` flat (a facet line), magenta `#ff00ff` undriven, green `#00ff00` cut, gray
//! `#808080` flat (a colour within 80 of one of these, per channel, counts as it; any other is an error). These
//! are the colours of Origami Simulator's importer (`typeForStroke` in its `js/pattern.js`, and
//! its help page: "Cuts have green stroke", "Undriven creases have magenta stroke"), and gray
//! `#808080` flat: ORIPA writes its auxiliary (construction) lines gray, and flat-folder's
//! reader (`SVGstyle_2_A` in its `src/io.js`) takes gray as `F`. A stroke's opacity is its fold angle
//! (1 = 180 deg), kept as metadata. Shapes without a stroke, and `defs`, `metadata`,
//! `clipPath`, `mask`, `symbol`, `pattern`, `marker` contents, are not drawn lines. The y
//! axis is flipped (SVG y runs down, pattern Y up), so the pattern is seen as drawn.
//!
//! Written: millimetres (`width`/`height` in mm, one user unit = 1 mm), each crease piece a
//! `path` with its own stroke attributes, the outline as one black closed path, and the cell
//! itself in a `<metadata id="foldmat-cell">` element (the pattern's fields as JSON), which
//! reads back exactly; other tools ignore it.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::str::FromStr;

use glam::DVec2;

use super::cell::{Prim, clip_prim};
use super::{Drawing, DrawnLine, ExchangeError, LineKind};
use crate::pattern::file::PatternFile;
use crate::pattern::{Assignment, CreaseCurve, Pattern};

/// Metres per CSS px.
pub const METRES_PER_PX: f64 = 0.0254 / 96.0;

/// The id of the metadata element that carries foldmat's cell.
pub const METADATA_ID: &str = "foldmat-cell";

/// Line styles of an exported SVG.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SvgStyle {
    /// Origami Simulator's convention: solid red mountains, blue valleys, black outline,
    /// stroke opacity 1 (a 180 degree target).
    #[default]
    OrigamiSimulator,
    /// For a laser cutter or plotter: the outline a solid black cut line, mountains red
    /// dash-dot and valleys blue dashed perforation lines (same colours, so it reads back).
    Cut,
}

/// A CSS opacity: a number or a percentage, clamped to \[0, 1\]; `None` for anything else
/// (an invalid declaration is ignored, as CSS does), `nan` and `inf` included.
fn parse_opacity(v: &str) -> Option<f64> {
    let v = v.trim();
    let x = match v.strip_suffix('%') {
        Some(p) => p.trim().parse::<f64>().ok()? / 100.0,
        None => v.parse::<f64>().ok()?,
    };
    x.is_finite().then(|| x.clamp(0.0, 1.0))
}

impl FromStr for SvgStyle {
    type Err = ExchangeError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "origami-simulator" => Ok(SvgStyle::OrigamiSimulator),
            "cut" => Ok(SvgStyle::Cut),
            _ => Err(ExchangeError::Option {
                option: "--style".into(),
                message: format!("{s:?}: expected origami-simulator or cut"),
            }),
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Affine([f64; 6]);

impl Affine {
    const ID: Affine = Affine([1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    fn then(self, inner: Affine) -> Affine {
        // self * inner: apply inner first.
        let [a, b, c, d, e, f] = self.0;
        let [a2, b2, c2, d2, e2, f2] = inner.0;
        Affine([
            a * a2 + c * b2,
            b * a2 + d * b2,
            a * c2 + c * d2,
            b * c2 + d * d2,
            a * e2 + c * f2 + e,
            b * e2 + d * f2 + f,
        ])
    }
    fn apply(&self, x: f64, y: f64) -> DVec2 {
        let [a, b, c, d, e, f] = self.0;
        DVec2::new(a * x + c * y + e, b * x + d * y + f)
    }
}

#[derive(Clone, Debug, Default)]
struct Style {
    /// `None`: not set; `Some(None)`: `none`.
    stroke: Option<Option<[u8; 3]>>,
    stroke_opacity: Option<f64>,
    opacity: f64,
}

fn parse_colour(v: &str) -> Option<Option<[u8; 3]>> {
    let v = v.trim();
    if v == "none" {
        return Some(None);
    }
    // Origami Simulator compares the keyword `green` as written and reads it as its cut
    // colour #00ff00 (CSS `green` is #008000, which no kind is near).
    if v.eq_ignore_ascii_case("green") {
        return Some(Some([0, 255, 0]));
    }
    svgtypes::Color::from_str(v)
        .ok()
        .map(|c| Some([c.red, c.green, c.blue]))
}

fn kind_of_colour(c: [u8; 3]) -> Option<LineKind> {
    // Gray comes after black, so a dark gray (each channel 48-80) stays a boundary as before.
    let refs: [([u8; 3], LineKind); 7] = [
        ([255, 0, 0], LineKind::Mountain),
        ([0, 0, 255], LineKind::Valley),
        ([0, 0, 0], LineKind::Boundary),
        ([255, 255, 0], LineKind::Flat),
        ([255, 0, 255], LineKind::Undriven),
        ([0, 255, 0], LineKind::Cut),
        ([128, 128, 128], LineKind::Flat),
    ];
    refs.iter()
        .find(|(r, _)| (0..3).all(|k| (r[k] as i32 - c[k] as i32).abs() <= 80))
        .map(|(_, k)| *k)
}

/// `.class { decls }` rules of the document's `<style>` elements.
fn css_classes(doc: &roxmltree::Document) -> HashMap<String, Vec<(String, String)>> {
    let mut out: HashMap<String, Vec<(String, String)>> = HashMap::new();
    for n in doc.descendants().filter(|n| n.has_tag_name("style")) {
        let text: String = n.children().filter_map(|c| c.text()).collect();
        for rule in text.split('}') {
            let Some((sel, decls)) = rule.split_once('{') else {
                continue;
            };
            let decls = declarations(decls);
            for s in sel.split(',') {
                if let Some(c) = s.trim().strip_prefix('.') {
                    out.entry(c.to_owned()).or_default().extend(decls.clone());
                }
            }
        }
    }
    out
}

fn declarations(s: &str) -> Vec<(String, String)> {
    s.split(';')
        .filter_map(|d| d.split_once(':'))
        .map(|(k, v)| (k.trim().to_owned(), v.trim().to_owned()))
        .collect()
}

fn length_px(s: Option<&str>) -> Option<f64> {
    let l = svgtypes::Length::from_str(s?).ok()?;
    use svgtypes::LengthUnit as U;
    let k = match l.unit {
        U::None | U::Px => 1.0,
        U::Mm => 96.0 / 25.4,
        U::Cm => 96.0 / 2.54,
        U::In => 96.0,
        U::Pt => 96.0 / 72.0,
        U::Pc => 16.0,
        _ => return None,
    };
    Some(l.number * k)
}

struct Reader<'a> {
    file: &'a str,
    classes: HashMap<String, Vec<(String, String)>>,
    lines: Vec<DrawnLine>,
    shapes: usize,
}

const SKIP: &[&str] = &[
    "defs",
    "metadata",
    "clipPath",
    "mask",
    "symbol",
    "pattern",
    "marker",
    "title",
    "desc",
    "style",
    "script",
    "namedview",
    "text",
    "linearGradient",
    "radialGradient",
    "filter",
];

impl Reader<'_> {
    fn style_of(&self, n: roxmltree::Node, parent: &Style) -> Style {
        let mut s = Style {
            stroke: parent.stroke,
            stroke_opacity: parent.stroke_opacity,
            opacity: parent.opacity,
        };
        let mut decls: Vec<(String, String)> = Vec::new();
        for k in ["stroke", "stroke-opacity", "opacity"] {
            if let Some(v) = n.attribute(k) {
                decls.push((k.into(), v.into()));
            }
        }
        if let Some(cls) = n.attribute("class") {
            for c in cls.split_whitespace() {
                decls.extend(self.classes.get(c).cloned().unwrap_or_default());
            }
        }
        if let Some(st) = n.attribute("style") {
            decls.extend(declarations(st));
        }
        let mut own_opacity = 1.0;
        for (k, v) in decls {
            match k.as_str() {
                "stroke" => {
                    if let Some(c) = parse_colour(&v) {
                        s.stroke = Some(c);
                    }
                }
                "stroke-opacity" => {
                    if let Some(o) = parse_opacity(&v) {
                        s.stroke_opacity = Some(o);
                    }
                }
                "opacity" => own_opacity = parse_opacity(&v).unwrap_or(1.0),
                _ => {}
            }
        }
        s.opacity *= own_opacity;
        s
    }

    fn walk(&mut self, n: roxmltree::Node, m: Affine, parent: &Style) -> Result<(), ExchangeError> {
        for c in n.children().filter(|c| c.is_element()) {
            let tag = c.tag_name().name();
            if SKIP.contains(&tag) {
                continue;
            }
            if c.attribute("display") == Some("none")
                || c.attribute("style")
                    .is_some_and(|s| s.replace(' ', "").contains("display:none"))
            {
                continue;
            }
            let t = match c.attribute("transform") {
                Some(s) => {
                    let t = svgtypes::Transform::from_str(s).map_err(|e| {
                        ExchangeError::element(self.file, self.name(c), format!("transform: {e}"))
                    })?;
                    Affine([t.a, t.b, t.c, t.d, t.e, t.f])
                }
                None => Affine::ID,
            };
            let m2 = m.then(t);
            let st = self.style_of(c, parent);
            match tag {
                "g" | "a" | "switch" | "svg" => self.walk(c, m2, &st)?,
                "path" | "line" | "polyline" | "polygon" | "rect" | "circle" | "ellipse" => {
                    self.shape(c, m2, &st)?
                }
                "use" | "image" if st.stroke.flatten().is_some() => {
                    return Err(ExchangeError::Unsupported {
                        file: self.file.to_owned(),
                        element: self.name(c),
                        message: format!(
                            "a stroked <{tag}>: convert it to a path in the drawing tool"
                        ),
                    });
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn name(&self, n: roxmltree::Node) -> String {
        let tag = n.tag_name().name();
        match n.attribute("id") {
            Some(id) => format!("<{tag}> #{} (id \"{id}\")", self.shapes),
            None => format!("<{tag}> #{}", self.shapes),
        }
    }

    fn num(&self, n: roxmltree::Node, k: &str) -> Result<f64, ExchangeError> {
        match n.attribute(k) {
            None => Ok(0.0),
            Some(v) => length_px(Some(v)).ok_or_else(|| {
                ExchangeError::element(
                    self.file,
                    self.name(n),
                    format!("{k}=\"{v}\" is not a length"),
                )
            }),
        }
    }

    fn shape(&mut self, n: roxmltree::Node, m: Affine, st: &Style) -> Result<(), ExchangeError> {
        let Some(Some(colour)) = st.stroke else {
            return Ok(()); // not a stroked line
        };
        let element = self.name(n);
        self.shapes += 1;
        let kind = kind_of_colour(colour).ok_or_else(|| ExchangeError::UnknownColour {
            file: self.file.to_owned(),
            element: element.clone(),
            colour: format!("#{:02x}{:02x}{:02x}", colour[0], colour[1], colour[2]),
        })?;
        // Subpaths as segments in file coordinates.
        let mut prims: Vec<Prim> = Vec::new();
        let p = |x: f64, y: f64| m.apply(x, y);
        let poly = |pts: Vec<DVec2>, closed: bool, prims: &mut Vec<Prim>| {
            for w in pts.windows(2) {
                prims.push(Prim::Line(w[0], w[1]));
            }
            if closed && pts.len() > 2 {
                prims.push(Prim::Line(*pts.last().unwrap(), pts[0]));
            }
        };
        match n.tag_name().name() {
            "line" => prims.push(Prim::Line(
                p(self.num(n, "x1")?, self.num(n, "y1")?),
                p(self.num(n, "x2")?, self.num(n, "y2")?),
            )),
            "rect" => {
                let (x, y) = (self.num(n, "x")?, self.num(n, "y")?);
                let (w, h) = (self.num(n, "width")?, self.num(n, "height")?);
                poly(
                    vec![p(x, y), p(x + w, y), p(x + w, y + h), p(x, y + h)],
                    true,
                    &mut prims,
                );
            }
            t @ ("circle" | "ellipse") => {
                let (cx, cy) = (self.num(n, "cx")?, self.num(n, "cy")?);
                let (rx, ry) = if t == "circle" {
                    let r = self.num(n, "r")?;
                    (r, r)
                } else {
                    (self.num(n, "rx")?, self.num(n, "ry")?)
                };
                // Four cubic quarter arcs (radial error 2.7e-4 of the radius).
                let k = 0.552_284_749_830_793_4;
                let q = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, 0.0)];
                for w in q.windows(2) {
                    let ((x0, y0), (x1, y1)) = (w[0], w[1]);
                    prims.push(Prim::Cubic([
                        p(cx + rx * x0, cy + ry * y0),
                        p(cx + rx * (x0 - k * y0), cy + ry * (y0 + k * x0)),
                        p(cx + rx * (x1 + k * y1), cy + ry * (y1 - k * x1)),
                        p(cx + rx * x1, cy + ry * y1),
                    ]));
                }
            }
            t @ ("polyline" | "polygon") => {
                let pts: Vec<DVec2> =
                    svgtypes::PointsParser::from(n.attribute("points").unwrap_or(""))
                        .map(|(x, y)| p(x, y))
                        .collect();
                poly(pts, t == "polygon", &mut prims);
            }
            _ => {
                let d = n.attribute("d").unwrap_or("");
                let (mut cur, mut start) = (DVec2::ZERO, DVec2::ZERO);
                let (mut raw_cur, mut raw_start) = ((0.0, 0.0), (0.0, 0.0));
                for seg in svgtypes::SimplifyingPathParser::from(d) {
                    let seg = seg.map_err(|e| {
                        ExchangeError::element(self.file, &element, format!("path data: {e}"))
                    })?;
                    use svgtypes::SimplePathSegment as S;
                    match seg {
                        S::MoveTo { x, y } => {
                            cur = p(x, y);
                            start = cur;
                            raw_cur = (x, y);
                            raw_start = raw_cur;
                        }
                        S::LineTo { x, y } => {
                            let q = p(x, y);
                            prims.push(Prim::Line(cur, q));
                            cur = q;
                            raw_cur = (x, y);
                        }
                        S::CurveTo {
                            x1,
                            y1,
                            x2,
                            y2,
                            x,
                            y,
                        } => {
                            let q = p(x, y);
                            prims.push(Prim::Cubic([cur, p(x1, y1), p(x2, y2), q]));
                            cur = q;
                            raw_cur = (x, y);
                        }
                        S::Quadratic { x1, y1, x, y } => {
                            let (c, q) = (p(x1, y1), p(x, y));
                            prims.push(Prim::Cubic([
                                cur,
                                cur + (c - cur) * (2.0 / 3.0),
                                q + (c - q) * (2.0 / 3.0),
                                q,
                            ]));
                            cur = q;
                            raw_cur = (x, y);
                        }
                        S::ClosePath => {
                            if raw_cur != raw_start {
                                prims.push(Prim::Line(cur, start));
                            }
                            cur = start;
                            raw_cur = raw_start;
                        }
                    }
                }
            }
        }
        let opacity = st.opacity * st.stroke_opacity.unwrap_or(1.0);
        let fold_angle_deg = kind.assignment().map(|a| a.sign() * 180.0 * opacity);
        for pr in prims {
            // SVG y runs down: flip it, so that the pattern is seen as drawn.
            let pr = pr.map(|x| DVec2::new(x.x, -x.y));
            if pr.start() == pr.end() && matches!(pr, Prim::Line(..)) {
                continue;
            }
            let curve = match pr {
                Prim::Line(a, b) => CreaseCurve::Segment { from: a, to: b },
                Prim::Cubic(c) => CreaseCurve::CubicBezier { points: c },
            };
            self.lines.push(DrawnLine {
                kind,
                curve,
                fold_angle_deg,
                element: element.clone(),
            });
        }
        Ok(())
    }
}

/// Reads an SVG crease pattern into a drawing (CSS px, y up).
pub fn read_svg(text: &str, file: &str) -> Result<Drawing, ExchangeError> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc =
        roxmltree::Document::parse_with_options(text, opts).map_err(|e| ExchangeError::Syntax {
            file: file.to_owned(),
            message: format!("not valid XML: {e}"),
        })?;
    let root = doc.root_element();
    if !root.has_tag_name("svg") {
        return Err(ExchangeError::Syntax {
            file: file.to_owned(),
            message: format!(
                "the root element is <{}>, not <svg>",
                root.tag_name().name()
            ),
        });
    }
    // viewBox -> viewport (px), preserveAspectRatio xMidYMid meet.
    let mut m = Affine::ID;
    if let Some(vb) = root
        .attribute("viewBox")
        .and_then(|v| svgtypes::ViewBox::from_str(v).ok())
    {
        let w = length_px(root.attribute("width")).unwrap_or(vb.w);
        let h = length_px(root.attribute("height")).unwrap_or(vb.h);
        let s = (w / vb.w).min(h / vb.h);
        let (tx, ty) = (
            (w - vb.w * s) / 2.0 - vb.x * s,
            (h - vb.h * s) / 2.0 - vb.y * s,
        );
        m = Affine([s, 0.0, 0.0, s, tx, ty]);
    }
    let mut r = Reader {
        file,
        classes: css_classes(&doc),
        lines: Vec::new(),
        shapes: 0,
    };
    let st = r.style_of(
        root,
        &Style {
            opacity: 1.0,
            ..Default::default()
        },
    );
    r.walk(root, m, &st)?;
    let mut d = Drawing {
        source: file.to_owned(),
        lines: r.lines,
        metres_per_unit: Some(METRES_PER_PX),
        ..Default::default()
    };
    if let Some(md) = doc
        .descendants()
        .find(|n| n.has_tag_name("metadata") && n.attribute("id") == Some(METADATA_ID))
    {
        let text: String = md.children().filter_map(|c| c.text()).collect();
        let pf: PatternFile = serde_json::from_str(&text).map_err(|e| {
            ExchangeError::element(file, "<metadata id=\"foldmat-cell\">", e.to_string())
        })?;
        let p = Pattern::try_from(pf)
            .map_err(|e| ExchangeError::element(file, "<metadata id=\"foldmat-cell\">", e))?;
        p.validate(&format!("{file}: <metadata id=\"foldmat-cell\">"))
            .map_err(|e| ExchangeError::InvalidCell {
                file: file.to_owned(),
                source: Box::new(e),
            })?;
        d.lattice = Some(crate::pattern::Lattice {
            a: p.lattice.a / METRES_PER_PX,
            b: p.lattice.b / METRES_PER_PX,
        });
        d.exact = Some(p);
    }
    Ok(d)
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The creases of `p` as pieces (pattern coordinates) tiled `tiles` times and clipped to the
/// tiled parallelogram, with the outline's corners.
pub(crate) fn tiled_prims(p: &Pattern, tiles: [usize; 2]) -> (Vec<(Prim, Assignment)>, [DVec2; 4]) {
    let lat = p.lattice;
    let hi = DVec2::new(tiles[0] as f64, tiles[1] as f64);
    let mut out = Vec::new();
    for c in &p.creases {
        let prims: Vec<Prim> = match &c.curve {
            CreaseCurve::Segment { from, to } => vec![Prim::Line(*from, *to)],
            CreaseCurve::CubicBezier { points } => vec![Prim::Cubic(*points)],
            CreaseCurve::Polyline { points } => {
                points.windows(2).map(|w| Prim::Line(w[0], w[1])).collect()
            }
        };
        // The lattice cells the crease reaches.
        let uv: Vec<DVec2> = prims
            .iter()
            .flat_map(|q| q.points())
            .map(|x| lat.to_lattice(x))
            .collect();
        let lo = uv
            .iter()
            .fold(DVec2::splat(f64::INFINITY), |m, x| m.min(*x));
        let up = uv
            .iter()
            .fold(DVec2::splat(f64::NEG_INFINITY), |m, x| m.max(*x));
        for j in (-up.y.ceil() as i64 - 1)..=(hi.y - lo.y.floor() + 1.0) as i64 {
            for i in (-up.x.ceil() as i64 - 1)..=(hi.x - lo.x.floor() + 1.0) as i64 {
                let s = lat.offset([i as i32, j as i32]);
                for q in &prims {
                    for piece in clip_prim(&q.map(|x| x + s), &lat, hi) {
                        out.push((piece, c.assignment));
                    }
                }
            }
        }
    }
    let corners = [
        DVec2::ZERO,
        DVec2::new(hi.x, 0.0),
        hi,
        DVec2::new(0.0, hi.y),
    ]
    .map(|c| lat.from_lattice(c));
    (out, corners)
}

/// Writes the pattern tiled `tiles[0] x tiles[1]` times as an SVG in millimetres, in a line
/// style, with the cell in a metadata element.
pub fn write_svg(p: &Pattern, tiles: [usize; 2], style: SvgStyle) -> String {
    let (pieces, corners) = tiled_prims(p, tiles);
    let mm = 1000.0;
    let lo = corners
        .iter()
        .fold(DVec2::splat(f64::INFINITY), |m, x| m.min(*x))
        * mm;
    let hi = corners
        .iter()
        .fold(DVec2::splat(f64::NEG_INFINITY), |m, x| m.max(*x))
        * mm;
    let margin = 5.0;
    let (w, h) = (hi.x - lo.x + 2.0 * margin, hi.y - lo.y + 2.0 * margin);
    // Pattern (x, y) [m] -> SVG (mm, y down).
    let tx = |q: DVec2| -> (f64, f64) { (q.x * mm - lo.x + margin, hi.y - q.y * mm + margin) };
    let pt = |q: DVec2| {
        let (x, y) = tx(q);
        format!("{x:?} {y:?}")
    };
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:?}mm" height="{h:?}mm" viewBox="0 0 {w:?} {h:?}">"#
    );
    let _ = writeln!(
        s,
        "<title>{} ({} x {} cells, foldmat)</title>",
        xml_escape(&p.name),
        tiles[0],
        tiles[1]
    );
    let json = serde_json::to_string(&PatternFile::from(p.clone())).expect("JSON");
    let _ = writeln!(
        s,
        r#"<metadata id="{METADATA_ID}">{}</metadata>"#,
        xml_escape(&json)
    );
    let (m_style, v_style, b_style) = match style {
        SvgStyle::OrigamiSimulator => (
            r##"stroke="#ff0000" stroke-opacity="1""##.to_owned(),
            r##"stroke="#0000ff" stroke-opacity="1""##.to_owned(),
            r##"stroke="#000000""##.to_owned(),
        ),
        SvgStyle::Cut => (
            r##"stroke="#ff0000" stroke-dasharray="2 0.6 0.4 0.6""##.to_owned(),
            r##"stroke="#0000ff" stroke-dasharray="1 0.6""##.to_owned(),
            r##"stroke="#000000""##.to_owned(),
        ),
    };
    for (label, asg, st) in [
        ("mountain", Assignment::Mountain, &m_style),
        ("valley", Assignment::Valley, &v_style),
    ] {
        let _ = writeln!(s, r#"<g id="{label}">"#);
        for (q, a) in &pieces {
            if *a != asg {
                continue;
            }
            let d = match q {
                Prim::Line(a, b) => format!("M {} L {}", pt(*a), pt(*b)),
                Prim::Cubic(c) => {
                    format!("M {} C {} {} {}", pt(c[0]), pt(c[1]), pt(c[2]), pt(c[3]))
                }
            };
            let _ = writeln!(s, r#"<path d="{d}" fill="none" {st} stroke-width="0.25"/>"#);
        }
        let _ = writeln!(s, "</g>");
    }
    let _ = writeln!(
        s,
        r#"<path id="outline" d="M {} L {} L {} L {} Z" fill="none" {b_style} stroke-width="0.25"/>"#,
        pt(corners[0]),
        pt(corners[1]),
        pt(corners[2]),
        pt(corners[3])
    );
    s.push_str("</svg>\n");
    s
}
