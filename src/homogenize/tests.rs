use glam::DVec2;

use super::*;
use crate::pattern::lattice::Lattice;

fn flat_k(lattice: Lattice, n: usize) -> PlateStiffness {
    let mesh = PeriodicMesh::regular(lattice, n, n).unwrap();
    let m = Material::default();
    let h = homogenize(
        &mesh,
        &m,
        &CellConfig::flat(&mesh),
        &HomogenizeSettings::default(),
    )
    .unwrap();
    h.stiffness
}

fn rel_err(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> f64 {
    let mut num: f64 = 0.0;
    let mut den: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            num = num.max((a[i][j] - b[i][j]).abs());
            den = den.max(b[i][j].abs());
        }
    }
    num / den
}

fn scaled(q: [[f64; 3]; 3], s: f64) -> [[f64; 3]; 3] {
    q.map(|r| r.map(|v| v * s))
}

#[test]
fn flat_sheet_on_a_lattice_mesh_gives_the_closed_form_plate() {
    let m = Material::default();
    let l = 0.02;
    let k = flat_k(
        Lattice {
            a: DVec2::new(l, 0.0),
            b: DVec2::new(0.0, l),
        },
        6,
    );
    let q = m.plane_stress_matrix();
    let a_err = rel_err(k.a(), scaled(q, m.thickness));
    let d_err = rel_err(k.d(), scaled(q, m.thickness.powi(3) / 12.0));
    let b_max = k.b().iter().flatten().fold(0.0f64, |x, v| x.max(v.abs()));
    println!("A err {a_err:e}, D err {d_err:e}, |B| {b_max:e}");
    assert!(a_err < 1e-9, "A rel err {a_err:e}");
    assert!(d_err < 1e-9, "D rel err {d_err:e}");
    // Round-off scale of B: |A| * h * eps-ish.
    assert!(
        b_max < 1e-9 * m.thickness * q[0][0] * m.thickness,
        "B {b_max:e}"
    );
}

#[test]
fn rotated_and_sheared_lattices_give_the_same_isotropic_plate() {
    let m = Material::default();
    let q = m.plane_stress_matrix();
    let l = 0.02;
    let r = |v: DVec2, deg: f64| DVec2::from_angle(deg.to_radians()).rotate(v);
    let cases = [
        (
            "rotated 30 deg",
            Lattice {
                a: r(DVec2::new(l, 0.0), 30.0),
                b: r(DVec2::new(0.0, l), 30.0),
            },
        ),
        (
            "sheared",
            Lattice {
                a: DVec2::new(l, 0.0),
                b: DVec2::new(0.3 * l, l),
            },
        ),
        (
            "rotated and sheared",
            Lattice {
                a: r(DVec2::new(l, 0.0), -50.0),
                b: r(DVec2::new(-0.4 * l, 0.8 * l), -50.0),
            },
        ),
    ];
    for (name, lattice) in cases {
        let k = flat_k(lattice, 5);
        let a_err = rel_err(k.a(), scaled(q, m.thickness));
        let d_err = rel_err(k.d(), scaled(q, m.thickness.powi(3) / 12.0));
        let b_max = k.b().iter().flatten().fold(0.0f64, |x, v| x.max(v.abs()));
        println!("{name}: A err {a_err:e}, D err {d_err:e}, |B| {b_max:e}");
        assert!(a_err < 1e-9, "{name}: A rel err {a_err:e}");
        assert!(d_err < 1e-9, "{name}: D rel err {d_err:e}");
        assert!(
            b_max < 1e-9 * m.thickness * q[0][0] * m.thickness,
            "{name}: B {b_max:e}"
        );
    }
}

/// A flat 4 x 4 lattice sheet with the mid-edge operator (so edge unknowns follow the tiling
/// ones), bent and stretched away from equilibrium.
fn bent_sheet() -> (PeriodicMesh, ShellEnergy, CellConfig) {
    let l = 0.02;
    let lattice = Lattice {
        a: DVec2::new(l, 0.0),
        b: DVec2::new(0.2 * l, l),
    };
    let mesh = PeriodicMesh::regular(lattice, 4, 4).unwrap();
    let energy = ShellEnergy::with_bending(
        &mesh,
        Material::default(),
        CreaseModel::Hinge { stiffness: 0.0 },
        BendingModel::Midedge,
        None,
    )
    .unwrap();
    let mut config = CellConfig::flat(&mesh);
    for (i, p) in config.positions.iter_mut().enumerate() {
        let s = (i as f64 * 0.7).sin();
        p.z += 1e-4 * s;
        p.x += 2e-5 * (i as f64 * 1.3).cos();
    }
    config.tb.z = 1e-4;
    config.edges = (0..2 * mesh.edges.len())
        .map(|k| 1e-3 * (k as f64 * 0.4).cos())
        .collect();
    (mesh, energy, config)
}

