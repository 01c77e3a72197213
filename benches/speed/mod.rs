//! The speed table of issue 14, shared by `benches/fold.rs` and `benches/homogenize.rs`: Miura-ori
//! cells at ~1k, ~5k and ~20k vertices with each bending operator; per case the unknowns and
//! nnz(L) of the fold system, homogenization of the flat and of the folded state, the mean fold
//! step with its Newton iterations and factorizations, its ratio to the floor (one numeric
//! factorization + one solve of the same Hessian, best of 3), the step's time split
//! (factorization, solves, assembly, other) and the crease-mode computation against a step, with
//! and without the setup it shares with the steps (patterns, symbolic analyses; the flat modes
//! run beside the symbolic analysis, so "without" is what they add to it); and the
//! homogenization stages of the flat and of the folded state, the first time on the mesh and
//! again (its patterns, symmetry action, reduction plans and analyses kept from the first),
//! and on the paper operator's row the default pipeline's pair: its folded state homogenized
//! with the mid-edge operator, the first time (no mid-edge pattern on the mesh yet) and again.
//! Wall and CPU seconds (`getrusage`, all threads) side by side; `uptime` before and after.
//!
//! Environment: `FOLDMAT_BENCH_QUICK=1` skips ~20k; `FOLDMAT_BENCH_SIZES=0,2` picks sizes (0:
//! ~1k, 1: ~5k, 2: ~20k); `FOLDMAT_BENCH_STEPS` (default 3) fold
//! steps are timed per case; `FOLDMAT_BENCH_BENDING=paper|midedge` runs one operator only;
//! `FOLDMAT_BENCH_REUSE`, `FOLDMAT_BENCH_PREDICTOR`, `FOLDMAT_BENCH_EXACT` (`0` or `1`) override
//! the fold's `newton.reuse_factorization`, `predictor` and `exact_penalty_hessian`, and
//! `FOLDMAT_BENCH_RELAX_REUSE` the homogenization's `relax.reuse_factorization`, and
//! `FOLDMAT_BENCH_MIN_SHIFT` (a number) fixes the fold's smallest Newton shift
//! (`newton.min_shift`, no `min_shift_floor` schedule) and `FOLDMAT_BENCH_FOLD_TOLERANCE` the fold's
//! `newton.gradient_tolerance` (relative to E h L) (to measure each lever); `FOLDMAT_BENCH_PAR=1` also times the floor with faer's `Par::rayon(2)`;
//! `FOLDMAT_BENCH_TRAJECTORY=1` also folds each selected case's whole trajectory (default
//! settings: to 60 deg) and prints its wall and CPU time, modes included, and its mean step
//! against the floor of its last state's Hessian; then folds it again with the floor measured
//! between steps (at every (steps / 6)-th state: six or seven) and prints that run's mean step against the
//! mean of those floors, the two measured in the same stretch of time.

use std::time::Instant;

use foldmat::pattern::Pattern;
use foldmat::pipeline::convergence::process_cpu_seconds;
use foldmat::pipeline::{self, RunSettings};
use foldmat::shell::Order;
use foldmat::shell::config::CellConfig;
use foldmat::shell::dofs::Gauge;
use foldmat::shell::energy::{BendingModel, CreaseModel, ShellEnergy, ShellSystem};
use foldmat::solve::SparseLdlt;

/// Edge lengths of the Miura cases \[m\] (about 1k, 5k and 20k vertices).
const MIURA_EDGES: [f64; 3] = [7.8e-4, 3.5e-4, 1.7e-4];

/// Default settings with a uniform mesh of this edge length (the shipped Miura-ori is graded
/// towards its creases; the table's sizes are uniform meshes, as in the issue).
fn uniform(edge: f64) -> RunSettings {
    let mut settings = RunSettings::default();
    settings.mesh.edge_length = Some(edge);
    settings.mesh.crease_refinement = Some(1.0);
    settings.mesh.vertex_refinement = Some(1.0);
    settings
}

/// Wall and CPU seconds of a piece of work.
#[derive(Clone, Copy, Default)]
struct WallCpu {
    wall: f64,
    cpu: f64,
}

