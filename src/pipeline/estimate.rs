//! How accurate a K is: an a-posteriori estimate of its discretization error from one coarser
//! solve, and quality levels that refine the mesh until the estimate meets a target.
//!
//! Estimate (Richardson's error estimator): with K_h on the run's mesh and K_rh on a mesh of
//! edge length r h (r = sqrt 2: about half the vertices, so the estimate costs about half a
//! run more), and a convergence order p,
//!
//! ```text
//! K_h - K*  ~  (K_rh - K_h) / (r^p - 1)
//! ```
//!
//! measured per block as in [`super::convergence::BlockErrors`]. The ratio r is the mesh's
//! effective one ([`Resolution`]), not the ratio of target edge lengths: on a uniform mesh
//! sqrt(V_h / V_rh) from the two vertex counts (h ~ V^(-1/2) on a 2-D cell; on coarse meshes
//! the crease sampling keeps vertices that the target does not remove, and an estimate with
//! the nominal ratio would call two nearly equal meshes converged); on a crease-graded mesh,
//! whose error is set by the sizes at the creases and crease vertices, the ratio of crease
//! edge counts (h_c ~ 1 / crease edges). The order is not measured per
//! run (that would take a third mesh): [`AccuracySettings::assumed_order`] is a lower bound of
//! the orders that `foldmat converge` measures, which makes the estimate err on the safe (high)
//! side when the real order is higher. It is only as good as the mesh pair is asymptotic: when
//! the coarse mesh cannot resolve the fold (a different folded branch), the estimate is large
//! and says so.

use serde::{Deserialize, Serialize};

use super::convergence::{BlockErrors, Timing, timed};
use super::{PipelineError, RunSettings, fold, homogenize, mesh};
use crate::PlateStiffness;
use crate::pattern::Pattern;
use crate::shell::config::CellConfig;

/// Named accuracy targets (relative error of K, max over the blocks A, B, D).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Quality {
    /// 10 %: what an interactive scene needs.
    Preview,
    /// 3 %.
    Standard,
    /// 1 %.
    Fine,
}

impl Quality {
    /// The target relative error of K.
    pub fn tolerance(self) -> f64 {
        match self {
            Quality::Preview => 0.10,
            Quality::Standard => 0.03,
            Quality::Fine => 0.01,
        }
    }
}

/// How a run says how accurate it is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AccuracySettings {
    /// Estimate K's error from one coarser solve (about half a run more).
    pub estimate: bool,
    /// Refine the mesh until the estimate is at most this (relative error of K); `None`: the
    /// pattern's mesh (or the override) as it is.
    pub tolerance: Option<f64>,
    /// Ratio of edge lengths between the run's mesh and the coarser one, and between levels
    /// when refining.
    pub refinement: f64,
    /// Convergence order p assumed by the estimate (a lower bound of the measured orders).
    pub assumed_order: f64,
    /// Most refinements when refining to a tolerance.
    pub max_refinements: usize,
}

impl Default for AccuracySettings {
    fn default() -> Self {
        Self {
            estimate: true,
            tolerance: None,
            refinement: std::f64::consts::SQRT_2,
            assumed_order: 1.0,
            max_refinements: 6,
        }
    }
}

/// How finely a mesh resolves what controls K's error, for the effective refinement ratio.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Resolution {
    /// Mesh vertices.
    pub vertices: usize,
    /// Crease edges.
    pub crease_edges: usize,
    /// Whether the mesh is graded towards the creases.
    pub graded: bool,
}

impl Resolution {
    /// The resolution of a mesh of quality `q`, graded or not.
    pub fn of(q: &crate::mesh::MeshQuality, graded: bool) -> Self {
        Self {
            vertices: q.vertices,
            crease_edges: q.crease_edges,
            graded,
        }
    }

    /// A linear measure (~ 1 / h): the crease edge count on a graded mesh with creases,
    /// sqrt(vertices) otherwise.
    pub fn linear(&self) -> f64 {
        if self.graded && self.crease_edges > 0 {
            self.crease_edges as f64
        } else {
            (self.vertices as f64).sqrt()
        }
    }
}

/// An estimate of the discretization error of one K.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorEstimate {
    /// Estimated relative error per block (see [`BlockErrors`]).
    pub relative: BlockErrors,
    /// Edge length of the mesh K was computed on \[m\].
    pub edge_length: f64,
    /// Edge length of the coarser mesh \[m\].
    pub coarse_edge_length: f64,
    /// Its vertices.
    pub coarse_vertices: usize,
    /// The order assumed.
    pub assumed_order: f64,
    /// The effective refinement ratio the estimate used ([`effective_refinement`]).
    pub effective_refinement: f64,
    /// What the coarse solve cost.
    pub coarse_time: Timing,
}

impl ErrorEstimate {
    /// Significant digits of K that the estimate leaves meaningful (at least 1, at most 6).
    pub fn significant_digits(&self) -> usize {
        significant_digits(self.relative.k)
    }
}

/// Significant digits a relative error leaves meaningful: 1 + floor(-log10(err)), in 1..=6.
pub fn significant_digits(relative_error: f64) -> usize {
    if !(relative_error > 0.0) {
        return 6;
    }
    (1.0 - relative_error.log10()).floor().clamp(1.0, 6.0) as usize
}

