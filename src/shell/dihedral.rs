//! Signed dihedral angle of a hinge, with its analytic gradient and Hessian (DESIGN §2, §4).
//!
//! # Hinge and local DOF order
//!
//! Four points, 12 DOFs, point `k` at entries `3k..3k+3`:
//! `x0`, `x1` the shared edge, `x2` the opposite vertex of triangle A = (x0, x1, x2)
//! (counter-clockwise at rest seen from +z), `x3` the opposite vertex of triangle
//! B = (x1, x0, x3). This is the order of [`crate::mesh::HingeStencil`].
//!
//! # Formula (FOLD convention, DESIGN §2)
//!
//! With `e = x1 - x0`, `n_A = e x (x2 - x0)`, `n_B = (x0 - x1) x (x3 - x1)`:
//!
//! ```text
//! theta = atan2( (n_B x n_A) . e / |e| ,  n_A . n_B )      in (-pi, pi]   [rad]
//! ```
//!
//! 0 when flat, positive for a valley (both triangles rise toward +n_A, a V seen from +z),
//! negative for a mountain. atan2 (never acos) keeps it accurate near 0 and near +-pi.
//!
//! # Gradient
//!
//! With heights `h_A = |n_A| / |e|`, `h_B = |n_B| / |e|`, the scaled normals
//! `m_A = n_A / (|n_A| h_A) = |e| n_A / |n_A|^2` (likewise `m_B`) and the edge coordinates of the
//! feet of the opposite vertices `a_A = (x2 - x0) . e / |e|^2`, `a_B = (x3 - x0) . e / |e|^2`:
//!
//! ```text
//! dtheta/dx2 = m_A,   dtheta/dx3 = m_B,
//! dtheta/dx0 = -(1 - a_A) m_A - (1 - a_B) m_B,
//! dtheta/dx1 = -a_A m_A - a_B m_B                                     [rad/m]
//! ```
//!
//! (`x2` only rotates triangle A about the edge, at rate 1/h_A; the edge rows follow from
//! invariance under translations and rotations, and `dtheta/dx0 . e = dtheta/dx1 . e = 0`.)
//!
//! # Hessian
//!
//! Write the gradient as `g_i = w_A,i m_A + w_B,i m_B` with weights
//! `w_A = (a_A - 1, -a_A, 1, 0)`, `w_B = (a_B - 1, -a_B, 0, 1)`. Then the 3x3 block
//!
//! ```text
//! d g_i / d x_j = m_A (d w_A,i / d x_j)^T + w_A,i d m_A / d x_j  +  (same for B)     [rad/m^2]
//! d m / d x_k   = n (d|e|/dx_k)^T / |n|^2 + |e| / |n|^2 (I - 2 n^ n^T) [E_k]x
//! ```
//!
//! where `\[E_k\]x` is the cross-product matrix of the edge of the triangle opposite its vertex
//! `k`, taken counter-clockwise (`dn = E_k x dx_k`): for A, `E_0 = x2 - x1`, `E_1 = x0 - x2`,
//! `E_2 = x1 - x0`; for B, `E_1 = x3 - x0`, `E_0 = x1 - x3`, `E_3 = x0 - x1`;
//! `d|e|/dx_1 = -d|e|/dx_0 = e/|e|`; and
//! `d a_A/dx_2 = e/|e|^2`, `d a_A/dx_1 = ((x2 - x0) - 2 a_A e)/|e|^2`,
//! `d a_A/dx_0 = -(d a_A/dx_1 + d a_A/dx_2)` (likewise `a_B` with `x3`). The result is symmetric
//! in exact arithmetic: the blocks `j >= i` are computed, those below are their transposes, and
//! the diagonal blocks are symmetrized (symmetric to the last bit, at 10 of the 16 blocks' cost).
//!
//! # Degenerate states
//!
//! A collapsed edge or triangle has no dihedral angle: every function here returns
//! [`ShellError::DegenerateHinge`] then, and [`ShellError::NonFinite`] if an output overflows.
//! Near `+-pi` the angle jumps by `2 pi` across the branch cut; the derivatives are smooth there.

// Index loops mirror the indices of the formulas in the docs.
#![allow(clippy::needless_range_loop)]

use glam::{DMat3, DVec3};

use super::error::{ShellError, check_finite};
use super::{LocalEval, Order};

/// Quantities shared by the angle and its derivatives.
struct Frame {
    e: DVec3,
    len2: f64,
    len: f64,
    na: DVec3,
    nb: DVec3,
    na2: f64,
    nb2: f64,
}

#[inline]
fn frame(x: &[DVec3; 4]) -> Result<Frame, ShellError> {
    let e = x[1] - x[0];
    let na = e.cross(x[2] - x[0]);
    let nb = (x[0] - x[1]).cross(x[3] - x[1]);
    let len2 = e.length_squared();
    let na2 = na.length_squared();
    let nb2 = nb.length_squared();
    let ok = |v: f64| v > 0.0 && v.is_finite();
    if !(ok(len2) && ok(na2) && ok(nb2)) {
        return Err(ShellError::DegenerateHinge {
            edge_length: len2.sqrt(),
            area_a: 0.5 * na2.sqrt(),
            area_b: 0.5 * nb2.sqrt(),
        });
    }
    Ok(Frame {
        e,
        len2,
        len: len2.sqrt(),
        na,
        nb,
        na2,
        nb2,
    })
}

