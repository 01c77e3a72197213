//! Stability along a fold path: the inertia of the constrained step Hessian (a Sturm count from
//! the sparse LDL^T each step already has), the critical mode when the count changes, and that
//! mode's symmetry.
//!
//! A fold step minimizes `E(q) + (k_p / 2)(c^T theta(q) - target)^2`. Its Hessian at a
//! converged state is `H + k_p u u^T` with `u = J^T c` (the rank-one part is never assembled).
//! With `H = L D L^T` (Sylvester: `D` has the inertia of `H`) the matrix determinant lemma
//! `det(H + k u u^T) = det(H) (1 + k u^T H^-1 u)` and interlacing give
//!
//! ```text
//! neg(H + k u u^T) = neg(H) - [1 + k u^T H^-1 u < 0].
//! ```
//!
//! A rise of this count between two steps means an eigenvalue crossed zero: a bifurcation (or
//! a limit point of the driven path). Its mode is the eigenvector nearest zero, found by
//! inverse iteration with the same factorization (Sherman-Morrison for the rank-one part).

use super::objective::StepObjective;
use super::symmetric::StateSymmetry;
use crate::shell::config::CellConfig;
use crate::solve::{Objective, SolveError, SparseLdlt};

/// Inertia of the constrained step Hessian.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConstrainedInertia {
    /// Negative eigenvalues of `H + k_p u u^T`.
    pub negative: usize,
    /// Negative eigenvalues of `H` alone.
    pub negative_unconstrained: usize,
}

/// Why the stability check could not run.
#[derive(Debug, thiserror::Error)]
pub enum StabilityError {
    /// The Hessian could not be evaluated.
    #[error(transparent)]
    Element(#[from] crate::shell::assembly::ElementError),
    /// The factorization or a solve failed (a singular Hessian: exactly at a critical point).
    #[error(transparent)]
    Solve(#[from] SolveError),
}

/// Factors `H` at `x` into `ldlt` and returns the inertia of the constrained Hessian.
pub fn constrained_inertia(
    obj: &mut StepObjective,
    x: &CellConfig,
    ldlt: &mut SparseLdlt,
) -> Result<ConstrainedInertia, StabilityError> {
    let n = obj.pattern().dim();
    let mut grad = vec![0.0; n];
    let mut hess = vec![0.0; obj.pattern().nnz()];
    obj.derivatives(x, &mut grad, &mut hess)?;
    let inertia = ldlt.factorize(&hess)?;
    let (u, w) = obj
        .rank_one()
        .expect("the step objective has its rank-one part");
    let mut z = u.to_vec();
    ldlt.solve_vec(&mut z)?;
    let s = 1.0 + w * u.iter().zip(&z).map(|(a, b)| a * b).sum::<f64>();
    let drop = usize::from(s < 0.0 && inertia.negative > 0);
    Ok(ConstrainedInertia {
        negative: inertia.negative - drop,
        negative_unconstrained: inertia.negative,
    })
}

/// The eigenvector of the constrained Hessian with the eigenvalue nearest zero (reduced DOFs),
/// by 30 steps of inverse iteration; `ldlt` must hold the factorization of `H` at the state
/// (as [`constrained_inertia`] leaves it).
pub fn critical_mode(
    obj: &mut StepObjective,
    _x: &CellConfig,
    ldlt: &mut SparseLdlt,
) -> Result<Vec<f64>, StabilityError> {
    let n = obj.pattern().dim();
    let (u, w) = obj
        .rank_one()
        .expect("the step objective has its rank-one part");
    let u = u.to_vec();
    let mut hu = u.clone();
    ldlt.solve_vec(&mut hu)?;
    let denom = 1.0 + w * u.iter().zip(&hu).map(|(a, b)| a * b).sum::<f64>();
    // A deterministic start with every component present.
    let mut v: Vec<f64> = (0..n)
        .map(|i| ((i as f64) * 0.618_033_988_7).fract() - 0.5)
        .collect();
    for _ in 0..30 {
        let mut y = v.clone();
        ldlt.solve_vec(&mut y)?;
        let uy = u.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>();
        for (yi, hi) in y.iter_mut().zip(&hu) {
            *yi -= w * uy / denom * hi;
        }
        let norm = y.iter().map(|a| a * a).sum::<f64>().sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            break;
        }
        v = y.into_iter().map(|a| a / norm).collect();
    }
    Ok(v)
}

/// The fraction of a mode (reduced DOFs at the symmetric state `x`) in the symmetric subspace:
/// `|P(x + e v) - x| / |e v|` over vertex positions and tiling vectors, with `P` the projection
/// of [`StateSymmetry::symmetrize`] and `e` small.
pub fn mode_symmetric_fraction(
    sym: &StateSymmetry,
    obj: &StepObjective,
    x: &CellConfig,
    dq: &[f64],
) -> f64 {
    let l = x.ta.length().max(x.tb.length());
    let vmax = dq.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    if vmax == 0.0 {
        return 1.0;
    }
    let e = 1e-6 * l / vmax;
    let y = obj.advance(x, dq, e);
    let p = sym.symmetrize(&y);
    let px = sym.symmetrize(x);
    let dist = |a: &CellConfig, b: &CellConfig| {
        let mut s: f64 = a
            .positions
            .iter()
            .zip(&b.positions)
            .map(|(p, q)| (*p - *q).length_squared())
            .sum();
        s += (a.ta - b.ta).length_squared() + (a.tb - b.tb).length_squared();
        s.sqrt()
    };
    let full = dist(&y, x);
    if full == 0.0 {
        return 1.0;
    }
    (dist(&p, &px) / full).min(1.0)
}
