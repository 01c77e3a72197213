//! Meshing + homogenization timings at ~1k and ~5k vertices with each bending operator, the
//! share spent in numeric factorization, and the flat sheet's D error against mesh size with
//! each operator (speed against error).
//!
//! `cargo bench --bench homogenize` (prints tables; asserts nothing). Issue 14's table (see
//! `speed/mod.rs`) comes first; `FOLDMAT_BENCH_TABLE_ONLY=1` stops after it.

use std::time::Instant;

use foldmat::Material;
use foldmat::pattern::Pattern;
use foldmat::pipeline::{self, RunSettings};
use foldmat::shell::config::CellConfig;
use foldmat::shell::energy::BendingModel;

/// The run settings of one case: the defaults with this bending operator and edge length.
fn settings(bending: BendingModel, edge: f64) -> RunSettings {
    let mut s = RunSettings::default();
    s.homogenize.bending = bending;
    s.mesh.edge_length = Some(edge);
    s
}

fn pattern(name: &str) -> Pattern {
    Pattern::load(format!(
        "{}/patterns/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

mod speed;

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    speed::issue_table(true);
    if std::env::var_os("FOLDMAT_BENCH_TABLE_ONLY").is_some() {
        return;
    }
    println!("## Meshing + homogenization (flat state), best of 3");
    println!(
        "| pattern | bending | vertices | unknowns | nnz(L) | mesh s | homogenize s | relax s | symbolic s | factorize s | solves s | factorize share |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, edge, bending) in [
        ("flat", 8.5e-4, BendingModel::Paper),
        ("flat", 8.5e-4, BendingModel::Midedge),
        ("miura", 7.8e-4, BendingModel::Paper),
        ("miura", 7.8e-4, BendingModel::Midedge),
        ("flat", 3.8e-4, BendingModel::Paper),
        ("flat", 3.8e-4, BendingModel::Midedge),
        ("miura", 3.5e-4, BendingModel::Paper),
        ("miura", 3.5e-4, BendingModel::Midedge),
    ] {
        let (p, s) = (pattern(name), settings(bending, edge));
        let mut best: Option<(f64, foldmat::homogenize::Homogenized, usize)> = None;
        for _ in 0..3 {
            let m = pipeline::mesh(&p, &s).unwrap();
            let (mesh, q, mesh_s) = (m.mesh, m.quality, m.time_s);
            let h = pipeline::homogenize(&mesh, &p.material, &CellConfig::flat(&mesh), &s).unwrap();
            if best
                .as_ref()
                .is_none_or(|b| h.timings.total + mesh_s < b.0 + b.1.timings.total)
            {
                best = Some((mesh_s, h, q.vertices));
            }
        }
        let (mesh_s, h, n) = best.unwrap();
        let t = &h.timings;
        println!(
            "| {name} | {} | {n} | {} | {} | {mesh_s:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.0} % |",
            bending.name(),
            h.fluctuation_unknowns,
            h.factor_nnz,
            t.total,
            t.relax,
            t.symbolic,
            t.factorize,
            t.solve,
            100.0 * t.factorize / t.total
        );
    }

    println!("\n## Flat sheet: D error of each bending operator on Delaunay meshes");
    println!("| bending | vertices | time s | D11 err | D22 err | D12 err | D33 (twist) err |");
    println!("|---|---|---|---|---|---|---|");
    let m = Material::default();
    let d0 = m.bending_modulus();
    let nu = m.poisson_ratio;
    for (edge, bending) in [2e-3, 1e-3, 5e-4]
        .into_iter()
        .flat_map(|e| [(e, BendingModel::Paper), (e, BendingModel::Midedge)])
    {
        let (p, s) = (pattern("flat"), settings(bending, edge));
        let t = Instant::now();
        let m = pipeline::mesh(&p, &s).unwrap();
        let (mesh, q) = (m.mesh, m.quality);
        let h = pipeline::homogenize(&mesh, &p.material, &CellConfig::flat(&mesh), &s).unwrap();
        let s = t.elapsed().as_secs_f64();
        let d = h.stiffness.d();
        println!(
            "| {} | {} | {s:.3} | {:+.2e} | {:+.2e} | {:+.2e} | {:+.2e} |",
            bending.name(),
            q.vertices,
            d[0][0] / d0 - 1.0,
            d[1][1] / d0 - 1.0,
            d[0][1] / (nu * d0) - 1.0,
            d[2][2] / (d0 * (1.0 - nu) / 2.0) - 1.0
        );
    }
}
