//! The import direction of the library (DESIGN §10): a module may use only modules at its
//! own level or to its left in pattern < mesh (= exchange, the file formats of other tools) < shell < fold < homogenize < analysis < sheet <
//! library < pipeline < log < app, with `solve` below everything numerical, the cell-state file
//! (`state`) beside the shell whose configuration it stores, and the stiffness type with
//! homogenization, the first stage that makes one. Checked on the source text: every
//! `crate::NAME` path in a module's files.

use std::collections::BTreeSet;
use std::path::Path;

/// Level of each top-level module; a module may name only modules of a level <= its own.
const LEVELS: &[(&str, u32)] = &[
    ("solve", 0),
    ("pattern", 1),
    ("mesh", 2),
    ("exchange", 2),
    ("shell", 3),
    ("state", 3),
    ("fold", 4),
    ("homogenize", 5),
    ("stiffness", 5),
    ("analysis", 6),
    ("sheet", 7),
    ("library", 8),
    ("pipeline", 9),
    ("log", 10),
    ("app", 11),
];

fn level(name: &str) -> Option<u32> {
    LEVELS.iter().find(|(n, _)| *n == name).map(|(_, l)| *l)
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Every `crate::NAME` of a source text (NAME a lowercase identifier).
fn crate_paths(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in text.match_indices("crate::") {
        // `foldmat_crate::` or `$crate::` are not this crate's paths.
        if text[..i]
            .chars()
            .last()
            .is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$')
        {
            continue;
        }
        let name: String = text[i + 7..]
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.insert(name);
        }
    }
    out
}

#[test]
fn no_module_imports_one_later_in_the_pipeline() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut violations = Vec::new();
    let mut checked = 0;
    for (module, own) in LEVELS {
        let mut files = Vec::new();
        let dir = src.join(module);
        if dir.is_dir() {
            rust_files(&dir, &mut files);
        }
        let file = src.join(format!("{module}.rs"));
        if file.is_file() {
            files.push(file);
        }
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            checked += 1;
            for used in crate_paths(&text) {
                match level(&used) {
                    Some(l) if l > *own => violations.push(format!(
                        "{} ({module}) uses crate::{used}, which comes later",
                        f.strip_prefix(&src).unwrap().display()
                    )),
                    // Re-exports at the crate root (crate::PlateStiffness, crate::Material).
                    _ => {}
                }
            }
        }
    }
    assert!(checked > 50, "only {checked} files found under src/");
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn the_checker_sees_a_violation() {
    let p = crate_paths("use crate::analysis::x; let y = foldmat_crate::app; $crate::log");
    assert_eq!(
        p.into_iter().collect::<Vec<_>>(),
        vec!["analysis".to_string()]
    );
}
