//! `foldmat analyze STATE_OR_K_JSON`: polar profiles, symmetry, coupling, centrosymmetry.

use super::out::{echoln, out};
use std::path::Path;

use anyhow::Context;
use foldmat::PlateStiffness;
use foldmat::pipeline::{self, RunSettings};
use foldmat::state::{CellState, STATE_FORMAT};
use serde_json::{Value, json};

use super::analysis_report::{Report, json_fields, plot, text};

/// Reads K from `homogenize --json` (`K`) or `run --json` (`stiffness.K`) output.
fn stiffness_from_json(v: &Value) -> Option<PlateStiffness> {
    let k = v
        .get("K")
        .or_else(|| v.get("stiffness").and_then(|s| s.get("K")))?;
    let rows = k.as_array()?;
    if rows.len() != 6 {
        return None;
    }
    let mut m = [[0.0; 6]; 6];
    for (i, row) in rows.iter().enumerate() {
        let row = row.as_array()?;
        if row.len() != 6 {
            return None;
        }
        for (j, x) in row.iter().enumerate() {
            m[i][j] = x.as_f64()?;
        }
    }
    Some(PlateStiffness { k: m })
}

pub fn run(
    input: &Path,
    settings: &RunSettings,
    as_json: bool,
    plot_path: Option<&Path>,
) -> anyhow::Result<()> {
    let text_in =
        std::fs::read_to_string(input).with_context(|| format!("reading {}", input.display()))?;
    let v: Value =
        serde_json::from_str(&text_in).with_context(|| format!("{}: not JSON", input.display()))?;
    // A state is homogenized and analysed as `run` analyses its folded state (centrosymmetry
    // of the relaxed cell); a K is analysed alone.
    let (k, state, relaxed, extra, report) = if v.get("format").and_then(|f| f.as_str())
        == Some(STATE_FORMAT)
    {
        let state = CellState::from_json(&text_in, &input.display().to_string())?;
        let m = pipeline::material(&state.mesh, &state.material, &state.config, settings)
            .with_context(|| format!("{}: homogenization failed", input.display()))?;
        let h = m.homogenized;
        let report = Report::of_cell(
            m.analysis
                .with_context(|| format!("{}: analysing the stiffness", input.display()))?,
        )?;
        let extra = json!({ "reference_plane_z": h.reference_plane_z, "cell_area": h.cell_area });
        (h.stiffness, Some(state), Some(h.relaxed), extra, report)
    } else {
        let k = stiffness_from_json(&v).with_context(|| {
                format!("{}: expected a cell state or a JSON object with a 6x6 \"K\" (homogenize --json) or \"stiffness\".\"K\" (run --json)", input.display())
            })?;
        let report = Report::of_stiffness(
            pipeline::analyze_k(&k, settings)
                .with_context(|| format!("{}: analysing the stiffness", input.display()))?,
        );
        (k, None, None, json!({}), report)
    };
    if let Some(p) = plot_path {
        let title = input
            .file_name()
            .and_then(|s| s.to_str())
            .unwrap_or("analysis");
        plot(
            p,
            &report,
            state.as_ref().and_then(|s| s.pattern.as_ref()),
            title,
            state
                .as_ref()
                .zip(relaxed.as_ref())
                .map(|(s, r)| (&s.mesh, r)),
        )?;
    }
    if as_json {
        let mut out = json!({ "input": input.display().to_string(), "K": k.k, "A": k.a(), "B": k.b(), "D": k.d() });
        for (key, val) in extra.as_object().unwrap() {
            out[key] = val.clone();
        }
        json_fields(&report, &mut out);
        super::out::json(&out)?;
    } else {
        echoln!("{}", input.display());
        out!("{}", text(&report, 5));
        if let Some(p) = plot_path {
            echoln!("wrote {}", p.display());
        }
    }
    Ok(())
}
