//! Plate homogenization of a folded cell (DESIGN §6, paper Sec. 5): plastic reset, relaxation
//! to equilibrium, six macro fields, one factorization of the fluctuation Hessian with six
//! right-hand sides, and K per unit projected area about the centroid plane.

pub mod energy_map;
pub mod macro_fields;
pub mod relax;
pub mod symmetric;

use std::time::Instant;

use glam::DVec3;
use serde::Serialize;

use crate::mesh::PeriodicMesh;
use crate::pattern::material::Material;
use crate::shell::Order;
use crate::shell::assembly::ElementError;
use crate::shell::config::CellConfig;
use crate::shell::dofs::Gauge;
use crate::shell::energy::{
    BendingModel, CreaseModel, EnergyBuildError, ShellEnergy, ShellSystem, crease_angles,
};
use crate::shell::objective::{energy_scale, force_scale};
use crate::solve::{Inertia, NewtonError, NewtonReport, NewtonSettings, SolveError, SparseLdlt};
use crate::stiffness::PlateStiffness;
pub use macro_fields::macro_displacement;
pub use relax::{relax, relax_with};

/// Settings of [`homogenize`]; every field has a default (serde `default`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HomogenizeSettings {
    /// Crease stiffness after the plastic reset (DESIGN §4 item 3): the physical hinge (default)
    /// or the paper's material default.
    pub crease_model: ResetCreaseModel,
    /// The facets' bending operator (mid-edge by default; `paper` for the paper's eq. 2).
    pub bending: BendingModel,
    /// Newton settings of the relaxation; `gradient_tolerance` is relative to E h L (a force).
    pub relax: NewtonSettings,
    /// Skip the relaxation (only for states known to be in equilibrium, e.g. in tests).
    pub skip_relaxation: bool,
    /// Which plastic reset is applied before relaxing (DESIGN §6.1); [`PlasticReset::Auto`] by
    /// default.
    pub reset: PlasticReset,
    /// Solve the fluctuations in the symmetry blocks the loads excite where the mesh and the
    /// folded state are symmetric, after projecting the state onto the symmetric states
    /// ([`symmetric`]; on by default); off, the state as given and one factorization of the
    /// whole fluctuation Hessian.
    pub symmetric_solve: bool,
}

/// How creases resist folding after the plastic reset (`crease_model`, `--crease-model`).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum ResetCreaseModel {
    /// The physical hinge W = (kappa/2) l (theta - theta0)^2 with kappa from the pattern
    /// (`[material] crease_stiffness` or `crease_length_scale`, `[[crease]] stiffness`, or the
    /// documented default L* = 8.6 mm): mesh independent.
    #[default]
    Hinge,
    /// The paper's choice (Sec. 5): creases rejoin the bending operator with the material's
    /// stiffness, a hinge of about D / (triangle height) per metre that stiffens as the mesh is
    /// refined (K does not converge); kept to reproduce the paper's figures.
    #[serde(alias = "MaterialDefault")]
    Paper,
}

impl ResetCreaseModel {
    /// The energy's crease model.
    pub fn crease_model(self) -> CreaseModel {
        match self {
            ResetCreaseModel::Hinge => CreaseModel::Physical,
            ResetCreaseModel::Paper => CreaseModel::MaterialDefault,
        }
    }

    /// Name as written on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            ResetCreaseModel::Hinge => "hinge",
            ResetCreaseModel::Paper => "paper",
        }
    }
}

/// The plastic reset applied to the folded state before homogenizing.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum PlasticReset {
    /// The paper's reset (Sec. 5): crease rest angles := current angles; the facets keep their
    /// flat rest metric and zero rest curvature, so facets bent or stretched during folding keep
    /// their stress (relaxed, but not removed).
    CreasesOnly,
    /// The whole folded state becomes stress free: crease rest angles, facet rest metric and
    /// rest curvature all := current (a sheet formed or annealed in its folded shape).
    Full,
    /// The paper's creases-only reset when it leaves the relaxed cell stress free (residual
    /// energy below [`STRESS_FREE_ENERGY`] `E h |cell|`: an isometric fold, where both resets
    /// agree) and K positive definite; otherwise the full reset, and the report says why.
    /// Residual facet stress makes the creases-only K ill-posed: its geometric stiffness acts
    /// on the quadratic bending and twist fields (growing like N L^2), so D depends on the
    /// choice of cell (a three-fold tri-wing's D comes out 5 % anisotropic at every mesh
    /// size, 0.7 % after the full reset) and can turn indefinite.
    #[default]
    Auto,
}

impl PlasticReset {
    /// Name as written on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            PlasticReset::CreasesOnly => "creases-only",
            PlasticReset::Full => "full",
            PlasticReset::Auto => "auto",
        }
    }
}

