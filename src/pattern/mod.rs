//! Crease patterns: lattice, material, creases with M/V, mesh settings, and the TOML file format.
//!
//! A [`Pattern`] is a unit cell (the parallelogram spanned by the lattice vectors `a`, `b`,
//! DESIGN §2) with creases drawn in pattern coordinates \[m\]. Creases may leave the cell; the
//! mesher wraps them in. The file format is described in [`mod@file`]; [`Pattern::validate`] lists
//! what a valid pattern satisfies.

mod assignment;
mod atomic;
mod error;
pub mod file;
pub mod geometry;
pub mod lattice;
pub mod material;
pub mod symmetry;
mod validate;

use std::path::Path;

use glam::DVec2;
use serde::{Deserialize, Serialize};

pub use error::{CreaseEnd, CreaseRef, PatternError};
pub(crate) use validate::collinear_overlap as validate_overlap;
pub use validate::{
    CELL_SIZE_RANGE, MAX_CELLS_AWAY, MAX_CREASES, MAX_POLYLINE_POINTS, MAX_TOTAL_POINTS,
    MAX_WRAPPED_PIECES, MIN_BOUNDARY_GAP_TO_EDGE, MIN_EDGE_TO_CELL, REL_TOL,
    THICKNESS_TO_CELL_RANGE,
};

pub use assignment::Assignment;
pub use atomic::{AtomicSet, remove_stale_temporaries, write_atomic};
pub use lattice::Lattice;
pub use material::Material;

/// The geometry of one crease, in pattern coordinates \[m\].
#[derive(Clone, Debug, PartialEq)]
pub enum CreaseCurve {
    /// A straight segment.
    Segment {
        /// Start point \[m\].
        from: DVec2,
        /// End point \[m\].
        to: DVec2,
    },
    /// A cubic Bezier curve with control points p0..p3 (it runs from p0 to p3).
    CubicBezier {
        /// Control points \[m\].
        points: [DVec2; 4],
    },
    /// A polyline through two or more points.
    Polyline {
        /// Vertices \[m\], in order.
        points: Vec<DVec2>,
    },
}

impl CreaseCurve {
    /// First point of the curve \[m\].
    pub fn start(&self) -> DVec2 {
        match self {
            CreaseCurve::Segment { from, .. } => *from,
            CreaseCurve::CubicBezier { points } => points[0],
            CreaseCurve::Polyline { points } => points[0],
        }
    }

    /// Last point of the curve \[m\].
    pub fn end(&self) -> DVec2 {
        match self {
            CreaseCurve::Segment { to, .. } => *to,
            CreaseCurve::CubicBezier { points } => points[3],
            CreaseCurve::Polyline { points } => *points.last().unwrap(),
        }
    }

    /// Arc length \[m\].
    pub fn length(&self) -> f64 {
        geometry::curve_length(self)
    }
}

/// One crease: an optional label, mountain or valley, and its curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Crease {
    /// Optional label (`id` in the file), used in messages and exports.
    pub id: Option<String>,
    /// Mountain or valley.
    pub assignment: Assignment,
    /// The curve, in pattern coordinates \[m\].
    pub curve: CreaseCurve,
    /// This crease's hinge stiffness per unit length kappa \[N m / (m rad)\] (`stiffness` in
    /// the file), overriding the material's (`None`: the material's).
    pub stiffness: Option<f64>,
}

/// Default growth of a graded mesh's target size per unit distance from a crease
/// (see `mesh::sizing`).
pub const DEFAULT_GRADING: f64 = 0.3;
/// Largest accepted `crease_refinement` and `vertex_refinement`.
pub const MAX_CREASE_REFINEMENT: f64 = 64.0;
/// Accepted range of `grading`.
pub const GRADING_RANGE: (f64, f64) = (0.02, 2.0);

