//! Small dense linear algebra for the analysis module: 6x6 SPD inversion with a scaled pivot
//! test, 3x3 products, the Voigt rotation with engineering shear, and a 3x3 symmetric
//! eigensolver (cyclic Jacobi). Everything is fixed-size and allocation free.

#![allow(clippy::needless_range_loop)] // index loops read like the formulas here

/// 3x3 matrix, row major.
pub type M3 = [[f64; 3]; 3];
/// 6x6 matrix, row major.
pub type M6 = [[f64; 6]; 6];

pub(crate) use crate::stiffness::{InverseFailure, spd_inverse6};

/// `m v` for a 6x6 matrix.
pub(crate) fn mul6v(m: &M6, v: &[f64; 6]) -> [f64; 6] {
    let mut r = [0.0; 6];
    for i in 0..6 {
        for j in 0..6 {
            r[i] += m[i][j] * v[j];
        }
    }
    r
}

/// Dot product of two 6-vectors.
pub(crate) fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `a b` for 3x3 matrices.
pub(crate) fn mul3(a: &M3, b: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for p in 0..3 {
                r[i][j] += a[i][p] * b[p][j];
            }
        }
    }
    r
}

/// Transpose of a 3x3 matrix.
pub(crate) fn transpose3(a: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = a[j][i];
        }
    }
    r
}

/// Stress transformation `T_sigma(theta)` in Voigt notation: the components
/// `(s_xx, s_yy, s_xy)` of a stress (or of a moment resultant) in a frame rotated
/// counter-clockwise by `theta` are `T_sigma (s_xx, s_yy, s_xy)` in the original frame.
///
/// With engineering shear strain (and engineering twist), the strain transformation is
/// `T_eps = T_sigma^-T`, so energy is invariant and a stiffness transforms by congruence:
/// `C' = T_sigma C T_sigma^T`.
pub(crate) fn t_sigma(theta: f64) -> M3 {
    let (s, c) = theta.sin_cos();
    [
        [c * c, s * s, 2.0 * c * s],
        [s * s, c * c, -2.0 * c * s],
        [-c * s, c * s, c * c - s * s],
    ]
}

/// A 3x3 block (A, B or D, engineering shear) expressed in a frame rotated
/// counter-clockwise by `theta`: `T_sigma(theta) C T_sigma(theta)^T`.
pub(crate) fn to_rotated_frame(c: &M3, theta: f64) -> M3 {
    let t = t_sigma(theta);
    mul3(&mul3(&t, c), &transpose3(&t))
}

/// Mandel (Kelvin) form of a Voigt stiffness with engineering shear: `S C S`,
/// `S = diag(1, 1, sqrt 2)`. In this form rotations act orthogonally, so the Frobenius norm is
/// rotation invariant.
pub(crate) fn mandel(c: &M3) -> M3 {
    let w = [1.0, 1.0, std::f64::consts::SQRT_2];
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = w[i] * c[i][j] * w[j];
        }
    }
    r
}

/// Frobenius norm of a 3x3 matrix.
pub(crate) fn frobenius3(a: &M3) -> f64 {
    a.iter().flatten().map(|v| v * v).sum::<f64>().sqrt()
}

/// Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations.
/// Returns eigenvalues (ascending) and the eigenvectors as columns of the returned matrix.
pub(crate) fn sym_eigen3(a: &M3) -> ([f64; 3], M3) {
    let mut m = *a;
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let scale = frobenius3(a);
    if scale == 0.0 {
        return ([0.0; 3], v);
    }
    for _sweep in 0..50 {
        let off = (m[0][1] * m[0][1] + m[0][2] * m[0][2] + m[1][2] * m[1][2]).sqrt();
        if off <= 1e-15 * scale {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if m[p][q].abs() <= 1e-300 {
                continue;
            }
            // Rotation that zeroes m[p][q] (Golub & Van Loan, symmetric Schur).
            let tau = (m[q][q] - m[p][p]) / (2.0 * m[p][q]);
            let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
            let t = if tau == 0.0 { 1.0 } else { t };
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = t * c;
            for k in 0..3 {
                let mkp = m[k][p];
                let mkq = m[k][q];
                m[k][p] = c * mkp - s * mkq;
                m[k][q] = s * mkp + c * mkq;
            }
            for k in 0..3 {
                let mpk = m[p][k];
                let mqk = m[q][k];
                m[p][k] = c * mpk - s * mqk;
                m[q][k] = s * mpk + c * mqk;
            }
            for row in v.iter_mut() {
                let vkp = row[p];
                let vkq = row[q];
                row[p] = c * vkp - s * vkq;
                row[q] = s * vkp + c * vkq;
            }
        }
    }
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| m[i][i].total_cmp(&m[j][j]));
    let vals = [m[idx[0]][idx[0]], m[idx[1]][idx[1]], m[idx[2]][idx[2]]];
    let mut vecs = [[0.0; 3]; 3];
    for (col, &i) in idx.iter().enumerate() {
        for r in 0..3 {
            vecs[r][col] = v[r][i];
        }
    }
    (vals, vecs)
}

