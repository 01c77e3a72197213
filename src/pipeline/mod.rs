//! The one road from a pattern to its material: typed stage functions that every front end
//! (CLI commands, the app's workers, sweeps, the gallery, tests and benches) calls with one
//! [`RunSettings`].
//!
//! ```text
//! mesh(pattern)        -> Meshed          (mesh overrides applied to a copy of the pattern)
//! fold(mesh)           -> FoldOutcome     (crease modes at the flat state, then the steps)
//! homogenize(state)    -> Homogenized     (plastic reset, relaxation, K)
//! analyze(homogenized) -> CellAnalysis    (profiles, symmetry, coupling of K; centrosymmetry
//!                                          of the relaxed cell)
//! material(state)      -> StateMaterial   (homogenize + analyze)
//! sheet(homogenized)   -> Comparison      (native tiles and homogenized plate under a load)
//! run_pattern(pattern) -> PatternResult   (all of the above)
//! ```
//!
//! Each stage returns a [`PipelineError`] naming the stage that failed.

pub mod convergence;
pub mod estimate;
mod settings;

use std::time::Instant;

pub use settings::{MeshOverrides, RunSettings};

use crate::PlateStiffness;
use crate::analysis::centrosymmetry::{CentrosymmetryError, CentrosymmetryReport, check_mesh};
use crate::analysis::{AnalysisError, StiffnessAnalysis, analyze_stiffness};
use crate::fold::{CreaseMode, FoldError, FoldOutcome, FoldStep, ModeError};
use crate::homogenize::{HomogenizeError, Homogenized};
use crate::mesh::{MeshQuality, MeshingError, PeriodicMesh, mesh_pattern_within};
use crate::pattern::{Material, Pattern};
use crate::shell::config::CellConfig;
use crate::shell::dofs::Gauge;
use crate::shell::energy::{EnergyBuildError, ShellEnergy, ShellSystem};

