//! The homogenized plate element (DESIGN §8, paper Sec. 6.4): one triangle of a flat coarse mesh
//! whose energy is the homogenized density `(1/2) s^T K s`.
//!
//! # Formula
//!
//! The plate's rest triangle lies flat in the reference (x, y) frame of K (the folded cell's
//! plane, its mid-surface at K's reference plane). Rest data as in [`crate::shell::membrane`]
//! and [`crate::shell::midedge`]: `F = sum_k x_k b_k^T` (3x2, `b_k` the rows of `Dm^-1`), rest
//! area `A`, unit outward rest edge normals `n_i` and lengths `l_i`. With `tau_i` the tilt of
//! edge `i`'s mid-edge normal (Grinspun et al. 2006, as in [`crate::shell::midedge`]):
//!
//! ```text
//! G       = (F^T F - I) / 2                                  Green strain, reference frame [-]
//! Lambda  = sum_i tau_i (l_i / A) n_i n_i^T                  shape operator, pulled back [1/m]
//! tau_i   = theta_i / 2 + s_i phi_i   (interior edge: one normal for both sides, s_i = +-1)
//! tau_i   = phi_i                     (free boundary edge: the edge's own normal, free)
//! s       = (G_xx, G_yy, 2 G_xy, -Lambda_xx, -Lambda_yy, -2 Lambda_xy)   (DESIGN §2, eq. 15)
//! W       = (A / 2) s^T K s                                  [J]
//! ```
//!
//! `theta_i` is the signed dihedral angle of [`crate::shell::dihedral`] (valley > 0, the sheet
//! curving toward +z, so `Lambda ~ +grad grad w` and the Kirchhoff curvature is `-Lambda`).
//! Both `G` and `Lambda` are measured against the flat reference frame, not the current
//! tangent plane, so an anisotropic K keeps its axes while the plate rotates and bends far; `B`
//! couples the two. K is per unit projected area (A \[N/m\], B \[N\], D \[N m\]). With `J` the
//! 6 x 21 Jacobian of `s`:
//!
//! ```text
//! dW/dq   = A J^T K s
//! d2W/dq2 = A J^T K J + A sum_r (K s)_r d2 s_r/dq2
//! d2 G_ab / dx_k dx_l = (b_k[a] b_l[b] + b_k[b] b_l[a]) / 2 I_3
//! d2 kappa_r / dx2    = sum_i m_i[r] (a_i / 2) d2 theta_i / dx2,   m_i = -(l_i/A)(n_x^2, n_y^2, 2 n_x n_y)
//! ```
//!
//! For K of a flat isotropic sheet (A = h Q, B = 0, D = h^3/12 Q) this is the StVK membrane of
//! [`crate::shell::membrane`] (exactly: `W = A h (mu tr G^2 + lambda/2 tr(G)^2)`) plus the
//! mid-edge bending energy of [`crate::shell::midedge`] (to second order in the tilts).
//!
//! # Local DOF order
//!
//! 21 DOFs, as [`crate::shell::midedge`]: corners 0, 1, 2 of the triangle, then the flap vertex
//! opposite edge 0, 1, 2 (point `k` at `3k..3k+3`; a free edge's flap is never read), then
//! `phi_0, phi_1, phi_2` (entries 18, 19, 20).

// Index loops mirror the indices of the formulas in the docs.
#![allow(clippy::needless_range_loop)]

use glam::{DVec2, DVec3};

use crate::shell::dihedral;
use crate::shell::{LocalEval, Order, ShellError};

/// How an edge of a plate triangle enters its shape operator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlateSide {
    /// An interior edge: `tau = theta/2 + sign phi`, `sign` +1 on the edge's first side and -1
    /// on its second.
    Interior {
        /// +1 or -1.
        sign: f64,
    },
    /// A free boundary edge: `tau = phi`.
    Free,
}

/// Rest data of one plate triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlateRest {
    /// `b_k`, `F = sum_k x_k b_k^T` \[1/m\].
    weights: [DVec2; 3],
    /// Rest area A \[m^2\].
    area: f64,
    /// Kirchhoff curvature (xx, yy, engineering xy) per unit tilt of edge i \[1/m\].
    m: [[f64; 3]; 3],
    /// Interior edges (read the dihedral angle).
    interior: [bool; 3],
    /// `s_i` (+1 on free edges).
    sign: [f64; 3],
}

