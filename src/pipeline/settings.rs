//! [`RunSettings`]: every setting of a run, with every default in one place. Front ends (CLI
//! flags, app controls, tests, benches) only fill it; the stage functions read it.

use serde::{Deserialize, Serialize};

use crate::analysis::AnalysisSettings;
use crate::analysis::centrosymmetry::CentrosymmetrySettings;
use crate::fold::FoldSettings;
use crate::homogenize::{HomogenizeSettings, PlasticReset};
use crate::pattern::Pattern;
use crate::pipeline::estimate::AccuracySettings;

/// Overrides of a pattern's own mesh settings (`[mesh]` in its file). They are applied to a
/// copy of the pattern when meshing, never written into the user's pattern.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MeshOverrides {
    /// Target edge length \[m\] instead of the pattern's `target_edge_length`.
    pub edge_length: Option<f64>,
    /// Minimum triangle angle \[deg\] instead of the pattern's `min_angle_deg`.
    pub min_angle_deg: Option<f64>,
    /// Crease grading ratio instead of the pattern's `crease_refinement` (1 = uniform).
    pub crease_refinement: Option<f64>,
    /// Growth of the graded size per distance instead of the pattern's `grading`.
    pub grading: Option<f64>,
    /// Crease-vertex refinement instead of the pattern's `vertex_refinement`.
    pub vertex_refinement: Option<f64>,
    /// Vertex budget of meshing and of every factorization (patterns and cell states alike);
    /// `None`: [`crate::mesh::DEFAULT_MAX_VERTICES`].
    pub max_vertices: Option<usize>,
    /// Mesh with the Delaunay mesher of the whole cell even when the pattern has a symmetry
    /// (by default a pattern with a symmetry is meshed symmetrically:
    /// [`crate::mesh::symmetric`]).
    pub no_symmetric_mesh: bool,
}

impl MeshOverrides {
    /// The pattern with the overrides applied (validated when it is meshed).
    pub fn apply(&self, pattern: &Pattern) -> Pattern {
        let mut p = pattern.clone();
        if let Some(l) = self.edge_length {
            p.mesh.target_edge_length = l;
        }
        if let Some(a) = self.min_angle_deg {
            p.mesh.min_angle_deg = a;
        }
        if let Some(r) = self.crease_refinement {
            p.mesh.crease_refinement = r;
        }
        if let Some(g) = self.grading {
            p.mesh.grading = g;
        }
        if let Some(v) = self.vertex_refinement {
            p.mesh.vertex_refinement = v;
        }
        p
    }

    /// The vertex budget: `max_vertices` or the default.
    pub fn vertex_budget(&self) -> usize {
        self.max_vertices
            .unwrap_or(crate::mesh::DEFAULT_MAX_VERTICES)
    }

    /// Whether the pattern's mesh settings are left as they are (no edge length or minimum
    /// angle override; the vertex budget applies to cell states too).
    pub fn is_empty(&self) -> bool {
        self.edge_length.is_none()
            && self.min_angle_deg.is_none()
            && self.crease_refinement.is_none()
            && self.grading.is_none()
            && self.vertex_refinement.is_none()
    }
}

/// Every setting of a pipeline run: mesh overrides, fold, homogenization, analysis.
/// `RunSettings::default()` is the one set of defaults every front end starts from.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunSettings {
    /// Mesh-size overrides of the pattern's `[mesh]` settings.
    pub mesh: MeshOverrides,
    /// Folding: method, magnitude, steps, step scale, mode, solver settings.
    pub fold: FoldSettings,
    /// Homogenization: plastic reset, crease model, relaxation.
    pub homogenize: HomogenizeSettings,
    /// Polar profiles, symmetry and coupling tolerances.
    pub analysis: AnalysisSettings,
    /// The centrosymmetry test.
    pub centrosymmetry: CentrosymmetrySettings,
    /// K's error estimate and the refinement to a tolerance.
    pub accuracy: AccuracySettings,
    /// Finite sheets (`foldmat sheet`): load increments, regions, plate size, Newton.
    pub sheet: crate::sheet::SheetSettings,
}

impl RunSettings {
    /// The defaults with another plastic reset.
    pub fn with_reset(reset: PlasticReset) -> Self {
        let mut s = Self::default();
        s.homogenize.reset = reset;
        s
    }
}
