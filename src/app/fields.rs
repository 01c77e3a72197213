//! Per-triangle fields the 3D view colours by, evaluated with the library's element kernels
//! (no numerics of the app's own): the largest principal membrane strain and the bending energy
//! per unit rest area.

use crate::mesh::PeriodicMesh;
use crate::pattern::material::Material;
use crate::shell::bending::{self, BendingRest};
use crate::shell::config::CellConfig;
use crate::shell::energy::ShellEnergy;
use crate::shell::membrane;

/// Rest data of a mesh for evaluating the fields.
pub struct FieldRest {
    energy: ShellEnergy,
    /// For each bending element, its triangle.
    bending_triangle: Vec<u32>,
}

/// Largest |principal value| of a symmetric 2x2 tensor.
fn principal_magnitude(g: [[f64; 2]; 2]) -> f64 {
    let m = 0.5 * (g[0][0] + g[1][1]);
    let r = (0.25 * (g[0][0] - g[1][1]).powi(2) + g[0][1] * g[1][0])
        .max(0.0)
        .sqrt();
    (m + r).abs().max((m - r).abs())
}

impl FieldRest {
    /// Builds the rest data (flat rest state, free creases).
    pub fn new(mesh: &PeriodicMesh, material: Material) -> Result<Self, String> {
        let energy = ShellEnergy::free_creases(mesh, material).map_err(|e| e.to_string())?;
        let bending_triangle = mesh.bending_stencils().iter().map(|s| s.triangle).collect();
        Ok(Self {
            energy,
            bending_triangle,
        })
    }

    /// Largest principal Green strain per triangle \[-\].
    pub fn membrane_strain(&self, config: &CellConfig) -> Vec<f64> {
        self.energy
            .membrane_rest()
            .iter()
            .zip(self.energy.membrane_corners())
            .map(|(r, c)| principal_magnitude(membrane::green_strain(r, &config.corners(c))))
            .collect()
    }

    /// Bending energy per unit rest area per triangle \[J/m^2\] (0 where a kernel fails).
    pub fn bending_density(&self, config: &CellConfig, triangles: usize) -> Vec<f64> {
        let mut out = vec![0.0; triangles];
        let (rests, corners): (&[BendingRest], _) = self.energy.bending_elements();
        for ((r, c), &t) in rests.iter().zip(corners).zip(&self.bending_triangle) {
            let e = bending::energy(r, &self.energy.material, &config.corners(c)).unwrap_or(0.0);
            out[t as usize] = e / r.area();
        }
        out
    }
}
