//! The reduced matrix `C^T H C` of a symmetry block (see the parent module), with the map from
//! the system's entries to the reduced ones planned once per system pattern and basis shape
//! and kept for the mesh's later homogenizations (the app analyses step after step of one
//! fold). One pass over the system's entries, a vertex's coordinates taken as 3 x 3 blocks
//! (`M = Q_r^T H_b Q_c`, one write per reduced entry), the dense columns' products `H c_d`
//! summed in the same pass (at 21k vertices, mid-edge: 3.6M system entries in 0.93M blocks).

use std::sync::Arc;

use super::Basis;
use crate::kept::Kept;
use crate::solve::SymmetricPattern;
use crate::solve::analysis_cache::fingerprint;

/// Most dense columns of a basis (the pinned vertex's orbit has at most three directions).
const MAX_DENSE: usize = 3;

/// The kept plans: one per block of a two-block solve.
static PLANS: Kept<PlanKey, ReductionPlan> = Kept::new(2);

/// What a plan depends on: the system's pattern and the basis's shape (which system unknown
/// lies on which node, the nodes' column counts, the dense columns).
#[derive(PartialEq, Eq)]
struct PlanKey {
    /// The system pattern's dimension, entry count and fingerprint.
    system: (usize, usize, u64),
    node: Vec<u32>,
    count: Vec<u8>,
    triple: Vec<bool>,
    dense: usize,
}

/// The reduced pattern and where each system entry's contributions go in it.
pub(super) struct ReductionPlan {
    /// The reduced matrix's lower triangle (the dense columns' rows last).
    pattern: SymmetricPattern,
    /// The basis nodes' couplings (lower triangle; a node couples to itself).
    node_pattern: SymmetricPattern,
    /// Per block of system entries on two nodes ([`visit_blocks`] order): the index into
    /// `slots` of its node block's first scalar entry.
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

    /// The couplings of the basis's nodes (the reduced pattern with each node's columns as
    /// one).
    pub(super) fn node_pattern(&self) -> &SymmetricPattern {
        &self.node_pattern
    }

    /// The plan of `b` on `pattern`: a kept one, or built (and kept).
    fn of(pattern: &SymmetricPattern, b: &Basis) -> Arc<Self> {
        let key = PlanKey {
            system: (pattern.dim(), pattern.nnz(), fingerprint(pattern)),
            node: b.node.clone(),
            count: b.count.clone(),
            triple: b.triple.clone(),
            dense: b.dense.len(),
        };
        PLANS.get_or_insert(key, || Self::build(pattern, b))
    }

