//! `foldmat fold` and the folding half of `foldmat run`.

use super::out::{echoln, outln};
use std::path::{Path, PathBuf};

use anyhow::Context;
use foldmat::fold::metrics::membrane_rest;
use foldmat::fold::{FoldOutcome, FoldSettings, FoldStep, trajectory};
use foldmat::log::{LogError, RunLogger};
use foldmat::mesh::obj::tiled_obj_text;
use foldmat::pattern::AtomicSet;
use foldmat::pipeline::{self, PipelineError, RunSettings};
use foldmat::state::CellState;
use indicatif::{ProgressBar, ProgressStyle};

use super::input::{Loaded, load_pattern};

/// Logging to rerun (`--rerun FILE.rrd`, `--rerun-connect\[=ADDR\]`); needs a build with
/// `--features rerun`, and never fails a run (problems are warnings).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct RerunArgs {
    /// Log the run to a rerun file (open it with the rerun viewer); needs `--features rerun`.
    #[arg(long, value_name = "FILE.rrd", conflicts_with = "rerun_connect")]
    pub rerun: Option<PathBuf>,
    /// Stream the run to a running rerun viewer: this machine's default port, or
    /// `--rerun-connect=HOST:PORT` (or a rerun+http:// URL); needs `--features rerun`.
    #[arg(
        long,
        value_name = "ADDR",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = ""
    )]
    pub rerun_connect: Option<String>,
}

impl RerunArgs {
    /// Opens the logger the options ask for, named `name`; a logger that cannot be opened
    /// is a warning and a disabled logger.
    pub fn open(&self, name: &str) -> RunLogger {
        let opened = if let Some(path) = &self.rerun {
            RunLogger::to_file(path)
        } else if let Some(addr) = &self.rerun_connect {
            RunLogger::connect(Some(addr))
        } else {
            return RunLogger::disabled();
        };
        match opened {
            Ok(mut logger) => {
                logger.set_recording_name(name);
                logger
            }
            Err(e) => {
                let hint = if matches!(e, LogError::NotBuilt) {
                    format!(" ({})", foldmat::log::BUILD_HINT)
                } else {
                    String::new()
                };
                eprintln!("warning: not logging to rerun: {e}{hint}");
                RunLogger::disabled()
            }
        }
    }
}

/// The name a run's recording gets: the pattern file's stem.
pub fn run_name(path: &Path) -> &str {
    path.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("foldmat")
}

/// The folding progress bar (tenths of a degree up to the target; hidden with `quiet`).
pub fn fold_bar(settings: &RunSettings, quiet: bool) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new((settings.fold.target_magnitude_deg * 10.0) as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} folding [{bar:40}] {msg} ({elapsed})")
            .unwrap()
            .progress_chars("=> "),
    );
    bar
}

/// Shows an accepted step on the bar, after `prefix` (e.g. which mesh).
pub fn show_step(bar: &ProgressBar, prefix: &str, step: &FoldStep) {
    bar.set_position((step.fold_magnitude_deg * 10.0) as u64);
    bar.set_message(format!(
        "{prefix}step {} | {:.1} deg | max strain {:.1e} | {} Newton its",
        step.step, step.fold_magnitude_deg, step.strain.max, step.newton_iterations
    ));
}

/// Meshes and folds a pattern with a progress bar (hidden with `quiet`), logging to rerun
/// as `rerun` asks.
pub fn fold_pattern(
    path: &Path,
    settings: &RunSettings,
    quiet: bool,
    rerun: &RerunArgs,
) -> anyhow::Result<(Loaded, Result<FoldOutcome, PipelineError>)> {
    let mut log = rerun.open(run_name(path));
    let result = fold_pattern_logged(path, settings, quiet, &mut log);
    log.finish();
    result
}

/// [`fold_pattern`] with a logger of the caller's: the pattern and every step go to `log`.
pub fn fold_pattern_logged(
    path: &Path,
    settings: &RunSettings,
    quiet: bool,
    log: &mut RunLogger,
) -> anyhow::Result<(Loaded, Result<FoldOutcome, PipelineError>)> {
    let loaded = load_pattern(path, settings)?;
    let bar = fold_bar(settings, quiet);
    let s = &loaded.state;
    // Rest data for the strain colours; only built when logging (a degenerate mesh fails
    // the fold itself with a proper error).
    let rest = if log.is_enabled() {
        if let Some(p) = &s.pattern {
            log.log_pattern(p);
        }
        membrane_rest(&s.mesh).unwrap_or_default()
    } else {
        Vec::new()
    };
    let result = pipeline::fold(&s.mesh, &s.material, settings, &mut |step, config| {
        log.log_step(step, &s.mesh, config, &rest);
        show_step(&bar, "", step);
        true
    });
    bar.finish_and_clear();
    Ok((loaded, result))
}

