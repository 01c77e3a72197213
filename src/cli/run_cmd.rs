//! `foldmat run`: fold, homogenize the last state, print K (the main job).

use std::path::{Path, PathBuf};

use anyhow::Context;
use foldmat::fold::metrics::max_facet_nonplanarity;
use foldmat::homogenize::{HomogenizeSettings, PlasticReset, homogenize};
use serde_json::json;

use foldmat::state::CellState;

use super::analysis_report::{analyze, json_fields, plot, text};
use super::fold_cmd::{FoldArgs, fold_pattern_logged, print_summary, run_name, write_outputs};
use super::report::{stiffness_json, stiffness_text};
use foldmat::log::RunLogger;

pub fn run(
    path: &Path,
    args: &FoldArgs,
    as_json: bool,
    out: Option<&PathBuf>,
    plot_path: Option<&Path>,
) -> anyhow::Result<()> {
    let mut log = args.rerun.open(run_name(path));
    let result = run_logged(path, args, as_json, out, plot_path, &mut log);
    log.finish();
    result
}

fn run_logged(
    path: &Path,
    args: &FoldArgs,
    as_json: bool,
    out: Option<&PathBuf>,
    plot_path: Option<&Path>,
    log: &mut RunLogger,
) -> anyhow::Result<()> {
    let (loaded, outcome, settings) = fold_pattern_logged(path, args, log)?;
    let s = &loaded.state;
    let last = outcome.last_state();
    let h = homogenize(
        &s.mesh,
        &s.material,
        last,
        &HomogenizeSettings {
            reset: args.plastic_reset(),
            ..HomogenizeSettings::default()
        },
    )
    .with_context(|| format!("{}: homogenizing the folded state failed", path.display()))?;
    let step = outcome.last_step();
    let nonplanarity = max_facet_nonplanarity(&s.mesh, last);
    let written = match out {
        Some(dir) => write_outputs(
            dir,
            &loaded,
            &outcome,
            &settings,
            path.file_stem().and_then(|x| x.to_str()).unwrap_or("run"),
        )?,
        None => vec![],
    };
    let energy = step.energy;
    let folded = CellState {
        config: h.relaxed.clone(),
        ..s.clone()
    };
    // K is printed even when it cannot be analysed (e.g. not positive definite); the command
    // then ends with the analysis error.
    let analysis = analyze(&h.stiffness, Some(&folded)).map_err(|e| {
        if args.plastic_reset() == PlasticReset::CreasesOnly {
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
                "mode": outcome.modes.get(outcome.chosen_mode).map(|m| json!({"rank": m.rank, "eigenvalue": m.eigenvalue, "agreement": m.agreement, "picture": m.picture, "source": m.source})),
                "time_s": outcome.time_s,
                "linear_solve_s": outcome.linear_solve_s,
                "factorizations": outcome.factorizations,
            },
            "stiffness": stiffness_json(&h, &s.material, &loaded.quality, loaded.mesh_s),
            "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        });
        let mut v = v;
        match &analysis {
            Ok(report) => json_fields(report, &mut v),
            Err(e) => v["analysis_error"] = format!("{e:#}").into(),
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("{}", path.display());
        print_summary(&outcome);
        println!(
            "folded: {:.2} deg RMS crease angle in {} steps ({:.2} s); max membrane strain {:.3e}, RMS {:.3e}; facet non-planarity {:.2e}",
            step.fold_magnitude_deg,
            outcome.steps.len() - 1,
            outcome.time_s,
            step.strain.max,
            step.strain.rms,
            nonplanarity
        );
        println!(
            "energy: membrane {:.4e} J, bending {:.4e} J, crease {:.4e} J",
            energy.membrane, energy.bending, energy.crease
        );
        print!(
            "{}",
            stiffness_text(&h, &s.material, &loaded.quality, loaded.mesh_s)
        );
        if let Ok(report) = &analysis {
            print!("{}", text(report));
            if let Some(p) = plot_path {
                println!("wrote {}", p.display());
            }
        }
        for p in written {
            println!("wrote {}", p.display());
        }
    }
    analysis.map(|_| ())
}
