//! Command-line options that fill [`RunSettings`]: every default is read from
//! `RunSettings::default()`, so flags and the library cannot disagree.

use foldmat::fold::{FoldMethod, FoldSettings};
use foldmat::homogenize::{HomogenizeSettings, PlasticReset, ResetCreaseModel};
use foldmat::pipeline::RunSettings;
use foldmat::pipeline::estimate::Quality;
use foldmat::shell::energy::BendingModel;

/// Most folding steps `--steps` accepts.
pub const MAX_STEPS: u64 = 100_000;
/// Most eigenmodes `--modes` accepts.
pub const MAX_MODES: u64 = 100;
/// Largest `--max-vertices` (about 1 TB of factor memory; the default is far below).
pub const MAX_VERTEX_BUDGET: u64 = 100_000_000;

/// A whole number in `[lo, hi]`, with a message that says the range (negative numbers reach
/// here: the commands allow them to parse as values).
pub fn count_in(text: &str, lo: u64, hi: u64) -> Result<usize, String> {
    let v: i128 = text
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is not a whole number"))?;
    if v < lo as i128 || v > hi as i128 {
        return Err(format!("must lie in [{lo}, {hi}], got {v}"));
    }
    Ok(v as usize)
}

/// A finite number in `(lo, hi]` (`lo` excluded).
fn number_in(text: &str, lo: f64, hi: f64, unit: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is not a number"))?;
    if !(v.is_finite() && v > lo && v <= hi) {
        return Err(format!("must be a number in ({lo}, {hi}]{unit}, got {v}"));
    }
    Ok(v)
}

/// `--steps`: 1 to [`MAX_STEPS`].
pub fn parse_steps(t: &str) -> Result<usize, String> {
    count_in(t, 1, MAX_STEPS)
}
/// `--modes`: 1 to [`MAX_MODES`].
pub fn parse_modes(t: &str) -> Result<usize, String> {
    count_in(t, 1, MAX_MODES)
}
/// `--mode`: a rank, 0 to [`MAX_MODES`] - 1.
pub fn parse_mode(t: &str) -> Result<usize, String> {
    count_in(t, 0, MAX_MODES - 1)
}
/// `--max-vertices`: 1 to [`MAX_VERTEX_BUDGET`].
pub fn parse_vertex_budget(t: &str) -> Result<usize, String> {
    count_in(t, 1, MAX_VERTEX_BUDGET)
}
/// `--magnitude`: an RMS crease angle in (0, 180] degrees.
pub fn parse_magnitude(t: &str) -> Result<f64, String> {
    number_in(t, 0.0, 180.0, " deg")
}
/// `--step-scale`: in (0, 1000] (about that many mrad of crease angle per step).
pub fn parse_step_scale(t: &str) -> Result<f64, String> {
    number_in(t, 0.0, 1000.0, "")
}
/// `--edge-length`: a positive length (pattern validation bounds it relative to the cell).
pub fn parse_edge_length(t: &str) -> Result<f64, String> {
    number_in(t, 0.0, f64::MAX, " m")
}
/// `--crease-refinement`: in [1, 64].
pub fn parse_crease_refinement(t: &str) -> Result<f64, String> {
    closed_range(t, 1.0, foldmat::mesh::sizing::MAX_CREASE_REFINEMENT)
}
/// `--grading`: in [0.02, 2].
pub fn parse_grading(t: &str) -> Result<f64, String> {
    let (lo, hi) = foldmat::mesh::sizing::GRADING_RANGE;
    closed_range(t, lo, hi)
}
fn closed_range(text: &str, lo: f64, hi: f64) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is not a number"))?;
    if !(v.is_finite() && (lo..=hi).contains(&v)) {
        return Err(format!("must be a number in [{lo}, {hi}], got {v}"));
    }
    Ok(v)
}
/// `--min-angle`: in [0, 34] degrees.
pub fn parse_min_angle(t: &str) -> Result<f64, String> {
    number_in(t, -f64::MIN_POSITIVE, 34.0, " deg")
}

