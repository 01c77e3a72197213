//! Cell state files: a folded (or flat) cell with everything needed to recompute its energy,
//! as JSON, written atomically.
//!
//! ```json
//! { "format": "foldmat-cell-state", "version": 1,
//!   "pattern": { ...the pattern, as in its TOML... } | null, "pattern_path": "patterns/pleat.toml" | null,
//!   "material": { "youngs_modulus": 3e9, "poisson_ratio": 0.3, "thickness": 1.5e-4 },
//!   "mesh": { "lattice": {"a": [x, y], "b": [x, y]}, "rest_positions": [[x, y], ...],
//!             "triangles": [[{"vertex": 0, "offset": [0, 0]}, ...], ...],
//!             "creases": [{"ends": [corner, corner], "crease": 0, "assignment": "M"}, ...] },
//!   "config": { "positions": [[x, y, z], ...], "ta": [x, y, z], "tb": [x, y, z] } }
//! ```
//! Rest data is the flat pattern (rest positions, zero rest curvature); crease rest angles of
//! the plastic reset are recomputed from the configuration.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::mesh::record::MeshRecord;
use crate::mesh::{MeshError, PeriodicMesh};
use crate::pattern::material::Material;
use crate::pattern::{Pattern, write_atomic};
use crate::shell::config::CellConfig;

/// Coordinates of a state lie within this many cell sizes of the origin.
pub const MAX_REACH_CELLS: f64 = 100.0;

/// The format tag of a state file.
pub const STATE_FORMAT: &str = "foldmat-cell-state";

/// The on-disk state.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateFile {
    /// Always [`STATE_FORMAT`].
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// The pattern the mesh was made from, embedded, if known.
    pub pattern: Option<Pattern>,
    /// Path of the pattern file, if it came from one.
    pub pattern_path: Option<String>,
    /// Sheet material.
    pub material: Material,
    /// The mesh.
    pub mesh: MeshRecord,
    /// Deformed positions and tiling vectors.
    pub config: CellConfig,
}

/// A cell state in memory: mesh, material and configuration.
#[derive(Clone, Debug)]
pub struct CellState {
    /// The pattern, if known.
    pub pattern: Option<Pattern>,
    /// Path of the pattern file, if known.
    pub pattern_path: Option<String>,
    /// Sheet material.
    pub material: Material,
    /// The periodic mesh.
    pub mesh: PeriodicMesh,
    /// The configuration.
    pub config: CellConfig,
}

/// Problems reading or writing a state file.
#[derive(Debug, thiserror::Error)]
pub enum StateError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The JSON is malformed or does not follow the schema.
    #[error("{path}: not a valid cell state: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What is wrong (with line and column).
        message: String,
    },
    /// The file is valid JSON of another format or version.
    #[error("{path}: format {format:?} version {version} is not a foldmat cell state version 1")]
    Format {
        /// The file.
        path: String,
        /// Format tag found.
        format: String,
        /// Version found.
        version: u32,
    },
    /// The mesh is inconsistent.
    #[error("{path}: mesh: {source}")]
    Mesh {
        /// The file.
        path: String,
        /// The mesh problem.
        source: MeshError,
    },
    /// The configuration does not fit the mesh or holds non-finite numbers.
    #[error("{path}: configuration: {message}")]
    Config {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

impl CellState {
    /// Serializes to the state-file JSON.
    pub fn to_json(&self) -> String {
        let file = StateFile {
            format: STATE_FORMAT.into(),
            version: 1,
            pattern: self.pattern.clone(),
            pattern_path: self.pattern_path.clone(),
            material: self.material,
            mesh: MeshRecord::from_mesh(&self.mesh),
            config: self.config.clone(),
        };
        serde_json::to_string_pretty(&file).expect("state serializes")
    }

    /// Parses and validates state-file JSON; `source` names it in messages.
    pub fn from_json(text: &str, source: &str) -> Result<Self, StateError> {
        let path = source.to_string();
        let file: StateFile = serde_json::from_str(text).map_err(|e| StateError::Parse {
            path: path.clone(),
            message: format!("{e} (line {}, column {})", e.line(), e.column()),
        })?;
        if file.format != STATE_FORMAT || file.version != 1 {
            return Err(StateError::Format {
                path,
                format: file.format,
                version: file.version,
            });
        }
        let mut mesh = file.mesh.to_mesh().map_err(|source| StateError::Mesh {
            path: path.clone(),
            source,
        })?;
        // The mesh's symmetry is not written; a symmetric mesh of a known pattern gets it back
        // (homogenization solves a symmetric cell in its symmetry blocks).
        if let Some(pattern) = &file.pattern {
            crate::mesh::symmetric::restore_symmetry(&mut mesh, pattern);
        }
        file.material
            .validate()
            .map_err(|message| StateError::Config {
                path: path.clone(),
                message,
            })?;
        let n = mesh.vertex_count();
        if file.config.positions.len() != n {
            return Err(StateError::Config {
                path,
                message: format!(
                    "{} positions for {n} mesh vertices",
                    file.config.positions.len()
                ),
            });
        }
        if !file.config.is_finite() {
            return Err(StateError::Config {
                path,
                message: "NaN or infinite coordinates".into(),
            });
        }
        // Folding moves points by about a cell, never by orders of magnitude more.
        let scale = mesh.lattice.a.length().max(mesh.lattice.b.length());
        let reach = MAX_REACH_CELLS * scale;
        let (ta, tb) = (file.config.ta, file.config.tb);
        let far = file
            .config
            .positions
            .iter()
            .chain([&ta, &tb])
            .map(|p| p.abs().max_element())
            .fold(0.0f64, f64::max);
        if far > reach {
            let x = far;
            return Err(StateError::Config {
                path,
                message: format!(
                    "a coordinate of {x:e} m lies more than {MAX_REACH_CELLS} cell sizes ({reach:e} m) from the origin"
                ),
            });
        }
        let tiling = ta.cross(tb).length();
        if !(tiling > 1e-6 * mesh.lattice.signed_area()) {
            return Err(StateError::Config {
                path,
                message: format!(
                    "the tiling vectors ta = {}, tb = {} span an area of {tiling:e} m^2, below 1e-6 of the flat cell's",
                    ta, tb
                ),
            });
        }
        let rel = file.material.thickness / scale;
        let (lo, hi) = crate::pattern::THICKNESS_TO_CELL_RANGE;
        if !(lo..=hi).contains(&rel) {
            return Err(StateError::Config {
                path,
                message: format!(
                    "thickness {:e} m is {rel:.3e} of the cell size {scale:e} m; h / L must lie in [{lo:e}, {hi}]",
                    file.material.thickness
                ),
            });
        }
        Ok(Self {
            pattern: file.pattern,
            pattern_path: file.pattern_path,
            material: file.material,
            mesh,
            config: file.config,
        })
    }

    /// Reads a state file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, StateError> {
        let p = path.as_ref();
        let text = std::fs::read_to_string(p).map_err(|source| StateError::Io {
            path: p.display().to_string(),
            source,
        })?;
        Self::from_json(&text, &p.display().to_string())
    }

    /// Writes the state atomically (temporary file in the same folder, then rename).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), StateError> {
        let p = path.as_ref();
        write_atomic(p, self.to_json().as_bytes()).map_err(|source| StateError::Io {
            path: p.display().to_string(),
            source,
        })
    }
}