/// Why a stage of the pipeline failed; the variant names the stage.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// Meshing the pattern failed (an invalid pattern or override, or the mesher).
    #[error("meshing: {0}")]
    Mesh(#[from] MeshingError),
    /// The energy of the mesh could not be built (degenerate rest geometry, bad material).
    #[error("building the energy: {0}")]
    Energy(#[from] EnergyBuildError),
    /// The crease modes could not be computed.
    #[error("crease modes: {0}")]
    Modes(#[from] ModeError),
    /// Folding failed.
    #[error("folding: {0}")]
    Fold(#[from] FoldError),
    /// Homogenization failed.
    #[error("homogenization: {0}")]
    Homogenize(#[from] HomogenizeError),
    /// The stiffness could not be analysed (not positive definite, singular, bad settings).
    #[error("analysis: {0}")]
    Analysis(#[from] AnalysisError),
    /// The centrosymmetry test could not run.
    #[error("centrosymmetry: {0}")]
    Centrosymmetry(#[from] CentrosymmetryError),
    /// A finite sheet could not be built or solved.
    #[error("finite sheet: {0}")]
    Sheet(#[from] crate::sheet::SheetError),
    /// The observer stopped a fold of a run that needs the whole fold (refinement levels).
    #[error("cancelled")]
    Cancelled,
    /// A convergence study was asked with fewer than three levels or a refinement ratio <= 1.
    #[error(
        "a convergence study needs at least 3 levels and a refinement ratio > 1 (got {levels} levels, ratio {refinement})"
    )]
    Study {
        /// Levels asked for.
        levels: usize,
        /// Refinement ratio asked for.
        refinement: f64,
    },
    /// One level of a convergence study failed: which mesh, and why.
    #[error("level {level} (edge length {edge_length:.3e} m, {vertices} vertices): {source}")]
    StudyLevel {
        /// Index of the level, 0 the coarsest.
        level: usize,
        /// Its far-field edge length \[m\].
        edge_length: f64,
        /// Its vertex count.
        vertices: usize,
        /// What failed.
        #[source]
        source: Box<PipelineError>,
    },
    /// The mesh has more vertices than the vertex budget (checked before every
    /// factorization, for meshes read from files too).
    #[error(
        "the mesh has {vertices} vertices, over the budget of {limit}; raise it with --max-vertices (memory and time grow about linearly with it)"
    )]
    VertexBudget { vertices: usize, limit: usize },
    /// Folding a very thin sheet failed: the likely cause, and the failure.
    #[error(
        "the sheet is very thin (h / L = {h_over_l:.1e}): its membrane is (L / h)^2 = {ratio:.1e} times stiffer than its bending, beyond the ~1e8 that the crease-mode eigensolver and the fold's Newton steps resolve in double precision; use a thicker sheet (h / L >= {THIN_SHEET_H_OVER_L:e}) or a smaller cell. The failure: {source}"
    )]
    ThinSheet {
        /// Thickness over the cell size.
        h_over_l: f64,
        /// (L / h)^2.
        ratio: f64,
        /// What failed.
        source: Box<PipelineError>,
    },
}

/// Below this h / L a failed fold is reported as [`PipelineError::ThinSheet`] (with the
/// failure): (L / h)^2 > 1e8 is beyond what the eigensolver resolves.
pub const THIN_SHEET_H_OVER_L: f64 = 1e-4;

impl PipelineError {
    /// The fold up to its last good state, when folding failed at a step
    /// ([`FoldError::StepFailed`], also under [`PipelineError::ThinSheet`]).
    pub fn partial_fold(&self) -> Option<&FoldOutcome> {
        match self {
            PipelineError::Fold(FoldError::StepFailed { outcome, .. }) => Some(outcome),
            PipelineError::ThinSheet { source, .. } => source.partial_fold(),
            _ => None,
        }
    }
}

/// A fold failure of a sheet thinner than [`THIN_SHEET_H_OVER_L`] as
/// [`PipelineError::ThinSheet`], anything else unchanged.
fn thin_sheet_cause(e: PipelineError, mesh: &PeriodicMesh, material: &Material) -> PipelineError {
    let l = mesh.lattice.a.length().max(mesh.lattice.b.length());
    let h_over_l = material.thickness / l;
    if h_over_l < THIN_SHEET_H_OVER_L {
        PipelineError::ThinSheet {
            h_over_l,
            ratio: h_over_l.powi(-2),
            source: Box::new(e),
        }
    } else {
        e
    }
}

/// The vertex budget check before a factorization.
fn check_budget(mesh: &PeriodicMesh, settings: &RunSettings) -> Result<(), PipelineError> {
    let (vertices, limit) = (mesh.vertex_count(), settings.mesh.vertex_budget());
    if vertices > limit {
        return Err(PipelineError::VertexBudget { vertices, limit });
    }
    Ok(())
}

/// The pattern's symmetry as the mesh stage found it, and which mesher ran.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshSymmetry {
    /// The detected symmetry (generators) of the pattern.
    pub symmetry: crate::pattern::symmetry::Symmetry,
    /// Its group modulo the lattice.
    pub group: crate::pattern::symmetry::SymmetryGroup,
    /// The absolute tolerance creases were matched to \[m\].
    pub tolerance: f64,
    /// Whether the mesh was built by the symmetric mesher (invariant under `group`).
    pub symmetric_mesh: bool,
    /// Why the symmetric mesher was not used (off by setting, trivial group, or its error:
    /// the Delaunay mesher ran instead).
    pub note: Option<String>,
    /// The pattern's M/V-swapping operations: its folds come in mirror twins.
    pub twins: crate::analysis::twin::MirrorTwins,
}

impl MeshSymmetry {
    /// One line for reports.
    pub fn summary(&self) -> String {
        let mesher = if self.symmetric_mesh {
            format!(
                "symmetric mesh (one fundamental domain replicated {} times)",
                self.group.order()
            )
        } else {
            format!(
                "Delaunay mesh of the whole cell{}",
                self.note
                    .as_ref()
                    .map(|n| format!(" ({n})"))
                    .unwrap_or_default()
            )
        };
        let twins = self
            .twins
            .summary()
            .map(|t| format!("; {t}"))
            .unwrap_or_default();
        format!(
            "pattern symmetry: {} (group order {} modulo the lattice, creases matched within {:.1e} m); {mesher}{twins}",
            self.symmetry,
            self.group.order(),
            self.tolerance
        )
    }
}

