//! Sparse symmetric LDL^T over faer with a fixed pattern: the symbolic factorization (nested
//! dissection on the compressed graph, postordered, or AMD, see [`super::ordering`];
//! supernodal or simplicial as faer chooses) is computed once per pattern (and kept for the
//! next factorizations of the same pattern, [`super::analysis_cache`]) and every numeric
//! factorization reuses it. Large supernodal factors are computed by the tree-parallel
//! factorization of [`super::tree_ldlt`], the rest by faer's; faer solves with either. Reports
//! the inertia of the factored matrix.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky, supernodal::SupernodalLdltRef,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use super::SolveError;
use super::analysis_cache::AnalysisCache;
use super::ordering::{
    NESTED_DISSECTION_MIN_DIM, OrderingMethod, Permutation, nested_dissection, postordered,
};
use super::tree_ldlt::TreeLdlt;
use super::tree_solve::MAX_SWEEP_COLUMNS;
use std::sync::Arc;

/// Column ranges [`SymmetricPattern::mul_rows`] splits a product into (fixed, for the same bits
/// on every machine).
pub const MUL_CHUNKS: usize = 4;

/// The lower triangle (row >= column) of a symmetric sparsity pattern in compressed columns.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SymmetricPattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl SymmetricPattern {
    /// Builds the pattern from (row, column) entries in any order, with duplicates and either
    /// triangle. Returns the pattern and, for each entry, the index of its value slot, so an
    /// assembler can add entry `k`'s value into `values[slots\[k\]]`.
    ///
    /// Entries are bucketed by column (a counting sort); each column's distinct rows are
    /// sorted once and every entry finds its slot through a row -> slot marker array, so the
    /// cost is linear in the entries plus a sort of each column's distinct rows.
    pub fn from_entries(n: usize, entries: &[(u32, u32)]) -> (Self, Vec<u32>) {
        let mut slots = vec![0u32; entries.len()];
        let pattern = Self::bucketed(n, entries, |_, _, bucket, slot_of| {
            for &(r, k) in bucket {
                slots[k as usize] = slot_of[r as usize];
            }
        });
        (pattern, slots)
    }

    /// As [`Self::from_entries`], with the inverse map instead: slot `s` sums entries
    /// `gather_idx[gather_ptr[s]..gather_ptr[s + 1]]` (in increasing order). Each column's
    /// entries are grouped by slot as the column is built, so the lists come out in slot
    /// order without a pass of scattered writes over all entries.
    pub fn from_entries_gathered(n: usize, entries: &[(u32, u32)]) -> (Self, Vec<usize>, Vec<u32>) {
        let mut gather_ptr = vec![0usize];
        let mut gather_idx = vec![0u32; entries.len()];
        let mut at = vec![0usize];
        let pattern = Self::bucketed(n, entries, |first, distinct, bucket, slot_of| {
            // Slot `first + i`'s entries go to `at[i]..at[i + 1]` of this column's share.
            at.clear();
            at.resize(distinct + 1, 0);
            for &(r, _) in bucket {
                at[slot_of[r as usize] as usize - first + 1] += 1;
            }
            let base = *gather_ptr.last().expect("starts with 0");
            for i in 0..distinct {
                at[i + 1] += at[i];
                gather_ptr.push(base + at[i + 1]);
            }
            for &(r, k) in bucket {
                let i = slot_of[r as usize] as usize - first;
                gather_idx[base + at[i]] = k;
                at[i] += 1;
            }
        });
        (pattern, gather_ptr, gather_idx)
    }

    /// The pattern of `entries`, calling `column_done(first slot, distinct rows, the column's
    /// entries as (row, entry index) in entry order, row -> slot)` as each column is built.
    fn bucketed(
        n: usize,
        entries: &[(u32, u32)],
        mut column_done: impl FnMut(usize, usize, &[(u32, u32)], &[u32]),
    ) -> Self {
        let lower = |&(r, c): &(u32, u32)| if r >= c { (r, c) } else { (c, r) };
        // Entries per column: column c's are bucket[bucket_ptr[c]..bucket_ptr[c + 1]].
        let mut bucket_ptr = vec![0usize; n + 1];
        for e in entries {
            bucket_ptr[lower(e).1 as usize + 1] += 1;
        }
        for c in 0..n {
            bucket_ptr[c + 1] += bucket_ptr[c];
        }
        // Each entry's row and index, bucketed by column.
        let mut fill = bucket_ptr.clone();
        let mut bucket = vec![(0u32, 0u32); entries.len()];
        for (k, e) in entries.iter().enumerate() {
            let (r, c) = lower(e);
            bucket[fill[c as usize]] = (r, k as u32);
            fill[c as usize] += 1;
        }
        drop(fill);
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        // marker[r] = column + 1 when row r was seen in the current column; slot_of[r] its slot.
        let mut marker = vec![0usize; n];
        let mut slot_of = vec![0u32; n];
        let mut rows: Vec<usize> = Vec::new();
        col_ptr.push(0);
        for c in 0..n {
            let bucket = &bucket[bucket_ptr[c]..bucket_ptr[c + 1]];
            rows.clear();
            for &(r, _) in bucket {
                let r = r as usize;
                if marker[r] != c + 1 {
                    marker[r] = c + 1;
                    rows.push(r);
                }
            }
            rows.sort_unstable();
            let first = row_idx.len();
            for &r in &rows {
                slot_of[r] = row_idx.len() as u32;
                row_idx.push(r);
            }
            column_done(first, rows.len(), bucket, &slot_of);
            col_ptr.push(row_idx.len());
        }
        Self {
            n,
            col_ptr,
            row_idx,
        }
    }

    /// The pattern with these compressed columns (each column's rows increasing, from its
    /// diagonal on).
    pub(super) fn from_raw_parts(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>) -> Self {
        debug_assert_eq!(col_ptr.len(), n + 1);
        debug_assert!((0..n).all(|c| {
            let rows = &row_idx[col_ptr[c]..col_ptr[c + 1]];
            rows.first().is_none_or(|&r| r >= c) && rows.is_sorted() && rows.last() < Some(&n)
        }));
        Self {
            n,
            col_ptr,
            row_idx,
        }
    }

    /// The compressed columns: column pointers and row indices of the lower triangle.
    pub fn raw(&self) -> (&[usize], &[usize]) {
        (&self.col_ptr, &self.row_idx)
    }

    /// Value index of entry (row, col) of the lower triangle, if present.
    pub fn slot(&self, row: usize, col: usize) -> Option<usize> {
        let (r, c) = if row >= col { (row, col) } else { (col, row) };
        let range = self.col_ptr[c]..self.col_ptr[c + 1];
        if r == c {
            // Rows increase and none is above the diagonal: it is the column's first, if stored.
            return (!range.is_empty() && self.row_idx[range.start] == c).then_some(range.start);
        }
        self.row_idx[range.clone()]
            .binary_search(&r)
            .ok()
            .map(|k| range.start + k)
    }

    /// Matrix dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of stored entries (lower triangle).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, &self.row_idx)
    }

    /// y = A x for the symmetric matrix with lower-triangle `values`.
    pub fn mul_vec(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for c in 0..self.n {
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                let r = self.row_idx[k];
                let v = values[k];
                y[r] += v * x[c];
                if r != c {
                    y[c] += v * x[r];
                }
            }
        }
    }

    /// `Y = A X` for the symmetric matrix with lower-triangle `values` and `K` columns at
    /// once (rows of `X` and `Y` as arrays: one pass over the matrix), and with `sizes` also
    /// `|A| |X|` entrywise, the size of the terms each entry of `Y` sums (the scale of its
    /// round-off; empty without `sizes`). The columns of `A` are split into [`MUL_CHUNKS`] fixed ranges of about
    /// equal entries, done in parallel into their own `Y` and summed in order, so the bits are
    /// the same on every run.
    pub fn mul_rows<const K: usize>(
        &self,
        values: &[f64],
        x: &[[f64; K]],
        sizes: bool,
    ) -> (Vec<[f64; K]>, Vec<[f64; K]>) {
        use rayon::prelude::*;
        let n = self.n;
        let nnz = self.nnz().max(1);
        // Chunk i starts at the first column with i/MUL_CHUNKS of the entries before it.
        let cut = |i: usize| match i {
            MUL_CHUNKS => n,
            _ => self.col_ptr.partition_point(|&p| p * MUL_CHUNKS < i * nnz),
        };
        let ranges: Vec<(usize, usize)> = (0..MUL_CHUNKS)
            .map(|i| (cut(i).min(n), cut(i + 1).min(n)))
            .collect();
        type Rows<const K: usize> = Vec<[f64; K]>;
        // A chunk from column `from` touches rows `from..n` only (lower triangle): its own
        // rows are stored from there, and a column's sum over its rows is kept in registers.
        let parts: Vec<(usize, Rows<K>, Rows<K>)> = ranges
            .into_par_iter()
            .map(|(from, to)| {
                let len = n - from;
                let mut y = vec![[0.0; K]; len];
                let mut a = if sizes {
                    vec![[0.0; K]; len]
                } else {
                    Vec::new()
                };
                for c in from..to {
                    let xc = x[c];
                    let (mut yc, mut ac) = ([0.0; K], [0.0; K]);
                    for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                        let (r, v) = (self.row_idx[k], values[k]);
                        let yr = &mut y[r - from];
                        for j in 0..K {
                            yr[j] += v * xc[j];
                        }
                        if sizes {
                            let ar = &mut a[r - from];
                            for j in 0..K {
                                ar[j] += (v * xc[j]).abs();
                            }
                        }
                        if r != c {
                            let xr = x[r];
                            for j in 0..K {
                                yc[j] += v * xr[j];
                            }
                            if sizes {
                                for j in 0..K {
                                    ac[j] += (v * xr[j]).abs();
                                }
                            }
                        }
                    }
                    let at = c - from;
                    for j in 0..K {
                        y[at][j] += yc[j];
                    }
                    if sizes {
                        for j in 0..K {
                            a[at][j] += ac[j];
                        }
                    }
                }
                (from, y, a)
            })
            .collect();
        let mut parts = parts.into_iter();
        let (_, mut y, mut a) = parts.next().unwrap_or((0, Vec::new(), Vec::new()));
        for (from, py, pa) in parts {
            for (t, s) in y[from..].iter_mut().zip(&py) {
                for j in 0..K {
                    t[j] += s[j];
                }
            }
            for (t, s) in a.iter_mut().skip(from).zip(&pa) {
                for j in 0..K {
                    t[j] += s[j];
                }
            }
        }
        (y, a)
    }

    /// The part of the matrix with lower-triangle `values` that is not exactly zero: the
    /// pattern of its non-zero entries and of the whole diagonal, and for each of its slots the
    /// slot of `self` it comes from (gather `values` through it).
    pub fn nonzero_part(&self, values: &[f64]) -> (Self, Vec<usize>) {
        let mut col_ptr = Vec::with_capacity(self.n + 1);
        let mut row_idx = Vec::new();
        let mut from = Vec::new();
        col_ptr.push(0);
        for c in 0..self.n {
            for k in self.col_ptr[c]..self.col_ptr[c + 1] {
                let r = self.row_idx[k];
                if values[k] != 0.0 || r == c {
                    row_idx.push(r);
                    from.push(k);
                }
            }
            col_ptr.push(row_idx.len());
        }
        let part = Self {
            n: self.n,
            col_ptr,
            row_idx,
        };
        (part, from)
    }

    /// Diagonal of the symmetric matrix with lower-triangle `values`.
    pub fn diagonal(&self, values: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|c| self.slot(c, c).map_or(0.0, |k| values[k]))
            .collect()
    }
}

