//! Folding speed. `cargo bench --bench fold` (prints tables; asserts nothing) prints issue 14's
//! table first (see `speed/mod.rs`: Miura-ori at ~1k, ~5k, ~20k vertices, both bending
//! operators, homogenization, fold step and its split, modes). With `FOLDMAT_BENCH_PATTERNS=1` it
//! then prints the older per-pattern table: per-step time and Newton iterations of whole
//! trajectories of the Miura-ori and the curved pleat with each bending operator, and the ratio
//! of a Newton iteration to its floor. `FOLDMAT_BENCH_QUICK=1` skips the ~20k-vertex cases.
//!
//! With `--features rerun` it then measures the cost of logging: one fold trajectory of
//! `patterns/miura.toml` (its own mesh, default settings) without logging and with every step
//! logged to an `.rrd` file, alternated three times in the same run; it prints both times, the
//! time spent in `log_step`, the final flush and the ratio (best of 3). `FOLDMAT_BENCH_LOG=1`
//! runs only this part.

#[cfg(feature = "rerun")]
use std::time::Instant;

use foldmat::pattern::Pattern;
use foldmat::pipeline::{self, RunSettings};
use foldmat::shell::energy::BendingModel;

mod speed;

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let quick = std::env::var_os("FOLDMAT_BENCH_QUICK").is_some();
    if std::env::var_os("FOLDMAT_BENCH_LOG").is_none() {
        speed::issue_table(true);
        if std::env::var_os("FOLDMAT_BENCH_PATTERNS").is_some() {
            speed_table(quick);
        }
    }
    #[cfg(feature = "rerun")]
    logging_overhead();
    #[cfg(not(feature = "rerun"))]
    println!("\nlogging overhead: not measured (build with `--features rerun`)");
}

fn speed_table(quick: bool) {
    println!(
        "| pattern | bending | vertices | unknowns | steps | mean step s | Newton its/step | factor+solve s (floor) | iteration / floor | trajectory s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut sizes = vec![
        ("miura", 7.8e-4),
        ("curved-pleat", 8.5e-4),
        ("miura", 3.5e-4),
        ("curved-pleat", 3.8e-4),
    ];
    if !quick {
        sizes.extend([("miura", 1.7e-4), ("curved-pleat", 1.9e-4)]);
    }
    let cases = sizes
        .into_iter()
        .flat_map(|(n, e)| [(n, e, BendingModel::Paper), (n, e, BendingModel::Midedge)]);
    for (name, edge, bending) in cases {
        let p = Pattern::load(format!(
            "{}/patterns/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let mut settings = RunSettings::default();
        settings.mesh.edge_length = Some(edge);
        settings.fold.bending = bending;
        let m = pipeline::mesh(&p, &settings).unwrap();
        let (mesh, q) = (m.mesh, m.quality);
        let out = pipeline::fold(&mesh, &p.material, &settings, &mut |_, _| true).unwrap();
        let steps = out.steps.len() - 1;
        let step_s: f64 = out.steps[1..].iter().map(|s| s.time_s).sum::<f64>() / steps as f64;
        let its: f64 = out.steps[1..]
            .iter()
            .map(|s| s.newton_iterations as f64)
            .sum::<f64>()
            / steps as f64;
        // The floor: one numeric factorization and one solve of the folding Hessian at the
        // last state (best of 3), as the speed table measures it.
        let (n, _, floor) = speed::floor(&mesh, &p, bending, out.last_state());
        println!(
            "| {name} | {} | {} | {n} | {steps} | {step_s:.4} | {its:.2} | {floor:.4} | {:.2} | {:.2} |",
            bending.name(),
            q.vertices,
            step_s / its / floor,
            out.time_s
        );
    }
}

/// One Miura-ori trajectory without and with logging every step to an `.rrd` file.
#[cfg(feature = "rerun")]
fn logging_overhead() {
    use foldmat::fold::metrics::membrane_rest;
    use foldmat::log::RunLogger;

    let p = Pattern::load(format!(
        "{}/patterns/miura.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let settings = RunSettings::default();
    let m = pipeline::mesh(&p, &settings).unwrap();
    let (mesh, q) = (m.mesh, m.quality);
    let rrd = std::env::temp_dir().join(format!("foldmat-bench-log-{}.rrd", std::process::id()));
    println!(
        "\nlogging overhead: miura.toml, {} vertices, one trajectory to {} deg",
        q.vertices, settings.fold.target_magnitude_deg
    );
    println!("| round | logging | steps | fold s | in log_step s | finish s | total s |");
    println!("|---|---|---|---|---|---|---|");
    let (mut plain, mut logged) = (f64::INFINITY, f64::INFINITY);
    for round in 0..3 {
        let t = Instant::now();
        let out = pipeline::fold(&mesh, &p.material, &settings, &mut |_, _| true).unwrap();
        let a = t.elapsed().as_secs_f64();
        println!(
            "| {round} | off | {} | {a:.3} | - | - | {a:.3} |",
            out.steps.len() - 1
        );
        plain = plain.min(a);

        // Opening the file, the rest data and the pattern count towards the logged run.
        let t = Instant::now();
        let mut log = RunLogger::to_file(&rrd).unwrap();
        log.log_pattern(&p);
        let rest = membrane_rest(&mesh).unwrap();
        let mut in_log = 0.0;
        let out = pipeline::fold(&mesh, &p.material, &settings, &mut |step, config| {
            let t = Instant::now();
            log.log_step(step, &mesh, config, &rest);
            in_log += t.elapsed().as_secs_f64();
            true
        })
        .unwrap();
        let b = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let status = log.finish_status();
        let f = t.elapsed().as_secs_f64();
        assert_eq!(status, Ok(()), "logging failed");
        println!(
            "| {round} | .rrd file | {} | {b:.3} | {in_log:.3} | {f:.3} | {:.3} |",
            out.steps.len() - 1,
            b + f
        );
        logged = logged.min(b + f);
    }
    let size = std::fs::metadata(&rrd).map_or(0, |m| m.len());
    std::fs::remove_file(&rrd).ok();
    println!(
        "best of 3: {plain:.3} s without logging, {logged:.3} s logging to a file (flush included); ratio {:.3}; .rrd {:.1} MB",
        logged / plain,
        size as f64 / 1e6
    );
}