#[inline]
fn angle_of(f: &Frame) -> f64 {
    let s = f.nb.cross(f.na).dot(f.e) / f.len;
    let c = f.na.dot(f.nb);
    let t = s.atan2(c);
    // atan2 gives [-pi, pi]; the convention is (-pi, pi].
    if t == -std::f64::consts::PI {
        std::f64::consts::PI
    } else {
        t
    }
}

/// Signed dihedral angle theta \[rad\] in (-pi, pi] of the hinge `x` (order in the module docs):
/// 0 flat, positive valley, negative mountain.
pub fn angle(x: &[DVec3; 4]) -> Result<f64, ShellError> {
    let f = frame(x)?;
    let t = angle_of(&f);
    if t.is_finite() {
        Ok(t)
    } else {
        Err(ShellError::NonFinite { what: "energy" })
    }
}

/// Per-point gradient pieces: scaled normals and edge coordinates of the feet.
struct GradParts {
    ma: DVec3,
    mb: DVec3,
    aa: f64,
    ab: f64,
}

#[inline]
fn grad_parts(f: &Frame, x: &[DVec3; 4]) -> GradParts {
    GradParts {
        ma: f.na * (f.len / f.na2),
        mb: f.nb * (f.len / f.nb2),
        aa: (x[2] - x[0]).dot(f.e) / f.len2,
        ab: (x[3] - x[0]).dot(f.e) / f.len2,
    }
}

#[inline]
fn gradient_of(p: &GradParts) -> [DVec3; 4] {
    [
        -(1.0 - p.aa) * p.ma - (1.0 - p.ab) * p.mb,
        -p.aa * p.ma - p.ab * p.mb,
        p.ma,
        p.mb,
    ]
}

#[inline]
fn flatten(g: &[DVec3; 4]) -> [f64; 12] {
    let mut out = [0.0; 12];
    for (k, v) in g.iter().enumerate() {
        out[3 * k] = v.x;
        out[3 * k + 1] = v.y;
        out[3 * k + 2] = v.z;
    }
    out
}

/// Dihedral angle \[rad\] and its gradient d theta / d x \[rad/m\] (12 entries, module order).
///
/// This is the row of the crease Jacobian J = d theta / d q (paper eq. 5) for one crease edge.
pub fn angle_gradient(x: &[DVec3; 4]) -> Result<(f64, [f64; 12]), ShellError> {
    let f = frame(x)?;
    let p = grad_parts(&f, x);
    let g = flatten(&gradient_of(&p));
    let t = angle_of(&f);
    if !t.is_finite() || !g.iter().all(|v| v.is_finite()) {
        return Err(ShellError::NonFinite { what: "gradient" });
    }
    Ok((t, g))
}

/// Cross-product matrix `\[a\]x` with `\[a\]x v = a x v`.
#[inline]
fn cross_matrix(a: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, a.z, -a.y),
        DVec3::new(-a.z, 0.0, a.x),
        DVec3::new(a.y, -a.x, 0.0),
    )
}

/// Outer product `a b^T`.
#[inline]
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Angle \[rad\], gradient \[rad/m\] and Hessian \[rad/m^2\] of a hinge, in the module's order.
pub type AngleDerivatives = (f64, [f64; 12], [[f64; 12]; 12]);

/// Dihedral angle \[rad\], gradient \[rad/m\] and Hessian \[rad/m^2\] (12 x 12, module order).
pub fn angle_gradient_hessian(x: &[DVec3; 4]) -> Result<AngleDerivatives, ShellError> {
    let f = frame(x)?;
    let p = grad_parts(&f, x);
    let g = flatten(&gradient_of(&p));
    let t = angle_of(&f);
    let mut h = [[0.0; 12]; 12];
    hessian_of(&f, &p, x, &mut h);
    if !t.is_finite() || !g.iter().all(|v| v.is_finite()) {
        return Err(ShellError::NonFinite { what: "gradient" });
    }
    if !h.iter().flatten().all(|v| v.is_finite()) {
        return Err(ShellError::NonFinite { what: "hessian" });
    }
    Ok((t, g, h))
}

fn hessian_of(f: &Frame, p: &GradParts, x: &[DVec3; 4], h: &mut [[f64; 12]; 12]) {
    hessian_blocks(f, p, x, |i, j, b| {
        for c in 0..3 {
            let col = b.col(c);
            let col = [col.x, col.y, col.z];
            for r in 0..3 {
                h[3 * i + r][3 * j + c] = col[r];
                h[3 * j + c][3 * i + r] = col[r];
            }
        }
    });
}