/// Counts of positive, negative and zero pivots of D in A = L D L^T, which by Sylvester's law
/// of inertia are the counts of positive, negative and zero eigenvalues of A.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Inertia {
    /// Positive pivots.
    pub positive: usize,
    /// Negative pivots.
    pub negative: usize,
    /// Zero (or non-finite) pivots.
    pub zero: usize,
}

impl Inertia {
    /// True when every pivot is positive (the matrix is positive definite).
    pub fn is_positive_definite(&self) -> bool {
        self.negative == 0 && self.zero == 0
    }
}

/// Flops of a factorization below which faer's sequential one is used: the tree schedule's
/// scattered updates cost more than two threads gain (Miura-ori fold Hessians: 0.17 GFlop
/// 0.014 s tree-parallel against 0.010 s; 0.30 GFlop 0.013 s against 0.019 s).
const TREE_MIN_FLOPS: f64 = 2.5e8;

/// The symbolic part of a factorization: faer's analysis (ordering and supernodes) and the
/// tree-parallel schedule.
struct Analysis {
    symbolic: SymbolicCholesky<usize>,
    tree: Option<TreeLdlt>,
}

/// Analyses of the default options, shared by every factorization of the same pattern.
static ANALYSES: AnalysisCache<Analysis> = AnalysisCache::new();

