//! Everything a command prints goes through here ([`outln!`] / [`out!`] / [`json`]): a
//! closed reader (`foldmat pattern --list | head -1`) ends the command quietly with status 0,
//! as Unix tools do, and no non-finite number is ever printed (the command fails instead).

use std::io::Write;

use serde_json::Value;

/// Standard output was closed by its reader (a broken pipe): the command stops, and `main`
/// exits quietly with status 0.
#[derive(Debug, thiserror::Error)]
#[error("standard output was closed")]
pub struct StdoutClosed;

/// A number about to be written is NaN or infinite.
#[derive(Debug, thiserror::Error)]
#[error("{what}: refusing to write a non-finite number ({detail})")]
pub struct NonFiniteOutput {
    /// What was being written (a file, or standard output).
    pub what: String,
    /// Where the number was.
    pub detail: String,
}

/// Keys whose value may be JSON `null` by design (an absent optional); a `null` anywhere
/// else is a non-finite number that serde_json wrote as `null`.
const NULLABLE_KEYS: &[&str] = &[
    "fallback_reason",
    "pattern",
    "pattern_path",
    "centrosymmetry",
    "principal_angle_deg",
    "error",
    "reason",
    // K's error estimate: none for a state file, a mesh at the coarsest size or --no-estimate;
    // a level's estimate is none on the first mesh; tolerance fields without --quality.
    "error_estimate",
    "estimated_error",
    "observed_order",
    "tolerance",
    "meets_tolerance",
    // A quality level whose fold stayed on the symmetric states (or had none to leave).
    "left_symmetric_path",
    // A crease mode's symmetric fraction: none on a mesh without the pattern's symmetry.
    "symmetric_fraction",
    // `sheet --json`: a model not asked for, and the comparisons that need both.
    "native",
    "homogenized",
    "rms_distance_over_size",
    "max_distance_over_size",
    "step_time_ratio",
];

/// Arrays whose elements may be `null`: a crease without a stiffness of its own (the
/// material's applies) in a stored mesh.
const NULLABLE_ELEMENT_KEYS: &[&str] = &["crease_stiffness"];

/// Subtrees that echo validated inputs (settings, material, the pattern), whose `null`s are
/// absent options: not searched.
const INPUT_KEYS: &[&str] = &["settings", "material", "pattern"];

/// The first token of `text` that is a non-finite number as Rust prints one (`NaN`, `inf`,
/// `-inf`), with the line it is on.
pub fn non_finite_token(text: &str) -> Option<String> {
    for line in text.lines() {
        let tokens = line.split(|c: char| c.is_whitespace() || "()[],=:|;".contains(c));
        for t in tokens {
            let t = t.trim_start_matches(['+', '-']).trim_end_matches('%');
            if t == "NaN" || t == "inf" {
                return Some(format!("`{t}` in \"{}\"", line.trim()));
            }
        }
    }
    None
}

/// The path of the first `null` in `v` at a key not in [`NULLABLE_KEYS`] (or in an array),
/// outside the [`INPUT_KEYS`] subtrees.
pub fn non_finite_json(v: &Value) -> Option<String> {
    fn walk(v: &Value, path: &mut String) -> Option<String> {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    if INPUT_KEYS.contains(&k.as_str()) {
                        continue;
                    }
                    if x.is_null() && !NULLABLE_KEYS.contains(&k.as_str()) {
                        return Some(format!("null at {path}.{k}"));
                    }
                    let n = path.len();
                    path.push('.');
                    path.push_str(k);
                    let found = walk(x, path);
                    path.truncate(n);
                    if found.is_some() {
                        return found;
                    }
                }
                None
            }
            Value::Array(a) => {
                let nullable = NULLABLE_ELEMENT_KEYS
                    .iter()
                    .any(|k| path.ends_with(&format!(".{k}")));
                for (i, x) in a.iter().enumerate() {
                    if x.is_null() && !nullable {
                        return Some(format!("null at {path}[{i}]"));
                    }
                    let n = path.len();
                    path.push_str(&format!("[{i}]"));
                    let found = walk(x, path);
                    path.truncate(n);
                    if found.is_some() {
                        return found;
                    }
                }
                None
            }
            Value::Number(n) if n.as_f64().is_some_and(|x| !x.is_finite()) => {
                Some(format!("{n} at {path}"))
            }
            _ => None,
        }
    }
    walk(v, &mut String::new())
}

