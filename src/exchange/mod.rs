//! Exchange with other origami tools: FOLD and SVG crease files in, unit-cell detection, and
//! FOLD / SVG / STL files out.
//!
//! Files of other tools hold a *finite* tessellation (several cells, clipped by an outline). An
//! import reads such a file into a [`Drawing`] (lines with their kind: mountain, valley,
//! boundary, flat, undriven, in file units), finds the two shortest independent translations
//! that map the creases onto themselves ([`cell::find_cell`]), cuts one cell and writes it as
//! a [`Pattern`] in metres. A file that foldmat wrote carries the cell itself (FOLD custom keys
//! `foldmat:lattice` and `foldmat:pattern`, an SVG `<metadata>` element), which reads back
//! exactly.
//!
//! The module sits beside [`crate::mesh`] in the import order (it uses only `pattern` and
//! `mesh`); folded states come in as plain tiled meshes, so it needs no later stage.

pub mod cell;
pub mod compare;
mod error;
mod finer;
pub mod fold;
pub mod gltf;
pub mod stl;
pub mod svg;

use std::path::Path;

use glam::DVec2;

pub use error::ExchangeError;

use crate::pattern::{Assignment, CreaseCurve, Lattice, Pattern};

/// What a line of a crease file is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LineKind {
    /// A mountain crease (FOLD `M`, SVG red).
    Mountain,
    /// A valley crease (FOLD `V`, SVG blue).
    Valley,
    /// The outline of the sheet or of a hole (FOLD `B`, SVG black).
    Boundary,
    /// A flat line that stays unfolded (FOLD `F`, SVG yellow): dropped, facets bend anyway.
    Flat,
    /// An unassigned or undriven crease (FOLD `U`, SVG magenta): dropped (foldmat folds only M/V).
    Undriven,
    /// A cut (FOLD `C`, SVG green): refused, foldmat's sheet has no cuts.
    Cut,
    /// A join line (FOLD `J`, a triangulation edge): dropped.
    Join,
}

impl LineKind {
    /// The mountain / valley assignment, for creases.
    pub fn assignment(self) -> Option<Assignment> {
        match self {
            LineKind::Mountain => Some(Assignment::Mountain),
            LineKind::Valley => Some(Assignment::Valley),
            _ => None,
        }
    }

    /// The kind of a crease of this assignment.
    pub fn of(a: Assignment) -> Self {
        match a {
            Assignment::Mountain => LineKind::Mountain,
            Assignment::Valley => LineKind::Valley,
        }
    }
}

/// One drawn line of a crease file, in file units.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawnLine {
    /// What the line is.
    pub kind: LineKind,
    /// Its geometry (file units; y as in the file).
    pub curve: CreaseCurve,
    /// The target fold angle the file gives (degrees, positive valley), kept as metadata.
    pub fold_angle_deg: Option<f64>,
    /// The element it came from, e.g. `edges_vertices[12]` or `path[3] (id "path3754")`.
    pub element: String,
}

/// The contents of a crease file: a finite set of lines, in file units.
#[derive(Clone, Debug, Default)]
pub struct Drawing {
    /// The file (path or source name) for messages.
    pub source: String,
    /// Every line read, of every kind.
    pub lines: Vec<DrawnLine>,
    /// Metres per file unit, when the file says (FOLD `frame_unit`; SVG user units are CSS px).
    pub metres_per_unit: Option<f64>,
    /// A lattice the file declares (FOLD `foldmat:lattice`, SVG metadata), in file units.
    pub lattice: Option<Lattice>,
    /// The exact cell foldmat wrote into the file (FOLD `foldmat:pattern`, SVG metadata), in
    /// metres.
    pub exact: Option<Pattern>,
}

impl Drawing {
    /// Number of lines of a kind.
    pub fn count(&self, kind: LineKind) -> usize {
        self.lines.iter().filter(|l| l.kind == kind).count()
    }
}

/// How file units become metres.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Units {
    /// What the file says (FOLD `frame_unit`, SVG CSS px at 96 per inch); a unitless FOLD file
    /// is scaled so that the longer lattice vector of its cell is 2 cm.
    #[default]
    Auto,
    /// Metres per file unit.
    MetresPerUnit(f64),
}

