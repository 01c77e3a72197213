//! Bending of one triangle and its three flaps via the paper's shape operator
//! (paper Sec. 4.1 eq. 2, DESIGN §4 item 2).
//!
//! # Formula
//!
//! All quantities but `theta_i` are rest quantities of the centre triangle: area `A`, edge
//! lengths `l_i`, outward edge normals `d_i` in its (2D) rest plane with `|d_i| = l_i`. With
//! `c_i = d_i d_i^T / (2 A l_i)` \[1/m\] (2x2):
//!
//! ```text
//! Lambda = sum_i theta_i c_i                          (eq. 2, shape operator) [1/m]
//! S      = sum_i phi_i c_i,  phi_i = wrap(theta_i - theta0_i)   (= Lambda - Lambda0)
//! W      = A (h^3/12) ( mu tr(S^2) + lambda/2 tr(S)^2 )          [J]
//!        = A (D/2) ( (1 - nu) tr(S^2) + nu tr(S)^2 ),  D = E h^3 / (12 (1 - nu^2))
//! ```
//!
//! Inactive edges (crease edges during folding, free boundaries) contribute nothing: their
//! `theta_i := 0` and `theta0_i := 0`, and their flap vertex is never read. `theta_i` is the
//! signed dihedral angle of [`super::dihedral`] of the hinge (corner i+1, corner i+2, corner i,
//! flap i), so `theta > 0` (valley, the sheet curving up toward +z) gives a positive Lambda:
//! for small slopes `Lambda ~ +grad grad w` (the opposite sign of the Kirchhoff curvature
//! `k = -grad grad w` of DESIGN §2). `phi_i` is wrapped into (-pi, pi] as for the crease
//! hinge; away from the branch cut `S = Lambda - Lambda0` exactly.
//!
//! The energy is the quadratic form `W = phi^T K phi / 2` with the constant 3x3
//! `K_ij = A (h^3/12) (2 mu tr(c_i c_j) + lambda tr(c_i) tr(c_j))`, hence
//!
//! ```text
//! dW/dx   = sum_i (K phi)_i dtheta_i/dx                                           [N]
//! d2W/dx2 = sum_ij K_ij dtheta_i/dx dtheta_j/dx^T + sum_i (K phi)_i d2theta_i/dx2   [N/m]
//! ```
//!
//! # Local DOF order
//!
//! 18 DOFs ([`crate::mesh::BendingStencil`] order): corners 0, 1, 2 of the centre triangle
//! (counter-clockwise at rest), then the flap vertex opposite edge 0, 1, 2, where edge `i` runs
//! from corner `i+1` to corner `i+2`; point `k` at entries `3k..3k+3`.

// Index loops mirror the indices of the formulas in the docs.
#![allow(clippy::needless_range_loop)]

use glam::{DVec2, DVec3};

use super::dihedral::{self, wrap_angle};
use super::error::{ShellError, check_finite};
use super::hinge::check_rest_angle;
use super::projection::project;
use super::{LocalEval, Order, Projection};
use crate::pattern::material::Material;

/// Stencil points of hinge `i` in dihedral order: (corner i+1, corner i+2, corner i, flap i).
#[inline]
/// Adds `sum_i w_i Hess(theta_i)` to a stencil Hessian whose first 18 entries are the six
/// stencil points `x`, edge i's dihedral angle taken in its hinge order ([`hinge_points`]);
/// inactive edges and zero weights are skipped. Shared by the paper's operator and the
/// mid-edge one (whose tilt unknowns follow the points).
pub(super) fn add_dihedral_hessians<const N: usize>(
    hessian: &mut [[f64; N]; N],
    x: &[DVec3; 6],
    active: &[bool; 3],
    w: &[f64; 3],
) -> Result<(), ShellError> {
    for i in 0..3 {
        if active[i] && w[i] != 0.0 {
            dihedral::add_scaled_hessian(&hinge_of(x, i), w[i], hinge_points(i), hessian)?;
        }
    }
    Ok(())
}

pub(super) const fn hinge_points(i: usize) -> [usize; 4] {
    [(i + 1) % 3, (i + 2) % 3, i, 3 + i]
}

/// Per-triangle rest data of the shape-operator bending energy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BendingRest {
    /// Rest area A \[m^2\].
    area: f64,
    /// Which edges enter the shape operator.
    active: [bool; 3],
    /// Rest angles theta0_i \[rad\] (0 on inactive edges).
    rest_angles: [f64; 3],
    /// `c_i = d_i d_i^T / (2 A l_i)` as (xx, xy, yy) \[1/m\], on every edge (an inactive edge's
    /// angle change is always zero, so its `c_i` never enters the paper operator; the mid-edge
    /// operator of [`super::midedge`] uses it with the edge's own normal).
    c: [[f64; 3]; 3],
    /// `tr(c_i c_j)` \[1/m^2\].
    tr_cc: [[f64; 3]; 3],
    /// `tr(c_i)` \[1/m\].
    tr_c: [f64; 3],
}

