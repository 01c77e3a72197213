//! `foldmat sheet`: the homogenized material as a finite plate against native-scale tiles of
//! the folded cell under one load (DESIGN §8, paper Sec. 6.4).

use std::path::{Path, PathBuf};

use anyhow::Context;
use foldmat::homogenize::Homogenized;
use foldmat::pattern::AtomicSet;
use foldmat::pipeline::{self, RunSettings};
use foldmat::sheet::render::{Layer, overlay_png};
use foldmat::sheet::{Comparison, LoadCase, Progress, SolvedModel, Which, output};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use super::fold_cmd::{fold_bar, show_step};
use super::input::{Loaded, load_cell, load_pattern};
use super::out::{echoln, outln};

/// What `foldmat sheet` was asked for.
pub struct SheetArgs<'a> {
    pub input: &'a Path,
    pub tiles: &'a str,
    pub load: &'a str,
    pub native: bool,
    pub homogenized: bool,
    pub out: Option<&'a Path>,
    pub json: bool,
    pub quiet: bool,
}

/// The folded (for a creased pattern) or given (for a state, or an uncreased pattern: the flat
/// sheet) cell, homogenized.
fn homogenized_cell(
    a: &SheetArgs,
    settings: &RunSettings,
) -> anyhow::Result<(Loaded, Homogenized)> {
    let path = a.input;
    let is_pattern = path.extension().and_then(|e| e.to_str()) == Some("toml");
    let mut loaded = if is_pattern {
        load_pattern(path, settings)?
    } else {
        load_cell(path, settings)?
    };
    let creased = loaded
        .state
        .pattern
        .as_ref()
        .is_some_and(|p| !p.creases.is_empty());
    if is_pattern && creased {
        let bar = fold_bar(settings, a.quiet);
        let s = &loaded.state;
        let outcome = pipeline::fold(&s.mesh, &s.material, settings, &mut |step, _| {
            show_step(&bar, "", step);
            true
        });
        bar.finish_and_clear();
        let outcome = outcome.with_context(|| format!("{}: folding failed", path.display()))?;
        loaded.state.config = outcome.last_state().clone();
    }
    let s = &loaded.state;
    let h = pipeline::homogenize(&s.mesh, &s.material, &s.config, settings)
        .with_context(|| format!("{}: homogenization failed", path.display()))?;
    Ok((loaded, h))
}

pub fn run(a: &SheetArgs, settings: &RunSettings) -> anyhow::Result<()> {
    let tiles = super::export_cmd::parse_tiles(a.tiles)?;
    let load: LoadCase = a.load.parse().with_context(|| "--load".to_string())?;
    let which = if a.native || a.homogenized {
        Which {
            native: a.native,
            homogenized: a.homogenized,
        }
    } else {
        Which {
            native: true,
            homogenized: true,
        }
    };
    let (loaded, h) = homogenized_cell(a, settings)?;
    let s = &loaded.state;
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(settings.sheet.load_steps.max(1) as u64 + 1)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} {msg} [{bar:30}] {pos}/{len} load steps ({elapsed})",
        )
        .unwrap()
        .progress_chars("=> "),
    );
    let started = std::time::Instant::now();
    let cpu0 = foldmat::pipeline::convergence::process_cpu_seconds();
    let c = pipeline::sheet(
        &s.mesh,
        &h,
        &s.material,
        tiles,
        &load,
        which,
        settings,
        &mut |p| {
            match p {
                Progress::Start { model, triangles } => {
                    bar.reset();
                    bar.set_message(format!("{model} ({triangles} triangles)"));
                }
                Progress::Step { done, .. } => bar.set_position(done as u64 + 1),
            }
            true
        },
    )
    .with_context(|| format!("{}: sheet under {load}", a.input.display()))?;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let cpu = foldmat::pipeline::convergence::process_cpu_seconds() - cpu0;
    let v = comparison_json(&c, a.input, wall, cpu);
    if let Some(dir) = a.out {
        for p in write_outputs(dir, &c, &v)? {
            // Standard output stays one JSON object with --json.
            if a.json {
                eprintln!("wrote {}", p.display());
            } else {
                echoln!("wrote {}", p.display());
            }
        }
    }
    if a.json {
        super::out::json(&v)?;
    } else {
        print_text(&c, a.input, wall, cpu)?;
    }
    Ok(())
}

fn model_json(m: &Option<SolvedModel>) -> serde_json::Value {
    match m {
        Some(m) => serde_json::to_value(m.report).unwrap_or(serde_json::Value::Null),
        None => serde_json::Value::Null,
    }
}

