//! A deterministic mutation fuzzer over the inputs a user controls: pattern TOML, cell state
//! JSON, K JSON, command-line arguments (issue 16), and the SVG and FOLD files of other tools
//! that `foldmat import` reads.
//!
//! Every case starts from a valid seed (a shipped pattern, a small flat state, a K, a
//! working command line), applies one to three mutations drawn from a seeded RNG (extreme
//! numbers swapped into number literals, deleted / duplicated lines and array entries, flipped
//! bytes, truncations, inserted crease tables; for JSON also structural edits), and runs it:
//!
//! - patterns: parse and validate, mesh within a small vertex budget, homogenize and analyse
//!   the flat cell when it meshed small; states: parse, homogenize and analyse; both in
//!   process, each case on a worker thread with a timeout, panics caught;
//! - SVG and FOLD files: read and import (the cell detected from the lines, or, for some
//!   cases, taken from foldmat's own metadata), the written pattern read back from its TOML,
//!   and meshed within the budget; in process too. Seeds: tiled exports of shipped patterns
//!   with foldmat's keys removed, hand-written drawings in Origami Simulator's convention,
//!   and the files of `../shared/samples` where they are present;
//! - K files and command lines: the `foldmat` binary, under a timeout and a memory cap
//!   (`ulimit -v`).
//!
//! Checked for every case: no panic, no hang (the timeout), no abort (the memory cap ends the
//! process with a signal), no non-finite number in any result or output, every error of
//! parsing or validation names the file, and every imported pattern reads back. `cargo test` runs a few cases per kind; the full run
//! is
//!
//! ```text
//! scripts/fuzz.sh 10000        # = FOLDMAT_FUZZ_CASES=10000 cargo test \
//!                              #     --test integration fuzz -- --ignored --nocapture
//! ```
//!
//! which prints the counts per kind. Failing cases are written to `target/fuzz-failures/`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use foldmat::PlateStiffness;
use foldmat::exchange::fold::{read_fold, write_fold_pattern};
use foldmat::exchange::svg::{SvgStyle, read_svg, write_svg};
use foldmat::exchange::{ImportOptions, import_drawing};
use foldmat::pattern::Pattern;
use foldmat::pipeline::{self, RunSettings};
use foldmat::shell::config::CellConfig;
use foldmat::state::CellState;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::Value;

/// Timeout of one case: generous for the slowest valid case on a loaded 2-core machine; a
/// hang runs for ever.
const CASE_TIMEOUT: Duration = Duration::from_secs(60);
/// Memory cap of a binary case \[KiB\] (`ulimit -v`): 4 GiB.
const MEMORY_CAP_KIB: u64 = 4 * 1024 * 1024;
/// Vertex budget of the in-process cases (keeps a case well under a second).
const FUZZ_MAX_VERTICES: usize = 20_000;
/// Flat cells up to this size are homogenized too.
const HOMOGENIZE_MAX_VERTICES: usize = 3_000;

/// Numbers swapped into number literals.
const EXTREMES: &[&str] = &[
    "0",
    "-0.0",
    "1",
    "-1",
    "3",
    "0.5",
    "1e300",
    "-1e300",
    "1e-300",
    "5e-324",
    "1e6",
    "-1e6",
    "1e-9",
    "2e-6",
    "1e-12",
    "0x7fffffff",
    "1_000_000",
    "9223372036854775807",
    "nan",
    "inf",
    "-inf",
    "0.0200000001",
    "0.019999999",
    "1e308",
    "0.49999",
    "-0.99999",
    "1e13",
    "1e2",
    "170",
];

/// Outcome counts of one input kind.
#[derive(Debug, Default)]
struct Counts {
    cases: usize,
    ok: usize,
    errors: usize,
    panics: usize,
    hangs: usize,
    aborts: usize,
    non_finite: usize,
    unnamed_errors: usize,
    invalid_output: usize,
}

impl Counts {
    fn bad(&self) -> usize {
        self.panics
            + self.hangs
            + self.aborts
            + self.non_finite
            + self.unnamed_errors
            + self.invalid_output
    }
}

/// What one case did.
enum Outcome {
    Ok,
    /// A typed error; `named` is whether its message names the input file.
    Error {
        named: bool,
        message: String,
    },
    Panic(String),
    Hang,
    Abort(String),
    NonFinite(String),
    /// A result that is not what it claims (an imported pattern that does not read back).
    Invalid(String),
}

