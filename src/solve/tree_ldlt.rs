//! Numeric supernodal LDL^T on faer's symbolic structure, with the independent subtrees of the
//! supernodal elimination tree factored on separate threads.
//!
//! Left-looking supernodal elimination (Ng & Peyton, SIAM J. Sci. Comput. 14, 1993; the
//! supernodal scheme of CHOLMOD, Chen, Davis, Hager & Rajamanickam, ACM TOMS 35, 2008): for
//! supernode s with columns J_s and rows R_s below them (both after the fill-reducing
//! permutation),
//!
//! ```text
//! [F_top; F_bot] = A[J_s ∪ R_s, J_s] - Σ_d L[J_s ∪ R_s, J_d] D_d L[J_s, J_d]^T
//! F_top = L_ss D_s L_ss^T                       (dense LDL^T, L_ss unit lower)
//! L[R_s, J_s] = F_bot L_ss^-T D_s^-1
//! ```
//!
//! with the sum over the descendants d whose rows meet J_s. A supernode reads only its own
//! subtree's columns, and with a postordered ordering ([`super::ordering::postordered`]) every
//! subtree of faer's supernodes is a contiguous range of supernodes and of factor values, so two
//! subtrees are two disjoint slices of L that two threads fill at once (rayon `join`,
//! recursively down to a grain of work; [`TreeLdlt::new`] declines a structure that is not
//! postordered). The chain of supernodes above a split (the top separators of nested
//! dissection) runs after both: the updates into a large one are split between two threads, and
//! its dense kernels use two threads (the cores of this project's machines). The values land in
//! faer's own layout, so the inertia and faer's supernodal solve read them unchanged; the solves
//! of a factor with this schedule run on its tree as well ([`super::tree_solve`]). The
//! arithmetic of each supernode is fixed (descendants in increasing order), whatever the
//! threads' timing.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::{LdltRegularization, cholesky_in_place};
use faer::linalg::matmul::triangular::BlockStructure;
use faer::linalg::matmul::{matmul, triangular};
use faer::linalg::triangular_solve::solve_unit_lower_triangular_in_place;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::{Accum, MatMut, MatRef, Par};

use super::ordering::group_by_key;

/// Flops below which a subtree is factored on one thread.
const GRAIN_FLOPS: f64 = 2e7;
/// Values (rows x columns) of a supernode from which its dense kernels use both threads when
/// the other thread has nothing to do.
const PARALLEL_DENSE_VALUES: usize = 192 * 192;
/// Update flops into a supernode from which they are split between two threads when the other
/// thread has nothing to do.
const PARALLEL_UPDATE_FLOPS: f64 = 4e6;

/// One descendant update of a supernode: descendant `d`, whose rows `pattern[start..mid]` fall in
/// the supernode's columns and `pattern[start..]` are the rows it updates.
#[derive(Clone, Copy, Debug)]
pub(super) struct Update {
    pub(super) d: usize,
    pub(super) start: usize,
    pub(super) mid: usize,
    /// Its flops.
    flops: f64,
}

/// The schedule of a tree-parallel factorization: faer's supernodal structure in plain arrays,
/// the elimination tree, each supernode's descendant updates and where each entry of A lands in
/// L.
pub struct TreeLdlt {
    pub(super) n: usize,
    /// Supernode s has columns `begin[s]..begin[s + 1]`.
    pub(super) begin: Vec<usize>,
    /// Its values are `val_ptr[s]..val_ptr[s + 1]` (column major, rows = columns + pattern).
    pub(super) val_ptr: Vec<usize>,
    /// Its rows below the diagonal block: `rows[row_ptr[s]..row_ptr[s + 1]]`, increasing.
    pub(super) row_ptr: Vec<usize>,
    pub(super) rows: Vec<usize>,
    /// First supernode of s's subtree (the subtree is `first[s]..=s`).
    pub(super) first: Vec<usize>,
    /// Children of s: `child[child_ptr[s]..child_ptr[s + 1]]`, increasing.
    child_ptr: Vec<usize>,
    child: Vec<usize>,
    /// Updates into s: `updates[update_ptr[s]..update_ptr[s + 1]]`, by increasing descendant.
    pub(super) update_ptr: Vec<usize>,
    pub(super) updates: Vec<Update>,
    /// Flops of s's subtree (its updates and dense kernels included).
    subtree_flops: Vec<f64>,
    /// Flops of the updates into s.
    update_flops: Vec<f64>,
    /// (L value index, A value slot) for every stored entry of A, grouped by supernode (32-bit:
    /// the largest array of the analysis, built and read once per factorization).
    scatter: Vec<(u32, u32)>,
    /// Supernode s's entries: `scatter[scatter_ptr[s]..scatter_ptr[s + 1]]`.
    scatter_ptr: Vec<usize>,
    /// Work arrays kept between tasks and factorizations (one per thread in use).
    pool: std::sync::Mutex<Vec<Scratch>>,
}

