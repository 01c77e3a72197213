//! Triangular solves with a tree-parallel factor ([`TreeLdlt`]): independent subtrees of the
//! supernodal elimination tree solved on separate threads.
//!
//! With `A = P^T L D L^T P` (L unit lower, faer's supernodal layout) `A x = b` is
//!
//! ```text
//! y = L^-1 P b     forward, supernodes in order:    y_s = L_ss^-1 y_s,  y[R_s] -= L[R_s, J_s] y_s
//! z = D^-1 y
//! x = P^T L^-T z   backward, in reverse order:      x_s = L_ss^-T (z_s - L[R_s, J_s]^T x[R_s])
//! ```
//!
//! for supernode s with columns J_s and rows R_s below them (rows of its ancestors). Each
//! supernode's below-diagonal block is one dense product on a gathered copy of its rows.
//!
//! Two subtrees are contiguous column ranges in postorder. Going back, a supernode reads only
//! its ancestors' rows (final before the subtrees are forked) and writes its own, so subtrees
//! run at once at any depth. Going forward, a subtree also pushes into rows of the ancestors
//! above the forest it belongs to, which its sibling pushes into as well: each side of a split
//! pushes those into a buffer of its own, added in a fixed order after both finish. The
//! arithmetic of every entry is fixed, whatever the threads' timing (a column solved alone and
//! in a group agree to round-off: faer's dense kernels may order a group's sums otherwise).
//!
//! Why: faer's supernodal solve runs on one core and pays a dense-kernel dispatch per
//! supernode. One solve of the 21k-vertex mid-edge flat Hessian's non-zero part (13M values,
//! 26,467 supernodes) took 0.034 s, 2.7x the time to stream its values twice from memory on
//! this machine; of the paper fold's factor (28.7M values, 3,008 supernodes) 0.051-0.053 s
//! against 0.031-0.033 s here.

use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_unit_lower_triangular_in_place, solve_unit_upper_triangular_in_place,
};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef, Par};
use rayon::join;

use super::tree_ldlt::TreeLdlt;

/// Factor values below which a subtree is solved on one thread.
const GRAIN_VALUES: usize = 1 << 17;

/// Columns from which a supernode's dense work goes to faer's kernels.
const DENSE_COLUMNS: usize = 16;

/// Most nested splits of the forward sweep: up to four tasks keep two cores busy when a split
/// is uneven, and each side of a split zeroes and adds a buffer of the rows above its forest
/// (for a deep left forest nearly every row). Four levels were no faster here.
const MAX_FORWARD_SPLITS: usize = 2;

/// Most right-hand sides solved in one sweep (more are solved in groups).
pub const MAX_SWEEP_COLUMNS: usize = 6;

impl TreeLdlt {
    /// Solves `L D L^T X = B` in place, in the factor's (permuted) order: `x` holds `k`
    /// columns interleaved (`x[i * k + c]` is row i of column c), `1 <= k <=
    /// MAX_SWEEP_COLUMNS`; `l` is the factor's values.
    pub fn solve_interleaved(&self, l: &[f64], x: &mut [f64], k: usize) {
        assert_eq!(x.len(), self.n * k, "one row of x per unknown");
        assert_eq!(
            l.len(),
            self.val_ptr[self.n_supernodes()],
            "the factor's values"
        );
        match k {
            1 => self.solve_k::<1>(l, x),
            2 => self.solve_k::<2>(l, x),
            3 => self.solve_k::<3>(l, x),
            4 => self.solve_k::<4>(l, x),
            5 => self.solve_k::<5>(l, x),
            6 => self.solve_k::<6>(l, x),
            _ => panic!("{k} right-hand sides in one sweep (1 to {MAX_SWEEP_COLUMNS})"),
        }
    }