/// The Hessian of `system` at `config` (values in its pattern's order).
fn assembled_hessian(system: &mut ShellSystem, config: &CellConfig) -> Vec<f64> {
    let mut g = vec![0.0; system.dofs().len()];
    let mut h = vec![0.0; system.pattern().nnz()];
    system
        .evaluate(config, Order::Hessian, &mut g, Some(&mut h))
        .unwrap();
    h
}

/// The folding-gauge Hessian with its tiling unknowns held is the fluctuation Hessian (tiling
/// fixed) entry by entry, beside a decoupled positive diagonal block: what lets relaxation and
/// fluctuation solve share one system.
#[test]
fn held_tiling_turns_the_folding_hessian_into_the_fluctuation_hessian() {
    let (mesh, energy, config) = bent_sheet();
    let mut folding = ShellSystem::new(energy.clone(), &mesh, Gauge::Folding);
    let mut fluct = ShellSystem::new(energy, &mesh, Gauge::Fluctuation { pinned: 0 });
    let mut hf = assembled_hessian(&mut folding, &config);
    let hx = assembled_hessian(&mut fluct, &config);
    assert_eq!(hold_tiling(&folding, &mut hf), 3);
    // Fluctuation unknown -> folding unknown, through the vertices and the edge slots.
    let mut map = vec![usize::MAX; fluct.dofs().len()];
    for v in 0..mesh.vertex_count() as u32 {
        if let (Some(a), Some(b)) = (fluct.dofs().vertex_dof(v), folding.dofs().vertex_dof(v)) {
            for k in 0..3 {
                map[a as usize + k] = b as usize + k;
            }
        }
    }
    for slot in 0..fluct.dofs().edge_slot_count() as u32 {
        if let (Some(a), Some(b)) = (fluct.dofs().edge_dof(slot), folding.dofs().edge_dof(slot)) {
            map[a as usize] = b as usize;
        }
    }
    assert!(map.iter().all(|&d| d != usize::MAX));
    assert!(
        fluct.dofs().edge_slot_count() > 0,
        "the sheet has edge unknowns"
    );
    let scale = hx.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (col_ptr, row_idx) = fluct.pattern().raw();
    for c in 0..fluct.dofs().len() {
        for k in col_ptr[c]..col_ptr[c + 1] {
            let r = row_idx[k];
            let slot = folding
                .pattern()
                .slot(map[r], map[c])
                .expect("entry in both");
            assert!(
                (hf[slot] - hx[k]).abs() <= 1e-12 * scale,
                "({r}, {c}): folding {} fluctuation {}",
                hf[slot],
                hx[k]
            );
        }
    }
    // Every other folding entry is in a tiling row or column: zero, but the positive diagonal.
    let tiling = folding.dofs().tiling_dofs().unwrap().map(|t| t as usize);
    let (col_ptr, row_idx) = folding.pattern().raw();
    let mut held_entries = 0;
    for c in 0..folding.dofs().len() {
        for k in col_ptr[c]..col_ptr[c + 1] {
            let r = row_idx[k];
            if tiling.contains(&r) || tiling.contains(&c) {
                held_entries += 1;
                if r == c {
                    assert!(hf[k] >= scale, "held diagonal {}", hf[k]);
                } else {
                    assert_eq!(hf[k], 0.0, "held ({r}, {c})");
                }
            }
        }
    }
    assert_eq!(
        folding.pattern().nnz() - held_entries,
        fluct.pattern().nnz()
    );
}

/// The relaxation hands back the Hessian Newton assembled at the equilibrium it returns, equal
/// to one assembled there afresh.
#[test]
fn relaxation_returns_the_hessian_at_its_equilibrium() {
    let (mesh, energy, config) = bent_sheet();
    let scale = force_scale(&mesh, &energy.material);
    let mut system = ShellSystem::new(energy, &mesh, Gauge::Folding);
    let mut ldlt = SparseLdlt::new(system.pattern().clone()).unwrap();
    let settings = HomogenizeSettings::default().relax;
    let (state, report, assembled) =
        relax::relax_system(&mut system, scale, config, &settings, &mut ldlt).unwrap();
    assert!(report.iterations >= 1, "{report:?}");
    let assembled = assembled.expect("Newton assembled at its last state");
    let mut g = vec![0.0; system.dofs().len()];
    let mut h = vec![0.0; system.pattern().nnz()];
    let e = system
        .evaluate(&state, Order::Hessian, &mut g, Some(&mut h))
        .unwrap();
    assert_eq!(assembled.value, e.total());
    assert_eq!(assembled.hessian, h);
}