/// Mesh-size overrides (applied to a copy of the pattern, never written into its file) and
/// the vertex budget.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct MeshArgs {
    /// Override the pattern's target edge length \[m\].
    #[arg(long, value_name = "METRES", value_parser = parse_edge_length, allow_hyphen_values = true)]
    pub edge_length: Option<f64>,
    /// Override the pattern's minimum triangle angle \[deg\].
    #[arg(long, value_name = "DEG", value_parser = parse_min_angle, allow_hyphen_values = true)]
    pub min_angle: Option<f64>,
    /// Grade the mesh towards the creases: triangles there this many times smaller than the
    /// edge length, growing away by --grading per unit distance (1 = uniform; overrides the
    /// pattern's `crease_refinement`).
    #[arg(long, value_name = "RATIO", value_parser = parse_crease_refinement)]
    pub crease_refinement: Option<f64>,
    /// Growth of the graded triangle size per unit distance from a crease (overrides the
    /// pattern's `grading`).
    #[arg(long, value_name = "SLOPE", value_parser = parse_grading)]
    pub grading: Option<f64>,
    /// On a graded mesh, refine further at crease vertices (junctions, crease ends): this
    /// many times smaller than at the creases (overrides the pattern's `vertex_refinement`).
    #[arg(long, value_name = "RATIO", value_parser = parse_crease_refinement)]
    pub vertex_refinement: Option<f64>,
    /// Most mesh vertices (checked before meshing, from the cell area and edge length, and
    /// before every factorization) [default: 200000; a homogenization of 200k vertices peaks
    /// at about 7 GB].
    #[arg(long, value_name = "N", value_parser = parse_vertex_budget)]
    pub max_vertices: Option<usize>,
    /// Mesh the whole cell with the Delaunay mesher even when the pattern has a symmetry (by
    /// default one fundamental domain is meshed and replicated, so that the mesh has the
    /// pattern's symmetry exactly).
    #[arg(long)]
    pub no_symmetric_mesh: bool,
}

impl MeshArgs {
    /// Writes the overrides into `s`.
    pub fn fill(&self, s: &mut RunSettings) {
        s.mesh.edge_length = self.edge_length;
        s.mesh.min_angle_deg = self.min_angle;
        s.mesh.crease_refinement = self.crease_refinement;
        s.mesh.grading = self.grading;
        s.mesh.vertex_refinement = self.vertex_refinement;
        s.mesh.max_vertices = self.max_vertices;
        s.mesh.no_symmetric_mesh = self.no_symmetric_mesh;
    }
}

