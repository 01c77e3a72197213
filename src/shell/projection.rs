//! Positive semi-definite projection of a small symmetric element Hessian (DESIGN §4, §"Do this"
//! item 4).
//!
//! `H = V diag(lambda) V^T` by Householder tridiagonalization and implicit QR on fixed-size
//! arrays (no heap allocation, N <= 18 in practice), then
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

/// Eigen-decomposition of a symmetric matrix `a` (the input is assumed symmetric).
///
/// Householder reduction to tridiagonal form `a = Q T Q^T`, then implicit symmetric QR steps
/// with Wilkinson shifts and deflation on `T`, the Givens rotations accumulated into `Q`
/// (about `10 N^3` flops, several times cheaper than cyclic Jacobi at N = 18). Fixed-size arrays
/// only, no heap allocation.
///
/// Returns the eigenvalues (unsorted) and the eigenvectors as the columns of `V`, so that
/// `a = V diag(lambda) V^T` and `V^T V = I` to round-off.
pub fn symmetric_eigen<const N: usize>(a: &[[f64; N]; N]) -> ([f64; N], [[f64; N]; N]) {
    let mut m = *a;
    let mut q = [[0.0; N]; N];
    for (i, row) in q.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    if N < 2 {
        return (std::array::from_fn(|i| m[i][i]), q);
    }
    // e[k] = T[k][k+1].
    let mut e = [0.0; N];

    // Householder tridiagonalization: step k reflects x = m[k+1.., k] onto alpha e_1.
    for k in 0..N - 2 {
        let mut norm2 = 0.0;
        for i in (k + 1)..N {
            norm2 += m[i][k] * m[i][k];
        }
        let x0 = m[k + 1][k];
        let norm = norm2.sqrt();
        // alpha = -sign(x0) |x| avoids cancellation in v = x - alpha e_1.
        let alpha = if x0 > 0.0 { -norm } else { norm };
        let vtv = 2.0 * (norm2 - alpha * x0);
        if norm == 0.0 || vtv == 0.0 {
            e[k] = x0;
            continue;
        }
        let mut v = [0.0; N];
        for i in (k + 1)..N {
            v[i] = m[i][k];
        }
        v[k + 1] -= alpha;
        let beta = 2.0 / vtv;
        // P A P = A - v w^T - w v^T on the trailing block, with p = beta A v,
        // w = p - (beta/2)(v.p) v.
        let mut p = [0.0; N];
        for i in (k + 1)..N {
            let mut s = 0.0;
            for j in (k + 1)..N {
                s += m[i][j] * v[j];
            }
            p[i] = beta * s;
        }
        let mut vp = 0.0;
        for i in (k + 1)..N {
            vp += v[i] * p[i];
        }
        let half = 0.5 * beta * vp;
        let mut w = [0.0; N];
        for i in (k + 1)..N {
            w[i] = p[i] - half * v[i];
        }
        for i in (k + 1)..N {
            for j in (k + 1)..N {
                m[i][j] -= v[i] * w[j] + w[i] * v[j];
            }
        }
        e[k] = alpha;
        // Q := Q P.
        for row in q.iter_mut() {
            let mut s = 0.0;
            for j in (k + 1)..N {
                s += row[j] * v[j];
            }
            let s = beta * s;
            for j in (k + 1)..N {
                row[j] -= s * v[j];
            }
        }
    }
    e[N - 2] = m[N - 1][N - 2];
    e[N - 1] = 0.0;
    let mut d: [f64; N] = std::array::from_fn(|i| m[i][i]);

    // Implicit shifted QR on the unreduced block lo..=hi, chasing the bulge with Givens
    // rotations G (G[k][k] = G[k+1][k+1] = c, G[k][k+1] = s, G[k+1][k] = -s), T := G^T T G.
    let mut hi = N - 1;
    let mut budget = 64 * N;
    while hi > 0 && budget > 0 {
        if e[hi - 1].abs() <= f64::EPSILON * (d[hi - 1].abs() + d[hi].abs()) {
            e[hi - 1] = 0.0;
            hi -= 1;
            continue;
        }
        budget -= 1;
        let mut lo = hi - 1;
        while lo > 0 && e[lo - 1].abs() > f64::EPSILON * (d[lo - 1].abs() + d[lo].abs()) {
            lo -= 1;
        }
        // Wilkinson shift: the eigenvalue of the trailing 2x2 closer to d[hi].
        let delta = 0.5 * (d[hi - 1] - d[hi]);
        let eh = e[hi - 1];
        let sg = if delta >= 0.0 { 1.0 } else { -1.0 };
        let mu = d[hi] - eh * eh / (delta + sg * delta.hypot(eh));
        let mut x = d[lo] - mu;
        let mut z = e[lo];
        for k in lo..hi {
            // Choose (c, s) with s x + c z = 0: zeroes the bulge (or, at k = lo, the second
            // entry of the shifted first column).
            let r = x.hypot(z);
            let (c, s) = if r == 0.0 {
                (1.0, 0.0)
            } else {
                (x / r, -z / r)
            };
            if k > lo {
                e[k - 1] = r;
            }
            let (a, b, cc) = (d[k], e[k], d[k + 1]);
            d[k] = c * c * a - 2.0 * c * s * b + s * s * cc;
            d[k + 1] = s * s * a + 2.0 * c * s * b + c * c * cc;
            e[k] = c * s * (a - cc) + (c * c - s * s) * b;
            if k + 1 < hi {
                z = -s * e[k + 1];
                e[k + 1] *= c;
                x = e[k];
            }
            for row in q.iter_mut() {
                let (qk, ql) = (row[k], row[k + 1]);
                row[k] = c * qk - s * ql;
                row[k + 1] = s * qk + c * ql;
            }
        }
    }
    (d, q)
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
