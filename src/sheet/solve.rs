//! Solving a finite sheet under a load: the model's energy plus the averaged soft constraints of
//! [`super::load`], minimized by the project's Newton ([`crate::solve::newton()`], the same
//! settings as the cell's relaxation) in load increments `f = 1/N, 2/N, .., 1`, after a first
//! solve at `f = 0` (the native sheet's free edges let the reset cell's residual stress relax;
//! the plate starts in equilibrium).

use std::time::Instant;

use serde::Serialize;

use super::SheetError;
use super::load::{Constraint, LoadCase, SheetFrame, constraints, transform};
use super::model::SheetModel;
use crate::shell::Order;
use crate::shell::assembly::{ElementError, GlobalPattern};
use crate::shell::config::CellConfig;
use crate::solve::{NewtonSettings, Objective, SparseLdlt, SymmetricPattern, newton};

/// Settings of a sheet solve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SheetSettings {
    /// Load increments after the unloaded solve.
    pub load_steps: usize,
    /// Width of the loaded regions over the sheet's extent along the load \[-\].
    pub region_fraction: f64,
    /// Most vertices one averaged constraint reads (an evenly spread subset beyond it).
    pub max_patch_vertices: usize,
    /// Penalty stiffness of a constraint over the largest membrane stiffness `max A_ii` \[-\].
    pub penalty: f64,
    /// Triangles of the homogenized plate (about); `None` (the default): from
    /// `plate_edge_length`, or else from the material's length scale (see [`Self::plate_size`]).
    pub plate_triangles: Option<usize>,
    /// Edge length of the homogenized plate's grid \[m\] (when `plate_triangles` is `None`);
    /// `None` (the default): `plate_edge_over_length` times the plate's bending length.
    pub plate_edge_length: Option<f64>,
    /// The default plate's edge length over its bending length `sqrt(12 D/A)` \[-\].
    pub plate_edge_over_length: f64,
    /// The default plate's least number of triangles per tile.
    pub plate_min_triangles_per_tile: usize,
    /// The most triangles any plate gets from an edge length (a budget: beyond it the plate's
    /// mesh error grows with the sheet again).
    pub plate_max_triangles: usize,
    /// Newton settings; `gradient_tolerance` is relative to `max A_ii` times the sheet size (a
    /// force).
    pub newton: NewtonSettings,
}

impl Default for SheetSettings {
    fn default() -> Self {
        Self {
            load_steps: 8,
            region_fraction: 0.15,
            max_patch_vertices: 300,
            penalty: 1e3,
            plate_triangles: None,
            plate_edge_length: None,
            plate_edge_over_length: 1.0,
            plate_min_triangles_per_tile: 112,
            plate_max_triangles: 200_000,
            newton: NewtonSettings {
                gradient_tolerance: 1e-9,
                max_iterations: 100,
                ..NewtonSettings::default()
            },
        }
    }
}

/// The homogenized plate's bending length `sqrt(12 min(D_11, D_22) / max(A_11, A_22))` \[m\]:
/// the thickness of a uniform plate with K's membrane and bending stiffness (the shorter of its
/// two axes), the scale of a plate's edge layers (`None` for a K without positive diagonals).
pub fn bending_length(k: &crate::stiffness::PlateStiffness) -> Option<f64> {
    let (a, d) = (k.a(), k.d());
    let am = a[0][0].max(a[1][1]);
    let dm = d[0][0].min(d[1][1]);
    let l = (12.0 * dm / am).sqrt();
    (l.is_finite() && l > 0.0).then_some(l)
}

