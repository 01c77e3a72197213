//! Trajectory files: JSON lines. Line 1 is a header (format, pattern, mesh, material, settings,
//! crease modes); every further line is one step `{"step", "stats", "config"}` with the step's
//! statistics ([`super::FoldStep`]) and its state (positions, t_a, t_b). Written atomically.

use std::path::Path;

use serde_json::json;

use super::{FoldOutcome, FoldSettings};
use crate::mesh::PeriodicMesh;
use crate::mesh::record::MeshRecord;
use crate::pattern::material::Material;
use crate::pattern::{Pattern, write_atomic};

/// The format tag of the header line.
pub const TRAJECTORY_FORMAT: &str = "foldmat-trajectory";

/// The trajectory as JSON-lines text.
pub fn to_json_lines(
    outcome: &FoldOutcome,
    mesh: &PeriodicMesh,
    material: &Material,
    pattern: Option<&Pattern>,
    settings: &FoldSettings,
) -> String {
    let header = json!({
        "format": TRAJECTORY_FORMAT,
        "version": 1,
        "pattern": pattern,
        "material": material,
        "mesh": MeshRecord::from_mesh(mesh),
        "settings": settings,
        "modes": outcome.modes.iter().map(|m| json!({
            "rank": m.rank, "eigen_index": m.eigen_index, "eigenvalue": m.eigenvalue,
            "agreement": m.agreement, "picture": m.picture, "source": m.source,
        })).collect::<Vec<_>>(),
        "chosen_mode": outcome.chosen_mode,
        "stop": outcome.stop,
        "steps": outcome.steps.len(),
    });
    let mut out = serde_json::to_string(&header).expect("header serializes");
    out.push('\n');
    for (stats, config) in outcome.steps.iter().zip(&outcome.states) {
        out += &serde_json::to_string(
            &json!({ "step": stats.step, "stats": stats, "config": config }),
        )
        .expect("step serializes");
        out.push('\n');
    }
    out
}

/// Writes the trajectory atomically.
pub fn write(
    path: &Path,
    outcome: &FoldOutcome,
    mesh: &PeriodicMesh,
    material: &Material,
    pattern: Option<&Pattern>,
    settings: &FoldSettings,
) -> std::io::Result<()> {
    write_atomic(
        path,
        to_json_lines(outcome, mesh, material, pattern, settings).as_bytes(),
    )
}
