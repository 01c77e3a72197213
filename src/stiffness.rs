//! The homogenized plate stiffness K = [\[A, B\], \[B^T, D\]] (paper eq. 16).

use serde::{Deserialize, Serialize};

/// Plate stiffness per unit projected area in the strain convention of DESIGN §2,
/// s = (eps_xx, eps_yy, gamma_xy, k_xx, k_yy, k_xy) with engineering shear and twist:
/// A \[N/m\], B \[N\], D \[N m\], about the reference plane `z = reference_plane_z`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlateStiffness {
    /// The full 6x6 matrix, row major.
    pub k: [[f64; 6]; 6],
}

impl PlateStiffness {
    /// Builds K from its blocks.
    pub fn from_blocks(a: [[f64; 3]; 3], b: [[f64; 3]; 3], d: [[f64; 3]; 3]) -> Self {
        let mut k = [[0.0; 6]; 6];
        for i in 0..3 {
            for j in 0..3 {
                k[i][j] = a[i][j];
                k[i][j + 3] = b[i][j];
                k[j + 3][i] = b[i][j];
                k[i + 3][j + 3] = d[i][j];
            }
        }
        Self { k }
    }

    fn block(&self, r: usize, c: usize) -> [[f64; 3]; 3] {
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = self.k[r + i][c + j];
            }
        }
        m
    }

    /// Membrane stiffness A \[N/m\] (paper eq. 21).
    pub fn a(&self) -> [[f64; 3]; 3] {
        self.block(0, 0)
    }

    /// Stretch-bend coupling B \[N\]: B_ij = K_i(j+3) (paper eq. 21).
    pub fn b(&self) -> [[f64; 3]; 3] {
        self.block(0, 3)
    }

    /// Bending stiffness D \[N m\] (paper eq. 21).
    pub fn d(&self) -> [[f64; 3]; 3] {
        self.block(3, 3)
    }
}