/// Why the tree-parallel factorization stopped.
#[derive(Debug)]
pub struct PivotFailure {
    /// Column (in the permuted order) whose pivot failed.
    pub column: usize,
}

impl TreeLdlt {
    /// Builds the schedule, or `None` when the supernodes are not postordered (each subtree a
    /// contiguous range), which the factorization relies on.
    ///
    /// `a_col_ptr` / `a_row_idx` are the lower-triangle pattern of A (compressed columns, in the
    /// unpermuted order); `perm_inverse[i]` is the position of unknown i after the permutation.
    pub fn new(
        sym: &SymbolicSupernodalCholesky<usize>,
        a_col_ptr: &[usize],
        a_row_idx: &[usize],
        perm_inverse: Option<&[usize]>,
    ) -> Option<Self> {
        let ns = sym.n_supernodes();
        let n = sym.nrows();
        let mut begin: Vec<usize> = sym.supernode_begin().to_vec();
        begin.push(n);
        let val_ptr: Vec<usize> = sym.col_ptr_for_val().to_vec();
        let mut row_ptr = Vec::with_capacity(ns + 1);
        let mut rows = Vec::new();
        row_ptr.push(0);
        for s in 0..ns {
            rows.extend_from_slice(sym.supernode(s).pattern());
            row_ptr.push(rows.len());
        }
        let mut owner = vec![0usize; n];
        for s in 0..ns {
            owner[begin[s]..begin[s + 1]].fill(s);
        }
        // Elimination tree of the supernodes and the postorder check.
        let parent: Vec<Option<usize>> = (0..ns)
            .map(|s| {
                rows.get(row_ptr[s])
                    .filter(|_| row_ptr[s + 1] > row_ptr[s])
                    .map(|&r| owner[r])
            })
            .collect();
        let mut first: Vec<usize> = (0..ns).collect();
        let mut size = vec![1usize; ns];
        for s in 0..ns {
            if let Some(p) = parent[s] {
                if p <= s {
                    return None;
                }
                first[p] = first[p].min(first[s]);
                size[p] += size[s];
            }
        }
        if (0..ns).any(|s| first[s] + size[s] != s + 1) {
            return None;
        }
        let (child_ptr, child) = group_by_key(
            ns,
            parent
                .iter()
                .enumerate()
                .filter_map(|(s, p)| p.map(|p| (p, s))),
        );
        // Updates: descendant d updates every supernode its rows fall in.
        let mut per_target: Vec<Vec<Update>> = vec![Vec::new(); ns];
        let mut flops = vec![0.0f64; ns];
        let mut update_flops = vec![0.0f64; ns];
        for d in 0..ns {
            let pattern = &rows[row_ptr[d]..row_ptr[d + 1]];
            let cd = (begin[d + 1] - begin[d]) as f64;
            let mut start = 0;
            while start < pattern.len() {
                let s = owner[pattern[start]];
                let mid = start + pattern[start..].partition_point(|&r| r < begin[s + 1]);
                let (k, m) = ((mid - start) as f64, (pattern.len() - start) as f64);
                let work = cd * k * (2.0 * m - k + 1.0);
                flops[s] += work;
                update_flops[s] += work;
                per_target[s].push(Update {
                    d,
                    start,
                    mid,
                    flops: work,
                });
                start = mid;
            }
            let r = pattern.len() as f64;
            flops[d] += cd * cd * cd / 3.0 + cd * cd * r;
        }
        let mut update_ptr = Vec::with_capacity(ns + 1);
        let mut updates = Vec::new();
        update_ptr.push(0);
        for list in per_target {
            updates.extend(list);
            update_ptr.push(updates.len());
        }
        let mut subtree_flops = flops;
        for s in 0..ns {
            if let Some(p) = parent[s] {
                subtree_flops[p] += subtree_flops[s];
            }
        }
        // Where each entry of A lands in L.
        let place = |i: usize, j: usize| {
            let (pi, pj) = match perm_inverse {
                Some(inv) => (inv[i], inv[j]),
                None => (i, j),
            };
            let (r, c) = if pi >= pj { (pi, pj) } else { (pj, pi) };
            let s = owner[c];
            let ncols = begin[s + 1] - begin[s];
            let nrows = ncols + row_ptr[s + 1] - row_ptr[s];
            let local = if r < begin[s + 1] {
                r - begin[s]
            } else {
                let pattern = &rows[row_ptr[s]..row_ptr[s + 1]];
                ncols + pattern.binary_search(&r).ok()?
            };
            Some((s, val_ptr[s] + (c - begin[s]) * nrows + local))
        };
        // Grouped by supernode: supernodes lo..=hi own scatter[scatter_ptr[lo]..scatter_ptr[hi + 1]].
        if val_ptr[ns] > u32::MAX as usize || a_row_idx.len() > u32::MAX as usize {
            return None;
        }
        let mut placed: Vec<(u32, (u32, u32))> = Vec::with_capacity(a_row_idx.len());
        for j in 0..n {
            for (slot, &i) in a_row_idx
                .iter()
                .enumerate()
                .take(a_col_ptr[j + 1])
                .skip(a_col_ptr[j])
            {
                let (s, at) = place(i, j)?;
                placed.push((s as u32, (at as u32, slot as u32)));
            }
        }
        let (scatter_ptr, scatter) =
            group_by_key(ns, placed.iter().map(|&(s, entry)| (s as usize, entry)));
        Some(Self {
            n,
            begin,
            val_ptr,
            row_ptr,
            rows,
            first,
            child_ptr,
            child,
            update_ptr,
            updates,
            subtree_flops,
            update_flops,
            scatter,
            scatter_ptr,
            pool: std::sync::Mutex::new(Vec::new()),
        })
    }

