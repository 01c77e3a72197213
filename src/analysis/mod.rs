//! Analysis of a plate stiffness and a folded cell (paper Sec. 5.3, 6.1, 6.2; DESIGN §7).
//!
//! - [`polar`]: directional stiffness, Poisson ratios and coupling profiles (eqs. 22-29).
//! - [`symmetry`]: material symmetry class of A and of D, size of B.
//! - [`centrosymmetry`]: point-inversion test of a folded periodic cell (Sec. 6.2).
//! - [`plot`]: headless PNG / SVG figure in the layout of a row of paper Fig. 9.
//!
//! [`analyze_stiffness`] bundles the first two into one serializable [`StiffnessAnalysis`].
//! K is taken as given, about whatever reference plane it was computed for (DESIGN §2): B and
//! D, and so the bending profiles and the coupling, depend on that choice.

pub mod centrosymmetry;
pub mod convergence_plot;
mod linalg;
pub mod plot;
pub mod polar;
pub mod sweep_plot;
pub mod symmetry;
pub mod twin;

use serde::{Deserialize, Serialize};

pub use centrosymmetry::{CentrosymmetryReport, CentrosymmetrySettings};
pub use plot::{PlotCrease, PlotError, PlotInput, write_plot};
pub use polar::{Compliance, DirectionalResponse, Profiles};
pub use symmetry::{CouplingReport, Deviations, SymmetryClass, SymmetryReport};

use crate::stiffness::PlateStiffness;

/// Settings of [`analyze_stiffness`]; every field has a default (serde `default`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalysisSettings {
    /// Angle step of the polar profiles \[deg\]; the grid is `i * 360 / n`,
    /// `n = round(360 / step)`, over `[0, 360)`. Default 1.
    pub angle_step_deg: f64,
    /// Relative tolerance of the symmetry classes (deviation in Mandel norm relative to the
    /// block's norm, see [`symmetry`]). Default 2e-2: the discretization has an anisotropy of
    /// its own on unstructured meshes (the paper's bending operator gives a flat isotropic
    /// sheet's D a measured 0.7 % deviation from isotropy on the Delaunay mesh of
    /// patterns/flat.toml), so a tighter default would class every D anisotropic.
    pub symmetry_tolerance: f64,
    /// The symmetry tolerance used instead (when smaller) for a cell meshed by the symmetric
    /// mesher: there the discretization has the pattern's symmetry exactly, so a folded state
    /// on the symmetric branch has the material symmetry to round-off (measured 3e-14 to
    /// 2e-12 at 30 and 60 deg, docs/results/issue-18/symmetry-deviations.csv) and only the
    /// Newton tolerances of the fold and the relaxation remain. Default 1e-6: it also covers
    /// the free branch while it stays symmetric, whose round-off grows along the path (state
    /// asymmetry up to 7e-10 m, about 3e-8 of the cell, measured on spiral-3 at 60 deg).
    pub symmetric_mesh_tolerance: f64,
    /// B is reported as vanishing when `|B| / sqrt(|A| |D|)` is below this. Default 2e-2: the
    /// folded Miura-ori, centrosymmetric to 1e-13, shows mesh-induced ratios of 5e-4 to 7e-3.
    pub coupling_tolerance: f64,
    /// Singularity test for K: smallest admissible Cholesky pivot of K scaled to unit
    /// diagonal (roughly an inverse condition number of the scaled K). Default 1e-12.
    pub singular_tolerance: f64,
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        Self {
            angle_step_deg: 1.0,
            symmetry_tolerance: 2e-2,
            symmetric_mesh_tolerance: 1e-6,
            coupling_tolerance: 2e-2,
            singular_tolerance: crate::stiffness::SINGULAR_TOLERANCE,
        }
    }
}

