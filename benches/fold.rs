//! Folding speed: per-step time and Newton iterations at ~1k and ~20k vertices, and the ratio
//! of a Newton iteration to its floor (one numeric factorization + one solve of the same
//! Hessian). `cargo bench --bench fold` (prints a table; asserts nothing).
//! `FOLDMAT_BENCH_QUICK=1` skips the ~20k-vertex cases.

use std::time::Instant;

use foldmat::fold::{FoldSettings, fold};
use foldmat::mesh::mesh_pattern;
use foldmat::pattern::Pattern;
use foldmat::shell::Order;
use foldmat::shell::dofs::Gauge;
use foldmat::shell::energy::{CreaseModel, ShellEnergy, ShellSystem};
use foldmat::solve::SparseLdlt;

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let quick = std::env::var_os("FOLDMAT_BENCH_QUICK").is_some();
    println!(
        "| pattern | vertices | steps | mean step s | Newton its/step | factor+solve s (floor) | iteration / floor | trajectory s |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let mut cases = vec![("miura", 7.8e-4), ("curved-pleat", 8.5e-4)];
    if !quick {
        cases.extend([("miura", 1.7e-4), ("curved-pleat", 1.9e-4)]);
    }
    for (name, edge) in cases {
        let mut p = Pattern::load(format!(
            "{}/patterns/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        p.mesh.target_edge_length = edge;
        let (mesh, q) = mesh_pattern(&p).unwrap();
        let settings = FoldSettings::default();
        let out = fold(&mesh, &p.material, &settings, &mut |_, _| true).unwrap();
        let steps = out.steps.len() - 1;
        let step_s: f64 = out.steps[1..].iter().map(|s| s.time_s).sum::<f64>() / steps as f64;
        let its: f64 = out.steps[1..]
            .iter()
            .map(|s| s.newton_iterations as f64)
            .sum::<f64>()
            / steps as f64;
        // The floor: one numeric factorization and one solve of the folding Hessian at the
        // last state (best of 3).
        let energy = ShellEnergy::new(
            &mesh,
            p.material,
            CreaseModel::Hinge { stiffness: 0.0 },
            None,
        )
        .unwrap();
        let mut system = ShellSystem::new(energy, &mesh, Gauge::Folding);
        let n = system.dofs().len();
        let mut g = vec![0.0; n];
        let mut h = vec![0.0; system.pattern().nnz()];
        system
            .evaluate(out.last_state(), Order::Hessian, &mut g, Some(&mut h))
            .unwrap();
        let diag: Vec<usize> = (0..n)
            .map(|i| system.pattern().slot(i, i).unwrap())
            .collect();
        let scale = diag.iter().fold(0.0f64, |m, &k| m.max(h[k]));
        for &k in &diag {
            h[k] += 1e-9 * scale;
        }
        let mut ldlt = SparseLdlt::new(system.pattern().clone()).unwrap();
        let mut floor = f64::INFINITY;
        for _ in 0..3 {
            let t = Instant::now();
            let _ = ldlt.factorize(&h);
            let mut b = g.clone();
            ldlt.solve_vec(&mut b).unwrap();
            floor = floor.min(t.elapsed().as_secs_f64());
        }
        println!(
            "| {name} | {} | {steps} | {step_s:.4} | {its:.2} | {floor:.4} | {:.2} | {:.2} |",
            q.vertices,
            step_s / its / floor,
            out.time_s
        );
    }
}