/// Settings of the periodic mesher.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSettings {
    /// Target edge length \[m\]: boundary and creases are sampled at this spacing and triangles
    /// refined to about this size.
    pub target_edge_length: f64,
    /// Minimum triangle angle \[deg\] the refinement aims for (at most about 33).
    pub min_angle_deg: f64,
    /// Crease grading: triangles at a crease are this many times smaller than
    /// `target_edge_length` (1 = a uniform mesh). The target size grows away from the creases
    /// as `h(d) = min(h, h / crease_refinement + grading * d)`, `d` the distance to the nearest
    /// crease; see `mesh::sizing`. A ratio, not a length, so that refining the mesh
    /// (a smaller `target_edge_length`) refines the whole graded family alike.
    #[serde(default = "default_crease_refinement")]
    pub crease_refinement: f64,
    /// Growth of the target size per unit distance from a crease (the slope of `h(d)`).
    #[serde(default = "default_grading")]
    pub grading: f64,
    /// Further refinement at crease vertices (junctions and crease ends): triangles there this
    /// many times smaller than at the creases, growing away with the same `grading`
    /// (1 = none; only on a graded mesh).
    #[serde(default = "default_crease_refinement")]
    pub vertex_refinement: f64,
}

fn default_crease_refinement() -> f64 {
    1.0
}

fn default_grading() -> f64 {
    DEFAULT_GRADING
}

impl MeshSettings {
    /// Whether the mesh is graded towards the creases.
    pub fn is_graded(&self) -> bool {
        self.crease_refinement > 1.0
    }
}

impl Default for MeshSettings {
    fn default() -> Self {
        Self {
            target_edge_length: 1e-3,
            min_angle_deg: 25.0,
            crease_refinement: default_crease_refinement(),
            grading: default_grading(),
            vertex_refinement: default_crease_refinement(),
        }
    }
}

/// A periodic crease pattern.
///
/// Serde goes through the file structs of [`mod@file`] (the TOML schema); deserializing with serde
/// does not validate: call [`Pattern::validate`], or use [`Pattern::from_toml_str`] /
/// [`Pattern::load`], which do.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "file::PatternFile", into = "file::PatternFile")]
pub struct Pattern {
    /// Short name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Lattice vectors of the unit cell \[m\].
    pub lattice: Lattice,
    /// Sheet material.
    pub material: Material,
    /// Creases, in pattern coordinates \[m\].
    pub creases: Vec<Crease>,
    /// Mesher settings.
    pub mesh: MeshSettings,
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

impl Pattern {
    /// Parses and validates a pattern from TOML text; `source_name` (a path or e.g.
    /// `"<editor>"`) is used in error messages.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, PatternError> {
        let f: file::PatternFile = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((0, 0), |s| line_col(text, s.start));
            let message = e.message().trim().to_owned();
            if message.starts_with("unknown field") {
                PatternError::UnknownKey {
                    file: source_name.to_owned(),
                    line,
                    column,
                    message,
                }
            } else {
                PatternError::Syntax {
                    file: source_name.to_owned(),
                    line,
                    column,
                    message,
                }
            }
        })?;
        let mut creases = Vec::with_capacity(f.creases.len());
        for (i, c) in f.creases.iter().enumerate() {
            creases.push(c.to_crease().map_err(|message| PatternError::CurveKeys {
                file: source_name.to_owned(),
                crease: CreaseRef {
                    index: i,
                    id: c.id.clone(),
                },
                message,
            })?);
        }
        let p = Pattern {
            name: f.name,
            description: f.description,
            lattice: Lattice {
                a: DVec2::from(f.lattice.a),
                b: DVec2::from(f.lattice.b),
            },
            material: f.material,
            mesh: f.mesh,
            creases,
        };
        p.validate(source_name)?;
        Ok(p)
    }

    /// Reads and validates a pattern file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, PatternError> {
        let path = path.as_ref();
        let text =
            std::fs::read_to_string(path).map_err(|e| PatternError::io(path, "reading", e))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The pattern as commented TOML (reads back equal with [`Pattern::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        file::write_toml(self)
    }

    /// Validates and writes the pattern atomically: a temporary file in the same directory,
    /// then a rename over `path`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), PatternError> {
        let path = path.as_ref();
        self.validate(&path.display().to_string())?;
        write_atomic(path, self.to_toml_string().as_bytes())
            .map_err(|e| PatternError::io(path, "writing", e))
    }

    /// Total arc length of all creases \[m\].
    pub fn total_crease_length(&self) -> f64 {
        self.creases.iter().map(|c| c.curve.length()).sum()
    }

    /// A reference to crease `index`, for messages.
    pub fn crease_ref(&self, index: usize) -> CreaseRef {
        CreaseRef {
            index,
            id: self.creases[index].id.clone(),
        }
    }
}

#[cfg(test)]
mod tests;
