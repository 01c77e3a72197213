//! A Hessian's sparsity pattern and gather lists built from its cliques: the sets of unknowns
//! each element (or constraint, or diagonal) couples all to each other, instead of from every
//! (row, column) entry those cliques write.
//!
//! A finite-element Hessian is a sum of element blocks: element q with unique unknowns
//! `d[0..k]` writes the `k (k + 1) / 2` entries `(d[a], d[b])`, `b <= a` (its triplets, row-major
//! over the lower triangle), and entry `(r, c)` of the matrix sums the triplets that land on it.
//! The entry list is far longer than the pattern (21,410-vertex Miura-ori, mid-edge: 11.7M
//! triplets on 3.6M entries), so [`SymmetricPattern::from_entries_gathered`], which buckets
//! every triplet by column before de-duplicating, spends its time moving triplets through
//! memory. Here each column `c` is built from the cliques that hold `c` (each unknown's
//! incidences, found once): their unknowns `r >= c` are the column's rows, and each gives the
//! triplet number directly. Columns are independent, so they are built in parallel, in a fixed
//! split whose result does not depend on it.

use rayon::prelude::*;

use super::SymmetricPattern;
use super::ordering::group_by_key;

/// Cliques of unknowns in triplet order: clique q's triplets are its local pairs `(a, b)`,
/// `b <= a`, row-major (`a (a + 1) / 2 + b` from its first), numbered on from the previous
/// clique's.
#[derive(Clone, Debug)]
pub struct CliqueList {
    /// Clique q's unknowns are `dofs[start[q]..start[q + 1]]`.
    start: Vec<usize>,
    dofs: Vec<u32>,
}

impl Default for CliqueList {
    fn default() -> Self {
        Self::new()
    }
}

impl CliqueList {
    /// No cliques.
    pub fn new() -> Self {
        Self {
            start: vec![0],
            dofs: Vec::new(),
        }
    }

    /// Appends a clique (its unknowns in local order; an unknown may repeat).
    pub fn push(&mut self, dofs: impl IntoIterator<Item = u32>) {
        self.dofs.extend(dofs);
        self.start.push(self.dofs.len());
    }

    /// Appends one clique per unknown `0..n`: the diagonal entries.
    pub fn push_diagonal(&mut self, n: usize) {
        for d in 0..n as u32 {
            self.push([d]);
        }
    }

    /// Number of cliques.
    pub fn len(&self) -> usize {
        self.start.len() - 1
    }

    /// True when there are no cliques.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The unknowns of clique q.
    pub fn clique(&self, q: usize) -> &[u32] {
        &self.dofs[self.start[q]..self.start[q + 1]]
    }

    /// Number of triplets of all cliques.
    pub fn triplets(&self) -> usize {
        self.start
            .windows(2)
            .map(|w| (w[1] - w[0]) * (w[1] - w[0] + 1) / 2)
            .sum()
    }

    /// The (row, column) entries of all triplets, in triplet order.
    pub fn entries(&self) -> Vec<(u32, u32)> {
        let mut out = Vec::with_capacity(self.triplets());
        for q in 0..self.len() {
            let d = self.clique(q);
            for a in 0..d.len() {
                for b in 0..=a {
                    out.push((d[a], d[b]));
                }
            }
        }
        out
    }
}

/// Columns built per parallel task, at least (a column takes about a microsecond); its range
/// of slots is then one task of each gather ([`GatherRange`]).
const MIN_COLUMNS_PER_TASK: usize = 256;

/// The gather lists of a range of consecutive slots (one range of columns'): slot
/// `first_slot + s` sums triplets `triplets[start[s]..start[s + 1]]`, in increasing order.
/// Kept by range, as built in parallel, and gathered range by range: the lists are the
/// largest array of the build (one index per triplet), and a fresh copy of them into one
/// array costs more than the build of a range (first touch of new memory).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GatherRange {
    /// The range's first slot.
    pub first_slot: usize,
    /// Offsets of each slot's list in `triplets` (one more than the slots).
    pub start: Vec<u32>,
    /// The triplets, slot by slot.
    pub triplets: Vec<u32>,
}

impl GatherRange {
    /// Number of slots of the range.
    pub fn slots(&self) -> usize {
        self.start.len() - 1
    }