    fn solve_k<const K: usize>(&self, l: &[f64], x: &mut [f64]) {
        let roots = self.roots();
        let sweep = Sweep::<K> {
            tree: self,
            l,
            x: Rows(x.as_mut_ptr()),
        };
        let mut outside = Outside::none(self.n);
        sweep.forward_forest(&roots, self.n, &mut outside, 0, &mut Vec::new());
        sweep.backward_forest(&roots, &mut Vec::new());
    }

    /// Factor values of the subtree of s.
    fn subtree_values(&self, s: usize) -> usize {
        self.val_ptr[s + 1] - self.val_ptr[self.first[s]]
    }

    /// The columns after the subtree of s.
    fn subtree_end(&self, s: usize) -> usize {
        self.begin[s + 1]
    }
}

/// The interleaved solution, shared by the threads of one sweep.
#[derive(Clone, Copy)]
struct Rows(*mut f64);
// SAFETY: see `Sweep`: threads write disjoint rows and read only rows no thread writes.
unsafe impl Send for Rows {}
unsafe impl Sync for Rows {}

/// Where a forward task's pushes into rows past its own columns go: rows `from..` of
/// `rows` (`K` per row; none for the task that owns every row).
struct Outside {
    from: usize,
    rows: Vec<f64>,
}

impl Outside {
    fn none(n: usize) -> Self {
        Self {
            from: n,
            rows: Vec::new(),
        }
    }
}

/// One solve's sweeps over the tree with `K` interleaved right-hand sides.
///
/// A task owns a subtree, or consecutive subtrees (a contiguous range of columns in
/// postorder). Going forward it writes its own rows and pushes into rows past them only
/// through its [`Outside`] buffer, unless it runs alone. Going back it writes its own rows and
/// reads its ancestors', all final before the task was forked (a tree's chain is swept before
/// the forest below it). Two tasks at once own disjoint ranges, neither an ancestor of the
/// other, so no row is written by one task while another touches it.
struct Sweep<'a, const K: usize> {
    tree: &'a TreeLdlt,
    l: &'a [f64],
    x: Rows,
}

