//! `foldmat export`: a pattern as a tiled SVG or a FOLD file, a folded state as FOLD / STL.

use std::path::Path;

use anyhow::Context;
use foldmat::exchange::fold::{write_fold_folded, write_fold_pattern};
use foldmat::exchange::svg::{SvgStyle, write_svg};
use foldmat::mesh::obj::{rest_state, tile};
use foldmat::pattern::{Pattern, write_atomic};
use foldmat::state::CellState;

/// Options of `foldmat export`, as given on the command line.
pub struct ExportArgs<'a> {
    pub input: &'a Path,
    pub svg: Option<&'a Path>,
    pub fold: Option<&'a Path>,
    pub stl: Option<&'a Path>,
    pub tiles: &'a str,
    pub style: &'a str,
}

fn parse_tiles(s: &str) -> anyhow::Result<[usize; 2]> {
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

pub fn run(a: &ExportArgs) -> anyhow::Result<()> {
    let tiles = parse_tiles(a.tiles)?;
    let style: SvgStyle = a.style.parse()?;
    anyhow::ensure!(
        a.svg.is_some() || a.fold.is_some() || a.stl.is_some(),
        "nothing to write: give --svg, --fold or --stl"
    );
    let is_state = a
        .input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if !is_state {
        let p = Pattern::load(a.input)?;
        if let Some(f) = a.svg {
            write(f, write_svg(&p, tiles, style).as_bytes())?;
        }
        if let Some(f) = a.fold {
            write(f, write_fold_pattern(&p, tiles).as_bytes())?;
        }
        anyhow::ensure!(
            a.stl.is_none(),
            "--stl needs a folded cell state (.json from `foldmat fold`), not a pattern"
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
            &[folded.positions.clone()],
        );
        write(f, text.as_bytes())?;
    }
    if let Some(f) = a.stl {
        write(f, &foldmat::exchange::stl::write_stl(&title, &folded))?;
    }
    Ok(())
}
