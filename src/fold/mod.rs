//! Folding a flat periodic pattern into its energetically optimal folded state (paper Sec. 4.2,
//! DESIGN §5): crease modes, penalty-driven steps along the chosen mode, and the two baselines
//! of paper Fig. 3 on the same mesh and energy.

pub mod metrics;
pub mod modes;
pub mod objective;
pub mod stability;
pub mod symmetric;
pub mod trajectory;

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::mesh::PeriodicMesh;
use crate::pattern::material::Material;
use crate::shell::assembly::ElementError;
use crate::shell::config::CellConfig;
use crate::shell::dihedral;
use crate::shell::dofs::Gauge;
use crate::shell::energy::{
    BendingModel, CreaseModel, EnergyBuildError, EnergySplit, ShellEnergy, ShellSystem,
};
use crate::shell::objective::{ShellObjective, energy_scale, force_scale};
use crate::shell::{Order, Projection};
use crate::solve::{
    NewtonError, NewtonReport, NewtonSettings, Objective, SparseLdlt, newton_counted,
};
use crate::worker::on_worker;
pub use metrics::{StrainStats, folding_magnitude_deg};
pub use modes::{CreaseMode, ModeError, crease_modes, crease_modes_at_rest, crease_modes_with};
use objective::{StepObjective, crease_functional};

/// How the fold is driven.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum FoldMethod {
    /// Paper eq. 8: one penalty on progress along the crease mode, energy free otherwise.
    #[default]
    CreaseMode,
    /// Baseline (a): every crease pulled to a target angle of growing magnitude with its M/V sign.
    TargetAngles,
    /// Baseline (b): every crease pulled to its own target taken from the crease mode.
    ModalTargets,
}

/// Bound on the first fold step's smallest shift, as a share of the cell's soft plate
/// curvature per vertex ([`soft_plate_curvature`]).
///
/// The first step leaves the flat state, whose mechanisms make the Hessian singular; Newton
/// shifts it by `min_shift * max|H_ii|` (and more, x10 at a time, where that is not positive
/// definite). The shift also damps the step along every direction softer than it, as a
/// Levenberg-Marquardt term does, and the damping picks the branch: a modified factorization
/// that left the soft directions undamped (every pivot below the shift raised to it, the rest
/// untouched) changed the fold of 3 of 27 shipped patterns (two took other paths, one failed).
/// But `max|H_ii|` grows as the mesh is refined (1.6e7, 4.2e7 and 8.7e7 J/m^2 at 986, 5,034
/// and 21,410 vertices of the uniform Miura-ori cell, about N_v^0.54: the bending of the finest
/// elements), while the soft modes' curvature per vertex falls as 1 / N_v; measured against
/// them the damping grew as N_v^1.5, and the 21k-vertex first step took 7 factorizations for
/// the 3 of a 5k one.
///
/// With the smallest shift at most 1 % of the soft curvature the damping stops growing once
/// the mesh is finer than the shipped defaults. At every shipped pattern's default mesh
/// (712-1,508 vertices) 1e-9 max|H_ii| is 0.25-0.87 % of the soft curvature, below this bound,
/// so those folds are unchanged.
pub const FIRST_STEP_DAMPING: f64 = 1e-2;

/// Curvature scale per vertex of the cell's softest plate-bending mode, D (2 pi / L)^4 A / N_v
/// \[J/m^2\], with A the cell area, L = sqrt(A), D the bending modulus and N_v the mesh's
/// vertices: the mode w = sin(2 pi x / L) stores D / 4 (2 pi / L)^4 A per unit amplitude
/// squared (plate energy D / 2 (w'')^2 over the cell), so this is twice its curvature, shared
/// by the vertices. A scale for the crease modes of Sec. 4.2 (not their eigenvalue) that falls
/// as 1 / N_v under refinement, as the modes' curvature per vertex does.
pub fn soft_plate_curvature(mesh: &PeriodicMesh, material: &Material) -> f64 {
    let area = mesh.lattice.signed_area().abs();
    let wavenumber = 2.0 * std::f64::consts::PI / area.sqrt();
    material.bending_modulus() * wavenumber.powi(4) * area / mesh.vertex_count().max(1) as f64
}

/// A crease mode at least this symmetric (fraction in the symmetric subspace) is projected onto
/// it on a symmetric mesh before folding.
pub const NEARLY_SYMMETRIC_MODE: f64 = 0.99;

/// Which branch a fold on a symmetric mesh follows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Branch {
    /// Whatever Newton finds from the previous state (on a symmetric mesh a symmetric path
    /// stays symmetric until round-off grows along an unstable direction).
    #[default]
    Free,
    /// Keep the path symmetric: the crease mode is averaged over the group and every
    /// accepted state is projected onto the symmetric states ([`symmetric::StateSymmetry`]).
    Symmetric,
}