impl PlateRest {
    /// Rest data from the triangle's reference corners (2D, counter-clockwise, K's frame) \[m\]
    /// and how each edge enters.
    ///
    /// Fails with [`ShellError::DegenerateRest`] for a degenerate or clockwise triangle.
    pub fn new(rest: [DVec2; 3], sides: [PlateSide; 3]) -> Result<Self, ShellError> {
        let d1 = rest[1] - rest[0];
        let d2 = rest[2] - rest[0];
        let det = d1.perp_dot(d2);
        let lmax2 = d1
            .length_squared()
            .max(d2.length_squared())
            .max((rest[2] - rest[1]).length_squared());
        if !(det.is_finite() && det > 16.0 * f64::EPSILON * lmax2) {
            return Err(ShellError::DegenerateRest { area: 0.5 * det });
        }
        let area = 0.5 * det;
        let b1 = DVec2::new(d2.y, -d2.x) / det;
        let b2 = DVec2::new(-d1.y, d1.x) / det;
        let mut m = [[0.0; 3]; 3];
        let mut interior = [false; 3];
        let mut sign = [1.0; 3];
        for i in 0..3 {
            let t = rest[(i + 2) % 3] - rest[(i + 1) % 3];
            let l = t.length();
            let n = DVec2::new(t.y, -t.x) / l;
            let s = -l / area;
            m[i] = [s * n.x * n.x, s * n.y * n.y, 2.0 * s * n.x * n.y];
            if let PlateSide::Interior { sign: si } = sides[i] {
                interior[i] = true;
                sign[i] = si;
            }
        }
        Ok(Self {
            weights: [-(b1 + b2), b1, b2],
            area,
            m,
            interior,
            sign,
        })
    }

    /// Rest area A \[m^2\].
    pub fn area(&self) -> f64 {
        self.area
    }

    fn deformation_gradient(&self, x: &[DVec3; 6]) -> [DVec3; 2] {
        let w = &self.weights;
        let (d1, d2) = (x[1] - x[0], x[2] - x[0]);
        [d1 * w[1].x + d2 * w[2].x, d1 * w[1].y + d2 * w[2].y]
    }
}

/// Points of edge `i`'s hinge in dihedral order: (corner i+1, corner i+2, corner i, flap i).
const fn hinge_points(i: usize) -> [usize; 4] {
    [(i + 1) % 3, (i + 2) % 3, i, 3 + i]
}

fn hinge_of(x: &[DVec3; 6], i: usize) -> [DVec3; 4] {
    hinge_points(i).map(|k| x[k])
}

/// The generalized strains `s = (G_xx, G_yy, 2 G_xy, k_xx, k_yy, k_xy)` of a plate triangle
/// (module docs) at points `x` \[m\] and tilts `phi` \[rad\].
///
/// Fails with [`ShellError::DegenerateHinge`] when an interior hinge is collapsed.
pub fn strains(rest: &PlateRest, x: &[DVec3; 6], phi: &[f64; 3]) -> Result<[f64; 6], ShellError> {
    let [f0, f1] = rest.deformation_gradient(x);
    let mut s = [
        0.5 * (f0.length_squared() - 1.0),
        0.5 * (f1.length_squared() - 1.0),
        f0.dot(f1),
        0.0,
        0.0,
        0.0,
    ];
    for i in 0..3 {
        let theta = if rest.interior[i] {
            dihedral::angle(&hinge_of(x, i))?
        } else {
            0.0
        };
        let tau = 0.5 * theta + rest.sign[i] * phi[i];
        for r in 0..3 {
            s[3 + r] += tau * rest.m[i][r];
        }
    }
    Ok(s)
}

