//! A few recent results kept for reuse, least recently used dropped first: the one mechanism
//! behind the kept Hessian patterns, symbolic analyses, reduction plans and symmetry actions
//! (a session folds, homogenizes and re-analyses the same mesh many times; what each result
//! costs to build is measured where it is kept).
//!
//! Entries are matched whole (a key that differs anywhere is another entry), so a kept result
//! is never one of another mesh. The lock is not held while a missing result is built: two
//! threads may build the same one, and both keep an equal result.

use std::sync::{Arc, Mutex};

/// Up to `capacity` results of type `V` keyed by `K`.
pub struct Kept<K, V> {
    capacity: usize,
    /// Least recently used first.
    entries: Mutex<Vec<(K, Arc<V>)>>,
}

impl<K, V> Kept<K, V> {
    /// An empty cache of at most `capacity` entries.
    pub const fn new(capacity: usize) -> Self {
        Self {
            capacity,
            entries: Mutex::new(Vec::new()),
        }
    }

    /// The kept result whose key `matches` (then the most recently used), if any.
    pub fn find(&self, matches: impl Fn(&K) -> bool) -> Option<Arc<V>> {
        // A panic elsewhere while holding the lock leaves whole entries: still usable.
        let mut entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        let at = entries.iter().position(|(k, _)| matches(k))?;
        let entry = entries.remove(at);
        let found = entry.1.clone();
        entries.push(entry);
        Some(found)
    }

    /// Keeps `value` under `key` as the most recently used, dropping the least recently used
    /// beyond the capacity.
    pub fn insert(&self, key: K, value: Arc<V>) {
        let mut entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        if entries.len() >= self.capacity {
            entries.remove(0);
        }
        entries.push((key, value));
    }

    /// The result kept under `key`, or `build`'s, kept.
    pub fn get_or_insert(&self, key: K, build: impl FnOnce() -> V) -> Arc<V>
    where
        K: PartialEq,
    {
        let Ok(value) = self.get_or_try_insert(key, || Ok::<V, std::convert::Infallible>(build()));
        value
    }

    /// The result kept under `key`, or `build`'s, kept when `build` succeeds.
    pub fn get_or_try_insert<E>(
        &self,
        key: K,
        build: impl FnOnce() -> Result<V, E>,
    ) -> Result<Arc<V>, E>
    where
        K: PartialEq,
    {
        if let Some(found) = self.find(|k| *k == key) {
            return Ok(found);
        }
        let value = Arc::new(build()?);
        self.insert(key, value.clone());
        Ok(value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A found entry becomes the most recently used; beyond the capacity the least recently
    /// used goes; a failed build keeps nothing.
    #[test]
    fn the_least_recently_used_entry_is_dropped() {
        let kept: Kept<u32, u32> = Kept::new(2);
        let build = |v: u32| move || Ok::<u32, ()>(v);
        assert_eq!(*kept.get_or_try_insert(1, build(10)).unwrap(), 10);
        assert_eq!(*kept.get_or_try_insert(2, build(20)).unwrap(), 20);
        // Found, not rebuilt: 1 is now the most recent.
        assert_eq!(*kept.get_or_try_insert(1, build(99)).unwrap(), 10);
        assert_eq!(*kept.get_or_try_insert(3, build(30)).unwrap(), 30);
        assert!(kept.find(|&k| k == 2).is_none(), "2 was the least recent");
        assert!(kept.find(|&k| k == 1).is_some());
        assert!(kept.get_or_try_insert(4, || Err::<u32, ()>(())).is_err());
        assert!(kept.find(|&k| k == 4).is_none());
        assert!(kept.find(|&k| k == 3).is_some());
    }
}