/// Settings of a fold.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FoldSettings {
    /// Driving method.
    pub method: FoldMethod,
    /// Stop when the folding magnitude (RMS crease angle) reaches this \[deg\].
    pub target_magnitude_deg: f64,
    /// Most folding steps.
    pub max_steps: usize,
    /// How many smallest eigenmodes to compute (paper: a fixed number).
    pub mode_count: usize,
    /// Which crease mode to follow, by rank of agreement with the M/V assignment (0 = best).
    pub mode: usize,
    /// Step size s of d_beta = s |c|^2 (paper eq. 8, s = 30); with c scaled to an RMS of
    /// 1 mrad this advances the crease angles by about s mrad per step.
    pub step_scale: f64,
    /// Penalty coefficient k_p (paper: 1), in units of the reference stiffness
    /// 1e-4 E h L^2 / |c|^4, so that a shortfall of one unit of s costs 1e-4 E h L^2 / 2.
    pub penalty: f64,
    /// Crease rotational stiffness during folding \[N m/(m rad)\] (0: free creases).
    pub crease_stiffness: f64,
    /// The facets' bending operator while folding. With mid-edge the edge unknowns are
    /// minimized with the positions in every step and the crease modes are computed with them
    /// massless. The default stays the paper's operator for folding: folded with mid-edge to
    /// 30 deg, the four-fold curved squares reach a state with less peak strain (1.07 % against
    /// 1.42 %) that is not four-fold symmetric (K off tetragonal by 5.5 % in A, 16 % in D,
    /// against 1.4 % and 2.1 %, whichever operator homogenizes it). Whether that is a physical
    /// symmetry breaking (free crease edges let the facets bend more easily) or an artifact
    /// (a triangle with two free crease-side normals is nearly free in bending) is open.
    pub bending: BendingModel,
    /// Baseline target springs, in units of D / L \[N m/(m rad)\] (D the plate modulus, L the
    /// cell size).
    pub baseline_stiffness: f64,
    /// Element Hessian projection for the Newton steps.
    pub projection: Projection,
    /// Newton settings of each step; `gradient_tolerance` is relative to E h L.
    pub newton: NewtonSettings,
    /// Halve the step at most this many times when Newton fails, before giving up.
    pub max_step_halvings: usize,
    /// When every halving has failed, one last try of the whole step with this many Newton
    /// iterations (0: none; below `newton.max_iterations`: none): a sheet that snaps to a
    /// lower branch needs many iterations to get there (Origami Simulator's Huffman
    /// rectangular weave at its default mesh, 16.38 -> 20.31 deg: 95, its elastic energy
    /// falling from 3.24e-3 to 1.46e-3 J, the membrane part from 1.65e-3 to 6.1e-4 J). A step
    /// it converges is recorded as a [`Snap`].
    pub snap_iterations: usize,
    /// Refine the last step so the fold lands on the target magnitude (within 0.05 deg).
    pub land_on_target: bool,
    /// Branch on a symmetric mesh (ignored on other meshes, except that `Symmetric` is an
    /// error there).
    pub branch: Branch,
    /// Renew the crease mode every this many steps (0: never, the flat-state mode throughout;
    /// DESIGN §5.1): the crease modes at the current state, free creases, and the one with the
    /// largest overlap with the mode followed so far, oriented to the same sign.
    pub renew_every: usize,
    /// Count the negative eigenvalues of the step's constrained Hessian after every step (a
    /// Sturm count from one more factorization; on by itself with `Branch::Symmetric`).
    pub watch_stability: bool,
    /// Start each step's Newton iteration from the secant predictor
    /// x_n + (s / s_prev) (x_n - x_{n-1}) instead of x_n (from the second step on).
    pub predictor: bool,
    /// Newton on the crease-mode step includes the penalty's curvature term w r Hess(Phi)
    /// (exact Newton, quadratic convergence; indefinite parts are shifted away) instead of the
    /// Gauss-Newton Hessian.
    pub exact_penalty_hessian: bool,
}

impl Default for FoldSettings {
    fn default() -> Self {
        Self {
            method: FoldMethod::CreaseMode,
            target_magnitude_deg: 60.0,
            max_steps: 200,
            mode_count: 6,
            mode: 0,
            step_scale: 30.0,
            penalty: 1.0,
            crease_stiffness: 0.0,
            bending: BendingModel::Paper,
            baseline_stiffness: 1e4,
            projection: Projection::None,
            newton: NewtonSettings {
                gradient_tolerance: 1e-9,
                max_iterations: 60,
                // The flat state's mechanisms need the shift on the first iteration (smaller,
                // the first step of the sheared curved Miura-ori lands far off and Newton
                // wanders); later ones do better without it: a shift truncates every step
                // along directions softer than it (refinement barely corrects them). With
                // 1e-9 throughout the first step of the uniform 21k-vertex Miura took 12
                // iterations and 7 factorizations and stopped at 4e-10 J; with 1e-11
                // throughout 7 and 3 at 3e-20 J.
                min_shift: 1e-9,
                min_shift_floor: Some(1e-11),
                reuse_factorization: true,
                // A reused factorization's step is taken unrefined, so it needs the gradient
                // alone (no Hessian assembly); the contraction test refactors where that step
                // falls short. On the uniform Miura-ori to 60 deg (paper operator), against 2
                // refinement steps: 21k vertices 23.9 -> 17.5 s, 1k 0.57 -> 0.47 s, with 1.09
                // -> 1.11 factorizations per step.
                reuse_refinement_steps: 0,
                refinement_tolerance: 1e-3,
                ..NewtonSettings::default()
            },
            max_step_halvings: 6,
            snap_iterations: 400,
            land_on_target: true,
            branch: Branch::Free,
            renew_every: 0,
            watch_stability: false,
            predictor: true,
            exact_penalty_hessian: false,
        }
    }
}