impl Units {
    /// Parses `auto`, `m`, `cm`, `mm`, `in`, `pt`, `px` (CSS, 96 per inch) or `px:SCALE`
    /// (one file unit is SCALE millimetres).
    pub fn parse(s: &str) -> Result<Self, ExchangeError> {
        let bad = |m: String| ExchangeError::Option {
            option: "--units".into(),
            message: m,
        };
        let mm = 1e-3;
        Ok(match s {
            "auto" => Units::Auto,
            "m" => Units::MetresPerUnit(1.0),
            "cm" => Units::MetresPerUnit(1e-2),
            "mm" => Units::MetresPerUnit(mm),
            "in" => Units::MetresPerUnit(0.0254),
            "pt" => Units::MetresPerUnit(0.0254 / 72.0),
            "px" => Units::MetresPerUnit(0.0254 / 96.0),
            _ => {
                let Some(scale) = s.strip_prefix("px:") else {
                    return Err(bad(format!(
                        "{s:?}: expected auto, m, cm, mm, in, pt, px or px:SCALE (SCALE millimetres per file unit)"
                    )));
                };
                let v: f64 = scale.parse().map_err(|_| {
                    bad(format!("{scale:?} is not a number (millimetres per unit)"))
                })?;
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(format!("the scale must be a positive number, got {v}")));
                }
                Units::MetresPerUnit(v * mm)
            }
        })
    }
}

/// Options of an import.
#[derive(Clone, Debug)]
pub struct ImportOptions {
    /// The lattice, in file units, instead of detecting it (`--lattice ax,ay,bx,by`).
    pub lattice: Option<Lattice>,
    /// How file units become metres.
    pub units: Units,
    /// Matching tolerance, relative to the size of the drawing.
    pub tolerance: f64,
    /// Raise the tolerance to the drawing's own precision when its cells match only to more
    /// than half of it (see [`import_drawing`]); off when the tolerance was asked for.
    pub adapt_tolerance: bool,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            lattice: None,
            units: Units::Auto,
            tolerance: cell::DEFAULT_TOLERANCE,
            adapt_tolerance: true,
        }
    }
}

/// The largest relative tolerance [`ImportOptions::adapt_tolerance`] raises to.
pub const MAX_ADAPTED_TOLERANCE: f64 = 2e-3;

/// Parses `ax,ay,bx,by` into a lattice.
pub fn parse_lattice(s: &str) -> Result<Lattice, ExchangeError> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| ExchangeError::Option {
            option: "--lattice".into(),
            message: format!("{s:?}: expected four numbers ax,ay,bx,by"),
        })?;
    if v.len() != 4 || v.iter().any(|x| !x.is_finite()) {
        return Err(ExchangeError::Option {
            option: "--lattice".into(),
            message: format!("{s:?}: expected four finite numbers ax,ay,bx,by"),
        });
    }
    Ok(Lattice {
        a: DVec2::new(v[0], v[1]),
        b: DVec2::new(v[2], v[3]),
    })
}

/// The result of an import: the cell and how it was found.
#[derive(Clone, Debug)]
pub struct Imported {
    /// The cell, in metres, validated.
    pub pattern: Pattern,
    /// How it was found.
    pub report: ImportReport,
}

/// What an import found.
#[derive(Clone, Debug)]
pub struct ImportReport {
    /// Mountain and valley lines read.
    pub creases_read: usize,
    /// Lines dropped, by kind (flat, undriven, join), and boundary lines used as the outline.
    pub dropped: Vec<(LineKind, usize)>,
    /// Metres per file unit used.
    pub metres_per_unit: f64,
    /// Where the scale came from.
    pub units_source: String,
    /// How the lattice was obtained: "detected" (among the creases), "the outline" (either
    /// vector, when the drawing holds one period), "given", "from the file (foldmat)".
    pub lattice_source: String,
    /// The cell's lattice \[m\].
    pub lattice: Lattice,
    /// Where the cell's corner lies in the file (file units, y up: SVG y negated); the
    /// pattern's point (0, 0).
    pub origin: DVec2,
    /// Largest distance between a crease point and the translated crease set \[m\].
    pub residual: f64,
    /// `residual` over the cell size.
    pub relative_residual: f64,
    /// Crease points compared to find the residual.
    pub points_compared: usize,
    /// Compared points whose translate met no crease (edges of the drawing that leave
    /// creases out; 0 for a complete tessellation).
    pub points_missed: usize,
    /// The fold angles the file gave to the cell's creases, as (assignment, degrees, count).
    pub fold_angles: Vec<(Assignment, f64, usize)>,
    /// The matching tolerance used, relative to the drawing's size.
    pub tolerance: f64,
    /// The tolerance asked for, when the drawing's precision raised it.
    pub tolerance_raised_from: Option<f64>,
}

/// Reads an SVG or FOLD file (by extension) into a drawing.
pub fn read_drawing(path: &Path) -> Result<Drawing, ExchangeError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let text = std::fs::read_to_string(path).map_err(|e| ExchangeError::io(path, "reading", e))?;
    let name = path.display().to_string();
    match ext.as_str() {
        "fold" | "json" => fold::read_fold(&text, &name),
        "svg" => svg::read_svg(&text, &name),
        _ => Err(ExchangeError::Option {
            option: "FILE".into(),
            message: format!("{name}: expected a .svg or .fold file"),
        }),
    }
}

