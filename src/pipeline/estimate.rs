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

    /// A linear measure of a uniform mesh (~ 1 / h): sqrt(vertices).
    pub fn linear(&self) -> f64 {
        (self.vertices as f64).sqrt()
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
    /// The order the estimate used: the assumed one, or the observed one when three meshes
    /// measured a lower order ([`order_for_estimate`]).
    pub assumed_order: f64,
    /// The order observed on the last three meshes (`None` with only two: a plain run).
    pub observed_order: Option<f64>,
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

/// Crease-edge ratios below this do not count as a refinement of the creases (curve
/// sampling sets the crease edges of coarse graded meshes, so two of them can have the same).
pub const MIN_CREASE_REFINEMENT: f64 = 1.05;

/// The effective refinement ratio between two meshes: r_v = sqrt(V_fine / V_coarse) on
/// uniform meshes. On graded meshes (with creases) also the ratio of crease edges r_c, where
/// the error is made, and the smaller of the two, r = min(r_c, r_v) (the estimate errs high);
/// r_v alone when r_c < [`MIN_CREASE_REFINEMENT`]: the curve sampling quantizes crease edges
/// (the curved pleat has 128 crease edges at both 736 and 1,069 vertices), and r_c = 1 would
/// blow the estimate up (1566 % measured before this guard). At least a little above 1 (two
/// meshes of equal size estimate nothing: the estimate is then huge).
pub fn effective_refinement(fine: Resolution, coarse: Resolution) -> f64 {
    let r_v = fine.linear() / coarse.linear().max(1.0);
    let graded = fine.graded && coarse.graded && fine.crease_edges > 0 && coarse.crease_edges > 0;
    let r = if graded {
        let r_c = fine.crease_edges as f64 / coarse.crease_edges as f64;
        if r_c >= MIN_CREASE_REFINEMENT {
            r_c.min(r_v)
        } else {
            r_v
        }
    } else {
        r_v
    };
    r.max(1.0 + 1e-3)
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
        observed_order: None,
        effective_refinement: r,
        coarse_time: coarse.3,
    }
}

/// Observed orders below this say the meshes are not in their asymptotic range: no estimate
/// from them is trusted to meet a tolerance (the refinement goes on).
pub const MIN_OBSERVED_ORDER: f64 = 0.5;

/// The highest order an estimate takes from an observation: the energy (and with it K)
/// converges at most like h^2 with linear membrane triangles, so a higher observed order is a
/// lucky cancellation, not a rate to extrapolate with.
pub const MAX_ORDER: f64 = 2.0;

/// Safety factor on a three-mesh estimate with the observed order: Roache's grid
/// convergence index uses 1.25 when the order is observed on three or more meshes (Roache,
/// "Perspective: a method for uniform reporting of grid refinement studies", J. Fluids Eng.
/// 116, 1994; ASME V&V 20-2009).
pub const THREE_MESH_SAFETY: f64 = 1.25;

/// Observed orders above this are not a rate but a lucky small difference (an oscillating
/// sequence: the curved pleat's D11 changed by -3.33, -0.63, -1.73, -0.26 % over four
/// refinements, observing 4.8 on the first three): the estimate then falls back to the
/// assumed order. With p clamped to 2 instead, its estimate on the third mesh was 0.68 %
/// against an error of 1.41 %.
pub const MAX_TRUSTED_ORDER: f64 = 3.0;

/// The order an estimate uses when the last three meshes observed the order `observed`:
/// the observed order clamped to [[`MIN_OBSERVED_ORDER`], [`MAX_ORDER`]]; `assumed` when
/// nothing was observed, the observation is not a number (two equal meshes), or it is above
/// [`MAX_TRUSTED_ORDER`].
pub fn order_for_estimate(assumed: f64, observed: Option<f64>) -> f64 {
    match observed {
        Some(p) if p.is_finite() && p <= MAX_TRUSTED_ORDER => {
            p.clamp(MIN_OBSERVED_ORDER, MAX_ORDER)
        }
        _ => assumed,
    }
}