/// Minimizes a continuous function on `\[lo, hi\]` by golden-section search to absolute
/// tolerance `tol`; returns `(x, f(x))`.
pub(crate) fn golden_min(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, tol: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - g * (hi - lo);
    let mut x2 = lo + g * (hi - lo);
    let mut f1 = f(x1);
    let mut f2 = f(x2);
    for _ in 0..200 {
        if hi - lo <= tol {
            break;
        }
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        }
    }
    if f1 <= f2 { (x1, f1) } else { (x2, f2) }
}

/// Minimizes a function with period `period` by sampling `samples` points and refining the
/// best few local minima with golden section; returns `(x in [0, period), f(x))`.
pub(crate) fn periodic_min(f: impl Fn(f64) -> f64, period: f64, samples: usize) -> (f64, f64) {
    let h = period / samples as f64;
    let vals: Vec<f64> = (0..samples).map(|i| f(i as f64 * h)).collect();
    let mut minima: Vec<usize> = (0..samples)
        .filter(|&i| {
            let prev = vals[(i + samples - 1) % samples];
            let next = vals[(i + 1) % samples];
            vals[i] <= prev && vals[i] <= next
        })
        .collect();
    minima.sort_by(|&i, &j| vals[i].total_cmp(&vals[j]));
    minima.truncate(4);
    let mut best = (0.0, f64::INFINITY);
    for i in minima {
        let x0 = i as f64 * h;
        let (x, fx) = golden_min(&f, x0 - h, x0 + h, 1e-12 * period);
        if fx < best.1 {
            best = (x.rem_euclid(period), fx);
        }
    }
    if !best.1.is_finite() {
        best = (0.0, vals[0]);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spd_inverse_is_inverse() {
        let mut k = [[0.0; 6]; 6];
        for (i, row) in k.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = if i == j {
                    4.0 + i as f64
                } else {
                    0.3 / (1.0 + (i + j) as f64)
                };
            }
        }
        // Scale the second block to mimic D.
        for i in 0..6 {
            for j in 0..6 {
                let si = if i < 3 { 1e5 } else { 1e-3 };
                let sj = if j < 3 { 1e5 } else { 1e-3 };
                k[i][j] *= f64::sqrt(si * sj);
            }
        }
        let inv = spd_inverse6(&k, 1e-12).unwrap();
        for i in 0..6 {
            let mut e = [0.0; 6];
            e[i] = 1.0;
            let col = mul6v(&inv, &e);
            let back = mul6v(&k, &col);
            for j in 0..6 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((back[j] - want).abs() < 1e-10, "{i} {j} {}", back[j]);
            }
        }
    }

    #[test]
    fn singular_is_rejected() {
        let mut k = [[0.0; 6]; 6];
        for (i, row) in k.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        k[0][1] = 1.0;
        k[1][0] = 1.0;
        assert!(matches!(
            spd_inverse6(&k, 1e-12),
            Err(InverseFailure::SmallPivot(1, _))
        ));
    }

    #[test]
    fn jacobi_eigen() {
        let a = [[2.0, 1.0, 0.5], [1.0, 3.0, -0.2], [0.5, -0.2, 1.0]];
        let (vals, vecs) = sym_eigen3(&a);
        for k in 0..3 {
            for r in 0..3 {
                let av: f64 = (0..3).map(|c| a[r][c] * vecs[c][k]).sum();
                assert!((av - vals[k] * vecs[r][k]).abs() < 1e-12);
            }
        }
        assert!(vals[0] <= vals[1] && vals[1] <= vals[2]);
    }
}
