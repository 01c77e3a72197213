//! Crease rotational spring between the two sides' mid-edge normals of a crease edge (the hinge
//! of [`super::hinge`] with the mid-edge operator of [`super::midedge`], DESIGN §4 items 2-3).
//!
//! # Formula
//!
//! Each side `k` of the crease has its own edge normal, tilted by `phi_k` \[rad\] from its face
//! toward the other face, so the two normals make the angle `psi = theta - phi_0 - phi_1`:
//!
//! ```text
//! W       = (kappa / 2) l wrap(psi - psi0)^2                                   [J]
//! dW/dq   = kappa l p J,      p = wrap(psi - psi0),  J = (dtheta/dx, -1, -1)
//! d2W/dq2 = kappa l ( J J^T + p d2theta/dx2 )
//! ```
//!
//! with `kappa`, `l` and the rest angle (here psi0) of [`HingeRest`]. With both tilts zero this
//! is the hinge of [`super::hinge`] on the face normals.
//!
//! # Local DOF order
//!
//! 14 DOFs: the 12 of [`crate::mesh::HingeStencil`] order (edge end 0, edge end 1, the opposite
//! vertex of side 0, the opposite vertex of side 1), then `phi_0` (side 0) and `phi_1` (side 1).

// Index loops mirror the indices of the formulas in the docs.
#![allow(clippy::needless_range_loop)]

use glam::DVec3;

use super::dihedral::{self, wrap_angle};
use super::error::{ShellError, check_finite};
use super::hinge::HingeRest;
use super::projection::project;
use super::{LocalEval, Order, Projection};

/// Crease energy \[J\] and, per `order`, gradient and Hessian (formula and 14-DOF order in the
/// module docs); `phi` the two sides' tilts \[rad\].
///
/// Fails with [`ShellError::DegenerateHinge`] on a collapsed edge or triangle and with
/// [`ShellError::NonFinite`] on non-finite output.
pub fn evaluate(
    rest: &HingeRest,
    x: &[DVec3; 4],
    phi: [f64; 2],
    order: Order,
    projection: Projection,
) -> Result<LocalEval<14>, ShellError> {
    let k = rest.stiffness * rest.length;
    let mut out = LocalEval::zero();
    let psi = |t: f64| wrap_angle(t - phi[0] - phi[1] - rest.rest_angle);
    match order {
        Order::Energy => {
            let p = psi(dihedral::angle(x)?);
            out.energy = 0.5 * k * p * p;
        }
        Order::Gradient | Order::Hessian => {
            let (t, g, h) = if order == Order::Hessian {
                dihedral::angle_gradient_hessian(x)?
            } else {
                let (t, g) = dihedral::angle_gradient(x)?;
                (t, g, [[0.0; 12]; 12])
            };
            let p = psi(t);
            out.energy = 0.5 * k * p * p;
            let mut jac = [0.0; 14];
            jac[..12].copy_from_slice(&g);
            jac[12] = -1.0;
            jac[13] = -1.0;
            for i in 0..14 {
                out.gradient[i] = k * p * jac[i];
            }
            if order == Order::Hessian {
                for i in 0..14 {
                    for j in 0..14 {
                        out.hessian[i][j] = k * jac[i] * jac[j];
                    }
                }
                for i in 0..12 {
                    for j in 0..12 {
                        out.hessian[i][j] += k * p * h[i][j];
                    }
                }
                if projection != Projection::None {
                    project(&mut out.hessian, projection);
                }
            }
        }
    }
    check_finite(&out, order)?;
    Ok(out)
}