    fn build(pattern: &SymmetricPattern, b: &Basis) -> Self {
        let nodes = b.first.len();
        // Node pairs of the blocks, and their node-level slots.
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        visit_blocks(pattern, &b.triple, |block| {
            let (nr, nc) = (b.node[block.r0], b.node[block.c0]);
            if nr != u32::MAX && nc != u32::MAX {
                pairs.push((nr, nc));
            }
        });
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
            pattern: reduced,
            node_pattern,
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
    let mut values = vec![0.0; plan.pattern.nnz()];
    // The dense columns' products `H c_d` are summed in the same pass (rows of at most three:
    // the pinned vertex's orbit has at most three directions).
    let dense = b.dense.len();
    debug_assert!(dense <= MAX_DENSE, "at most {MAX_DENSE} dense columns");
    let x: Vec<[f64; MAX_DENSE]> = if dense > 0 {
        (0..pattern.dim())
            .map(|a| std::array::from_fn(|d| b.dense.get(d).map_or(0.0, |col| col[a])))
            .collect()
    } else {
        Vec::new()
    };
    let mut hx = vec![[0.0f64; MAX_DENSE]; x.len()];
    let mut at = 0usize;
    visit_blocks(pattern, &b.triple, |block| {
        let Block {
            r0,
            c0,
            gr,
            gc,
            diagonal,
            ..
        } = block;
        // The block's entries, full (a diagonal block's upper triangle mirrored), zero beyond
        // its size.
        let mut hb = [[0.0f64; 3]; 3];
        for j in 0..gc {
            for i in 0..gr {
                hb[i][j] = hess[block.index(i, j)];
            }
        }
        if dense > 0 {
            for j in 0..gc {
                for i in 0..gr {
                    let (r, c, h) = (r0 + i, c0 + j, hb[i][j]);
                    if diagonal && i < j {
                        continue;
                    }
                    let (xr, xc) = (x[r], x[c]);
                    for (y, x) in hx[r].iter_mut().zip(xc) {
                        *y += h * x;
                    }
                    if r != c {
                        for (y, x) in hx[c].iter_mut().zip(xr) {
                            *y += h * x;
                        }
                    }
                }
            }
        }
        let (nr, nc) = (b.node[r0], b.node[c0]);
        if nr == u32::MAX || nc == u32::MAX {
            return;
        }
        let slots = &plan.slots[plan.start[at] as usize..];
        at += 1;
        // M = Q_r^T H_b Q_c with Q the blocks' coefficient rows (zero beyond the node's
        // column count).
        let (qr, qc) = (&b.coef[r0..r0 + gr], &b.coef[c0..c0 + gc]);
        let mut t = [[0.0f64; 3]; 3];
        for (i, row) in hb.iter().enumerate().take(gr) {
            for (j, q) in qc.iter().enumerate() {
                for l in 0..3 {
                    t[i][l] += row[j] * q[l];
                }
            }
        }
        let mut m = [[0.0f64; 3]; 3];
        for (i, q) in qr.iter().enumerate() {
            for k in 0..3 {
                for l in 0..3 {
                    m[k][l] += q[k] * t[i][l];
                }
            }
        }
        let (ch, cl) = (b.count[nr as usize] as usize, b.count[nc as usize] as usize);
        // The node pattern stores (max, min), its blocks row-major; a node's own block its
        // lower triangle.
        if diagonal {
            for k in 0..ch {
                for l in 0..=k {
                    values[slots[k * cl + l] as usize] += m[k][l];
                }
            }
        } else if nr > nc {
            for k in 0..ch {
                for l in 0..cl {
                    values[slots[k * cl + l] as usize] += m[k][l];
                }
            }
        } else if nr < nc {
            for k in 0..ch {
                for l in 0..cl {
                    values[slots[l * ch + k] as usize] += m[k][l];
                }
            }
        } else {
            for k in 0..ch {
                for l in 0..=k {
                    values[slots[k * cl + l] as usize] += m[k][l] + m[l][k];
                }
            }
        }
    });
    // Dense columns: C^T (H c_d), listed last (column d: rows 0..=d).
    let mut at = plan.slots.len() - dense_entry_count(b);
    for d in 0..dense {
        let column: Vec<f64> = hx.iter().map(|row| row[d]).collect();
        let reduced = b.restrict(&column);
        for &v in &reduced[..=b.sparse + d] {
            values[plan.slots[at] as usize] += v;
            at += 1;
        }
    }
    (plan, values)
}

/// Entries of the system pattern visited together: `gr` x `gc` unknowns from row `r0` and
/// column `c0` (1, or 3 where a vertex's coordinates `r0..r0 + 3` lie together in the
/// pattern), entry `(i, j)` at value index `pos[j] + i`; or, `diagonal`, the lower triangle of
/// one unknown's or one vertex's own block (`r0 == c0`, `gr == gc`), entry `(i >= j)` at
/// `pos[j] + i - j`. Visiting a vertex's 3 x 3 block at once makes one write per reduced entry
/// of the node block instead of one per system entry and reduced entry (nine for two
/// vertex nodes).
#[derive(Clone, Copy)]
struct Block {
    r0: usize,
    c0: usize,
    gr: usize,
    gc: usize,
    pos: [usize; 3],
    diagonal: bool,
}

impl Block {
    /// The value index of entry `(i, j)`; of a diagonal block's upper entry, its mirror's.
    fn index(&self, i: usize, j: usize) -> usize {
        match (self.diagonal, i >= j) {
            (false, _) => self.pos[j] + i,
            (true, true) => self.pos[j] + i - j,
            (true, false) => self.pos[i] + j - i,
        }
    }
}

/// Visits every entry of `pattern` once, in blocks (see [`Block`]), column group by column
/// group. `triple[d]`: unknowns `d..d + 3` are one vertex's on one node. A vertex's columns
/// are visited together where their rows line up (its own 3 x 3 lower triangle, then the same
/// rows below), else one by one.
fn visit_blocks(pattern: &SymmetricPattern, triple: &[bool], mut f: impl FnMut(Block)) {
    let (cp, ri) = pattern.raw();
    let n = pattern.dim();
    let column = |c: usize| &ri[cp[c]..cp[c + 1]];
    let lined_up = |c: usize| {
        c + 2 < n
            && column(c).starts_with(&[c, c + 1, c + 2])
            && column(c + 1).starts_with(&[c + 1, c + 2])
            && column(c + 2).first() == Some(&(c + 2))
            && column(c)[3..] == column(c + 1)[2..]
            && column(c)[3..] == column(c + 2)[1..]
    };
    let mut c = 0;
    while c < n {
        let gc = if triple[c] && lined_up(c) { 3 } else { 1 };
        // The first row below the diagonal block in each of the group's columns.
        let mut below = [0usize; 3];
        if gc == 3 {
            f(Block {
                r0: c,
                c0: c,
                gr: 3,
                gc: 3,
                pos: [cp[c], cp[c + 1], cp[c + 2]],
                diagonal: true,
            });
            below = [cp[c] + 3, cp[c + 1] + 2, cp[c + 2] + 1];
        } else if column(c).first() == Some(&c) {
            f(Block {
                r0: c,
                c0: c,
                gr: 1,
                gc: 1,
                pos: [cp[c], 0, 0],
                diagonal: true,
            });
            below[0] = cp[c] + 1;
        } else {
            below[0] = cp[c];
        }
        let (mut p, end) = (below[0], cp[c + 1]);
        while p < end {
            let r = ri[p];
            let gr = if triple[r] && p + 2 < end && ri[p + 1] == r + 1 && ri[p + 2] == r + 2 {
                3
            } else {
                1
            };
            let off = p - below[0];
            f(Block {
                r0: r,
                c0: c,
                gr,
                gc,
                pos: [below[0] + off, below[1] + off, below[2] + off],
                diagonal: false,
            });
            p += gr;
        }
        c += gc;
    }
}

/// Per block [`visit_blocks`] takes: its shape `(gr, gc, diagonal)` and the row, column and
/// value index of each of its entries.
#[cfg(test)]
pub(super) type Visited = Vec<((usize, usize, bool), Vec<(usize, usize, usize)>)>;

/// The blocks [`visit_blocks`] takes, listed (see [`Visited`]).
#[cfg(test)]
pub(super) fn visited(pattern: &SymmetricPattern, triple: &[bool]) -> Visited {
    let mut out = Vec::new();
    visit_blocks(pattern, triple, |b| {
        let mut entries = Vec::new();
        for j in 0..b.gc {
            for i in (0..b.gr).filter(|&i| !b.diagonal || i >= j) {
                entries.push((b.r0 + i, b.c0 + j, b.index(i, j)));
            }
        }
        out.push(((b.gr, b.gc, b.diagonal), entries));
    });
    out
}

/// Entries [`reduce`] lists for the dense columns (column d: rows 0..=d of the reduced system).
fn dense_entry_count(b: &Basis) -> usize {
    (0..b.dense.len()).map(|d| b.sparse + d + 1).sum()
}