impl BendingRest {
    /// Precomputes the shape-operator weights from the centre triangle's rest corners (2D,
    /// counter-clockwise) \[m\], which edges are active, and the rest angles theta0_i \[rad\].
    ///
    /// Fails with [`ShellError::DegenerateRest`] (area not positive or at round-off level of
    /// the edges), [`ShellError::DegenerateEdge`], or [`ShellError::BadRestAngle`] (an active
    /// edge's rest angle not in (-pi, pi]).
    pub fn new(
        rest: [DVec2; 3],
        active: [bool; 3],
        rest_angles: [f64; 3],
    ) -> Result<Self, ShellError> {
        let area = 0.5 * (rest[1] - rest[0]).perp_dot(rest[2] - rest[0]);
        let mut lmax2: f64 = 0.0;
        for i in 0..3 {
            let t = rest[(i + 2) % 3] - rest[(i + 1) % 3];
            let l2 = t.length_squared();
            if !(l2.is_finite() && l2 > 0.0) {
                return Err(ShellError::DegenerateEdge { length: l2.sqrt() });
            }
            lmax2 = lmax2.max(l2);
        }
        if !(area.is_finite() && 2.0 * area > 16.0 * f64::EPSILON * lmax2) {
            return Err(ShellError::DegenerateRest { area });
        }
        let mut c = [[0.0; 3]; 3];
        let mut theta0 = [0.0; 3];
        for i in 0..3 {
            if active[i] {
                check_rest_angle(rest_angles[i])?;
                theta0[i] = rest_angles[i];
            }
            let t = rest[(i + 2) % 3] - rest[(i + 1) % 3];
            // Outward normal of a counter-clockwise triangle: t rotated clockwise, |d| = l.
            let d = DVec2::new(t.y, -t.x);
            let s = 1.0 / (2.0 * area * t.length());
            c[i] = [s * d.x * d.x, s * d.x * d.y, s * d.y * d.y];
        }
        let mut tr_cc = [[0.0; 3]; 3];
        let mut tr_c = [0.0; 3];
        for i in 0..3 {
            tr_c[i] = c[i][0] + c[i][2];
            for j in 0..3 {
                tr_cc[i][j] = c[i][0] * c[j][0] + 2.0 * c[i][1] * c[j][1] + c[i][2] * c[j][2];
            }
        }
        Ok(Self {
            area,
            active,
            rest_angles: theta0,
            c,
            tr_cc,
            tr_c,
        })
    }

    /// Rest area A \[m^2\].
    pub fn area(&self) -> f64 {
        self.area
    }

    /// The same rest data with edge `k` (0, 1, 2) left out of the shape operator: a free
    /// boundary edge of a finite sheet, whose flap vertex does not exist (DESIGN §4 item 2:
    /// `theta_k := 0`, never read).
    pub fn without_edge(self, k: usize) -> Self {
        let mut r = self;
        r.active[k] = false;
        r.rest_angles[k] = 0.0;
        r
    }

    /// Which edges enter the shape operator.
    pub fn active(&self) -> [bool; 3] {
        self.active
    }

    /// Rest angles theta0_i \[rad\] (0 on inactive edges).
    pub fn rest_angles(&self) -> [f64; 3] {
        self.rest_angles
    }

    /// Rest shape operator `Lambda0 = sum_i theta0_i c_i` \[1/m\] (2x2, rest frame).
    pub fn rest_shape_operator(&self) -> [[f64; 2]; 2] {
        self.combine(&self.rest_angles)
    }

    /// `sum_i w_i c_i` as a 2x2 matrix.
    pub(super) fn combine(&self, w: &[f64; 3]) -> [[f64; 2]; 2] {
        let mut m = [0.0; 3];
        for i in 0..3 {
            for (mk, ck) in m.iter_mut().zip(self.c[i]) {
                *mk += w[i] * ck;
            }
        }
        [[m[0], m[1]], [m[1], m[2]]]
    }

    /// Energy `phi^T K phi / 2` and `K phi` for angle changes `phi`.
    #[inline]
    fn quadratic(&self, material: &Material, phi: &[f64; 3]) -> (f64, [f64; 3]) {
        let k = self.stiffness(material);
        let kphi: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| k[i][j] * phi[j]).sum());
        (0.5 * (0..3).map(|i| phi[i] * kphi[i]).sum::<f64>(), kphi)
    }

    /// The constant quadratic form `K` of the energy in the angle changes \[J/rad^2\].
    pub(super) fn stiffness(&self, material: &Material) -> [[f64; 3]; 3] {
        let h = material.thickness;
        let s = self.area * h * h * h / 12.0;
        let mu2 = 2.0 * material.mu();
        let lambda = material.lambda_plane_stress();
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                s * (mu2 * self.tr_cc[i][j] + lambda * self.tr_c[i] * self.tr_c[j])
            })
        })
    }
}

