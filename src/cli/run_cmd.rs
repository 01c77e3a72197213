//! `foldmat run`: fold, homogenize the last state, print K (the main job).

use super::out::{echoln, out, outln};
use std::path::Path;

use anyhow::Context;
use foldmat::fold::metrics::max_facet_nonplanarity;
use foldmat::homogenize::PlasticReset;
use foldmat::pipeline::{self, RunSettings};
use serde_json::json;

use super::analysis_report::{Report, json_fields, plot, text};
use super::fold_cmd::{RerunArgs, fold_bar, print_summary, run_name, show_step, write_outputs};
use super::input::Loaded;
use super::report::{Accuracy, stiffness_json, stiffness_text};
use foldmat::fold::FoldOutcome;
use foldmat::fold::metrics::membrane_rest;
use foldmat::log::RunLogger;
use foldmat::pattern::Pattern;
use foldmat::pipeline::Progress;
use foldmat::shell::config::CellConfig;
use foldmat::state::CellState;

/// Logs the pattern and every step of the reported fold to rerun (after the run: a run that
/// refines to a tolerance folds several meshes and reports the last).
fn log_fold(log: &mut RunLogger, s: &CellState, outcome: &FoldOutcome) {
    if !log.is_enabled() {
        return;
    }
    if let Some(p) = &s.pattern {
        log.log_pattern(p);
    }
    let rest = membrane_rest(&s.mesh).unwrap_or_default();
    for (step, config) in outcome.steps.iter().zip(&outcome.states) {
        log.log_step(step, &s.mesh, config, &rest);
    }
}

/// What `run` writes besides its report.
pub struct RunOutputs<'a> {
    /// Print one JSON object instead of text.
    pub json: bool,
    /// Folder for the trajectory, last state and tiled OBJ.
    pub out: Option<&'a Path>,
    /// The analysis plot.
    pub plot: Option<&'a Path>,
    /// Hide the progress bar.
    pub quiet: bool,
    /// Each element's share of K, as CSV.
    pub energy_map: Option<&'a Path>,
}