impl<const K: usize> Sweep<'_, K> {
    /// Row `i` of the solution.
    ///
    /// # Safety
    /// Row i must not be written by another thread meanwhile (see [`Sweep`]).
    #[inline(always)]
    unsafe fn get(&self, i: usize) -> [f64; K] {
        debug_assert!(i < self.tree.n);
        // SAFETY: i < n and x holds n rows of K; no concurrent writer (the caller).
        unsafe { std::ptr::read(self.x.0.add(i * K) as *const [f64; K]) }
    }

    /// Row `i` of the solution, to write.
    ///
    /// # Safety
    /// Row i must belong to the calling task (see [`Sweep`]), and no other reference to it may
    /// be live.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    unsafe fn get_mut(&self, i: usize) -> &mut [f64; K] {
        debug_assert!(i < self.tree.n);
        // SAFETY: as for `get`, and the row is this task's alone.
        unsafe { &mut *(self.x.0.add(i * K) as *mut [f64; K]) }
    }

    /// Forward sweep over the trees rooted at `roots` (consecutive in postorder). Rows at or
    /// past `own_end` go to `outside`; `splits` is how many splits enclose this task.
    fn forward_forest(
        &self,
        roots: &[usize],
        own_end: usize,
        outside: &mut Outside,
        splits: usize,
        temp: &mut Vec<f64>,
    ) {
        let t = self.tree;
        match roots {
            [] => {}
            [root] => self.forward_tree(*root, own_end, outside, splits, temp),
            _ => {
                let values: usize = roots.iter().map(|&r| t.subtree_values(r)).sum();
                let (lo, hi) = (t.first[roots[0]], *roots.last().unwrap());
                if values < GRAIN_VALUES || splits >= MAX_FORWARD_SPLITS {
                    (lo..=hi).for_each(|s| self.forward(s, own_end, outside, temp));
                    return;
                }
                let (left, right) =
                    roots.split_at(balanced_split(roots, values, |r| t.subtree_values(r)));
                // Both sides push into the rows past the forest: each into its own buffer.
                let end = t.subtree_end(hi);
                let buffer = || Outside {
                    from: end,
                    rows: vec![0.0; (t.n - end) * K],
                };
                let (mut out_left, mut out_right) = (buffer(), buffer());
                let mid = t.begin[t.first[right[0]]];
                join(
                    || self.forward_forest(left, mid, &mut out_left, splits + 1, &mut Vec::new()),
                    || self.forward_forest(right, end, &mut out_right, splits + 1, temp),
                );
                for part in [out_left, out_right] {
                    for (k, row) in part.rows.chunks_exact(K).enumerate() {
                        if row.iter().any(|&v| v != 0.0) {
                            self.push(end + k, row, own_end, outside, 1.0);
                        }
                    }
                }
            }
        }
    }

    /// Forward sweep over the subtree of `root`: the forest below its chain of single-child
    /// supernodes, then the chain.
    fn forward_tree(
        &self,
        root: usize,
        own_end: usize,
        outside: &mut Outside,
        splits: usize,
        temp: &mut Vec<f64>,
    ) {
        let t = self.tree;
        let bottom = if t.subtree_values(root) < GRAIN_VALUES {
            t.first[root]
        } else {
            let bottom = t.chain_bottom(root);
            self.forward_forest(t.children(bottom), own_end, outside, splits, temp);
            bottom
        };
        (bottom..=root).for_each(|s| self.forward(s, own_end, outside, temp));
    }

    /// Adds `sign * values` into row r: the solution's row when it is the task's own
    /// (`r < own_end`), else the task's outside buffer.
    #[inline(always)]
    fn push(&self, r: usize, values: &[f64], own_end: usize, outside: &mut Outside, sign: f64) {
        let dst: &mut [f64] = if r < own_end {
            // SAFETY: rows before `own_end` are this task's (see `Sweep`).
            unsafe { self.get_mut(r) }
        } else {
            // A task's rows past its own are above its forest (the sibling's never meet it).
            &mut outside.rows[(r - outside.from) * K..(r - outside.from + 1) * K]
        };
        for c in 0..K {
            dst[c] += sign * values[c];
        }
    }

    /// Rows `b..b + len` of the solution, to write.
    ///
    /// # Safety
    /// The rows must belong to the calling task (see [`Sweep`]), and no other reference to
    /// them may be live.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    unsafe fn own_rows(&self, b: usize, len: usize) -> &mut [f64] {
        debug_assert!(b + len <= self.tree.n);
        // SAFETY: in bounds, and the rows are this task's alone (the caller).
        unsafe { std::slice::from_raw_parts_mut(self.x.0.add(b * K), len * K) }
    }

    /// Supernode s's values (column major, its columns' rows then the rows below them), its
    /// height and its column count.
    fn block(&self, s: usize) -> (&[f64], usize, usize) {
        let t = self.tree;
        let ncols = t.begin[s + 1] - t.begin[s];
        let nrows = ncols + t.row_ptr[s + 1] - t.row_ptr[s];
        (&self.l[t.val_ptr[s]..t.val_ptr[s + 1]], nrows, ncols)
    }

    /// y_s = L_ss^-1 y_s, then y[R_s] -= L[R_s, J_s] y_s.
    fn forward(&self, s: usize, own_end: usize, outside: &mut Outside, temp: &mut Vec<f64>) {
        let t = self.tree;
        let pattern = &t.rows[t.row_ptr[s]..t.row_ptr[s + 1]];
        let (values, nrows, ncols) = self.block(s);
        temp.clear();
        temp.resize(pattern.len() * K, 0.0);
        // SAFETY: s's own columns.
        let xs = unsafe { self.own_rows(t.begin[s], ncols) };
        if ncols >= DENSE_COLUMNS {
            let block = MatRef::from_column_major_slice(values, nrows, ncols);
            let (top, bot) = block.split_at_row(ncols);
            let mut ys = MatMut::from_row_major_slice_mut(xs, ncols, K);
            solve_unit_lower_triangular_in_place(top, ys.rb_mut(), Par::Seq);
            let w = MatMut::from_row_major_slice_mut(&mut temp[..], pattern.len(), K);
            matmul(w, Accum::Replace, bot, ys.rb(), 1.0, Par::Seq);
        } else {
            forward_small::<K>(values, nrows, ncols, xs, temp);
        }
        for (&r, w) in pattern.iter().zip(temp.chunks_exact(K)) {
            self.push(r, w, own_end, outside, -1.0);
        }
    }

    /// Backward sweep over the trees rooted at `roots`, their ancestors' rows final.
    fn backward_forest(&self, roots: &[usize], temp: &mut Vec<f64>) {
        let t = self.tree;
        match roots {
            [] => {}
            [root] => self.backward_tree(*root, temp),
            _ => {
                let values: usize = roots.iter().map(|&r| t.subtree_values(r)).sum();
                if values < GRAIN_VALUES {
                    let lo = t.first[roots[0]];
                    (lo..=*roots.last().unwrap())
                        .rev()
                        .for_each(|s| self.backward(s, temp));
                    return;
                }
                let (left, right) =
                    roots.split_at(balanced_split(roots, values, |r| t.subtree_values(r)));
                join(
                    || self.backward_forest(left, &mut Vec::new()),
                    || self.backward_forest(right, temp),
                );
            }
        }
    }

    /// Backward sweep over the subtree of `root`: its chain of single-child supernodes, then
    /// the forest below it.
    fn backward_tree(&self, root: usize, temp: &mut Vec<f64>) {
        let t = self.tree;
        if t.subtree_values(root) < GRAIN_VALUES {
            (t.first[root]..=root)
                .rev()
                .for_each(|s| self.backward(s, temp));
            return;
        }
        let bottom = t.chain_bottom(root);
        (bottom..=root).rev().for_each(|s| self.backward(s, temp));
        self.backward_forest(t.children(bottom), temp);
    }

    /// x_s = L_ss^-T (D_s^-1 y_s - L[R_s, J_s]^T x[R_s]), the ancestors' x final.
    fn backward(&self, s: usize, temp: &mut Vec<f64>) {
        let t = self.tree;
        let pattern = &t.rows[t.row_ptr[s]..t.row_ptr[s + 1]];
        let (values, nrows, ncols) = self.block(s);
        temp.clear();
        // SAFETY: the rows of s's ancestors, final (see `Sweep`).
        temp.extend(pattern.iter().flat_map(|&r| unsafe { self.get(r) }));
        // SAFETY: s's own columns.
        let xs = unsafe { self.own_rows(t.begin[s], ncols) };
        if ncols >= DENSE_COLUMNS {
            for j in 0..ncols {
                let inv = 1.0 / values[j * nrows + j];
                for c in 0..K {
                    xs[j * K + c] *= inv;
                }
            }
            let block = MatRef::from_column_major_slice(values, nrows, ncols);
            let (top, bot) = block.split_at_row(ncols);
            let mut zs = MatMut::from_row_major_slice_mut(xs, ncols, K);
            let w = MatRef::from_row_major_slice(&temp[..], pattern.len(), K);
            matmul(zs.rb_mut(), Accum::Add, bot.transpose(), w, -1.0, Par::Seq);
            solve_unit_upper_triangular_in_place(top.transpose(), zs, Par::Seq);
            return;
        }
        for j in 0..ncols {
            let col = &values[j * nrows..(j + 1) * nrows];
            let acc = dot::<K>(&col[ncols..], temp);
            let inv = 1.0 / col[j];
            for c in 0..K {
                xs[j * K + c] = xs[j * K + c] * inv - acc[c];
            }
        }
        for j in (0..ncols).rev() {
            let col = &values[j * nrows..(j + 1) * nrows];
            let (head, done) = xs.split_at_mut((j + 1) * K);
            let acc = dot::<K>(&col[j + 1..ncols], done);
            for c in 0..K {
                head[j * K + c] -= acc[c];
            }
        }
    }
}