/// What one accepted step reached.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FoldStep {
    /// Step number (0 = the flat start).
    pub step: usize,
    /// Folding magnitude: RMS crease angle \[deg\].
    pub fold_magnitude_deg: f64,
    /// Progress beta = c^T theta of the crease mode \[rad^2 scale of c\].
    pub beta: f64,
    /// Elastic energy split \[J\] (the crease part is the crease springs', zero for free creases).
    pub energy: EnergySplit,
    /// Energy of the driving penalty \[J\] (not elastic).
    pub penalty_energy: f64,
    /// Membrane strain statistics.
    pub strain: StrainStats,
    /// Newton iterations of the step (all tries).
    pub newton_iterations: usize,
    /// Step size scale used (s after any halvings and landing refinement).
    pub step_scale: f64,
    /// Wall time of the step \[s\].
    pub time_s: f64,
    /// On a symmetric mesh, the largest distance between the state and its image under a
    /// group element, before any projection \[m\] (`None` on other meshes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub asymmetry: Option<f64>,
    /// Negative eigenvalues of the constrained step Hessian `H + k_p (J^T c)(J^T c)^T` at the
    /// accepted state (with `watch_stability`): a change marks a bifurcation (or a limit point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub negative_eigenvalues: Option<usize>,
}

/// Why a fold stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The target folding magnitude was reached.
    ReachedMagnitude,
    /// The step limit was reached first.
    StepLimit,
    /// The observer asked to stop.
    Cancelled,
    /// A step failed even after halving ([`FoldError::StepFailed`] holds why); the outcome
    /// holds every step before it.
    StepFailed,
}

/// A finished (or stopped) fold.
#[derive(Clone, Debug)]
pub struct FoldOutcome {
    /// The ranked crease modes at the flat state.
    pub modes: Vec<CreaseMode>,
    /// The rank of the mode followed.
    pub chosen_mode: usize,
    /// Per-step statistics, step 0 first.
    pub steps: Vec<FoldStep>,
    /// The states, step 0 (flat) first.
    pub states: Vec<CellConfig>,
    /// Why it stopped.
    pub stop: StopReason,
    /// Total wall time \[s\].
    pub time_s: f64,
    /// Seconds in numeric factorizations and solves (the floor of the Newton iterations).
    pub linear_solve_s: f64,
    /// Numeric factorizations done.
    pub factorizations: usize,
    /// Where the count of negative eigenvalues of the constrained Hessian rose along the path
    /// (with `watch_stability`).
    pub bifurcations: Vec<Bifurcation>,
    /// Where the free branch left the symmetric states (on a symmetric mesh): a departure
    /// need not show as a rise of the negative-eigenvalue count at the accepted states (the
    /// path can cross the bifurcation inside one step and land on the stable branch).
    pub departures: Vec<Departure>,
    /// Mode renewals (with `renew_every`).
    pub renewals: Vec<Renewal>,
    /// Steps that converged only in the last, long try ([`FoldSettings::snap_iterations`]).
    pub snaps: Vec<Snap>,
    /// Seconds spent in the steps' numeric factorizations (part of `linear_solve_s`).
    pub factorize_s: f64,
    /// Seconds spent in the steps' triangular solves (part of `linear_solve_s`).
    pub solve_s: f64,
    /// Seconds spent assembling the steps' gradients and Hessians.
    pub assembly_s: f64,
    /// Seconds from the start to the flat step 0: crease modes and the fold system's setup.
    pub modes_s: f64,
    /// The setup that every step shares: the free-crease and fold systems' element plans,
    /// Hessian patterns and symbolic factorizations. The flat state's modes (their assembly,
    /// factorizations and Lanczos solves) run beside the symbolic factorization where they
    /// factor only the Hessian's non-zero part, so `modes_s - setup_s` is what the modes add
    /// to the setup, not their own time.
    pub setup_s: f64,
}

/// One renewal of the crease mode along the path.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Renewal {
    /// The step that starts with the renewed mode.
    pub step: usize,
    /// Folding magnitude there \[deg\].
    pub magnitude_deg: f64,
    /// Cosine (length-weighted) between the renewed and the previous mode.
    pub overlap: f64,
    /// Index of the eigenpair it came from (as ranked at that state).
    pub rank: usize,
}

/// A rise of the negative-eigenvalue count of the constrained step Hessian between two steps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bifurcation {
    /// The first step with the higher count.
    pub step: usize,
    /// Folding magnitude of the step before \[deg\].
    pub from_deg: f64,
    /// Folding magnitude of that step \[deg\].
    pub to_deg: f64,
    /// Negative eigenvalues before and after.
    pub negative: [usize; 2],
    /// The fraction of the critical mode (the eigenvector nearest zero, by inverse iteration)
    /// in the symmetric subspace: near 1 a symmetric mode (a limit point of the symmetric
    /// path), near 0 a symmetry-breaking one (`None` without a symmetric mesh).
    pub symmetric_fraction: Option<f64>,
    /// On the free branch, the side of the symmetry-breaking mode the fold left to (+1 or
    /// -1, the lower penalized energy after a kick of [`BRANCH_KICK`] of the cell size);
    /// `None` when it stayed (symmetric mode, or the symmetric branch).
    pub followed: Option<i8>,
}

/// Where a fold on the free branch left the symmetric states: the first accepted state whose
/// distance to its images under the group exceeds [`DEPARTURE_ASYMMETRY`] of the cell size,
/// after one within it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Departure {
    /// The first step off the symmetric states.
    pub step: usize,
    /// Folding magnitude of the step before \[deg\].
    pub from_deg: f64,
    /// Folding magnitude of that step \[deg\].
    pub to_deg: f64,
    /// Its largest vertex distance to its images under the group over the cell size
    /// (sqrt of the cell area) \[-\].
    pub asymmetry: f64,
}

