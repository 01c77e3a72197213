//! `foldmat mesh`.

use super::out::{echoln, outln};
use std::path::Path;

use foldmat::mesh::obj::tiled_obj_text;
use foldmat::pattern::AtomicSet;
use serde_json::json;

use foldmat::pipeline::RunSettings;

use super::input::load_pattern;

/// Most vertices of a tiled OBJ patch (about 1 GB of OBJ text).
pub const MAX_TILED_VERTICES: usize = 20_000_000;

pub fn run(
    pattern_path: &Path,
    obj: Option<&Path>,
    tiled_obj: Option<&Path>,
    tiles: usize,
    settings: &RunSettings,
    as_json: bool,
) -> anyhow::Result<()> {
    anyhow::ensure!(tiles >= 1, "--tiles must be at least 1");
    let loaded = load_pattern(pattern_path, settings)?;
    let pattern = loaded
        .state
        .pattern
        .as_ref()
        .expect("a loaded pattern keeps its pattern");
    let mesh = &loaded.state.mesh;
    let c = &loaded.state.config;
    // Both OBJ files as one unit: written to temporaries, renamed only when both are good.
    let mut files = Vec::new();
    if let Some(p) = obj {
        files.push((p, tiled_obj_text(mesh, &c.positions, c.ta, c.tb, 1)));
    }
    if let Some(p) = tiled_obj {
        let vertices = tiles
            .saturating_mul(tiles)
            .saturating_mul(mesh.vertex_count());
        anyhow::ensure!(
            vertices <= MAX_TILED_VERTICES,
            "--tiles {tiles}: the tiled patch would have about {vertices} vertices, at most {MAX_TILED_VERTICES}; lower --tiles"
        );
        files.push((p, tiled_obj_text(mesh, &c.positions, c.ta, c.tb, tiles)));
    }
    let mut set = AtomicSet::new();
    for (p, text) in &files {
        super::out::check_file(p, text)?;
        set.add(p, text.as_bytes())
            .map_err(|(p, e)| anyhow::Error::new(e).context(format!("writing {}", p.display())))?;
    }
    set.commit()
        .map_err(|(p, e)| anyhow::Error::new(e).context(format!("writing {}", p.display())))?;
    let q = loaded.quality;
    if as_json {
        let out = json!({
            "pattern": pattern.name,
            "mesh": q,
            "target_edge_length": pattern.mesh.target_edge_length,
            "requested_min_angle_deg": pattern.mesh.min_angle_deg,
            "creases": pattern.creases.len(),
            "time_s": loaded.mesh_s,
        });
        super::out::json(&out)?;
    } else {
        echoln!(
            "pattern {} ({}): {} creases",
            pattern.name,
            pattern_path.display(),
            pattern.creases.len()
        );
        outln!(
            "mesh: {} vertices, {} triangles, {} crease edges, meshed in {:.3} s",
            q.vertices,
            q.triangles,
            q.crease_edges,
            loaded.mesh_s
        );
        outln!(
            "quality: min angle {:.2} deg (asked {:.1}), max edge {:.3e} m (target {:.3e} m)",
            q.min_angle_deg,
            pattern.mesh.min_angle_deg,
            q.max_edge_length,
            pattern.mesh.target_edge_length
        );
        if let Some(p) = obj {
            echoln!("wrote {}", p.display());
        }
        if let Some(p) = tiled_obj {
            echoln!("wrote {} ({tiles} x {tiles} tiles)", p.display());
        }
    }
    Ok(())
}