impl SheetSettings {
    /// Triangles of the homogenized plate of a `tiles` sheet of outline area `area` \[m^2\] and
    /// stiffness `k`: `plate_triangles` when set; else two per square of `plate_edge_length`;
    /// else two per square of `plate_edge_over_length` bending lengths ([`bending_length`]),
    /// at least `plate_min_triangles_per_tile` per tile, so that the plate's elements keep
    /// their size against the material, not against the sheet, and its discretization error
    /// does not grow with the tile count. An edge length gives at most `plate_max_triangles`.
    pub fn plate_size(
        &self,
        k: &crate::stiffness::PlateStiffness,
        area: f64,
        tiles: [usize; 2],
    ) -> usize {
        if let Some(n) = self.plate_triangles {
            return n;
        }
        let cap = self.plate_max_triangles.max(8);
        let from_edge = |h: f64| {
            let n = 2.0 * area.abs() / (h * h);
            if n.is_finite() {
                (n.round() as usize).clamp(8, cap)
            } else {
                cap
            }
        };
        if let Some(h) = self.plate_edge_length.filter(|h| *h > 0.0) {
            return from_edge(h);
        }
        let floor = self
            .plate_min_triangles_per_tile
            .saturating_mul(tiles[0])
            .saturating_mul(tiles[1])
            .clamp(8, cap);
        match bending_length(k) {
            Some(l) if self.plate_edge_over_length > 0.0 => {
                from_edge(self.plate_edge_over_length * l).max(floor)
            }
            _ => floor,
        }
    }
}

/// One load increment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StepReport {
    /// Load fraction.
    pub fraction: f64,
    /// Newton iterations.
    pub newton_steps: usize,
    /// Wall time of the increment \[s\].
    pub time_s: f64,
    /// Elastic energy at its end \[J\].
    pub energy_j: f64,
    /// Constraint (penalty) energy at its end \[J\].
    pub penalty_j: f64,
}

/// A solved sheet.
#[derive(Clone, Debug)]
pub struct Solved {
    /// The state at the unloaded solve (f = 0): the reference the metrics compare against.
    pub unloaded: CellConfig,
    /// The state at the full load.
    pub state: CellConfig,
    /// One report per increment, the unloaded solve first.
    pub steps: Vec<StepReport>,
    /// Unknowns.
    pub unknowns: usize,
    /// Constraints.
    pub constraints: usize,
}

impl Solved {
    /// Newton iterations of the load increments (the unloaded solve excluded).
    pub fn newton_steps(&self) -> usize {
        self.steps.iter().skip(1).map(|s| s.newton_steps).sum()
    }

    /// Wall time of the load increments \[s\].
    pub fn load_time_s(&self) -> f64 {
        self.steps.iter().skip(1).map(|s| s.time_s).sum()
    }

    /// Wall time per Newton iteration of the load increments \[s\].
    pub fn step_time_s(&self) -> f64 {
        self.load_time_s() / self.newton_steps().max(1) as f64
    }

    /// Elastic energy at the full load \[J\].
    pub fn energy_j(&self) -> f64 {
        self.steps.last().map_or(0.0, |s| s.energy_j)
    }
}

/// Energy + averaged soft constraints of one model at one load fraction: the Newton objective.
pub struct SheetSystem<'a, M: SheetModel> {
    model: &'a M,
    constraints: Vec<Constraint>,
    /// Per constraint: (reduced DOF, coefficient w_i n_a) of every term.
    terms: Vec<Vec<(u32, f64)>>,
    targets: Vec<f64>,
    stiffness: f64,
    pattern: GlobalPattern,
    model_triplets: usize,
    triplets: Vec<f64>,
    last_elastic: f64,
}

