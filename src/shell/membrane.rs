//! Constant-strain StVK plane-stress membrane triangle (DESIGN §4 item 1, paper Sec. 4.1).
//!
//! # Formula
//!
//! Rest corners `X0, X1, X2` (2D, counter-clockwise) give `Dm = \[X1 - X0, X2 - X0\]` (2x2) and the
//! rest area `A = det(Dm) / 2`. With current corners `x0, x1, x2` (3D):
//!
//! ```text
//! F = [x1 - x0, x2 - x0] Dm^-1                 (3x2, deformation gradient)
//! G = (F^T F - I) / 2                          (2x2, Green strain) [-]
//! W = A h ( mu tr(G^2) + lambda/2 tr(G)^2 )    [J]
//! mu = E / (2 (1 + nu)),  lambda = E nu / (1 - nu^2)   (plane stress) [Pa]
//! ```
//!
//! Writing `F = sum_k x_k b_k^T` (`b_1`, `b_2` the rows of `Dm^-1`, `b_0 = -(b_1 + b_2)`) and
//! `S = 2 mu G + lambda tr(G) I` (second Piola-Kirchhoff stress per thickness):
//!
//! ```text
//! dW/dx_k        = A h F S b_k                                                   [N]
//! d2W/dx_k dx_l  = A h [ (b_k.S b_l) I + lambda (F b_k)(F b_l)^T
//!                        + mu (b_k.b_l) F F^T + mu (F b_l)(F b_k)^T ]              [N/m]
//! ```
//!
//! # Local DOF order
//!
//! 9 DOFs: corners 0, 1, 2 of the triangle (counter-clockwise at rest), corner `k` at entries
//! `3k..3k+3` (x, y, z).

// Index loops mirror the indices of the formulas in the docs.
#![allow(clippy::needless_range_loop)]

use glam::{DMat3, DVec2, DVec3};

use super::error::{ShellError, check_finite};
use super::projection::project;
use super::{LocalEval, Order, Projection};
use crate::pattern::material::Material;

/// Per-triangle rest data: the rows of `Dm^-1` as corner weights `b_k` and the rest area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MembraneRest {
    /// `b_k` with `F = sum_k x_k b_k^T` \[1/m\]; `b_0 = -(b_1 + b_2)`.
    weights: [DVec2; 3],
    /// Rest area A \[m^2\].
    area: f64,
}

impl MembraneRest {
    /// Precomputes `Dm^-1` and the area from the rest corners (2D, counter-clockwise) \[m\].
    ///
    /// Fails with [`ShellError::DegenerateRest`] when the area is not positive and finite, or is
    /// at round-off level of the longest edge (`2 A <= 16 eps l_max^2`).
    pub fn new(rest: [DVec2; 3]) -> Result<Self, ShellError> {
        let d1 = rest[1] - rest[0];
        let d2 = rest[2] - rest[0];
        let det = d1.perp_dot(d2);
        let area = 0.5 * det;
        let lmax2 = d1
            .length_squared()
            .max(d2.length_squared())
            .max((rest[2] - rest[1]).length_squared());
        if !(area.is_finite() && det > 16.0 * f64::EPSILON * lmax2) {
            return Err(ShellError::DegenerateRest { area });
        }
        // Dm = [[d1.x, d2.x], [d1.y, d2.y]]; its inverse has rows (d2.y, -d2.x)/det and
        // (-d1.y, d1.x)/det.
        let b1 = DVec2::new(d2.y, -d2.x) / det;
        let b2 = DVec2::new(-d1.y, d1.x) / det;
        Ok(Self {
            weights: [-(b1 + b2), b1, b2],
            area,
        })
    }

    /// Rest area A \[m^2\].
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Deformation gradient columns `F = \[f0, f1\]` (3x2).
    #[inline]
    fn deformation_gradient(&self, x: &[DVec3; 3]) -> [DVec3; 2] {
        let w = &self.weights;
        let d1 = x[1] - x[0];
        let d2 = x[2] - x[0];
        // F = d1 b_1^T + d2 b_2^T (the x0 part is absorbed: b_0 = -(b_1 + b_2)).
        [d1 * w[1].x + d2 * w[2].x, d1 * w[1].y + d2 * w[2].y]
    }
}

