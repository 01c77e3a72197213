//! Positive semi-definite projection of a small symmetric element Hessian (DESIGN §4, §"Do this"
//! item 4).
//!
//! `H = V diag(lambda) V^T` by cyclic Jacobi rotations on a fixed-size array (no heap
//! allocation, N <= 18 in practice), then
//!
//! - [`Projection::Clamp`]: `lambda_k := max(lambda_k, 0)`,
//! - [`Projection::Abs`]: `lambda_k := |lambda_k|`,
//!
//! and `H := V diag(lambda) V^T`. A matrix whose eigenvalues are all `>= -tol` with
//! `tol = 8 N eps max|lambda|` (round-off level of the decomposition) is left bit-for-bit
//! unchanged, so PSD Hessians with exact null spaces (rigid modes) are not perturbed.
//!
//! Never used in derivative tests or when the stiffness K is computed.

// Index loops mirror the indices of the formulas in the docs.
#![allow(clippy::needless_range_loop)]

use super::Projection;

/// Cyclic Jacobi eigen-decomposition of a symmetric matrix `a` (only the symmetric part is
/// used; the input is assumed symmetric).
///
/// Returns the eigenvalues and the eigenvectors as the columns of `V`, so that
/// `a = V diag(lambda) V^T` to round-off. Converges quadratically; stops when the off-diagonal
/// mass is below `(eps |a|_F)^2` or after 64 sweeps.
pub fn symmetric_eigen<const N: usize>(a: &[[f64; N]; N]) -> ([f64; N], [[f64; N]; N]) {
    let mut m = *a;
    let mut v = [[0.0; N]; N];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let frob2: f64 = m.iter().flatten().map(|x| x * x).sum();
    if frob2 == 0.0 || !frob2.is_finite() {
        return (std::array::from_fn(|i| m[i][i]), v);
    }
    let stop = (f64::EPSILON * f64::EPSILON) * frob2;
    for _sweep in 0..64 {
        let mut off = 0.0;
        for p in 0..N {
            for q in (p + 1)..N {
                off += m[p][q] * m[p][q];
            }
        }
        if off <= stop {
            break;
        }
        for p in 0..N {
            for q in (p + 1)..N {
                let apq = m[p][q];
                if apq == 0.0 {
                    continue;
                }
                let app = m[p][p];
                let aqq = m[q][q];
                // Rotation angle phi with cot(2 phi) = (a_qq - a_pp) / (2 a_pq); t = tan(phi) is
                // the smaller root of t^2 + 2 t cot(2 phi) - 1 = 0.
                let theta = (aqq - app) / (2.0 * apq);
                let t = if theta.abs() > 1e150 {
                    0.5 / theta
                } else {
                    theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
                };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                m[p][p] = app - t * apq;
                m[q][q] = aqq + t * apq;
                m[p][q] = 0.0;
                m[q][p] = 0.0;
                for r in 0..N {
                    if r != p && r != q {
                        let arp = m[r][p];
                        let arq = m[r][q];
                        let np = c * arp - s * arq;
                        let nq = s * arp + c * arq;
                        m[r][p] = np;
                        m[p][r] = np;
                        m[r][q] = nq;
                        m[q][r] = nq;
                    }
                }
                for row in v.iter_mut() {
                    let vp = row[p];
                    let vq = row[q];
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    (std::array::from_fn(|i| m[i][i]), v)
}

/// Projects the symmetric matrix `h` in place as `projection` asks (no-op for
/// [`Projection::None`]; see the module docs for the rule and the round-off tolerance).
pub fn project<const N: usize>(h: &mut [[f64; N]; N], projection: Projection) {
    if projection == Projection::None {
        return;
    }
    let (mut lambda, v) = symmetric_eigen(h);
    let lmax = lambda.iter().fold(0.0_f64, |m, l| m.max(l.abs()));
    let tol = 8.0 * N as f64 * f64::EPSILON * lmax;
    if lambda.iter().all(|&l| l >= -tol) {
        return;
    }
    for l in lambda.iter_mut() {
        *l = match projection {
            Projection::Clamp => l.max(0.0),
            Projection::Abs => l.abs(),
            Projection::None => *l,
        };
    }
    for r in 0..N {
        for c in r..N {
            let mut s = 0.0;
            for k in 0..N {
                s += v[r][k] * lambda[k] * v[c][k];
            }
            h[r][c] = s;
            h[c][r] = s;
        }
    }
}