fn record(counts: &mut Counts, kind: &str, case: usize, input: &str, outcome: Outcome) {
    counts.cases += 1;
    if std::env::var_os("FOLDMAT_FUZZ_VERBOSE").is_some() {
        let what = match &outcome {
            Outcome::Ok => "ok".to_string(),
            Outcome::Error { message, .. } => message.lines().next().unwrap_or("").to_string(),
            _ => "FAILURE".into(),
        };
        eprintln!("{kind} {case}: {what}");
    }
    let failure = match outcome {
        Outcome::Ok => {
            counts.ok += 1;
            None
        }
        Outcome::Error { named: true, .. } => {
            counts.errors += 1;
            None
        }
        Outcome::Error {
            named: false,
            message,
        } => {
            counts.unnamed_errors += 1;
            Some(format!("error without the file name: {message}"))
        }
        Outcome::Panic(m) => {
            counts.panics += 1;
            Some(format!("panic: {m}"))
        }
        Outcome::Hang => {
            counts.hangs += 1;
            Some("hang".into())
        }
        Outcome::Abort(m) => {
            counts.aborts += 1;
            Some(format!("abort: {m}"))
        }
        Outcome::NonFinite(m) => {
            counts.non_finite += 1;
            Some(format!("non-finite output: {m}"))
        }
        Outcome::Invalid(m) => {
            counts.invalid_output += 1;
            Some(format!("invalid output: {m}"))
        }
    };
    if let Some(why) = failure {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fuzz-failures");
        let _ = std::fs::create_dir_all(&dir);
        let _ = std::fs::write(dir.join(format!("{kind}-{case}.txt")), input);
        eprintln!("fuzz {kind} case {case}: {why}");
    }
}

// --- mutations ----------------------------------------------------------------------------

/// Byte ranges of number literals in `text`.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        let after_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !after_word {
            let s = i;
            i += 1;
            // Digits, letters (hex, exponents), '.', '_', and a sign only after an exponent.
            let sign_ok = |i: usize| !b"+-".contains(&b[i]) || b"eE".contains(&b[i - 1]);
            while i < b.len()
                && (b[i].is_ascii_alphanumeric() || b"._+-".contains(&b[i]))
                && sign_ok(i)
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn pick<'a, T>(rng: &mut StdRng, items: &'a [T]) -> &'a T {
    &items[rng.random_range(0..items.len())]
}

/// Random points as a TOML/JSON array of `n` pairs within about two cells of a 2 cm cell.
fn random_points(rng: &mut StdRng, n: usize) -> String {
    let pts: Vec<String> = (0..n)
        .map(|_| {
            let (x, y): (f64, f64) = (rng.random_range(-0.02..0.04), rng.random_range(-0.02..0.04));
            format!("[{x}, {y}]")
        })
        .collect();
    format!("[{}]", pts.join(", "))
}

/// One text mutation (TOML or JSON).
fn mutate_text(rng: &mut StdRng, text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    match rng.random_range(0..9) {
        0..=2 => {
            let spans = number_spans(text);
            if spans.is_empty() {
                return text.to_owned();
            }
            let (s, e) = *pick(rng, &spans);
            format!("{}{}{}", &text[..s], pick(rng, EXTREMES), &text[e..])
        }
        3 => {
            let k = rng.random_range(0..lines.len().max(1));
            lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| *l)
                .collect::<Vec<_>>()
                .join("\n")
        }
        4 => {
            let k = rng.random_range(0..lines.len().max(1));
            let mut v = lines.clone();
            if k < v.len() {
                v.insert(k, lines[k]);
            }
            v.join("\n")
        }
        5 => {
            let mut b = text.as_bytes().to_vec();
            if !b.is_empty() {
                let k = rng.random_range(0..b.len());
                b[k] = *pick(rng, b"[]{},:=\"'.-+e0123456789 \n#xa_");
            }
            String::from_utf8_lossy(&b).into_owned()
        }
        6 => {
            let mut k = rng.random_range(0..=text.len());
            while !text.is_char_boundary(k) {
                k -= 1;
            }
            text[..k].to_owned()
        }
        7 => {
            // Duplicate an entry of an array: "[a, b]" -> "[a, a, b]".
            let opens: Vec<usize> = text.match_indices('[').map(|(i, _)| i).collect();
            if opens.is_empty() {
                return text.to_owned();
            }
            let s = *pick(rng, &opens) + 1;
            let end = text[s..].find([',', ']']).map_or(text.len(), |e| s + e);
            format!("{}{}, {}", &text[..s], &text[s..end], &text[s..])
        }
        _ => text.to_owned(),
    }
}