impl WallCpu {
    fn measure<T>(f: impl FnOnce() -> T) -> (T, Self) {
        let (w, c) = (Instant::now(), process_cpu_seconds());
        let out = f();
        let t = WallCpu {
            wall: w.elapsed().as_secs_f64(),
            cpu: process_cpu_seconds() - c,
        };
        (out, t)
    }
}

impl std::fmt::Display for WallCpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.3} / {:.3}", self.wall, self.cpu)
    }
}

/// One row of the table.
struct Row {
    bending: BendingModel,
    vertices: usize,
    unknowns: usize,
    factor_nnz: usize,
    homogenize_flat: WallCpu,
    homogenize_folded: WallCpu,
    folded_deg: f64,
    step: WallCpu,
    its: f64,
    factorizations: f64,
    floor: f64,
    factorize: f64,
    solves: f64,
    assembly: f64,
    modes: WallCpu,
    /// Of `modes.wall`, the systems' patterns and symbolic analyses that the steps share.
    setup: f64,
    /// Stage timings of the folded-state homogenization and whether it fell back to the full
    /// reset.
    homogenize_split: Option<(foldmat::homogenize::HomogenizeTimings, bool)>,
    /// The same, homogenizing the folded state a second time (the mesh's patterns and
    /// analyses kept from the first).
    homogenize_again: Option<(foldmat::homogenize::HomogenizeTimings, bool)>,
    /// The flat state's, the first time and again.
    flat_split: Option<(foldmat::homogenize::HomogenizeTimings, bool)>,
    flat_again: Option<(foldmat::homogenize::HomogenizeTimings, bool)>,
    /// The default pipeline's pair on the paper operator's row: its folded state homogenized
    /// with the mid-edge operator (the default), the first time (before the mid-edge row
    /// builds that operator's patterns on the mesh) and again.
    default_first: Option<(foldmat::homogenize::HomogenizeTimings, bool)>,
    default_again: Option<(foldmat::homogenize::HomogenizeTimings, bool)>,
}

fn uptime() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