/// Estimated error of `fine` from `coarse`, a mesh `r` times coarser, with order `p`.
pub fn estimate_from(
    fine: &PlateStiffness,
    coarse: &PlateStiffness,
    r: f64,
    p: f64,
) -> BlockErrors {
    BlockErrors::between(coarse, fine).scaled(1.0 / (r.powf(p) - 1.0))
}

/// The effective refinement ratio between two meshes ([`Resolution::linear`] of the fine one
/// over the coarse one's), at least a little above 1 (two meshes of equal size estimate
/// nothing: the estimate is then huge).
pub fn effective_refinement(fine: Resolution, coarse: Resolution) -> f64 {
    (fine.linear() / coarse.linear().max(1.0)).max(1.0 + 1e-3)
}

/// The estimate of `fine` (K, its mesh's resolution, edge length `h`) from a coarser solve.
pub fn estimate_between(
    fine: (&PlateStiffness, Resolution, f64),
    coarse: (&PlateStiffness, Resolution, f64, Timing),
    p: f64,
) -> ErrorEstimate {
    let r = effective_refinement(fine.1, coarse.1);
    ErrorEstimate {
        relative: estimate_from(fine.0, coarse.0, r, p),
        edge_length: fine.2,
        coarse_edge_length: coarse.2,
        coarse_vertices: coarse.1.vertices,
        assumed_order: p,
        effective_refinement: r,
        coarse_time: coarse.3,
    }
}

/// Whether K is of the folded cell or of the flat sheet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    /// Folded with the settings, then homogenized (`run`).
    Folded,
    /// Homogenized flat (`homogenize PATTERN.toml`).
    Flat,
}

/// K of `pattern` meshed at edge length `h`, folded (or not) and homogenized with
/// `settings`, timed; with its mesh's resolution.
pub fn k_at(
    pattern: &Pattern,
    settings: &RunSettings,
    h: f64,
    cell: Cell,
) -> Result<(PlateStiffness, Resolution, Timing), PipelineError> {
    let mut s = settings.clone();
    s.mesh.edge_length = Some(h);
    let (r, t) = timed(|| -> Result<_, PipelineError> {
        let m = mesh(pattern, &s)?;
        let material = m.pattern.material;
        let state = match cell {
            Cell::Folded => fold(&m.mesh, &material, &s, &mut |_, _| true)?
                .last_state()
                .clone(),
            Cell::Flat => CellConfig::flat(&m.mesh),
        };
        let k = homogenize(&m.mesh, &material, &state, &s)?.stiffness;
        Ok((k, Resolution::of(&m.quality, m.pattern.mesh.is_graded())))
    });
    let (k, v) = r?;
    Ok((k, v, t))
}

/// The error estimate of a K computed on `pattern` at edge length `h` on a mesh of that
/// resolution, from one coarser run (mesh, fold unless `cell` is flat, homogenize at
/// `refinement * h` with the same settings).
pub fn estimate_error(
    pattern: &Pattern,
    settings: &RunSettings,
    (h, resolution): (f64, Resolution),
    k: &PlateStiffness,
    cell: Cell,
) -> Result<ErrorEstimate, PipelineError> {
    let a = &settings.accuracy;
    let hc = (h * a.refinement).min(pattern.coarsest_edge_length());
    let (coarse, coarse_resolution, t) = k_at(pattern, settings, hc, cell)?;
    Ok(estimate_between(
        (k, resolution, h),
        (&coarse, coarse_resolution, hc, t),
        a.assumed_order,
    ))
}

/// The edge length a pattern runs at with `settings` (the override, else the pattern's).
pub fn edge_length(pattern: &Pattern, settings: &RunSettings) -> f64 {
    settings
        .mesh
        .edge_length
        .unwrap_or(pattern.mesh.target_edge_length)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digits_follow_the_error() {
        assert_eq!(significant_digits(0.2), 1);
        assert_eq!(significant_digits(0.03), 2);
        assert_eq!(significant_digits(0.009), 3);
        assert_eq!(significant_digits(1e-9), 6);
        assert_eq!(significant_digits(0.0), 6);
        assert_eq!(significant_digits(5.0), 1);
    }

    #[test]
    fn a_first_order_sequence_is_estimated_exactly_with_p_1() {
        // K(h) = K* (1 + c h): the estimate at h from r h is c h exactly for p = 1.
        let exact = PlateStiffness::from_blocks(
            [[1e5, 3e4, 0.0], [3e4, 1e5, 0.0], [0.0, 0.0, 3.5e4]],
            [[0.0; 3]; 3],
            [[1e-3, 3e-4, 0.0], [3e-4, 1e-3, 0.0], [0.0, 0.0, 3.5e-4]],
        );
        let at = |h: f64| PlateStiffness {
            k: exact.k.map(|row| row.map(|v| v * (1.0 + 0.2 * h))),
        };
        let r = std::f64::consts::SQRT_2;
        let e = estimate_from(&at(0.1), &at(0.1 * r), r, 1.0);
        let actual = BlockErrors::between(&at(0.1), &exact);
        assert!((e.k / actual.k - 1.0).abs() < 0.03, "{e:?} vs {actual:?}");
    }
}