/// Problems analysing a stiffness.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// K holds NaN or infinite entries.
    #[error("the stiffness matrix K has non-finite entries")]
    NonFiniteStiffness,
    /// K is not positive definite (a negative or zero diagonal entry or pivot).
    #[error(
        "the stiffness matrix K is not positive definite (entry/pivot {index} is {value:.3e}); the folded state is not a stable equilibrium or K is wrong"
    )]
    NotPositiveDefinite {
        /// Index (0..6) of the offending diagonal entry or pivot.
        index: usize,
        /// Its value (diagonal entry in K's units, or pivot of the unit-diagonal scaled K).
        value: f64,
    },
    /// K is singular to the given tolerance: some macro strain costs no energy (a mechanism),
    /// so directional stiffnesses vanish or are undefined.
    #[error(
        "the stiffness matrix K is singular: pivot {index} of the unit-diagonal scaled K is {pivot:.3e} < {tolerance:.3e} (a zero-energy mechanism)"
    )]
    SingularStiffness {
        /// Index (0..6) of the pivot.
        index: usize,
        /// Pivot of the scaled matrix.
        pivot: f64,
        /// Tolerance it was compared with.
        tolerance: f64,
    },
    /// The angle step is not positive and finite or gives an unusable grid.
    #[error("angle step {0} deg is not usable (need a positive step giving 4 to 3.6e6 directions)")]
    BadAngleStep(f64),
    /// A result came out NaN or infinite (K within floating-point range, but a profile or
    /// norm of it beyond it): reported instead of printing NaN.
    #[error(
        "the analysis of K gave a non-finite {quantity}; K's entries (A up to {a:.3e} N/m, D up to {d:.3e} N m) are beyond what can be analysed"
    )]
    NonFiniteResult {
        /// Which result.
        quantity: &'static str,
        /// Largest |A_ij| \[N/m\].
        a: f64,
        /// Largest |D_ij| \[N m\].
        d: f64,
    },
    /// A tolerance is negative or not finite.
    #[error("tolerance `{name}` = {value} must be finite and non-negative")]
    BadTolerance {
        /// Field name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// An extreme value of a profile with its direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Extremum {
    /// The value, in the profile's unit.
    pub value: f64,
    /// Its direction \[deg\] in `[0, 180)` (profiles are pi-periodic), refined beyond the grid by
    /// golden-section search on the closed-form profile.
    pub alpha_deg: f64,
}

/// Headline numbers of a stiffness; units as named.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Largest directional membrane stiffness \[N/m\].
    pub membrane_stiffness_max: Extremum,
    /// Smallest directional membrane stiffness \[N/m\].
    pub membrane_stiffness_min: Extremum,
    /// Largest directional bending stiffness \[N m\].
    pub bending_stiffness_max: Extremum,
    /// Smallest directional bending stiffness \[N m\].
    pub bending_stiffness_min: Extremum,
    /// Largest membrane Poisson ratio \[-\].
    pub membrane_poisson_max: Extremum,
    /// Smallest (most negative) membrane Poisson ratio \[-\].
    pub membrane_poisson_min: Extremum,
    /// Largest bending Poisson ratio \[-\].
    pub bending_poisson_max: Extremum,
    /// Smallest bending Poisson ratio \[-\].
    pub bending_poisson_min: Extremum,
    /// Largest coupling eta \[1/m\].
    pub coupling_max: Extremum,
    /// `|B| / sqrt(|A| |D|)` \[-\] (see [`CouplingReport`]).
    pub coupling_ratio: f64,
}

/// Everything [`analyze_stiffness`] finds; serializes to JSON with these field names.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StiffnessAnalysis {
    /// Polar profiles on the angle grid.
    pub profiles: Profiles,
    /// Symmetry class of the membrane stiffness A.
    pub membrane_symmetry: SymmetryReport,
    /// Symmetry class of the bending stiffness D.
    pub bending_symmetry: SymmetryReport,
    /// Size of the stretch-bend coupling B.
    pub coupling: CouplingReport,
    /// Extremes of the profiles.
    pub summary: Summary,
    /// Units of the numbers above.
    pub units: Units,
    /// The settings used.
    pub settings: AnalysisSettings,
}

/// Units of the fields of [`StiffnessAnalysis`] (SI), written into the JSON beside them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Units {
    /// Directions: "deg".
    pub alpha: &'static str,
    /// Membrane stiffness: "N/m".
    pub k_mem: &'static str,
    /// Bending stiffness: "N m".
    pub k_bend: &'static str,
    /// Poisson ratios: "-".
    pub nu: &'static str,
    /// Coupling eta (curvature per unit stretch): "1/m".
    pub eta: &'static str,
    /// Norm of A in the symmetry report: "N/m".
    pub a: &'static str,
    /// Norm of D in the symmetry report: "N m".
    pub d: &'static str,
}

impl Default for Units {
    fn default() -> Self {
        Self {
            alpha: "deg",
            k_mem: "N/m",
            k_bend: "N m",
            nu: "-",
            eta: "1/m",
            a: "N/m",
            d: "N m",
        }
    }
}

fn check_tolerance(name: &'static str, value: f64) -> Result<(), AnalysisError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::BadTolerance { name, value })
    }
}