/// A sparse LDL^T factorization that keeps its symbolic part across numeric refactorizations.
pub struct SparseLdlt {
    pattern: SymmetricPattern,
    analysis: Arc<Analysis>,
    l_values: Vec<f64>,
    buffer: MemBuffer,
    factored: bool,
    /// Parallelism of the numeric factorization and the solves.
    par: Par,
    /// Factor and solve with the tree-parallel schedule where the analysis has one (else
    /// faer's own sequential factorization and solve).
    tree_parallel: bool,
    /// The tree solve's right-hand sides, permuted and interleaved (kept between solves).
    interleaved: Vec<f64>,
    /// Relative pivot threshold: |d_i| <= threshold * max|A_ii| counts as a zero pivot.
    pub zero_pivot_threshold: f64,
}

impl Analysis {
    fn new(
        pattern: &SymmetricPattern,
        ordering: OrderingMethod,
        threshold: SupernodalThreshold,
    ) -> Result<Self, SolveError> {
        let nd = match ordering {
            OrderingMethod::Amd => false,
            OrderingMethod::NestedDissection => true,
            OrderingMethod::Auto => pattern.dim() >= NESTED_DISSECTION_MIN_DIM,
        };
        let perm = if nd {
            Some(nested_dissection(pattern)?)
        } else {
            None
        };
        Self::ordered(pattern, perm.as_ref(), threshold)
    }

    /// The analysis with this fill-reducing order (postordered here), or faer's approximate
    /// minimum degree without one.
    fn ordered(
        pattern: &SymmetricPattern,
        perm: Option<&Permutation>,
        threshold: SupernodalThreshold,
    ) -> Result<Self, SolveError> {
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        };
        let perm = perm.map(|p| postordered(pattern, p));
        let order = match &perm {
            Some(p) => SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(
                &p.forward,
                &p.inverse,
                pattern.dim(),
            )),
            None => SymmetricOrdering::Amd,
        };
        let symbolic = factorize_symbolic_cholesky(pattern.symbolic(), Side::Lower, order, params)
            .map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
        let tree = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sym) => {
                let (col_ptr, row_idx) = pattern.raw();
                let inverse = symbolic.perm().map(|p| p.arrays().1);
                TreeLdlt::new(sym, col_ptr, row_idx, inverse)
                    .filter(|t| t.flops() >= TREE_MIN_FLOPS)
            }
            SymbolicCholeskyRaw::Simplicial(_) => None,
        };
        Ok(Self { symbolic, tree })
    }
}

/// [`SparseLdlt::sparser_for`] tries the non-zero part when it has at most this share of
/// the pattern's entries (a folded state's Hessian has almost none exactly zero).
pub const SPARSER_MAX_ENTRIES: f64 = 0.9;

/// [`SparseLdlt::sparser_of`] takes the non-zero part, when no analysis of the full pattern is
/// at hand to compare its factor with, if it has at most this share of the pattern's entries:
/// a flat, stress-free cell's Hessian keeps 28-34 % (paper and mid-edge operators), and its
/// non-zero part's factor had 3.8x fewer non-zeros than the full pattern's at 21k vertices.
pub const SPARSER_UNCOMPARED_MAX_ENTRIES: f64 = 0.5;

/// Analyses of the non-zero parts [`SparseLdlt::sparser_for`] made (kept apart from
/// [`ANALYSES`], whose patterns every fold step and homogenization reuses).
static SPARSER_ANALYSES: AnalysisCache<Analysis> = AnalysisCache::new();

/// A factorization of the non-zero part of a matrix ([`SparseLdlt::sparser_for`]) and the map
/// from its value slots to the full pattern's.
pub struct SparserLdlt {
    /// The factorization, on the non-zero part's pattern (same unknowns).
    pub ldlt: SparseLdlt,
    /// For each slot of `ldlt.pattern()`, the slot of the full pattern it comes from.
    pub from: Vec<usize>,
}

impl SparserLdlt {
    /// The values of a matrix on the full pattern, restricted to this one's slots.
    pub fn gather(&self, values: &[f64]) -> Vec<f64> {
        self.from.iter().map(|&k| values[k]).collect()
    }
}

impl SparseLdlt {
    /// Symbolic analysis of a pattern with the default ordering
    /// ([`OrderingMethod::Auto`]); done once per pattern: the last few analyses are kept and
    /// shared (see [`super::analysis_cache`]).
    pub fn new(pattern: SymmetricPattern) -> Result<Self, SolveError> {
        let analysis = ANALYSES.get_or_try_insert(&pattern, || {
            Analysis::new(&pattern, OrderingMethod::Auto, SupernodalThreshold::AUTO)
        })?;
        Ok(Self::from_analysis(pattern, analysis))
    }

