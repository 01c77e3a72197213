//! Finite sheets (DESIGN §8, paper Sec. 6.4): the homogenized material as a plate against
//! native-scale tiles of the folded cell, under the same averaged soft constraints.
//!
//! ```text
//! NativeSheet  the reset, relaxed cell tiled n x m, free boundaries, the cell's energy (native)
//! PlateSheet   a flat coarse mesh of the same outline with the energy (1/2) s^T K s   (homogenized)
//! load         stretch / bend / twist / pull-corner as region-averaged soft constraints
//! solve        Newton in load increments, the same settings for both
//! metrics      distance of the native mid-surface to the plate, fitted curvatures
//! ```
//!
//! [`compare`] runs both (or one) and reports what the issue asks for.

pub mod homogenized;
pub mod load;
pub mod metrics;
pub mod model;
pub mod native;
pub mod output;
pub mod plate;
pub mod render;
pub mod solve;
#[cfg(test)]
mod tests;
pub mod topology;

use glam::DVec3;
use serde::Serialize;

use crate::homogenize::Homogenized;
use crate::mesh::PeriodicMesh;
use crate::pattern::material::Material;
use crate::shell::ShellError;
use crate::shell::assembly::ElementError;
use crate::shell::config::CellConfig;
use crate::solve::{NewtonError, SolveError};
pub use homogenized::PlateSheet;
pub use load::{LoadCase, LoadKind, SheetFrame};
pub use metrics::FittedCurvature;
pub use model::SheetModel;
pub use native::NativeSheet;
pub use solve::{SheetSettings, Solved, StepReport, bending_length};

/// Why a finite-sheet computation failed.
#[derive(Debug, thiserror::Error)]
pub enum SheetError {
    /// A tile count is zero.
    #[error("the sheet needs at least one tile along each lattice vector (got {}x{})", tiles[0], tiles[1])]
    Tiles {
        /// Tiles asked for.
        tiles: [usize; 2],
    },
    /// An edge of the sheet has more than two triangles, or two that disagree on orientation.
    #[error("the sheet mesh is not a manifold at the edge between vertices {} and {}", vertices[0], vertices[1])]
    NonManifold {
        /// The edge's vertices.
        vertices: [u32; 2],
    },
    /// The plate outline is degenerate (parallel or tilted tiling vectors).
    #[error("the sheet outline is degenerate (parallel, tilted or non-finite tiling vectors)")]
    Outline,
    /// K holds NaN or infinite entries.
    #[error("the stiffness K holds non-finite entries")]
    NonFiniteStiffness,
    /// Rest data of a plate element is invalid.
    #[error("{kind} element {element}: {source}")]
    Element {
        /// Element kind.
        kind: &'static str,
        /// Element index.
        element: usize,
        /// The problem.
        source: ShellError,
    },
    /// A load string is not one of the accepted forms.
    #[error(
        "load `{given}`: expected stretch:ANGLE:STRAIN, bend:ANGLE:DEG, twist:DEG, twist:ANGLE:DEG or pull-corner:LIFT (finite numbers)"
    )]
    LoadSyntax {
        /// The string given.
        given: String,
    },
    /// A load value is out of range.
    #[error(
        "load `{given}` is out of range (|strain| < 1, |angle| <= 180 deg, |lift| <= 1 sheet size)"
    )]
    LoadRange {
        /// The string given.
        given: String,
    },
    /// A loaded region holds no vertex.
    #[error("the {region} region holds no vertex: the sheet is too coarse for the region width")]
    EmptyRegion {
        /// Which region.
        region: &'static str,
    },
    /// Neither model was asked for.
    #[error("nothing to solve: ask for the native sheet, the homogenized plate, or both")]
    NothingToSolve,
    /// The linear solver failed to set up.
    #[error("linear solver: {0}")]
    Solve(#[from] SolveError),
    /// Newton failed at a load fraction.
    #[error("Newton failed at load fraction {fraction:.3}: {source}")]
    Newton {
        /// Load fraction.
        fraction: f64,
        /// The failure.
        source: NewtonError,
    },
    /// An element could not be evaluated.
    #[error(transparent)]
    Evaluation(#[from] ElementError),
    /// The progress callback cancelled the solve.
    #[error("cancelled")]
    Cancelled,
}

/// Which models to solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Which {
    /// The native tiles.
    pub native: bool,
    /// The homogenized plate.
    pub homogenized: bool,
}