    /// The triplets slot `first_slot + s` sums.
    pub fn list(&self, s: usize) -> &[u32] {
        &self.triplets[self.start[s] as usize..self.start[s + 1] as usize]
    }
}

/// One range of columns' share of the pattern and its gather lists.
struct ColumnRange {
    /// Distinct rows of each column.
    rows_per_column: Vec<usize>,
    rows: Vec<usize>,
    gather: GatherRange,
}

impl SymmetricPattern {
    /// The pattern of the triplets of `cliques` over `n` unknowns (row >= column), with the
    /// gather lists of [`Self::from_entries_gathered`] on [`CliqueList::entries`] in ranges
    /// of slots, in slot order (module docs).
    ///
    /// # Panics
    /// If an unknown is `n` or more, or there are `u32::MAX` triplets or more.
    pub fn from_cliques_gathered(n: usize, cliques: &CliqueList) -> (Self, Vec<GatherRange>) {
        let count = cliques.len();
        let mut first = Vec::with_capacity(count);
        let mut next = 0usize;
        for q in 0..count {
            first.push(next);
            let k = cliques.start[q + 1] - cliques.start[q];
            next += k * (k + 1) / 2;
        }
        assert!(next < u32::MAX as usize, "{next} triplets overflow u32");
        assert!(
            cliques.dofs.iter().all(|&d| (d as usize) < n),
            "a clique holds an unknown beyond {n}"
        );
        // Each unknown's incidences (clique, local position), in clique order.
        let (at_ptr, at) = group_by_key(
            n,
            (0..count).flat_map(|q| {
                cliques
                    .clique(q)
                    .iter()
                    .zip(0..)
                    .map(move |(&d, i)| (d as usize, (q as u32, i)))
            }),
        );
        let tasks = n
            .div_ceil(MIN_COLUMNS_PER_TASK)
            .clamp(1, 4 * rayon::current_num_threads());
        let bounds: Vec<usize> = (0..=tasks).map(|t| t * n / tasks).collect();
        let ranges: Vec<ColumnRange> = bounds
            .par_windows(2)
            .map(|w| {
                let mut out = ColumnRange {
                    rows_per_column: Vec::with_capacity(w[1] - w[0]),
                    rows: Vec::new(),
                    gather: GatherRange {
                        first_slot: 0,
                        start: vec![0],
                        triplets: Vec::new(),
                    },
                };
                // marker[r] = c + 1 once row r is in column c; slot_of[r] its local slot.
                let mut marker = vec![0u32; n];
                let mut slot_of = vec![0u32; n];
                let mut found: Vec<(u32, u32)> = Vec::new();
                let mut rows: Vec<usize> = Vec::new();
                let mut fill: Vec<usize> = Vec::new();
                for c in w[0]..w[1] {
                    found.clear();
                    rows.clear();
                    for &(q, i) in &at[at_ptr[c]..at_ptr[c + 1]] {
                        let (q, i) = (q as usize, i as usize);
                        let base = first[q];
                        for (j, &r) in cliques.clique(q).iter().enumerate() {
                            let r = r as usize;
                            // Local pair {i, j} lands on column c when its unknown r >= c; a
                            // repeated unknown's pairs with itself are taken once, from their
                            // larger position.
                            if r < c || (r == c && j > i) {
                                continue;
                            }
                            let (a, b) = if i >= j { (i, j) } else { (j, i) };
                            found.push((r as u32, (base + a * (a + 1) / 2 + b) as u32));
                            if marker[r] != c as u32 + 1 {
                                marker[r] = c as u32 + 1;
                                rows.push(r);
                            }
                        }
                    }
                    rows.sort_unstable();
                    for (s, &r) in rows.iter().enumerate() {
                        slot_of[r] = s as u32;
                    }
                    // Counting sort of the column's triplets by slot (stable: clique order,
                    // which is triplet order but within a clique that repeats an unknown).
                    fill.clear();
                    fill.resize(rows.len() + 1, 0);
                    for &(r, _) in &found {
                        fill[slot_of[r as usize] as usize + 1] += 1;
                    }
                    let g = &mut out.gather;
                    let base = g.triplets.len();
                    for s in 0..rows.len() {
                        fill[s + 1] += fill[s];
                        g.start.push((base + fill[s + 1]) as u32);
                    }
                    g.triplets.resize(base + found.len(), 0);
                    for &(r, t) in &found {
                        let s = slot_of[r as usize] as usize;
                        g.triplets[base + fill[s]] = t;
                        fill[s] += 1;
                    }
                    for s in g.start.len() - 1 - rows.len()..g.start.len() - 1 {
                        let list = &mut g.triplets[g.start[s] as usize..g.start[s + 1] as usize];
                        if !list.is_sorted() {
                            list.sort_unstable();
                        }
                    }
                    out.rows_per_column.push(rows.len());
                    out.rows.extend_from_slice(&rows);
                }
                out
            })
            .collect();
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        let nnz: usize = ranges.iter().map(|r| r.rows.len()).sum();
        let mut row_idx = Vec::with_capacity(nnz);
        let mut gathers = Vec::with_capacity(ranges.len());
        for mut range in ranges {
            for len in range.rows_per_column {
                col_ptr.push(col_ptr.last().expect("starts with 0") + len);
            }
            range.gather.first_slot = row_idx.len();
            row_idx.extend_from_slice(&range.rows);
            gathers.push(range.gather);
        }
        (Self::from_raw_parts(n, col_ptr, row_idx), gathers)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gather lists of the ranges in one array (as [`SymmetricPattern::from_entries_gathered`]
    /// gives them), checking that the ranges cover the slots in order.
    fn joined(
        (pattern, ranges): (SymmetricPattern, Vec<GatherRange>),
    ) -> (SymmetricPattern, Vec<usize>, Vec<u32>) {
        let (mut ptr, mut idx) = (vec![0usize], Vec::new());
        for range in &ranges {
            assert_eq!(range.first_slot, ptr.len() - 1);
            for s in 0..range.slots() {
                idx.extend_from_slice(range.list(s));
                ptr.push(idx.len());
            }
        }
        assert_eq!(ptr.len(), pattern.nnz() + 1);
        (pattern, ptr, idx)
    }

    /// Random cliques of 1 to 9 unknowns over 60, some repeating an unknown, unknown 13 in
    /// none (an empty column), and the diagonal.
    fn random_cliques(seed: u64) -> CliqueList {
        let mut s = seed;
        let mut draw = |m: u64| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 33) % m
        };
        let mut cliques = CliqueList::new();
        for _ in 0..300 {
            let k = 1 + draw(9) as usize;
            let dofs: Vec<u32> = (0..k)
                .map(|_| draw(60) as u32)
                .filter(|&d| d != 13)
                .collect();
            cliques.push(dofs);
        }
        cliques.push_diagonal(12);
        cliques
    }