impl<'a, M: SheetModel> SheetSystem<'a, M> {
    /// The system of `model` with `constraints` of penalty stiffness `stiffness` \[N/m\].
    pub fn new(model: &'a M, constraints: Vec<Constraint>, stiffness: f64) -> Self {
        let dofs = model.dofs();
        let terms: Vec<Vec<(u32, f64)>> = constraints
            .iter()
            .map(|c| {
                let mut t = Vec::new();
                for (&v, &w) in c.vertices.iter().zip(&c.weights) {
                    let base = dofs.vertex_dof(v).expect("plain DOF maps pin nothing");
                    for ax in 0..3 {
                        if c.dir[ax] != 0.0 {
                            t.push((base + ax as u32, w * c.dir[ax]));
                        }
                    }
                }
                t
            })
            .collect();
        let mut cliques = model.cliques();
        let model_triplets = model.triplet_count();
        debug_assert_eq!(cliques.triplets(), model_triplets);
        for t in &terms {
            cliques.push(t.iter().map(|&(dof, _)| dof));
        }
        cliques.push_diagonal(dofs.len());
        let pattern = GlobalPattern::new(dofs.len(), &cliques);
        let triplets = vec![0.0; pattern.triplets()];
        let targets = constraints
            .iter()
            .map(|c| c.dir.dot(c.reference_mean))
            .collect();
        Self {
            model,
            constraints,
            terms,
            targets,
            stiffness,
            pattern,
            model_triplets,
            triplets,
            last_elastic: 0.0,
        }
    }

    /// Sets the constraint targets for load fraction `f`.
    pub fn set_fraction(&mut self, load: &LoadCase, frame: &SheetFrame, f: f64) {
        for (t, c) in self.targets.iter_mut().zip(&self.constraints) {
            *t = c
                .dir
                .dot(transform(load, frame, c.anchor, f, c.reference_mean));
        }
    }

    /// Constraint residuals `n . mean - target` \[m\].
    fn residuals(&self, state: &CellConfig) -> Vec<f64> {
        self.constraints
            .iter()
            .zip(&self.targets)
            .map(|(c, t)| {
                let m: f64 = c
                    .vertices
                    .iter()
                    .zip(&c.weights)
                    .map(|(&v, &w)| w * c.dir.dot(state.positions[v as usize]))
                    .sum();
                m - t
            })
            .collect()
    }

    /// Penalty energy at a state \[J\].
    pub fn penalty_energy(&self, state: &CellConfig) -> f64 {
        self.residuals(state)
            .iter()
            .map(|r| 0.5 * self.stiffness * r * r)
            .sum()
    }

    /// Elastic energy of the last evaluation \[J\].
    pub fn elastic_energy(&self) -> f64 {
        self.last_elastic
    }
}

impl<M: SheetModel> Objective for SheetSystem<'_, M> {
    type State = CellConfig;
    type Error = ElementError;

    fn pattern(&self) -> &SymmetricPattern {
        &self.pattern.pattern
    }

    fn value(&mut self, state: &CellConfig) -> Result<f64, ElementError> {
        let e = self
            .model
            .evaluate(state, Order::Energy, &mut [], &mut self.triplets)?;
        self.last_elastic = e;
        Ok(e + self.penalty_energy(state))
    }

    fn derivatives(
        &mut self,
        state: &CellConfig,
        grad: &mut [f64],
        hessian: &mut [f64],
    ) -> Result<f64, ElementError> {
        grad.fill(0.0);
        let e = self
            .model
            .evaluate(state, Order::Hessian, grad, &mut self.triplets)?;
        self.last_elastic = e;
        let r = self.residuals(state);
        let k = self.stiffness;
        let mut t = self.model_triplets;
        let mut pen = 0.0;
        for (terms, &ri) in self.terms.iter().zip(&r) {
            pen += 0.5 * k * ri * ri;
            for &(d, c) in terms {
                grad[d as usize] += k * ri * c;
            }
            for a in 0..terms.len() {
                for b in 0..=a {
                    self.triplets[t] = k * terms[a].1 * terms[b].1;
                    t += 1;
                }
            }
        }
        // The diagonal entries that make the pattern square carry nothing.
        self.triplets[t..].fill(0.0);
        self.pattern.gather(&self.triplets, hessian);
        Ok(e + pen)
    }

    fn advance(&self, state: &CellConfig, dq: &[f64], step: f64) -> CellConfig {
        let mut s = state.clone();
        self.model.dofs().apply(&mut s, dq, step);
        s
    }
}