/// The dense part of [`Sweep::forward`] for a narrow supernode (`values`, `nrows` x `ncols`,
/// column major) in plain loops, where faer's kernels cost more to dispatch than a few columns
/// take: `xs <- L_ss^-1 xs` and `temp += L[R_s, J_s] xs`.
fn forward_small<const K: usize>(
    values: &[f64],
    nrows: usize,
    ncols: usize,
    xs: &mut [f64],
    temp: &mut [f64],
) {
    for j in 0..ncols {
        let col = &values[j * nrows..(j + 1) * nrows];
        let (done, rest) = xs.split_at_mut((j + 1) * K);
        let yj: [f64; K] = done[j * K..].try_into().expect("K values");
        axpy::<K>(&col[j + 1..ncols], yj, rest, -1.0);
        axpy::<K>(&col[ncols..], yj, temp, 1.0);
    }
}

/// `y += sign * v x^T` for a column `v` and one interleaved row `x` of `K` values: `y` holds
/// `v.len()` rows of `K` (only the first `v.len()` rows are touched).
#[inline(always)]
fn axpy<const K: usize>(v: &[f64], x: [f64; K], y: &mut [f64], sign: f64) {
    let x = x.map(|xc| sign * xc);
    for (w, &vi) in y.chunks_exact_mut(K).zip(v) {
        for c in 0..K {
            w[c] += vi * x[c];
        }
    }
}

