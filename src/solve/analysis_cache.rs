//! Symbolic analyses kept for reuse across [`super::SparseLdlt`]s of the same sparsity pattern.
//!
//! The ordering, faer's symbolic factorization and the tree schedule depend on the pattern only
//! (a mesh and its operator), and a session homogenizes, sweeps and re-folds the same mesh many
//! times: at 21k vertices the analysis costs about as much as one numeric factorization. A few
//! recent analyses are kept (least recently used dropped first), matched by the whole pattern.

use std::sync::Arc;

use super::ldlt::SymmetricPattern;
use crate::kept::Kept;

/// How many analyses are kept.
const KEPT: usize = 3;

/// A cache of analyses of type `T` keyed by pattern (its fingerprint compared first).
pub struct AnalysisCache<T> {
    entries: Kept<(u64, SymmetricPattern), T>,
}

impl<T> AnalysisCache<T> {
    /// An empty cache.
    pub const fn new() -> Self {
        Self {
            entries: Kept::new(KEPT),
        }
    }

    /// The kept analysis of `pattern`, if there is one (then the most recently used).
    pub fn get(&self, pattern: &SymmetricPattern) -> Option<Arc<T>> {
        let key = fingerprint(pattern);
        self.entries.find(|(k, p)| *k == key && p == pattern)
    }

    /// The analysis of `pattern`, computed by `analyse` unless a kept one matches.
    pub fn get_or_try_insert<E>(
        &self,
        pattern: &SymmetricPattern,
        analyse: impl FnOnce() -> Result<T, E>,
    ) -> Result<Arc<T>, E> {
        if let Some(found) = self.get(pattern) {
            return Ok(found);
        }
        let analysis = Arc::new(analyse()?);
        let key = (fingerprint(pattern), pattern.clone());
        self.entries.insert(key, analysis.clone());
        Ok(analysis)
    }
}

impl<T> Default for AnalysisCache<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// FNV-1a over the pattern's dimension and compressed columns.
pub(crate) fn fingerprint(pattern: &SymmetricPattern) -> u64 {
    let (col_ptr, row_idx) = pattern.raw();
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for &v in std::iter::once(&pattern.dim())
        .chain(col_ptr)
        .chain(row_idx)
    {
        h = (h ^ v as u64).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(n: usize) -> SymmetricPattern {
        let entries: Vec<(u32, u32)> = (0..n as u32)
            .flat_map(|i| [(i, i), (i + 1, i)])
            .filter(|&(r, _)| (r as usize) < n)
            .collect();
        SymmetricPattern::from_entries(n, &entries).0
    }

    #[test]
    fn a_kept_analysis_is_reused_only_for_the_same_pattern() {
        let cache = AnalysisCache::new();
        let runs = std::cell::Cell::new(0);
        let analyse = |p: &SymmetricPattern| {
            cache
                .get_or_try_insert(p, || {
                    runs.set(runs.get() + 1);
                    Ok::<_, ()>(p.nnz())
                })
                .unwrap()
        };
        assert!(cache.get(&path(5)).is_none());
        assert_eq!(*analyse(&path(5)), 9);
        assert_eq!(*analyse(&path(5)), 9);
        assert_eq!(runs.get(), 1);
        assert_eq!(cache.get(&path(5)).as_deref(), Some(&9));
        assert_eq!(*analyse(&path(6)), 11);
        assert_eq!(runs.get(), 2);
        // Beyond KEPT patterns the least recently used is dropped.
        for n in 7..7 + KEPT {
            analyse(&path(n));
        }
        let before = runs.get();
        analyse(&path(5));
        assert_eq!(runs.get(), before + 1);
    }

    #[test]
    fn a_failed_analysis_is_not_kept() {
        let cache: AnalysisCache<usize> = AnalysisCache::new();
        assert!(cache.get_or_try_insert(&path(4), || Err("no")).is_err());
        assert_eq!(
            *cache
                .get_or_try_insert(&path(4), || Ok::<_, &str>(1))
                .unwrap(),
            1
        );
    }
}