    /// As [`SparseLdlt::new`], with this fill-reducing order where the pattern's analysis is
    /// not kept already (`perm.forward[k]`: the unknown eliminated k-th; postordered here).
    pub fn with_permutation(
        pattern: SymmetricPattern,
        perm: &Permutation,
    ) -> Result<Self, SolveError> {
        let analysis = ANALYSES.get_or_try_insert(&pattern, || {
            Analysis::ordered(&pattern, Some(perm), SupernodalThreshold::AUTO)
        })?;
        Ok(Self::from_analysis(pattern, analysis))
    }

    /// Whether an analysis of `pattern` is kept ([`SparseLdlt::new`] then needs no ordering).
    pub fn is_analysed(pattern: &SymmetricPattern) -> bool {
        ANALYSES.get(pattern).is_some()
    }

    /// As [`SparseLdlt::new`], with faer's simplicial/supernodal selection threshold.
    pub fn with_threshold(
        pattern: SymmetricPattern,
        threshold: SupernodalThreshold,
    ) -> Result<Self, SolveError> {
        Self::with_options(pattern, OrderingMethod::Auto, threshold)
    }

    /// Symbolic analysis with a chosen fill-reducing ordering and faer's simplicial/supernodal
    /// selection threshold (not shared).
    pub fn with_options(
        pattern: SymmetricPattern,
        ordering: OrderingMethod,
        threshold: SupernodalThreshold,
    ) -> Result<Self, SolveError> {
        let analysis = Arc::new(Analysis::new(&pattern, ordering, threshold)?);
        Ok(Self::from_analysis(pattern, analysis))
    }

    fn from_analysis(pattern: SymmetricPattern, analysis: Arc<Analysis>) -> Self {
        let par = Par::Seq;
        let req = Self::scratch(&analysis.symbolic, par);
        let l_values = vec![0.0; analysis.symbolic.len_val()];
        Self {
            pattern,
            analysis,
            l_values,
            buffer: MemBuffer::new(req),
            factored: false,
            par,
            tree_parallel: rayon::current_num_threads() > 1,
            interleaved: Vec::new(),
            zero_pivot_threshold: 1e-13,
        }
    }

    /// The pattern this factorization was built for.
    pub fn pattern(&self) -> &SymmetricPattern {
        &self.pattern
    }

