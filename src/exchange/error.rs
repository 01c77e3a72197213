//! Typed errors of importing and exporting crease files.

use crate::pattern::PatternError;

/// Problems reading or writing SVG and FOLD files and finding a unit cell. Every variant names
/// the file (`file`: its path or the source name given to the reader).
#[derive(Debug, thiserror::Error)]
pub enum ExchangeError {
    /// The file could not be read or written.
    #[error("{file}: {action} failed: {source}")]
    Io {
        /// The file.
        file: String,
        /// "reading" or "writing".
        action: &'static str,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not well-formed for its format (JSON of a FOLD file, XML of an SVG).
    #[error("{file}: {message}")]
    Syntax {
        /// The file.
        file: String,
        /// What the parser said.
        message: String,
    },
    /// A field or element is missing or has the wrong shape (named by `element`, e.g.
    /// `edges_vertices[12]` or `path[3]`).
    #[error("{file}: {element}: {message}")]
    Element {
        /// The file.
        file: String,
        /// The element: a FOLD field with its index, or an SVG element with its index.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// An SVG stroke colour that is none of the convention's colours.
    #[error(
        "{file}: {element}: stroke colour {colour} is not one of the convention's (red #ff0000 mountain, blue #0000ff valley, black boundary, yellow #ffff00 flat, magenta #ff00ff undriven, green #00ff00 cut, gray #808080 flat)"
    )]
    UnknownColour {
        /// The file.
        file: String,
        /// The SVG element (its index among the drawn elements and its id).
        element: String,
        /// The colour, as #rrggbb.
        colour: String,
    },
    /// The file's geometry is folded (not planar) and it has no crease-pattern frame.
    #[error(
        "{file}: {frame}: the vertices are not in one plane (largest distance {distance:.3e} of a size {size:.3e}): a folded form, not a crease pattern; export the crease pattern frame from the source tool"
    )]
    NotFlat {
        /// The file.
        file: String,
        /// Which frame was read (`frame 0` is the file's top level).
        frame: String,
        /// Largest distance of a vertex from the best plane.
        distance: f64,
        /// Size of the vertex set.
        size: f64,
    },
    /// The file holds no mountain or valley creases.
    #[error("{file}: no mountain or valley creases ({detail})")]
    NoCreases {
        /// The file.
        file: String,
        /// What was found instead.
        detail: String,
    },
    /// An edge kind foldmat cannot model (a cut).
    #[error("{file}: {element}: {message}")]
    Unsupported {
        /// The file.
        file: String,
        /// The element.
        element: String,
        /// What foldmat cannot do with it.
        message: String,
    },
    /// A crease end that meets no other crease and no boundary: an open path that ends nowhere.
    #[error(
        "{file}: {element}: its end ({x:.6}, {y:.6}) (file units) meets no other crease and not the outline: an open path that ends nowhere"
    )]
    DanglingEnd {
        /// The file.
        file: String,
        /// The element the end belongs to.
        element: String,
        /// Where, in file coordinates.
        x: f64,
        /// Where, in file coordinates.
        y: f64,
    },
    /// No two independent translations map the crease set onto itself.
    #[error(
        "{file}: no translational symmetry found: {detail}; give the lattice with --lattice ax,ay,bx,by"
    )]
    NoSymmetry {
        /// The file.
        file: String,
        /// What was found (e.g. one translation only, and the best rejected candidate).
        detail: String,
    },
    /// A given lattice does not map the crease set onto itself.
    #[error("{file}: the lattice {lattice} does not map the creases onto themselves: {detail}")]
    LatticeMismatch {
        /// The file.
        file: String,
        /// The lattice, as written by the user.
        lattice: String,
        /// Where it fails.
        detail: String,
    },
    /// The cut cell does not match across its boundary: a crease crossing one side has no
    /// partner at the translated point on the opposite side.
    #[error("{file}: the cut cell does not match across its boundary: {detail}")]
    BoundaryMismatch {
        /// The file.
        file: String,
        /// The crossing without a partner.
        detail: String,
    },
    /// The cell found is not a valid foldmat pattern.
    #[error("{file}: the cell found is not a valid pattern: {source}")]
    InvalidCell {
        /// The file.
        file: String,
        /// What validation said.
        #[source]
        source: Box<PatternError>,
    },
    /// An option is out of range (units, tiles, tolerance).
    #[error("{option}: {message}")]
    Option {
        /// The option.
        option: String,
        /// What is wrong.
        message: String,
    },
}

impl ExchangeError {
    pub(crate) fn io(path: &std::path::Path, action: &'static str, source: std::io::Error) -> Self {
        ExchangeError::Io {
            file: path.display().to_string(),
            action,
            source,
        }
    }

    pub(crate) fn element(
        file: &str,
        element: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        ExchangeError::Element {
            file: file.to_owned(),
            element: element.into(),
            message: message.into(),
        }
    }
}
