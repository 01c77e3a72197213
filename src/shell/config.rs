//! The deformed state of a periodic cell: vertex positions and tiling vectors (paper eq. 1).

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::mesh::{Corner, PeriodicMesh};

/// Deformed positions `x_v` \[m\] of the master vertices and the deformed tiling vectors
/// `t_a`, `t_b` \[m\]; a corner `(v, (i, j))` sits at `x_v + i t_a + j t_b`. With the mid-edge
/// bending operator also the tilts of the mid-edge normals \[rad\] (`edges`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellConfig {
    /// Master vertex positions.
    pub positions: Vec<DVec3>,
    /// Deformed tiling vector of lattice vector `a`.
    pub ta: DVec3,
    /// Deformed tiling vector of lattice vector `b`.
    pub tb: DVec3,
    /// Mid-edge normal tilts \[rad\] by slot `2e + side` (see [`super::midedge`]): slot `2e`
    /// is edge `e`'s unknown, slot `2e + 1` the second side's at a crease edge. Empty (all
    /// zero) for the paper operator and in files written before edge unknowns existed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub edges: Vec<f64>,
}

fn lift(p: DVec2) -> DVec3 {
    DVec3::new(p.x, p.y, 0.0)
}

impl CellConfig {
    /// The flat rest state of a mesh (z = 0, tiling vectors = lattice vectors).
    pub fn flat(mesh: &PeriodicMesh) -> Self {
        Self {
            positions: mesh.rest_positions.iter().map(|&p| lift(p)).collect(),
            ta: lift(mesh.lattice.a),
            tb: lift(mesh.lattice.b),
            edges: Vec::new(),
        }
    }

    /// The edge unknown of a slot \[rad\] (zero where none is stored).
    #[inline]
    pub fn edge(&self, slot: u32) -> f64 {
        self.edges.get(slot as usize).copied().unwrap_or(0.0)
    }

    /// Deformed position of a corner.
    #[inline]
    pub fn corner(&self, c: Corner) -> DVec3 {
        self.positions[c.vertex as usize]
            + c.offset[0] as f64 * self.ta
            + c.offset[1] as f64 * self.tb
    }

    /// Deformed positions of several corners.
    #[inline]
    pub fn corners<const C: usize>(&self, cs: &[Corner; C]) -> [DVec3; C] {
        cs.map(|c| self.corner(c))
    }

    /// Projected cell area |t_a x t_b| \[m^2\] (the area K is measured per).
    pub fn projected_area(&self) -> f64 {
        self.ta.cross(self.tb).length()
    }

    /// The linear extrapolation `self + ratio (self - previous)` of two states of the same
    /// mesh (a secant predictor; the gauge conditions are linear, so it keeps them). Mid-edge
    /// unknowns are extrapolated when both states have them, else copied from `self`.
    pub fn extrapolate(&self, previous: &CellConfig, ratio: f64) -> CellConfig {
        let lerp = |a: DVec3, b: DVec3| a + ratio * (a - b);
        let edges = if self.edges.len() == previous.edges.len() {
            self.edges
                .iter()
                .zip(&previous.edges)
                .map(|(a, b)| a + ratio * (a - b))
                .collect()
        } else {
            self.edges.clone()
        };
        CellConfig {
            positions: self
                .positions
                .iter()
                .zip(&previous.positions)
                .map(|(&a, &b)| lerp(a, b))
                .collect(),
            ta: lerp(self.ta, previous.ta),
            tb: lerp(self.tb, previous.tb),
            edges,
        }
    }

    /// True when every coordinate is finite.
    pub fn is_finite(&self) -> bool {
        self.positions.iter().all(|p| p.is_finite())
            && self.ta.is_finite()
            && self.tb.is_finite()
            && self.edges.iter().all(|e| e.is_finite())
    }

    /// Area-weighted centroid of the deformed cell surface (triangles at their corner positions).
    pub fn centroid(&self, mesh: &PeriodicMesh) -> DVec3 {
        let mut sum = DVec3::ZERO;
        let mut area = 0.0;
        for tri in &mesh.triangles {
            let [p, q, r] = self.corners(tri);
            let a = 0.5 * (q - p).cross(r - p).length();
            sum += a * (p + q + r) / 3.0;
            area += a;
        }
        sum / area
    }
}