/// Runs and prints the table; `homogenize` adds the homogenization columns.
pub fn issue_table(homogenize: bool) {
    let quick = std::env::var_os("FOLDMAT_BENCH_QUICK").is_some();
    let steps: usize = std::env::var("FOLDMAT_BENCH_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let only = std::env::var("FOLDMAT_BENCH_BENDING").ok();
    let pattern = Pattern::load(format!(
        "{}/patterns/miura.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    println!(
        "## Issue 14 speed table: patterns/miura.toml, {steps} fold steps per case, wall / CPU s"
    );
    println!("load average before: {}", uptime());
    let sizes: Option<Vec<usize>> = std::env::var("FOLDMAT_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|t| t.trim().parse().ok()).collect());
    let edges: Vec<f64> = MIURA_EDGES
        .iter()
        .enumerate()
        .filter(|(i, _)| sizes.as_ref().map_or(!quick || *i < 2, |s| s.contains(i)))
        .map(|(_, e)| *e)
        .collect();
    let mut rows = Vec::new();
    for &edge in &edges {
        for bending in [BendingModel::Paper, BendingModel::Midedge] {
            if only.as_deref().is_some_and(|o| o != bending.name()) {
                continue;
            }
            let row = case(&pattern, edge, bending, steps, homogenize);
            print_row(&row, homogenize, rows.is_empty());
            rows.push(row);
        }
    }
    println!("load average after: {}", uptime());
    if std::env::var_os("FOLDMAT_BENCH_TRAJECTORY").is_some() {
        trajectories(&pattern, &edges, only.as_deref());
    }
    println!("\n### Time split of a fold step (wall s per step)");
    println!(
        "| bending | vertices | step s | factorization s | solves s | assembly s | other s | factorizations/step | modes s (wall / CPU) | of which setup s | modes / step | modes without setup / step |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let other = r.step.wall - r.factorize - r.solves - r.assembly;
        println!(
            "| {} | {} | {:.3} | {:.3} ({:.0} %) | {:.3} ({:.0} %) | {:.3} ({:.0} %) | {:.3} ({:.0} %) | {:.2} | {} | {:.3} | {:.2} | {:.2} |",
            r.bending.name(),
            r.vertices,
            r.step.wall,
            r.factorize,
            100.0 * r.factorize / r.step.wall,
            r.solves,
            100.0 * r.solves / r.step.wall,
            r.assembly,
            100.0 * r.assembly / r.step.wall,
            other,
            100.0 * other / r.step.wall,
            r.factorizations,
            r.modes,
            r.setup,
            r.modes.wall / r.step.wall,
            (r.modes.wall - r.setup) / r.step.wall,
        );
    }
    if !homogenize {
        return;
    }
    println!("\n### Homogenization of the flat and of the folded state: stages (wall s)");
    println!(
        "| bending | vertices | total | reset | relax | assemble | symbolic | factorize | solves | integrate | fell back to full reset |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let runs = [
            ("flat, first", &r.flat_split),
            ("flat, again", &r.flat_again),
            ("folded, first", &r.homogenize_split),
            ("folded, again", &r.homogenize_again),
            ("folded, mid-edge homogenization, first", &r.default_first),
            ("folded, mid-edge homogenization, again", &r.default_again),
        ];
        for (run, (t, fallback)) in runs
            .into_iter()
            .filter_map(|(run, t)| t.as_ref().map(|t| (run, t)))
        {
            println!(
                "| {} ({run}) | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} |",
                r.bending.name(),
                r.vertices,
                t.total,
                t.reset,
                t.relax,
                t.assemble,
                t.symbolic,
                t.factorize,
                t.solve,
                t.integrate,
                if *fallback { "yes" } else { "no" }
            );
        }
    }
}

fn print_row(r: &Row, homogenize: bool, header: bool) {
    if header {
        if homogenize {
            println!(
                "| bending | vertices | unknowns | nnz(L) | homogenize flat s | homogenize folded s | folded at deg | fold step s | Newton its/step | floor s | step / (1 factorization + 1 solve) |"
            );
            println!("|---|---|---|---|---|---|---|---|---|---|---|");
        } else {
            println!(
                "| bending | vertices | unknowns | nnz(L) | fold step s | Newton its/step | floor s | step / (1 factorization + 1 solve) |"
            );
            println!("|---|---|---|---|---|---|---|---|");
        }
    }
    let common = format!(
        "| {} | {} | {} | {:.2}M |",
        r.bending.name(),
        r.vertices,
        r.unknowns,
        r.factor_nnz as f64 / 1e6
    );
    let fold = format!(
        " {} | {:.2} | {:.4} | {:.2} |",
        r.step,
        r.its,
        r.floor,
        r.step.wall / r.floor
    );
    if homogenize {
        println!(
            "{common} {} | {} | {:.1} |{fold}",
            r.homogenize_flat, r.homogenize_folded, r.folded_deg
        );
    } else {
        println!("{common}{fold}");
    }
}

/// `FOLDMAT_BENCH_FOLD_TOLERANCE`, where set, as the fold's Newton tolerance.
fn fold_tolerance(settings: &mut RunSettings) {
    if let Some(v) = std::env::var("FOLDMAT_BENCH_FOLD_TOLERANCE")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        settings.fold.newton.gradient_tolerance = v;
    }
}

fn case(pattern: &Pattern, edge: f64, bending: BendingModel, steps: usize, homog: bool) -> Row {
    let mut settings = uniform(edge);
    settings.fold.bending = bending;
    settings.fold.max_steps = steps;
    settings.homogenize.bending = bending;
    let flag = |name: &str| std::env::var(name).ok().map(|v| v == "1");
    if let Some(on) = flag("FOLDMAT_BENCH_REUSE") {
        settings.fold.newton.reuse_factorization = on;
    }
    if let Some(on) = flag("FOLDMAT_BENCH_PREDICTOR") {
        settings.fold.predictor = on;
    }
    if let Some(on) = flag("FOLDMAT_BENCH_EXACT") {
        settings.fold.exact_penalty_hessian = on;
    }
    if let Some(on) = flag("FOLDMAT_BENCH_RELAX_REUSE") {
        settings.homogenize.relax.reuse_factorization = on;
    }
    if let Some(v) = std::env::var("FOLDMAT_BENCH_MIN_SHIFT")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        settings.fold.newton.min_shift = v;
        settings.fold.newton.min_shift_floor = None;
    }
    fold_tolerance(&mut settings);
    let m = pipeline::mesh(pattern, &settings).unwrap();
    let mesh = m.mesh;
    // CPU seconds at the start and at each observed step (step 0 comes after the modes).
    let mut marks: Vec<(f64, f64)> = Vec::new();
    let t0 = Instant::now();
    let c0 = process_cpu_seconds();
    let out = pipeline::fold(&mesh, &pattern.material, &settings, &mut |_, _| {
        marks.push((t0.elapsed().as_secs_f64(), process_cpu_seconds() - c0));
        true
    })
    .unwrap();
    let n_steps = out.steps.len() - 1;
    let (w0, cpu0) = marks[0];
    let (w1, cpu1) = *marks.last().unwrap();
    let per = |x: f64| x / n_steps as f64;
    let step = WallCpu {
        wall: per(w1 - w0),
        cpu: per(cpu1 - cpu0),
    };
    let modes = WallCpu {
        wall: w0,
        cpu: cpu0,
    };
    let its = per(out.steps[1..]
        .iter()
        .map(|s| s.newton_iterations as f64)
        .sum());
    let (unknowns, factor_nnz, floor) = floor(&mesh, pattern, bending, out.last_state());
    let mut homogenize_split = None;
    let mut homogenize_again = None;
    let (mut flat_split, mut flat_again) = (None, None);
    let (mut default_first, mut default_again) = (None, None);
    let (homogenize_flat, homogenize_folded) = if homog {
        let h = |state: &CellConfig| {
            WallCpu::measure(|| {
                pipeline::homogenize(&mesh, &pattern.material, state, &settings).unwrap()
            })
        };
        let (first, flat) = h(&CellConfig::flat(&mesh));
        flat_split = Some((first.timings, first.reset_fallback.is_some()));
        let again = h(&CellConfig::flat(&mesh)).0;
        flat_again = Some((again.timings, again.reset_fallback.is_some()));
        let (folded, t) = h(out.last_state());
        homogenize_split = Some((folded.timings, folded.reset_fallback.is_some()));
        let again = h(out.last_state()).0;
        for _ in 0..std::env::var("PROBE_REPEAT")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0usize)
        {
            h(out.last_state());
        }
        homogenize_again = Some((again.timings, again.reset_fallback.is_some()));
        if bending == BendingModel::Paper {
            let mut default = settings.clone();
            default.homogenize.bending = BendingModel::Midedge;
            let h = || {
                let h = pipeline::homogenize(&mesh, &pattern.material, out.last_state(), &default);
                let h = h.unwrap();
                Some((h.timings, h.reset_fallback.is_some()))
            };
            default_first = h();
            default_again = h();
        }
        (flat, t)
    } else {
        Default::default()
    };
    Row {
        bending,
        vertices: mesh.vertex_count(),
        unknowns,
        factor_nnz,
        homogenize_flat,
        homogenize_folded,
        folded_deg: out.last_step().fold_magnitude_deg,
        step,
        its,
        factorizations: per(out.factorizations as f64),
        floor,
        factorize: per(out.factorize_s),
        solves: per(out.solve_s),
        assembly: per(out.assembly_s),
        modes,
        setup: out.setup_s,
        homogenize_split,
        homogenize_again,
        flat_split,
        flat_again,
        default_first,
        default_again,
    }
}

