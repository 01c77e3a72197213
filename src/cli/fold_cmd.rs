//! `foldmat fold` and the folding half of `foldmat run`.

use std::path::{Path, PathBuf};

use anyhow::Context;
use foldmat::fold::{FoldMethod, FoldOutcome, FoldSettings, fold, trajectory};
use foldmat::mesh::obj::write_tiled_obj;
use foldmat::state::CellState;
use indicatif::{ProgressBar, ProgressStyle};

use super::input::{Loaded, load_pattern};

/// Folding options shared by `fold` and `run`.
#[derive(clap::Args, Debug, Clone)]
pub struct FoldArgs {
    /// Target folding magnitude: RMS crease angle [deg].
    #[arg(long, default_value_t = 60.0, value_name = "DEG")]
    pub magnitude: f64,
    /// Most folding steps.
    #[arg(long, default_value_t = 200)]
    pub steps: usize,
    /// Crease mode to follow, by rank of agreement with the M/V assignment (0 = best).
    #[arg(long, default_value_t = 0)]
    pub mode: usize,
    /// How many smallest eigenmodes to compute and rank.
    #[arg(long, default_value_t = 6)]
    pub modes: usize,
    /// Driving method: the paper's crease-mode method or one of the two baselines.
    #[arg(long, value_enum, default_value_t = FoldMethod::CreaseMode)]
    pub method: FoldMethod,
    /// Step size s of d_beta = s |c|^2 (about s mrad of crease angle per step).
    #[arg(long, default_value_t = 30.0)]
    pub step_scale: f64,
    /// Override the pattern's target edge length [m].
    #[arg(long, value_name = "METRES")]
    pub edge_length: Option<f64>,
    /// Hide the progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Homogenize after a full plastic reset (the folded state becomes stress free) instead of
    /// the creases-only reset: use it when residual stress makes K indefinite.
    #[arg(long)]
    pub full_reset: bool,
}

impl FoldArgs {
    pub fn settings(&self) -> FoldSettings {
        FoldSettings {
            method: self.method,
            target_magnitude_deg: self.magnitude,
            max_steps: self.steps,
            mode: self.mode,
            mode_count: self.modes,
            step_scale: self.step_scale,
            ..FoldSettings::default()
        }
    }
}

/// Meshes and folds a pattern with a progress bar.
pub fn fold_pattern(
    path: &Path,
    args: &FoldArgs,
) -> anyhow::Result<(Loaded, FoldOutcome, FoldSettings)> {
    let (_, loaded) = load_pattern(path, args.edge_length)?;
    let settings = args.settings();
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new((settings.target_magnitude_deg * 10.0) as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} folding [{bar:40}] {msg} ({elapsed})")
            .unwrap()
            .progress_chars("=> "),
    );
    let s = &loaded.state;
    let result = fold(&s.mesh, &s.material, &settings, &mut |step, _| {
        bar.set_position((step.fold_magnitude_deg * 10.0) as u64);
        bar.set_message(format!(
            "step {} | {:.1} deg | max strain {:.1e} | {} Newton its",
            step.step, step.fold_magnitude_deg, step.strain.max, step.newton_iterations
        ));
        true
    });
    bar.finish_and_clear();
    let outcome = result.with_context(|| format!("{}: folding failed", path.display()))?;
    Ok((loaded, outcome, settings))
}

/// Writes the trajectory, the last state and a tiled OBJ into `dir`.
pub fn write_outputs(
    dir: &Path,
    loaded: &Loaded,
    outcome: &FoldOutcome,
    settings: &FoldSettings,
    name: &str,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let s = &loaded.state;
    let traj = dir.join(format!("{name}.trajectory.jsonl"));
    trajectory::write(
        &traj,
        outcome,
        &s.mesh,
        &s.material,
        s.pattern.as_ref(),
        settings,
    )?;
    let last = CellState {
        config: outcome.last_state().clone(),
        ..s.clone()
    };
    let state = dir.join(format!("{name}.state.json"));
    last.save(&state)?;
    let obj = dir.join(format!("{name}.folded-3x3.obj"));
    let c = outcome.last_state();
    write_tiled_obj(&obj, &s.mesh, &c.positions, c.ta, c.tb, 3)?;
    Ok(vec![traj, state, obj])
}

/// Prints the ranked modes and the step table.
pub fn print_summary(outcome: &FoldOutcome) {
    println!("crease modes at the flat state (ranked by agreement with the M/V assignment):");
    for m in &outcome.modes {
        let mark = if m.rank == outcome.chosen_mode {
            '*'
        } else {
            ' '
        };
        println!(
            " {mark} mode {}: eigenvalue {:.3e}, agreement {:+.3}, creases {}",
            m.rank, m.eigenvalue, m.agreement, m.picture
        );
    }
    println!(
        "step | magnitude [deg] | membrane [J] | bending [J] | max strain | rms strain | Newton | time [s]"
    );
    for s in &outcome.steps {
        println!(
            "{:4} | {:15.3} | {:12.4e} | {:11.4e} | {:10.3e} | {:10.3e} | {:6} | {:.3}",
            s.step,
            s.fold_magnitude_deg,
            s.energy.membrane,
            s.energy.bending,
            s.strain.max,
            s.strain.rms,
            s.newton_iterations,
            s.time_s
        );
    }
    println!(
        "stopped: {:?} after {:.2} s ({} factorizations, {:.2} s in factorization + solves)",
        outcome.stop, outcome.time_s, outcome.factorizations, outcome.linear_solve_s
    );
}

pub fn run(path: &Path, args: &FoldArgs, out: &Path) -> anyhow::Result<()> {
    let (loaded, outcome, settings) = fold_pattern(path, args)?;
    print_summary(&outcome);
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("fold");
    for p in write_outputs(out, &loaded, &outcome, &settings, name)? {
        println!("wrote {}", p.display());
    }
    Ok(())
}
