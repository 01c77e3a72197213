//! Autosave: the pattern being edited, written (atomically) after every edit and every 30 s
//! while it has unsaved changes, into the autosave folder (by default
//! `$XDG_DATA_HOME/foldmat/autosave`, `~/.local/share/foldmat/autosave` without it), never
//! beside the user's file: an edit of a pattern in a repository or a shared folder leaves that
//! folder as it was until the user saves. The autosave of `DIR/NAME.toml` is
//! `NAME-HASH.autosave.toml`, HASH a 64-bit FNV-1a hash of the file's absolute path (so two
//! `miura.toml` in different folders keep apart); an untitled pattern's is
//! `untitled.autosave.toml`. Drafts (patterns that do not validate yet) are autosaved too.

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

/// The default autosave folder: `autosave` in [`data_dir`].
pub fn default_dir() -> PathBuf {
    data_dir().join("autosave")
}

/// 64-bit FNV-1a hash of a byte string (stable across builds and platforms, unlike std's).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Where the autosave of `pattern_path` (or of an untitled pattern) goes in folder `dir`.
pub fn path_for(dir: &Path, pattern_path: Option<&Path>) -> PathBuf {
    match pattern_path {
        Some(p) => {
            let stem = p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "pattern".into());
            let absolute = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
            let hash = fnv1a(absolute.as_os_str().as_encoded_bytes());
            dir.join(format!("{stem}-{hash:016x}.autosave.toml"))
        }
        None => dir.join("untitled.autosave.toml"),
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

/// The autosave of `pattern_path` in `dir` if it is newer than the file and holds a different
/// pattern.
pub fn newer_autosave(dir: &Path, pattern_path: &Path, current: &Pattern) -> Option<PathBuf> {
    let a = path_for(dir, Some(pattern_path));
    let (ta, tp) = (modified(&a)?, modified(pattern_path)?);
    if ta <= tp {
        return None;
    }
    match read(&a) {
        Ok(p) if p != *current => Some(a),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn autosaves_of_same_named_files_in_different_folders_differ_and_stay_in_the_folder() {
        let dir = Path::new("/tmp/autosaves");
        let a = path_for(dir, Some(Path::new("/work/a/miura.toml")));
        let b = path_for(dir, Some(Path::new("/work/b/miura.toml")));
        assert_ne!(a, b);
        for p in [&a, &b] {
            assert_eq!(p.parent(), Some(dir));
            let name = p.file_name().unwrap().to_str().unwrap();
            assert!(name.starts_with("miura-") && name.ends_with(".autosave.toml"));
        }
        assert_eq!(a, path_for(dir, Some(Path::new("/work/a/miura.toml"))));
        assert_eq!(path_for(dir, None), dir.join("untitled.autosave.toml"));
        // FNV-1a reference values.
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
