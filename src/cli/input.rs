//! Loading what a command works on: a pattern (meshed through the pipeline, flat) or a cell
//! state.

use std::path::Path;

use anyhow::Context;
use foldmat::mesh::MeshQuality;
use foldmat::pattern::Pattern;
use foldmat::pipeline::{self, RunSettings};
use foldmat::shell::config::CellConfig;
use foldmat::state::CellState;

/// A loaded cell and how long meshing took.
pub struct Loaded {
    pub state: CellState,
    pub quality: MeshQuality,
    pub mesh_s: f64,
}

/// Loads a pattern file and meshes it with the settings' mesh overrides.
pub fn load_pattern(path: &Path, settings: &RunSettings) -> anyhow::Result<Loaded> {
    let pattern = Pattern::load(path)?;
    let m = pipeline::mesh(&pattern, settings)
        .with_context(|| format!("{}: meshing failed", path.display()))?;
    let config = CellConfig::flat(&m.mesh);
    Ok(Loaded {
        state: CellState {
            material: m.pattern.material,
            pattern: Some(m.pattern),
            pattern_path: Some(path.display().to_string()),
            mesh: m.mesh,
            config,
        },
        quality: m.quality,
        mesh_s: m.time_s,
    })
}

/// Loads a pattern (.toml, meshed with the settings' overrides) or a cell state (.json, which
/// takes no mesh overrides).
pub fn load_cell(path: &Path, settings: &RunSettings) -> anyhow::Result<Loaded> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("toml") => load_pattern(path, settings),
        Some("json") => {
            anyhow::ensure!(
                settings.mesh.is_empty(),
                "--edge-length and --min-angle apply to patterns, not to cell states"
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
