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

    /// Checks that K is finite, symmetric positive definite and not singular: every Cholesky
    /// pivot of K scaled to unit diagonal at least [`SINGULAR_TOLERANCE`] (see
    /// [`spd_inverse6`]). Homogenization uses it to decide whether a K is usable; the analysis
    /// reports the same test with its own settings.
    pub fn check_positive_definite(&self) -> Result<(), InverseFailure> {
        spd_inverse6(&self.k, SINGULAR_TOLERANCE).map(|_| ())
    }
}

/// Default singularity test for K: smallest admissible Cholesky pivot of K scaled to unit
/// diagonal (roughly an inverse condition number of the scaled K).
pub const SINGULAR_TOLERANCE: f64 = 1e-12;

/// Why a symmetric 6x6 matrix could not be inverted as positive definite.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum InverseFailure {
    /// An entry is NaN or infinite.
    #[error("K has non-finite entries")]
    NonFinite,
    /// A diagonal entry is not positive (index given), so the matrix is not positive definite.
    #[error("diagonal entry {0} of K is {1:.3e}: K is not positive definite")]
    NonPositiveDiagonal(usize, f64),
    /// A Cholesky pivot of the diagonally scaled matrix fell below the tolerance.
    #[error(
        "pivot {0} of K scaled to unit diagonal is {1:.3e}: K is singular or not positive definite"
    )]
    SmallPivot(usize, f64),
}

/// Inverse of a symmetric positive definite 6x6 matrix.
///
/// The matrix is first scaled to unit diagonal, `K' = S K S` with `S = diag(1/sqrt(K_ii))`, so
/// that blocks of very different units (A in N/m, D in N m) are compared fairly; then a
/// Cholesky factorization of `K'` is computed, and a pivot `p_j` (the squared diagonal of the
/// factor, `0 < p_j <= 1` for an SPD matrix) below `rel_tol` is reported as singular. The
/// smallest pivot is a lower bound on the smallest eigenvalue of `K'` times a modest factor,
/// so `rel_tol` is roughly an inverse condition number of the scaled matrix.
pub fn spd_inverse6(k: &[[f64; 6]; 6], rel_tol: f64) -> Result<[[f64; 6]; 6], InverseFailure> {
    if k.iter().flatten().any(|v| !v.is_finite()) {
        return Err(InverseFailure::NonFinite);
    }
    let mut s = [0.0; 6];
    for i in 0..6 {
        if k[i][i] <= 0.0 {
            return Err(InverseFailure::NonPositiveDiagonal(i, k[i][i]));
        }
        s[i] = 1.0 / k[i][i].sqrt();
    }
    // Symmetrized, scaled copy.
    let mut a = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            a[i][j] = 0.5 * (k[i][j] + k[j][i]) * s[i] * s[j];
        }
    }
    // Cholesky: a = L L^T, L stored in the lower triangle.
    let mut l = [[0.0; 6]; 6];
    for j in 0..6 {
        let mut d = a[j][j];
        for p in 0..j {
            d -= l[j][p] * l[j][p];
        }
        if d.is_nan() || d <= rel_tol {
            return Err(InverseFailure::SmallPivot(j, d));
        }
        let ljj = d.sqrt();
        l[j][j] = ljj;
        for i in (j + 1)..6 {
            let mut v = a[i][j];
            for p in 0..j {
                v -= l[i][p] * l[j][p];
            }
            l[i][j] = v / ljj;
        }
    }
    // Inverse of L (lower triangular), then inv(a) = L^-T L^-1.
    let mut li = [[0.0; 6]; 6];
    for j in 0..6 {
        li[j][j] = 1.0 / l[j][j];
        for i in (j + 1)..6 {
            let mut v = 0.0;
            for p in j..i {
                v -= l[i][p] * li[p][j];
            }
            li[i][j] = v / l[i][i];
        }
    }
    let mut inv = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let mut v = 0.0;
            for p in i..6 {
                v += li[p][i] * li[p][j];
            }
            // Undo the scaling: K^-1 = S (K')^-1 S.
            let v = v * s[i] * s[j];
            inv[i][j] = v;
            inv[j][i] = v;
        }
    }
    Ok(inv)
}