/// A step that converged only in the long last try after every halving failed: the sheet left
/// its branch for another (a snap-through), which the path does not follow continuously.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snap {
    /// The step.
    pub step: usize,
    /// Folding magnitude of the step before \[deg\].
    pub from_deg: f64,
    /// Folding magnitude of that step \[deg\].
    pub to_deg: f64,
    /// Elastic energy (membrane + bending + crease) of the step before and of that step \[J\].
    pub energy_j: [f64; 2],
    /// Newton iterations of the long try.
    pub newton_iterations: usize,
}

impl std::fmt::Display for Snap {
    /// One line: "snap-through at step 12: 16.38 -> 20.31 deg, elastic energy ... J (...)".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "snap-through at step {}: {:.2} -> {:.2} deg, elastic energy {:.4e} -> {:.4e} J (converged only in a last try of {} Newton iterations: the sheet left its branch for another)",
            self.step,
            self.from_deg,
            self.to_deg,
            self.energy_j[0],
            self.energy_j[1],
            self.newton_iterations
        )
    }
}

/// A state farther than this (over the cell size) from its images under the group is off the
/// symmetric states: symmetric folds on symmetric meshes stay within about 1e-8 (round-off
/// grown over a trajectory: the Miura's 60 deg state 3.9e-8 at 15,508 vertices), a departed
/// one is off by a visible fraction of the cell.
pub const DEPARTURE_ASYMMETRY: f64 = 1e-5;

/// Size of the kick along a symmetry-breaking critical mode on the free branch (largest vertex
/// displacement over the cell size); the next Newton step settles on the branch.
pub const BRANCH_KICK: f64 = 1e-3;

impl FoldOutcome {
    /// The magnitude bracket \[deg\] of the first departure from the symmetric states, if the
    /// free branch left them.
    pub fn first_departure_deg(&self) -> Option<[f64; 2]> {
        self.departures.first().map(|d| [d.from_deg, d.to_deg])
    }

    /// An outcome with these modes, steps and states, and no time, factorization, bifurcation,
    /// departure or renewal recorded yet.
    pub fn new(
        modes: Vec<CreaseMode>,
        chosen_mode: usize,
        steps: Vec<FoldStep>,
        states: Vec<CellConfig>,
        stop: StopReason,
    ) -> Self {
        Self {
            modes,
            chosen_mode,
            steps,
            states,
            stop,
            time_s: 0.0,
            linear_solve_s: 0.0,
            factorizations: 0,
            bifurcations: Vec::new(),
            departures: Vec::new(),
            renewals: Vec::new(),
            snaps: Vec::new(),
            factorize_s: 0.0,
            solve_s: 0.0,
            assembly_s: 0.0,
            modes_s: 0.0,
            setup_s: 0.0,
        }
    }

    /// The last state.
    pub fn last_state(&self) -> &CellConfig {
        self.states.last().expect("a fold has its flat state")
    }

    /// The last step's statistics.
    pub fn last_step(&self) -> &FoldStep {
        self.steps.last().expect("a fold has its flat step")
    }
}