/// K in its own units: `A' = A / a`, `B' = B / sqrt(a d)`, `D' = D / d` with `a`, `d` the
/// largest entries of |A| and |D|, so that every entry is O(1) and no norm or product of the
/// analysis overflows or underflows for K of 1e300 or subnormal entries.
///
/// This is `K = F T K' T` with force `F = sqrt(a d)`, length `l = sqrt(d / a)` and
/// `T = diag(l^-1/2 I, l^1/2 I)`; the analysis of K' maps back by units: membrane stiffness
/// and A's norm times `a`, bending stiffness and D's norm times `d`, coupling eta [1/m]
/// divided by `l`; Poisson ratios, angles, relative deviations and the coupling ratio are
/// unchanged. Returns `(K', a, d)`; `a` or `d` = 1 where that block is zero (K is then not
/// positive definite, which the analysis reports).
pub fn nondimensionalize(k: &PlateStiffness) -> (PlateStiffness, f64, f64) {
    let max_abs = |m: [[f64; 3]; 3]| m.iter().flatten().fold(0.0f64, |x, v| x.max(v.abs()));
    let pick = |x: f64| if x > 0.0 && x.is_finite() { x } else { 1.0 };
    let (a, d) = (pick(max_abs(k.a())), pick(max_abs(k.d())));
    // sqrt(a) sqrt(d), not sqrt(a d): a d may overflow.
    let sb = a.sqrt() * d.sqrt();
    let mut out = *k;
    for i in 0..6 {
        for j in 0..6 {
            let s = match (i < 3, j < 3) {
                (true, true) => a,
                (false, false) => d,
                _ => sb,
            };
            out.k[i][j] = k.k[i][j] / s;
        }
    }
    (out, a, d)
}

/// Profiles, symmetry classes of A and D, size of B and summary numbers of a plate stiffness.
///
/// K is used as `(K + K^T) / 2` for the profiles (a homogenized K is symmetric to round-off).
/// It is analysed in its own units ([`nondimensionalize`]) and the results mapped back.
/// Errors (never NaN): non-finite, indefinite or singular K, bad settings, a result beyond
/// floating-point range.
pub fn analyze_stiffness(
    k: &PlateStiffness,
    settings: &AnalysisSettings,
) -> Result<StiffnessAnalysis, AnalysisError> {
    check_tolerance("symmetry_tolerance", settings.symmetry_tolerance)?;
    check_tolerance(
        "symmetric_mesh_tolerance",
        settings.symmetric_mesh_tolerance,
    )?;
    check_tolerance("coupling_tolerance", settings.coupling_tolerance)?;
    check_tolerance("singular_tolerance", settings.singular_tolerance)?;
    if k.k.iter().flatten().any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFiniteStiffness);
    }
    // Reported in K's own units (the scaled K below has the same signs).
    if let Some(i) = (0..6).find(|&i| k.k[i][i] < 0.0) {
        return Err(AnalysisError::NotPositiveDefinite {
            index: i,
            value: k.k[i][i],
        });
    }
    let (ks, a, d) = nondimensionalize(k);
    let compliance = Compliance::new(&ks, settings.singular_tolerance)?;
    let mut profiles = polar::profiles_of(&compliance, settings.angle_step_deg)?;
    let coupling = symmetry::coupling(&ks, settings.coupling_tolerance);
    let mut summary = summarize(&compliance, &profiles, coupling.ratio);
    let mut membrane_symmetry = symmetry::classify(&ks.a(), settings.symmetry_tolerance);
    let mut bending_symmetry = symmetry::classify(&ks.d(), settings.symmetry_tolerance);
    // Back to SI: eta [1/m] scales as 1 / l = sqrt(a) / sqrt(d).
    let eta = a.sqrt() / d.sqrt();
    let scale = |v: &mut [f64], f: f64| v.iter_mut().for_each(|x| *x *= f);
    scale(&mut profiles.k_mem, a);
    scale(&mut profiles.k_bend, d);
    scale(&mut profiles.eta, eta);
    for (e, f) in [
        (&mut summary.membrane_stiffness_max, a),
        (&mut summary.membrane_stiffness_min, a),
        (&mut summary.bending_stiffness_max, d),
        (&mut summary.bending_stiffness_min, d),
        (&mut summary.coupling_max, eta),
    ] {
        e.value *= f;
    }
    membrane_symmetry.norm *= a;
    bending_symmetry.norm *= d;
    let analysis = StiffnessAnalysis {
        membrane_symmetry,
        bending_symmetry,
        coupling,
        summary,
        profiles,
        units: Units::default(),
        settings: *settings,
    };
    if let Some(quantity) = analysis.first_non_finite() {
        return Err(AnalysisError::NonFiniteResult { quantity, a, d });
    }
    Ok(analysis)
}