    fn scratch(symbolic: &SymbolicCholesky<usize>, par: Par) -> StackReq {
        StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(6, par),
        ])
    }

    /// Sets the parallelism of the numeric factorizations and solves (`Par::Seq` by default:
    /// on this project's 2-core machines `Par::rayon(2)` was measured no faster, see the fold
    /// bench).
    pub fn set_parallelism(&mut self, par: Par) {
        self.par = par;
        let req = Self::scratch(&self.analysis.symbolic, par);
        if req.size_bytes() > self.buffer.len() {
            self.buffer = MemBuffer::new(req);
        }
    }

    /// Whether to factor and solve with the tree-parallel schedule where there is one
    /// (default: when rayon has more than one thread); `false` uses faer's sequential
    /// factorization and solve.
    pub fn set_tree_parallel(&mut self, on: bool) {
        self.tree_parallel = on;
    }

    /// True when the factorization runs the tree-parallel schedule.
    pub fn is_tree_parallel(&self) -> bool {
        self.analysis.tree.is_some() && self.tree_parallel
    }

    /// True when the last numeric factorization succeeded (solves may use it).
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// Flops of one numeric factorization (the tree-parallel schedule's count: sum over
    /// supernodes of their dense LDL^T, triangular solve and descendant updates), when the
    /// factorization runs that schedule (a supernodal, postordered factor of at least 0.25
    /// GFlop).
    pub fn factor_flops(&self) -> Option<f64> {
        self.analysis.tree.as_ref().map(TreeLdlt::flops)
    }

    /// Number of non-zeros of the factor L.
    pub fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }

    /// Numeric LDL^T of the matrix with lower-triangle `values` (in pattern order); returns the
    /// inertia. No pivoting: an indefinite matrix factors when its leading minors are
    /// non-singular, and the inertia is then exact; a zero pivot is reported as an error.
    pub fn factorize(&mut self, values: &[f64]) -> Result<Inertia, SolveError> {
        self.factored = false;
        if values.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite);
        }
        if let Some(tree) = self.analysis.tree.as_ref().filter(|_| self.tree_parallel) {
            tree.factorize(values, &mut self.l_values)
                .map_err(|f| SolveError::ZeroPivot(format!("column {}", f.column)))?;
        } else {
            let a = SparseColMatRef::new(self.pattern.symbolic(), values);
            let stack = MemStack::new(&mut self.buffer);
            self.analysis
                .symbolic
                .factorize_numeric_ldlt(
                    &mut self.l_values,
                    a,
                    Side::Lower,
                    LdltRegularization::default(),
                    self.par,
                    stack,
                    Default::default(),
                )
                .map_err(|e| SolveError::ZeroPivot(format!("{e:?}")))?;
        }
        let scale = self
            .pattern
            .diagonal(values)
            .iter()
            .fold(0.0f64, |m, d| m.max(d.abs()));
        let inertia = self.inertia(scale * self.zero_pivot_threshold);
        self.factored = true;
        Ok(inertia)
    }

    fn inertia(&self, tol: f64) -> Inertia {
        let mut inertia = Inertia::default();
        let mut count = |d: f64| {
            if !d.is_finite() || d.abs() <= tol {
                inertia.zero += 1
            } else if d > 0.0 {
                inertia.positive += 1
            } else {
                inertia.negative += 1
            }
        };
        match self.analysis.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(sym) => {
                // The simplicial factor stores each column's diagonal entry (D_jj) first.
                let col_ptr = sym.col_ptr();
                for j in 0..sym.nrows() {
                    count(self.l_values[col_ptr[j]]);
                }
            }
            SymbolicCholeskyRaw::Supernodal(sym) => {
                let l = SupernodalLdltRef::new(sym, &self.l_values);
                for s in 0..sym.n_supernodes() {
                    let block = l.supernode(s).val();
                    for j in 0..block.ncols() {
                        count(block[(j, j)]);
                    }
                }
            }
        }
        inertia
    }

    /// A factorization of the non-zero part of `values` (a matrix on this pattern, see
    /// [`SymmetricPattern::nonzero_part`]) when that part has at most [`SPARSER_MAX_ENTRIES`]
    /// of the pattern's entries and its factor fewer non-zeros than this one's; `None`
    /// otherwise. Its analysis is kept for the next matrix with the same non-zero part.
    ///
    /// This is where a pattern built for every state meets a state with exact zeros: a flat,
    /// stress-free shell's in-plane and out-of-plane unknowns do not couple at all (the
    /// membrane's Hessian in the normal displacements is its stress, zero; the hinges' and
    /// mid-edge terms' gradients have no in-plane part while the sheet is flat), so its
    /// Hessian is two independent blocks, and the in-plane block has only the membrane's
    /// one-ring couplings. The 21,410-vertex uniform Miura-ori's flat free-crease Hessian
    /// keeps 28 % of its pattern, and factors with 6.3M instead of 28.7M non-zeros and 1.2
    /// instead of 21.7 GFlop.
    ///
    /// The non-zero part is ordered by approximate minimum degree: on that Hessian it gave
    /// 7.6M non-zeros and 2.1 GFlop with a 0.17 s analysis, where nested dissection of it gave
    /// 6.3M and 1.2 GFlop but took 0.6-1.3 s; on the flat cell's homogenization Hessian AMD
    /// gave 8.5M and the full pattern's own elimination order 10.5M (its separators are cut
    /// for the bending stencil's wider couplings). The values
    /// are the same matrix, so solutions agree with the full pattern's to rounding.
    pub fn sparser_for(&self, values: &[f64]) -> Result<Option<SparserLdlt>, SolveError> {
        let Some(mut ldlt) = Self::nonzero_part_ldlt(
            &self.pattern,
            values,
            SPARSER_MAX_ENTRIES,
            Some(&self.analysis),
        )?
        else {
            return Ok(None);
        };
        ldlt.ldlt.set_parallelism(self.par);
        ldlt.ldlt.tree_parallel = self.tree_parallel;
        ldlt.ldlt.zero_pivot_threshold = self.zero_pivot_threshold;
        Ok(Some(ldlt))
    }

    /// [`SparseLdlt::sparser_for`] before any factorization of `pattern` is built: the
    /// non-zero part's factor is compared with the full pattern's when a kept analysis of it
    /// is at hand (see [`super::analysis_cache`]), and otherwise taken when it has at most
    /// [`SPARSER_UNCOMPARED_MAX_ENTRIES`] of the pattern's entries (default settings of
    /// [`SparseLdlt::new`]). A flat cell's homogenization, which factors only that part, so
    /// skips the full pattern's analysis (nested dissection and faer's symbolic factorization):
    /// on the flat uniform 24,062-vertex Miura (mid-edge) its symbolic and relaxation stages
    /// took 3.36 s before and 1.47 s after.
    pub fn sparser_of(
        pattern: &SymmetricPattern,
        values: &[f64],
    ) -> Result<Option<SparserLdlt>, SolveError> {
        match ANALYSES.get(pattern) {
            Some(full) => {
                Self::nonzero_part_ldlt(pattern, values, SPARSER_MAX_ENTRIES, Some(&full))
            }
            None => Self::nonzero_part_ldlt(pattern, values, SPARSER_UNCOMPARED_MAX_ENTRIES, None),
        }
    }

    /// The factorization of the non-zero part of `values` when that part has at most
    /// `max_entries` of `pattern`'s entries and its factor fewer non-zeros than `full`'s.
    fn nonzero_part_ldlt(
        pattern: &SymmetricPattern,
        values: &[f64],
        max_entries: f64,
        full: Option<&Analysis>,
    ) -> Result<Option<SparserLdlt>, SolveError> {
        if values.len() != pattern.nnz() {
            return Err(SolveError::Symbolic(format!(
                "{} values for a pattern with {} entries",
                values.len(),
                pattern.nnz()
            )));
        }
        // Counted first: a folded state's Hessian is rejected without building its pattern.
        let (col_ptr, row_idx) = pattern.raw();
        let kept = (0..pattern.dim())
            .flat_map(|c| (col_ptr[c]..col_ptr[c + 1]).map(move |k| (k, c)))
            .filter(|&(k, c)| values[k] != 0.0 || row_idx[k] == c)
            .count();
        if kept as f64 > max_entries * pattern.nnz() as f64 {
            return Ok(None);
        }
        let (part, from) = pattern.nonzero_part(values);
        let analysis = SPARSER_ANALYSES.get_or_try_insert(&part, || {
            Analysis::new(&part, OrderingMethod::Amd, SupernodalThreshold::AUTO)
        })?;
        if full.is_some_and(|f| analysis.symbolic.len_val() >= f.symbolic.len_val()) {
            return Ok(None);
        }
        Ok(Some(SparserLdlt {
            ldlt: Self::from_analysis(part, analysis),
            from,
        }))
    }

    /// Solves A X = B in place for the last factored A; `rhs` holds the columns of B
    /// (at most 6 at once without reallocation).
    pub fn solve_in_place(&mut self, rhs: MatMut<'_, f64>) -> Result<(), SolveError> {
        if !self.factored {
            return Err(SolveError::NotFactored);
        }
        if let Some(tree) = self.analysis.tree.as_ref().filter(|_| self.tree_parallel) {
            solve_with_tree(
                tree,
                self.analysis.symbolic.perm().map(|p| p.arrays().0),
                &self.l_values,
                &mut self.interleaved,
                rhs,
            );
            return Ok(());
        }
        let need = self
            .analysis
            .symbolic
            .solve_in_place_scratch::<f64>(rhs.ncols(), self.par);
        if need.size_bytes() > self.buffer.len() {
            self.buffer = MemBuffer::new(need);
        }
        let stack = MemStack::new(&mut self.buffer);
        LdltRef::new(&self.analysis.symbolic, &self.l_values).solve_in_place_with_conj(
            Conj::No,
            rhs,
            self.par,
            stack,
        );
        Ok(())
    }

    /// Solves A x = b for one right-hand side, in place.
    pub fn solve_vec(&mut self, b: &mut [f64]) -> Result<(), SolveError> {
        let n = b.len();
        self.solve_in_place(MatMut::from_column_major_slice_mut(b, n, 1))
    }
}