/// `v^T Y` for a column `v` and `v.len()` interleaved rows `Y` of `K` values (the first
/// `v.len()` rows of `y`). One column sums in four interleaved partial sums (a fixed order),
/// several columns one sum each.
#[inline(always)]
fn dot<const K: usize>(v: &[f64], y: &[f64]) -> [f64; K] {
    let y = &y[..v.len() * K];
    if K == 1 {
        let mut part = [0.0f64; 4];
        let (v4, v_rest) = v.split_at(v.len() - v.len() % 4);
        let (y4, y_rest) = y.split_at(v4.len());
        for (a, b) in v4.chunks_exact(4).zip(y4.chunks_exact(4)) {
            for q in 0..4 {
                part[q] += a[q] * b[q];
            }
        }
        let mut total = (part[0] + part[1]) + (part[2] + part[3]);
        for (a, b) in v_rest.iter().zip(y_rest) {
            total += a * b;
        }
        let mut out = [0.0; K];
        out[0] = total;
        return out;
    }
    let mut acc = [0.0; K];
    for (w, &vi) in y.chunks_exact(K).zip(v) {
        for c in 0..K {
            acc[c] += vi * w[c];
        }
    }
    acc
}

/// Where to split consecutive trees so that the work before reaches half (both sides
/// non-empty).
fn balanced_split(roots: &[usize], total: usize, work: impl Fn(usize) -> usize) -> usize {
    let mut acc = 0;
    for (k, &r) in roots.iter().enumerate().take(roots.len() - 1) {
        acc += work(r);
        if 2 * acc >= total {
            return k + 1;
        }
    }
    roots.len() - 1
}

#[cfg(test)]
mod tests {
    use super::super::ldlt::SparseLdlt;
    use super::super::tree_ldlt::tests::grid;
    use faer::Mat;

    /// Deterministic right-hand sides, `k` columns.
    fn rhs(n: usize, k: usize) -> Mat<f64> {
        Mat::from_fn(n, k, |i, c| {
            ((i * 7 + c * 13) as f64 * 0.37).sin() + 0.1 * c as f64
        })
    }