/// Green strain `G = (F^T F - I)/2` \[-\] as `[\[G_xx, G_xy\], \[G_xy, G_yy\]]` in the rest frame.
pub fn green_strain(rest: &MembraneRest, x: &[DVec3; 3]) -> [[f64; 2]; 2] {
    let [f0, f1] = rest.deformation_gradient(x);
    let gxy = 0.5 * f0.dot(f1);
    [
        [0.5 * (f0.length_squared() - 1.0), gxy],
        [gxy, 0.5 * (f1.length_squared() - 1.0)],
    ]
}

/// Membrane energy W \[J\] alone (the cheap path for line searches).
pub fn energy(rest: &MembraneRest, material: &Material, x: &[DVec3; 3]) -> Result<f64, ShellError> {
    let [f0, f1] = rest.deformation_gradient(x);
    let g00 = 0.5 * (f0.length_squared() - 1.0);
    let g11 = 0.5 * (f1.length_squared() - 1.0);
    let g01 = 0.5 * f0.dot(f1);
    let tr = g00 + g11;
    let tr_g2 = g00 * g00 + 2.0 * g01 * g01 + g11 * g11;
    let w = rest.area
        * material.thickness
        * (material.mu() * tr_g2 + 0.5 * material.lambda_plane_stress() * tr * tr);
    if w.is_finite() {
        Ok(w)
    } else {
        Err(ShellError::NonFinite { what: "energy" })
    }
}

/// Membrane energy \[J\] and, per `order`, gradient \[N\] and Hessian \[N/m\] of one triangle
/// (formula and 9-DOF local order in the module docs). `projection` is applied to the Hessian
/// only (see [`super::projection`]).
///
/// Fails with [`ShellError::NonFinite`] when an output is not finite (non-finite input).
pub fn evaluate(
    rest: &MembraneRest,
    material: &Material,
    x: &[DVec3; 3],
    order: Order,
    projection: Projection,
) -> Result<LocalEval<9>, ShellError> {
    let mu = material.mu();
    let lambda = material.lambda_plane_stress();
    let ah = rest.area * material.thickness;
    let [f0, f1] = rest.deformation_gradient(x);
    let g00 = 0.5 * (f0.length_squared() - 1.0);
    let g11 = 0.5 * (f1.length_squared() - 1.0);
    let g01 = 0.5 * f0.dot(f1);
    let tr = g00 + g11;
    let tr_g2 = g00 * g00 + 2.0 * g01 * g01 + g11 * g11;

    let mut out = LocalEval::zero();
    out.energy = ah * (mu * tr_g2 + 0.5 * lambda * tr * tr);
    if order == Order::Energy {
        check_finite(&out, order)?;
        return Ok(out);
    }

    // S = 2 mu G + lambda tr(G) I (symmetric 2x2).
    let s00 = 2.0 * mu * g00 + lambda * tr;
    let s11 = 2.0 * mu * g11 + lambda * tr;
    let s01 = 2.0 * mu * g01;
    // Columns of P = A h F S.
    let p0 = ah * (f0 * s00 + f1 * s01);
    let p1 = ah * (f0 * s01 + f1 * s11);
    let w = &rest.weights;
    for k in 0..3 {
        let g = p0 * w[k].x + p1 * w[k].y;
        out.gradient[3 * k] = g.x;
        out.gradient[3 * k + 1] = g.y;
        out.gradient[3 * k + 2] = g.z;
    }
    if order == Order::Gradient {
        check_finite(&out, order)?;
        return Ok(out);
    }

    // F b_k for each corner, and F F^T.
    let fb: [DVec3; 3] = std::array::from_fn(|k| f0 * w[k].x + f1 * w[k].y);
    let ff = DMat3::from_cols(
        f0 * f0.x + f1 * f1.x,
        f0 * f0.y + f1 * f1.y,
        f0 * f0.z + f1 * f1.z,
    );
    for k in 0..3 {
        for l in k..3 {
            let bk = w[k];
            let bl = w[l];
            let bsb = bk.x * (s00 * bl.x + s01 * bl.y) + bk.y * (s01 * bl.x + s11 * bl.y);
            let bb = bk.dot(bl);
            for r in 0..3 {
                for c in 0..3 {
                    let mut v = lambda * fb[k][r] * fb[l][c]
                        + mu * bb * ff.col(c)[r]
                        + mu * fb[l][r] * fb[k][c];
                    if r == c {
                        v += bsb;
                    }
                    v *= ah;
                    out.hessian[3 * k + r][3 * l + c] = v;
                    out.hessian[3 * l + c][3 * k + r] = v;
                }
            }
        }
    }
    if projection != Projection::None {
        project(&mut out.hessian, projection);
    }
    check_finite(&out, order)?;
    Ok(out)
}
