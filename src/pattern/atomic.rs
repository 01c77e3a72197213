//! Atomic file output: one file ([`write_atomic`]) or several files of one command as a unit
//! ([`AtomicSet`]), through temporaries `.NAME.tmpPID-N` in the target's folder and renames.
//! Temporaries are removed on error, and stale ones left by killed runs (their process no
//! longer alive) are removed by the next write to the same name.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The folder and file name of `path` (`.` and `out` when it has none).
fn split(path: &Path) -> (PathBuf, String) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    (dir, name)
}

/// A fresh temporary path beside `path`: `.NAME.tmpPID-N`.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let (dir, name) = split(path);
    dir.join(format!(".{name}.tmp{}-{n}", std::process::id()))
}

/// Whether process `pid` is alive; `true` where that cannot be told (no `/proc`), so that
/// nothing of a running process is ever removed.
fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

/// Removes temporaries `.NAME.tmpPID-N` of `path` left by processes that are no longer
/// running (a run killed while writing); returns how many were removed. Errors are ignored:
/// cleaning is best effort.
pub fn remove_stale_temporaries(path: &Path) -> usize {
    let (dir, name) = split(path);
    let prefix = format!(".{name}.tmp");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(rest) = file.to_str().and_then(|f| f.strip_prefix(&prefix)) else {
            continue;
        };
        let Some((pid, n)) = rest.split_once('-') else {
            continue;
        };
        let (Ok(pid), true) = (pid.parse::<u32>(), n.bytes().all(|b| b.is_ascii_digit())) else {
            continue;
        };
        if pid != std::process::id() && !alive(pid) && std::fs::remove_file(e.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

fn write_temp(tmp: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = std::fs::File::create(tmp)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename, so a
/// reader never sees a half-written file. Stale temporaries of `path` are removed first.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    remove_stale_temporaries(path);
    let tmp = temp_path(path);
    let result = write_temp(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Several files of one command written as a unit: each [`add`](Self::add) writes a
/// temporary beside its target; [`commit`](Self::commit) renames them in the order they were
/// added (put the file that marks the unit complete, e.g. the cell state, last). Until then
/// no target is touched; temporaries not committed are removed when the set is dropped (an
/// error, a panic). A kill between two renames leaves the earlier targets new and the later
/// ones old, never a half-written file, and with the state last, never a new state beside an
/// old trajectory.
#[derive(Debug, Default)]
pub struct AtomicSet {
    staged: Vec<(PathBuf, PathBuf)>,
}

impl AtomicSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes `bytes` to a temporary beside `path` (removing stale temporaries of `path`).
    /// On error the error names the target.
    pub fn add(&mut self, path: &Path, bytes: &[u8]) -> Result<(), (PathBuf, std::io::Error)> {
        remove_stale_temporaries(path);
        let tmp = temp_path(path);
        if let Err(e) = write_temp(&tmp, bytes) {
            let _ = std::fs::remove_file(&tmp);
            return Err((path.to_path_buf(), e));
        }
        self.staged.push((tmp, path.to_path_buf()));
        Ok(())
    }

    /// The targets, in commit order.
    pub fn targets(&self) -> Vec<PathBuf> {
        self.staged.iter().map(|(_, p)| p.clone()).collect()
    }

    /// Renames every temporary onto its target, in the order added; the error names the
    /// target whose rename failed (later ones are not renamed, and their temporaries removed).
    pub fn commit(mut self) -> Result<Vec<PathBuf>, (PathBuf, std::io::Error)> {
        let staged = std::mem::take(&mut self.staged);
        let mut done = Vec::with_capacity(staged.len());
        let mut iter = staged.into_iter();
        for (tmp, path) in iter.by_ref() {
            if let Err(e) = std::fs::rename(&tmp, &path) {
                let _ = std::fs::remove_file(&tmp);
                self.staged = iter.collect();
                return Err((path, e));
            }
            done.push(path);
        }
        Ok(done)
    }
}

impl Drop for AtomicSet {
    fn drop(&mut self) {
        for (tmp, _) in &self.staged {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("foldmat-atomic-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn temporaries(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp"))
            .collect()
    }

    #[test]
    fn a_set_renames_in_order_and_cleans_up_when_dropped() {
        let dir = scratch("set");
        let (a, b) = (dir.join("a.txt"), dir.join("b.txt"));
        std::fs::write(&a, "old a").unwrap();
        let mut set = AtomicSet::new();
        set.add(&a, b"new a").unwrap();
        set.add(&b, b"new b").unwrap();
        // Nothing is touched before the commit.
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert!(!b.exists());
        assert_eq!(set.commit().unwrap(), vec![a.clone(), b.clone()]);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
        // Dropped without a commit: the targets keep their old contents, no temporary stays.
        let mut set = AtomicSet::new();
        set.add(&a, b"newer a").unwrap();
        assert_eq!(temporaries(&dir).len(), 1);
        drop(set);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
        assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
        // An unwritable target names the path.
        let (p, _) = AtomicSet::new()
            .add(&dir.join("missing/x.txt"), b"x")
            .unwrap_err();
        assert!(p.ends_with("missing/x.txt"));
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let dir = scratch("stale");
        let target = dir.join("s.json");
        // No process has PID u32::MAX - 1 (Linux PIDs stay below 2^22).
        let stale = dir.join(format!(".s.json.tmp{}-3", u32::MAX - 1));
        let live = dir.join(format!(".s.json.tmp{}-9", std::process::id()));
        let other = dir.join(".other.json.tmp1-1");
        for p in [&stale, &live, &other] {
            std::fs::write(p, "x").unwrap();
        }
        write_atomic(&target, b"{}").unwrap();
        if Path::new("/proc").is_dir() {
            assert!(!stale.exists());
        }
        assert!(live.exists(), "a live process's temporary is kept");
        assert!(other.exists(), "another file's temporary is kept");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "{}");
    }
}