/// The non-finite guard for a file about to be written: JSON (`.json`) and JSON lines
/// (`.jsonl`) parsed and searched as [`non_finite_json`], any other text as
/// [`non_finite_token`]. The error names the file.
pub fn check_file(path: &std::path::Path, text: &str) -> Result<(), NonFiniteOutput> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let found = match ext {
        "json" => serde_json::from_str::<Value>(text)
            .ok()
            .and_then(|v| non_finite_json(&v)),
        "jsonl" => text.lines().enumerate().find_map(|(i, l)| {
            serde_json::from_str::<Value>(l)
                .ok()
                .and_then(|v| non_finite_json(&v))
                .map(|d| format!("line {}: {d}", i + 1))
        }),
        _ => non_finite_token(text),
    };
    match found {
        Some(detail) => Err(NonFiniteOutput {
            what: path.display().to_string(),
            detail,
        }),
        None => Ok(()),
    }
}

/// Writes `text` to standard output after the non-finite guard.
pub fn write_str(text: &str) -> anyhow::Result<()> {
    if let Some(detail) = non_finite_token(text) {
        return Err(NonFiniteOutput {
            what: "standard output".into(),
            detail,
        }
        .into());
    }
    write_echo(text)
}

/// Prints one JSON value (pretty) after the non-finite guard.
pub fn json(v: &Value) -> anyhow::Result<()> {
    if let Some(detail) = non_finite_json(v) {
        return Err(NonFiniteOutput {
            what: "standard output (JSON)".into(),
            detail,
        }
        .into());
    }
    write_str(&format!("{}\n", serde_json::to_string_pretty(v)?))
}

/// `println!` through [`write_str`]; returns from the enclosing function on error.
macro_rules! outln {
    () => {
        $crate::cli::out::write_str("\n")?
    };
    ($($t:tt)*) => {
        $crate::cli::out::write_str(&format!("{}\n", format_args!($($t)*)))?
    };
}

/// Writes a line that only echoes the user's own text (a path, a name) and counts: no guard,
/// since a file may be called `inf`; then as [`write_str`].
pub fn write_echo(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(StdoutClosed.into()),
        Err(e) => Err(anyhow::Error::new(e).context("writing to standard output")),
    }
}

/// `println!` of a line that only echoes paths, names and counts ([`write_echo`]).
macro_rules! echoln {
    ($($t:tt)*) => {
        $crate::cli::out::write_echo(&format!("{}\n", format_args!($($t)*)))?
    };
}

/// `print!` through [`write_str`]; returns from the enclosing function on error.
macro_rules! out {
    ($($t:tt)*) => {
        $crate::cli::out::write_str(&format!($($t)*))?
    };
}

pub(crate) use {echoln, out, outln};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_numbers_are_found_in_text_and_json() {
        assert!(non_finite_token("A = [1.0e3 NaN 2]").is_some());
        assert!(non_finite_token("max -inf N/m").is_some());
        assert!(non_finite_token("wrote /tmp/inf/x.obj, info 1.0 inference").is_none());
        let v = serde_json::json!({"a": [1.0, f64::NAN], "fallback_reason": null});
        assert!(non_finite_json(&v).unwrap().contains("a[1]"));
        let v = serde_json::json!({"k": f64::INFINITY});
        assert!(non_finite_json(&v).unwrap().contains(".k"));
        assert!(non_finite_json(&serde_json::json!({"pattern": null, "x": 1.0})).is_none());
    }
}