    /// Flops of one factorization.
    pub fn flops(&self) -> f64 {
        (0..self.n_supernodes())
            .filter(|&s| self.row_ptr[s + 1] == self.row_ptr[s])
            .map(|r| self.subtree_flops[r])
            .sum()
    }

    pub(super) fn n_supernodes(&self) -> usize {
        self.begin.len() - 1
    }

    pub(super) fn children(&self, s: usize) -> &[usize] {
        &self.child[self.child_ptr[s]..self.child_ptr[s + 1]]
    }

    /// Factors A (lower-triangle values in the pattern's order) into `l` (faer's supernodal
    /// layout), independent subtrees at once.
    pub fn factorize(&self, a: &[f64], l: &mut [f64]) -> Result<(), PivotFailure> {
        self.forest(&self.roots(), a, l, 0)
    }

    /// The roots of the supernodal elimination forest, in postorder.
    pub(super) fn roots(&self) -> Vec<usize> {
        (0..self.n_supernodes())
            .filter(|&s| self.row_ptr[s + 1] == self.row_ptr[s])
            .collect()
    }

    /// The first supernode with several children (or none) down the single-child chain from
    /// `root`.
    pub(super) fn chain_bottom(&self, root: usize) -> usize {
        let mut t = root;
        while let [only] = self.children(t) {
            t = *only;
        }
        t
    }

    /// Where to split consecutive trees so the work before reaches half (both sides non-empty).
    fn balanced_split(&self, roots: &[usize], work: f64) -> usize {
        let mut acc = 0.0;
        for (k, &r) in roots.iter().enumerate().take(roots.len() - 1) {
            acc += self.subtree_flops[r];
            if acc >= 0.5 * work {
                return k + 1;
            }
        }
        roots.len() - 1
    }