/// Whether an observed order says the meshes are asymptotic enough for an estimate to be
/// trusted: at least [`MIN_OBSERVED_ORDER`] (a growing difference, a NaN, or an order that low
/// is not).
pub fn is_asymptotic(observed: Option<f64>) -> bool {
    observed.is_some_and(|p| p.is_finite() && p >= MIN_OBSERVED_ORDER)
}

/// The estimate of `fine` from `coarse` with the order observed on three meshes (`coarser`,
/// `coarse`, `fine`), as the grid convergence index does it:
///
/// ```text
/// p   = ln(|K_coarser - K_coarse| / |K_coarse - K_fine|) / ln r   (order_for_estimate)
/// err = 1.25 |K_coarse - K_fine| / (r^p - 1)
/// ```
///
/// With two meshes only ([`estimate_between`] with the assumed p = 1) an observed p above 1
/// made the estimate 1.4-1.75x high on the tri-wing; below 1 the assumed order makes it low by
/// (r - 1) / (r^p - 1) (2.2x at p = 0.5, r = sqrt 2), which this corrects.
pub fn estimate_from_three(
    fine: (&PlateStiffness, Resolution, f64),
    coarse: (&PlateStiffness, Resolution, f64, Timing),
    coarser: &PlateStiffness,
    assumed: f64,
) -> ErrorEstimate {
    let r = effective_refinement(fine.1, coarse.1);
    let observed = super::convergence::observed_order(coarser, coarse.0, fine.0, r);
    let p = order_for_estimate(assumed, Some(observed));
    let mut e = estimate_between(fine, coarse, p);
    e.relative = e.relative.scaled(THREE_MESH_SAFETY);
    e.observed_order = Some(observed);
    e
}

/// Whether K is of the folded cell or of the flat sheet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    /// Folded with the settings, then homogenized (`run`).
    Folded,
    /// Homogenized flat (`homogenize PATTERN.toml`).
    Flat,
}

/// What [`k_at`] returns: K, its mesh's resolution, the time, and where the fold left the
/// symmetric states (if it did).
pub type LevelK = (PlateStiffness, Resolution, Timing, Option<[f64; 2]>);