/// Solves `model` under `load` on the outline `frame`: the unloaded solve, then
/// `settings.load_steps` increments. `force_scale` \[N\] scales the Newton gradient tolerance
/// and `stiffness` \[N/m\] is the constraints' penalty. `progress(done, total)` is called after
/// every increment; returning `false` cancels ([`SheetError::Cancelled`]).
pub fn solve_load<M: SheetModel>(
    model: &M,
    load: &LoadCase,
    frame: &SheetFrame,
    settings: &SheetSettings,
    stiffness: f64,
    force_scale: f64,
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<Solved, SheetError> {
    let reference = model.reference();
    let cs = constraints(
        load,
        frame,
        &reference.positions,
        model.vertex_weights(),
        settings.max_patch_vertices,
    )?;
    let ncons = cs.len();
    let mut system = SheetSystem::new(model, cs, stiffness);
    let mut ldlt = SparseLdlt::new(system.pattern().clone())?;
    let mut newton_settings = settings.newton;
    newton_settings.gradient_tolerance *= force_scale;
    let n = settings.load_steps.max(1);
    let mut state = reference.clone();
    let mut steps = Vec::with_capacity(n + 1);
    let mut unloaded = None;
    for s in 0..=n {
        let f = s as f64 / n as f64;
        system.set_fraction(load, frame, f);
        let t = Instant::now();
        let (next, report) =
            newton(&mut system, state, &mut ldlt, &newton_settings).map_err(|source| {
                SheetError::Newton {
                    fraction: f,
                    source,
                }
            })?;
        state = next;
        let time_s = t.elapsed().as_secs_f64();
        let penalty_j = system.penalty_energy(&state);
        steps.push(StepReport {
            fraction: f,
            newton_steps: report.iterations,
            time_s,
            energy_j: report.value - penalty_j,
            penalty_j,
        });
        if s == 0 {
            unloaded = Some(state.clone());
        }
        if !progress(s, n) {
            return Err(SheetError::Cancelled);
        }
    }
    Ok(Solved {
        unloaded: unloaded.expect("the unloaded solve ran"),
        state,
        steps,
        unknowns: model.dofs().len(),
        constraints: ncons,
    })
}

/// One Newton solve of `model` under `load` at fraction `f`, started from `start` (a warm
/// start: the interactive sheet of the app re-solves from its last state when a handle moves).
/// `ldlt` keeps the factorization between calls: its symbolic analysis is reused while the
/// system's sparsity pattern (set by the loaded regions) stays the same, so a handle move
/// costs numeric factorizations only. Returns the state and its Newton iterations.
#[allow(clippy::too_many_arguments)]
pub fn solve_from<M: SheetModel>(
    model: &M,
    load: &LoadCase,
    frame: &SheetFrame,
    settings: &SheetSettings,
    stiffness: f64,
    force_scale: f64,
    f: f64,
    start: CellConfig,
    ldlt: &mut Option<SparseLdlt>,
) -> Result<(CellConfig, usize), SheetError> {
    let reference = model.reference();
    let cs = constraints(
        load,
        frame,
        &reference.positions,
        model.vertex_weights(),
        settings.max_patch_vertices,
    )?;
    let mut system = SheetSystem::new(model, cs, stiffness);
    system.set_fraction(load, frame, f);
    if ldlt
        .as_ref()
        .is_none_or(|l| l.pattern() != system.pattern())
    {
        *ldlt = Some(SparseLdlt::new(system.pattern().clone())?);
    }
    let ldlt = ldlt.as_mut().expect("set above");
    let mut newton_settings = settings.newton;
    newton_settings.gradient_tolerance *= force_scale;
    let (state, report) = newton(&mut system, start, ldlt, &newton_settings).map_err(|source| {
        SheetError::Newton {
            fraction: f,
            source,
        }
    })?;
    Ok((state, report.iterations))
}