/// A meshed pattern.
#[derive(Clone, Debug)]
pub struct Meshed {
    /// The pattern as meshed: the input with the settings' mesh overrides applied.
    pub pattern: Pattern,
    /// The periodic mesh.
    pub mesh: PeriodicMesh,
    /// Its quality.
    pub quality: MeshQuality,
    /// Wall time of meshing \[s\].
    pub time_s: f64,
    /// The pattern's symmetry and which mesher ran.
    pub symmetry: MeshSymmetry,
}

/// Meshes `pattern` (overrides applied) symmetrically when it has a symmetry and the settings
/// allow it, else with the Delaunay mesher; a failure of the symmetric mesher falls back to the
/// Delaunay mesher (the note says why).
fn mesh_any(
    pattern: &Pattern,
    settings: &RunSettings,
) -> Result<(PeriodicMesh, MeshQuality, MeshSymmetry), PipelineError> {
    use crate::mesh::symmetric::{SymmetricMeshError, mesh_pattern_symmetric};
    use crate::pattern::symmetry::{DETECT_REL_TOL, detect};
    let budget = settings.mesh.vertex_budget();
    let d = detect(pattern, DETECT_REL_TOL);
    let mut sym = MeshSymmetry {
        symmetry: d.symmetry,
        group: d.group,
        tolerance: d.tolerance,
        symmetric_mesh: false,
        note: None,
        twins: crate::analysis::twin::MirrorTwins::of(pattern),
    };
    if settings.mesh.no_symmetric_mesh {
        sym.note = Some("--no-symmetric-mesh".into());
    } else if sym.group.order() <= 1 {
        sym.note = Some("no symmetry".into());
    } else {
        match mesh_pattern_symmetric(pattern, &sym.group, budget) {
            Ok((mesh, quality, _)) => {
                sym.symmetric_mesh = true;
                return Ok((mesh, quality, sym));
            }
            // Errors of the pattern itself are the same for both meshers: report them.
            Err(SymmetricMeshError::Meshing(e @ MeshingError::Pattern(_)))
            | Err(SymmetricMeshError::Meshing(e @ MeshingError::VertexBudget { .. })) => {
                return Err(e.into());
            }
            Err(e) => sym.note = Some(format!("the symmetric mesher failed: {e}")),
        }
    }
    let (mesh, quality) = mesh_pattern_within(pattern, budget)?;
    Ok((mesh, quality, sym))
}

/// Stage 1: meshes a copy of `pattern` with the settings' mesh overrides (validated with the
/// rest of the pattern; the caller's pattern is never changed).
pub fn mesh(pattern: &Pattern, settings: &RunSettings) -> Result<Meshed, PipelineError> {
    let t = Instant::now();
    let pattern = settings.mesh.apply(pattern);
    let (mesh, quality, symmetry) = mesh_any(&pattern, settings)?;
    Ok(Meshed {
        pattern,
        mesh,
        quality,
        time_s: t.elapsed().as_secs_f64(),
        symmetry,
    })
}

/// The crease modes of a mesh at its flat state, free creases (what [`fold`] computes first;
/// the app shows them before a fold starts).
pub fn crease_modes(
    mesh: &PeriodicMesh,
    material: &Material,
    settings: &RunSettings,
) -> Result<Vec<CreaseMode>, PipelineError> {
    check_budget(mesh, settings)?;
    let free = ShellEnergy::free_creases_with(mesh, *material, settings.fold.bending)?;
    let mut system = ShellSystem::new(free, mesh, Gauge::Folding);
    crate::fold::crease_modes(
        mesh,
        &mut system,
        &CellConfig::flat(mesh),
        settings.fold.mode_count,
    )
    .map_err(|e| thin_sheet_cause(e.into(), mesh, material))
}