fn comparison_json(c: &Comparison, input: &Path, wall: f64, cpu: f64) -> serde_json::Value {
    let ratio = match (&c.native, &c.homogenized) {
        (Some(n), Some(p)) if p.report.step_time_s > 0.0 => {
            json!(n.report.step_time_s / p.report.step_time_s)
        }
        _ => serde_json::Value::Null,
    };
    json!({
        "input": input.display().to_string(),
        "load": c.load.to_string(),
        "tiles": format!("{}x{}", c.tiles[0], c.tiles[1]),
        "sheet_size_m": c.frame.size,
        "native": model_json(&c.native),
        "homogenized": model_json(&c.homogenized),
        "rms_distance_over_size": c.rms_distance_over_size,
        "max_distance_over_size": c.max_distance_over_size,
        "step_time_ratio": ratio,
        "wall_s": wall,
        "cpu_s": cpu,
    })
}

fn print_text(c: &Comparison, input: &Path, wall: f64, cpu: f64) -> anyhow::Result<()> {
    outln!(
        "{}: {}x{} sheet ({:.4} m), load {}",
        input.display(),
        c.tiles[0],
        c.tiles[1],
        c.frame.size,
        c.load
    );
    outln!(
        "model       | triangles | unknowns | k_orth [1/m] | k_along [1/m] | twist [1/m] | kind        | energy [J] | Newton | s/step"
    );
    for (name, m) in [("native", &c.native), ("homogenized", &c.homogenized)] {
        if let Some(m) = m {
            let r = &m.report;
            outln!(
                "{name:11} | {:9} | {:8} | {:+12.4e} | {:+13.4e} | {:+11.4e} | {:11} | {:10.4e} | {:6} | {:.4}",
                r.triangles,
                r.unknowns,
                r.orthogonal_curvature,
                r.along_curvature,
                r.twist_curvature,
                r.curvature_kind,
                r.energy_j,
                r.newton_steps,
                r.step_time_s
            );
        }
    }
    if let (Some(rms), Some(max)) = (c.rms_distance_over_size, c.max_distance_over_size) {
        outln!("cell-centroid distance over sheet size: rms {rms:.3e}, max {max:.3e}");
    }
    if let (Some(n), Some(p)) = (&c.native, &c.homogenized) {
        let same = n.report.orthogonal_curvature.signum() == p.report.orthogonal_curvature.signum();
        outln!(
            "orthogonal curvature sign {}; native/homogenized time per Newton step {:.1}x",
            if same { "agrees" } else { "DISAGREES" },
            n.report.step_time_s / p.report.step_time_s.max(f64::MIN_POSITIVE)
        );
    }
    outln!("wall {wall:.2} s, CPU {cpu:.2} s");
    Ok(())
}

/// Writes `native.obj/.ply`, `homogenized.obj/.ply`, `overlay.png` and `sheet.json` into
/// `dir` as one atomic set.
fn write_outputs(
    dir: &Path,
    c: &Comparison,
    v: &serde_json::Value,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut set = AtomicSet::new();
    let add = |set: &mut AtomicSet, name: &str, bytes: &[u8]| -> anyhow::Result<()> {
        let path = dir.join(name);
        set.add(&path, bytes)
            .map_err(|(p, e)| anyhow::Error::new(e).context(format!("writing {}", p.display())))
    };
    let comment = format!(
        "foldmat sheet: {}x{} tiles, load {}",
        c.tiles[0], c.tiles[1], c.load
    );
    for (name, m) in [("native", &c.native), ("homogenized", &c.homogenized)] {
        if let Some(m) = m {
            let x = &m.solved.state.positions;
            let obj = output::obj_text(x, &m.triangles, &format!("{comment}\n{name}"));
            super::out::check_file(&dir.join(format!("{name}.obj")), &obj)?;
            add(&mut set, &format!("{name}.obj"), obj.as_bytes())?;
            let ply = output::ply_text(x, &m.triangles, &format!("{comment} ({name})"));
            add(&mut set, &format!("{name}.ply"), ply.as_bytes())?;
        }
    }
    fn layer(m: &Option<SolvedModel>) -> Option<Layer<'_>> {
        m.as_ref().map(|m| Layer {
            positions: &m.solved.state.positions,
            triangles: &m.triangles,
        })
    }
    let png = overlay_png(layer(&c.native), layer(&c.homogenized), 1200, 900);
    add(&mut set, "overlay.png", &png)?;
    let text = serde_json::to_string_pretty(v)? + "\n";
    super::out::check_file(&dir.join("sheet.json"), &text)?;
    add(&mut set, "sheet.json", text.as_bytes())?;
    set.commit()
        .map_err(|(p, e)| anyhow::Error::new(e).context(format!("writing {}", p.display())))
}