/// The floor's system: the fold Hessian of a mesh (free creases), its analysis, and the
/// Hessian of the state last loaded, shifted by 1e-9 of its largest diagonal entry.
struct FloorProbe {
    system: ShellSystem,
    ldlt: SparseLdlt,
    g: Vec<f64>,
    h: Vec<f64>,
}

impl FloorProbe {
    fn new(mesh: &foldmat::mesh::PeriodicMesh, pattern: &Pattern, bending: BendingModel) -> Self {
        let energy = ShellEnergy::with_bending(
            mesh,
            pattern.material,
            CreaseModel::Hinge { stiffness: 0.0 },
            bending,
            None,
        )
        .unwrap();
        let system = ShellSystem::new(energy, mesh, Gauge::Folding);
        let n = system.dofs().len();
        let nnz = system.pattern().nnz();
        let ldlt = SparseLdlt::new(system.pattern().clone()).unwrap();
        Self {
            system,
            ldlt,
            g: vec![0.0; n],
            h: vec![0.0; nnz],
        }
    }

    /// Assembles the shifted Hessian at `state`.
    fn load(&mut self, state: &CellConfig) {
        self.system
            .evaluate(state, Order::Hessian, &mut self.g, Some(&mut self.h))
            .unwrap();
        let pattern = self.system.pattern();
        let diag: Vec<usize> = (0..self.g.len())
            .map(|i| pattern.slot(i, i).unwrap())
            .collect();
        let scale = diag.iter().fold(0.0f64, |m, &k| m.max(self.h[k]));
        for &k in &diag {
            self.h[k] += 1e-9 * scale;
        }
    }