/// `rhs <- A^-1 rhs` with a tree-parallel factor `l` of A (`forward[p]`: the unknown at
/// position p of the factor's order), in groups of at most
/// [`MAX_SWEEP_COLUMNS`] columns, each permuted into `buffer` with its columns interleaved.
fn solve_with_tree(
    tree: &TreeLdlt,
    forward: Option<&[usize]>,
    l: &[f64],
    buffer: &mut Vec<f64>,
    mut rhs: MatMut<'_, f64>,
) {
    let n = rhs.nrows();
    let at = |p: usize| forward.map_or(p, |f| f[p]);
    let mut c0 = 0;
    while c0 < rhs.ncols() {
        let k = (rhs.ncols() - c0).min(MAX_SWEEP_COLUMNS);
        buffer.clear();
        buffer.resize(n * k, 0.0);
        for c in 0..k {
            let col = rhs.rb().col(c0 + c);
            for p in 0..n {
                buffer[p * k + c] = col[at(p)];
            }
        }
        tree.solve_interleaved(l, buffer, k);
        for c in 0..k {
            let mut col = rhs.rb_mut().col_mut(c0 + c);
            for p in 0..n {
                col[at(p)] = buffer[p * k + c];
            }
        }
        c0 += k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pattern of `entries` (lower triangle, repeats allowed) and its values, repeated
    /// entries summed.
    fn assembled(n: usize, entries: &[(u32, u32)], vals: &[f64]) -> (SymmetricPattern, Vec<f64>) {
        let (p, slots) = SymmetricPattern::from_entries(n, entries);
        let mut values = vec![0.0; p.nnz()];
        for (k, v) in slots.iter().zip(vals) {
            values[*k as usize] += v;
        }
        (p, values)
    }

    /// Tridiagonal test matrix with the given diagonal and off-diagonal `off`.
    fn tridiagonal(diag: &[f64], off: f64) -> (SymmetricPattern, Vec<f64>) {
        let n = diag.len();
        let mut entries = vec![];
        let mut vals = vec![];
        for i in 0..n {
            entries.push((i as u32, i as u32));
            vals.push(diag[i]);
            if i + 1 < n {
                entries.push((i as u32 + 1, i as u32));
                vals.push(off);
            }
        }
        assembled(n, &entries, &vals)
    }

    #[test]
    fn solves_and_reports_inertia_of_indefinite_matrix() {
        let diag = [4.0, -3.0, 5.0, 6.0, -7.0, 8.0];
        let (p, values) = tridiagonal(&diag, 1.0);
        let mut ldlt = SparseLdlt::new(p.clone()).unwrap();
        let inertia = ldlt.factorize(&values).unwrap();
        // Eigenvalue signs of this diagonally dominant matrix follow its diagonal.
        assert_eq!(
            inertia,
            Inertia {
                positive: 4,
                negative: 2,
                zero: 0
            }
        );
        let x: Vec<f64> = (0..6).map(|i| 1.0 + i as f64).collect();
        let mut b = vec![0.0; 6];
        p.mul_vec(&values, &x, &mut b);
        ldlt.solve_vec(&mut b).unwrap();
        for (bi, xi) in b.iter().zip(&x) {
            assert!((bi - xi).abs() < 1e-12, "{bi} vs {xi}");
        }
    }

    /// The gather lists are the inverse of the entries' slots, each slot's entries in
    /// increasing order (so sums over them add in entry order, as before), on entries in
    /// both triangles with repeats and an empty column.
    #[test]
    fn the_gather_lists_invert_the_entry_slots() {
        let n = 40;
        let mut entries = Vec::new();
        let mut s = 12345u64;
        for _ in 0..600 {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            let (r, c) = ((s >> 33) as u32 % n, (s >> 17) as u32 % n);
            if r != 7 && c != 7 {
                entries.push((r, c));
            }
        }
        let (p, slots) = SymmetricPattern::from_entries(n as usize, &entries);
        let (q, ptr, idx) = SymmetricPattern::from_entries_gathered(n as usize, &entries);
        assert_eq!(p, q);
        assert_eq!(ptr.len(), p.nnz() + 1);
        let mut expected = vec![Vec::new(); p.nnz()];
        for (k, &slot) in slots.iter().enumerate() {
            expected[slot as usize].push(k as u32);
        }
        for (slot, want) in expected.iter().enumerate() {
            assert_eq!(
                &idx[ptr[slot]..ptr[slot + 1]],
                want.as_slice(),
                "slot {slot}"
            );
        }
    }

    #[test]
    fn a_product_of_several_columns_is_the_columns_products_with_their_term_sizes() {
        // A scattered 40 x 40 pattern (more columns than chunks, some columns empty below the
        // diagonal) with signed values, against mul_vec column by column and against the
        // dense |A| |x| computed here.
        let n = 40u32;
        let mut entries = vec![];
        let mut vals = vec![];
        for c in 0..n {
            entries.push((c, c));
            vals.push(3.0 + c as f64);
            for r in (c + 1..n).filter(|r| (r * 7 + c * 3) % 5 == 0) {
                entries.push((r, c));
                vals.push(if (r + c) % 2 == 0 { 0.5 } else { -1.25 });
            }
        }
        let (p, values) = assembled(n as usize, &entries, &vals);
        let x: Vec<[f64; 3]> = (0..n)
            .map(|i| [1.0 + i as f64, (i as f64).sin(), -0.5 * i as f64])
            .collect();
        let (y, sizes) = p.mul_rows(&values, &x, true);
        let mut dense = vec![vec![0.0; n as usize]; n as usize];
        let (col_ptr, row_idx) = p.raw();
        for c in 0..n as usize {
            for k in col_ptr[c]..col_ptr[c + 1] {
                dense[row_idx[k]][c] = values[k];
                dense[c][row_idx[k]] = values[k];
            }
        }
        for j in 0..3 {
            let col: Vec<f64> = x.iter().map(|r| r[j]).collect();
            let mut expected = vec![0.0; n as usize];
            p.mul_vec(&values, &col, &mut expected);
            for i in 0..n as usize {
                // The same terms, summed in another order: a few ulps of the term sizes.
                let size: f64 = (0..n as usize).map(|c| (dense[i][c] * col[c]).abs()).sum();
                assert!(
                    (y[i][j] - expected[i]).abs() <= 1e-14 * size,
                    "row {i} col {j}"
                );
                assert!((sizes[i][j] - size).abs() <= 1e-14 * size, "size {i} {j}");
            }
        }
        let (_, none) = p.mul_rows(&values, &x, false);
        assert!(none.is_empty());
    }

    /// Every slot, diagonal ones included (a column's first entry), is found where a scan of
    /// the column finds it, and absent entries (a missing diagonal among them) are `None`.
    #[test]
    fn slots_are_where_a_scan_finds_them() {
        let entries = [
            (0, 0),
            (2, 0),
            (3, 1),
            (2, 2),
            (3, 2),
            (4, 4),
            (4, 3),
            (1, 4),
        ];
        let (p, _) = SymmetricPattern::from_entries(5, &entries);
        let (col_ptr, row_idx) = p.raw();
        for r in 0..5 {
            for c in 0..5 {
                let (row, col) = if r >= c { (r, c) } else { (c, r) };
                let scanned = (col_ptr[col]..col_ptr[col + 1]).find(|&k| row_idx[k] == row);
                assert_eq!(p.slot(r, c), scanned, "({r}, {c})");
            }
        }
        assert_eq!(p.slot(1, 1), None, "column 1 has no diagonal");
        assert_eq!(p.slot(3, 3), None, "column 3 has no diagonal");
    }

    #[test]
    fn duplicate_entries_accumulate_in_one_slot() {
        let (p, slots) =
            SymmetricPattern::from_entries(2, &[(0, 0), (1, 0), (0, 1), (1, 1), (0, 0)]);
        assert_eq!(p.nnz(), 3);
        assert_eq!(slots[1], slots[2]);
        assert_eq!(slots[0], slots[4]);
    }

    #[test]
    fn singular_matrix_is_not_positive_definite() {
        // The 1D periodic Laplacian is singular (constants are in its null space).
        let n = 8;
        let mut entries = vec![];
        let mut vals = vec![];
        for i in 0..n {
            let j = (i + 1) % n;
            for (r, c, v) in [(i, i, 1.0), (j, j, 1.0), (i, j, -1.0)] {
                entries.push((r as u32, c as u32));
                vals.push(v);
            }
        }
        let (p, values) = assembled(n, &entries, &vals);
        let mut ldlt = SparseLdlt::new(p).unwrap();
        match ldlt.factorize(&values) {
            Ok(inertia) => assert!(!inertia.is_positive_definite(), "{inertia:?}"),
            Err(SolveError::ZeroPivot(_)) => {}
            Err(e) => panic!("unexpected error {e}"),
        }
    }

    #[test]
    fn inertia_of_shifted_grid_laplacian_matches_its_spectrum() {
        // 2D Dirichlet Laplacian on an m x m grid minus sigma I: large enough for faer to use
        // its supernodal factorization. Eigenvalues 4 - 2cos(pi i/(m+1)) - 2cos(pi j/(m+1)).
        let m = 40;
        let sigma = 1.234;
        let idx = |i: usize, j: usize| (i + m * j) as u32;
        let mut entries = vec![];
        let mut vals = vec![];
        for j in 0..m {
            for i in 0..m {
                entries.push((idx(i, j), idx(i, j)));
                vals.push(4.0 - sigma);
                if i + 1 < m {
                    entries.push((idx(i + 1, j), idx(i, j)));
                    vals.push(-1.0);
                }
                if j + 1 < m {
                    entries.push((idx(i, j + 1), idx(i, j)));
                    vals.push(-1.0);
                }
            }
        }
        let (p, values) = assembled(m * m, &entries, &vals);
        let mut expected_negative = 0;
        let h = std::f64::consts::PI / (m as f64 + 1.0);
        for i in 1..=m {
            for j in 1..=m {
                if 4.0 - 2.0 * (h * i as f64).cos() - 2.0 * (h * j as f64).cos() < sigma {
                    expected_negative += 1;
                }
            }
        }
        let mut ldlt =
            SparseLdlt::with_threshold(p.clone(), SupernodalThreshold::FORCE_SUPERNODAL).unwrap();
        assert!(matches!(
            ldlt.analysis.symbolic.raw(),
            SymbolicCholeskyRaw::Supernodal(_)
        ));
        let inertia = ldlt.factorize(&values).unwrap();
        assert_eq!(inertia.negative, expected_negative);
        assert_eq!(inertia.positive, m * m - expected_negative);
        let x: Vec<f64> = (0..m * m).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; m * m];
        p.mul_vec(&values, &x, &mut b);
        ldlt.solve_vec(&mut b).unwrap();
        let err = b
            .iter()
            .zip(&x)
            .fold(0.0f64, |e, (a, b)| e.max((a - b).abs()));
        assert!(err < 1e-9, "solve error {err}");
    }

    /// A 12 x 12 grid of nodes with three unknowns each, every unknown of a node coupled in
    /// the pattern to every unknown of its grid neighbours (a shell's vertex blocks). The
    /// values couple unknowns 0 and 1 of the nodes among themselves and unknown 2 among
    /// themselves, and unknown 2 to the others by `cross` (zero: two independent blocks, as
    /// a flat shell's in-plane and normal unknowns). Strictly diagonally dominant, with every
    /// fifth diagonal negative, so it factors without pivoting and is indefinite.
    fn blocked_grid(cross: f64) -> (SymmetricPattern, Vec<f64>, usize) {
        let p = super::super::ordering::tests::block_grid(12, 3);
        let (col_ptr, row_idx) = p.raw();
        let mut values = vec![0.0; p.nnz()];
        let mut negative = 0;
        for c in 0..p.dim() {
            for k in col_ptr[c]..col_ptr[c + 1] {
                let r = row_idx[k];
                // Unknown r % 3 of node r / 3.
                values[k] = if r == c {
                    let neg = r % 5 == 0;
                    negative += neg as usize;
                    if neg { -10.0 } else { 10.0 }
                } else if (r % 3 == 2) != (c % 3 == 2) {
                    cross
                } else {
                    0.3 + 0.01 * ((r * 7 + c * 3) % 11) as f64
                };
            }
        }
        (p, values, negative)
    }

    #[test]
    fn a_matrix_of_independent_blocks_factors_on_its_nonzero_part() {
        let (p, values, negative) = blocked_grid(0.0);
        let n = p.dim();
        let mut full = SparseLdlt::new(p.clone()).unwrap();
        let full_inertia = full.factorize(&values).unwrap();
        let mut sparser = full
            .sparser_for(&values)
            .unwrap()
            .expect("independent blocks factor with less fill");
        let part = sparser.gather(&values);
        // 5 of each off-diagonal node block's 9 entries are left.
        assert!(sparser.ldlt.pattern().nnz() < (0.6 * p.nnz() as f64) as usize);
        assert!(
            sparser.ldlt.factor_nnz() < full.factor_nnz(),
            "{} against {}",
            sparser.ldlt.factor_nnz(),
            full.factor_nnz()
        );
        let inertia = sparser.ldlt.factorize(&part).unwrap();
        assert_eq!(inertia, full_inertia);
        assert_eq!(inertia.negative, negative);
        // Both solve A x = b for the same A: agreement to rounding (the matrix is well
        // conditioned, diagonally dominant by a factor of two).
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; n];
        p.mul_vec(&values, &x, &mut b);
        let (mut from_full, mut from_part) = (b.clone(), b);
        full.solve_vec(&mut from_full).unwrap();
        sparser.ldlt.solve_vec(&mut from_part).unwrap();
        for (name, y) in [("full", &from_full), ("non-zero part", &from_part)] {
            let err = y
                .iter()
                .zip(&x)
                .fold(0.0f64, |e, (a, b)| e.max((a - b).abs()));
            assert!(err < 1e-12, "{name}: solve error {err:e}");
        }
    }

    /// Two independent chains interleaved (unknowns 2k and 2k + 1) on a band pattern of
    /// half-width 5: only offsets 0 and 2 hold values (a third of the entries) unless `cross`
    /// couples the chains at the odd offsets (five sixths).
    fn interleaved_chains(n: usize, cross: f64) -> (SymmetricPattern, Vec<f64>) {
        let mut entries = vec![];
        let mut vals = vec![];
        for i in 0..n {
            for d in 0..=5.min(n - 1 - i) {
                entries.push(((i + d) as u32, i as u32));
                vals.push(match d {
                    0 => 4.0,
                    2 => -1.0,
                    1 | 3 | 5 => cross,
                    _ => 0.0,
                });
            }
        }
        assembled(n, &entries, &vals)
    }

    #[test]
    fn the_nonzero_part_factors_before_the_full_pattern_is_analysed() {
        // 37 unknowns: a pattern no other test analyses, so the first call finds no kept
        // analysis of it and decides by the share of entries alone (a third of them here).
        let (p, values) = interleaved_chains(37, 0.0);
        let n = p.dim();
        let mut first = SparseLdlt::sparser_of(&p, &values)
            .unwrap()
            .expect("a third of the entries: the non-zero part");
        assert!(first.ldlt.pattern().nnz() < p.nnz() / 2);
        let inertia = first.ldlt.factorize(&first.gather(&values)).unwrap();
        assert!(inertia.is_positive_definite());
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.61).cos()).collect();
        let mut b = vec![0.0; n];
        p.mul_vec(&values, &x, &mut b);
        first.ldlt.solve_vec(&mut b).unwrap();
        let err = b
            .iter()
            .zip(&x)
            .fold(0.0f64, |e, (a, b)| e.max((a - b).abs()));
        assert!(err < 1e-13, "solve error {err:e}");
        // Once the full pattern is analysed, the choice compares the two factors.
        let full = SparseLdlt::new(p.clone()).unwrap();
        let second = SparseLdlt::sparser_of(&p, &values)
            .unwrap()
            .expect("less fill");
        assert!(second.ldlt.factor_nnz() < full.factor_nnz());
        // Coupled chains (another size, so again no kept analysis) keep most entries: the full
        // pattern.
        let (q, coupled) = interleaved_chains(39, -0.1);
        assert!(SparseLdlt::sparser_of(&q, &coupled).unwrap().is_none());
    }

    #[test]
    fn a_coupled_matrix_keeps_the_full_factorization() {
        let (p, values, _) = blocked_grid(0.05);
        let full = SparseLdlt::new(p.clone()).unwrap();
        assert!(full.sparser_for(&values).unwrap().is_none());
        // Values that do not fit the pattern are an error, not a guess.
        assert!(full.sparser_for(&values[1..]).is_err());
    }
}
