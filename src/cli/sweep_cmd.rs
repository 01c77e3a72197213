//! `foldmat sweep`: fold and homogenize a family of variants (paper Figs. 4 and 5) in parallel;
//! write a CSV and a plot of principal membrane and bending stiffness against the swept value.

use std::path::Path;

use anyhow::Context;
use foldmat::analysis::sweep_plot::{SweepSeries, write_sweep_plot};
use foldmat::library;
use foldmat::pattern::{Pattern, write_atomic};
use foldmat::pipeline::{SummaryRow, parse_range, run_pattern, summary_csv};
use indicatif::ProgressBar;
use rayon::prelude::*;

use super::fold_cmd::FoldArgs;

/// What is swept.
enum Swept {
    Param(String, Vec<f64>),
    Magnitude(Vec<f64>),
}

pub fn run(
    input: &str,
    params: &[String],
    magnitude: &str,
    mode: usize,
    method: foldmat::fold::FoldMethod,
    quiet: bool,
    out: &Path,
) -> anyhow::Result<()> {
    // Fixed parameters (k=v) and at most one range (k=a:b:n).
    let mut fixed: Vec<(String, f64)> = vec![];
    let mut swept: Option<Swept> = None;
    for kv in params {
        let (k, v) = kv.split_once('=').with_context(|| {
            format!("--param {kv:?}: expected NAME=VALUE or NAME=START:STOP:COUNT")
        })?;
        let values = parse_range(v).map_err(|e| anyhow::anyhow!("--param {kv:?}: {e}"))?;
        if values.len() == 1 {
            fixed.push((k.trim().into(), values[0]));
        } else {
            anyhow::ensure!(
                swept.is_none(),
                "sweep one parameter at a time (a second range in --param {kv:?})"
            );
            swept = Some(Swept::Param(k.trim().into(), values));
        }
    }
    let magnitudes =
        parse_range(magnitude).map_err(|e| anyhow::anyhow!("--magnitude {magnitude:?}: {e}"))?;
    if magnitudes.len() > 1 {
        anyhow::ensure!(
            swept.is_none(),
            "sweep either a parameter or the folding magnitude, not both"
        );
        swept = Some(Swept::Magnitude(magnitudes.clone()));
    }
    let fold = FoldArgs {
        magnitude: magnitudes[0],
        steps: 400,
        mode,
        modes: 6,
        method,
        step_scale: 30.0,
        edge_length: None,
        quiet,
        reset: foldmat::homogenize::PlasticReset::Auto,
        full_reset: false,
        rerun: Default::default(),
    };
    let swept = swept.context(
        "nothing to sweep: give --param NAME=START:STOP:COUNT or --magnitude START:STOP:COUNT",
    )?;
    let fold = &fold;
    let is_file = input.ends_with(".toml") || Path::new(input).is_file();
    let family = if is_file {
        None
    } else {
        Some(library::family(input)?)
    };
    let base_file = if is_file {
        Some(Pattern::load(input)?)
    } else {
        None
    };
    anyhow::ensure!(
        !(is_file && (matches!(swept, Swept::Param(..)) || !fixed.is_empty())),
        "{input}: parameters can only be swept on a library family (see `foldmat pattern --list`); a pattern file sweeps --magnitude"
    );
    let make = |param: Option<(&str, f64)>| -> anyhow::Result<Pattern> {
        match (&base_file, family) {
            (Some(p), _) => Ok(p.clone()),
            (None, Some(f)) => {
                let mut o: Vec<(&str, f64)> = fixed.iter().map(|(k, v)| (k.as_str(), *v)).collect();
                if let Some(kv) = param {
                    o.push(kv);
                }
                Ok(f.generate(&f.params(&o)?)?)
            }
            _ => unreachable!("input is a file or a family"),
        }
    };
    let (name, values, variants): (String, Vec<f64>, Vec<(Pattern, f64)>) = match &swept {
        Swept::Param(k, vals) => {
            let v = vals
                .iter()
                .map(|&x| Ok((make(Some((k, x)))?, fold.magnitude)))
                .collect::<anyhow::Result<Vec<_>>>()?;
            (k.clone(), vals.clone(), v)
        }
        Swept::Magnitude(vals) => {
            let p = make(None)?;
            (
                "fold_magnitude_deg".into(),
                vals.clone(),
                vals.iter().map(|&m| (p.clone(), m)).collect(),
            )
        }
    };
    let stem = Path::new(input)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(input)
        .to_string();
    let bar = if fold.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(variants.len() as u64)
    };
    bar.set_message(format!("sweeping {name} of {stem}"));
    let rows: Vec<SummaryRow> = variants
        .par_iter()
        .zip(values.par_iter())
        .map(|((pattern, magnitude), &value)| {
            let mut settings = fold.settings();
            settings.target_magnitude_deg = *magnitude;
            let row = match run_pattern(pattern, &settings, fold.plastic_reset()) {
                Ok(r) => SummaryRow::of(&pattern.name, value, &r),
                Err(e) => SummaryRow::failed(&pattern.name, value, e),
            };
            bar.inc(1);
            row
        })
        .collect();
    bar.finish_and_clear();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let csv = out.join(format!("{stem}-sweep-{name}.csv"));
    write_atomic(&csv, summary_csv(&name, &rows).as_bytes())?;
    let ok: Vec<&SummaryRow> = rows.iter().filter(|r| r.error.is_empty()).collect();
    let series = SweepSeries {
        x: ok.iter().map(|r| r.value).collect(),
        membrane: (
            ok.iter().map(|r| r.k_mem_max).collect(),
            ok.iter().map(|r| r.k_mem_min).collect(),
        ),
        bending: (
            ok.iter().map(|r| r.k_bend_max).collect(),
            ok.iter().map(|r| r.k_bend_min).collect(),
        ),
    };
    let png = out.join(format!("{stem}-sweep-{name}.png"));
    let plotted = if series.x.len() >= 2 {
        write_sweep_plot(
            &png,
            &format!("{stem}: principal stiffness against {name}"),
            &name,
            &series,
        )?;
        true
    } else {
        false
    };
    println!(
        "{:>12} | k_mem max [N/m] (deg) | k_mem min [N/m] (deg) | k_bend max [N m] (deg) | k_bend min [N m] (deg) | A class | D class",
        name
    );
    for r in &rows {
        if r.error.is_empty() {
            println!(
                "{:>12.5} | {:.4e} ({:5.1}) | {:.4e} ({:5.1}) | {:.4e} ({:5.1}) | {:.4e} ({:5.1}) | {} | {}",
                r.value,
                r.k_mem_max,
                r.k_mem_max_deg,
                r.k_mem_min,
                r.k_mem_min_deg,
                r.k_bend_max,
                r.k_bend_max_deg,
                r.k_bend_min,
                r.k_bend_min_deg,
                r.a_class,
                r.d_class
            );
        } else {
            println!("{:>12.5} | failed: {}", r.value, r.error);
        }
    }
    println!("wrote {}", csv.display());
    if plotted {
        println!("wrote {}", png.display());
    }
    anyhow::ensure!(!ok.is_empty(), "every variant failed");
    Ok(())
}