impl Default for HomogenizeSettings {
    fn default() -> Self {
        Self {
            crease_model: ResetCreaseModel::Hinge,
            bending: BendingModel::Midedge,
            // Twice the fold's tolerance (1e-9 E h L): the relaxation removes the force the
            // fold's penalty held, and where that is below the fold's own tolerance (an
            // isometric fold) there is nothing to relax. The fold stops with its own
            // gradient (energy and penalty) under its tolerance, so the energy's gradient
            // alone is then under twice that. At the fold's tolerance itself, a fold whose
            // last step ended just under it left 1.27 times it (uniform 21k Miura, 3 steps,
            // paper operator: one Newton iteration with a full factorization, 0.07 -> 0.9 s);
            // 1e-10 cost one more Newton iteration (pattern, ordering, factorization) there
            // for a change of K of 3e-6 (the 5k-vertex uniform Miura's homogenization: 1.6 ->
            // 0.85 s, dev profile).
            relax: NewtonSettings {
                gradient_tolerance: 2e-9,
                reuse_factorization: true,
                refinement_tolerance: 1e-3,
                ..NewtonSettings::default()
            },
            skip_relaxation: false,
            reset: PlasticReset::Auto,
            symmetric_solve: true,
        }
    }
}

/// Wall-clock seconds of each stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct HomogenizeTimings {
    /// Plastic reset (rest angles, rest data).
    pub reset: f64,
    /// Relaxation to equilibrium (Newton: its assemblies, numeric factorizations and solves).
    pub relax: f64,
    /// Sparsity pattern and symbolic analysis of the one system the relaxation and the
    /// fluctuation solve share (the pattern only, when an earlier reset attempt left the
    /// analysis), and the analysis of the fluctuation Hessian's non-zero part where it is
    /// sparser (a flat cell, [`SparseLdlt::sparser_for`]).
    pub symbolic: f64,
    /// Assembly of the fluctuation Hessian (only where the relaxation's last Newton assembly,
    /// at the equilibrium, is not there to reuse: no relaxation).
    pub assemble: f64,
    /// Numeric LDL^T of the fluctuation Hessian.
    pub factorize: f64,
    /// Six right-hand sides and their solves.
    pub solve: f64,
    /// The K integration pass.
    pub integrate: f64,
    /// Total wall time (with `auto`, including a creases-only attempt it abandoned).
    pub total: f64,
}

/// The result of a homogenization.
#[derive(Clone, Debug, Serialize)]
pub struct Homogenized {
    /// K per unit projected area about `reference_plane_z`.
    pub stiffness: PlateStiffness,
    /// z of the reference plane (area-weighted centroid of the relaxed cell) \[m\].
    pub reference_plane_z: f64,
    /// Projected cell area |t_a x t_b| of the relaxed cell \[m^2\].
    pub cell_area: f64,
    /// The relaxed equilibrium K is taken at.
    #[serde(skip)]
    pub relaxed: CellConfig,
    /// The reset energy (rest data after the plastic reset) K is the Hessian of at `relaxed`:
    /// what a finite sheet tiled from this cell is made of (`sheet`).
    #[serde(skip)]
    pub energy: ShellEnergy,
    /// How far the relaxation moved the vertices (largest displacement) \[m\].
    pub relaxation_max_displacement: f64,
    /// The relaxation's Newton report.
    pub relaxation: NewtonReport,
    /// Inertia of the fluctuation Hessian (all positive).
    pub fluctuation_inertia: Inertia,
    /// Unknowns of the fluctuation system.
    pub fluctuation_unknowns: usize,
    /// Non-zeros of its factor L (summed over the symmetry blocks, where they were used).
    pub factor_nnz: usize,
    /// The symmetry-adapted solve, where the mesh and the state are symmetric
    /// ([`symmetric`]): the fluctuation inertia and the factor then cover the subspaces the
    /// six loads excite.
    pub symmetry: Option<symmetric::SymmetricSolveReport>,
    /// Why a symmetric state's fluctuations were solved in full after all, if they were.
    pub symmetry_fallback: Option<String>,
    /// Timings.
    pub timings: HomogenizeTimings,
    /// The reset that was applied ([`PlasticReset::CreasesOnly`] or [`PlasticReset::Full`]).
    pub reset: PlasticReset,
    /// Why [`PlasticReset::Auto`] fell back to the full reset, if it did.
    pub reset_fallback: Option<String>,
    /// Elastic energy left in the relaxed, reset cell \[J\]: zero for a stress-free cell (after a
    /// full reset, or an isometric fold), the facets' residual stress otherwise.
    pub residual_energy: f64,
}

/// Residual energy per `E h |cell|` below which a reset cell counts as stress free (an RMS
/// strain of about 1e-6): [`PlasticReset::Auto`] keeps the creases-only reset there.
pub const STRESS_FREE_ENERGY: f64 = 1e-12;

/// The creases-only attempt stops relaxing once its quadratic model puts the relaxed energy
/// above this many stress limits (even at twice the predicted decrease): a margin of three
/// decades against a model that is off near a non-convex state.
pub const STRESSED_MARGIN: f64 = 1e3;

