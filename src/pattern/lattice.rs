//! The periodic lattice of a unit cell: two vectors `a`, `b` in pattern coordinates \[m\].

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Lattice vectors spanning the parallelogram unit cell; a point of the cell is `u a + v b`,
/// `u, v` in [0, 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lattice {
    /// First lattice vector \[m\].
    pub a: DVec2,
    /// Second lattice vector \[m\].
    pub b: DVec2,
}

impl Lattice {
    /// Signed cell area a x b \[m^2\]; positive for a right-handed lattice.
    pub fn signed_area(&self) -> f64 {
        self.a.perp_dot(self.b)
    }

    /// Lattice coordinates (u, v) of a point p = u a + v b.
    pub fn to_lattice(&self, p: DVec2) -> DVec2 {
        let det = self.signed_area();
        DVec2::new(p.perp_dot(self.b) / det, self.a.perp_dot(p) / det)
    }

    /// Point u a + v b of lattice coordinates (u, v).
    pub fn from_lattice(&self, uv: DVec2) -> DVec2 {
        uv.x * self.a + uv.y * self.b
    }

    /// Translation by the integer lattice offset (i, j): i a + j b.
    pub fn offset(&self, ij: [i32; 2]) -> DVec2 {
        ij[0] as f64 * self.a + ij[1] as f64 * self.b
    }

    /// Perimeter 2 (|a| + |b|) of the cell \[m\] (the paper's "boundary length" L, Sec. 6.2).
    pub fn perimeter(&self) -> f64 {
        2.0 * (self.a.length() + self.b.length())
    }
}
