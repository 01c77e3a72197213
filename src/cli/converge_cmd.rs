//! `foldmat converge`: K of one pattern on a sequence of meshes, the Richardson reference, and
//! speed against error (table, CSV, JSON, log-log plot).

use std::path::Path;

use anyhow::Context;
use foldmat::analysis::convergence_plot::{ErrorSeries, write_error_time_plot};
use foldmat::pattern::{Pattern, write_atomic};
use foldmat::pipeline::RunSettings;
use foldmat::pipeline::convergence::{Study, StudySettings, study};
use indicatif::{ProgressBar, ProgressStyle};

/// One labelled study (a series of the plot).
pub struct Labelled {
    pub label: String,
    pub settings: RunSettings,
}

/// Runs one study per entry of `runs` on `path`, prints the tables, writes
/// `DIR/NAME-convergence.{csv,json,png}`.
pub fn run(
    path: &Path,
    runs: &[Labelled],
    study_settings: &StudySettings,
    quiet: bool,
    out: &Path,
) -> anyhow::Result<()> {
    let pattern = Pattern::load(path)?;
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("pattern")
        .to_string();
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new((runs.len() * study_settings.levels) as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} meshes [{bar:30}] {pos}/{len} {msg} ({elapsed})")
            .unwrap()
            .progress_chars("=> "),
    );
    let mut studies: Vec<(String, Study)> = Vec::new();
    for r in runs {
        bar.set_message(format!("{stem}, {}", r.label));
        let s = study(&pattern, &r.settings, study_settings, &mut |_| bar.inc(1))
            .with_context(|| format!("{}: convergence study ({})", path.display(), r.label))?;
        studies.push((r.label.clone(), s));
    }
    bar.finish_and_clear();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut csv = String::from(
        "series,level,edge_length_m,vertices,unknowns,fold_magnitude_deg,fold_wall_s,fold_cpu_s,homogenize_wall_s,homogenize_cpu_s,err_A,err_B,err_D,err_K,est_err_K,est3_err_K,err_k_mem_max,err_k_mem_min,err_k_bend_max,err_k_bend_min,err_nu_mem_min,err_nu_mem_max,err_nu_bend_min,err_nu_bend_max,observed_order,extrapolated,mirror_twin\n",
    );
    for (label, s) in &studies {
        println!("{}", table(&stem, label, s));
        for (i, l) in s.levels.iter().enumerate() {
            let e = &l.readings_error;
            csv += &format!(
                "{label},{i},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                l.edge_length,
                l.vertices,
                l.unknowns,
                l.fold_magnitude_deg,
                l.fold.wall_s,
                l.fold.cpu_s,
                l.homogenize.wall_s,
                l.homogenize.cpu_s,
                l.error.a,
                l.error.b,
                l.error.d,
                l.error.k,
                l.estimated_error.unwrap_or(f64::NAN),
                l.estimated_error_three.unwrap_or(f64::NAN),
                e.k_mem_max,
                e.k_mem_min,
                e.k_bend_max,
                e.k_bend_min,
                e.nu_mem_min,
                e.nu_mem_max,
                e.nu_bend_min,
                e.nu_bend_max,
                s.reference.observed_order,
                s.reference.extrapolated,
                l.mirror_twin,
            );
        }
    }
    let base = out.join(format!("{stem}-convergence"));
    let csv_path = base.with_extension("csv");
    write_atomic(&csv_path, csv.as_bytes())?;
    let json: Vec<serde_json::Value> = studies
        .iter()
        .map(|(label, s)| serde_json::json!({ "series": label, "study": s }))
        .collect();
    let json_path = base.with_extension("json");
    write_atomic(&json_path, serde_json::to_string_pretty(&json)?.as_bytes())?;
    let series: Vec<ErrorSeries> = studies
        .iter()
        .map(|(label, s)| ErrorSeries {
            label: format!("{label} (order {:.2})", s.reference.observed_order),
            time_s: s
                .levels
                .iter()
                .map(|l| l.fold.wall_s + l.homogenize.wall_s)
                .collect(),
            error: s.levels.iter().map(|l| l.error.k).collect(),
        })
        .collect();
    let png = base.with_extension("png");
    write_error_time_plot(&png, &format!("{stem}: speed against error of K"), &series)?;
    for p in [csv_path, json_path, png] {
        println!("wrote {}", p.display());
    }
    Ok(())
}

/// The study as a text table.
pub fn table(stem: &str, label: &str, s: &Study) -> String {
    let r = &s.reference;
    let mut out = format!(
        "{stem} ({label}): reference {} (observed order {:.2}), error of K per block (relative Frobenius; B against sqrt(|A||D|))\n",
        if r.extrapolated {
            "Richardson-extrapolated from the three finest meshes"
        } else {
            "= the finest mesh (differences do not shrink: not asymptotic)"
        },
        r.observed_order
    );
    out += "level | edge [mm] | vertices | unknowns | fold wall/cpu [s] | homog. wall/cpu [s] | err A    | err B    | err D    | err K    | est. K   | est3 K   | k_mem max/min   | k_bend max/min  | nu_mem min/max  | nu_bend min/max\n";
    for (i, l) in s.levels.iter().enumerate() {
        let e = &l.readings_error;
        let twin = if l.mirror_twin { "*" } else { " " };
        out += &format!(
            "{i:4}{twin} | {:9.4} | {:8} | {:8} | {:7.2} / {:7.2} | {:7.3} / {:7.3} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:8} | {:8} | {:.1e}/{:.1e} | {:.1e}/{:.1e} | {:.1e}/{:.1e} | {:.1e}/{:.1e}\n",
            l.edge_length * 1e3,
            l.vertices,
            l.unknowns,
            l.fold.wall_s,
            l.fold.cpu_s,
            l.homogenize.wall_s,
            l.homogenize.cpu_s,
            l.error.a,
            l.error.b,
            l.error.d,
            l.error.k,
            l.estimated_error
                .map_or("-".to_string(), |x| format!("{x:.2e}")),
            l.estimated_error_three
                .map_or("-".to_string(), |x| format!("{x:.2e}")),
            e.k_mem_max,
            e.k_mem_min,
            e.k_bend_max,
            e.k_bend_min,
            e.nu_mem_min,
            e.nu_mem_max,
            e.nu_bend_min,
            e.nu_bend_max,
        );
    }
    out += "(est. K: the error a run on that mesh estimates from the level before it (assumed order); est3 K: from the two levels before it with their observed order, as --quality does; k errors relative, nu errors absolute)\n";
    if s.levels.iter().any(|l| l.mirror_twin) {
        out += "(*: that mesh folded to the other mirror twin of the finest level's state; its K is compared through its twin, B negated: crate::analysis::twin)\n";
    }
    out
}
