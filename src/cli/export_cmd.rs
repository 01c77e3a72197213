//! `foldmat export`: a pattern as a tiled SVG or a FOLD file, a folded state as FOLD / STL.

use std::path::Path;

use anyhow::Context;
use foldmat::exchange::fold::{write_fold_folded, write_fold_pattern};
use foldmat::exchange::svg::{SvgStyle, write_svg};
use foldmat::mesh::PeriodicMesh;
use foldmat::mesh::obj::{rest_state, tile};
use foldmat::mesh::record::MeshRecord;
use foldmat::pattern::{Pattern, write_atomic};
use foldmat::shell::config::CellConfig;
use foldmat::state::CellState;

/// Options of `foldmat export`, as given on the command line.
pub struct ExportArgs<'a> {
    pub input: &'a Path,
    pub svg: Option<&'a Path>,
    pub fold: Option<&'a Path>,
    pub stl: Option<&'a Path>,
    pub gltf: Option<&'a Path>,
    pub tiles: &'a str,
    pub style: &'a str,
}

pub(super) fn parse_tiles(s: &str) -> anyhow::Result<[usize; 2]> {
    let (a, b) = s.split_once(['x', 'X']).unwrap_or((s, s));
    let n: usize = a
        .trim()
        .parse()
        .with_context(|| format!("--tiles {s:?}: expected NxM"))?;
    let m: usize = b
        .trim()
        .parse()
        .with_context(|| format!("--tiles {s:?}: expected NxM"))?;
    anyhow::ensure!(
        (1..=200).contains(&n) && (1..=200).contains(&m),
        "--tiles {s:?}: each count must lie in 1..=200"
    );
    Ok([n, m])
}

fn write(path: &Path, text: &[u8]) -> anyhow::Result<()> {
    write_atomic(path, text).with_context(|| format!("writing {}", path.display()))?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// A trajectory (`foldmat fold`'s JSON lines): every step a FOLD frame; STL of the last one.
fn trajectory(a: &ExportArgs, tiles: [usize; 2]) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(a.input)
        .with_context(|| format!("reading {}", a.input.display()))?;
    let mut lines = text.lines();
    let header: serde_json::Value = serde_json::from_str(lines.next().unwrap_or(""))
        .with_context(|| format!("{}: line 1 is not a trajectory header", a.input.display()))?;
    let record: MeshRecord = serde_json::from_value(header["mesh"].clone())
        .with_context(|| format!("{}: the header's mesh", a.input.display()))?;
    let mesh: PeriodicMesh = record
        .to_mesh()
        .with_context(|| format!("{}: the header's mesh", a.input.display()))?;
    let mut steps = Vec::new();
    let mut last = None;
    for (i, l) in lines.enumerate() {
        let v: serde_json::Value = serde_json::from_str(l)
            .with_context(|| format!("{}: line {} is not JSON", a.input.display(), i + 2))?;
        let c: CellConfig = serde_json::from_value(v["config"].clone())
            .with_context(|| format!("{}: line {}: config", a.input.display(), i + 2))?;
        let t = tile(&mesh, &c.positions, c.ta, c.tb, tiles);
        steps.push(t.positions.clone());
        last = Some(t);
    }
    let last = last.with_context(|| format!("{}: no steps", a.input.display()))?;
    let (x0, ta0, tb0) = rest_state(&mesh);
    let flat = tile(&mesh, &x0, ta0, tb0, tiles);
    let title = header["pattern"]["name"]
        .as_str()
        .unwrap_or("trajectory")
        .to_owned();
    anyhow::ensure!(a.svg.is_none(), "--svg needs a pattern file (.toml)");
    if let Some(f) = a.fold {
        write(
            f,
            write_fold_folded(&title, &last, &flat.positions, &steps).as_bytes(),
        )?;
    }
    if let Some(f) = a.stl {
        write(f, &foldmat::exchange::stl::write_stl(&title, &last))?;
    }
    if let Some(f) = a.gltf {
        write(
            f,
            foldmat::exchange::gltf::write_gltf(&title, &last).as_bytes(),
        )?;
    }
    Ok(())
}

pub fn run(a: &ExportArgs) -> anyhow::Result<()> {
    let tiles = parse_tiles(a.tiles)?;
    let style: SvgStyle = a.style.parse()?;
    anyhow::ensure!(
        a.svg.is_some() || a.fold.is_some() || a.stl.is_some() || a.gltf.is_some(),
        "nothing to write: give --svg, --fold, --stl or --gltf"
    );
    let ext = a
        .input
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext == "jsonl" {
        return trajectory(a, tiles);
    }
    if ext != "json" {
        let p = Pattern::load(a.input)?;
        if let Some(f) = a.svg {
            write(f, write_svg(&p, tiles, style).as_bytes())?;
        }
        if let Some(f) = a.fold {
            write(f, write_fold_pattern(&p, tiles).as_bytes())?;
        }
        anyhow::ensure!(
            a.stl.is_none() && a.gltf.is_none(),
            "--stl and --gltf need a folded cell state (.json from `foldmat fold`), not a pattern"
        );
        return Ok(());
    }
    let s = CellState::load(a.input)?;
    anyhow::ensure!(
        a.svg.is_none(),
        "--svg needs a pattern file (.toml); a cell state is folded"
    );
    let c = &s.config;
    let folded = tile(&s.mesh, &c.positions, c.ta, c.tb, tiles);
    let (x0, ta0, tb0) = rest_state(&s.mesh);
    let flat = tile(&s.mesh, &x0, ta0, tb0, tiles);
    let title = s
        .pattern
        .as_ref()
        .map(|p| p.name.clone())
        .unwrap_or_else(|| a.input.display().to_string());
    if let Some(f) = a.fold {
        let text = write_fold_folded(
            &title,
            &folded,
            &flat.positions,
            std::slice::from_ref(&folded.positions),
        );
        write(f, text.as_bytes())?;
    }
    if let Some(f) = a.stl {
        write(f, &foldmat::exchange::stl::write_stl(&title, &folded))?;
    }
    if let Some(f) = a.gltf {
        write(
            f,
            foldmat::exchange::gltf::write_gltf(&title, &folded).as_bytes(),
        )?;
    }
    Ok(())
}