/// Why a homogenization failed.
#[derive(Debug, thiserror::Error)]
pub enum HomogenizeError {
    /// The cell state does not fit the mesh.
    #[error("the cell state has {given} vertex positions, the mesh {expected}")]
    StateMismatch {
        /// Positions given.
        given: usize,
        /// Mesh vertices.
        expected: usize,
    },
    /// The state's mid-edge unknowns do not fit the mesh (two slots per edge, or none).
    #[error("the cell state has {given} mid-edge unknowns, the mesh needs {expected} (or none)")]
    EdgeUnknownMismatch {
        /// Unknowns given.
        given: usize,
        /// Two per mesh edge.
        expected: usize,
    },
    /// The state holds NaN or infinite coordinates.
    #[error("the cell state holds NaN or infinite coordinates")]
    NonFiniteState,
    /// The tiling vectors are degenerate.
    #[error("the tiling vectors are parallel or zero (projected cell area {area:.3e} m^2)")]
    DegenerateTiling {
        /// |t_a x t_b|.
        area: f64,
    },
    /// Rest data could not be built.
    #[error(transparent)]
    Build(#[from] EnergyBuildError),
    /// An element could not be evaluated.
    #[error(transparent)]
    Element(#[from] ElementError),
    /// The relaxation to equilibrium failed.
    #[error("relaxation to equilibrium failed: {0}")]
    Relax(#[from] NewtonError),
    /// A linear solve failed.
    #[error("fluctuation solve: {0}")]
    Solve(#[from] SolveError),
    /// The fluctuation Hessian is not positive definite: the folded cell has a mechanism (or
    /// is not at a stable equilibrium), and K would be meaningless.
    #[error(
        "the fluctuation Hessian is not positive definite ({} negative, {} zero pivots of {}): the cell has a zero-energy mechanism or is not at a stable equilibrium; K is not defined",
        inertia.negative, inertia.zero, inertia.positive + inertia.negative + inertia.zero
    )]
    Indefinite {
        /// Inertia of the fluctuation Hessian.
        inertia: Inertia,
    },
    /// A number of the result came out NaN or infinite.
    #[error("the stiffness came out non-finite")]
    NonFiniteResult,
}

/// Rotates a state rigidly so that the tiling vectors are level (z = 0) and `t_a` points along
/// the flat lattice vector `a` (the folding gauge, DESIGN §3), keeping vertex 0 in place.
pub fn canonicalize(mesh: &PeriodicMesh, config: &CellConfig) -> CellConfig {
    let n = config.ta.cross(config.tb).normalize();
    let to_up = glam::DQuat::from_rotation_arc(n, DVec3::Z);
    let ta = to_up * config.ta;
    let a = DVec3::new(mesh.lattice.a.x, mesh.lattice.a.y, 0.0).normalize();
    let angle = a.y.atan2(a.x) - ta.y.atan2(ta.x);
    let q = glam::DQuat::from_rotation_z(angle) * to_up;
    let origin = config.positions[0];
    CellConfig {
        positions: config
            .positions
            .iter()
            .map(|&p| origin + q * (p - origin))
            .collect(),
        ta: {
            let t = q * config.ta;
            DVec3::new(t.x, t.y, 0.0)
        },
        tb: {
            let t = q * config.tb;
            DVec3::new(t.x, t.y, 0.0)
        },
        // Tilts of the mid-edge normals are relative to the faces: a rotation keeps them.
        edges: config.edges.clone(),
    }
}

/// Homogenizes a folded cell state into its plate stiffness (DESIGN §6).
///
/// With [`PlasticReset::Auto`] the creases-only reset is tried first; when it leaves residual
/// facet stress, an indefinite fluctuation Hessian or a K that is not positive definite
/// (checked as the analysis checks it), the state is homogenized again after the full reset
/// and `reset_fallback` says why.
pub fn homogenize(
    mesh: &PeriodicMesh,
    material: &Material,
    state: &CellConfig,
    settings: &HomogenizeSettings,
) -> Result<Homogenized, HomogenizeError> {
    // The symbolic factorization of the relaxation and fluctuation system, shared by the
    // attempts (its pattern depends on the mesh and the operator, not on the reset).
    let mut cache = None;
    let mut once = |reset, stress_limit| {
        homogenize_with_reset(
            mesh,
            material,
            state,
            settings,
            reset,
            stress_limit,
            &mut cache,
        )
    };
    let done = |attempt| match attempt {
        Attempt::Done(h) => Ok(*h),
        Attempt::Stressed(_) => unreachable!("no stress limit was given"),
    };
    match settings.reset {
        PlasticReset::CreasesOnly => done(once(PlasticReset::CreasesOnly, None)?),
        PlasticReset::Full => done(once(PlasticReset::Full, None)?),
        PlasticReset::Auto => {
            let started = Instant::now();
            let scale = energy_scale(mesh, material);
            let reason = match once(PlasticReset::CreasesOnly, Some(STRESS_FREE_ENERGY * scale)) {
                Ok(Attempt::Stressed(energy)) => format!(
                    "the facets keep stress (residual elastic energy about {energy:.3e} J = {:.1e} E h |cell|), which makes the creases-only K depend on the cell",
                    energy / scale
                ),
                Ok(Attempt::Done(h)) => match h.stiffness.check_positive_definite() {
                    Ok(()) => return Ok(*h),
                    Err(e) => format!("the creases-only K is unusable: {e}"),
                },
                Err(e @ HomogenizeError::Indefinite { .. }) => e.to_string(),
                Err(e) => return Err(e),
            };
            let mut h = done(once(PlasticReset::Full, None)?)?;
            h.reset_fallback = Some(reason);
            // The stages are the full reset's; the total includes the abandoned attempt.
            h.timings.total = started.elapsed().as_secs_f64();
            Ok(h)
        }
    }
}

/// What one homogenization attempt gave.
enum Attempt {
    /// K was computed.
    Done(Box<Homogenized>),
    /// The relaxed, reset cell holds this much elastic energy [J] (or the relaxation's
    /// quadratic model says it would: [`STRESSED_MARGIN`]), above the limit given: it was
    /// abandoned before the fluctuation factorization.
    Stressed(f64),
}

/// [`homogenize`] with one definite reset (`Auto` is treated as `CreasesOnly`). With a
/// `stress_limit` [J], a cell whose relaxed elastic energy exceeds it is abandoned as soon as
/// the energy is known (after assembly, before any factorization).
fn homogenize_with_reset(
    mesh: &PeriodicMesh,
    material: &Material,
    state: &CellConfig,
    settings: &HomogenizeSettings,
    reset: PlasticReset,
    stress_limit: Option<f64>,
    cache: &mut Option<SparseLdlt>,
) -> Result<Attempt, HomogenizeError> {
    let full_reset = reset == PlasticReset::Full;
    let t_total = Instant::now();
    let mut timings = HomogenizeTimings::default();
    if state.positions.len() != mesh.vertex_count() {
        return Err(HomogenizeError::StateMismatch {
            given: state.positions.len(),
            expected: mesh.vertex_count(),
        });
    }
    if !state.edges.is_empty() && state.edges.len() != 2 * mesh.edges.len() {
        return Err(HomogenizeError::EdgeUnknownMismatch {
            given: state.edges.len(),
            expected: 2 * mesh.edges.len(),
        });
    }
    if !state.is_finite() {
        return Err(HomogenizeError::NonFiniteState);
    }
    let area = state.projected_area();
    let scale = mesh.lattice.signed_area().abs();
    if !(area > 1e-12 * scale) {
        return Err(HomogenizeError::DegenerateTiling { area });
    }

    // 1. Plastic reset: crease rest angles := current angles.
    let t = Instant::now();
    let config = canonicalize(mesh, state);
    // A folded state symmetric to round-off is made symmetric exactly, and its fluctuations
    // are solved in the symmetry blocks the loads excite (where they pay).
    let hinge_active = settings.crease_model == ResetCreaseModel::Hinge;
    let projected = settings
        .symmetric_solve
        .then(|| {
            symmetric::project(mesh, &config, |e| {
                hinge_active && mesh.edges[e].crease.is_some()
            })
        })
        .flatten();
    let (config, symmetry) = match projected {
        Some((sym, projected)) => (projected, Some(sym)),
        None => (config, None),
    };
    let angles = crease_angles(mesh, &config, settings.bending)?;
    let mut energy = ShellEnergy::with_bending(
        mesh,
        *material,
        settings.crease_model.crease_model(),
        settings.bending,
        Some(&angles),
    )?;
    if full_reset {
        energy.make_stress_free_at(&config)?;
    }
    timings.reset = t.elapsed().as_secs_f64();

    // One system in the folding gauge for the relaxation and the fluctuation Hessian: the
    // latter is the former with the tiling unknowns held (DESIGN §6.4), so both share one
    // sparsity pattern and one symbolic factorization (kept across the reset attempts).
    // The full pattern's symbolic analysis is built when a factorization first needs it: a
    // flat cell in equilibrium needs none to relax and factors only its Hessian's non-zero
    // part.
    let t = Instant::now();
    let force = force_scale(mesh, material);
    let mut system = ShellSystem::new(energy, mesh, Gauge::Folding);
    // The Hessian pattern is built on first use (or found kept for this mesh): here, so that it
    // counts as symbolic work.
    system.pattern();
    timings.symbolic = t.elapsed().as_secs_f64();

    // 2. Relax to equilibrium with the tiling vectors free.
    let t = Instant::now();
    let mut analysis_s = 0.0;
    let (relaxed, relaxation, assembled) = if settings.skip_relaxation {
        (config.clone(), NewtonReport::default(), None)
    } else if let Some((report, at_rest)) = if symmetry.is_some() {
        relax::equilibrium(&mut system, force, &config, &settings.relax)?
    } else {
        relax::flat_equilibrium(&mut system, force, &config, &settings.relax)?
    } {
        (config.clone(), report, Some(at_rest))
    } else {
        // With a stress limit, stop relaxing once the minimum is sure to stay far above it
        // (the curved pleat's creases-only attempt relaxed 9.5e-4 -> 5.8e-4 J over 11 Newton
        // iterations, against a limit of 1.8e-10 J, before being abandoned).
        let relax_settings = NewtonSettings {
            abandon_above: stress_limit.map(|l| STRESSED_MARGIN * l),
            ..settings.relax
        };
        let ta = Instant::now();
        let ldlt = relax::reusable(cache, system.pattern())?;
        analysis_s = ta.elapsed().as_secs_f64();
        match relax::relax_system(&mut system, force, config.clone(), &relax_settings, ldlt) {
            Err(crate::solve::NewtonError::StaysAbove { model_minimum, .. }) => {
                return Ok(Attempt::Stressed(model_minimum));
            }
            r => r?,
        }
    };
    timings.relax = t.elapsed().as_secs_f64() - analysis_s;
    timings.symbolic += analysis_s;
    let relaxation_max_displacement = relaxed
        .positions
        .iter()
        .zip(&config.positions)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);

    // 3. Fluctuation Hessian (tiling fixed, vertex 0 pinned), factorized once: the Hessian
    // Newton assembled at the equilibrium, or assembled here, with the tiling unknowns' rows and
    // columns replaced by a decoupled diagonal block (their right-hand sides are zero, so their
    // solution is zero and the rest is the fluctuation solve).
    let t = Instant::now();
    let reset_energy = system.energy().clone();
    let ndofs = system.dofs().len();
    let (residual_energy, mut hess) = match assembled {
        Some(a) => (a.value, a.hessian),
        None => {
            let mut grad = vec![0.0; ndofs];
            let mut hess = vec![0.0; system.pattern().nnz()];
            let e = system.evaluate(&relaxed, Order::Hessian, &mut grad, Some(&mut hess))?;
            (e.total(), hess)
        }
    };
    timings.assemble = t.elapsed().as_secs_f64();
    if stress_limit.is_some_and(|limit| residual_energy > limit) {
        return Ok(Attempt::Stressed(residual_energy));
    }
    let held = hold_tiling(&system, &mut hess);
    let unknowns = ndofs - held;

    // 4. Macro fields at every corner, right-hand sides -H u_bar (one product with H and the
    // elements across the cell's boundary).
    let t = Instant::now();
    let (rhs, force_size) = fluctuation_rhs(&system, mesh, &relaxed, &hess)?;
    timings.solve = t.elapsed().as_secs_f64();

    // 4a. On a symmetric mesh and folded state: the six solves in the symmetry-adapted
    // subspaces the loads excite (one or two blocks of about 1/|H| of the unknowns each).
    let by_symmetry = match &symmetry {
        Some(sym) => symmetric::solve(
            mesh,
            sym,
            system.dofs(),
            system.pattern(),
            &relaxed,
            &hess,
            (&rhs, &force_size),
        )?,
        _ => Err(symmetric::NotUsed::NotApplicable),
    };
    let (fields, inertia, factor_nnz, symmetry_report, symmetry_fallback) = match by_symmetry {
        Ok(s) => {
            timings.symbolic += s.symbolic_s;
            timings.factorize = s.factorize_s;
            timings.solve += s.solve_s;
            (s.fields, s.inertia, s.factor_nnz, Some(s.report), None)
        }
        Err(why) => {
            let (fields, inertia, nnz) =
                full_solve(&system, cache, &mut hess, held, unknowns, rhs, &mut timings)?;
            let fallback = symmetry.is_some().then(|| why.to_string());
            (fields, inertia, nnz, None, fallback)
        }
    };

    // 5. K_ij = u_i^T H u_j / area with u = u_bar + u_tilde at every corner (paper eq. 20).
    let t = Instant::now();
    let mut kmat = integrate(&system, mesh, &relaxed, &fields)?;
    for i in 0..6 {
        for j in 0..i {
            kmat[i][j] = kmat[j][i];
        }
    }
    // Loads of different characters of the symmetry are uncoupled exactly (the equivariant
    // Hessian pairs nothing across isotypic subspaces): the integration leaves round-off there
    // (the Miura's A_13 came out 5.7e-11 N/m of A_11 = 4.9e5), K takes the zero.
    if let Some(report) = &symmetry_report {
        for (a, first) in report.blocks.iter().enumerate() {
            for second in &report.blocks[a + 1..] {
                for &i in &first.loads {
                    for &j in &second.loads {
                        kmat[i][j] = 0.0;
                        kmat[j][i] = 0.0;
                    }
                }
            }
        }
    }
    let cell_area = relaxed.projected_area();
    for row in kmat.iter_mut() {
        for v in row.iter_mut() {
            *v /= cell_area;
        }
    }
    timings.integrate = t.elapsed().as_secs_f64();
    if kmat.iter().flatten().any(|v| !v.is_finite()) {
        return Err(HomogenizeError::NonFiniteResult);
    }
    timings.total = t_total.elapsed().as_secs_f64();
    Ok(Attempt::Done(Box::new(Homogenized {
        stiffness: PlateStiffness { k: kmat },
        reference_plane_z: relaxed.centroid(mesh).z,
        cell_area,
        relaxed,
        energy: reset_energy,
        relaxation_max_displacement,
        relaxation,
        fluctuation_inertia: inertia,
        fluctuation_unknowns: unknowns,
        factor_nnz,
        symmetry: symmetry_report,
        symmetry_fallback,
        timings,
        reset: if full_reset {
            PlasticReset::Full
        } else {
            PlasticReset::CreasesOnly
        },
        reset_fallback: None,
        residual_energy,
    })))
}

/// The right-hand sides `-H u_bar_k` of the six fluctuation fields (paper eq. 19), for the
/// macro fields u_bar_k of [`macro_displacement`] about the cell centroid, one column per unit
/// strain, on the reduced unknowns of `system`; and per load the size of the terms summed
/// into it, `sqrt(sum over rows of (sum of |terms|)^2)`: the scale of its round-off (a uniform
/// strain of a flat cell has no fluctuation, and its `f` is only that).
///
/// `f_k = -sum_e P_e^T H_e u_bar_k|e` over the elements e (P_e: an element's local unknowns
/// among the reduced ones). With `w_k`, the macro field at each master vertex's position,
/// an element whose corners all sit at their master vertices (lattice offset 0) and carry
/// unknowns has `u_bar_k|e = P_e w_k` exactly, so
/// `f_k = -H w_k - sum_{e special} P_e^T H_e (u_bar_k|e - P_e w_k)`, with `H` the assembled
/// Hessian `hess` (its tiling unknowns held: `w_k` is zero there) and the sum over the few
/// elements across the cell's boundary or at the pinned vertex: one product with `H` and those
/// elements' Hessians instead of every element's (the element loop took 0.15-0.25 s at 21k
/// vertices, mid-edge; the solve stage it is part of went 0.26-0.33 -> 0.11-0.13 s).
fn fluctuation_rhs(
    system: &ShellSystem,
    mesh: &PeriodicMesh,
    relaxed: &CellConfig,
    hess: &[f64],
) -> Result<(faer::Mat<f64>, [f64; 6]), HomogenizeError> {
    let dofs = system.dofs();
    let n = dofs.len();
    let fields = MacroFields::new(system, mesh, relaxed);
    let mut w = vec![[0.0f64; 6]; n];
    for (v, &x) in relaxed.positions.iter().enumerate() {
        if let Some(b) = dofs.vertex_dof(v as u32) {
            for k in 0..6 {
                let u = macro_displacement(k, x - fields.centroid).to_array();
                for (i, u) in u.into_iter().enumerate() {
                    w[b as usize + i][k] = u;
                }
            }
        }
    }
    let (hw, mut sizes) = system.pattern().mul_rows(hess, &w, true);
    let special = |corners: &[crate::mesh::Corner]| {
        corners
            .iter()
            .any(|c| c.offset != [0, 0] || dofs.vertex_dof(c.vertex).is_none())
    };
    // Each chunk lists its rows' terms in element order; the chunks are summed in order (the
    // same bits on every run).
    type Terms = Vec<(usize, [f64; 6], [f64; 6])>;
    let parts = system.energy().fold_hessians_in_chunks_where(
        relaxed,
        RHS_CHUNKS_PER_KIND,
        special,
        Terms::new,
        |terms, corners, slots, h, m| {
            // u_bar_k|e - P_e w_k (at most 6 corners and 3 slots: fixed buffers; the edge
            // unknowns have no macro part).
            let mut d = [[0.0f64; 21]; 6];
            for (k, d) in d.iter_mut().enumerate() {
                fields.fill_macro(corners, k, d);
            }
            for (l, c) in corners.iter().enumerate() {
                if let Some(b) = dofs.vertex_dof(c.vertex) {
                    for i in 0..3 {
                        for (k, d) in d.iter_mut().enumerate() {
                            d[3 * l + i] -= w[b as usize + i][k];
                        }
                    }
                }
            }
            for l in 0..m {
                if let Some(row_dof) = fields.local_dof(corners, slots, l) {
                    let row = &h[l * m..(l + 1) * m];
                    let (mut f, mut a) = ([0.0f64; 6], [0.0f64; 6]);
                    for k in 0..6 {
                        for (h, d) in row.iter().zip(&d[k][..m]) {
                            f[k] += h * d;
                            a[k] += (h * d).abs();
                        }
                    }
                    terms.push((row_dof, f, a));
                }
            }
        },
    )?;
    let mut rhs = faer::Mat::<f64>::zeros(n, 6);
    for (d, hw) in hw.iter().enumerate() {
        for k in 0..6 {
            rhs[(d, k)] = -hw[k];
        }
    }
    for &(d, f, a) in parts.iter().flatten() {
        for k in 0..6 {
            rhs[(d, k)] -= f[k];
            sizes[d][k] += a[k];
        }
    }
    let mut size = [0.0f64; 6];
    for row in &sizes {
        for k in 0..6 {
            size[k] += row[k] * row[k];
        }
    }
    Ok((rhs, size.map(f64::sqrt)))
}

/// The six fluctuation fields from one factorization of the whole fluctuation Hessian `hess`
/// (tiling held): of its non-zero part where that is sparser (a flat, stress-free cell), with
/// the full pattern's analysis otherwise (kept in `cache`). Returns the fields, the inertia
/// of the fluctuation unknowns and the factor's non-zeros; adds to the timings' symbolic,
/// factorize and solve stages.
fn full_solve(
    system: &ShellSystem,
    cache: &mut Option<SparseLdlt>,
    hess: &mut Vec<f64>,
    held: usize,
    unknowns: usize,
    mut rhs: faer::Mat<f64>,
    timings: &mut HomogenizeTimings,
) -> Result<(faer::Mat<f64>, Inertia, usize), HomogenizeError> {
    // A flat, stress-free cell's in-plane and out-of-plane unknowns decouple exactly, and
    // its Hessian's non-zero part factors with a fraction of the fill.
    let t = Instant::now();
    let mut sparser = match cache
        .as_ref()
        .filter(|l| l.pattern().raw() == system.pattern().raw())
    {
        Some(full) => full.sparser_for(hess)?,
        None => SparseLdlt::sparser_of(system.pattern(), hess)?,
    };
    let (ldlt, values) = match &mut sparser {
        Some(s) => {
            let values = s.gather(hess);
            (&mut s.ldlt, values)
        }
        None => (
            relax::reusable(cache, system.pattern())?,
            std::mem::take(hess),
        ),
    };
    timings.symbolic += t.elapsed().as_secs_f64();
    let t = Instant::now();
    let inertia = match ldlt.factorize(&values) {
        Ok(i) => Inertia {
            positive: i.positive.saturating_sub(held),
            ..i
        },
        Err(SolveError::ZeroPivot(_)) => {
            return Err(HomogenizeError::Indefinite {
                inertia: Inertia {
                    positive: 0,
                    negative: 0,
                    zero: unknowns,
                },
            });
        }
        Err(e) => return Err(e.into()),
    };
    if !inertia.is_positive_definite() {
        return Err(HomogenizeError::Indefinite { inertia });
    }
    timings.factorize = t.elapsed().as_secs_f64();
    let t = Instant::now();
    ldlt.solve_in_place(rhs.as_mut())?;
    timings.solve += t.elapsed().as_secs_f64();
    Ok((rhs, inertia, ldlt.factor_nnz()))
}

/// Visits every element with its share of `K * area`: `share[i][j] = u_i^T H_e u_j` with
/// `u = u_bar + u~` at its corners (paper eq. 20; the upper triangle i <= j is filled), and
/// the element's corners and Hessian size (9 membrane, 18 or 21 bending, 12 or 14 crease).
fn for_each_share(
    system: &ShellSystem,
    mesh: &PeriodicMesh,
    relaxed: &CellConfig,
    fluctuation: &faer::Mat<f64>,
    mut visit: impl FnMut(&[crate::mesh::Corner], usize, &[[f64; 6]; 6]),
) -> Result<(), HomogenizeError> {
    let fields = MacroFields::new(system, mesh, relaxed);
    system
        .energy()
        .for_each_hessian(relaxed, |corners, slots, h, n| {
            let share = element_share(&fields, fluctuation, corners, slots, h, n);
            visit(corners, n, &share);
        })?;
    Ok(())
}

/// `K * area` summed over the elements (upper triangle filled, then mirrored): the shares of
/// [`for_each_share`] in parallel, in fixed chunks summed in order.
fn integrate(
    system: &ShellSystem,
    mesh: &PeriodicMesh,
    relaxed: &CellConfig,
    fluctuation: &faer::Mat<f64>,
) -> Result<[[f64; 6]; 6], HomogenizeError> {
    let fields = MacroFields::new(system, mesh, relaxed);
    // The element Hessians of the assembly at `relaxed` (the relaxation's or the fluctuation
    // Hessian's), where the blocks are them.
    let (parts, _) = system.fold_local_hessians_in_chunks(
        relaxed,
        INTEGRATE_CHUNKS_PER_KIND,
        || [[0.0f64; 6]; 6],
        |sum, corners, slots, h, n| {
            let share = element_share(&fields, fluctuation, corners, slots, h, n);
            for i in 0..6 {
                for j in i..6 {
                    sum[i][j] += share[i][j];
                }
            }
        },
    )?;
    let mut kmat = [[0.0f64; 6]; 6];
    for part in &parts {
        for i in 0..6 {
            for j in i..6 {
                kmat[i][j] += part[i][j];
            }
        }
    }
    Ok(kmat)
}

/// Chunks per element kind of the right-hand sides' boundary elements.
const RHS_CHUNKS_PER_KIND: usize = 2;
/// Chunks per element kind of the K integration.
const INTEGRATE_CHUNKS_PER_KIND: usize = 8;

/// One element's share of `K * area` (see [`for_each_share`]): `U^T H_e U` for the six
/// fields `U` (n x 6) at its unknowns, with the six loads innermost (independent sums, which
/// vectorize; a dot product per entry is one chain of dependent additions).
fn element_share(
    fields: &MacroFields<'_>,
    fluctuation: &faer::Mat<f64>,
    corners: &[crate::mesh::Corner],
    slots: &[u32],
    h: &[f64],
    n: usize,
) -> [[f64; 6]; 6] {
    let mut column = [0.0f64; 21];
    let mut u = [[0.0f64; 6]; 21];
    for k in 0..6 {
        fields.fill_macro(corners, k, &mut column);
        for l in 0..n {
            u[l][k] = column[l];
            if let Some(d) = fields.local_dof(corners, slots, l) {
                u[l][k] += fluctuation[(d, k)];
            }
        }
    }
    let mut share = [[0.0f64; 6]; 6];
    for (r, ur) in u[..n].iter().enumerate() {
        let mut hu = [0.0f64; 6];
        for (hv, uc) in h[r * n..(r + 1) * n].iter().zip(&u[..n]) {
            for k in 0..6 {
                hu[k] += hv * uc[k];
            }
        }
        for i in 0..6 {
            for j in i..6 {
                share[i][j] += ur[i] * hu[j];
            }
        }
    }
    share
}

/// The macro displacement fields at an element's corners and the element's reduced unknowns.
struct MacroFields<'a> {
    relaxed: &'a CellConfig,
    dofs: &'a crate::shell::dofs::DofMap,
    centroid: DVec3,
}

