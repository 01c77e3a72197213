//! Bending of one triangle with mid-edge normals (Grinspun, Gingold, Reisman & Zorin 2006,
//! "Computing discrete shape operators on general meshes"; DESIGN §4 item 2): each edge carries
//! its own normal, rotated about the edge by an extra unknown, solved for with the positions.
//!
//! # Formula
//!
//! With the rest weights `c_i = d_i d_i^T / (2 A l_i) = (l_i / (2 A)) n_i n_i^T` \[1/m\] of
//! [`super::bending`] (`n_i` the unit outward rest normal of edge `i` in the triangle's plane),
//! the triangle's side of edge `i` tilts the edge normal away from the face normal by
//! `tau_i` \[rad\] and the shape operator is
//!
//! ```text
//! Lambda = sum_i 2 tau_i c_i = sum_i tau_i (l_i / A) n_i n_i^T                    [1/m]
//! tau_i  = theta_i / 2 + s_i phi_i    (a smooth edge: one normal shared by both sides)
//! tau_i  = phi_i                      (a crease edge: each side its own normal)
//! ```
//!
//! `theta_i` the signed dihedral angle of edge `i` (as in [`super::bending`]), `phi_i` the
//! edge's unknown \[rad\], `s_i = +1` on the edge's first side and `-1` on its second, so both
//! sides see one normal: `tau_first + tau_second = theta`. With `phi = 0` this is exactly the
//! paper's operator (eq. 2). The energy is that of [`super::bending`] in the changes
//! `delta_i = 2 (tau_i - tau0_i)`:
//!
//! ```text
//! delta_i = a_i wrap(theta_i - theta0_i) + 2 s_i (phi_i - phi0_i),   a_i = 1 smooth, 0 crease
//! W       = delta^T K delta / 2,  K_ij = A (h^3/12) (2 mu tr(c_i c_j) + lambda tr(c_i) tr(c_j))
//! ```
//!
//! Linearized about a flat sheet this is DESIGN §4.2's `(theta_e/2 + s phi_e)(l_e/A) n_e n_e^T`.
//! The nonlinear form keeps the angles themselves, as the paper's operator does (libshell's
//! `MidedgeAngleTanFormulation` puts `tan` of them instead; the two agree to third order in the
//! tilts, which stay small on elastically bent facets). This choice makes `phi = 0` reproduce
//! the paper's operator to round-off at any deformation, which the cross-formulation test uses.
//!
//! With `J` the 3 x 21 Jacobian of `delta` (rows `a_i dtheta_i/dx` and `2 s_i` on `phi_i`):
//!
//! ```text
//! dW/dq   = J^T K delta                                        [N, N m/rad]
//! d2W/dq2 = J^T K J + sum_i (K delta)_i a_i d2theta_i/dx2
//! ```
//!
//! # Local DOF order
//!
//! 21 DOFs: the 18 of [`super::bending`] ([`crate::mesh::BendingStencil`] order: corners 0, 1, 2,
//! then the flap vertex opposite edge 0, 1, 2, point `k` at `3k..3k+3`), then `phi_0, phi_1,
//! phi_2` (entries 18, 19, 20) of edges 0, 1, 2 (edge `i` opposite corner `i`).

// Index loops mirror the indices of the formulas in the docs.
#![allow(clippy::needless_range_loop)]

use glam::{DVec2, DVec3};

use super::bending::{BendingRest, add_dihedral_hessians, hinge_of, hinge_points};
use super::dihedral::{self, wrap_angle};
use super::error::{ShellError, check_finite};
use super::projection::project;
use super::{LocalEval, Order, Projection};
use crate::pattern::material::Material;

/// How one edge of a triangle enters its mid-edge shape operator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MidedgeSide {
    /// A smooth edge: one normal for both sides, `tau = theta/2 + sign phi`.
    Smooth {
        /// `+1` on the edge's first side, `-1` on its second.
        sign: f64,
        /// Rest dihedral angle theta0 \[rad\] in (-pi, pi].
        rest_angle: f64,
    },
    /// A crease edge: this side's own normal, `tau = phi` (the crease hinge acts on the
    /// dihedral of the two sides' normals).
    Crease,
}

/// Per-triangle rest data of the mid-edge bending energy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MidedgeRest {
    /// Shape-operator weights; its `active` flags are the smooth edges (`a_i = 1`).
    plate: BendingRest,
    /// `s_i` (`+1` for crease sides).
    sign: [f64; 3],
    /// Rest values phi0_i of the edge unknowns \[rad\].
    rest_phi: [f64; 3],
}

impl MidedgeRest {
    /// Rest data from the centre triangle's rest corners (2D, counter-clockwise) \[m\] and how
    /// each edge enters; the edge unknowns rest at zero.
    ///
    /// Fails like [`BendingRest::new`].
    pub fn new(rest: [DVec2; 3], sides: [MidedgeSide; 3]) -> Result<Self, ShellError> {
        let active = sides.map(|s| matches!(s, MidedgeSide::Smooth { .. }));
        let angles = sides.map(|s| match s {
            MidedgeSide::Smooth { rest_angle, .. } => rest_angle,
            MidedgeSide::Crease => 0.0,
        });
        let sign = sides.map(|s| match s {
            MidedgeSide::Smooth { sign, .. } => sign,
            MidedgeSide::Crease => 1.0,
        });
        Ok(Self {
            plate: BendingRest::new(rest, active, angles)?,
            sign,
            rest_phi: [0.0; 3],
        })
    }

