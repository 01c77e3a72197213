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

    /// The overrides for the member of this mesh family with far size `h` \[m\]: edge length
    /// `h` and the grading slope scaled by `h / h0` (`h0`, `g0`: the edge length and grading
    /// these overrides give `pattern`), so that the whole size field scales by `h / h0`,
    ///
    /// ```text
    /// s_h(x) = min(h, h / r + g0 (h / h0) d(x)) = (h / h0) s_h0(x)
    /// ```
    ///
    /// (`mesh::sizing`; the crease and crease-vertex ratios r, v are ratios already). Refining
    /// `h` alone with a fixed slope leaves the graded band near the creases, where a graded
    /// mesh's error is made, at sizes `g0 d`: such a family is not self-similar, the creases'
    /// neighbourhood refines by less than `h0 / h`, and an estimate that assumes the nominal
    /// ratio reads a slow change as a small error (the Miura-ori's K moved 0.3 % per step of a
    /// fixed-slope family while its distance to the limit was several per cent). A slope
    /// outside [`crate::pattern::GRADING_RANGE`] is clamped to it: beyond that the family
    /// stops being similar (a mesh that coarse or that fine is outside the admissible sizes
    /// anyway). On an ungraded mesh the slope is unused.
    pub fn at_edge_length(&self, pattern: &Pattern, h: f64) -> MeshOverrides {
        let h0 = self.edge_length.unwrap_or(pattern.mesh.target_edge_length);
        let g0 = self.grading.unwrap_or(pattern.mesh.grading);
        let (lo, hi) = crate::pattern::GRADING_RANGE;
        let scaled = if h0 > 0.0 && h.is_finite() && h > 0.0 {
            (g0 * h / h0).clamp(lo, hi)
        } else {
            g0
        };
        MeshOverrides {
            edge_length: Some(h),
            grading: Some(scaled),
            ..*self
        }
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

#[cfg(test)]
mod tests {
    use glam::DVec2;

    use super::*;
    use crate::mesh::sizing::SizeField;

    /// The family member at h0 / 2 has half the size field of the member at h0 everywhere
    /// (to round-off): far field, crease neighbourhood, crease vertices. Fails if only the edge
    /// length is refined (the slope then keeps the crease band at its old sizes).
    #[test]
    fn refining_a_graded_family_scales_its_whole_size_field() {
        let lattice = crate::pattern::Lattice {
            a: DVec2::new(0.02, 0.0),
            b: DVec2::new(0.0, 0.02),
        };
        let pattern = Pattern {
            name: "graded".into(),
            description: String::new(),
            lattice,
            material: Default::default(),
            creases: Vec::new(),
            mesh: crate::pattern::MeshSettings {
                target_edge_length: 4e-3,
                crease_refinement: 4.0,
                vertex_refinement: 8.0,
                grading: 0.3,
                ..Default::default()
            },
        };
        let field = |p: &Pattern| {
            let m = p.mesh;
            let segments = vec![
                [DVec2::new(0.005, 0.002), DVec2::new(0.013, 0.011)],
                [DVec2::new(0.013, 0.011), DVec2::new(0.013, 0.019)],
            ];
            SizeField::graded(
                lattice,
                m.target_edge_length,
                m.crease_refinement,
                m.grading,
                segments,
            )
            .with_vertices(vec![DVec2::new(0.013, 0.011)], m.vertex_refinement)
        };
        let overrides = MeshOverrides::default();
        let coarse = overrides.at_edge_length(&pattern, 4e-3).apply(&pattern);
        let fine = overrides.at_edge_length(&pattern, 2e-3).apply(&pattern);
        assert_eq!(coarse.mesh.grading, 0.3);
        assert!((fine.mesh.grading - 0.15).abs() < 1e-15);
        let (fc, ff) = (field(&coarse), field(&fine));
        let mut checked = 0;
        for i in 0..40 {
            for j in 0..40 {
                let x = DVec2::new(0.0005 * i as f64, 0.0005 * j as f64);
                let (sc, sf) = (fc.at(x), ff.at(x));
                assert!(
                    (sf - 0.5 * sc).abs() <= 1e-12 * sc,
                    "at {x}: {sf} vs {sc} / 2"
                );
                checked += (sc < 4e-3) as usize;
            }
        }
        // The points inside the graded band (where a fixed slope would not halve) were there.
        assert!(checked > 100, "{checked} points in the graded band");
        // An override of the grading is the family's base slope; so is an asked edge length.
        let asked = MeshOverrides {
            edge_length: Some(1e-3),
            grading: Some(0.2),
            ..MeshOverrides::default()
        };
        let g = asked.at_edge_length(&pattern, 2e-3).grading.unwrap();
        assert!((g - 0.4).abs() < 1e-15);
        // Beyond the admissible slopes the family clamps (and is no longer similar).
        let tiny = overrides.at_edge_length(&pattern, 1e-5).grading.unwrap();
        assert_eq!(tiny, crate::pattern::GRADING_RANGE.0);
    }
}
