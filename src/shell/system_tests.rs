//! The assembled system against finite differences: the DOF map, lattice offsets and the
//! scatter are right when the reduced gradient and Hessian match differences of the reduced
//! energy (the kernels themselves are checked by `fd_check`).

use glam::{DVec2, DVec3};
use rand::{Rng, SeedableRng};

use super::Order;
use super::config::CellConfig;
use super::dofs::Gauge;
use super::energy::{BendingModel, CreaseModel, ShellEnergy, ShellSystem};
use crate::mesh::{Corner, CreaseTag, PeriodicMesh};
use crate::pattern::Assignment;
use crate::pattern::lattice::Lattice;
use crate::pattern::material::Material;

fn perturbed_system(gauge: Gauge, seed: u64) -> (ShellSystem, CellConfig) {
    perturbed_system_with(gauge, seed, BendingModel::Paper)
}

fn perturbed_system_with(
    gauge: Gauge,
    seed: u64,
    bending: BendingModel,
) -> (ShellSystem, CellConfig) {
    let lattice = Lattice {
        a: DVec2::new(0.01, 0.0),
        b: DVec2::new(0.003, 0.012),
    };
    let base = PeriodicMesh::regular(lattice, 4, 4).unwrap();
    // Tag one column of edges as a valley crease, so hinges across the boundary are tested.
    let creases: Vec<_> = (0..4)
        .map(|j| {
            let off = if j == 3 { [0, 1] } else { [0, 0] };
            (
                Corner::new(j * 4, [0, 0]),
                Corner::new(((j + 1) % 4) * 4, off),
                CreaseTag {
                    crease: 0,
                    assignment: Assignment::Valley,
                },
            )
        })
        .collect();
    let mesh = PeriodicMesh::new(lattice, base.rest_positions, base.triangles, &creases).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut config = CellConfig::flat(&mesh);
    for p in config.positions.iter_mut().skip(1) {
        *p += DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * 4e-4;
    }
    config.ta = DVec3::new(0.0098, 0.0, 0.0);
    config.tb = DVec3::new(0.0031, 0.0118, 0.0);
    let energy = ShellEnergy::with_bending(
        &mesh,
        Material::default(),
        CreaseModel::Hinge { stiffness: 0.05 },
        bending,
        None,
    )
    .unwrap();
    if bending == BendingModel::Midedge {
        config.edges = (0..2 * mesh.edges.len())
            .map(|_| rng.random_range(-0.2..0.2))
            .collect();
    }
    (ShellSystem::new(energy, &mesh, gauge), config)
}

fn check(gauge: Gauge) {
    check_with(gauge, BendingModel::Paper)
}

fn check_with(gauge: Gauge, bending: BendingModel) {
    let (mut sys, config) = perturbed_system_with(gauge, 7, bending);
    let n = sys.dofs().len();
    let mut g = vec![0.0; n];
    let mut h = vec![0.0; sys.pattern().nnz()];
    let split = sys
        .evaluate(&config, Order::Hessian, &mut g, Some(&mut h))
        .unwrap();
    assert!(
        split.membrane > 0.0 && split.bending > 0.0 && split.crease > 0.0,
        "{split:?}"
    );
    let step = 1e-7;
    let mut scratch = vec![0.0; n];
    let energy_at = |sys: &mut ShellSystem, dq: &[f64], s: f64, grad: &mut [f64]| {
        let mut c = config.clone();
        sys.dofs().apply(&mut c, dq, s);
        sys.evaluate(&c, Order::Gradient, grad, None)
            .unwrap()
            .total()
    };
    let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut e_dir = vec![0.0; n];
    let mut hv = vec![0.0; n];
    let mut gp = vec![0.0; n];
    let mut gm = vec![0.0; n];
    for d in 0..n {
        e_dir.fill(0.0);
        e_dir[d] = 1.0;
        let fd = (energy_at(&mut sys, &e_dir, step, &mut scratch)
            - energy_at(&mut sys, &e_dir, -step, &mut scratch))
            / (2.0 * step);
        assert!(
            (fd - g[d]).abs() <= 1e-5 * gmax,
            "gradient dof {d}: analytic {} fd {fd}",
            g[d]
        );
        energy_at(&mut sys, &e_dir, step, &mut gp);
        energy_at(&mut sys, &e_dir, -step, &mut gm);
        sys.pattern().mul_vec(&h, &e_dir, &mut hv);
        let hmax = hv.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for r in 0..n {
            let fd = (gp[r] - gm[r]) / (2.0 * step);
            assert!(
                (fd - hv[r]).abs() <= 1e-5 * hmax.max(1e-30),
                "Hessian ({r},{d}): analytic {} fd {fd}",
                hv[r]
            );
        }
    }
}

#[test]
fn folding_gauge_gradient_and_hessian_match_finite_differences() {
    check(Gauge::Folding);
}

#[test]
fn fluctuation_gauge_gradient_and_hessian_match_finite_differences() {
    check(Gauge::Fluctuation { pinned: 5 });
}

#[test]
fn midedge_system_gradient_and_hessian_match_finite_differences_in_both_gauges() {
    // Edge unknowns (one per edge, two at the crease column) scattered with the positions,
    // the crease hinges between the two sides' normals.
    check_with(Gauge::Folding, BendingModel::Midedge);
    check_with(Gauge::Fluctuation { pinned: 5 }, BendingModel::Midedge);
}