/// K of `pattern` meshed at edge length `h`, folded (or not) and homogenized with
/// `settings`, timed; with its mesh's resolution and, when the fold left the symmetric states
/// of a symmetric mesh, where (the first departure's bracket \[deg\]).
pub fn k_at(
    pattern: &Pattern,
    settings: &RunSettings,
    h: f64,
    cell: Cell,
) -> Result<LevelK, PipelineError> {
    let mut s = settings.clone();
    s.mesh = settings.mesh.at_edge_length(pattern, h);
    let (r, t) = timed(|| -> Result<_, PipelineError> {
        let m = mesh(pattern, &s)?;
        let material = m.pattern.material;
        let (state, departure) = match cell {
            Cell::Folded => {
                let f = fold(&m.mesh, &material, &s, &mut |_, _| true)?;
                let departure = f.first_departure_deg();
                (f.last_state().clone(), departure)
            }
            Cell::Flat => (CellConfig::flat(&m.mesh), None),
        };
        let k = homogenize(&m.mesh, &material, &state, &s)?.stiffness;
        Ok((
            k,
            Resolution::of(&m.quality, m.pattern.mesh.is_graded()),
            departure,
        ))
    });
    let (k, v, departure) = r?;
    Ok((k, v, t, departure))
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
    let (coarse, coarse_resolution, t, _) = k_at(pattern, settings, hc, cell)?;
    // A coarse mesh that folded to the mirror twin is compared through its twin.
    let coarse = crate::analysis::twin::MirrorTwins::of(pattern)
        .align(&coarse, k)
        .stiffness;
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

    #[test]
    fn graded_meshes_refine_by_the_smaller_of_crease_and_vertex_ratios() {
        let res = |vertices, crease_edges, graded| Resolution {
            vertices,
            crease_edges,
            graded,
        };
        // Uniform: sqrt of the vertex ratio, whatever the crease edges do.
        let r = effective_refinement(res(4000, 300, false), res(1000, 100, false));
        assert!((r - 2.0).abs() < 1e-12, "{r}");
        // Graded, creases refined less than the vertices: the crease ratio.
        let r = effective_refinement(res(4000, 150, true), res(1000, 100, true));
        assert!((r - 1.5).abs() < 1e-12, "{r}");
        // Graded, crease edges jumped by the curve sampling: the vertex ratio.
        let r = effective_refinement(res(1623, 192, true), res(1069, 128, true));
        assert!((r - (1623.0f64 / 1069.0).sqrt()).abs() < 1e-12, "{r}");
        // Graded, the same crease edges (curve sampling): the vertex ratio, not ~1.
        let r = effective_refinement(res(1069, 128, true), res(736, 128, true));
        assert!((r - (1069.0f64 / 736.0).sqrt()).abs() < 1e-12, "{r}");
        // Equal meshes: just above 1, never 1 (no division by zero).
        let r = effective_refinement(res(1000, 100, true), res(1000, 100, true));
        assert!(r > 1.0 && r < 1.01, "{r}");
    }

    /// K(h) = K* (1 + c h^p) on uniform meshes refined by sqrt 2: for p = 0.6, 1, 1.7 and 2
    /// the three-mesh estimate is within [1, 1.3] of the actual error (at p = 3.5, above the
    /// trusted orders, high; 1.25 the safety factor,
    /// the rest the ratio's rounding from vertex counts), where the two-mesh p = 1 estimate is
    /// 1.8x low at p = 0.6. At p = 0.3 the meshes are not asymptotic.
    #[test]
    fn three_meshes_estimate_with_the_observed_order() {
        let exact = PlateStiffness::from_blocks(
            [[1e5, 3e4, 0.0], [3e4, 1e5, 0.0], [0.0, 0.0, 3.5e4]],
            [[0.0; 3]; 3],
            [[1e-3, 3e-4, 0.0], [3e-4, 1e-3, 0.0], [0.0, 0.0, 3.5e-4]],
        );
        let r = std::f64::consts::SQRT_2;
        // Vertex counts of a uniform family: V ~ h^-2 (1000 at h = 1).
        let res = |h: f64| Resolution {
            vertices: (1000.0 / (h * h)).round() as usize,
            crease_edges: 0,
            graded: false,
        };
        for p in [0.6, 1.0, 1.7, 2.0, 3.5, 0.3] {
            let at = |h: f64| PlateStiffness {
                k: exact.k.map(|row| row.map(|v| v * (1.0 + 0.05 * h.powf(p)))),
            };
            let h = 0.25;
            let (k2, k1, k0) = (at(h), at(h * r), at(h * r * r));
            let t = Timing::default();
            let e = estimate_from_three((&k2, res(h), h), (&k1, res(h * r), h * r, t), &k0, 1.0);
            let actual = BlockErrors::between(&k2, &exact).k;
            let observed = e.observed_order.unwrap();
            if p < MIN_OBSERVED_ORDER {
                assert!(
                    !is_asymptotic(e.observed_order),
                    "p {p}: observed {observed}"
                );
                continue;
            }
            assert!(
                is_asymptotic(e.observed_order),
                "p {p}: observed {observed}"
            );
            assert!(
                (observed - p).abs() < 0.02 * p.max(1.0),
                "p {p}: observed {observed}"
            );
            let ratio = e.relative.k / actual;
            if p > MAX_TRUSTED_ORDER {
                // Not trusted: the assumed p = 1, safe (high), and still bounded.
                assert!(
                    (1.0..10.0).contains(&ratio),
                    "p {p}: estimate / actual = {ratio}"
                );
                continue;
            }
            assert!(
                (1.0..1.3).contains(&ratio),
                "p {p}: estimate / actual = {ratio}"
            );
            let two = estimate_between((&k2, res(h), h), (&k1, res(h * r), h * r, t), 1.0);
            if p == 0.6 {
                let low = two.relative.k / actual;
                assert!(
                    low < 0.6,
                    "p = 0.6: the p = 1 estimate is {low} of the error"
                );
            }
        }
    }
}
