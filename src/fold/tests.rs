//! Crease modes on real shell Hessians against a dense eigensolver.

use faer::{Mat, Side};

use super::modes::{ModeSource, crease_modes, lumped_mass};
use crate::mesh::mesh_pattern;
use crate::pattern::Pattern;
use crate::shell::Order;
use crate::shell::config::CellConfig;
use crate::shell::dofs::Gauge;
use crate::shell::energy::{CreaseModel, ShellEnergy, ShellSystem};
use crate::solve::{EigenSettings, SparseLdlt, smallest_eigenpairs};

fn coarse(name: &str) -> Pattern {
    let mut p = Pattern::load(format!(
        "{}/patterns/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    p.mesh.target_edge_length = 3.5e-3;
    // Uniform: on the shipped graded meshes (8x finer at the creases) the dense reference
    // itself is off by ~1e-4 relative on the smallest modes (its error scales with the largest
    // eigenvalue, at the finest triangles), while the sparse pairs' own error bounds are ~1e-7.
    p.mesh.crease_refinement = 1.0;
    p.mesh.vertex_refinement = 1.0;
    p
}

/// The shell with free creases in the folding gauge, as the crease modes see it.
fn free_crease_system(p: &Pattern, mesh: &crate::mesh::PeriodicMesh) -> ShellSystem {
    let energy = ShellEnergy::new(
        mesh,
        p.material,
        CreaseModel::Hinge { stiffness: 0.0 },
        None,
    )
    .unwrap();
    ShellSystem::new(energy, mesh, Gauge::Folding)
}

#[test]
fn shell_modes_match_a_dense_generalized_eigensolver() {
    for name in ["curved-pleat", "miura"] {
        let p = coarse(name);
        let (mesh, _) = mesh_pattern(&p).unwrap();
        let mut system = free_crease_system(&p, &mesh);
        let config = CellConfig::flat(&mesh);
        let n = system.dofs().len();
        let mut g = vec![0.0; n];
        let mut h = vec![0.0; system.pattern().nnz()];
        system
            .evaluate(&config, Order::Hessian, &mut g, Some(&mut h))
            .unwrap();
        let mass = lumped_mass(&mesh, &system);
        let pairs = smallest_eigenpairs(system.pattern(), &h, &mass, &EigenSettings::with_count(6))
            .unwrap();
        // Dense reference on M^-1/2 H M^-1/2.
        let mut k = Mat::<f64>::zeros(n, n);
        let mut e = vec![0.0; n];
        let mut col = vec![0.0; n];
        for j in 0..n {
            e.fill(0.0);
            e[j] = 1.0;
            system.pattern().mul_vec(&h, &e, &mut col);
            for i in 0..n {
                k[(i, j)] = col[i] / (mass[i] * mass[j]).sqrt();
            }
        }
        let eig = k.self_adjoint_eigen(Side::Lower).unwrap();
        let mut dense: Vec<f64> = (0..n).map(|i| eig.S().column_vector()[i]).collect();
        dense.sort_by(f64::total_cmp);
        let scale = dense[n - 1].abs();
        println!(
            "{name}: {n} unknowns, sparse {:?}\n dense {:?}",
            pairs.values,
            &dense[..6]
        );
        for (a, b) in pairs.values.iter().zip(&dense) {
            // Relative to the eigenvalue, with an absolute floor at the dense solver's accuracy
            // (eps times the largest eigenvalue) for the zero modes of the mechanism.
            assert!(
                (a - b).abs() <= 1e-8 * b.abs() + 1e-12 * scale,
                "{name}: {a} vs {b}"
            );
        }
        // The crease modes solve the same pencil on the flat Hessian's non-zero part (its
        // in-plane and normal unknowns decouple), `smallest_eigenpairs` above on the full
        // pattern: both must match the dense spectrum.
        let ldlt = SparseLdlt::new(system.pattern().clone()).unwrap();
        assert!(ldlt.sparser_for(&h).unwrap().is_some(), "{name}");
        let modes = crease_modes(&mesh, &mut system, &config, 6).unwrap();
        let eigenmodes: Vec<_> = modes
            .iter()
            .filter(|m| m.source == ModeSource::Eigenmode)
            .collect();
        assert_eq!(eigenmodes.len(), 6, "{name}");
        for m in eigenmodes {
            let (a, b) = (m.eigenvalue, dense[m.eigen_index]);
            assert!(
                (a - b).abs() <= 1e-8 * b.abs() + 1e-12 * scale,
                "{name}: crease mode {} {a} vs {b}",
                m.eigen_index
            );
        }
    }
}

/// The flat state's modes without the full pattern's analysis (what the fold runs beside that
/// analysis) are the modes computed with it: the same factor of the Hessian's non-zero part,
/// so the same bits.
#[test]
fn the_rest_state_modes_need_no_full_analysis() {
    use super::modes::{crease_modes_at_rest, crease_modes_with};
    for name in ["curved-pleat", "miura"] {
        let p = coarse(name);
        let (mesh, _) = mesh_pattern(&p).unwrap();
        let mut system = free_crease_system(&p, &mesh);
        let flat = CellConfig::flat(&mesh);
        let at_rest = crease_modes_at_rest(&mesh, &mut system, &flat, 6)
            .unwrap()
            .expect("the flat Hessian's non-zero part is sparse");
        let mut ldlt = SparseLdlt::new(system.pattern().clone()).unwrap();
        let with_full = crease_modes_with(&mesh, &mut system, &flat, 6, &mut ldlt).unwrap();
        assert_eq!(at_rest.len(), with_full.len(), "{name}");
        for (a, b) in at_rest.iter().zip(&with_full) {
            assert_eq!(a.eigenvalue.to_bits(), b.eigenvalue.to_bits(), "{name}");
            assert!(
                a.c.iter()
                    .zip(&b.c)
                    .all(|(x, y)| x.to_bits() == y.to_bits())
            );
        }
    }
}

/// `crease_moment_forces` is the transpose of `crease_rates`: w . (J v) = (J^T w) . v for
/// arbitrary v and w on a folded-looking (perturbed) state, to round-off.
#[test]
fn crease_moment_forces_are_the_transpose_of_crease_rates() {
    use super::modes::{crease_moment_forces, crease_rates};
    let p = coarse("curved-pleat");
    let (mesh, _) = mesh_pattern(&p).unwrap();
    let system = free_crease_system(&p, &mesh);
    let mut config = CellConfig::flat(&mesh);
    // Deterministic pseudo-random numbers in [-1, 1).
    let mut seed = 0x2545_f491_u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    let l = mesh.lattice.signed_area().abs().sqrt();
    for x in config.positions.iter_mut() {
        x.z += 0.05 * l * next();
    }
    let v: Vec<f64> = (0..system.dofs().len()).map(|_| next()).collect();
    let w: Vec<f64> = (0..system.crease_edges().len()).map(|_| next()).collect();
    let jv = crease_rates(&system, &config, &v).unwrap();
    let jtw = crease_moment_forces(&system, &config, &w).unwrap();
    let lhs: f64 = w.iter().zip(&jv).map(|(a, b)| a * b).sum();
    let rhs: f64 = jtw.iter().zip(&v).map(|(a, b)| a * b).sum();
    let scale: f64 = w.iter().zip(&jv).map(|(a, b)| (a * b).abs()).sum();
    assert!(scale > 0.0);
    assert!((lhs - rhs).abs() <= 1e-12 * scale, "{lhs} vs {rhs}");
}

/// A direction 1e-10 times softer than the stiffest (as the soft bending modes of a fine folded
/// mesh are): the fold's shift schedule soon leaves its Newton step nearly whole, so Newton
/// converges along it in a few iterations (8, two factorizations; with a fixed shift of 1e-9
/// of the largest diagonal each step went a quarter of the way, refinement included: 33
/// iterations).
#[test]
fn the_folds_shift_schedule_keeps_steps_along_soft_directions() {
    let a = vec![1.0, 1e-10, 0.5];
    let mut objective = crate::solve::bowl::Bowl::new(a, 0.0);
    let mut ldlt = crate::solve::SparseLdlt::new(objective.pattern.clone()).unwrap();
    let settings = crate::solve::NewtonSettings {
        gradient_tolerance: 1e-14,
        ..super::FoldSettings::default().newton
    };
    let (x, report) =
        crate::solve::newton(&mut objective, vec![2.0; 3], &mut ldlt, &settings).unwrap();
    assert!(report.iterations <= 10, "{report:?}");
    assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-3), "{x:?}");
}