#[inline]
pub(super) fn hinge_of(x: &[DVec3; 6], i: usize) -> [DVec3; 4] {
    hinge_points(i).map(|k| x[k])
}

/// Current shape operator `Lambda = sum_i theta_i c_i` \[1/m\] (paper eq. 2) as a 2x2 matrix in the
/// centre triangle's rest frame, inactive edges counting as flat. For strain reports.
pub fn shape_operator(rest: &BendingRest, x: &[DVec3; 6]) -> Result<[[f64; 2]; 2], ShellError> {
    let mut theta = [0.0; 3];
    for i in 0..3 {
        if rest.active[i] {
            theta[i] = dihedral::angle(&hinge_of(x, i))?;
        }
    }
    Ok(rest.combine(&theta))
}

/// Bending energy W \[J\] alone: the cheap path (angles only, no derivatives, no 18 x 18 output).
///
/// Fails like [`evaluate`].
pub fn energy(rest: &BendingRest, material: &Material, x: &[DVec3; 6]) -> Result<f64, ShellError> {
    let mut phi = [0.0; 3];
    for i in 0..3 {
        if rest.active[i] {
            phi[i] = wrap_angle(dihedral::angle(&hinge_of(x, i))? - rest.rest_angles[i]);
        }
    }
    let w = rest.quadratic(material, &phi).0;
    if w.is_finite() {
        Ok(w)
    } else {
        Err(ShellError::NonFinite { what: "energy" })
    }
}

/// Bending energy \[J\] and, per `order`, gradient \[N\] and Hessian \[N/m\] of one stencil (formula
/// and 18-DOF order in the module docs). `projection` is applied to the Hessian only.
///
/// Fails with [`ShellError::DegenerateHinge`] when an active hinge is collapsed and with
/// [`ShellError::NonFinite`] on non-finite output.
pub fn evaluate(
    rest: &BendingRest,
    material: &Material,
    x: &[DVec3; 6],
    order: Order,
    projection: Projection,
) -> Result<LocalEval<18>, ShellError> {
    let mut out = LocalEval::zero();
    if order == Order::Energy {
        out.energy = energy(rest, material, x)?;
        return Ok(out);
    }
    let k = rest.stiffness(material);
    let mut phi = [0.0; 3];
    let mut grads = [[0.0; 12]; 3];
    for i in 0..3 {
        if !rest.active[i] {
            continue;
        }
        let (t, g) = dihedral::angle_gradient(&hinge_of(x, i))?;
        grads[i] = g;
        phi[i] = wrap_angle(t - rest.rest_angles[i]);
    }
    // K phi (inactive edges have phi_i = 0 and a zero angle Jacobian, so they drop out).
    let (w, kphi) = rest.quadratic(material, &phi);
    out.energy = w;

    // Gradients of the angles scattered into the 18 local DOFs.
    let mut j18 = [[0.0; 18]; 3];
    for i in 0..3 {
        if !rest.active[i] {
            continue;
        }
        for (a, &p) in hinge_points(i).iter().enumerate() {
            for r in 0..3 {
                j18[i][3 * p + r] = grads[i][3 * a + r];
            }
        }
    }
    for i in 0..3 {
        for d in 0..18 {
            out.gradient[d] += kphi[i] * j18[i][d];
        }
    }
    if order == Order::Gradient {
        check_finite(&out, order)?;
        return Ok(out);
    }

    // J^T K J: u_i = sum_j K_ij J_j, then H = sum_i J_i u_i^T.
    for i in 0..3 {
        if !rest.active[i] {
            continue;
        }
        let mut u = [0.0; 18];
        for j in 0..3 {
            if k[i][j] != 0.0 {
                for d in 0..18 {
                    u[d] += k[i][j] * j18[j][d];
                }
            }
        }
        for a in 0..18 {
            let ja = j18[i][a];
            if ja != 0.0 {
                for b in 0..18 {
                    out.hessian[a][b] += ja * u[b];
                }
            }
        }
    }
    // sum_i (K phi)_i Hess(theta_i), each added at its hinge's points.
    add_dihedral_hessians(&mut out.hessian, x, &rest.active, &kphi)?;
    if projection != Projection::None {
        project(&mut out.hessian, projection);
    }
    check_finite(&out, order)?;
    Ok(out)
}
