//! Crease rotational spring on a hinge (DESIGN §4 item 3; hinge elements of paper Sec. 4.1).
//!
//! # Formula
//!
//! ```text
//! W = (kappa / 2) l (theta - theta0)^2                        [J]
//! dW/dx   = kappa l phi  dtheta/dx                            [N]
//! d2W/dx2 = kappa l ( dtheta/dx dtheta/dx^T + phi d2theta/dx2 ) [N/m]
//! ```
//!
//! with `kappa` the crease stiffness per unit length \[N m / (m rad)\], `l` the rest edge length
//! \[m\], `theta` the signed dihedral angle of [`super::dihedral`] and
//! `phi = wrap(theta - theta0)` wrapped into (-pi, pi], so a crease folded flat (theta0 near
//! +-pi) does not see a 2 pi jump when theta crosses the branch cut.
//!
//! # Local DOF order
//!
//! 12 DOFs in [`crate::mesh::HingeStencil`] order: edge end 0, edge end 1, the opposite vertex of
//! side 0 (so 0, 1, 2 is counter-clockwise at rest), the opposite vertex of side 1.

// Index loops mirror the indices of the formulas in the docs.
#![allow(clippy::needless_range_loop)]

use glam::DVec3;

use super::dihedral::{self, wrap_angle};
use super::error::{ShellError, check_finite};
use super::projection::project;
use super::{LocalEval, Order, Projection};

/// Rest data of one crease hinge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HingeRest {
    /// Rest length l of the crease edge \[m\].
    pub length: f64,
    /// Crease stiffness kappa per unit length \[N m / (m rad)\].
    pub stiffness: f64,
    /// Rest angle theta0 \[rad\] in (-pi, pi] (FOLD sign: valley positive).
    pub rest_angle: f64,
}

impl HingeRest {
    /// Validated rest data: `length > 0`, `stiffness >= 0` (both finite), `rest_angle` in
    /// (-pi, pi].
    pub fn new(length: f64, stiffness: f64, rest_angle: f64) -> Result<Self, ShellError> {
        if !(length.is_finite() && length > 0.0) {
            return Err(ShellError::DegenerateEdge { length });
        }
        if !(stiffness.is_finite() && stiffness >= 0.0) {
            return Err(ShellError::BadStiffness { value: stiffness });
        }
        check_rest_angle(rest_angle)?;
        Ok(Self {
            length,
            stiffness,
            rest_angle,
        })
    }
}

/// Checks that a rest angle is finite and in (-pi, pi].
pub(crate) fn check_rest_angle(angle: f64) -> Result<(), ShellError> {
    use std::f64::consts::PI;
    if angle.is_finite() && angle > -PI && angle <= PI {
        Ok(())
    } else {
        Err(ShellError::BadRestAngle { angle })
    }
}

/// Crease energy W \[J\] alone (the cheap path for line searches).
pub fn energy(rest: &HingeRest, x: &[DVec3; 4]) -> Result<f64, ShellError> {
    let phi = wrap_angle(dihedral::angle(x)? - rest.rest_angle);
    let w = 0.5 * rest.stiffness * rest.length * phi * phi;
    if w.is_finite() {
        Ok(w)
    } else {
        Err(ShellError::NonFinite { what: "energy" })
    }
}

/// Crease energy \[J\] and, per `order`, gradient \[N\] and Hessian \[N/m\] (formula and 12-DOF order
/// in the module docs).
///
/// Fails with [`ShellError::DegenerateHinge`] on a collapsed edge or triangle and with
/// [`ShellError::NonFinite`] on non-finite output.
pub fn evaluate(
    rest: &HingeRest,
    x: &[DVec3; 4],
    order: Order,
    projection: Projection,
) -> Result<LocalEval<12>, ShellError> {
    let k = rest.stiffness * rest.length;
    let mut out = LocalEval::zero();
    match order {
        Order::Energy => out.energy = energy(rest, x)?,
        Order::Gradient => {
            let (t, g) = dihedral::angle_gradient(x)?;
            let phi = wrap_angle(t - rest.rest_angle);
            out.energy = 0.5 * k * phi * phi;
            let s = k * phi;
            for i in 0..12 {
                out.gradient[i] = s * g[i];
            }
        }
        Order::Hessian => {
            let (t, g, h) = dihedral::angle_gradient_hessian(x)?;
            let phi = wrap_angle(t - rest.rest_angle);
            out.energy = 0.5 * k * phi * phi;
            let s = k * phi;
            for i in 0..12 {
                out.gradient[i] = s * g[i];
                for j in 0..12 {
                    out.hessian[i][j] = k * g[i] * g[j] + s * h[i][j];
                }
            }
            if projection != Projection::None {
                project(&mut out.hessian, projection);
            }
        }
    }
    check_finite(&out, order)?;
    Ok(out)
}