/// Reads a crease file and finds its unit cell.
pub fn import_file(path: &Path, options: &ImportOptions) -> Result<Imported, ExchangeError> {
    let d = read_drawing(path)?;
    import_drawing(&d, options)
}

/// Finds the unit cell of a drawing and writes it as a pattern in metres.
pub fn import_drawing(d: &Drawing, options: &ImportOptions) -> Result<Imported, ExchangeError> {
    let creases_read = d.count(LineKind::Mountain) + d.count(LineKind::Valley);
    let dropped: Vec<(LineKind, usize)> = [
        LineKind::Boundary,
        LineKind::Flat,
        LineKind::Undriven,
        LineKind::Join,
    ]
    .into_iter()
    .map(|k| (k, d.count(k)))
    .filter(|(_, n)| *n > 0)
    .collect();
    if let Some(i) = d.lines.iter().position(|l| l.kind == LineKind::Cut) {
        return Err(ExchangeError::Unsupported {
            file: d.source.clone(),
            element: d.lines[i].element.clone(),
            message: "a cut (FOLD C, SVG green): foldmat's sheet has no cuts or slits".into(),
        });
    }
    if let (Some(p), None) = (&d.exact, &options.lattice) {
        return Ok(Imported {
            pattern: p.clone(),
            report: ImportReport {
                creases_read,
                dropped,
                metres_per_unit: d.metres_per_unit.unwrap_or(1.0),
                units_source: "the file (foldmat)".into(),
                lattice_source: "from the file (foldmat's own cell, exact)".into(),
                lattice: p.lattice,
                origin: DVec2::ZERO,
                residual: 0.0,
                relative_residual: 0.0,
                points_compared: 0,
                points_missed: 0,
                fold_angles: Vec::new(),
                tolerance: options.tolerance,
                tolerance_raised_from: None,
            },
        });
    }
    if creases_read == 0 {
        let detail = if d.lines.is_empty() {
            "nothing drawn".to_owned()
        } else {
            dropped
                .iter()
                .map(|(k, n)| format!("{n} {k:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        return Err(ExchangeError::NoCreases {
            file: d.source.clone(),
            detail,
        });
    }
    let given = options.lattice.or(d.lattice);
    let mut found = cell::find_cell(d, given, options.tolerance)?;
    let mut tolerance = options.tolerance;
    let mut tolerance_raised_from = None;
    // A drawing whose cells match each other only to more than half the tolerance was drawn
    // less precisely than that (hand-placed lines, rounded coordinates): its near-misses
    // inside a cell (lines meant to meet that stop short) are then of that size too, and
    // weld only at a tolerance of twice the match residual.
    if options.adapt_tolerance && found.residual > 0.5 * found.tolerance {
        let raised = tolerance * 2.0 * found.residual / found.tolerance;
        if raised <= MAX_ADAPTED_TOLERANCE
            && let Ok(again) = cell::find_cell(d, given, raised)
        {
            found = again;
            tolerance_raised_from = Some(tolerance);
            tolerance = raised;
        }
    }
    let (metres_per_unit, units_source) = match (options.units, d.metres_per_unit) {
        (Units::MetresPerUnit(s), _) => (s, "--units".to_owned()),
        (Units::Auto, Some(s)) => (s, "the file".to_owned()),
        (Units::Auto, None) => {
            let size = found.lattice.a.length().max(found.lattice.b.length());
            (
                0.02 / size,
                "none in the file: scaled to a 2 cm cell (give --units)".to_owned(),
            )
        }
    };
    let pattern = found.to_pattern(d, metres_per_unit)?;
    let lattice_source = if options.lattice.is_some() {
        "given (--lattice)"
    } else if d.lattice.is_some() {
        "from the file (foldmat:lattice)"
    } else {
        match found.from_outline {
            [false, false] => "detected",
            [true, true] => {
                "the outline: no translation among the creases, and its opposite sides' crease ends match; the drawing is one cell"
            }
            [true, false] => {
                "detected: b among the creases, a from the outline, along which the drawing holds one period"
            }
            [false, true] => {
                "detected: a among the creases, b from the outline, along which the drawing holds one period"
            }
        }
    }
    .to_owned();
    let scale = pattern.cell_scale();
    Ok(Imported {
        report: ImportReport {
            creases_read,
            dropped,
            metres_per_unit,
            units_source,
            lattice_source,
            lattice: pattern.lattice,
            origin: found.origin,
            residual: found.residual * metres_per_unit,
            relative_residual: found.residual * metres_per_unit / scale,
            points_compared: found.points_compared,
            points_missed: found.points_missed,
            fold_angles: found.fold_angles.clone(),
            tolerance,
            tolerance_raised_from,
        },
        pattern,
    })
}
