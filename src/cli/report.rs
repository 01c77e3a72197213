//! Human and JSON renderings of a homogenization result (schema in the README).

use foldmat::Material;
use foldmat::homogenize::Homogenized;
use foldmat::mesh::MeshQuality;
use foldmat::pipeline::LevelSummary;
use foldmat::pipeline::estimate::ErrorEstimate;
use serde_json::{Value, json};

/// How accurate a reported K is.
pub struct Accuracy<'a> {
    /// K's error estimate, if one was made.
    pub estimate: Option<ErrorEstimate>,
    /// Whether it met the tolerance asked for.
    pub meets_tolerance: Option<bool>,
    /// The tolerance asked for.
    pub tolerance: Option<f64>,
    /// The meshes computed.
    pub levels: &'a [LevelSummary],
}

impl Accuracy<'_> {
    /// No estimate (e.g. a cell state: one mesh, nothing coarser to compare with).
    pub fn none() -> Accuracy<'static> {
        Accuracy {
            estimate: None,
            meets_tolerance: None,
            tolerance: None,
            levels: &[],
        }
    }

    /// The `error_estimate` JSON object (null without an estimate).
    fn json(&self) -> Value {
        match &self.estimate {
            None => Value::Null,
            Some(e) => json!({
                "relative": { "A": e.relative.a, "B": e.relative.b, "D": e.relative.d, "K": e.relative.k },
                "method": if e.observed_order.is_some() {
                    "three meshes (grid convergence index): 1.25 |K_h - K_rh| / (r^p - 1) per block with the observed order p clamped to [0.5, 2] (the assumed order above 3), relative Frobenius norms, B against sqrt(|A||D|)"
                } else {
                    "one coarser solve (Richardson): |K_h - K_rh| / (r^p - 1) per block with the assumed order p, relative Frobenius norms, B against sqrt(|A||D|)"
                },
                "observed_order": e.observed_order.filter(|p| p.is_finite()),
                "edge_length_m": e.edge_length,
                "coarse_edge_length_m": e.coarse_edge_length,
                "coarse_vertices": e.coarse_vertices,
                "assumed_order": e.assumed_order,
                "effective_refinement": e.effective_refinement,
                "significant_digits": e.significant_digits(),
                "coarse_time_s": e.coarse_time.wall_s,
                "tolerance": self.tolerance,
                "meets_tolerance": self.meets_tolerance,
                "levels": self.levels,
            }),
        }
    }

    /// Significant digits to print K with.
    fn digits(&self) -> usize {
        self.estimate.map_or(6, |e| e.significant_digits())
    }

    /// The text lines.
    fn text(&self) -> String {
        let Some(e) = &self.estimate else {
            return "error estimate: none (one mesh only; K printed to 6 digits)\n".into();
        };
        let pct = |v: f64| format!("{:.2} %", 100.0 * v);
        let order = match e.observed_order {
            Some(p) => format!(
                "order {:.2} observed on three meshes, {:.2} used, safety factor 1.25",
                p, e.assumed_order
            ),
            None => format!("assumed order {}", e.assumed_order),
        };
        let mut s = format!(
            "estimated error of K: A {}, B {}, D {} (from a coarser solve at edge {:.3e} m, {} vertices, mesh ratio {:.3}, {order}): {} significant digits shown\n",
            pct(e.relative.a),
            pct(e.relative.b),
            pct(e.relative.d),
            e.coarse_edge_length,
            e.coarse_vertices,
            e.effective_refinement,
            e.significant_digits()
        );
        if let (Some(tol), Some(met)) = (self.tolerance, self.meets_tolerance) {
            s += &format!(
                "tolerance {}: {} after {} meshes ({})\n",
                pct(tol),
                if met {
                    "met".to_string()
                } else if let Some((l, [from, to])) = self
                    .levels
                    .iter()
                    .rev()
                    .take(3)
                    .find_map(|l| l.left_symmetric_path.map(|d| (l, d)))
                {
                    format!(
                        "NOT met (the fold of the {}-vertex mesh left the symmetric states between {from:.2} and {to:.2} deg: its K is another branch's; --branch symmetric keeps the path symmetric)",
                        l.vertices
                    )
                } else if e.relative.k <= tol {
                    format!(
                        "NOT met (the estimate is below it, but the last meshes are not asymptotic: observed order {})",
                        e.observed_order
                            .map_or("none (two meshes)".into(), |p| format!("{p:.2}"))
                    )
                } else {
                    "NOT met".to_string()
                },
                self.levels.len(),
                self.levels
                    .iter()
                    .map(|l| match l.estimated_error {
                        Some(x) => format!("{} v: {}", l.vertices, pct(x)),
                        None => format!("{} v", l.vertices),
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        s
    }
}

/// The `homogenize --json` object.
pub fn stiffness_json(
    h: &Homogenized,
    material: &Material,
    quality: &MeshQuality,
    mesh_s: f64,
    accuracy: &Accuracy,
) -> Value {
    let k = &h.stiffness;
    let mut out = json!({
        "error_estimate": accuracy.json(),
        "A": k.a(),
        "B": k.b(),
        "D": k.d(),
        "K": k.k,
        "units": { "A": "N/m", "B": "N", "D": "N m", "reference_plane_z": "m", "cell_area": "m^2" },
        "strain_convention": "s = (eps_xx, eps_yy, gamma_xy, k_xx, k_yy, k_xy), engineering shear and twist, k = -(w_xx, w_yy, 2 w_xy)",
        "reference_plane_z": h.reference_plane_z,
        "cell_area": h.cell_area,
        "mesh": quality,
        "material": material,
        "plastic_reset": { "applied": h.reset, "fallback_reason": h.reset_fallback, "residual_energy_J": h.residual_energy },
        "relaxation": {
            "iterations": h.relaxation.iterations,
            "max_displacement_m": h.relaxation_max_displacement,
            "energy_J": h.relaxation.value,
        },
        "fluctuation": {
            "unknowns": h.fluctuation_unknowns,
            "factor_nnz": h.factor_nnz,
            "inertia": h.fluctuation_inertia,
        },
        "timings_s": {
            "mesh": mesh_s,
            "reset": h.timings.reset,
            "relax": h.timings.relax,
            "symbolic": h.timings.symbolic,
            "assemble": h.timings.assemble,
            "factorize": h.timings.factorize,
            "solve": h.timings.solve,
            "integrate": h.timings.integrate,
            "homogenize": h.timings.total,
        },
    });
    // Present only where they apply (the JSON writer takes no nulls).
    if let Some(s) = &h.symmetry {
        out["fluctuation"]["symmetry"] = json!(s);
    }
    if let Some(why) = &h.symmetry_fallback {
        out["fluctuation"]["symmetry_fallback"] = json!(why);
    }
    out
}

/// A 3x3 block with `digits` significant digits.
fn matrix(name: &str, unit: &str, m: [[f64; 3]; 3], digits: usize) -> String {
    let p = digits.saturating_sub(1);
    let mut s = format!("{name} [{unit}] =\n");
    for row in m {
        s += &format!(
            "  [{:>13.p$e} {:>13.p$e} {:>13.p$e}]\n",
            row[0], row[1], row[2]
        );
    }
    s
}

/// The human-readable report.
pub fn stiffness_text(
    h: &Homogenized,
    material: &Material,
    quality: &MeshQuality,
    mesh_s: f64,
    accuracy: &Accuracy,
) -> String {
    let k = &h.stiffness;
    let mut s = String::new();
    s += &format!(
        "mesh: {} vertices, {} triangles, {} crease edges (min angle {:.1} deg, max edge {:.3e} m)\n",
        quality.vertices,
        quality.triangles,
        quality.crease_edges,
        quality.min_angle_deg,
        quality.max_edge_length
    );
    s += &format!(
        "material: E = {:.4e} Pa, nu = {}, h = {:.4e} m\n",
        material.youngs_modulus, material.poisson_ratio, material.thickness
    );
    s += &format!(
        "cell: projected area {:.5e} m^2; reference plane z = {:.5e} m (area-weighted centroid; B and D are about this plane)\n",
        h.cell_area, h.reference_plane_z
    );
    s += &format!(
        "plastic reset: {}, residual energy {:.3e} J",
        h.reset.name(),
        h.residual_energy
    );
    s += &match &h.reset_fallback {
        Some(why) => format!(" (auto fell back from the creases-only reset: {why})\n"),
        None => "\n".into(),
    };
    s += &format!(
        "relaxation: {} Newton iterations, vertices moved at most {:.3e} m\n",
        h.relaxation.iterations, h.relaxation_max_displacement
    );
    s += "strains s = (eps_xx, eps_yy, gamma_xy, k_xx, k_yy, k_xy), engineering shear and twist\n";
    let digits = accuracy.digits();
    s += &accuracy.text();
    s += &matrix("A", "N/m", k.a(), digits);
    s += &matrix("B", "N", k.b(), digits);
    s += &matrix("D", "N m", k.d(), digits);
    let t = &h.timings;
    s += &format!(
        "time: mesh {:.3} s, homogenize {:.3} s (relax {:.3}, assemble {:.3}, factorize {:.3}, solves {:.3}, integrate {:.3})\n",
        mesh_s, t.total, t.relax, t.assemble, t.factorize, t.solve, t.integrate
    );
    s
}