/// Energy \[J\] and, per `order`, gradient and Hessian of one plate triangle (formula and
/// 21-DOF order in the module docs) with the stiffness `k` (K, 6x6, per unit area).
///
/// Fails with [`ShellError::DegenerateHinge`] on a collapsed interior hinge and with
/// [`ShellError::NonFinite`] on non-finite output.
pub fn evaluate(
    rest: &PlateRest,
    k: &[[f64; 6]; 6],
    x: &[DVec3; 6],
    phi: &[f64; 3],
    order: Order,
) -> Result<LocalEval<21>, ShellError> {
    let mut out = LocalEval::<21>::zero();
    let a = rest.area;
    if order == Order::Energy {
        let s = strains(rest, x, phi)?;
        out.energy = 0.5 * a * quad(k, &s);
        return finite(out, order);
    }
    let [f0, f1] = rest.deformation_gradient(x);
    let mut s = [
        0.5 * (f0.length_squared() - 1.0),
        0.5 * (f1.length_squared() - 1.0),
        f0.dot(f1),
        0.0,
        0.0,
        0.0,
    ];
    // J: 6 x 21.
    let mut j = [[0.0f64; 21]; 6];
    let w = &rest.weights;
    for c in 0..3 {
        for ax in 0..3 {
            j[0][3 * c + ax] = w[c].x * f0[ax];
            j[1][3 * c + ax] = w[c].y * f1[ax];
            j[2][3 * c + ax] = w[c].x * f1[ax] + w[c].y * f0[ax];
        }
    }
    let mut hesss = [[[0.0f64; 12]; 12]; 3];
    for i in 0..3 {
        let mut theta = 0.0;
        if rest.interior[i] {
            let hx = hinge_of(x, i);
            let g = if order == Order::Hessian {
                let (t, g, h) = dihedral::angle_gradient_hessian(&hx)?;
                hesss[i] = h;
                theta = t;
                g
            } else {
                let (t, g) = dihedral::angle_gradient(&hx)?;
                theta = t;
                g
            };
            for (p, &pt) in hinge_points(i).iter().enumerate() {
                for ax in 0..3 {
                    for r in 0..3 {
                        j[3 + r][3 * pt + ax] += 0.5 * rest.m[i][r] * g[3 * p + ax];
                    }
                }
            }
        }
        let tau = 0.5 * theta + rest.sign[i] * phi[i];
        for r in 0..3 {
            s[3 + r] += tau * rest.m[i][r];
            j[3 + r][18 + i] = rest.sign[i] * rest.m[i][r];
        }
    }
    let ks: [f64; 6] = std::array::from_fn(|r| (0..6).map(|c| k[r][c] * s[c]).sum());
    out.energy = 0.5 * a * (0..6).map(|r| s[r] * ks[r]).sum::<f64>();
    for l in 0..21 {
        out.gradient[l] = a * (0..6).map(|r| j[r][l] * ks[r]).sum::<f64>();
    }
    if order == Order::Hessian {
        // A J^T K J.
        let mut kj = [[0.0f64; 21]; 6];
        for r in 0..6 {
            for c in 0..6 {
                if k[r][c] != 0.0 {
                    for l in 0..21 {
                        kj[r][l] += k[r][c] * j[c][l];
                    }
                }
            }
        }
        for l1 in 0..21 {
            for l2 in 0..21 {
                out.hessian[l1][l2] = a * (0..6).map(|r| j[r][l1] * kj[r][l2]).sum::<f64>();
            }
        }
        // A sum_r (K s)_r Hess(s_r): the membrane part on the three corners...
        for c1 in 0..3 {
            for c2 in 0..3 {
                let v = a
                    * (ks[0] * w[c1].x * w[c2].x
                        + ks[1] * w[c1].y * w[c2].y
                        + ks[2] * (w[c1].x * w[c2].y + w[c1].y * w[c2].x));
                for ax in 0..3 {
                    out.hessian[3 * c1 + ax][3 * c2 + ax] += v;
                }
            }
        }
        // ...and the curvature part through the dihedral Hessians.
        for i in 0..3 {
            if !rest.interior[i] {
                continue;
            }
            let wi = a * 0.5 * (0..3).map(|r| ks[3 + r] * rest.m[i][r]).sum::<f64>();
            if wi == 0.0 {
                continue;
            }
            let pts = hinge_points(i);
            for (p, &pa) in pts.iter().enumerate() {
                for (q, &pb) in pts.iter().enumerate() {
                    for r in 0..3 {
                        for c in 0..3 {
                            out.hessian[3 * pa + r][3 * pb + c] +=
                                wi * hesss[i][3 * p + r][3 * q + c];
                        }
                    }
                }
            }
        }
    }
    finite(out, order)
}

fn quad(k: &[[f64; 6]; 6], s: &[f64; 6]) -> f64 {
    (0..6)
        .map(|r| s[r] * (0..6).map(|c| k[r][c] * s[c]).sum::<f64>())
        .sum()
}

fn finite(out: LocalEval<21>, order: Order) -> Result<LocalEval<21>, ShellError> {
    if !out.energy.is_finite() {
        return Err(ShellError::NonFinite { what: "energy" });
    }
    if order >= Order::Gradient && !out.gradient.iter().all(|g| g.is_finite()) {
        return Err(ShellError::NonFinite { what: "gradient" });
    }
    if order >= Order::Hessian && !out.hessian.iter().flatten().all(|h| h.is_finite()) {
        return Err(ShellError::NonFinite { what: "hessian" });
    }
    Ok(out)
}