    /// Factors the trees rooted at `roots` (consecutive in postorder); `l` holds the values
    /// from supernode `base` on.
    fn forest(
        &self,
        roots: &[usize],
        a: &[f64],
        l: &mut [f64],
        base: usize,
    ) -> Result<(), PivotFailure> {
        match roots {
            [] => Ok(()),
            [root] => self.tree(*root, a, l, base),
            _ => {
                let work: f64 = roots.iter().map(|&r| self.subtree_flops[r]).sum();
                if work < GRAIN_FLOPS {
                    let lo = self.first[roots[0]];
                    let hi = *roots.last().unwrap();
                    return self.sequential(lo, hi, a, l, base, false);
                }
                let (left, right) = roots.split_at(self.balanced_split(roots, work));
                let mid = self.first[right[0]];
                let at = self.val_ptr[mid] - self.val_ptr[base];
                let (l_left, l_right) = l.split_at_mut(at);
                let (a_res, b_res) = rayon::join(
                    || self.forest(left, a, l_left, base),
                    || self.forest(right, a, l_right, mid),
                );
                a_res.and(b_res)
            }
        }
    }

    /// Factors the subtree of `root`: its chain of single-child supernodes after the forest
    /// below the chain.
    fn tree(&self, root: usize, a: &[f64], l: &mut [f64], base: usize) -> Result<(), PivotFailure> {
        let lo = self.first[root];
        if self.subtree_flops[root] < GRAIN_FLOPS {
            return self.sequential(lo, root, a, l, base, false);
        }
        let t = self.chain_bottom(root);
        let below = self.children(t);
        if !below.is_empty() {
            let at = self.val_ptr[t] - self.val_ptr[base];
            self.forest(below, a, &mut l[..at], base)?;
        }
        self.sequential(t, root, a, l, base, true)
    }

    /// Factors supernodes `lo..=hi` in order on this thread; `l` holds the values from supernode
    /// `base` on (the descendants of `lo..=hi` included, already factored). `wide` lets large
    /// dense kernels use two threads.
    fn sequential(
        &self,
        lo: usize,
        hi: usize,
        a: &[f64],
        l: &mut [f64],
        base: usize,
        wide: bool,
    ) -> Result<(), PivotFailure> {
        let offset = self.val_ptr[base];
        let (from, to) = (self.val_ptr[lo], self.val_ptr[hi + 1]);
        l[from - offset..to - offset].fill(0.0);
        let entries = &self.scatter[self.scatter_ptr[lo]..self.scatter_ptr[hi + 1]];
        for &(k, slot) in entries {
            l[k as usize - offset] += a[slot as usize];
        }
        let mut scratch = self
            .pool
            .lock()
            .ok()
            .and_then(|mut p| p.pop())
            .unwrap_or_else(|| Scratch::new(self.n));
        let result = (lo..=hi).try_for_each(|s| self.supernode(s, l, offset, &mut scratch, wide));
        if let Ok(mut p) = self.pool.lock() {
            p.push(scratch);
        }
        result
    }