/// A pattern mutation: a text mutation, or a crease table appended.
fn mutate_pattern(rng: &mut StdRng, text: &str) -> String {
    if rng.random_bool(0.2) {
        let a = if rng.random_bool(0.5) { "M" } else { "V" };
        let curve = match rng.random_range(0..4) {
            0 => format!("segment = {}", random_points(rng, 2)),
            1 => format!("bezier = {}", random_points(rng, 4)),
            2 => {
                let n = rng.random_range(2..40);
                format!("polyline = {}", random_points(rng, n))
            }
            _ => {
                // A crease near or on the boundary, or a long wrapping one.
                let x = *pick(rng, &[0.0, 1e-8, 2e-6, 0.02, 0.0199999, 0.005]);
                let y1 = *pick(rng, &[0.02, 0.04, 2.0, 200.0]);
                format!("segment = [[{x}, 0.0], [{x}, {y1}]]")
            }
        };
        return format!("{text}\n[[crease]]\nassignment = \"{a}\"\n{curve}\n");
    }
    mutate_text(rng, text)
}

/// A structural JSON mutation: a random node replaced, removed, emptied or duplicated.
fn mutate_json(rng: &mut StdRng, v: &mut Value) {
    // A random path down the tree, as a JSON pointer.
    let mut ptr = String::new();
    let mut at: &Value = v;
    for _ in 0..rng.random_range(0..8) {
        let next = match at {
            Value::Object(m) if !m.is_empty() => {
                let k = m.keys().nth(rng.random_range(0..m.len())).unwrap();
                ptr += &format!("/{}", k.replace('~', "~0").replace('/', "~1"));
                &m[k]
            }
            Value::Array(a) if !a.is_empty() => {
                let i = rng.random_range(0..a.len());
                ptr += &format!("/{i}");
                &a[i]
            }
            _ => break,
        };
        at = next;
    }
    let node = v.pointer_mut(&ptr).unwrap();
    match (rng.random_range(0..6), &mut *node) {
        (0, Value::Array(a)) => a.truncate(rng.random_range(0..=a.len())),
        (1, Value::Array(a)) if !a.is_empty() => {
            let x = a[rng.random_range(0..a.len())].clone();
            a.push(x);
        }
        (2, Value::Object(m)) if !m.is_empty() => {
            let k = m.keys().nth(rng.random_range(0..m.len())).unwrap().clone();
            m.remove(&k);
        }
        (3, _) => {
            *node = match rng.random_range(0..4) {
                0 => Value::Null,
                1 => Value::Bool(true),
                2 => Value::String("x".into()),
                _ => Value::Array(vec![]),
            }
        }
        _ => {
            let x: f64 = pick(rng, EXTREMES)
                .replace('_', "")
                .parse()
                .unwrap_or(1e300);
            *node = serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number);
        }
    }
}

/// `count` mutations of `seed` (text, or JSON structure for JSON seeds).
fn mutated(rng: &mut StdRng, seed: &str, json: bool, pattern: bool) -> String {
    let mut text = seed.to_owned();
    let n = *pick(rng, &[1, 1, 1, 1, 1, 1, 2, 2, 2, 3]);
    for _ in 0..n {
        text = if json && rng.random_bool(0.6) {
            match serde_json::from_str::<Value>(&text) {
                Ok(mut v) => {
                    mutate_json(rng, &mut v);
                    v.to_string()
                }
                Err(_) => mutate_text(rng, &text),
            }
        } else if pattern {
            mutate_pattern(rng, &text)
        } else {
            mutate_text(rng, &text)
        };
    }
    text
}

// --- running cases ------------------------------------------------------------------------

