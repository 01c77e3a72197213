//! One fill-reducing order for all the symmetry blocks of a state.
//!
//! The blocks of one state are reductions of one mesh: a block's node is an orbit of vertices
//! (its stabilizer's directions) or of mid-edge unknowns, and two nodes couple where their
//! orbits do. Their graphs are therefore one quotient graph of the mesh, less the few orbits a
//! character leaves without a direction (a half turn's centre, a mirror's edge-unknowns of the
//! wrong sign). One nested dissection of that orbit graph orders every block: a block's
//! nodes in their orbits' order (each node's columns together), its dense columns last.
//! Dropping nodes from a nested-dissection order leaves its separators separating, so each
//! block's fill stays that of its own dissection (measured below).
//!
//! It replaces a dissection per block, and on two cores more than that: METIS keeps its random
//! state process-wide, so the blocks' dissections ran one after the other (see
//! [`crate::solve::ordering`]) while everything else about the blocks runs at once.

use super::Basis;
use super::reduction::ReductionPlan;
use crate::solve::SymmetricPattern;
use crate::solve::ordering::{OrderingError, Permutation, nested_dissection_weighted};

/// The elimination order of each block's reduced unknowns (see the module docs), in the
/// order of `blocks`.
pub(super) fn block_orders(
    blocks: &[(&Basis, &ReductionPlan)],
) -> Result<Vec<Permutation>, OrderingError> {
    // The orbits the blocks hold, numbered densely.
    let top = blocks
        .iter()
        .flat_map(|(b, _)| b.orbit.iter())
        .max()
        .map_or(0, |&o| o as usize + 1);
    let mut local = vec![u32::MAX; top];
    let mut orbits = 0u32;
    // Each orbit weighs its most columns in a block.
    let mut weight: Vec<i32> = Vec::new();
    for (b, _) in blocks {
        for (&o, &count) in b.orbit.iter().zip(&b.count) {
            if local[o as usize] == u32::MAX {
                local[o as usize] = orbits;
                orbits += 1;
                weight.push(0);
            }
            let w = &mut weight[local[o as usize] as usize];
            *w = (*w).max(count as i32);
        }
    }
    let mut entries = Vec::new();
    for (b, plan) in blocks {
        let (cp, ri) = plan.node_pattern().raw();
        let of = |k: usize| local[b.orbit[k] as usize];
        for c in 0..cp.len() - 1 {
            entries.extend(ri[cp[c]..cp[c + 1]].iter().map(|&r| (of(r), of(c))));
        }
    }
    let (graph, _) = SymmetricPattern::from_entries(orbits as usize, &entries);
    drop(entries);
    let position = nested_dissection_weighted(&graph, &weight)?.inverse;
    Ok(blocks
        .iter()
        .map(|(b, _)| {
            let mut nodes: Vec<usize> = (0..b.first.len()).collect();
            nodes.sort_unstable_by_key(|&k| position[local[b.orbit[k] as usize] as usize]);
            let mut forward = Vec::with_capacity(b.dim());
            for k in nodes {
                let first = b.first[k] as usize;
                forward.extend(first..first + b.count[k] as usize);
            }
            forward.extend(b.sparse..b.dim());
            let mut inverse = vec![0; forward.len()];
            for (k, &i) in forward.iter().enumerate() {
                inverse[i] = k;
            }
            Permutation { forward, inverse }
        })
        .collect())
}