/// Writes the trajectory, a tiled OBJ and the last state into `dir` as one unit
/// ([`AtomicSet`]): all three to temporaries, then renamed in that order, the state last, so
/// a state on disk always has its trajectory beside it; nothing is renamed when a write fails.
pub fn write_outputs(
    dir: &Path,
    loaded: &Loaded,
    outcome: &FoldOutcome,
    settings: &FoldSettings,
    name: &str,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let s = &loaded.state;
    let last = CellState {
        config: outcome.last_state().clone(),
        ..s.clone()
    };
    let c = outcome.last_state();
    let files = [
        (
            dir.join(format!("{name}.trajectory.jsonl")),
            trajectory::to_json_lines(outcome, &s.mesh, &s.material, s.pattern.as_ref(), settings),
        ),
        (
            dir.join(format!("{name}.folded-3x3.obj")),
            tiled_obj_text(&s.mesh, &c.positions, c.ta, c.tb, 3),
        ),
        (dir.join(format!("{name}.state.json")), last.to_json()),
    ];
    let mut set = AtomicSet::new();
    for (path, text) in &files {
        super::out::check_file(path, text)?;
        set.add(path, text.as_bytes())
            .map_err(|(p, e)| anyhow::Error::new(e).context(format!("writing {}", p.display())))?;
    }
    set.commit()
        .map_err(|(p, e)| anyhow::Error::new(e).context(format!("writing {}", p.display())))
}

/// Prints the ranked modes and the step table.
pub fn print_summary(outcome: &FoldOutcome) -> anyhow::Result<()> {
    outln!("crease modes at the flat state (ranked by agreement with the M/V assignment):");
    for m in &outcome.modes {
        let mark = if m.rank == outcome.chosen_mode {
            '*'
        } else {
            ' '
        };
        let sym = m
            .symmetric_fraction
            .map(|f| format!(", {:.1} % symmetric", 100.0 * f))
            .unwrap_or_default();
        outln!(
            " {mark} mode {}: eigenvalue {:.3e}, agreement {:+.3}, creases {}{sym}",
            m.rank,
            m.eigenvalue,
            m.agreement,
            foldmat::fold::modes::short_picture(&m.picture)
        );
    }
    outln!(
        "step | magnitude [deg] | membrane [J] | bending [J] | max strain | rms strain | Newton | time [s]"
    );
    for s in &outcome.steps {
        outln!(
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
    for sn in &outcome.snaps {
        outln!("{sn}");
    }
    outln!(
        "stopped: {:?} after {:.2} s ({} factorizations, {:.2} s in factorization + solves)",
        outcome.stop,
        outcome.time_s,
        outcome.factorizations,
        outcome.linear_solve_s
    );
    Ok(())
}

pub fn run(
    path: &Path,
    settings: &RunSettings,
    quiet: bool,
    rerun: &RerunArgs,
    out: &Path,
) -> anyhow::Result<()> {
    let (loaded, result) = fold_pattern(path, settings, quiet, rerun)?;
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("fold");
    let failed = |e: PipelineError| {
        anyhow::Error::new(e).context(format!("{}: folding failed", path.display()))
    };
    let outcome = match result {
        Ok(outcome) => outcome,
        Err(e) => {
            // A step that fails after good ones: the steps before it are the user's, and go
            // out as a stopped fold ("stop": "step-failed") before the error.
            if let Some(outcome) = e.partial_fold()
                && outcome.steps.len() > 1
            {
                print_summary(outcome)?;
                for p in write_outputs(out, &loaded, outcome, &settings.fold, name)? {
                    echoln!("wrote {} (the steps before the failed one)", p.display());
                }
            }
            return Err(failed(e));
        }
    };
    print_summary(&outcome)?;
    for p in write_outputs(out, &loaded, &outcome, &settings.fold, name)? {
        echoln!("wrote {}", p.display());
    }
    Ok(())
}
