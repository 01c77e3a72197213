//! Loading what a command works on: a pattern (meshed, flat) or a cell state.

use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use foldmat::mesh::{MeshQuality, mesh_pattern};
use foldmat::pattern::Pattern;
use foldmat::shell::config::CellConfig;
use foldmat::state::CellState;

/// A loaded cell and how long meshing took.
pub struct Loaded {
    pub state: CellState,
    pub quality: MeshQuality,
    pub mesh_s: f64,
}

/// Loads and meshes a pattern file, with an optional edge-length override.
pub fn load_pattern(path: &Path, edge_length: Option<f64>) -> anyhow::Result<(Pattern, Loaded)> {
    let mut pattern = Pattern::load(path)?;
    if let Some(l) = edge_length {
        anyhow::ensure!(
            l.is_finite() && l > 0.0,
            "--edge-length must be a positive length in metres, got {l}"
        );
        pattern.mesh.target_edge_length = l;
    }
    let t = Instant::now();
    let (mesh, quality) =
        mesh_pattern(&pattern).with_context(|| format!("{}: meshing failed", path.display()))?;
    let mesh_s = t.elapsed().as_secs_f64();
    let config = CellConfig::flat(&mesh);
    let state = CellState {
        pattern: Some(pattern.clone()),
        pattern_path: Some(path.display().to_string()),
        material: pattern.material,
        mesh,
        config,
    };
    Ok((
        pattern,
        Loaded {
            state,
            quality,
            mesh_s,
        },
    ))
}

/// Loads a pattern (.toml) or a cell state (.json).
pub fn load_cell(path: &Path, edge_length: Option<f64>) -> anyhow::Result<Loaded> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("toml") => Ok(load_pattern(path, edge_length)?.1),
        Some("json") => {
            anyhow::ensure!(
                edge_length.is_none(),
                "--edge-length applies to patterns, not to cell states"
            );
            let state = CellState::load(path)?;
            let quality = MeshQuality::of(&state.mesh);
            Ok(Loaded {
                state,
                quality,
                mesh_s: 0.0,
            })
        }
        _ => anyhow::bail!(
            "{}: expected a pattern (.toml) or a cell state (.json)",
            path.display()
        ),
    }
}
