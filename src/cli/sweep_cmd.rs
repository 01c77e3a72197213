//! `foldmat sweep`: fold and homogenize a family of variants (paper Figs. 4 and 5) in parallel;
//! write a CSV and a plot of principal membrane and bending stiffness against the swept value.

use super::out::{echoln, outln};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::mpsc::channel;

use anyhow::Context;
use foldmat::analysis::Profiles;
use foldmat::analysis::sweep_plot::{SweepSeries, write_sweep_plot};
use foldmat::library;
use foldmat::log::RunLogger;
use foldmat::pattern::{Pattern, write_atomic};
use foldmat::pipeline::{RunSettings, run_pattern};
use foldmat::stiffness::PlateStiffness;
use indicatif::ProgressBar;
use rayon::prelude::*;

use super::fold_cmd::RerunArgs;
use super::summary::{SummaryRow, parse_range, summary_csv};

/// What is swept.
enum Swept {
    Param(String, Vec<f64>),
    Magnitude(Vec<f64>),
}

/// One variant's result: its table row and, when it succeeded, what the logger takes.
struct Variant {
    row: SummaryRow,
    analysis: Option<(Profiles, PlateStiffness)>,
}

/// Hands out items that arrive in any order by index, in index order: an item is released
/// once every item before it has been.
struct InOrder<T> {
    next: usize,
    pending: BTreeMap<usize, T>,
}

impl<T> InOrder<T> {
    fn new() -> Self {
        Self {
            next: 0,
            pending: BTreeMap::new(),
        }
    }

    /// Takes item `index`; returns the items now due, in order.
    fn push(&mut self, index: usize, item: T) -> Vec<T> {
        self.pending.insert(index, item);
        let mut due = Vec::new();
        while let Some(item) = self.pending.remove(&self.next) {
            due.push(item);
            self.next += 1;
        }
        due
    }
}

/// Logs one sweep point (a failed variant keeps its index, with the reason).
fn log_point(log: &mut RunLogger, param: &str, v: &Variant) {
    match &v.analysis {
        Some((profiles, k)) => log.log_sweep_point(param, v.row.value, profiles, k),
        None => log.log_sweep_failure(param, v.row.value, &v.row.error),
    }
}

/// Runs the sweep; `settings` is every variant's, its target magnitude replaced by each
/// value of `magnitude` (one value, or a range).
pub fn run(
    input: &str,
    params: &[String],
    magnitude: &str,
    settings: &RunSettings,
    quiet: bool,
    out: &Path,
    rerun: &RerunArgs,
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
    for m in &magnitudes {
        super::settings_args::parse_magnitude(&m.to_string())
            .map_err(|e| anyhow::anyhow!("--magnitude {magnitude:?}: {e}"))?;
    }
    if magnitudes.len() > 1 {
        anyhow::ensure!(
            swept.is_none(),
            "sweep either a parameter or the folding magnitude, not both"
        );
        swept = Some(Swept::Magnitude(magnitudes.clone()));
    }
    let swept = swept.context(
        "nothing to sweep: give --param NAME=START:STOP:COUNT or --magnitude START:STOP:COUNT",
    )?;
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
                .map(|&x| Ok((make(Some((k, x)))?, magnitudes[0])))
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
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(variants.len() as u64)
    };
    bar.set_message(format!("sweeping {name} of {stem}"));
    let mut log = rerun.open(&format!("{stem}-sweep-{name}"));
    if let (Some(p), true) = (&base_file, log.is_enabled()) {
        log.log_pattern(p); // a magnitude sweep folds one pattern
    }
    let logging = log.is_enabled();
    // The variants run in parallel on rayon's threads; this thread collects their results
    // and logs them in sweep order as soon as every point before them is in.
    let (tx, rx) = channel::<(usize, Variant)>();
    let mut rows: Vec<SummaryRow> = Vec::with_capacity(variants.len());
    std::thread::scope(|scope| {
        let (variants, values, bar) = (&variants, &values, &bar);
        scope.spawn(move || {
            variants
                .par_iter()
                .zip(values.par_iter())
                .enumerate()
                .for_each_with(tx, |tx, (i, ((pattern, magnitude), &value))| {
                    let mut settings = settings.clone();
                    settings.fold.target_magnitude_deg = *magnitude;
                    let v = match run_pattern(pattern, &settings, &mut |_| true) {
                        Ok(r) => Variant {
                            row: SummaryRow::of(&pattern.name, value, &r),
                            analysis: logging
                                .then_some((r.analysis.profiles, r.homogenized.stiffness)),
                        },
                        Err(e) => Variant {
                            row: SummaryRow::failed(&pattern.name, value, e.to_string()),
                            analysis: None,
                        },
                    };
                    bar.inc(1);
                    let _ = tx.send((i, v));
                });
        });
        let mut order = InOrder::new();
        for (i, v) in rx {
            for v in order.push(i, v) {
                log_point(&mut log, &name, &v);
                rows.push(v.row);
            }
        }
    });
    log.finish();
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
    outln!(
        "{:>12} | k_mem max [N/m] (deg) | k_mem min [N/m] (deg) | k_bend max [N m] (deg) | k_bend min [N m] (deg) | A class | D class",
        name
    );
    for r in &rows {
        if r.error.is_empty() {
            outln!(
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
            outln!("{:>12.5} | failed: {}", r.value, r.error);
        }
    }
    echoln!("wrote {}", csv.display());
    if plotted {
        echoln!("wrote {}", png.display());
    }
    anyhow::ensure!(!ok.is_empty(), "every variant failed");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::InOrder;

    #[test]
    fn results_are_released_in_sweep_order() {
        let mut o = InOrder::new();
        assert!(o.push(2, 'c').is_empty());
        assert!(o.push(1, 'b').is_empty());
        assert_eq!(o.push(0, 'a'), vec!['a', 'b', 'c']);
        assert_eq!(o.push(3, 'd'), vec!['d']);
        assert!(o.push(5, 'f').is_empty());
        assert_eq!(o.push(4, 'e'), vec!['e', 'f']);
    }
}