/// Stage 2: folds the flat cell with the settings' fold settings; `observer` sees every
/// accepted step (returning `false` stops the fold).
pub fn fold(
    mesh: &PeriodicMesh,
    material: &Material,
    settings: &RunSettings,
    observer: &mut dyn FnMut(&FoldStep, &CellConfig) -> bool,
) -> Result<FoldOutcome, PipelineError> {
    check_budget(mesh, settings)?;
    crate::fold::fold(mesh, material, &settings.fold, observer)
        .map_err(|e| thin_sheet_cause(e.into(), mesh, material))
}

/// The analysis of a homogenized cell.
#[derive(Clone, Debug)]
pub struct CellAnalysis {
    /// Profiles, symmetry classes and coupling of K.
    pub stiffness: StiffnessAnalysis,
    /// Centrosymmetry of the relaxed cell K was taken at (the folded state after the plastic
    /// reset and relaxation), or why the test could not run.
    pub centrosymmetry: Result<CentrosymmetryReport, CentrosymmetryError>,
}

/// What stage 3 gives for one cell state: K, and its analysis (or why K cannot be analysed:
/// K is still reported then).
#[derive(Debug)]
pub struct StateMaterial {
    /// K and how it was computed.
    pub homogenized: Homogenized,
    /// The analysis of K and of the relaxed cell.
    pub analysis: Result<CellAnalysis, PipelineError>,
}

/// Analyses a stiffness alone (profiles, symmetry, coupling): for a K read from a file.
pub fn analyze_k(
    k: &PlateStiffness,
    settings: &RunSettings,
) -> Result<StiffnessAnalysis, PipelineError> {
    Ok(analyze_stiffness(k, &settings.analysis)?)
}

/// Stage 3a: homogenizes a cell state (plastic reset, relaxation, K) with the settings'
/// homogenization settings.
pub fn homogenize(
    mesh: &PeriodicMesh,
    material: &Material,
    state: &CellConfig,
    settings: &RunSettings,
) -> Result<Homogenized, PipelineError> {
    check_budget(mesh, settings)?;
    Ok(crate::homogenize::homogenize(
        mesh,
        material,
        state,
        &settings.homogenize,
    )?)
}

/// Stage 3b: analyses a homogenized cell: profiles, symmetry and coupling of K, and the
/// centrosymmetry of the relaxed cell K was taken at.
pub fn analyze(
    mesh: &PeriodicMesh,
    homogenized: &Homogenized,
    settings: &RunSettings,
) -> Result<CellAnalysis, PipelineError> {
    // A symmetric mesh needs no tolerance for discretization anisotropy.
    let stiffness = if mesh.symmetry.is_some() {
        let mut s = settings.clone();
        s.analysis.symmetry_tolerance = s
            .analysis
            .symmetry_tolerance
            .min(s.analysis.symmetric_mesh_tolerance);
        analyze_k(&homogenized.stiffness, &s)?
    } else {
        analyze_k(&homogenized.stiffness, settings)?
    };
    let r = &homogenized.relaxed;
    Ok(CellAnalysis {
        stiffness,
        centrosymmetry: check_mesh(mesh, &r.positions, r.ta, r.tb, &settings.centrosymmetry),
    })
}

/// Stage 3: [`homogenize`] then [`analyze`]. Fails only when K cannot be computed; an
/// analysis failure is kept in [`StateMaterial::analysis`] (K is still reported then).
pub fn material(
    mesh: &PeriodicMesh,
    material: &Material,
    state: &CellConfig,
    settings: &RunSettings,
) -> Result<StateMaterial, PipelineError> {
    let homogenized = homogenize(mesh, material, state, settings)?;
    let analysis = analyze(mesh, &homogenized, settings);
    Ok(StateMaterial {
        homogenized,
        analysis,
    })
}