/// What one model did under the load.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ModelReport {
    /// Curvature fitted to the mid-surface samples in the orthogonal direction \[1/m\].
    pub orthogonal_curvature: f64,
    /// Curvature fitted along the load direction \[1/m\].
    pub along_curvature: f64,
    /// Fitted twist \[1/m\].
    pub twist_curvature: f64,
    /// "anticlastic", "synclastic" or "single".
    pub curvature_kind: &'static str,
    /// Wall time per Newton iteration of the load increments \[s\].
    pub step_time_s: f64,
    /// Newton iterations of the load increments.
    pub newton_steps: usize,
    /// Wall time of the load increments \[s\].
    pub load_time_s: f64,
    /// Elastic energy at the full load \[J\].
    #[serde(rename = "energy_J")]
    pub energy_j: f64,
    /// Constraint (penalty) energy at the full load \[J\].
    #[serde(rename = "penalty_energy_J")]
    pub penalty_energy_j: f64,
    /// Vertices and triangles of the model's mesh.
    pub vertices: usize,
    /// Triangles.
    pub triangles: usize,
    /// Unknowns (positions and mid-edge tilts).
    pub unknowns: usize,
}

/// A solved model with its mesh.
pub struct SolvedModel {
    /// The report.
    pub report: ModelReport,
    /// The solve.
    pub solved: Solved,
    /// Triangles (vertex indices into the states' positions).
    pub triangles: Vec<[u32; 3]>,
}

/// The result of [`compare`].
pub struct Comparison {
    /// The load.
    pub load: LoadCase,
    /// Tiles.
    pub tiles: [usize; 2],
    /// The load frame on the outline.
    pub frame: SheetFrame,
    /// The native sheet, if solved.
    pub native: Option<SolvedModel>,
    /// The homogenized plate, if solved.
    pub homogenized: Option<SolvedModel>,
    /// RMS distance between each native cell's centroid and the centroid of the same tile of
    /// the homogenized plate, over the sheet size (DESIGN §8's mid-surface comparison).
    pub rms_distance_over_size: Option<f64>,
    /// Largest distance over the sheet size.
    pub max_distance_over_size: Option<f64>,
    /// The native tile centroids at the full load \[m\] (for plots).
    pub native_centroids: Vec<DVec3>,
}

/// The plate outline of an n x m sheet of a homogenized cell: origin and sides (DESIGN §8: the
/// cell's centroid at the centre of its tile, at K's reference plane).
pub fn outline(mesh: &PeriodicMesh, h: &Homogenized, tiles: [usize; 2]) -> (DVec3, [DVec3; 2]) {
    let r = &h.relaxed;
    let mut c = r.centroid(mesh);
    c.z = h.reference_plane_z;
    let origin = c - 0.5 * (r.ta + r.tb);
    (origin, [tiles[0] as f64 * r.ta, tiles[1] as f64 * r.tb])
}

/// Largest membrane stiffness `max(A_11, A_22)` of K \[N/m\] (the scale of the penalty and of
/// Newton's tolerance).
pub fn membrane_scale(k: &crate::stiffness::PlateStiffness) -> f64 {
    let a = k.a();
    a[0][0].max(a[1][1]).max(f64::MIN_POSITIVE)
}

/// What [`compare`] reports while it works.
pub enum Progress {
    /// A model is about to be built and solved ("native" or "homogenized"), with its size.
    Start {
        /// Which model.
        model: &'static str,
        /// Its triangles.
        triangles: usize,
    },
    /// A load increment of the current model finished.
    Step {
        /// Increments done (0 is the unloaded solve).
        done: usize,
        /// Increments in all.
        total: usize,
    },
}

fn fitted(frame: &SheetFrame, samples: &[(DVec3, f64)]) -> FittedCurvature {
    metrics::fit_curvature(frame, samples)
}

fn report<M: SheetModel>(
    model: &M,
    solved: &Solved,
    c: FittedCurvature,
    penalty: f64,
) -> ModelReport {
    ModelReport {
        orthogonal_curvature: c.orthogonal,
        along_curvature: c.along,
        twist_curvature: c.twist,
        curvature_kind: c.kind(0.02),
        step_time_s: solved.step_time_s(),
        newton_steps: solved.newton_steps(),
        load_time_s: solved.load_time_s(),
        energy_j: solved.energy_j(),
        penalty_energy_j: penalty,
        vertices: model.reference().positions.len(),
        triangles: model.triangles().len(),
        unknowns: solved.unknowns,
    }
}