/// Writes each element's share of K ([`foldmat::homogenize::energy_map`]) as CSV.
fn write_energy_map(
    path: &Path,
    mesh: &foldmat::mesh::PeriodicMesh,
    h: &foldmat::homogenize::Homogenized,
) -> anyhow::Result<()> {
    let shares = foldmat::homogenize::energy_map::energy_map(mesh, h)
        .with_context(|| format!("{}: energy map", path.display()))?;
    let mut csv = String::from("kind,x_m,y_m,crease_distance_m,vertex_distance_m");
    for i in 0..6 {
        for j in i..6 {
            csv += &format!(",K{}{}", i + 1, j + 1);
        }
    }
    csv.push('\n');
    for s in &shares {
        csv += &format!(
            "{},{:e},{:e},{:e},{:e}",
            s.kind.name(),
            s.position.x,
            s.position.y,
            s.crease_distance,
            s.vertex_distance
        );
        for i in 0..6 {
            for j in i..6 {
                csv += &format!(",{:e}", s.k[i][j]);
            }
        }
        csv.push('\n');
    }
    foldmat::pattern::write_atomic(path, csv.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

pub fn run(
    path: &Path,
    settings: &RunSettings,
    outputs: &RunOutputs,
    rerun: &RerunArgs,
) -> anyhow::Result<()> {
    let mut log = rerun.open(run_name(path));
    let result = run_logged(path, settings, outputs, &mut log);
    log.finish();
    result
}

fn run_logged(
    path: &Path,
    settings: &RunSettings,
    outputs: &RunOutputs,
    log: &mut RunLogger,
) -> anyhow::Result<()> {
    let (as_json, out, plot_path) = (outputs.json, outputs.out, outputs.plot);
    let pattern = Pattern::load(path)?;
    let bar = fold_bar(settings, outputs.quiet);
    let mut level = String::new();
    let run = pipeline::run_accurately(&pattern, settings, &mut |p| {
        match p {
            Progress::Level {
                index, vertices, ..
            } => {
                level = format!("mesh {index} ({vertices} vertices) | ");
                bar.set_position(0);
            }
            Progress::Step(step) => show_step(&bar, &level, step),
        }
        true
    });
    bar.finish_and_clear();
    let run = run.with_context(|| format!("{}: run failed", path.display()))?;
    let loaded = Loaded {
        state: CellState {
            material: run.meshed.pattern.material,
            pattern: Some(run.meshed.pattern.clone()),
            pattern_path: Some(path.display().to_string()),
            config: CellConfig::flat(&run.meshed.mesh),
            mesh: run.meshed.mesh.clone(),
        },
        quality: run.meshed.quality,
        mesh_s: run.meshed.time_s,
    };
    let symmetry_line = run.meshed.symmetry.summary();
    let outcome = run.fold;
    let m = run.material;
    let s = &loaded.state;
    log_fold(log, s, &outcome);
    let last = outcome.last_state();
    let h = &m.homogenized;
    let accuracy = Accuracy {
        estimate: run.estimate,
        meets_tolerance: run.meets_tolerance,
        tolerance: settings.accuracy.tolerance,
        levels: &run.levels,
    };
    let step = outcome.last_step();
    let nonplanarity = max_facet_nonplanarity(&s.mesh, last);
    let mut written = match out {
        Some(dir) => write_outputs(
            dir,
            &loaded,
            &outcome,
            &settings.fold,
            path.file_stem().and_then(|x| x.to_str()).unwrap_or("run"),
        )?,
        None => vec![],
    };
    if let Some(p) = outputs.energy_map {
        write_energy_map(p, &s.mesh, h)?;
        written.push(p.to_path_buf());
    }
    let energy = step.energy;
    // K is printed even when it cannot be analysed (e.g. not positive definite); the command
    // then ends with the analysis error.
    let analysis = m
        .analysis
        .map_err(anyhow::Error::from)
        .and_then(Report::of_cell)
        .map_err(|e| {
            if settings.homogenize.reset == PlasticReset::CreasesOnly {
                e.context(
                    "residual stress of the creases-only reset can make K indefinite; try --reset auto or full",
                )
            } else {
                e
            }
        });
    if let Ok(report) = &analysis {
        log.log_analysis(step.step, &report.analysis.profiles, &h.stiffness);
    }
    if let (Some(p), Ok(report)) = (plot_path, &analysis) {
        let title = format!(
            "{} folded to {:.0} deg",
            s.pattern.as_ref().map_or("pattern", |p| p.name.as_str()),
            step.fold_magnitude_deg
        );
        plot(
            p,
            report,
            s.pattern.as_ref(),
            &title,
            Some((&s.mesh, &h.relaxed)),
        )?;
    }
    if as_json {
        let v = json!({
            "input": path.display().to_string(),
            "fold": {
                "fold_magnitude_deg": step.fold_magnitude_deg,
                "max_membrane_strain": step.strain.max,
                "rms_membrane_strain": step.strain.rms,
                "max_facet_nonplanarity": nonplanarity,
                "steps": outcome.steps.len() - 1,
                "stop": outcome.stop,
                "energy": { "membrane": energy.membrane, "bending": energy.bending, "crease": energy.crease, "total": energy.total() },
                "mode": outcome.modes.get(outcome.chosen_mode).map(|m| json!({"rank": m.rank, "eigenvalue": m.eigenvalue, "agreement": m.agreement, "picture": m.picture, "source": m.source, "symmetric_fraction": m.symmetric_fraction.filter(|f| f.is_finite())})),
                "time_s": outcome.time_s,
                "linear_solve_s": outcome.linear_solve_s,
                "factorizations": outcome.factorizations,
            },
            "settings": settings,
            "pattern_symmetry": symmetry_line,
            "asymmetry_m": outcome.steps.iter().filter_map(|s| s.asymmetry.map(|a| json!([s.step, s.fold_magnitude_deg, a]))).collect::<Vec<_>>(),
            "departures": outcome.departures.iter().map(|d| json!({"step": d.step, "from_deg": d.from_deg, "to_deg": d.to_deg, "asymmetry": d.asymmetry})).collect::<Vec<_>>(),
            "snaps": outcome.snaps,
            "bifurcations": outcome.bifurcations.iter().map(|b| json!({"step": b.step, "from_deg": b.from_deg, "to_deg": b.to_deg, "negative": b.negative, "symmetric_fraction": b.symmetric_fraction.filter(|f| f.is_finite()), "followed": b.followed.unwrap_or(0)})).collect::<Vec<_>>(),
            "renewals": outcome.renewals.iter().map(|r| json!({"step": r.step, "magnitude_deg": r.magnitude_deg, "overlap": r.overlap, "rank": r.rank})).collect::<Vec<_>>(),
            "negative_eigenvalues": outcome.steps.iter().filter_map(|s| s.negative_eigenvalues.map(|n| json!([s.step, s.fold_magnitude_deg, n]))).collect::<Vec<_>>(),
            "stiffness": stiffness_json(h, &s.material, &loaded.quality, loaded.mesh_s, &accuracy),
            "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        });
        let mut v = v;
        match &analysis {
            Ok(report) => json_fields(report, &mut v),
            Err(e) => v["analysis_error"] = format!("{e:#}").into(),
        }
        super::out::json(&v)?;
    } else {
        echoln!("{}", path.display());
        outln!("{symmetry_line}");
        print_summary(&outcome)?;
        outln!(
            "folded: {:.2} deg RMS crease angle in {} steps ({:.2} s); max membrane strain {:.3e}, RMS {:.3e}; facet non-planarity {:.2e}",
            step.fold_magnitude_deg,
            outcome.steps.len() - 1,
            outcome.time_s,
            step.strain.max,
            step.strain.rms,
            nonplanarity
        );
        outln!(
            "energy: membrane {:.4e} J, bending {:.4e} J, crease {:.4e} J",
            energy.membrane,
            energy.bending,
            energy.crease
        );
        if let Some(a) = step.asymmetry {
            outln!(
                "path symmetry: the last state is {:.2e} m ({:.1e} of the cell size) from its images under the group{}",
                a,
                a / s.mesh.lattice.a.length().max(s.mesh.lattice.b.length()),
                if settings.fold.branch == foldmat::fold::Branch::Symmetric {
                    " before its projection (symmetric branch)"
                } else {
                    ""
                }
            );
        }
        if !outcome.renewals.is_empty() {
            let o: Vec<String> = outcome
                .renewals
                .iter()
                .map(|r| format!("{:.1} deg: {:.3}", r.magnitude_deg, r.overlap))
                .collect();
            outln!(
                "mode renewals (magnitude: overlap with the previous mode): {}",
                o.join(", ")
            );
        }
        for d in &outcome.snaps {
            outln!("{d}");
        }
        for d in &outcome.departures {
            outln!(
                "departure: the free branch left the symmetric states between {:.2} and {:.2} deg (step {}; {:.1e} of the cell size from its images)",
                d.from_deg,
                d.to_deg,
                d.step,
                d.asymmetry
            );
        }
        for b in &outcome.bifurcations {
            outln!(
                "bifurcation: negative eigenvalues of the constrained Hessian {} -> {} between {:.2} and {:.2} deg (step {}); critical mode {}",
                b.negative[0],
                b.negative[1],
                b.from_deg,
                b.to_deg,
                b.step,
                match b.symmetric_fraction {
                    Some(f) if f > 0.5 =>
                        format!("symmetric ({:.0} % in the symmetric subspace)", 100.0 * f),
                    Some(f) => format!(
                        "symmetry-breaking ({:.1} % in the symmetric subspace)",
                        100.0 * f
                    ),
                    None => "of unknown symmetry".into(),
                }
            );
            if let Some(sign) = b.followed {
                outln!(
                    "  followed the {} side of the symmetry-breaking mode (lower energy)",
                    if sign > 0 { "+" } else { "-" }
                );
            }
        }
        out!(
            "{}",
            stiffness_text(h, &s.material, &loaded.quality, loaded.mesh_s, &accuracy)
        );
        if let Ok(report) = &analysis {
            out!(
                "{}",
                text(
                    report,
                    accuracy.estimate.map_or(5, |e| e.significant_digits())
                )
            );
            if let Some(p) = plot_path {
                echoln!("wrote {}", p.display());
            }
        }
        for p in written {
            echoln!("wrote {}", p.display());
        }
    }
    analysis.map(|_| ())
}