/// Adds `w Hess(theta)` of the hinge `x` to a stencil's Hessian `h`, hinge point `k` (module
/// order) being stencil point `points[k]` (entries `3 points[k]..3 points[k] + 3`): the
/// element kernels' weighted sum of their edges' angle Hessians, written straight into their
/// own matrix (no 12 x 12 copy per edge, no scatter pass). Fails like [`angle`] on a
/// collapsed hinge; the caller checks its sum for finite values.
pub(super) fn add_scaled_hessian<const N: usize>(
    x: &[DVec3; 4],
    w: f64,
    points: [usize; 4],
    h: &mut [[f64; N]; N],
) -> Result<(), ShellError> {
    let f = frame(x)?;
    let p = grad_parts(&f, x);
    hessian_blocks(&f, &p, x, |i, j, b| {
        let b = w * b;
        let (pi, pj) = (3 * points[i], 3 * points[j]);
        for c in 0..3 {
            let col = b.col(c);
            let col = [col.x, col.y, col.z];
            for r in 0..3 {
                h[pi + r][pj + c] += col[r];
                if i != j {
                    h[pj + c][pi + r] += col[r];
                }
            }
        }
    });
    Ok(())
}

/// The angle Hessian's 3 x 3 blocks on and above the diagonal, `visit(i, j, block)` for
/// points `j >= i` (module order; a diagonal block symmetrized, one below the diagonal is the
/// transpose of its mirror).
#[inline(always)]
fn hessian_blocks(
    f: &Frame,
    p: &GradParts,
    x: &[DVec3; 4],
    mut visit: impl FnMut(usize, usize, DMat3),
) {
    let inv_l2 = 1.0 / f.len2;
    let ehat = f.e / f.len;
    // d a_A / d x_j and d a_B / d x_j.
    let da = |opp: DVec3, a: f64| -> [DVec3; 4] {
        let r = opp - x[0];
        let d1 = (r - 2.0 * a * f.e) * inv_l2;
        let dopp = f.e * inv_l2;
        [-(d1 + dopp), d1, dopp, DVec3::ZERO]
    };
    let daa = da(x[2], p.aa);
    let mut dab = da(x[3], p.ab);
    // For B the opposite vertex is x3, not x2.
    dab.swap(2, 3);

    // d m / d x_k for a triangle with normal n and opposite edges E_k.
    let dm = |n: DVec3, n2: f64, edges: [DVec3; 4], present: [bool; 4]| -> [DMat3; 4] {
        let nh = n / n2.sqrt();
        let proj = DMat3::IDENTITY - 2.0 * outer(nh, nh);
        let s = f.len / n2;
        let dlen = outer(n / n2, ehat);
        let mut out = [DMat3::ZERO; 4];
        for k in 0..4 {
            if present[k] {
                out[k] = s * (proj * cross_matrix(edges[k]));
            }
        }
        out[0] -= dlen;
        out[1] += dlen;
        out
    };
    let dma = dm(
        f.na,
        f.na2,
        [x[2] - x[1], x[0] - x[2], x[1] - x[0], DVec3::ZERO],
        [true, true, true, false],
    );
    let dmb = dm(
        f.nb,
        f.nb2,
        [x[1] - x[3], x[3] - x[0], DVec3::ZERO, x[0] - x[1]],
        [true, true, false, true],
    );
    let wa = [p.aa - 1.0, -p.aa, 1.0, 0.0];
    let wb = [p.ab - 1.0, -p.ab, 0.0, 1.0];
    // d w_i / d x_j = s_i d a / d x_j with s = (1, -1, 0, 0).
    let sw = [1.0, -1.0, 0.0, 0.0];

    for i in 0..4 {
        for j in i..4 {
            let mut b = wa[i] * dma[j] + wb[i] * dmb[j];
            if sw[i] != 0.0 {
                b += sw[i] * (outer(p.ma, daa[j]) + outer(p.mb, dab[j]));
            }
            if i == j {
                b = 0.5 * (b + b.transpose());
            }
            visit(i, j, b);
        }
    }
}

/// The dihedral angle as a 12-DOF "kernel": `energy` is theta \[rad\], with gradient and Hessian
/// as requested. Used to run the angle through the shared finite-difference checker.
pub fn evaluate(x: &[DVec3; 4], order: Order) -> Result<LocalEval<12>, ShellError> {
    let mut out = LocalEval::zero();
    match order {
        Order::Energy => out.energy = angle(x)?,
        Order::Gradient => (out.energy, out.gradient) = angle_gradient(x)?,
        Order::Hessian => (out.energy, out.gradient, out.hessian) = angle_gradient_hessian(x)?,
    }
    check_finite(&out, order)?;
    Ok(out)
}

/// Wraps an angle difference into (-pi, pi] (used for `theta - theta0` near the branch cut).
#[inline]
pub fn wrap_angle(d: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if d > PI {
        d - TAU * ((d - PI) / TAU).ceil()
    } else if d <= -PI {
        d + TAU * ((PI - d) / TAU).floor()
    } else {
        d
    }
}