/// Stage 4: the homogenized cell `h` of `mesh` as a finite `tiles[0] x tiles[1]` sheet under
/// `load`: the native tiles and/or the homogenized plate (`which`), solved with the settings'
/// sheet settings and compared (DESIGN §8). `progress` sees each model's start and every load
/// increment (returning `false` cancels).
#[allow(clippy::too_many_arguments)]
pub fn sheet(
    mesh: &PeriodicMesh,
    h: &Homogenized,
    material: &Material,
    tiles: [usize; 2],
    load: &crate::sheet::LoadCase,
    which: crate::sheet::Which,
    settings: &RunSettings,
    progress: &mut dyn FnMut(crate::sheet::Progress) -> bool,
) -> Result<crate::sheet::Comparison, PipelineError> {
    check_budget(mesh, settings)?;
    if which.native {
        // The native tiles are factorized whole: their vertex count (at most the cell's times
        // the tiles) is held to the same budget, before anything is allocated.
        let vertices = mesh
            .vertex_count()
            .saturating_mul(tiles[0])
            .saturating_mul(tiles[1]);
        let limit = settings.mesh.vertex_budget();
        if vertices > limit {
            return Err(PipelineError::VertexBudget { vertices, limit });
        }
    }
    Ok(crate::sheet::compare(
        mesh,
        h,
        *material,
        tiles,
        load,
        which,
        &settings.sheet,
        progress,
    )?)
}

/// One mesh of a run that refined to a tolerance.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LevelSummary {
    /// Target edge length \[m\].
    pub edge_length: f64,
    /// Mesh vertices.
    pub vertices: usize,
    /// The error estimate of this level's K (from the level before it), if it had one.
    pub estimated_error: Option<f64>,
    /// Wall and CPU time of the level (mesh, fold, homogenization).
    pub time: convergence::Timing,
    /// Where the fold left the symmetric states of its symmetric mesh (the free branch's first
    /// departure, \[deg\] bracket): its K is another branch's than a symmetric level's.
    pub left_symmetric_path: Option<[f64; 2]>,
}

/// A run of one pattern with its accuracy: the last mesh's fold and material, K's error
/// estimate and, when refining to a tolerance, every mesh tried.
#[derive(Debug)]
pub struct AccurateRun {
    /// The meshed pattern of the reported (last) mesh.
    pub meshed: Meshed,
    /// Its fold.
    pub fold: FoldOutcome,
    /// K and its analysis.
    pub material: StateMaterial,
    /// K's estimated error (`None` when the settings turn estimates off).
    pub estimate: Option<estimate::ErrorEstimate>,
    /// Whether the estimate met the settings' tolerance (`None` without one).
    pub meets_tolerance: Option<bool>,
    /// Every mesh computed, coarsest first (the estimate's coarse solve included).
    pub levels: Vec<LevelSummary>,
}

/// What [`run_accurately`] reports while it works.
pub enum Progress<'a> {
    /// A mesh is about to be folded (its index among the levels, its edge length).
    Level {
        /// Index of the level.
        index: usize,
        /// Its target edge length \[m\].
        edge_length: f64,
        /// Its vertices.
        vertices: usize,
    },
    /// A fold step of the current level was accepted.
    Step(&'a FoldStep),
}

