//! `foldmat pattern`: list the built-in families, or generate one into a pattern file.

use super::out::{out, outln};
use std::path::Path;

use anyhow::Context;
use foldmat::library::{self, Family};
use foldmat::mesh::mesh_pattern;
use foldmat::pattern::AtomicSet;
use foldmat::state::CellState;

/// Parses "k=v" parameter overrides.
fn parse_params(raw: &[String]) -> anyhow::Result<Vec<(String, f64)>> {
    raw.iter()
        .map(|kv| {
            let (k, v) = kv
                .split_once('=')
                .with_context(|| format!("--param {kv:?}: expected NAME=VALUE, e.g. gamma=70"))?;
            let value: f64 = v
                .trim()
                .parse()
                .with_context(|| format!("--param {kv:?}: {v:?} is not a number"))?;
            Ok((k.trim().to_owned(), value))
        })
        .collect()
}

fn list() -> anyhow::Result<()> {
    for f in library::families() {
        let sym = f
            .symmetry(&f.defaults())
            .map(|s| s.to_string())
            .unwrap_or_else(|e| format!("(defaults do not generate: {e})"));
        outln!("{}", f.name);
        outln!("  {}", f.description);
        outln!("  follows: {}", f.follows);
        outln!("  symmetry: {sym}");
        for s in f.params {
            outln!("  --param {}", Family::describe_param(s));
        }
        outln!();
    }
    Ok(())
}

/// The lines that describe a detected symmetry (also used by `run`).
pub fn symmetry_lines(pattern: &foldmat::pattern::Pattern) -> Vec<String> {
    use foldmat::pattern::symmetry::{DETECT_REL_TOL, detect};
    let d = detect(pattern, DETECT_REL_TOL);
    let mut lines = vec![format!(
        "symmetry: {} (group of order {} modulo the lattice; creases matched within {:.1e} m = {:e} of the cell size plus curve sampling)",
        d.symmetry,
        d.group.order(),
        d.tolerance,
        d.rel_tol
    )];
    for e in &d.group.elements[1..] {
        if let Some(op) = d.group.describe(e) {
            lines.push(format!("  {op}"));
        }
    }
    for t in d.group.translations() {
        lines.push(format!(
            "  translation by ({:.6}, {:.6}) m: the cell is not the smallest period",
            t.x, t.y
        ));
    }
    lines
}

/// `foldmat pattern --symmetry FILE`.
pub fn symmetry(file: &Path) -> anyhow::Result<()> {
    let pattern = foldmat::pattern::Pattern::load(file)?;
    outln!("{}:", file.display());
    for l in symmetry_lines(&pattern) {
        outln!("{l}");
    }
    Ok(())
}

pub fn run(
    name: Option<&str>,
    params: &[String],
    output: Option<&Path>,
    list_families: bool,
    pressed: Option<&Path>,
) -> anyhow::Result<()> {
    if list_families {
        anyhow::ensure!(
            name.is_none() && params.is_empty() && output.is_none() && pressed.is_none(),
            "--list takes no family, --param or -o"
        );
        return list();
    }
    let Some(name) = name else {
        let names: Vec<&str> = library::families().iter().map(|f| f.name).collect();
        anyhow::bail!(
            "name a pattern family (or --list); the families are: {}",
            names.join(", ")
        );
    };
    let family = library::family(name)?;
    let overrides = parse_params(params)?;
    let refs: Vec<(&str, f64)> = overrides.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let p = family.params(&refs)?;
    let (pattern, symmetry) = family.generate_with_symmetry(&p)?;
    let (mesh, quality) = mesh_pattern(&pattern)
        .with_context(|| format!("{name}: the generated pattern does not mesh"))?;
    // The pattern file and the pressed state are one unit: both to temporaries, then renamed,
    // the state last.
    let mut set = AtomicSet::new();
    let stage = |set: &mut AtomicSet, path: &Path, text: &str| {
        super::out::check_file(path, text)?;
        set.add(path, text.as_bytes())
            .map_err(|(p, e)| anyhow::Error::new(e).context(format!("writing {}", p.display())))
    };
    if let Some(path) = output {
        stage(&mut set, path, &pattern.to_toml_string())?;
    }
    let mut pressed_depth = None;
    if let Some(path) = pressed {
        anyhow::ensure!(
            name == library::eggbox_grid::FAMILY.name,
            "--pressed-state is defined for {} only (a pressed, non-developable shape); fold other families with `foldmat run`",
            library::eggbox_grid::FAMILY.name
        );
        let side = p.get("side");
        let depth = library::eggbox_grid::PRESS_DEPTH_PER_SIDE * side;
        let state = CellState {
            pattern: Some(pattern.clone()),
            pattern_path: output.map(|o| o.display().to_string()),
            material: pattern.material,
            config: library::eggbox_grid::pressed_state(&mesh, side, depth),
            mesh,
        };
        stage(&mut set, path, &state.to_json())?;
        pressed_depth = Some(depth);
    }
    set.commit()
        .map_err(|(p, e)| anyhow::Error::new(e).context(format!("writing {}", p.display())))?;
    if let (Some(path), Some(depth)) = (pressed, pressed_depth) {
        outln!(
            "wrote {} (pressed egg-box, depth {:.3e} m = {} side, {} vertices); homogenize it with `foldmat analyze` or `foldmat homogenize` (the auto reset makes the formed shape stress free)",
            path.display(),
            depth,
            library::eggbox_grid::PRESS_DEPTH_PER_SIDE,
            quality.vertices
        );
    }
    match output {
        Some(path) => {
            outln!(
                "wrote {} ({name}: {}; {} creases; symmetry {symmetry}; mesh check {} vertices)",
                path.display(),
                p.summary(family.params),
                pattern.creases.len(),
                quality.vertices
            );
        }
        None => out!("{}", pattern.to_toml_string()),
    }
    Ok(())
}
