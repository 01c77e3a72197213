//! The reduced matrix `C^T H C` of a symmetry block (see the parent module), with the map from
//! the system's entries to the reduced ones planned once per system pattern and basis shape
//! and kept for the mesh's later homogenizations (the app analyses step after step of one
//! fold; at 21k vertices, mid-edge, the plan is 0.06-0.12 s of a block's 0.2 s reduction).

use std::sync::{Arc, Mutex};

use super::Basis;
use crate::solve::SymmetricPattern;
use crate::solve::analysis_cache::fingerprint;

/// How many plans are kept: one per block of a two-block solve.
const KEPT_PLANS: usize = 2;

/// The kept plans, least recently used first.
static PLANS: Mutex<Vec<Arc<ReductionPlan>>> = Mutex::new(Vec::new());

/// What a plan depends on: the system's pattern and the basis's shape (which system unknown
/// lies on which node, the nodes' column counts, the dense columns).
#[derive(PartialEq, Eq)]
struct PlanKey {
    /// The system pattern's dimension, entry count and fingerprint.
    system: (usize, usize, u64),
    node: Vec<u32>,
    count: Vec<u8>,
    dense: usize,
}

/// The reduced pattern and where each system entry's contributions go in it.
pub(super) struct ReductionPlan {
    key: PlanKey,
    /// The reduced matrix's lower triangle (the dense columns' rows last).
    pattern: SymmetricPattern,
    /// Per system entry on two nodes (pattern order): the index into `slots` of its node
    /// block's first scalar entry.
    start: Vec<u32>,
    /// The reduced slot of each scalar entry: every node block's, row-major, then the dense
    /// columns' (column d: rows 0..=d).
    slots: Vec<u32>,
}

impl ReductionPlan {
    /// The reduced matrix's pattern.
    pub(super) fn pattern(&self) -> &SymmetricPattern {
        &self.pattern
    }

    /// The plan of `b` on `pattern`: a kept one, or built (and kept).
    fn of(pattern: &SymmetricPattern, b: &Basis) -> Arc<Self> {
        let key = PlanKey {
            system: (pattern.dim(), pattern.nnz(), fingerprint(pattern)),
            node: b.node.clone(),
            count: b.count.clone(),
            dense: b.dense.len(),
        };
        let mut kept = PLANS.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(at) = kept.iter().position(|p| p.key == key) {
            let plan = kept.remove(at);
            kept.push(plan.clone());
            return plan;
        }
        drop(kept);
        let plan = Arc::new(Self::build(pattern, b, key));
        let mut kept = PLANS.lock().unwrap_or_else(|e| e.into_inner());
        if kept.len() >= KEPT_PLANS {
            kept.remove(0);
        }
        kept.push(plan.clone());
        plan
    }

    fn build(pattern: &SymmetricPattern, b: &Basis, key: PlanKey) -> Self {
        let (col_ptr, row_idx) = pattern.raw();
        let nodes = b.first.len();
        // Node pairs of the entries, and their node-level slots.
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for c in 0..pattern.dim() {
            let nc = b.node[c];
            if nc == u32::MAX {
                continue;
            }
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                let nr = b.node[r];
                if nr != u32::MAX {
                    pairs.push((nr, nc));
                }
            }
        }
        let (node_pattern, pair_slot) = SymmetricPattern::from_entries(nodes, &pairs);
        drop(pairs);
        // Scalar entries: every column pair of every node pair (lower), then the dense columns.
        let (np, nr) = node_pattern.raw();
        let mut entries: Vec<(u32, u32)> = Vec::new();
        let mut block_start = vec![0u32; node_pattern.nnz()];
        for c in 0..nodes {
            for k in np[c]..np[c + 1] {
                let r = nr[k];
                block_start[k] = entries.len() as u32;
                let (fr, fc) = (b.first[r], b.first[c]);
                for i in 0..b.count[r] as u32 {
                    for j in 0..b.count[c] as u32 {
                        entries.push((fr + i, fc + j));
                    }
                }
            }
        }
        let (dim, sparse) = (b.dim() as u32, b.sparse as u32);
        for d in sparse..dim {
            for j in 0..=d {
                entries.push((d, j));
            }
        }
        let (reduced, slots) = SymmetricPattern::from_entries(b.dim(), &entries);
        let start = pair_slot
            .into_iter()
            .map(|s| block_start[s as usize])
            .collect();
        Self {
            key,
            pattern: reduced,
            start,
            slots,
        }
    }
}

/// `C^T H C` (lower triangle) for the system matrix `hess` on `pattern`: the plan (its
/// pattern) and the reduced values.
pub(super) fn reduce(
    pattern: &SymmetricPattern,
    hess: &[f64],
    b: &Basis,
) -> (Arc<ReductionPlan>, Vec<f64>) {
    let plan = ReductionPlan::of(pattern, b);
    let (col_ptr, row_idx) = pattern.raw();
    let mut values = vec![0.0; plan.pattern.nnz()];
    // Sparse-sparse part: R_ij = sum over ordered (a, b) of C_ai H_ab C_bj, one slot per
    // unordered {i, j}.
    let mut at = 0usize;
    for c in 0..pattern.dim() {
        let nc = b.node[c];
        if nc == u32::MAX {
            continue;
        }
        for k in col_ptr[c]..col_ptr[c + 1] {
            let r = row_idx[k];
            let nrow = b.node[r];
            if nrow == u32::MAX {
                continue;
            }
            let h = hess[k];
            let slots = &plan.slots[plan.start[at] as usize..];
            at += 1;
            // The node pattern stores (max, min): orient the entry the same way.
            let (hi_dof, lo_dof, hi, lo) = if nrow >= nc {
                (r, c, nrow, nc)
            } else {
                (c, r, nc, nrow)
            };
            let (ch, cl) = (b.count[hi as usize] as usize, b.count[lo as usize] as usize);
            let (xh, xl) = (&b.coef[hi_dof], &b.coef[lo_dof]);
            if hi != lo {
                for i in 0..ch {
                    for j in 0..cl {
                        values[slots[i * cl + j] as usize] += h * xh[i] * xl[j];
                    }
                }
            } else {
                for i in 0..ch {
                    for j in 0..=i {
                        let v = if r == c {
                            h * xh[i] * xh[j]
                        } else {
                            h * (xh[i] * xl[j] + xl[i] * xh[j])
                        };
                        values[slots[i * cl + j] as usize] += v;
                    }
                }
            }
        }
    }
    // Dense columns: C^T (H c_d), four products per pass over H, listed last (column d: rows
    // 0..=d).
    let mut at = plan.slots.len() - dense_entry_count(b);
    for (g, group) in b.dense.chunks(4).enumerate() {
        let x: Vec<[f64; 4]> = (0..pattern.dim())
            .map(|a| std::array::from_fn(|i| group.get(i).map_or(0.0, |col| col[a])))
            .collect();
        let (hx, _) = pattern.mul_rows(hess, &x, false);
        for i in 0..group.len() {
            let column: Vec<f64> = hx.iter().map(|row| row[i]).collect();
            let reduced = b.restrict(&column);
            for &v in &reduced[..=b.sparse + 4 * g + i] {
                values[plan.slots[at] as usize] += v;
                at += 1;
            }
        }
    }
    (plan, values)
}

/// Entries [`reduce`] lists for the dense columns (column d: rows 0..=d of the reduced system).
fn dense_entry_count(b: &Basis) -> usize {
    (0..b.dense.len()).map(|d| b.sparse + d + 1).sum()
}
