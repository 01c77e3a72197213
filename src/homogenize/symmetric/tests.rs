//! The symmetry blocks' reduction `C^T H C` against its definition, and the block visit it
//! runs on.

use super::reduction::{reduce, visited};
use super::*;
use crate::fold::FoldSettings;
use crate::mesh::symmetric::mesh_pattern_symmetric;
use crate::pattern::Pattern;
use crate::pattern::symmetry::{DETECT_REL_TOL, detect};
use crate::shell::dofs::Gauge;
use crate::shell::energy::{BendingModel, CreaseModel, ShellEnergy, ShellSystem};

/// Deterministic values in [-1, 1) (a 64-bit linear congruential generator's top bits).
fn values(count: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..count)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

/// On a folded Miura-ori cell (group of order 4) with the mid-edge unknowns, each block's
/// reduced matrix equals `C^T H C` column by column (`C e_j` expanded, multiplied by `H`,
/// restricted) for a Hessian of random values on the system's pattern: the reduction is
/// linear in `H` and may not depend on its physics. Every reduced entry outside the plan's
/// pattern must come out zero. Tolerance 1e-13 of the largest entry: each entry sums at most
/// a few hundred products of size one, so its round-off stays below 1e-14 of it (measured:
/// 2.0e-16 and 0.9e-16, blocks of 122 and 114 unknowns); a coefficient or a slot wrong, a
/// transposed node block or a diagonal block counted twice errs by order one (a node block
/// written untransposed: 3.6 against a largest entry of 18.7). The 3 x 3 vertex blocks must
/// be taken (the fast path under test).
#[test]
fn a_blocks_reduced_matrix_is_its_basis_projection_of_the_hessian() {
    let (mesh, sym, x, system) = folded_miura(3e-3);
    let (dofs, pattern) = (system.dofs(), system.pattern());
    let h = values(pattern.nnz(), 7);
    let elements = load_subgroup(&sym.action, &x);
    assert_eq!(elements.len(), 4);
    for shear in [false, true] {
        let b = basis(&mesh, dofs, &sym, &elements, shear);
        assert!(
            !b.dense.is_empty(),
            "the pinned vertex's orbit has dense columns"
        );
        let (plan, reduced) = reduce(pattern, &h, &b);
        let dim = b.dim();
        let mut expected = vec![vec![0.0; dim]; dim];
        let (mut column, mut hc) = (vec![0.0; dofs.len()], vec![0.0; dofs.len()]);
        for (j, row) in expected.iter_mut().enumerate() {
            let mut e = vec![0.0; dim];
            e[j] = 1.0;
            b.expand(&e, &mut column);
            pattern.mul_vec(&h, &column, &mut hc);
            *row = b.restrict(&hc);
        }
        let largest = expected
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let mut worst = 0.0f64;
        for (j, row) in expected.iter().enumerate() {
            for (i, want) in row.iter().enumerate().skip(j) {
                let got = plan.pattern().slot(i, j).map_or(0.0, |k| reduced[k]);
                worst = worst.max((got - want).abs());
            }
        }
        assert!(
            worst <= 1e-13 * largest,
            "shear {shear}: reduced entries differ by {worst:.3e} (largest {largest:.3e})"
        );
        let triples = visited(pattern, &b.triple)
            .iter()
            .filter(|(shape, _)| *shape == (3, 3, false))
            .count();
        assert!(triples > 0, "no 3 x 3 vertex blocks taken");
    }
}

