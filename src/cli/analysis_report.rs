//! The analysis summary shared by `analyze` and `run`: profiles, symmetry classes, coupling,
//! centrosymmetry, and the Fig. 9-style plot.

use foldmat::mesh::PeriodicMesh;
use foldmat::mesh::obj::tile;
use foldmat::shell::config::CellConfig;
use std::path::Path;

use anyhow::Context;
use foldmat::analysis::StiffnessAnalysis;
use foldmat::analysis::centrosymmetry::CentrosymmetryReport;
use foldmat::analysis::plot::{PlotCrease, PlotInput, write_plot};
use foldmat::pattern::Pattern;
use foldmat::pattern::geometry::sample_curve;
use foldmat::pipeline::CellAnalysis;
use serde_json::{Value, json};

/// Analysis of a stiffness and, when the cell is known, its centrosymmetry.
pub struct Report {
    pub analysis: StiffnessAnalysis,
    pub centrosymmetry: Option<CentrosymmetryReport>,
}

impl Report {
    /// The report of a pipeline analysis of a cell (a failed centrosymmetry test fails it).
    pub fn of_cell(a: CellAnalysis) -> anyhow::Result<Self> {
        Ok(Self {
            analysis: a.stiffness,
            centrosymmetry: Some(a.centrosymmetry.context("centrosymmetry check")?),
        })
    }

    /// The report of a stiffness alone (no cell to test for centrosymmetry).
    pub fn of_stiffness(analysis: StiffnessAnalysis) -> Self {
        Self {
            analysis,
            centrosymmetry: None,
        }
    }
}

/// The JSON fields `profiles`, `symmetry`, `coupling`, `summary`, `centrosymmetry`.
pub fn json_fields(r: &Report, into: &mut Value) {
    let a = &r.analysis;
    into["profiles"] = serde_json::to_value(&a.profiles).unwrap();
    into["symmetry"] = json!({ "A": a.membrane_symmetry, "D": a.bending_symmetry });
    into["coupling"] = serde_json::to_value(a.coupling).unwrap();
    into["summary"] = serde_json::to_value(a.summary).unwrap();
    into["analysis_units"] = serde_json::to_value(a.units).unwrap();
    into["centrosymmetry"] = match &r.centrosymmetry {
        Some(c) => serde_json::to_value(c).unwrap(),
        None => Value::Null,
    };
}

/// The summary as text; stiffness extremes with `digits` significant digits (what K's error
/// estimate leaves meaningful; at most 5).
pub fn text(r: &Report, digits: usize) -> String {
    let p = digits.clamp(1, 5) - 1;
    let a = &r.analysis;
    let s = &a.summary;
    let class = |sym: &foldmat::analysis::symmetry::SymmetryReport| match sym.principal_angle_deg {
        Some(t) => format!(
            "{} (principal axis {t:.1} deg)",
            serde_json::to_value(sym.class)
                .unwrap()
                .as_str()
                .unwrap_or("?")
        ),
        None => serde_json::to_value(sym.class)
            .unwrap()
            .as_str()
            .unwrap_or("?")
            .to_string(),
    };
    let mut out = String::new();
    out += &format!(
        "membrane stiffness: max {:.p$e} N/m at {:.1} deg, min {:.p$e} N/m at {:.1} deg\n",
        s.membrane_stiffness_max.value,
        s.membrane_stiffness_max.alpha_deg,
        s.membrane_stiffness_min.value,
        s.membrane_stiffness_min.alpha_deg
    );
    out += &format!(
        "bending stiffness:  max {:.p$e} N m at {:.1} deg, min {:.p$e} N m at {:.1} deg\n",
        s.bending_stiffness_max.value,
        s.bending_stiffness_max.alpha_deg,
        s.bending_stiffness_min.value,
        s.bending_stiffness_min.alpha_deg
    );
    out += &format!(
        "Poisson ratios: membrane {:+.3} .. {:+.3}, bending {:+.3} .. {:+.3}\n",
        s.membrane_poisson_min.value,
        s.membrane_poisson_max.value,
        s.bending_poisson_min.value,
        s.bending_poisson_max.value
    );
    out += &format!(
        "symmetry: A {}, D {}\n",
        class(&a.membrane_symmetry),
        class(&a.bending_symmetry)
    );
    out += &format!(
        "coupling: |B|/sqrt(|A||D|) = {:.3e} ({}), eta max {:.3e} 1/m at {:.1} deg\n",
        a.coupling.ratio,
        if a.coupling.vanishes {
            "B vanishes"
        } else {
            "B does not vanish"
        },
        s.coupling_max.value,
        s.coupling_max.alpha_deg
    );
    if let Some(c) = &r.centrosymmetry {
        out += &format!(
            "centrosymmetry: d_avg/L = {:.3e} ({}; paper's 0.1 L test: {})\n",
            c.d_avg_over_l,
            if c.centrosymmetric {
                "centrosymmetric"
            } else {
                "not centrosymmetric"
            },
            if c.centrosymmetric_paper {
                "passes"
            } else {
                "fails"
            }
        );
    }
    out
}

/// Writes the Fig. 9-style row: crease pattern (when known) and the five polar plots.
/// Writes the Fig. 9-style row; with `folded` (the periodic mesh and a folded configuration)
/// the row starts with a 2 x 2 patch of the folded sheet.
pub fn plot(
    path: &Path,
    r: &Report,
    pattern: Option<&Pattern>,
    title: &str,
    folded: Option<(&PeriodicMesh, &CellConfig)>,
) -> anyhow::Result<()> {
    let patch = folded.map(|(mesh, x)| tile(mesh, &x.positions, x.ta, x.tb, [2, 2]));
    let creases: Vec<PlotCrease> = pattern
        .map(|p| {
            p.creases
                .iter()
                .map(|c| PlotCrease {
                    points: sample_curve(&c.curve, p.mesh.target_edge_length, 8).0,
                    assignment: c.assignment,
                })
                .collect()
        })
        .unwrap_or_default();
    let input = PlotInput {
        title: Some(title),
        lattice: pattern.map(|p| p.lattice),
        creases: &creases,
        profiles: &r.analysis.profiles,
        previous: None,
        folded: patch.as_ref().map(|m| (m, "2 x 2 cells")),
    };
    write_plot(path, &input).with_context(|| format!("writing {}", path.display()))
}