#[test]
fn energy_is_invariant_to_rigid_motions_of_the_whole_cell() {
    let (mut sys, config) = perturbed_system(Gauge::Folding, 3);
    let e0 = sys
        .evaluate(&config, Order::Energy, &mut [], None)
        .unwrap()
        .total();
    let q = glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.4, -1.1, 2.0);
    let shift = DVec3::new(0.3, -2.0, 1.5);
    let moved = CellConfig {
        positions: config.positions.iter().map(|&p| q * p + shift).collect(),
        ta: q * config.ta,
        tb: q * config.tb,
        edges: config.edges.clone(),
    };
    let e1 = sys
        .evaluate(&moved, Order::Energy, &mut [], None)
        .unwrap()
        .total();
    // Relative tolerance: the energy is a difference of O(1)-scaled lengths, so round-off of
    // coordinates of size ~2 m against strains ~1e-2 limits agreement to about 1e-9.
    assert!((e1 - e0).abs() <= 1e-8 * e0, "{e0} vs {e1}");
}

#[test]
fn physical_hinges_take_the_crease_override_or_the_material_kappa() {
    let (sys, _) = perturbed_system(Gauge::Folding, 1);
    let mut mesh = PeriodicMesh::regular(
        Lattice {
            a: DVec2::new(0.01, 0.0),
            b: DVec2::new(0.003, 0.012),
        },
        4,
        4,
    )
    .unwrap();
    let n_hinges = sys.energy().hinge_elements().0.len();
    assert_eq!(n_hinges, 4);
    // Re-tag: the first two edges of the column belong to crease 0, the others to crease 1.
    let (_, _, edges) = sys.energy().hinge_elements();
    for (k, &e) in edges.iter().enumerate() {
        mesh.edges[e as usize].crease = Some(CreaseTag {
            crease: (k / 2) as u32,
            assignment: Assignment::Valley,
        });
    }
    mesh.crease_stiffness = vec![Some(0.25), None];
    let m = Material::default();
    let energy = ShellEnergy::new(&mesh, m, CreaseModel::Physical, None).unwrap();
    let (rest, _, edges) = energy.hinge_elements();
    for (h, &e) in rest.iter().zip(edges) {
        let crease = mesh.edges[e as usize].crease.unwrap().crease;
        let want = if crease == 0 {
            0.25
        } else {
            m.crease_hinge_stiffness()
        };
        assert_eq!(h.stiffness, want, "edge {e}");
    }
}

#[test]
fn cell_states_written_before_edge_unknowns_still_load() {
    let old = r#"{"positions": [[0.0, 0.0, 0.0], [0.001, 0.0, 0.0]],
                  "ta": [0.01, 0.0, 0.0], "tb": [0.0, 0.01, 0.0]}"#;
    let c: CellConfig = serde_json::from_str(old).unwrap();
    assert!(c.edges.is_empty());
    assert_eq!(c.edge(7), 0.0);
    // And an empty edge list is not written, so such files stay as they were.
    let text = serde_json::to_string(&c).unwrap();
    assert!(!text.contains("edges"), "{text}");
}

#[test]
fn a_system_gets_its_own_pattern_whether_kept_or_built() {
    let lattice = Lattice {
        a: DVec2::new(0.01, 0.0),
        b: DVec2::new(0.003, 0.012),
    };
    let mesh = PeriodicMesh::regular(lattice, 4, 4).unwrap();
    let system = |stiffness, bending, gauge| {
        let model = CreaseModel::Hinge { stiffness };
        let e = ShellEnergy::with_bending(&mesh, Material::default(), model, bending, None);
        ShellSystem::new(e.unwrap(), &mesh, gauge)
    };
    // The fold's two systems (free creases for the modes, hinges for the steps) have the same
    // plans: the second may take the first's kept pattern, which is its own.
    let first = system(0.0, BendingModel::Paper, Gauge::Folding);
    let built = first.pattern().clone();
    let mut second = system(0.3, BendingModel::Paper, Gauge::Folding);
    assert_eq!(second.pattern(), &built);
    assert_eq!(second.pattern(), &second.build_pattern().pattern);
    // Other unknowns on the same mesh (another gauge, the mid-edge operator) never take it
    // (the kept patterns are shared by every test thread: whichever is kept, each system's
    // pattern must be the one its own plans build).
    for other in [
        system(0.0, BendingModel::Paper, Gauge::Fluctuation { pinned: 0 }),
        system(0.0, BendingModel::Midedge, Gauge::Folding),
    ] {
        assert_eq!(other.pattern(), &other.build_pattern().pattern);
        assert_ne!(other.pattern(), &built);
    }
    // And a Hessian assembled on it is right (against differences of the gradient).
    let mut config = CellConfig::flat(&mesh);
    config.positions[5].z += 3e-4;
    let n = second.dofs().len();
    let mut g = vec![0.0; n];
    let mut h = vec![0.0; built.nnz()];
    second
        .evaluate(&config, Order::Hessian, &mut g, Some(&mut h))
        .unwrap();
    let dof = second.dofs().vertex_dof(5).unwrap() as usize + 2;
    let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
    let eps = 1e-8;
    let mut plus = config.clone();
    plus.positions[5].z += eps;
    let mut minus = config.clone();
    minus.positions[5].z -= eps;
    second
        .evaluate(&plus, Order::Gradient, &mut gp, None)
        .unwrap();
    second
        .evaluate(&minus, Order::Gradient, &mut gm, None)
        .unwrap();
    let column: Vec<f64> = gp
        .iter()
        .zip(&gm)
        .map(|(a, b)| (a - b) / (2.0 * eps))
        .collect();
    let scale = column.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(scale > 0.0);
    for (row, fd) in column.iter().enumerate() {
        let exact = built.slot(row.max(dof), row.min(dof)).map_or(0.0, |k| h[k]);
        assert!(
            (exact - fd).abs() <= 1e-5 * scale,
            "row {row}: {exact} vs {fd}"
        );
    }
}