/// Why one folding step failed (its last try).
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    /// Newton did not converge (or could not evaluate the step's objective).
    #[error(transparent)]
    Newton(#[from] NewtonError),
    /// A crease angle or the energy could not be evaluated at the new state.
    #[error(transparent)]
    Element(#[from] ElementError),
}

/// Why a fold failed.
#[derive(Debug, thiserror::Error)]
pub enum FoldError {
    /// A setting is out of its range.
    #[error("fold settings: {name} = {value} {requirement}")]
    Settings {
        /// The setting (field of [`FoldSettings`]).
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The symbolic factorization of the step Hessian failed.
    #[error("symbolic factorization of the fold system: {0}")]
    Symbolic(#[source] crate::solve::SolveError),
    /// Rest data could not be built.
    #[error(transparent)]
    Build(#[from] EnergyBuildError),
    /// The crease modes could not be computed.
    #[error(transparent)]
    Modes(#[from] ModeError),
    /// The symmetric branch was asked on a mesh without symmetry, or the mesh's symmetry does
    /// not act on its states (a bug).
    #[error("{0}")]
    NotSymmetric(String),
    /// The requested mode rank does not exist.
    #[error("mode {requested} requested, only {available} crease modes were found")]
    NoSuchMode {
        /// Requested rank.
        requested: usize,
        /// Modes found.
        available: usize,
    },
    /// A step failed even after halving; the outcome holds every step before it.
    #[error("folding step {step} failed after {halvings} step halvings: {source}{}", peak_text(.peak_strain, .outcome))]
    StepFailed {
        /// The step that failed.
        step: usize,
        /// Halvings tried.
        halvings: usize,
        /// Why the last try failed.
        source: StepError,
        /// Where the membrane strain peaks in the last good state (where to look first: a
        /// fold the sheet cannot follow without stretching strains it most there).
        peak_strain: Option<StrainPeak>,
        /// The fold up to the last good state.
        outcome: Box<FoldOutcome>,
    },
}

/// The fold angle of every crease edge, in the system's crease-edge order.
fn crease_angles(system: &ShellSystem, config: &CellConfig) -> Result<Vec<f64>, ElementError> {
    (0..system.crease_edges().len())
        .map(|i| {
            dihedral::angle(&config.corners(system.crease_stencil(i))).map_err(|source| {
                ElementError {
                    kind: "crease angle",
                    element: system.crease_edges()[i] as usize,
                    source,
                }
            })
        })
        .collect()
}

/// Folds a flat pattern from its flat state. `observer` sees every accepted step and the state
/// it reached; returning `false` stops the fold (reported as [`StopReason::Cancelled`]). Each
/// step runs on a rayon worker thread ([`on_worker`]) and `observer` on the calling thread
/// between steps, so an observer that waits (a paused app) holds none of the pool's threads.
pub fn fold(
    mesh: &PeriodicMesh,
    material: &Material,
    settings: &FoldSettings,
    observer: &mut dyn FnMut(&FoldStep, &CellConfig) -> bool,
) -> Result<FoldOutcome, FoldError> {
    let t_total = Instant::now();
    let s = settings;
    let bad = |name, value, requirement| {
        Err(FoldError::Settings {
            name,
            value,
            requirement,
        })
    };
    if !(s.target_magnitude_deg > 0.0 && s.target_magnitude_deg < 180.0) {
        return bad(
            "target_magnitude_deg",
            s.target_magnitude_deg,
            "must lie in (0, 180) degrees",
        );
    }
    if !(s.step_scale > 0.0 && s.step_scale.is_finite()) {
        return bad("step_scale", s.step_scale, "must be positive and finite");
    }
    if !(s.penalty > 0.0 && s.penalty.is_finite()) {
        return bad("penalty", s.penalty, "must be positive and finite");
    }
    if s.mode_count == 0 {
        return bad("mode_count", 0.0, "must be at least 1");
    }
    if s.max_steps == 0 {
        return bad("max_steps", 0.0, "must be at least 1");
    }
    if !(s.crease_stiffness >= 0.0 && s.crease_stiffness.is_finite()) {
        return bad(
            "crease_stiffness",
            s.crease_stiffness,
            "must be finite and >= 0",
        );
    }

    // Crease modes at the flat state, with free creases (paper Sec. 4.2).
    let flat = CellConfig::flat(mesh);
    let free = ShellEnergy::free_creases_with(mesh, *material, s.bending)?;
    let mut free_system = ShellSystem::new(free, mesh, Gauge::Folding);
    if free_system.crease_edges().is_empty() {
        return Err(ModeError::NoCreases.into());
    }
    // One symbolic factorization for the steps (the patterns agree, as they do for free
    // creases). The flat state's modes factor only the Hessian's non-zero part, so they run
    // beside its analysis (nested dissection is one thread's work); where that part is not
    // sparse enough they follow it, on the full factorization.
    let pattern = free_system.pattern().clone();
    let setup_start = t_total.elapsed().as_secs_f64();
    let (analysed, at_rest) = rayon::join(
        || {
            let t = Instant::now();
            SparseLdlt::new(pattern).map(|l| (l, t.elapsed().as_secs_f64()))
        },
        || crease_modes_at_rest(mesh, &mut free_system, &flat, s.mode_count),
    );
    let (mut ldlt, analysis_s) = analysed.map_err(FoldError::Symbolic)?;
    let mut setup_s = setup_start + analysis_s;
    let modes = match at_rest? {
        Some(modes) => modes,
        None => crease_modes_with(mesh, &mut free_system, &flat, s.mode_count, &mut ldlt)?,
    };
    let mode = modes.get(s.mode).ok_or(FoldError::NoSuchMode {
        requested: s.mode,
        available: modes.len(),
    })?;
    let mut c = mode.c.clone();

    // The energy the fold runs on.
    let l_cell = mesh.lattice.signed_area().abs().sqrt();
    let (model, driving_hinges) = match s.method {
        FoldMethod::CreaseMode => (
            CreaseModel::Hinge {
                stiffness: s.crease_stiffness,
            },
            false,
        ),
        _ => (
            CreaseModel::Hinge {
                stiffness: s.crease_stiffness
                    + s.baseline_stiffness * material.bending_modulus() / l_cell,
            },
            true,
        ),
    };
    let t_setup = Instant::now();
    let mut energy = ShellEnergy::with_bending(mesh, *material, model, s.bending, None)?;
    energy.projection = s.projection;
    let membrane_rest = energy.membrane_rest().to_vec();
    let mut system = ShellSystem::new(energy, mesh, Gauge::Folding);
    if system.pattern().raw() != ldlt.pattern().raw() {
        ldlt = SparseLdlt::new(system.pattern().clone()).map_err(FoldError::Symbolic)?;
    }
    setup_s += t_setup.elapsed().as_secs_f64();
    let edges = system.crease_edges().to_vec();
    let state_symmetry = match &mesh.symmetry {
        Some(g) => {
            Some(symmetric::StateSymmetry::kept(mesh, g, &edges).map_err(FoldError::NotSymmetric)?)
        }
        None => None,
    };
    if s.branch == Branch::Symmetric && state_symmetry.is_none() {
        return Err(FoldError::NotSymmetric(
            "the symmetric branch needs a symmetric mesh (the pattern has no symmetry, or --no-symmetric-mesh)".into(),
        ));
    }
    // On a symmetric mesh a mode that is symmetric but for round-off or the eigensolver's shift
    // (a mechanism's shifted assignment response sees the gauge-fixed mass, which breaks the
    // group) is made exactly symmetric, so that only round-off or an instability can break the
    // symmetry; the symmetric branch averages whatever mode it is given.
    if let Some(sym) = &state_symmetry
        && (s.branch == Branch::Symmetric || sym.symmetric_fraction(&c) > NEARLY_SYMMETRIC_MODE)
    {
        c = sym.symmetrize_crease(&c);
    }
    let mut modes = modes;
    if let Some(sym) = &state_symmetry {
        for m in &mut modes {
            m.symmetric_fraction = Some(sym.symmetric_fraction(&m.c));
        }
    }
    let watch = s.watch_stability || s.branch == Branch::Symmetric;
    let mut last_negative: Option<usize> = None;
    let lengths: Vec<f64> = edges
        .iter()
        .map(|&e| {
            let ed = mesh.edges[e as usize];
            (mesh.rest_corner(ed.ends[1]) - mesh.rest_corner(ed.ends[0])).length()
        })
        .collect();
    // Mesh edge -> position in the crease-edge list (baselines set hinge targets by edge).
    let index: std::collections::HashMap<u32, usize> =
        edges.iter().enumerate().map(|(i, &e)| (e, i)).collect();
    let signs: Vec<f64> = edges
        .iter()
        .map(|&e| mesh.edges[e as usize].crease.unwrap().assignment.sign())
        .collect();
    let mut c2: f64 = c.iter().map(|x| x * x).sum();
    let k_ref = 1e-4 * energy_scale(mesh, material);
    let mut weight = s.penalty * k_ref / (c2 * c2);
    let newton_settings = NewtonSettings {
        gradient_tolerance: s.newton.gradient_tolerance * force_scale(mesh, material),
        ..s.newton
    };

    let elastic = |system: &mut ShellSystem, x: &CellConfig| -> Result<EnergySplit, ElementError> {
        system.evaluate(x, Order::Energy, &mut [], None)
    };
    let mut outcome = FoldOutcome {
        modes_s: t_total.elapsed().as_secs_f64(),
        setup_s,
        ..FoldOutcome::new(
            modes.clone(),
            s.mode,
            vec![FoldStep {
                step: 0,
                ..Default::default()
            }],
            vec![flat.clone()],
            StopReason::StepLimit,
        )
    };
    observer(&outcome.steps[0], &flat);
    let mut x = flat;
    // The state before `x` and the step scale that led from it to `x` (for the predictor).
    let mut previous: Option<(CellConfig, f64)> = None;
    // The baselines' target parameter (growing by s mrad per step).
    let mut target_t = 0.0;
    for step in 1..=s.max_steps {
        // The step's work runs on a rayon worker (its many short parallel loops then cost no
        // wake-up of this thread; see `crate::worker`), the observer here, between steps.
        let record = on_worker(|| -> Result<FoldStep, FoldError> {
            let t_step = Instant::now();
            let m_prev = outcome.last_step().fold_magnitude_deg;
            if s.method == FoldMethod::CreaseMode
                && s.renew_every > 0
                && step > 1
                && (step - 1) % s.renew_every == 0
            {
                let renewed = crease_modes(mesh, &mut free_system, &x, s.mode_count)
                    .map_err(FoldError::Modes)?;
                let dot = |a: &[f64], b: &[f64]| -> f64 {
                    a.iter()
                        .zip(b)
                        .zip(&lengths)
                        .map(|((x, y), l)| x * y * l)
                        .sum()
                };
                let norm = |a: &[f64]| dot(a, a).sqrt();
                let best = renewed
                    .iter()
                    .map(|m| {
                        let mut cm = m.c.clone();
                        if let Some(sym) = &state_symmetry
                            && (s.branch == Branch::Symmetric
                                || sym.symmetric_fraction(&cm) > NEARLY_SYMMETRIC_MODE)
                        {
                            cm = sym.symmetrize_crease(&cm);
                        }
                        let o = dot(&cm, &c) / (norm(&cm) * norm(&c)).max(f64::MIN_POSITIVE);
                        (o, m.rank, cm)
                    })
                    .max_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
                if let Some((o, rank, mut cm)) = best {
                    if o < 0.0 {
                        for v in cm.iter_mut() {
                            *v = -*v;
                        }
                    }
                    // Keep the RMS of the previous mode, so the step size means the same.
                    let scale = norm(&c) / norm(&cm).max(f64::MIN_POSITIVE);
                    c = cm.into_iter().map(|v| v * scale).collect();
                    c2 = c.iter().map(|x| x * x).sum();
                    weight = s.penalty * k_ref / (c2 * c2);
                    outcome.renewals.push(Renewal {
                        step,
                        magnitude_deg: m_prev,
                        overlap: o.abs(),
                        rank,
                    });
                }
            }
            let mut scale = s.step_scale;
            let mut halvings = 0;
            let mut newton_iterations = 0;
            let mut landing_tries = 0;
            let mut snapped = false;
            // Only the flat state's mechanisms need the larger first shift, its scale bounded so
            // that it is at most `FIRST_STEP_DAMPING` of the soft plate curvature; a later step
            // starts at the floor of the shift schedule.
            let mut step_newton = match (step, newton_settings.min_shift_floor) {
                (1, _) if newton_settings.min_shift > 0.0 => NewtonSettings {
                    max_shift_scale: Some(
                        (FIRST_STEP_DAMPING * soft_plate_curvature(mesh, material)
                            / newton_settings.min_shift)
                            .min(newton_settings.max_shift_scale.unwrap_or(f64::INFINITY)),
                    ),
                    ..newton_settings
                },
                (1, _) | (_, None) => newton_settings,
                (_, Some(floor)) => NewtonSettings {
                    min_shift: floor.min(newton_settings.min_shift),
                    ..newton_settings
                },
            };
            // `reached`: the elastic energy split at `x_new`, where the step's last evaluation
            // gave it.
            let (x_new, penalty_energy, m_new, scale_used, reached) = loop {
                // One try of this step with step scale `scale`, from the predicted state.
                let start = match &previous {
                    Some((xp, sp)) if s.predictor => {
                        let p = x.extrapolate(xp, scale / sp);
                        if p.is_finite() { p } else { x.clone() }
                    }
                    _ => x.clone(),
                };
                // The try's work, counted whether it converges or not.
                let mut rep = NewtonReport::default();
                let attempt = match s.method {
                    FoldMethod::CreaseMode => {
                        let phi_n = crease_functional(&system, &x, &c)
                            .map_err(|e| step_failed(mesh, t_total, step, 0, e.into(), &outcome))?;
                        let target = phi_n + scale * 1e-3 * c2 / crate::fold::modes::MODE_RMS;
                        let mut obj = StepObjective::new(&mut system, &c, weight, target);
                        obj.exact_penalty_hessian = s.exact_penalty_hessian;
                        newton_counted(&mut obj, start, &mut ldlt, &step_newton, &mut rep).map(
                            |xn| {
                                let r = crease_functional(obj.system, &xn, &c).unwrap_or(f64::NAN)
                                    - target;
                                // Newton's last evaluation is at the state it returns.
                                (xn, 0.5 * weight * r * r, Some(obj.last_split))
                            },
                        )
                    }
                    FoldMethod::TargetAngles | FoldMethod::ModalTargets => {
                        let t = target_t + scale * 1e-3;
                        let method = s.method;
                        system.energy_mut().set_hinge_rest_angles(|e| {
                            let i = index[&e];
                            match method {
                                FoldMethod::TargetAngles => signs[i] * t,
                                _ => t * c[i] / crate::fold::modes::MODE_RMS,
                            }
                        });
                        let mut obj = ShellObjective {
                            system: &mut system,
                        };
                        let r = newton_counted(&mut obj, start, &mut ldlt, &step_newton, &mut rep);
                        r.map(|xn| {
                            let split = elastic(&mut system, &xn).ok();
                            (xn, split.map_or(0.0, |e| e.crease), split)
                        })
                    }
                };
                outcome.linear_solve_s += rep.linear_solve_s;
                outcome.factorizations += rep.factorizations;
                outcome.factorize_s += rep.factorize_s;
                outcome.solve_s += rep.solve_s;
                outcome.assembly_s += rep.assembly_s;
                match attempt {
                    Ok((xn, pen, split)) => {
                        newton_iterations += rep.iterations;
                        let angles = crease_angles(&system, &xn).map_err(|e| {
                            step_failed(mesh, t_total, step, halvings, e.into(), &outcome)
                        })?;
                        let m = folding_magnitude_deg(&lengths, &angles);
                        let over = m - s.target_magnitude_deg;
                        if s.land_on_target && over > 0.05 && landing_tries < 4 && m > m_prev {
                            // Secant on the step scale towards the target magnitude.
                            let f =
                                ((s.target_magnitude_deg - m_prev) / (m - m_prev)).clamp(0.05, 1.0);
                            scale *= f;
                            landing_tries += 1;
                            continue;
                        }
                        break (xn, pen, m, scale, split);
                    }
                    Err(e) => {
                        if halvings >= s.max_step_halvings
                            && !snapped
                            && s.snap_iterations > step_newton.max_iterations
                        {
                            // The whole step once more, with room to reach another branch.
                            snapped = true;
                            step_newton.max_iterations = s.snap_iterations;
                            scale = s.step_scale;
                            continue;
                        }
                        if halvings >= s.max_step_halvings {
                            return Err(step_failed(
                                mesh,
                                t_total,
                                step,
                                halvings,
                                e.into(),
                                &outcome,
                            ));
                        }
                        halvings += 1;
                        scale *= 0.5;
                    }
                }
            };
            if driving_hinges {
                target_t += scale_used * 1e-3;
            }
            let asymmetry = state_symmetry.as_ref().map(|sym| sym.asymmetry(&x_new));
            if s.branch == Branch::Free
                && let Some(a) = asymmetry
            {
                let before = outcome
                    .steps
                    .last()
                    .and_then(|r| r.asymmetry)
                    .unwrap_or(0.0);
                if a > DEPARTURE_ASYMMETRY * l_cell && before <= DEPARTURE_ASYMMETRY * l_cell {
                    outcome.departures.push(Departure {
                        step,
                        from_deg: m_prev,
                        to_deg: m_new,
                        asymmetry: a / l_cell,
                    });
                }
            }
            let (x_new, reached) = match (&state_symmetry, s.branch) {
                (Some(sym), Branch::Symmetric) => (sym.symmetrize(&x_new), None),
                _ => (x_new, reached),
            };
            let mut kicked: Option<CellConfig> = None;
            let negative_eigenvalues = if watch && s.method == FoldMethod::CreaseMode {
                let phi_n = crease_functional(&system, &x_new, &c).unwrap_or(0.0);
                let mut obj = StepObjective::new(&mut system, &c, weight, phi_n);
                match stability::constrained_inertia(&mut obj, &x_new, &mut ldlt) {
                    Ok(st) => {
                        outcome.factorizations += 1;
                        if let Some(prev) = last_negative
                            && st.negative > prev
                        {
                            let mode = stability::critical_mode(&mut obj, &x_new, &mut ldlt).ok();
                            let fraction = match (&state_symmetry, &mode) {
                                (Some(sym), Some(dq)) => {
                                    Some(stability::mode_symmetric_fraction(sym, &obj, &x_new, dq))
                                }
                                _ => None,
                            };
                            // On the free branch, leave a symmetric state along a
                            // symmetry-breaking critical mode, to the side of lower energy (as a
                            // real sheet would, pushed by any imperfection).
                            let mut followed = None;
                            if s.branch == Branch::Free
                                && let (Some(f), Some(dq)) = (fraction, &mode)
                                && f < 0.5
                            {
                                let vmax = dq.iter().fold(0.0f64, |m, a| m.max(a.abs()));
                                let e = BRANCH_KICK * l_cell / vmax.max(f64::MIN_POSITIVE);
                                let plus = obj.advance(&x_new, dq, e);
                                let minus = obj.advance(&x_new, dq, -e);
                                let (vp, vm) = (
                                    obj.value(&plus).unwrap_or(f64::INFINITY),
                                    obj.value(&minus).unwrap_or(f64::INFINITY),
                                );
                                let (sign, state) = if vp <= vm { (1, plus) } else { (-1, minus) };
                                kicked = Some(state);
                                followed = Some(sign);
                            }
                            outcome.bifurcations.push(Bifurcation {
                                step,
                                from_deg: m_prev,
                                to_deg: m_new,
                                negative: [prev, st.negative],
                                symmetric_fraction: fraction,
                                followed,
                            });
                        }
                        last_negative = Some(st.negative);
                        Some(st.negative)
                    }
                    Err(_) => None,
                }
            } else {
                None
            };
            let reached = reached.filter(|_| kicked.is_none());
            let x_new = kicked.unwrap_or(x_new);
            let split = match reached {
                Some(split) => split,
                None => elastic(&mut system, &x_new)
                    .map_err(|e| step_failed(mesh, t_total, step, halvings, e.into(), &outcome))?,
            };
            // The baselines' hinges are the driving springs: report their energy as penalty.
            let (energy, penalty_energy) = if driving_hinges {
                (
                    EnergySplit {
                        crease: 0.0,
                        ..split
                    },
                    penalty_energy,
                )
            } else {
                (split, penalty_energy)
            };
            let beta = crease_functional(&system, &x_new, &c).unwrap_or(f64::NAN);
            let record = FoldStep {
                step,
                fold_magnitude_deg: m_new,
                beta,
                energy,
                penalty_energy,
                strain: metrics::membrane_strain(&membrane_rest, mesh, &x_new),
                newton_iterations,
                step_scale: scale_used,
                time_s: t_step.elapsed().as_secs_f64(),
                asymmetry,
                negative_eigenvalues,
            };
            if snapped {
                outcome.snaps.push(Snap {
                    step,
                    from_deg: m_prev,
                    to_deg: m_new,
                    energy_j: [outcome.last_step().energy.total(), record.energy.total()],
                    newton_iterations,
                });
            }
            previous = Some((std::mem::replace(&mut x, x_new), scale_used));
            outcome.steps.push(record);
            outcome.states.push(x.clone());
            Ok(record)
        })?;
        if !observer(&record, &x) {
            outcome.stop = StopReason::Cancelled;
            break;
        }
        if record.fold_magnitude_deg >= s.target_magnitude_deg - 0.05 {
            outcome.stop = StopReason::ReachedMagnitude;
            break;
        }
    }
    outcome.time_s = t_total.elapsed().as_secs_f64();
    Ok(outcome)
}

/// The largest membrane strain of a state and where it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrainPeak {
    /// Largest principal Green strain magnitude \[-\].
    pub strain: f64,
    /// The rest centroid of its triangle in the cell \[m\].
    pub at: glam::DVec2,
}

impl StrainPeak {
    /// The peak of `config` on `mesh` (`None` on a mesh with a degenerate rest triangle, or a
    /// state with no finite strain).
    pub fn of(mesh: &PeriodicMesh, config: &CellConfig) -> Option<Self> {
        let rest = metrics::membrane_rest(mesh).ok()?;
        let strains = metrics::triangle_strains(&rest, mesh, config);
        let (t, &strain) = strains
            .iter()
            .enumerate()
            .filter(|(_, e)| e.is_finite())
            .max_by(|a, b| a.1.total_cmp(b.1))?;
        let at = mesh.triangles[t]
            .iter()
            .map(|&c| mesh.rest_corner(c))
            .sum::<glam::DVec2>()
            / 3.0;
        Some(Self { strain, at })
    }
}

fn peak_text(peak: &Option<StrainPeak>, outcome: &FoldOutcome) -> String {
    match peak {
        Some(p) => format!(
            "; in the last converged state ({:.2} deg, step {}) the membrane strain peaks at {:.3} % near ({:.6}, {:.6}) m",
            outcome.last_step().fold_magnitude_deg,
            outcome.last_step().step,
            100.0 * p.strain,
            p.at.x,
            p.at.y
        ),
        None => String::new(),
    }
}

fn step_failed(
    mesh: &PeriodicMesh,
    t_total: Instant,
    step: usize,
    halvings: usize,
    source: StepError,
    outcome: &FoldOutcome,
) -> FoldError {
    let mut outcome = Box::new(outcome.clone());
    outcome.stop = StopReason::StepFailed;
    outcome.time_s = t_total.elapsed().as_secs_f64();
    FoldError::StepFailed {
        step,
        halvings,
        source,
        peak_strain: StrainPeak::of(mesh, outcome.last_state()),
        outcome,
    }
}

#[cfg(test)]
mod tests;