/// Asserts that each step of `out` reports the elastic energy of the state it reached: the
/// record takes the split of Newton's last evaluation, which must be at the state Newton
/// returns. Against a fresh energy evaluation of every state; the same energy through the
/// gradient's code path agrees to round-off, so relative 1e-12 of the step's total (a split
/// off by 1e-9 fails it). The symmetric branch's states move by round-off when symmetrized
/// after Newton, so this cannot tell whether they were re-evaluated (they are). The baselines
/// report their driving hinges' energy as the penalty: their crease term is not compared.
pub(super) fn assert_reported_energies_are_fresh(
    mesh: &crate::mesh::PeriodicMesh,
    material: crate::Material,
    settings: &super::FoldSettings,
    out: &super::FoldOutcome,
) {
    assert!(out.steps.len() > 2, "{} steps", out.steps.len());
    let crease_model = CreaseModel::Hinge {
        stiffness: settings.crease_stiffness,
    };
    let mut energy =
        ShellEnergy::with_bending(mesh, material, crease_model, settings.bending, None).unwrap();
    energy.projection = settings.projection;
    let mut system = ShellSystem::new(energy, mesh, Gauge::Folding);
    for (step, state) in out.steps.iter().zip(&out.states).skip(1) {
        let fresh = system
            .evaluate(state, Order::Energy, &mut [], None)
            .unwrap();
        let reported = step.energy;
        let scale = fresh.total().abs().max(f64::MIN_POSITIVE);
        let mut pairs = vec![
            (reported.membrane, fresh.membrane),
            (reported.bending, fresh.bending),
        ];
        if settings.method == super::FoldMethod::CreaseMode {
            pairs.push((reported.crease, fresh.crease));
        }
        for (r, f) in pairs {
            assert!(
                (r - f).abs() <= 1e-12 * scale,
                "step {}: reported {reported:?}, fresh {fresh:?}",
                step.step
            );
        }
    }
}

/// Each step reports the energy of the state it reached, on the default fold and on the
/// target-angle baseline (the symmetric branch: its own test).
#[test]
fn each_step_reports_the_energy_of_the_state_it_reached() {
    use super::{FoldMethod, FoldSettings, fold};
    let p = coarse("miura");
    let (mesh, _) = mesh_pattern(&p).unwrap();
    for method in [FoldMethod::CreaseMode, FoldMethod::TargetAngles] {
        let settings = FoldSettings {
            target_magnitude_deg: 30.0,
            max_steps: 6,
            method,
            ..FoldSettings::default()
        };
        let out = fold(&mesh, &p.material, &settings, &mut |_, _| true).unwrap();
        assert_reported_energies_are_fresh(&mesh, p.material, &settings, &out);
    }
}