impl StiffnessAnalysis {
    /// The name of the first result that is NaN or infinite, if any (the final guard of
    /// [`analyze_stiffness`]).
    pub fn first_non_finite(&self) -> Option<&'static str> {
        let p = &self.profiles;
        let s = &self.summary;
        let all = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let sym = |r: &SymmetryReport| {
            r.norm.is_finite()
                && r.nearest_orthotropic_angle_deg.is_finite()
                && r.principal_angle_deg.is_none_or(f64::is_finite)
                && [
                    r.deviation.isotropic,
                    r.deviation.tetragonal,
                    r.deviation.orthotropic,
                ]
                .iter()
                .all(|x| x.is_finite())
        };
        let extrema = [
            s.membrane_stiffness_max,
            s.membrane_stiffness_min,
            s.bending_stiffness_max,
            s.bending_stiffness_min,
            s.membrane_poisson_max,
            s.membrane_poisson_min,
            s.bending_poisson_max,
            s.bending_poisson_min,
            s.coupling_max,
        ];
        [
            ("membrane stiffness profile", all(&p.k_mem)),
            ("bending stiffness profile", all(&p.k_bend)),
            ("membrane Poisson profile", all(&p.nu_mem)),
            ("bending Poisson profile", all(&p.nu_bend)),
            ("coupling profile", all(&p.eta)),
            ("direction grid", all(&p.alpha_deg)),
            (
                "summary extremum",
                extrema
                    .iter()
                    .all(|e| e.value.is_finite() && e.alpha_deg.is_finite()),
            ),
            ("coupling ratio", self.coupling.ratio.is_finite()),
            ("symmetry report of A", sym(&self.membrane_symmetry)),
            ("symmetry report of D", sym(&self.bending_symmetry)),
        ]
        .into_iter()
        .find(|(_, ok)| !ok)
        .map(|(q, _)| q)
    }
}

/// Which quantity of a [`DirectionalResponse`] an extremum is sought for.
#[derive(Clone, Copy)]
enum Quantity {
    KMem,
    KBend,
    NuMem,
    NuBend,
    Eta,
}

impl Quantity {
    fn of(self, r: &DirectionalResponse) -> f64 {
        match self {
            Quantity::KMem => r.k_mem,
            Quantity::KBend => r.k_bend,
            Quantity::NuMem => r.nu_mem,
            Quantity::NuBend => r.nu_bend,
            Quantity::Eta => r.eta,
        }
    }

    fn column(self, p: &Profiles) -> &[f64] {
        match self {
            Quantity::KMem => &p.k_mem,
            Quantity::KBend => &p.k_bend,
            Quantity::NuMem => &p.nu_mem,
            Quantity::NuBend => &p.nu_bend,
            Quantity::Eta => &p.eta,
        }
    }
}

/// Extremum of a profile: best grid point, then golden-section refinement on the
/// neighbouring grid interval with the exact profile. `sign` = +1 for a maximum, -1 for a
/// minimum.
fn extremum(c: &Compliance, p: &Profiles, q: Quantity, sign: f64) -> Extremum {
    let col = q.column(p);
    let mut best = 0;
    for i in 1..col.len() {
        if sign * col[i] > sign * col[best] {
            best = i;
        }
    }
    let step = 360.0 / col.len() as f64;
    let a0 = p.alpha_deg[best];
    let f = |a: f64| -sign * q.of(&c.response(a.to_radians()));
    let (a, fa) = linalg::golden_min(f, a0 - step, a0 + step, 1e-9);
    let (a, v) = if -fa * sign >= col[best] * sign {
        (a, -fa * sign)
    } else {
        (a0, col[best])
    };
    let r = a.round();
    let a = if (a - r).abs() < 1e-6 { r } else { a };
    let a = a.rem_euclid(180.0);
    Extremum {
        value: v,
        alpha_deg: if a == 0.0 { 0.0 } else { a },
    }
}

fn summarize(c: &Compliance, p: &Profiles, coupling_ratio: f64) -> Summary {
    Summary {
        membrane_stiffness_max: extremum(c, p, Quantity::KMem, 1.0),
        membrane_stiffness_min: extremum(c, p, Quantity::KMem, -1.0),
        bending_stiffness_max: extremum(c, p, Quantity::KBend, 1.0),
        bending_stiffness_min: extremum(c, p, Quantity::KBend, -1.0),
        membrane_poisson_max: extremum(c, p, Quantity::NuMem, 1.0),
        membrane_poisson_min: extremum(c, p, Quantity::NuMem, -1.0),
        bending_poisson_max: extremum(c, p, Quantity::NuBend, 1.0),
        bending_poisson_min: extremum(c, p, Quantity::NuBend, -1.0),
        coupling_max: extremum(c, p, Quantity::Eta, 1.0),
        coupling_ratio,
    }
}

#[cfg(test)]
mod tests;
