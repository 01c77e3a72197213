//! Autosave: the pattern being edited, written (atomically) after every edit and every 30 s
//! while it has unsaved changes, to a sibling `NAME.autosave.toml` of the pattern file, or to
//! `$XDG_DATA_HOME/foldmat/untitled.autosave.toml` (default `~/.local/share/foldmat`) for a
//! pattern that has no file yet. Drafts (patterns that do not validate yet) are autosaved too.

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use crate::pattern::{Pattern, write_atomic};

/// Interval of the timed autosave.
pub const INTERVAL: Duration = Duration::from_secs(30);

/// The data folder for untitled autosaves.
pub fn data_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("XDG_DATA_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("foldmat");
    }
    if let Some(h) = std::env::var_os("HOME").filter(|h| !h.is_empty()) {
        return PathBuf::from(h).join(".local/share/foldmat");
    }
    std::env::temp_dir().join("foldmat")
}

/// Where the autosave of `pattern_path` (or of an untitled pattern) goes.
pub fn path_for(pattern_path: Option<&Path>) -> PathBuf {
    match pattern_path {
        Some(p) => {
            let stem = p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "pattern".into());
            p.with_file_name(format!("{stem}.autosave.toml"))
        }
        None => data_dir().join("untitled.autosave.toml"),
    }
}

/// Writes the autosave of `pattern`.
pub fn write(path: &Path, pattern: &Pattern) -> std::io::Result<()> {
    if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d)?;
    }
    write_atomic(path, pattern.to_toml_string().as_bytes())
}

/// Reads an autosave without validating it (it may be a draft).
pub fn read(path: &Path) -> Result<Pattern, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    toml::from_str::<Pattern>(&text).map_err(|e| format!("{}: {}", path.display(), e.message()))
}

fn modified(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// The autosave of `pattern_path` if it is newer than the file and holds a different pattern.
pub fn newer_autosave(pattern_path: &Path, current: &Pattern) -> Option<PathBuf> {
    let a = path_for(Some(pattern_path));
    let (ta, tp) = (modified(&a)?, modified(pattern_path)?);
    if ta <= tp {
        return None;
    }
    match read(&a) {
        Ok(p) if p != *current => Some(a),
        _ => None,
    }
}