    /// Applies the updates into supernode s and factors it.
    fn supernode(
        &self,
        s: usize,
        l: &mut [f64],
        offset: usize,
        scratch: &mut Scratch,
        wide: bool,
    ) -> Result<(), PivotFailure> {
        let (b, e) = (self.begin[s], self.begin[s + 1]);
        let ncols = e - b;
        let pattern = &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]];
        let nrows = ncols + pattern.len();
        for (k, &r) in pattern.iter().enumerate() {
            scratch.local[r] = (ncols + k) as u32;
        }
        let par = if wide && nrows * ncols >= PARALLEL_DENSE_VALUES {
            Par::rayon(2)
        } else {
            Par::Seq
        };
        let (head, tail) = l.split_at_mut(self.val_ptr[s] - offset);
        let ls_values = &mut tail[..nrows * ncols];
        let updates = &self.updates[self.update_ptr[s]..self.update_ptr[s + 1]];
        let block = Block { b, e, nrows };
        let Scratch {
            local, near, far, ..
        } = scratch;
        let work = self.update_flops[s];
        if wide && work >= PARALLEL_UPDATE_FLOPS && updates.len() > 1 {
            // Two threads: the second half of the updates into a zeroed copy, added after.
            let mut acc = 0.0;
            let split = updates
                .iter()
                .position(|u| {
                    acc += u.flops;
                    acc >= 0.5 * work
                })
                .map_or(updates.len() - 1, |k| k.clamp(0, updates.len() - 2) + 1);
            let (first, second) = updates.split_at(split);
            far.sum.clear();
            far.sum.resize(nrows * ncols, 0.0); // the second half's updates add onto zero
            let mut sum = std::mem::take(&mut far.sum);
            let local = &*local;
            rayon::join(
                || self.apply(first, &block, head, offset, local, near, ls_values),
                || self.apply(second, &block, head, offset, local, far, &mut sum),
            );
            for (v, add) in ls_values.iter_mut().zip(&sum) {
                *v += add;
            }
            far.sum = sum;
        } else {
            self.apply(updates, &block, head, offset, local, near, ls_values);
        }
        let mut ls = MatMut::from_column_major_slice_mut(ls_values, nrows, ncols);
        let (mut top, mut bot) = ls.rb_mut().split_at_row_mut(ncols);
        scratch.dense_stack(ncols, par);
        let stack = MemStack::new(&mut scratch.stack);
        cholesky_in_place(
            top.rb_mut(),
            LdltRegularization::default(),
            par,
            stack,
            Default::default(),
        )
        .map_err(|_| PivotFailure { column: b })?;
        for j in 1..ncols {
            for i in 0..j {
                top[(i, j)] = 0.0;
            }
        }
        solve_unit_lower_triangular_in_place(top.rb(), bot.rb_mut().transpose_mut(), par);
        for j in 0..ncols {
            let inv = 1.0 / top[(j, j)];
            for i in 0..pattern.len() {
                bot[(i, j)] *= inv;
            }
        }
        Ok(())
    }
    /// Subtracts the descendant updates `updates` into the values `ls` of a supernode's block
    /// (L D L^T of each descendant's rows restricted to the block, a dense product scattered
    /// by row).
    #[allow(clippy::too_many_arguments)]
    fn apply(
        &self,
        updates: &[Update],
        block: &Block,
        head: &[f64],
        offset: usize,
        local: &[u32],
        buf: &mut Buffers,
        ls: &mut [f64],
    ) {
        let Block { b, e, nrows, .. } = *block;
        for up in updates {
            let d = up.d;
            let cd = self.begin[d + 1] - self.begin[d];
            let dpat = &self.rows[self.row_ptr[d]..self.row_ptr[d + 1]];
            let d_rows = cd + dpat.len();
            let from = self.val_ptr[d] - offset;
            let ld = MatRef::from_column_major_slice(&head[from..from + d_rows * cd], d_rows, cd);
            let m = dpat.len() - up.start;
            let k = up.mid - up.start;
            let x = ld.subrows(cd + up.start, m);
            // Y D with Y the rows in the block's columns (buffers only grow: every entry used
            // is written first).
            grow(&mut buf.yd, k * cd);
            grow(&mut buf.w, m * k);
            let mut yd = MatMut::from_column_major_slice_mut(&mut buf.yd[..k * cd], k, cd);
            for j in 0..cd {
                let dj = ld[(j, j)];
                let src = x
                    .col(j)
                    .try_as_col_major()
                    .expect("faer blocks are column major");
                let dst = yd
                    .rb_mut()
                    .col_mut(j)
                    .try_as_col_major_mut()
                    .expect("column major");
                for (o, v) in dst.as_slice_mut().iter_mut().zip(&src.as_slice()[..k]) {
                    *o = v * dj;
                }
            }
            let mut w = MatMut::from_column_major_slice_mut(&mut buf.w[..m * k], m, k);
            let (w_top, w_bot) = w.rb_mut().split_at_row_mut(k);
            let (x_top, x_bot) = x.split_at_row(k);
            triangular::matmul(
                w_top,
                BlockStructure::TriangularLower,
                Accum::Replace,
                x_top,
                BlockStructure::Rectangular,
                yd.rb().transpose(),
                BlockStructure::Rectangular,
                1.0,
                Par::Seq,
            );
            matmul(
                w_bot,
                Accum::Replace,
                x_bot,
                yd.rb().transpose(),
                1.0,
                Par::Seq,
            );
            buf.target.clear();
            buf.target.extend(
                dpat[up.start..]
                    .iter()
                    .map(|&r| if r < e { (r - b) as u32 } else { local[r] }),
            );
            let w = &buf.w[..m * k];
            for j in 0..k {
                let col = buf.target[j] as usize;
                let dst = &mut ls[col * nrows..(col + 1) * nrows];
                let src = &w[j * m + j..(j + 1) * m];
                for (&t, v) in buf.target[j..m].iter().zip(src) {
                    dst[t as usize] -= v;
                }
            }
        }
    }
}