/// Runs `f` on a worker thread: its outcome, a caught panic, or a hang after `CASE_TIMEOUT`.
fn in_process(f: impl FnOnce() -> Outcome + Send + 'static) -> Outcome {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
        let _ = tx.send(r);
    });
    match rx.recv_timeout(CASE_TIMEOUT) {
        Ok(Ok(o)) => o,
        Ok(Err(p)) => Outcome::Panic(
            p.downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default(),
        ),
        Err(_) => Outcome::Hang,
    }
}

fn named(message: String, file: &str) -> Outcome {
    Outcome::Error {
        named: message.contains(file),
        message,
    }
}

/// Homogenizes and analyses a cell; a non-finite K or analysis is a failure, errors are fine
/// (the command line names the file around them).
fn homogenize_checked(state: &CellState, settings: &RunSettings) -> Outcome {
    match pipeline::material(&state.mesh, &state.material, &state.config, settings) {
        Ok(m) => {
            if m.homogenized
                .stiffness
                .k
                .iter()
                .flatten()
                .any(|x| !x.is_finite())
            {
                return Outcome::NonFinite("K".into());
            }
            if let Ok(a) = &m.analysis
                && let Some(q) = a.stiffness.first_non_finite()
            {
                return Outcome::NonFinite(q.into());
            }
            Outcome::Ok
        }
        Err(_) => Outcome::Ok,
    }
}

fn settings() -> RunSettings {
    let mut s = RunSettings::default();
    s.mesh.max_vertices = Some(FUZZ_MAX_VERTICES);
    s
}

fn pattern_case(text: String) -> Outcome {
    in_process(move || {
        let file = "fuzz-case.toml";
        let p = match Pattern::from_toml_str(&text, file) {
            Ok(p) => p,
            Err(e) => return named(e.to_string(), file),
        };
        let s = settings();
        let m = match pipeline::mesh(&p, &s) {
            Ok(m) => m,
            Err(_) => return Outcome::Ok,
        };
        if m.mesh.vertex_count() > HOMOGENIZE_MAX_VERTICES {
            return Outcome::Ok;
        }
        let state = CellState {
            config: CellConfig::flat(&m.mesh),
            material: m.pattern.material,
            pattern: Some(m.pattern),
            pattern_path: None,
            mesh: m.mesh,
        };
        homogenize_checked(&state, &s)
    })
}

fn state_case(text: String) -> Outcome {
    in_process(move || {
        let file = "fuzz-case.json";
        match CellState::from_json(&text, file) {
            Ok(state) => homogenize_checked(&state, &settings()),
            Err(e) => named(e.to_string(), file),
        }
    })
}

/// Reads and imports an SVG (`svg`) or FOLD drawing; with `forget_cell` foldmat's own cell
/// keys are ignored and the cell is detected from the lines. The pattern written must read
/// back from its TOML text, and it is meshed within the budget (a meshing error is fine).
fn import_case(text: String, svg: bool, forget_cell: bool) -> Outcome {
    in_process(move || {
        let file = if svg {
            "fuzz-case.svg"
        } else {
            "fuzz-case.fold"
        };
        let read = if svg {
            read_svg(&text, file)
        } else {
            read_fold(&text, file)
        };
        let mut d = match read {
            Ok(d) => d,
            Err(e) => return named(e.to_string(), file),
        };
        if forget_cell {
            d.exact = None;
            d.lattice = None;
        }
        let imported = match import_drawing(&d, &ImportOptions::default()) {
            Ok(i) => i,
            Err(e) => return named(e.to_string(), file),
        };
        let p = imported.pattern;
        if !(p.lattice.a.is_finite() && p.lattice.b.is_finite()) {
            return Outcome::NonFinite(format!("lattice {:?}", p.lattice));
        }
        if !imported.report.relative_residual.is_finite() {
            return Outcome::NonFinite("match residual".into());
        }
        if let Err(e) = Pattern::from_toml_str(&p.to_toml_string(), "imported.toml") {
            return Outcome::Invalid(format!("the imported pattern does not read back: {e}"));
        }
        let _ = pipeline::mesh(&p, &settings());
        Outcome::Ok
    })
}

