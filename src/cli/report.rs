//! Human and JSON renderings of a homogenization result (schema in the README).

use foldmat::Material;
use foldmat::homogenize::Homogenized;
use foldmat::mesh::MeshQuality;
use serde_json::{Value, json};

/// The `homogenize --json` object.
pub fn stiffness_json(
    h: &Homogenized,
    material: &Material,
    quality: &MeshQuality,
    mesh_s: f64,
) -> Value {
    let k = &h.stiffness;
    json!({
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
    })
}

fn matrix(name: &str, unit: &str, m: [[f64; 3]; 3]) -> String {
    let mut s = format!("{name} [{unit}] =\n");
    for row in m {
        s += &format!(
            "  [{:>13.5e} {:>13.5e} {:>13.5e}]\n",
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
    s += &matrix("A", "N/m", k.a());
    s += &matrix("B", "N", k.b());
    s += &matrix("D", "N m", k.d());
    let t = &h.timings;
    s += &format!(
        "time: mesh {:.3} s, homogenize {:.3} s (relax {:.3}, assemble {:.3}, factorize {:.3}, solves {:.3}, integrate {:.3})\n",
        mesh_s, t.total, t.relax, t.assemble, t.factorize, t.solve, t.integrate
    );
    s
}