    /// The clique build gives the entry build's pattern and gather lists, on cliques with
    /// repeated unknowns (whose pairs with themselves sum into the diagonal, and whose
    /// triplets reach a slot out of clique order), an untouched unknown and the diagonal.
    #[test]
    fn the_clique_build_is_the_entry_build() {
        for seed in [1, 2, 3] {
            let cliques = random_cliques(seed);
            let entries = cliques.entries();
            assert_eq!(entries.len(), cliques.triplets());
            let want = SymmetricPattern::from_entries_gathered(60, &entries);
            let got = joined(SymmetricPattern::from_cliques_gathered(60, &cliques));
            assert_eq!(got, want, "seed {seed}");
        }
    }

    /// Enough columns for several parallel ranges: the ranges join into the single-range
    /// result.
    #[test]
    fn the_column_ranges_join_into_one_pattern() {
        let n = 5000u32;
        let mut cliques = CliqueList::new();
        for v in 0..n - 2 {
            cliques.push([v, v + 1, v + 2]);
            cliques.push([(v * 7919) % n, v]);
        }
        cliques.push_diagonal(n as usize);
        let want = SymmetricPattern::from_entries_gathered(n as usize, &cliques.entries());
        let (pattern, ranges) = SymmetricPattern::from_cliques_gathered(n as usize, &cliques);
        assert!(ranges.len() > 1, "one range");
        assert_eq!(joined((pattern, ranges)), want);
    }
}