/// Runs the binary under the memory cap and the timeout, in a scratch folder (mutated
/// arguments name output files like `-1` or `gamma=1e9`: they must not land in the tree).
fn binary_case(args: &[String], file: Option<&Path>) -> Outcome {
    let cwd = scratch("cwd");
    // FOLDMAT_FUZZ_BIN: another build of the binary (a copy, for a long run beside a build).
    let bin = std::env::var("FOLDMAT_FUZZ_BIN")
        .unwrap_or_else(|_| env!("CARGO_BIN_EXE_foldmat").to_string());
    let mut child = match Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_CAP_KIB}; exec \"$0\" \"$@\""))
        .arg(bin)
        .args(args)
        .current_dir(&cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => return Outcome::Abort(format!("spawn: {e}")),
    };
    // Read the pipes on threads so a large output cannot block the child.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let to = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut so, &mut s);
        s
    });
    let te = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut se, &mut s);
        s
    });
    let t = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if t.elapsed() > CASE_TIMEOUT => {
                let _ = child.kill();
                let _ = child.wait();
                return Outcome::Hang;
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(2)),
            Err(e) => return Outcome::Abort(format!("wait: {e}")),
        }
    };
    let (stdout, stderr) = (to.join().unwrap(), te.join().unwrap());
    if stderr.contains("panicked") || status.code() == Some(101) {
        return Outcome::Panic(stderr);
    }
    let Some(code) = status.code() else {
        return Outcome::Abort(format!("killed by a signal ({status}); {stderr}"));
    };
    // A token that is one of the arguments is the user's own text echoed (a file `inf`).
    let tokens = stdout
        .split(|c: char| c.is_whitespace() || "()[],=:|;".contains(c))
        .filter(|t| !args.iter().any(|a| a == t))
        .map(|t| t.trim_start_matches(['+', '-']));
    if tokens.clone().any(|t| t == "NaN" || t == "inf") {
        return Outcome::NonFinite(stdout);
    }
    if code == 0 {
        return Outcome::Ok;
    }
    match file {
        Some(f) => named(stderr, &f.display().to_string()),
        // A command-line error names the option (clap's and ours: "--steps", "--param"), the
        // family, or the file it is about (`FILE: ...`, `writing FILE`, `"FILE"`).
        None => {
            let files: Vec<&String> = args[1..]
                .iter()
                .filter(|a| !a.is_empty() && !a.starts_with("--"))
                .collect();
            let named = stderr.contains("--")
                || stderr.contains("family")
                || files.is_empty()
                || files.iter().any(|f| {
                    stderr.contains(&format!("{f}:"))
                        || stderr.contains(&format!("writing {f}"))
                        || stderr.contains(&format!("\"{f}\""))
                        || stderr.contains(&format!("'{f}'"))
                });
            Outcome::Error {
                named,
                message: stderr,
            }
        }
    }
}

// --- seeds --------------------------------------------------------------------------------

fn shipped(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("patterns")
            .join(format!("{name}.toml")),
    )
    .unwrap()
}

/// Seeds: small shipped patterns, coarsened so that a case meshes in milliseconds.
fn pattern_seeds() -> Vec<String> {
    ["pleat", "miura", "curved-pleat", "flat"]
        .iter()
        .map(|n| {
            let mut p = Pattern::from_toml_str(&shipped(n), n).unwrap();
            p.mesh.target_edge_length = p.cell_scale() / 10.0;
            p.to_toml_string()
        })
        .collect()
}

/// A file of `../shared/samples` (other tools' exports), where the checkout has it.
fn shared_sample(path: &str) -> Option<String> {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/samples")
            .join(path),
    )
    .ok()
}

/// Coarse shipped patterns (as the pattern seeds) for the drawing seeds.
fn coarse(name: &str) -> Pattern {
    let mut p = Pattern::from_toml_str(&shipped(name), name).unwrap();
    p.mesh.target_edge_length = p.cell_scale() / 10.0;
    p
}