/// Solves the native sheet and/or the homogenized plate of a homogenized cell `h` of `mesh`
/// under `load`, and compares them (DESIGN §8).
#[allow(clippy::too_many_arguments)]
pub fn compare(
    mesh: &PeriodicMesh,
    h: &Homogenized,
    material: Material,
    tiles: [usize; 2],
    load: &LoadCase,
    which: Which,
    settings: &SheetSettings,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<Comparison, SheetError> {
    if !which.native && !which.homogenized {
        return Err(SheetError::NothingToSolve);
    }
    let (origin, sides) = outline(mesh, h, tiles);
    let frame = SheetFrame::new(origin, sides, load.direction, settings.region_fraction);
    let a = membrane_scale(&h.stiffness);
    let stiffness = settings.penalty * a;
    let force = a * frame.size;
    // The native sheet's tile centroids at the reference are the sample points of both models.
    let native = if which.native {
        let sheet = NativeSheet::new(mesh, h, material, tiles)?;
        let go = progress(Progress::Start {
            model: "native",
            triangles: sheet.triangles().len(),
        });
        if !go {
            return Err(SheetError::Cancelled);
        }
        let solved = solve::solve_load(
            &sheet,
            load,
            &frame,
            settings,
            stiffness,
            force,
            &mut |d, t| progress(Progress::Step { done: d, total: t }),
        )?;
        let c0 = sheet.tile_centroids(&solved.unloaded);
        let c1 = sheet.tile_centroids(&solved.state);
        let samples: Vec<(DVec3, f64)> = c0.iter().zip(&c1).map(|(a, b)| (*a, b.z - a.z)).collect();
        let curvature = fitted(&frame, &samples);
        let sys = solve::SheetSystem::new(
            &sheet,
            load::constraints(
                load,
                &frame,
                &sheet.reference().positions,
                sheet.vertex_weights(),
                settings.max_patch_vertices,
            )?,
            stiffness,
        );
        let mut sys = sys;
        sys.set_fraction(load, &frame, 1.0);
        let pen = sys.penalty_energy(&solved.state);
        let rep = report(&sheet, &solved, curvature, pen);
        Some((sheet, solved, rep, c0, c1))
    } else {
        None
    };
    let plate = if which.homogenized {
        let area = sides[0].cross(sides[1]).z.abs();
        let n = settings.plate_size(&h.stiffness, area, tiles);
        let p = PlateSheet::new(&h.stiffness, origin, sides, tiles, n)?;
        if !progress(Progress::Start {
            model: "homogenized",
            triangles: p.triangles().len(),
        }) {
            return Err(SheetError::Cancelled);
        }
        let solved =
            solve::solve_load(&p, load, &frame, settings, stiffness, force, &mut |d, t| {
                progress(Progress::Step { done: d, total: t })
            })?;
        // Mid-surface samples: the plate's tile centroids, at the same material regions as
        // the native cells' centroids (a curved surface's chord offset then cancels).
        let c0 = p.tile_centroids(&solved.unloaded);
        let c1 = p.tile_centroids(&solved.state);
        let samples: Vec<(DVec3, f64)> = c0.iter().zip(&c1).map(|(a, b)| (*a, b.z - a.z)).collect();
        let curvature = fitted(&frame, &samples);
        let mut sys = solve::SheetSystem::new(
            &p,
            load::constraints(
                load,
                &frame,
                &p.reference().positions,
                p.vertex_weights(),
                settings.max_patch_vertices,
            )?,
            stiffness,
        );
        sys.set_fraction(load, &frame, 1.0);
        let pen = sys.penalty_energy(&solved.state);
        let rep = report(&p, &solved, curvature, pen);
        Some((p, solved, rep, c1))
    } else {
        None
    };
    let (mut rms, mut max, mut centroids) = (None, None, Vec::new());
    if let (Some((_, _, _, _, c1)), Some((_, _, _, pc1))) = (&native, &plate) {
        let d: Vec<f64> = c1
            .iter()
            .zip(pc1)
            .map(|(a, b)| (*a - *b).length())
            .collect();
        let n = d.len().max(1) as f64;
        rms = Some((d.iter().map(|x| x * x).sum::<f64>() / n).sqrt() / frame.size);
        max = Some(d.iter().fold(0.0f64, |m, x| m.max(*x)) / frame.size);
    }
    let native = native.map(|(sheet, solved, report, _, c1)| {
        centroids = c1;
        SolvedModel {
            report,
            triangles: sheet.triangles().to_vec(),
            solved,
        }
    });
    let homogenized = plate.map(|(p, solved, report, _)| SolvedModel {
        report,
        triangles: p.triangles().to_vec(),
        solved,
    });
    Ok(Comparison {
        load: *load,
        tiles,
        frame,
        native,
        homogenized,
        rms_distance_over_size: rms,
        max_distance_over_size: max,
        native_centroids: centroids,
    })
}

/// The deformed positions of a solved model's state (for output).
pub fn positions(state: &CellConfig) -> &[DVec3] {
    &state.positions
}