/// The right-hand sides from one product with the assembled Hessian and the elements across
/// the boundary are the element sums `-sum_e P_e^T H_e u_bar_k|e` of paper eq. 19, in both
/// gauges (folding with the tiling held, and fluctuation), to the round-off of the terms.
#[test]
fn the_right_hand_sides_are_the_sums_over_the_elements() {
    let (mesh, energy, config) = bent_sheet();
    for gauge in [Gauge::Folding, Gauge::Fluctuation { pinned: 0 }] {
        let mut system = ShellSystem::new(energy.clone(), &mesh, gauge);
        let n = system.dofs().len();
        let mut h = assembled_hessian(&mut system, &config);
        hold_tiling(&system, &mut h);
        let (rhs, size) = fluctuation_rhs(&system, &mesh, &config, &h).unwrap();
        let fields = MacroFields::new(&system, &mesh, &config);
        let mut expected = vec![[0.0f64; 6]; n];
        let mut across = 0;
        system
            .energy()
            .for_each_hessian(&config, |corners, slots, he, m| {
                across += corners.iter().any(|c| c.offset != [0, 0]) as usize;
                for k in 0..6 {
                    let mut u = [0.0f64; 21];
                    fields.fill_macro(corners, k, &mut u);
                    for l in 0..m {
                        if let Some(d) = fields.local_dof(corners, slots, l) {
                            let f: f64 = (0..m).map(|j| he[l * m + j] * u[j]).sum();
                            expected[d][k] -= f;
                        }
                    }
                }
            })
            .unwrap();
        assert!(across > 0, "some elements cross the cell's boundary");
        for k in 0..6 {
            assert!(size[k] > 0.0);
            let norm = (0..n).map(|d| expected[d][k].powi(2)).sum::<f64>().sqrt();
            let err = (0..n)
                .map(|d| (rhs[(d, k)] - expected[d][k]).powi(2))
                .sum::<f64>()
                .sqrt();
            // Round-off of sums of terms of total size `size`: 1e-14 of it is ~100 ulps.
            assert!(
                err <= 1e-14 * size[k],
                "{gauge:?} load {k}: |f| {norm:e}, difference {err:e}, term size {:e}",
                size[k]
            );
            assert!(
                norm > 1e-6 * size[k],
                "{gauge:?} load {k}: f is not round-off"
            );
        }
    }
}

/// The element Hessians taken from the last assembly's blocks are the evaluated ones (to the
/// round-off of their symmetric part), and are taken only while they are the state's and the
/// energy's: at another state, or after the energy changed, every element is evaluated.
#[test]
fn the_kept_element_hessians_are_the_evaluated_ones() {
    use crate::mesh::Corner;
    type Element = (Vec<(u32, [i32; 2])>, Vec<u32>, Vec<f64>);
    let (mesh, energy, config) = bent_sheet();
    let mut system = ShellSystem::new(energy, &mesh, Gauge::Folding);
    let visit = |acc: &mut Vec<Element>, cs: &[Corner], slots: &[u32], h: &[f64], _: usize| {
        let key = cs.iter().map(|c| (c.vertex, c.offset)).collect();
        acc.push((key, slots.to_vec(), h.to_vec()));
    };
    let sorted = |parts: Vec<Vec<Element>>| {
        let mut all: Vec<Element> = parts.into_iter().flatten().collect();
        all.sort_by(|a, b| (&a.0, &a.1).cmp(&(&b.0, &b.1)));
        all
    };
    let local = |s: &ShellSystem, c: &CellConfig| {
        let (parts, taken) = s
            .fold_local_hessians_in_chunks(c, 3, Vec::new, visit)
            .unwrap();
        (sorted(parts), taken)
    };
    let evaluated = |s: &ShellSystem, c: &CellConfig| {
        sorted(
            s.energy()
                .fold_hessians_in_chunks(c, 3, Vec::new, visit)
                .unwrap(),
        )
    };
    // Before any assembly: all evaluated.
    let (before, taken) = local(&system, &config);
    assert_eq!(taken, 0);
    assert_eq!(before, evaluated(&system, &config));
    assembled_hessian(&mut system, &config);
    let (kept, taken) = local(&system, &config);
    let fresh = evaluated(&system, &config);
    // The interior elements (no lattice offset in the folding gauge, not at the pinned vertex).
    assert!(
        taken > 0 && taken < fresh.len(),
        "{taken} of {}",
        fresh.len()
    );
    assert_eq!(kept.len(), fresh.len());
    for (k, f) in kept.iter().zip(&fresh) {
        assert_eq!((&k.0, &k.1), (&f.0, &f.1));
        let scale = f.2.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in k.2.iter().zip(&f.2) {
            assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
        }
    }
    // Another state: the blocks are not its.
    let mut moved = config.clone();
    moved.positions[3].z += 1e-4;
    let (other, taken) = local(&system, &moved);
    assert_eq!(taken, 0);
    assert_eq!(other, evaluated(&system, &moved));
    // A changed energy: not its either.
    system.energy_mut().material.youngs_modulus *= 2.0;
    let (changed, taken) = local(&system, &config);
    assert_eq!(taken, 0);
    assert_eq!(changed, evaluated(&system, &config));
}