/// Folding options shared by `fold`, `run`, `sweep` and `gallery` (the target magnitude is
/// each command's own: one value, or a range for `sweep`).
#[derive(clap::Args, Debug, Clone)]
pub struct FoldArgs {
    /// Most folding steps (1 to 100000).
    #[arg(long, default_value_t = FoldSettings::default().max_steps, value_parser = parse_steps)]
    pub steps: usize,
    /// Crease mode to follow, by rank of agreement with the M/V assignment (0 = best).
    #[arg(long, default_value_t = FoldSettings::default().mode, value_parser = parse_mode)]
    pub mode: usize,
    /// How many smallest eigenmodes to compute and rank (1 to 100).
    #[arg(long, default_value_t = FoldSettings::default().mode_count, value_parser = parse_modes)]
    pub modes: usize,
    /// Driving method: the paper's crease-mode method or one of the two baselines.
    #[arg(long, value_enum, default_value_t = FoldSettings::default().method)]
    pub method: FoldMethod,
    /// Step size s of d_beta = s |c|^2 (about s mrad of crease angle per step; in (0, 1000]).
    #[arg(long, default_value_t = FoldSettings::default().step_scale, value_parser = parse_step_scale, allow_hyphen_values = true)]
    pub step_scale: f64,
    /// Bending operator while folding: `midedge` (edge-normal unknowns, exact plate bending on
    /// any mesh) or `paper` (the paper's eq. 2).
    #[arg(long, value_enum, default_value_t = FoldSettings::default().bending)]
    pub fold_bending: BendingModel,
    /// Branch on a symmetric mesh: `free` (whatever Newton finds) or `symmetric` (average the
    /// crease mode over the symmetry group and project every step onto the symmetric states;
    /// watches stability too).
    #[arg(long, value_enum, default_value_t = FoldSettings::default().branch)]
    pub branch: foldmat::fold::Branch,
    /// Count the negative eigenvalues of the constrained step Hessian after every step and
    /// report where the count rises (a bifurcation), with the critical mode's symmetry.
    #[arg(long)]
    pub watch_stability: bool,
    /// Renew the crease mode every N steps (0: never; the renewed mode is the one with the
    /// largest overlap with the previous, same sign).
    #[arg(long, value_name = "N", default_value_t = FoldSettings::default().renew_every)]
    pub renew_every: usize,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl FoldArgs {
    /// Writes the fold options into `s`, with target magnitude `magnitude_deg`.
    pub fn fill(&self, magnitude_deg: f64, s: &mut RunSettings) {
        let f = &mut s.fold;
        f.target_magnitude_deg = magnitude_deg;
        f.max_steps = self.steps;
        f.mode = self.mode;
        f.mode_count = self.modes;
        f.method = self.method;
        f.step_scale = self.step_scale;
        f.bending = self.fold_bending;
        f.branch = self.branch;
        f.watch_stability = self.watch_stability;
        f.renew_every = self.renew_every;
    }
}

/// The default target folding magnitude \[deg\] (clap's default for `--magnitude`).
pub fn default_magnitude() -> f64 {
    FoldSettings::default().target_magnitude_deg
}

/// Homogenization options of `run`, `homogenize`, `analyze`, `sweep` and `gallery`.
#[derive(clap::Args, Debug, Clone)]
pub struct HomogenizeArgs {
    /// Plastic reset before homogenizing: `auto` takes the paper's creases-only reset unless
    /// its residual stress leaves K indefinite, then the full reset (the report says so);
    /// `creases-only`; `full` (the folded state becomes stress free).
    #[arg(long, value_enum, default_value_t = HomogenizeSettings::default().reset)]
    pub reset: PlasticReset,
    /// Same as `--reset full`.
    #[arg(long, conflicts_with = "reset")]
    pub full_reset: bool,
    /// Creases after the plastic reset: `hinge` (physical rotational spring, kappa from the
    /// pattern's material, mesh independent) or `paper` (the paper's material-default crease,
    /// which stiffens as the mesh is refined).
    #[arg(long, value_enum, default_value_t = HomogenizeSettings::default().crease_model)]
    pub crease_model: ResetCreaseModel,
    /// Bending operator of the relaxation and of K: `midedge` (edge-normal unknowns; D exact
    /// on any mesh of a flat sheet) or `paper` (the paper's eq. 2, biased on Delaunay meshes).
    #[arg(long, value_enum, default_value_t = HomogenizeSettings::default().bending)]
    pub bending: BendingModel,
    /// Solve the fluctuations with one factorization of the whole Hessian even where the mesh
    /// and the folded cell are symmetric (by default they are solved in the symmetry blocks
    /// the six loads excite, about 1/|H| of the unknowns each; the same K).
    #[arg(long)]
    pub no_symmetric_solve: bool,
}

impl HomogenizeArgs {
    /// Writes the homogenization options into `s`.
    pub fn fill(&self, s: &mut RunSettings) {
        s.homogenize.reset = if self.full_reset {
            PlasticReset::Full
        } else {
            self.reset
        };
        s.homogenize.crease_model = self.crease_model;
        s.homogenize.bending = self.bending;
        s.homogenize.symmetric_solve = !self.no_symmetric_solve;
    }
}

/// Accuracy options of `run`, `homogenize`, `sweep` and `gallery`.
#[derive(clap::Args, Debug, Clone)]
pub struct AccuracyArgs {
    /// Refine the mesh until K's estimated error meets a named target: preview 10 %,
    /// standard 3 %, fine 1 % (relative error of K, max over the blocks A, B, D).
    #[arg(long, value_enum, conflicts_with = "tolerance")]
    pub quality: Option<Quality>,
    /// Refine the mesh until K's estimated relative error is at most REL.
    #[arg(long, value_name = "REL")]
    pub tolerance: Option<f64>,
    /// Skip the error estimate (one coarser solve, about half a run more).
    #[arg(long, conflicts_with_all = ["quality", "tolerance"])]
    pub no_estimate: bool,
}

impl AccuracyArgs {
    /// Writes the accuracy options into `s`.
    pub fn fill(&self, s: &mut RunSettings) -> anyhow::Result<()> {
        if let Some(t) = self.tolerance {
            anyhow::ensure!(
                t > 0.0 && t < 1.0,
                "--tolerance must be a relative error in (0, 1), got {t}"
            );
        }
        s.accuracy.tolerance = self.tolerance.or(self.quality.map(Quality::tolerance));
        s.accuracy.estimate = !self.no_estimate;
        Ok(())
    }
}