/// SVG seeds: tiled exports of shipped patterns in both styles (the cell is detected when a
/// case forgets foldmat's metadata), a drawing in Origami Simulator's own habits (a
/// transform, a rect outline, path commands, a line with a fold-angle opacity, a flat
/// crease), and Origami Simulator's samples where present.
fn svg_seeds() -> Vec<String> {
    let mut seeds = vec![
        write_svg(&coarse("pleat"), [3, 2], SvgStyle::OrigamiSimulator),
        write_svg(&coarse("miura"), [2, 2], SvgStyle::OrigamiSimulator),
        write_svg(&coarse("curved-pleat"), [2, 2], SvgStyle::Cut),
        concat!(
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="300" height="100" viewBox="0 0 300 100">"##,
            r##"<g transform="translate(0,100) scale(1,-1)"><rect x="0" y="0" width="300" height="100" fill="none" stroke="#000000"/>"##,
            r##"<path d="M 50 0 L 50 100 M 150 0 l 0 100 M 250 0 V 100" stroke="#ff0000" fill="none"/>"##,
            r##"<line x1="100" y1="0" x2="100" y2="100" stroke="#0000ff" stroke-opacity="0.5"/>"##,
            r##"<polyline points="200,0 200,100" stroke="#0000ff"/>"##,
            r##"<path d="M 0 50 C 30 40 60 60 90 50" stroke="#ffff00" fill="none"/></g></svg>"##
        )
        .to_string(),
    ];
    for f in [
        "origami-simulator/miura_sharpangle.svg",
        "origami-simulator/waterbomb.svg",
        "origami-simulator/wavy_pleats.svg",
    ] {
        seeds.extend(shared_sample(f));
    }
    seeds
}

/// FOLD seeds: tiled exports of shipped patterns without foldmat's keys, a square with a
/// corner-to-corner valley, and the FOLD samples where present.
fn fold_seeds() -> Vec<String> {
    let plain = |p: Pattern, tiles| {
        let mut v: Value = serde_json::from_str(&write_fold_pattern(&p, tiles)).unwrap();
        let root = v.as_object_mut().unwrap();
        root.remove("foldmat:pattern");
        root.remove("foldmat:lattice");
        v.to_string()
    };
    let mut seeds = vec![
        plain(coarse("pleat"), [2, 2]),
        plain(coarse("miura"), [2, 2]),
        write_fold_pattern(&coarse("curved-pleat"), [1, 1]),
        serde_json::json!({
            "file_spec": 1.1,
            "frame_classes": ["creasePattern"],
            "vertices_coords": [[0, 0], [1, 0], [1, 1], [0, 1]],
            "edges_vertices": [[0, 1], [1, 2], [2, 3], [3, 0], [3, 1]],
            "edges_assignment": ["B", "B", "B", "B", "V"],
            "edges_foldAngle": [0, 0, 0, 0, 180],
        })
        .to_string(),
    ];
    for f in [
        "origami-simulator/BoxPleatTessellation.fold",
        "fold-spec/diagonal-folded.fold",
        "fold-spec/squaretwist.fold",
    ] {
        seeds.extend(shared_sample(f));
    }
    seeds
}

fn state_seed() -> String {
    let mut p = Pattern::from_toml_str(&shipped("pleat"), "pleat").unwrap();
    p.mesh.target_edge_length = 0.0025;
    let (mesh, _) = foldmat::mesh::mesh_pattern(&p).unwrap();
    CellState {
        config: CellConfig::flat(&mesh),
        material: p.material,
        pattern: None,
        pattern_path: None,
        mesh,
    }
    .to_json()
}

fn k_seed() -> String {
    let a = [[1e5, 0.3e5, 0.0], [0.3e5, 1.1e5, 0.0], [0.0, 0.0, 0.35e5]];
    let b = [[1.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, 0.5]];
    let d = [
        [1e-3, 0.2e-3, 0.0],
        [0.2e-3, 0.9e-3, 0.0],
        [0.0, 0.0, 0.4e-3],
    ];
    let k = PlateStiffness::from_blocks(a, b, d);
    serde_json::json!({ "K": k.k }).to_string()
}