    /// One numeric factorization and one solve of the loaded Hessian, best of 3 (wall, CPU).
    fn best_of_3(&mut self) -> (f64, f64) {
        let mut best = (f64::INFINITY, f64::INFINITY);
        for _ in 0..3 {
            let (_, t) = WallCpu::measure(|| {
                let _ = self.ldlt.factorize(&self.h);
                let mut b = self.g.clone();
                self.ldlt.solve_vec(&mut b).unwrap();
            });
            best = (best.0.min(t.wall), best.1.min(t.cpu));
        }
        best
    }
}

/// Unknowns, nnz(L) and the floor (one numeric factorization + one solve of the fold Hessian at
/// `state`, best of 3, wall s) of the fold system.
pub fn floor(
    mesh: &foldmat::mesh::PeriodicMesh,
    pattern: &Pattern,
    bending: BendingModel,
    state: &CellConfig,
) -> (usize, usize, f64) {
    let mut probe = FloorProbe::new(mesh, pattern, bending);
    probe.load(state);
    let n = probe.g.len();
    // faer's sequential factorization, then the default (the tree-parallel one where the
    // factor allows it).
    probe.ldlt.set_tree_parallel(false);
    let faer_seq = probe.best_of_3();
    let mut par_line = String::new();
    if std::env::var_os("FOLDMAT_BENCH_PAR").is_some() {
        // faer's own parallel dense kernels on 2 threads.
        probe.ldlt.set_parallelism(faer::Par::rayon(2));
        let t = probe.best_of_3();
        par_line = format!(", faer Par::rayon(2) {:.3} / {:.3}", t.0, t.1);
        probe.ldlt.set_parallelism(faer::Par::Seq);
    }
    probe.ldlt.set_tree_parallel(true);
    let best = probe.best_of_3();
    let ldlt = &probe.ldlt;
    let rate = match ldlt.factor_flops() {
        Some(flops) => format!(
            "{:.2} GFlop, {:.1} GFlop/s",
            flops / 1e9,
            flops / best.0 / 1e9
        ),
        None => "below the tree schedule's size".to_string(),
    };
    println!(
        "floor at {n} unknowns (factorization + solve, best of 3, wall / CPU s): faer sequential {:.3} / {:.3}{par_line}, default ({}) {:.3} / {:.3} ({rate})",
        faer_seq.0,
        faer_seq.1,
        if ldlt.is_tree_parallel() {
            "tree-parallel"
        } else {
            "faer sequential"
        },
        best.0,
        best.1,
    );
    (n, ldlt.factor_nnz(), best.0)
}