impl<'a> MacroFields<'a> {
    fn new(system: &'a ShellSystem, mesh: &PeriodicMesh, relaxed: &'a CellConfig) -> Self {
        Self {
            relaxed,
            dofs: system.dofs(),
            centroid: relaxed.centroid(mesh),
        }
    }

    /// u_bar_k at each corner into `u` (3 entries per corner; the edge slots stay zero).
    fn fill_macro(&self, corners: &[crate::mesh::Corner], k: usize, u: &mut [f64; 21]) {
        for (l, &c) in corners.iter().enumerate() {
            let v = macro_displacement(k, self.relaxed.corner(c) - self.centroid);
            u[3 * l..3 * l + 3].copy_from_slice(&v.to_array());
        }
    }

    /// Reduced unknown of local unknown `l` of an element (points, then edge-unknown slots),
    /// if it is free.
    fn local_dof(&self, corners: &[crate::mesh::Corner], slots: &[u32], l: usize) -> Option<usize> {
        let nc = 3 * corners.len();
        if l < nc {
            self.dofs
                .vertex_dof(corners[l / 3].vertex)
                .map(|b| b as usize + l % 3)
        } else {
            self.dofs.edge_dof(slots[l - nc]).map(|d| d as usize)
        }
    }
}

/// Holds the tiling unknowns of a folding-gauge system's Hessian `hess` (values in its pattern
/// order): their rows and columns are zeroed and their diagonal set to the largest diagonal
/// entry of the rest, so the matrix is the fluctuation Hessian (tiling fixed) beside a
/// decoupled positive block. Returns how many unknowns were held.
fn hold_tiling(system: &ShellSystem, hess: &mut [f64]) -> usize {
    let Some(tiling) = system.dofs().tiling_dofs() else {
        return 0;
    };
    let (col_ptr, row_idx) = system.pattern().raw();
    let n = col_ptr.len() - 1;
    let mut is_held = vec![false; n];
    for t in tiling {
        is_held[t as usize] = true;
    }
    // Each column's rows are sorted and start at the diagonal (lower triangle, every diagonal
    // entry present).
    let diagonal_slot = |c: usize| {
        let k = col_ptr[c];
        (k < col_ptr[c + 1] && row_idx[k] == c).then_some(k)
    };
    let diagonal = (0..n)
        .filter(|&c| !is_held[c])
        .filter_map(diagonal_slot)
        .fold(0.0f64, |m, k| m.max(hess[k].abs()));
    let diagonal = if diagonal > 0.0 { diagonal } else { 1.0 };
    for c in 0..n {
        for k in col_ptr[c]..col_ptr[c + 1] {
            let r = row_idx[k];
            if is_held[c] || is_held[r] {
                hess[k] = if r == c { diagonal } else { 0.0 };
            }
        }
    }
    tiling.len()
}

#[cfg(test)]
mod tests;
