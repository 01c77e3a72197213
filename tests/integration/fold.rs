//! Folding the shipped patterns (issue 3's acceptance checks).

use foldmat::fold::{FIRST_STEP_DAMPING, FoldSettings, fold, metrics, soft_plate_curvature};
use foldmat::mesh::mesh_pattern;
use foldmat::pattern::Pattern;
use foldmat::pipeline::{self, RunSettings};
use foldmat::shell::Order;
use foldmat::shell::config::CellConfig;
use foldmat::shell::dofs::Gauge;
use foldmat::shell::energy::{BendingModel, ShellEnergy, ShellSystem, edge_angles};
use glam::{DQuat, DVec3};

fn load(name: &str) -> Pattern {
    Pattern::load(format!(
        "{}/patterns/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// Rigid degree-4 vertex: crease directions e_i (flat, counter-clockwise), fold angles rho_i.
/// Facets turn about each crease in sequence; the vertex closes when the product is identity.
fn closure_residual(dirs: &[DVec3; 4], rho: [f64; 4]) -> f64 {
    let q = dirs.iter().zip(rho).fold(DQuat::IDENTITY, |q, (e, r)| {
        q * DQuat::from_axis_angle(*e, r)
    });
    // Distance of the rotation from identity (sign of q does not matter).
    (1.0 - q.w.abs()).abs() + q.xyz().length()
}

/// The fold angle of the zigzag creases of a rigid Miura vertex whose straight creases fold by
/// `rho_straight`: e1 = (1, 0), e2 at gamma, e3 = (-1, 0), e4 at -gamma; by the vertex's mirror
/// symmetry rho2 = rho4, and the straight pair (one M, one V, Maekawa) folds with
/// rho3 = -rho1. The trivial branch rho2 = 0 only exists for rho3 = +rho1, so every root
/// found here folds all four creases.
fn rigid_miura_zigzag_angle(gamma: f64, rho_straight: f64) -> f64 {
    let dirs = [
        DVec3::X,
        DVec3::new(gamma.cos(), gamma.sin(), 0.0),
        -DVec3::X,
        DVec3::new(gamma.cos(), -gamma.sin(), 0.0),
    ];
    // Find the non-trivial root in rho2 by bisection on a sign-changing proxy: scan, then refine
    // the minimum of the residual.
    let f = |x: f64| {
        closure_residual(&dirs, [rho_straight, x, -rho_straight, x]).min(closure_residual(
            &dirs,
            [rho_straight, -x, -rho_straight, -x],
        ))
    };
    let mut best = (f64::INFINITY, 0.0);
    for k in 1..4000 {
        let x = k as f64 * std::f64::consts::PI / 4000.0;
        let r = f(x);
        if r < best.0 {
            best = (r, x);
        }
    }
    let (mut lo, mut hi) = (
        best.1 - std::f64::consts::PI / 4000.0,
        best.1 + std::f64::consts::PI / 4000.0,
    );
    for _ in 0..200 {
        let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if f(m1) < f(m2) { hi = m2 } else { lo = m1 }
    }
    assert!(f(0.5 * (lo + hi)) < 1e-9, "no closing rigid configuration");
    0.5 * (lo + hi)
}

#[test]
fn rigid_vertex_model_matches_the_flat_foldable_vertex_formula() {
    // For a flat-foldable degree-4 vertex the fold angles obey
    // tan(rho_zig / 2) = tan(rho_straight / 2) / cos(gamma) (here checked, not assumed: the
    // vertex model above is a plain closure condition).
    for gamma in [30f64, 45.0, 60.0, 75.0] {
        for rho in [0.1, 0.5, 1.0] {
            let g = gamma.to_radians();
            let x = rigid_miura_zigzag_angle(g, rho);
            let formula = 2.0 * ((rho / 2.0).tan() / g.cos()).atan();
            assert!(
                (x - formula).abs() < 1e-6,
                "gamma {gamma}: rho {rho} -> zigzag {x:.6}, formula {formula:.6}"
            );
        }
    }
    let x = rigid_miura_zigzag_angle(60f64.to_radians(), 0.5);
    assert!(
        x > 0.5,
        "the zigzag of a 60 degree Miura folds more than its straight creases: {x}"
    );
}

#[test]
fn miura_folds_rigidly_to_sixty_degrees_with_rigid_kinematics() {
    let p = load("miura");
    let (mesh, _) = mesh_pattern(&p).unwrap();
    let out = fold(&mesh, &p.material, &FoldSettings::default(), &mut |_, _| {
        true
    })
    .unwrap();
    let last = out.last_step();
    let state = out.last_state();
    let nonplanar = metrics::max_facet_nonplanarity(&mesh, state);
    println!(
        "miura: {:.2} deg in {} steps, max strain {:e}, facet non-planarity {nonplanar:e}",
        last.fold_magnitude_deg,
        out.steps.len() - 1,
        last.strain.max
    );
    assert!(last.fold_magnitude_deg >= 60.0 - 0.05);
    assert!(
        last.strain.max < 1e-3,
        "max membrane strain {}",
        last.strain.max
    );
    assert!(nonplanar < 1e-3, "facets bend: {nonplanar}");
    // Crease angles by kind: the zigzag lines (creases 0 and 1) and the straight lines.
    let angles = edge_angles(&mesh, state).unwrap();
    let (mut zig, mut straight) = (vec![], vec![]);
    for (e, edge) in mesh.edges.iter().enumerate() {
        if let Some(tag) = edge.crease {
            if tag.crease < 2 {
                zig.push(angles[e].abs())
            } else {
                straight.push(angles[e].abs())
            }
            // Every crease folds with its assigned sign.
            assert!(
                angles[e] * tag.assignment.sign() > 0.0,
                "edge {e} folds against its assignment"
            );
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let spread = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max((x - mean(v)).abs())) / mean(v);
    assert!(
        spread(&zig) < 1e-3 && spread(&straight) < 1e-3,
        "creases of one kind fold alike: {} {}",
        spread(&zig),
        spread(&straight)
    );
    let (z, s) = (mean(&zig), mean(&straight));
    let rigid = rigid_miura_zigzag_angle(60f64.to_radians(), s);
    println!(
        "zigzag {:.4} rad, straight {:.4} rad, ratio {:.5}; rigid Miura zigzag {:.4} rad, ratio {:.5}",
        z,
        s,
        z / s,
        rigid,
        rigid / s
    );
    assert!(
        ((z / s) / (rigid / s) - 1.0).abs() < 0.02,
        "ratio {} vs rigid {}",
        z / s,
        rigid / s
    );
}

#[test]
fn pleat_folds_to_sixty_degrees_without_stretching() {
    let p = load("pleat");
    let (mesh, _) = mesh_pattern(&p).unwrap();
    let out = fold(&mesh, &p.material, &FoldSettings::default(), &mut |_, _| {
        true
    })
    .unwrap();
    let last = out.last_step();
    println!(
        "pleat: {:.2} deg, max strain {:e}",
        last.fold_magnitude_deg, last.strain.max
    );
    assert!(last.fold_magnitude_deg >= 60.0 - 0.05);
    assert!(last.strain.max < 1e-6);
}

/// The same fold with the mid-edge operator: the edge unknowns (free normals at the free
/// creases) are minimized with the positions in every step and are massless in the crease-mode
/// eigenproblem; a developable pleat still folds without stretching.
#[test]
fn pleat_folds_with_the_midedge_operator() {
    use foldmat::shell::energy::BendingModel;
    let p = load("pleat");
    let (mesh, _) = mesh_pattern(&p).unwrap();
    let s = FoldSettings {
        bending: BendingModel::Midedge,
        ..FoldSettings::default()
    };
    let out = fold(&mesh, &p.material, &s, &mut |_, _| true).unwrap();
    let last = out.last_step();
    assert!(last.fold_magnitude_deg >= 60.0 - 0.05);
    assert!(last.strain.max < 1e-6, "{:e}", last.strain.max);
    assert_eq!(out.last_state().edges.len(), 2 * mesh.edges.len());
}

#[test]
fn observer_can_cancel_a_fold() {
    let p = load("pleat");
    let (mesh, _) = mesh_pattern(&p).unwrap();
    let mut seen = 0;
    let out = fold(&mesh, &p.material, &FoldSettings::default(), &mut |_, _| {
        seen += 1;
        seen < 3
    })
    .unwrap();
    assert_eq!(out.stop, foldmat::fold::StopReason::Cancelled);
    assert_eq!(out.steps.len(), 3);
}

#[test]
fn crease_mode_beats_both_baselines_at_equal_magnitude() {
    use foldmat::fold::FoldMethod;
    println!("| pattern | method | magnitude [deg] | total energy [J] | max membrane strain |");
    for name in ["miura", "curved-pleat"] {
        let mut p = load(name);
        // A coarser mesh than shipped keeps the test quick; the ordering is the same.
        p.mesh.target_edge_length = 1.4e-3;
        let (mesh, _) = mesh_pattern(&p).unwrap();
        let run = |method| {
            let s = FoldSettings {
                method,
                target_magnitude_deg: 45.0,
                ..FoldSettings::default()
            };
            let out = fold(&mesh, &p.material, &s, &mut |_, _| true).unwrap();
            let last = *out.last_step();
            println!(
                "| {name} | {method:?} | {:.2} | {:.4e} | {:.3e} |",
                last.fold_magnitude_deg,
                last.energy.total(),
                last.strain.max
            );
            assert!(
                (last.fold_magnitude_deg - 45.0).abs() < 0.1,
                "{method:?} landed at {}",
                last.fold_magnitude_deg
            );
            last
        };
        let ours = run(FoldMethod::CreaseMode);
        for baseline in [FoldMethod::TargetAngles, FoldMethod::ModalTargets] {
            let b = run(baseline);
            assert!(
                ours.energy.total() < b.energy.total(),
                "{name}: energy {} vs {baseline:?} {}",
                ours.energy.total(),
                b.energy.total()
            );
            assert!(
                ours.strain.max < b.strain.max,
                "{name}: strain {} vs {baseline:?} {}",
                ours.strain.max,
                b.strain.max
            );
        }
    }
}

/// The first fold step's smallest shift, 1e-9 of the largest Hessian diagonal of the fold's
/// free-crease system (paper operator, the default) at the flat state, set against its bound,
/// `FIRST_STEP_DAMPING` of the soft plate curvature per vertex.
fn first_step_shift_and_bound(p: &Pattern, settings: &RunSettings) -> (f64, f64) {
    let mesh = pipeline::mesh(p, settings).unwrap().mesh;
    let energy = ShellEnergy::free_creases_with(&mesh, p.material, BendingModel::Paper).unwrap();
    let mut system = ShellSystem::new(energy, &mesh, Gauge::Folding);
    let n = system.pattern().dim();
    let mut g = vec![0.0; n];
    let mut h = vec![0.0; system.pattern().nnz()];
    system
        .evaluate(
            &CellConfig::flat(&mesh),
            Order::Hessian,
            &mut g,
            Some(&mut h),
        )
        .unwrap();
    let largest = system
        .pattern()
        .diagonal(&h)
        .iter()
        .fold(0.0f64, |m, d| m.max(d.abs()));
    let shift = FoldSettings::default().newton.min_shift * largest;
    let bound = FIRST_STEP_DAMPING * soft_plate_curvature(&mesh, &p.material);
    (shift, bound)
}

/// The bound leaves the shipped folds alone: at the default meshes of the patterns nearest to
/// it (1e-9 max|H_ii| is 0.87 and 0.86 % of the soft curvature on eggbox-grid and miura-ori,
/// the largest of the 27 shipped patterns; 0.25 % on miura) the shift stays below it, so those
/// folds are unchanged. On the uniform 5,034-vertex mesh of the Miura cell (0.35 mm edges) it
/// binds: there the shift would be 5x the bound.
#[test]
fn the_first_step_bound_binds_only_on_meshes_finer_than_the_defaults() {
    let defaults = RunSettings::default();
    for name in ["eggbox-grid", "miura-ori"] {
        let (shift, bound) = first_step_shift_and_bound(&load(name), &defaults);
        assert!(shift < bound, "{name}: shift {shift:e} bound {bound:e}");
        assert!(
            shift > 0.8 * bound,
            "{name}: the closest case moved: {shift:e} {bound:e}"
        );
    }
    let mut uniform = RunSettings::default();
    uniform.mesh.edge_length = Some(3.5e-4);
    uniform.mesh.crease_refinement = Some(1.0);
    uniform.mesh.vertex_refinement = Some(1.0);
    let (shift, bound) = first_step_shift_and_bound(&load("miura"), &uniform);
    assert!(shift > 4.0 * bound, "shift {shift:e} bound {bound:e}");
}