    fn solved(ldlt: &mut SparseLdlt, b: &Mat<f64>) -> Mat<f64> {
        let mut x = b.clone();
        ldlt.solve_in_place(x.as_mut()).unwrap();
        x
    }

    /// The tree solve against faer's solve of the same factor, for definite and indefinite
    /// matrices and for 1 to 13 columns (groups of at most six). The 10,800-unknown grids
    /// are well conditioned (Gershgorin: |eigenvalues| in [25, 55]), so two backward-stable
    /// solves that sum in different orders agree to a few round-offs of the solution
    /// (measured: at most 4.5e-16 of its norm; bound 1e-14).
    #[test]
    fn the_tree_solve_is_faers_solve_of_the_same_factor() {
        for indefinite in [false, true] {
            let (pattern, values) = grid(60, 3, indefinite);
            let n = pattern.dim();
            let mut ldlt = SparseLdlt::new(pattern.clone()).unwrap();
            ldlt.set_tree_parallel(true);
            assert!(
                ldlt.is_tree_parallel(),
                "the grid's factor has a tree schedule"
            );
            ldlt.factorize(&values).unwrap();
            for k in [1, 2, 3, 6, 7, 13] {
                let b = rhs(n, k);
                ldlt.set_tree_parallel(true);
                let x_tree = solved(&mut ldlt, &b);
                ldlt.set_tree_parallel(false);
                let x_faer = solved(&mut ldlt, &b);
                for c in 0..k {
                    let norm = x_faer.col(c).norm_l2();
                    let diff = (x_tree.col(c) - x_faer.col(c)).norm_l2();
                    assert!(
                        diff <= 1e-14 * norm,
                        "indefinite {indefinite}, {k} columns, column {c}: {diff:e} of {norm:e}"
                    );
                    let mut ax = vec![0.0; n];
                    let xc: Vec<f64> = x_tree.col(c).iter().copied().collect();
                    pattern.mul_vec(&values, &xc, &mut ax);
                    let res: f64 = ax
                        .iter()
                        .zip(b.col(c).iter())
                        .map(|(a, bi)| (a - bi).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    assert!(res <= 1e-13 * b.col(c).norm_l2(), "residual {res:e}");
                }
            }
        }
    }

    /// The arithmetic is in a fixed order: a group of columns has the same bits on every
    /// run, on one thread or two. Solved alone, a column agrees with its group's to
    /// round-off (faer's dense kernels may sum a group's products in another order; measured
    /// at most 1.4e-16 of its norm, bound 1e-14).
    #[test]
    fn a_solve_has_the_same_bits_on_every_run_and_thread_count() {
        let (pattern, values) = grid(60, 3, true);
        let n = pattern.dim();
        let mut ldlt = SparseLdlt::new(pattern).unwrap();
        ldlt.set_tree_parallel(true);
        ldlt.factorize(&values).unwrap();
        let one_thread = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let same_bits = |a: &Mat<f64>, b: &Mat<f64>| {
            (0..a.ncols()).all(|c| {
                a.col(c)
                    .iter()
                    .zip(b.col(c).iter())
                    .all(|(x, y)| x.to_bits() == y.to_bits())
            })
        };
        for k in [1, 2, 5, 13] {
            let group = rhs(n, k);
            let first = solved(&mut ldlt, &group);
            for run in 0..3 {
                let again = if run == 2 {
                    one_thread.install(|| solved(&mut ldlt, &group))
                } else {
                    solved(&mut ldlt, &group)
                };
                assert!(same_bits(&first, &again), "{k} columns, run {run}");
            }
            for c in 0..k {
                let alone = solved(&mut ldlt, &group.subcols(c, 1).to_owned());
                let diff = (alone.col(0) - first.col(c)).norm_l2();
                assert!(
                    diff <= 1e-14 * alone.col(0).norm_l2(),
                    "{k} columns, column {c}"
                );
            }
        }
    }
}
