//! `foldmat homogenize`.

use super::out::{echoln, out};
use std::path::Path;

use anyhow::Context;
use foldmat::pipeline::RunSettings;

use super::input::load_cell;
use super::report::{stiffness_json, stiffness_text};

pub fn run(input: &Path, settings: &RunSettings, as_json: bool) -> anyhow::Result<()> {
    let loaded = load_cell(input, settings)?;
    let s = &loaded.state;
    let h = foldmat::pipeline::homogenize(&s.mesh, &s.material, &s.config, settings)
        .with_context(|| format!("{}: homogenization failed", input.display()))?;
    if as_json {
        let mut v = stiffness_json(&h, &s.material, &loaded.quality, loaded.mesh_s);
        v["input"] = input.display().to_string().into();
        super::out::json(&v)?;
    } else {
        echoln!("{}", input.display());
        out!(
            "{}",
            stiffness_text(&h, &s.material, &loaded.quality, loaded.mesh_s)
        );
    }
    Ok(())
}