/// Working command lines over the coarse seeds written to `dir` (`P`: a pattern, `K`: a K
/// file, `S`: a state, `O`: an output folder).
fn cli_seeds() -> Vec<Vec<&'static str>> {
    vec![
        vec!["mesh", "P", "--json"],
        vec![
            "mesh",
            "P",
            "--obj",
            "O/c.obj",
            "--tiled-obj",
            "O/t.obj",
            "--tiles",
            "2",
        ],
        vec!["mesh", "P", "--edge-length", "0.002", "--min-angle", "20"],
        vec!["homogenize", "P", "--json"],
        vec!["homogenize", "S", "--reset", "full"],
        vec!["analyze", "K", "--json"],
        vec!["analyze", "S"],
        vec!["pattern", "miura-ori", "--param", "gamma=50"],
        vec!["pattern", "--list"],
        vec![
            "fold",
            "P",
            "--magnitude",
            "4",
            "--steps",
            "2",
            "--quiet",
            "-o",
            "O",
        ],
        vec![
            "run",
            "P",
            "--magnitude",
            "4",
            "--steps",
            "2",
            "--quiet",
            "--json",
        ],
        vec![
            "fold",
            "P",
            "--magnitude",
            "4",
            "--steps",
            "2",
            "--modes",
            "3",
            "--mode",
            "1",
            "--step-scale",
            "20",
            "--quiet",
            "-o",
            "O",
        ],
        vec!["mesh", "P", "--max-vertices", "1000"],
    ]
}

/// A mutated command line: a token replaced (by an extreme number, a flag, a file), removed
/// or duplicated, or a flag added.
fn mutate_args(rng: &mut StdRng, args: &[&str]) -> Vec<String> {
    const FLAGS: &[&str] = &[
        "--steps",
        "--magnitude",
        "--step-scale",
        "--tiles",
        "--edge-length",
        "--min-angle",
        "--max-vertices",
        "--modes",
        "--mode",
        "--json",
        "--obj",
        "--reset",
        "-o",
        "--plot",
        "--param",
    ];
    const WORDS: &[&str] = &[
        "P",
        "K",
        "S",
        "O/x.obj",
        "O/missing/x.obj",
        "O/p.png",
        "O/p.svg",
        "gamma=1e9",
        "a=-1",
        "full",
        "auto",
        "-",
        "--",
        "",
        "patterns/none.toml",
        "O/x.txt",
    ];
    let mut v: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    let n = *pick(rng, &[1, 1, 1, 2]);
    for _ in 0..n {
        let k = rng.random_range(0..v.len());
        // The values of options, most of the time.
        let values: Vec<usize> = (1..v.len())
            .filter(|&i| v[i - 1].starts_with("--"))
            .collect();
        match rng.random_range(0..9) {
            0..=4 if !values.is_empty() => {
                let i = *pick(rng, &values);
                v[i] = pick(rng, EXTREMES).to_string();
            }
            0..=4 => v[k] = pick(rng, EXTREMES).to_string(),
            5 | 6 => v[k] = pick(rng, WORDS).to_string(),
            7 if v.len() > 1 => {
                v.remove(k);
            }
            _ => {
                let f = pick(rng, FLAGS).to_string();
                let x = if rng.random_bool(0.5) {
                    pick(rng, EXTREMES).to_string()
                } else {
                    pick(rng, WORDS).to_string()
                };
                v.push(f);
                v.push(x);
            }
        }
    }
    // Folds stay short whatever the mutation asked for: a long fold is not a hang.
    if v.iter().any(|a| a == "fold" || a == "run") && !v.iter().any(|a| a == "--steps") {
        v.extend(["--steps".into(), "2".into()]);
    }
    v
}