/// The uniform Miura-ori cell at this edge length (symmetric mesh, group of order 4) folded
/// to 10 degrees and projected onto its symmetric states, with the mid-edge system there.
fn folded_miura(edge: f64) -> (PeriodicMesh, Arc<CellSymmetry>, CellConfig, ShellSystem) {
    let mut p = Pattern::load(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/miura.toml")).unwrap();
    p.mesh.target_edge_length = edge;
    p.mesh.crease_refinement = 1.0;
    p.mesh.vertex_refinement = 1.0;
    let group = detect(&p, DETECT_REL_TOL).group;
    let mesh = mesh_pattern_symmetric(&p, &group, 100_000).unwrap().0;
    let settings = FoldSettings {
        target_magnitude_deg: 10.0,
        ..FoldSettings::default()
    };
    let folded = crate::fold::fold(&mesh, &p.material, &settings, &mut |_, _| true).unwrap();
    let crease = |e: usize| mesh.edges[e].crease.is_some();
    let (sym, x) = project(&mesh, folded.last_state(), crease).expect("a symmetric fold");
    let energy = ShellEnergy::with_bending(
        &mesh,
        p.material,
        CreaseModel::Hinge { stiffness: 1.0 },
        BendingModel::Midedge,
        None,
    )
    .unwrap();
    let system = ShellSystem::new(energy, &mesh, Gauge::Folding);
    (mesh, sym, x, system)
}

/// One nested dissection of the orbit graph orders both blocks of a folded Miura-ori cell
/// (mid-edge, 1,842 and 1,813 unknowns): each order is a permutation that keeps a node's
/// columns together and the dense columns last, and factors with about the fill of the
/// block's own dissection. Measured here: 1.016x and 1.019x of it (approximate minimum
/// degree: 1.035x and 1.015x); at 21,410 vertices 16.08M against 16.04M non-zeros for the
/// two blocks. The bound, 1.15x, allows a dissection's spread between graphs this small.
#[test]
fn one_orbit_dissection_orders_both_blocks() {
    let (mesh, sym, x, system) = folded_miura(7e-4);
    let (dofs, pattern) = (system.dofs(), system.pattern());
    let h = values(pattern.nnz(), 3);
    let elements = load_subgroup(&sym.action, &x);
    let reduced: Vec<_> = [false, true]
        .map(|shear| {
            let b = basis(&mesh, dofs, &sym, &elements, shear);
            let (plan, _) = reduce(pattern, &h, &b);
            (b, plan)
        })
        .into_iter()
        .collect();
    let blocks: Vec<_> = reduced.iter().map(|(b, plan)| (b, &**plan)).collect();
    let orders = orbit_order::block_orders(&blocks).unwrap();
    for ((b, plan), perm) in reduced.iter().zip(&orders) {
        let dim = b.dim();
        eprintln!("block of {dim} unknowns");
        let mut seen = vec![false; dim];
        for (k, &i) in perm.forward.iter().enumerate() {
            assert!(!seen[i], "unknown {i} twice");
            seen[i] = true;
            assert_eq!(perm.inverse[i], k);
        }
        assert_eq!(perm.forward.len(), dim);
        assert_eq!(
            &perm.forward[b.sparse..],
            &(b.sparse..dim).collect::<Vec<_>>()[..]
        );
        for k in 0..b.first.len() {
            let first = b.first[k] as usize;
            let at = perm.inverse[first];
            for c in 1..b.count[k] as usize {
                assert_eq!(perm.inverse[first + c], at + c, "node {k}'s columns apart");
            }
        }
        let shared = SparseLdlt::with_permutation(plan.pattern().clone(), perm).unwrap();
        let own = SparseLdlt::with_options(
            plan.pattern().clone(),
            crate::solve::OrderingMethod::NestedDissection,
            faer::sparse::linalg::SupernodalThreshold::AUTO,
        )
        .unwrap();
        let ratio = shared.factor_nnz() as f64 / own.factor_nnz() as f64;
        eprintln!("{dim} unknowns: fill {ratio:.3} of its own dissection's");
        assert!(
            ratio <= 1.15,
            "fill {ratio:.3} of the block's own dissection's"
        );
    }
}

/// The block visit takes every entry of the pattern exactly once, at its own row, column and
/// value index: on a pattern of two vertices and one scalar unknown, full (then the vertices'
/// columns go together, in 3 x 3 and 1 x 3 blocks) and with one entry left out (then the first
/// vertex's rows no longer line up and its columns go one by one).
#[test]
fn the_block_visit_takes_each_entry_once() {
    let triple = [true, false, false, true, false, false, false];
    for missing in [None, Some((5u32, 0u32))] {
        let entries: Vec<(u32, u32)> = (0..7u32)
            .flat_map(|c| (c..7).map(move |r| (r, c)))
            .filter(|&e| Some(e) != missing)
            .collect();
        let (pattern, _) = SymmetricPattern::from_entries(7, &entries);
        let (col_ptr, row_idx) = pattern.raw();
        let mut seen = vec![0; pattern.nnz()];
        let blocks = visited(&pattern, &triple);
        for (_, block) in &blocks {
            for &(r, c, k) in block {
                assert_eq!(row_idx[k], r, "{missing:?}: value {k}");
                assert!(
                    (col_ptr[c]..col_ptr[c + 1]).contains(&k),
                    "{missing:?}: value {k}"
                );
                seen[k] += 1;
            }
        }
        assert!(seen.iter().all(|&s| s == 1), "{missing:?}: {seen:?}");
        let shapes: Vec<(usize, usize, bool)> = blocks.iter().map(|(s, _)| *s).collect();
        let vertex_columns_together = shapes.contains(&(3, 3, false));
        assert_eq!(vertex_columns_together, missing.is_none(), "{shapes:?}");
        if missing.is_none() {
            assert_eq!(
                shapes,
                [
                    (3, 3, true),
                    (3, 3, false),
                    (1, 3, false),
                    (3, 3, true),
                    (1, 3, false),
                    (1, 1, true)
                ]
            );
        }
    }
}