/// The trajectory of `settings` again, the floor (as [`floor`], default factorization)
/// measured at every `every`-th state from the observer, between steps: its mean step (the
/// steps' own times) against the mean of those floors, both taken in the same stretch of
/// time. On a shared machine whose speed drifts (2x over minutes here) a floor measured once,
/// after the run, can land in another phase than the steps it is compared with.
fn interleaved_ratio(
    mesh: &foldmat::mesh::PeriodicMesh,
    pattern: &Pattern,
    settings: &RunSettings,
    every: usize,
) -> (f64, f64, usize) {
    let mut probe = FloorProbe::new(mesh, pattern, settings.fold.bending);
    let mut floors = Vec::new();
    let out = pipeline::fold(mesh, &pattern.material, settings, &mut |step, state| {
        if step.step > 0 && step.step % every == 0 {
            probe.load(state);
            floors.push(probe.best_of_3().0);
        }
        true
    })
    .unwrap();
    let steps = &out.steps[1..];
    let mean_step = steps.iter().map(|s| s.time_s).sum::<f64>() / steps.len() as f64;
    let mean_floor = floors.iter().sum::<f64>() / floors.len().max(1) as f64;
    (mean_step, mean_floor, floors.len())
}

/// Whole trajectories with the default fold settings (to 60 deg), one per selected case.
fn trajectories(pattern: &Pattern, edges: &[f64], only: Option<&str>) {
    // The rows are printed after the runs: the floor prints its own line as it is measured.
    let mut rows = Vec::new();
    for &edge in edges {
        for bending in [BendingModel::Paper, BendingModel::Midedge] {
            if only.is_some_and(|o| o != bending.name()) {
                continue;
            }
            let mut settings = uniform(edge);
            settings.fold.bending = bending;
            fold_tolerance(&mut settings);
            let mesh = pipeline::mesh(pattern, &settings).unwrap().mesh;
            let load = uptime();
            let mut first: Option<(f64, f64)> = None;
            let t0 = Instant::now();
            let c0 = process_cpu_seconds();
            let (out, total) = WallCpu::measure(|| {
                pipeline::fold(&mesh, &pattern.material, &settings, &mut |_, _| {
                    first.get_or_insert((t0.elapsed().as_secs_f64(), process_cpu_seconds() - c0));
                    true
                })
                .unwrap()
            });
            let (mw, mc) = first.unwrap();
            let steps = out.steps.len() - 1;
            let per = |x: f64| x / steps as f64;
            let its: usize = out.steps[1..].iter().map(|s| s.newton_iterations).sum();
            let step_wall = per(total.wall - mw);
            let (_, _, floor_s) = floor(&mesh, pattern, bending, out.last_state());
            let (again_step, again_floor, samples) =
                interleaved_ratio(&mesh, pattern, &settings, (steps / 6).max(1));
            rows.push(format!(
                "| {} | {} | {steps} | {:.2} | {total} | {mw:.3} / {mc:.3} ({:.3}) | {step_wall:.4} / {:.4} | {:.2} | {:.2} | {:.4} / {:.4} / {:.4} / {:.4} | {floor_s:.4} | {:.2} | {again_step:.4} / {again_floor:.4} ({samples}) = {:.2} | {load} |",
                bending.name(),
                mesh.vertex_count(),
                out.last_step().fold_magnitude_deg,
                out.setup_s,
                per(total.cpu - mc),
                per(its as f64),
                per(out.factorizations as f64),
                per(out.factorize_s),
                per(out.solve_s),
                per(out.assembly_s),
                step_wall - per(out.factorize_s + out.solve_s + out.assembly_s),
                step_wall / floor_s,
                again_step / again_floor,
            ));
        }
    }
    println!("\n### Whole trajectories (default fold settings), wall / CPU s");
    println!(
        "| bending | vertices | steps | reached deg | total s | modes s (of which setup s) | mean step s | Newton its/step | factorizations/step | per step: factorization / solves / assembly / other s (wall) | floor s (at the last state) | mean step / floor | again: mean step / mean floor between steps (samples) | load before |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for row in rows {
        println!("{row}");
    }
}