    /// The same rest data with rest values `phi0` of the edge unknowns \[rad\] (a full plastic
    /// reset makes the current tilts the rest tilts).
    pub fn with_rest_phi(self, rest_phi: [f64; 3]) -> Self {
        Self { rest_phi, ..self }
    }

    /// Rest area A \[m^2\].
    pub fn area(&self) -> f64 {
        self.plate.area()
    }

    /// The same rest data with edge `k` (0, 1, 2) a free boundary edge of a finite sheet: its
    /// normal is this side's own (`tau_k = phi_k`, as at a crease side), so the edge unknown is
    /// free and no moment acts across the edge (the natural boundary condition); the missing
    /// flap vertex is never read.
    pub fn with_free_edge(self, k: usize) -> Self {
        let mut r = self;
        r.plate = r.plate.without_edge(k);
        r.sign[k] = 1.0;
        r
    }

    /// Which edges are smooth (read the dihedral angle).
    pub fn smooth(&self) -> [bool; 3] {
        self.plate.active()
    }

    /// How each edge enters (rest angles as given).
    pub fn sides(&self) -> [MidedgeSide; 3] {
        let a = self.plate.rest_angles();
        std::array::from_fn(|i| {
            if self.plate.active()[i] {
                MidedgeSide::Smooth {
                    sign: self.sign[i],
                    rest_angle: a[i],
                }
            } else {
                MidedgeSide::Crease
            }
        })
    }

    /// The changes `delta_i` (formula in the module docs) at given dihedral angles.
    fn deltas(&self, theta: &[f64; 3], phi: &[f64; 3]) -> [f64; 3] {
        let active = self.plate.active();
        let theta0 = self.plate.rest_angles();
        std::array::from_fn(|i| {
            let bend = if active[i] {
                wrap_angle(theta[i] - theta0[i])
            } else {
                0.0
            };
            bend + 2.0 * self.sign[i] * (phi[i] - self.rest_phi[i])
        })
    }
}

/// Current mid-edge shape operator `Lambda = sum_i 2 tau_i c_i` \[1/m\] in the centre triangle's
/// rest frame (for strain reports).
pub fn shape_operator(
    rest: &MidedgeRest,
    x: &[DVec3; 6],
    phi: &[f64; 3],
) -> Result<[[f64; 2]; 2], ShellError> {
    let active = rest.plate.active();
    let mut alpha = [0.0; 3];
    for i in 0..3 {
        let t = if active[i] {
            dihedral::angle(&hinge_of(x, i))?
        } else {
            0.0
        };
        alpha[i] = t + 2.0 * rest.sign[i] * phi[i];
    }
    Ok(rest.plate.combine(&alpha))
}

/// Mid-edge bending energy \[J\] and, per `order`, gradient \[N; N m/rad\] and Hessian of one
/// triangle (formula and 21-DOF order in the module docs); `x` the stencil's six points
/// \[m\], `phi` the unknowns of edges 0, 1, 2 \[rad\]. `projection` applies to the Hessian only.
///
/// Fails with [`ShellError::DegenerateHinge`] when a smooth edge's hinge is collapsed and with
/// [`ShellError::NonFinite`] on non-finite output.
pub fn evaluate(
    rest: &MidedgeRest,
    material: &Material,
    x: &[DVec3; 6],
    phi: &[f64; 3],
    order: Order,
    projection: Projection,
) -> Result<LocalEval<21>, ShellError> {
    let active = rest.plate.active();
    let mut out = LocalEval::zero();
    let mut theta = [0.0; 3];
    let mut grads = [[0.0; 12]; 3];
    for i in 0..3 {
        if !active[i] {
            continue;
        }
        let hx = hinge_of(x, i);
        theta[i] = match order {
            Order::Energy => dihedral::angle(&hx)?,
            Order::Gradient | Order::Hessian => {
                let (t, g) = dihedral::angle_gradient(&hx)?;
                grads[i] = g;
                t
            }
        };
    }
    let delta = rest.deltas(&theta, phi);
    let k = rest.plate.stiffness(material);
    let kd: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| k[i][j] * delta[j]).sum());
    out.energy = 0.5 * (0..3).map(|i| delta[i] * kd[i]).sum::<f64>();
    if order == Order::Energy {
        check_finite(&out, order)?;
        return Ok(out);
    }

    // J: rows a_i dtheta_i/dx (scattered into the 18 point DOFs) and 2 s_i on phi_i.
    let mut jac = [[0.0; 21]; 3];
    for i in 0..3 {
        if active[i] {
            for (a, &p) in hinge_points(i).iter().enumerate() {
                for r in 0..3 {
                    jac[i][3 * p + r] = grads[i][3 * a + r];
                }
            }
        }
        jac[i][18 + i] = 2.0 * rest.sign[i];
    }
    for i in 0..3 {
        for d in 0..21 {
            out.gradient[d] += kd[i] * jac[i][d];
        }
    }
    if order == Order::Gradient {
        check_finite(&out, order)?;
        return Ok(out);
    }

    // J^T K J.
    for i in 0..3 {
        let mut u = [0.0; 21];
        for j in 0..3 {
            for d in 0..21 {
                u[d] += k[i][j] * jac[j][d];
            }
        }
        for a in 0..21 {
            let ja = jac[i][a];
            if ja != 0.0 {
                for b in 0..21 {
                    out.hessian[a][b] += ja * u[b];
                }
            }
        }
    }
    // sum_i (K delta)_i a_i Hess(theta_i), scattered.
    add_dihedral_hessians(&mut out.hessian, x, &active, &kd)?;
    if projection != Projection::None {
        project(&mut out.hessian, projection);
    }
    check_finite(&out, order)?;
    Ok(out)
}
