//! `foldmat homogenize`.

use super::out::{echoln, out};
use std::path::Path;

use anyhow::Context;
use foldmat::pipeline::RunSettings;

use super::input::load_cell;
use super::report::{Accuracy, stiffness_json, stiffness_text};
use foldmat::pipeline::estimate::{Cell, Resolution, edge_length, estimate_error};

pub fn run(input: &Path, settings: &RunSettings, as_json: bool) -> anyhow::Result<()> {
    let loaded = load_cell(input, settings)?;
    let s = &loaded.state;
    let h = foldmat::pipeline::homogenize(&s.mesh, &s.material, &s.config, settings)
        .with_context(|| format!("{}: homogenization failed", input.display()))?;
    // A flat pattern is estimated from the flat sheet on a coarser mesh; a state file has one
    // mesh and nothing coarser to compare with.
    let estimate = match &s.pattern {
        Some(p)
            if settings.accuracy.estimate
                && s.pattern_path
                    .as_deref()
                    .is_some_and(|f| f.ends_with(".toml"))
                && edge_length(p, settings) * 1.05 < p.coarsest_edge_length() =>
        {
            Some(
                estimate_error(
                    p,
                    settings,
                    (
                        edge_length(p, settings),
                        Resolution::of(&loaded.quality, settings.mesh.apply(p).mesh.is_graded()),
                    ),
                    &h.stiffness,
                    Cell::Flat,
                )
                .with_context(|| format!("{}: error estimate", input.display()))?,
            )
        }
        _ => None,
    };
    let accuracy = Accuracy {
        estimate,
        ..Accuracy::none()
    };
    if as_json {
        let mut v = stiffness_json(&h, &s.material, &loaded.quality, loaded.mesh_s, &accuracy);
        v["input"] = input.display().to_string().into();
        super::out::json(&v)?;
    } else {
        echoln!("{}", input.display());
        out!(
            "{}",
            stiffness_text(&h, &s.material, &loaded.quality, loaded.mesh_s, &accuracy)
        );
    }
    Ok(())
}