/// Mesh, fold and material of `pattern` at edge length `h`.
fn one_level(
    pattern: &Pattern,
    settings: &RunSettings,
    h: f64,
    index: usize,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<(Meshed, FoldOutcome, StateMaterial, convergence::Timing), PipelineError> {
    let mut s = settings.clone();
    s.mesh = settings.mesh.at_edge_length(pattern, h);
    let (r, t) = convergence::timed(|| -> Result<_, PipelineError> {
        let meshed = mesh(pattern, &s)?;
        progress(Progress::Level {
            index,
            edge_length: h,
            vertices: meshed.quality.vertices,
        });
        let m = meshed.pattern.material;
        let folded = fold(&meshed.mesh, &m, &s, &mut |step, _| {
            progress(Progress::Step(step))
        })?;
        let mat = material(&meshed.mesh, &m, folded.last_state(), &s)?;
        Ok((meshed, folded, mat))
    });
    let (meshed, folded, mat) = r?;
    Ok((meshed, folded, mat, t))
}

/// Runs mesh -> fold -> homogenize -> analyse and says how accurate K is
/// (`settings.accuracy`): without a tolerance, on the pattern's mesh (or the override) plus one
/// coarser solve for the estimate; with a tolerance, from a mesh `refinement^2` coarser than
/// that, refining by `refinement` until the estimate meets it or `max_refinements` (or the
/// vertex budget: the next mesh would exceed it) is spent. Each level's estimate is from the
/// one before it, with the order observed on the last three meshes from the third level on
/// ([`estimate::estimate_from_three`]); it meets the tolerance only when that order says the
/// meshes are asymptotic. Every level is a member of one self-similar mesh family
/// ([`settings::MeshOverrides::at_edge_length`]). An analysis failure is kept in the result (K
/// is reported).
pub fn run_accurately(
    pattern: &Pattern,
    settings: &RunSettings,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<AccurateRun, PipelineError> {
    let a = settings.accuracy;
    let r = a.refinement;
    let h_asked = estimate::edge_length(pattern, settings);
    let mut levels = Vec::new();
    let Some(tolerance) = a.tolerance else {
        let (meshed, fold, material, t) = one_level(pattern, settings, h_asked, 0, progress)?;
        levels.push(LevelSummary {
            edge_length: h_asked,
            vertices: meshed.quality.vertices,
            estimated_error: None,
            time: t,
            left_symmetric_path: fold.first_departure_deg(),
        });
        // The coarse solve stays within the admissible mesh sizes; a mesh already at the
        // coarsest has nothing coarser to compare with.
        let estimate = if a.estimate && h_asked * 1.05 < pattern.coarsest_edge_length() {
            let e = estimate::estimate_error(
                pattern,
                settings,
                (
                    h_asked,
                    estimate::Resolution::of(&meshed.quality, meshed.pattern.mesh.is_graded()),
                ),
                &material.homogenized.stiffness,
                estimate::Cell::Folded,
            )?;
            levels.insert(
                0,
                LevelSummary {
                    edge_length: e.coarse_edge_length,
                    vertices: e.coarse_vertices,
                    estimated_error: None,
                    time: e.coarse_time,
                    left_symmetric_path: None,
                },
            );
            levels.last_mut().expect("a level").estimated_error = Some(e.relative.k);
            Some(e)
        } else {
            None
        };
        return Ok(AccurateRun {
            meshed,
            fold,
            material,
            estimate,
            meets_tolerance: None,
            levels,
        });
    };
    // Refining to a tolerance: start coarse when no mesh size was asked for.
    let coarsest = pattern.coarsest_edge_length();
    let mut h = if settings.mesh.edge_length.is_some() {
        h_asked
    } else {
        h_asked * r * r
    }
    .min(coarsest / r);
    let mut previous: Option<(
        PlateStiffness,
        f64,
        estimate::Resolution,
        convergence::Timing,
    )> = None;
    let mut coarser: Option<PlateStiffness> = None;
    let twins = crate::analysis::twin::MirrorTwins::of(pattern);
    let mut index = 0;
    loop {
        if previous.is_none() {
            // The first level's estimate needs a coarser K.
            let (k, v, t, departure) =
                estimate::k_at(pattern, settings, h * r, estimate::Cell::Folded)?;
            levels.push(LevelSummary {
                edge_length: h * r,
                vertices: v.vertices,
                estimated_error: None,
                time: t,
                left_symmetric_path: departure,
            });
            previous = Some((k, h * r, v, t));
            index += 1;
        }
        let (meshed, fold, material, t) = one_level(pattern, settings, h, index, progress)?;
        let (coarse, hc, vc, tc) = previous.take().expect("a coarser level");
        let k = material.homogenized.stiffness;
        // Meshes that folded to the other mirror twin are compared through their twin (the
        // sign of B is a branch, not an error).
        let coarse = twins.align(&coarse, &k).stiffness;
        let coarser_aligned = coarser.map(|k0| twins.align(&k0, &k).stiffness);
        let res = estimate::Resolution::of(&meshed.quality, meshed.pattern.mesh.is_graded());
        let e = match &coarser_aligned {
            Some(k0) => estimate::estimate_from_three(
                (&k, res, h),
                (&coarse, vc, hc, tc),
                k0,
                a.assumed_order,
            ),
            None => {
                estimate::estimate_between((&k, res, h), (&coarse, vc, hc, tc), a.assumed_order)
            }
        };
        levels.push(LevelSummary {
            edge_length: h,
            vertices: meshed.quality.vertices,
            estimated_error: Some(e.relative.k),
            time: t,
            left_symmetric_path: fold.first_departure_deg(),
        });
        // Met only on three meshes whose observed order says they are asymptotic: two
        // meshes can agree by chance (a coarse mesh on another branch, a pre-asymptotic
        // plateau), three measure the rate the estimate extrapolates with; and only when
        // none of the three folded off the symmetric path (its K is another branch's: the
        // free tri-wing left it at the first step from the flat state on a 75k-vertex mesh and
        // its A came out tetragonal, 11 % from the symmetric meshes around it).
        let same_branch = levels
            .iter()
            .rev()
            .take(3)
            .all(|l| l.left_symmetric_path.is_none());
        let met =
            e.relative.k <= tolerance && estimate::is_asymptotic(e.observed_order) && same_branch;
        // Stop before the budget: the next mesh grows by the ratio the last one grew by, and
        // the mesher refuses a pattern whose vertex estimate is over it (before meshing).
        let growth = meshed.quality.vertices as f64 / vc.vertices.max(1) as f64;
        let budget = settings.mesh.vertex_budget();
        let next = settings.mesh.at_edge_length(pattern, h / r).apply(pattern);
        let over_budget = meshed.quality.vertices as f64 * growth.max(1.0) > budget as f64
            || crate::mesh::estimate_vertices(&next) > budget;
        if met || index > a.max_refinements || over_budget {
            return Ok(AccurateRun {
                meshed,
                fold,
                material,
                estimate: Some(e),
                meets_tolerance: Some(met),
                levels,
            });
        }
        coarser = Some(coarse);
        previous = Some((k, h, res, t));
        h /= r;
        index += 1;
    }
}

/// Everything the pipeline produced for one pattern.
pub struct PatternResult {
    /// The meshed pattern.
    pub meshed: Meshed,
    /// The fold.
    pub fold: FoldOutcome,
    /// K of the folded cell.
    pub homogenized: Homogenized,
    /// Profiles, symmetry, coupling.
    pub analysis: StiffnessAnalysis,
    /// Centrosymmetry of the relaxed folded cell.
    pub centrosymmetry: CentrosymmetryReport,
    /// K's estimated error, when the settings ask for it.
    pub estimate: Option<estimate::ErrorEstimate>,
    /// Whether the estimate met the settings' tolerance (`None` without one).
    pub meets_tolerance: Option<bool>,
    /// Every mesh computed, coarsest first.
    pub levels: Vec<LevelSummary>,
    /// Wall time of the whole pipeline \[s\].
    pub time_s: f64,
}

/// Runs mesh -> fold -> homogenize -> analyse with one settings object (through
/// [`run_accurately`]); the error names the stage that failed (an analysis or centrosymmetry
/// failure fails the run).
pub fn run_pattern(
    pattern: &Pattern,
    settings: &RunSettings,
    observer: &mut dyn FnMut(&FoldStep) -> bool,
) -> Result<PatternResult, PipelineError> {
    let t = Instant::now();
    let run = run_accurately(pattern, settings, &mut |p| match p {
        Progress::Step(s) => observer(s),
        Progress::Level { .. } => true,
    })?;
    let StateMaterial {
        homogenized,
        analysis,
    } = run.material;
    let CellAnalysis {
        stiffness,
        centrosymmetry,
    } = analysis?;
    Ok(PatternResult {
        meshed: run.meshed,
        fold: run.fold,
        homogenized,
        analysis: stiffness,
        centrosymmetry: centrosymmetry?,
        estimate: run.estimate,
        meets_tolerance: run.meets_tolerance,
        levels: run.levels,
        time_s: t.elapsed().as_secs_f64(),
    })
}