// --- the harness --------------------------------------------------------------------------

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("foldmat-fuzz-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `cases` cases of each kind from `seed` and returns the counts per kind.
fn run_fuzz(cases: usize, seed: u64) -> Vec<(&'static str, Counts)> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut results = Vec::new();
    // FOLDMAT_FUZZ_KINDS (e.g. `svg,fold`): only these kinds of
    // pattern, state, k, cli, svg, fold.
    let kinds = std::env::var("FOLDMAT_FUZZ_KINDS").ok();
    let cases_of = |kind: &str| match &kinds {
        Some(k) if !k.split(',').any(|x| x.trim() == kind) => 0,
        _ => cases,
    };

    let patterns = pattern_seeds();
    let mut c = Counts::default();
    for i in 0..cases_of("pattern") {
        let seed = pick(&mut rng, &patterns).clone();
        let text = mutated(&mut rng, &seed, false, true);
        let o = pattern_case(text.clone());
        record(&mut c, "pattern", i, &text, o);
    }
    results.push(("pattern TOML", c));

    let state = state_seed();
    let mut c = Counts::default();
    for i in 0..cases_of("state") {
        let text = mutated(&mut rng, &state, true, false);
        let o = state_case(text.clone());
        record(&mut c, "state", i, &text, o);
    }
    results.push(("state JSON", c));

    let dir = scratch("k");
    let k = k_seed();
    let mut c = Counts::default();
    for i in 0..cases_of("k") {
        let text = mutated(&mut rng, &k, true, false);
        let f = dir.join(format!("k{}.json", i % 8));
        std::fs::write(&f, &text).unwrap();
        let mut args = vec!["analyze".to_string(), f.display().to_string()];
        if rng.random_bool(0.5) {
            args.push("--json".into());
        }
        let o = binary_case(&args, Some(&f));
        record(&mut c, "k", i, &text, o);
    }
    results.push(("K JSON", c));

    let dir = scratch("cli");
    let p = dir.join("p.toml");
    std::fs::write(&p, &patterns[0]).unwrap();
    let s = dir.join("s.json");
    std::fs::write(&s, &state).unwrap();
    let kf = dir.join("k.json");
    std::fs::write(&kf, &k).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let seeds = cli_seeds();
    let mut c = Counts::default();
    for i in 0..cases_of("cli") {
        let base = pick(&mut rng, &seeds).clone();
        let args: Vec<String> = mutate_args(&mut rng, &base)
            .into_iter()
            .map(|a| match a.as_str() {
                "P" => p.display().to_string(),
                "S" => s.display().to_string(),
                "K" => kf.display().to_string(),
                _ if a == "O" || a.starts_with("O/") => {
                    format!("{}{}", out.display(), &a[1..])
                }
                _ => a,
            })
            .collect();
        let o = binary_case(&args, None);
        record(&mut c, "cli", i, &args.join(" "), o);
    }
    results.push(("CLI arguments", c));

    for (kind, svg, seeds) in [
        ("SVG import", true, svg_seeds()),
        ("FOLD import", false, fold_seeds()),
    ] {
        let mut c = Counts::default();
        for i in 0..cases_of(if svg { "svg" } else { "fold" }) {
            let seed = pick(&mut rng, &seeds).clone();
            let text = mutated(&mut rng, &seed, !svg, false);
            let forget_cell = rng.random_bool(0.8);
            let o = import_case(text.clone(), svg, forget_cell);
            record(&mut c, if svg { "svg" } else { "fold" }, i, &text, o);
        }
        results.push((kind, c));
    }
    results
}

fn report(results: &[(&str, Counts)]) {
    eprintln!(
        "{:>14} | {:>6} | {:>6} | {:>6} | panics | hangs | aborts | non-finite | unnamed | invalid",
        "kind", "cases", "ok", "errors"
    );
    for (kind, c) in results.iter().filter(|(_, c)| c.cases > 0) {
        eprintln!(
            "{kind:>14} | {:>6} | {:>6} | {:>6} | {:>6} | {:>5} | {:>6} | {:>10} | {:>7} | {:>7}",
            c.cases,
            c.ok,
            c.errors,
            c.panics,
            c.hangs,
            c.aborts,
            c.non_finite,
            c.unnamed_errors,
            c.invalid_output
        );
    }
    let bad: usize = results.iter().map(|(_, c)| c.bad()).sum();
    assert_eq!(bad, 0, "fuzz failures (cases in target/fuzz-failures/)");
}

#[test]
fn fuzz_a_few_cases_of_each_input_kind() {
    let results = run_fuzz(12, 16);
    report(&results);
    // The mutations reach both sides: some cases still work, some are refused.
    for (kind, c) in &results {
        assert!(c.errors > 0, "{kind}: no case was refused: {c:?}");
    }
}

/// The full run: `FOLDMAT_FUZZ_CASES` (default 10000) cases per kind, seed
/// `FOLDMAT_FUZZ_SEED` (default 16). See `scripts/fuzz.sh`.
#[test]
#[ignore = "long: scripts/fuzz.sh runs it at 10000 cases per kind"]
fn fuzz_many_cases_of_each_input_kind() {
    let env = |k: &str, d: u64| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let (cases, seed) = (
        env("FOLDMAT_FUZZ_CASES", 10_000),
        env("FOLDMAT_FUZZ_SEED", 16),
    );
    let t = Instant::now();
    let results = run_fuzz(cases as usize, seed);
    eprintln!(
        "{cases} cases per kind, seed {seed}, {:.0} s",
        t.elapsed().as_secs_f64()
    );
    report(&results);
}