/// Grows a work array to at least `len` entries (new entries zero, old ones kept).
fn grow(v: &mut Vec<f64>, len: usize) {
    if v.len() < len {
        v.resize(len, 0.0);
    }
}

/// The supernode being updated: its columns `b..e` and rows (its block's height).
struct Block {
    b: usize,
    e: usize,
    nrows: usize,
}

/// Work arrays of one thread's updates.
#[derive(Default)]
struct Buffers {
    yd: Vec<f64>,
    w: Vec<f64>,
    target: Vec<u32>,
    /// The second thread's sum of updates.
    sum: Vec<f64>,
}

/// Per-thread work arrays.
struct Scratch {
    /// Row -> position in the current supernode's block.
    local: Vec<u32>,
    near: Buffers,
    far: Buffers,
    stack: MemBuffer,
    stack_dim: usize,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Self {
            local: vec![0; n],
            near: Buffers::default(),
            far: Buffers::default(),
            stack: MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
            stack_dim: 0,
        }
    }

    fn dense_stack(&mut self, dim: usize, par: Par) {
        if dim > self.stack_dim {
            let req = faer::linalg::cholesky::ldlt::factor::cholesky_in_place_scratch::<f64>(
                dim,
                par,
                Default::default(),
            );
            self.stack = MemBuffer::new(req);
            self.stack_dim = dim;
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::super::ldlt::{SparseLdlt, SymmetricPattern};

    /// A 2D periodic grid of `m x m` points with `b` coupled unknowns each and a 9-point
    /// stencil, with deterministic pseudo-random values, symmetric and diagonally dominant
    /// (off-diagonal row sums below 15, diagonal 40); `indefinite` makes every third point's
    /// diagonal -40 (indefinite, and still far from singular).
    pub(crate) fn grid(m: usize, b: usize, indefinite: bool) -> (SymmetricPattern, Vec<f64>) {
        let node = |i: usize, j: usize| (i % m) + m * (j % m);
        let mut entries = vec![];
        let mut vals = vec![];
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rand = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for j in 0..m {
            for i in 0..m {
                let v = node(i, j);
                for (di, dj) in [(1, 0), (0, 1), (1, 1), (m - 1, 1)] {
                    let w = node(i + di, j + dj);
                    for p in 0..b {
                        for q in 0..b {
                            entries.push(((b * w + p) as u32, (b * v + q) as u32));
                            vals.push(rand());
                        }
                    }
                }
                for p in 0..b {
                    for q in 0..=p {
                        entries.push(((b * v + p) as u32, (b * v + q) as u32));
                        let diagonal = if indefinite && v % 3 == 0 {
                            -40.0
                        } else {
                            40.0
                        };
                        vals.push(if p == q { diagonal } else { rand() });
                    }
                }
            }
        }
        let (pattern, slots) = SymmetricPattern::from_entries(m * m * b, &entries);
        let mut values = vec![0.0; pattern.nnz()];
        for (k, v) in slots.iter().zip(&vals) {
            values[*k as usize] += v;
        }
        (pattern, values)
    }

    fn solve(ldlt: &mut SparseLdlt, values: &[f64]) -> (super::super::Inertia, Vec<f64>) {
        let inertia = ldlt.factorize(values).unwrap();
        let mut x: Vec<f64> = (0..ldlt.pattern().dim())
            .map(|i| (i as f64).sin())
            .collect();
        ldlt.solve_vec(&mut x).unwrap();
        (inertia, x)
    }

    #[test]
    fn tree_parallel_factor_matches_faers_on_definite_and_indefinite_matrices() {
        // 60 x 60 x 3 = 10,800 unknowns: nested dissection, several levels of subtrees above
        // the grain, and a root separator whose updates are split between two threads.
        for indefinite in [false, true] {
            let (pattern, values) = grid(60, 3, indefinite);
            let mut ldlt = SparseLdlt::new(pattern.clone()).unwrap();
            assert!(ldlt.is_tree_parallel() || rayon::current_num_threads() == 1);
            ldlt.set_tree_parallel(true);
            assert!(ldlt.is_tree_parallel(), "the ND factor is postordered");
            assert!(ldlt.factor_flops().unwrap() > 10.0 * super::GRAIN_FLOPS);
            assert!(
                ldlt.factor_flops().unwrap() > 2.5e8,
                "the tree schedule is used"
            );
            let (inertia_tree, x_tree) = solve(&mut ldlt, &values);
            ldlt.set_tree_parallel(false);
            let (inertia_faer, x_faer) = solve(&mut ldlt, &values);
            assert_eq!(inertia_tree, inertia_faer);
            if indefinite {
                assert!(inertia_tree.negative > 0, "{inertia_tree:?}");
            }
            // The matrix is well conditioned (Gershgorin: |eigenvalues| in [25, 55]): the two
            // factors' solutions agree to round-off times its condition number.
            let norm = x_faer.iter().map(|v| v * v).sum::<f64>().sqrt();
            let diff = x_tree
                .iter()
                .zip(&x_faer)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            assert!(
                diff <= 1e-13 * norm,
                "indefinite {indefinite}: {diff:e} of {norm:e}"
            );
            // And each solves the system: residual at round-off.
            let mut r = vec![0.0; x_tree.len()];
            pattern.mul_vec(&values, &x_tree, &mut r);
            let b: Vec<f64> = (0..r.len()).map(|i| (i as f64).sin()).collect();
            let res = r
                .iter()
                .zip(&b)
                .map(|(a, c)| (a - c).powi(2))
                .sum::<f64>()
                .sqrt();
            let bn = b.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!(
                res <= 1e-13 * bn,
                "indefinite {indefinite}: residual {res:e}"
            );
        }
    }

    #[test]
    fn tree_parallel_factor_is_the_same_on_every_run() {
        let (pattern, values) = grid(60, 3, false);
        let mut ldlt = SparseLdlt::new(pattern).unwrap();
        ldlt.set_tree_parallel(true);
        assert!(ldlt.is_tree_parallel());
        let (_, x0) = solve(&mut ldlt, &values);
        for _ in 0..3 {
            let (_, x) = solve(&mut ldlt, &values);
            assert!(x.iter().zip(&x0).all(|(a, b)| a.to_bits() == b.to_bits()));
        }
    }

    #[test]
    fn a_singular_matrix_fails_with_a_zero_pivot() {
        let (pattern, mut values) = grid(60, 3, false);
        // Zero the rows and columns of unknown 7: its pivot is exactly zero.
        let (col_ptr, row_idx) = pattern.raw();
        for j in 0..pattern.dim() {
            for k in col_ptr[j]..col_ptr[j + 1] {
                if j == 7 || row_idx[k] == 7 {
                    values[k] = 0.0;
                }
            }
        }
        let mut ldlt = SparseLdlt::new(pattern).unwrap();
        ldlt.set_tree_parallel(true);
        assert!(ldlt.is_tree_parallel());
        match ldlt.factorize(&values) {
            Err(_) => {}
            Ok(inertia) => assert!(inertia.zero > 0, "{inertia:?}"),
        }
    }
}
