//! Typed errors of pattern loading and validation.

use std::fmt;
use std::path::PathBuf;

/// Which crease an error is about: its position in the file's `[\[crease\]]` list (0-based) and
/// its optional `id`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CreaseRef {
    /// Index in the pattern's crease list (0-based, the order of the `[\[crease\]]` tables).
    pub index: usize,
    /// The crease's `id`, when it has one.
    pub id: Option<String>,
}

impl fmt::Display for CreaseRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.id {
            Some(id) => write!(f, "crease[{}] (id \"{}\")", self.index, id),
            None => write!(f, "crease[{}]", self.index),
        }
    }
}

/// The start or the end of a crease curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CreaseEnd {
    /// The first point of the curve.
    Start,
    /// The last point of the curve.
    End,
}

impl fmt::Display for CreaseEnd {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CreaseEnd::Start => "start",
            CreaseEnd::End => "end",
        })
    }
}

/// Problems reading, writing or validating a pattern. Every variant names the file (`file`:
/// the path, or the source name given to [`super::Pattern::from_toml_str`]).
#[derive(Debug, thiserror::Error)]
pub enum PatternError {
    /// The file could not be read or written.
    #[error("{file}: {action} failed: {source}")]
    Io {
        file: String,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid TOML, or a value has the wrong type.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// A key that the format does not know (typo, or a field of another version).
    #[error("{file}:{line}:{column}: {message}")]
    UnknownKey {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// A number is NaN or infinite.
    #[error("{file}: {field} is {value}; every number must be finite")]
    NonFinite {
        file: String,
        field: String,
        value: f64,
    },
    /// The lattice vectors span no cell, or a left-handed one.
    #[error("{file}: lattice cell area a x b = {area:.3e} m^2 must be positive{hint}")]
    LatticeArea {
        file: String,
        area: f64,
        /// Extra advice ("; swap a and b" for a left-handed lattice).
        hint: String,
    },
    /// The `\[material\]` table is out of range.
    #[error("{file}: [material]: {message}")]
    Material { file: String, message: String },
    /// The `\[mesh\]` table is out of range.
    #[error("{file}: [mesh]: {message}")]
    MeshSettings { file: String, message: String },
    /// A size or coordinate lies outside the range a real sheet can have (the message states
    /// the bound).
    #[error("{file}: {field}: {message}")]
    OutOfRange {
        file: String,
        /// What is out of range, e.g. `lattice` or `crease[3] point 7`.
        field: String,
        /// The value and the bound.
        message: String,
    },
    /// A crease comes closer to the cell boundary than the mesher can resolve without a
    /// sliver triangle, without lying on it.
    #[error(
        "{file}: {crease}: passes {gap:.3e} m from the cell boundary near ({x:.6}, {y:.6}) m; a crease must lie on the boundary or at least {min_gap:.3e} m (0.1% of target_edge_length) from it: move it onto the boundary or away, or lower target_edge_length"
    )]
    NearBoundary {
        file: String,
        crease: CreaseRef,
        /// The distance from the boundary \[m\].
        gap: f64,
        /// The smallest gap accepted \[m\].
        min_gap: f64,
        /// Where, in the cell \[m\].
        x: f64,
        y: f64,
    },
    /// A crease has none or several of `segment`, `bezier`, `polyline`.
    #[error("{file}: {crease}: {message}")]
    CurveKeys {
        file: String,
        crease: CreaseRef,
        message: String,
    },
    /// A crease's `stiffness` is not a positive, finite hinge stiffness.
    #[error("{file}: {crease}: stiffness must be a positive number of N m/(m rad), got {value}")]
    CreaseStiffness {
        file: String,
        crease: CreaseRef,
        value: f64,
    },
    /// A crease curve is degenerate: zero length, coincident control points, too few points.
    #[error("{file}: {crease}: {message}")]
    DegenerateCurve {
        file: String,
        crease: CreaseRef,
        message: String,
    },
    /// A crease crosses or touches itself.
    #[error("{file}: {crease}: the curve crosses itself near ({x:.6}, {y:.6}) m")]
    SelfCrossing {
        file: String,
        crease: CreaseRef,
        x: f64,
        y: f64,
    },
    /// Two creases (or two periodic copies of one) run along each other over a positive length.
    #[error(
        "{file}: {crease} and {other} overlap along a common line near ({x:.6}, {y:.6}) m (in the cell)"
    )]
    Overlap {
        file: String,
        crease: CreaseRef,
        other: CreaseRef,
        x: f64,
        y: f64,
    },
    /// A crease end meets no other crease, and no crease continues it across the boundary.
    #[error("{file}: {crease}: {end} point ({x:.6}, {y:.6}) m {detail}")]
    DanglingEnd {
        file: String,
        crease: CreaseRef,
        end: CreaseEnd,
        /// Where the end lies, in pattern coordinates \[m\] (as written in the file).
        x: f64,
        y: f64,
        /// What is wrong there, e.g. which boundary point had no matching crease.
        detail: String,
    },
}

impl PatternError {
    /// The file (path or source name) the error is about.
    pub fn file(&self) -> &str {
        match self {
            PatternError::Io { file, .. }
            | PatternError::Syntax { file, .. }
            | PatternError::UnknownKey { file, .. }
            | PatternError::NonFinite { file, .. }
            | PatternError::LatticeArea { file, .. }
            | PatternError::Material { file, .. }
            | PatternError::MeshSettings { file, .. }
            | PatternError::OutOfRange { file, .. }
            | PatternError::NearBoundary { file, .. }
            | PatternError::CurveKeys { file, .. }
            | PatternError::CreaseStiffness { file, .. }
            | PatternError::DegenerateCurve { file, .. }
            | PatternError::SelfCrossing { file, .. }
            | PatternError::Overlap { file, .. }
            | PatternError::DanglingEnd { file, .. } => file,
        }
    }

    /// The crease the error is about, if any.
    pub fn crease(&self) -> Option<&CreaseRef> {
        match self {
            PatternError::CurveKeys { crease, .. }
            | PatternError::CreaseStiffness { crease, .. }
            | PatternError::DegenerateCurve { crease, .. }
            | PatternError::SelfCrossing { crease, .. }
            | PatternError::Overlap { crease, .. }
            | PatternError::NearBoundary { crease, .. }
            | PatternError::DanglingEnd { crease, .. } => Some(crease),
            _ => None,
        }
    }

    pub(crate) fn io(path: &std::path::Path, action: &'static str, source: std::io::Error) -> Self {
        PatternError::Io {
            file: PathBuf::from(path).display().to_string(),
            action,
            source,
        }
    }
}
