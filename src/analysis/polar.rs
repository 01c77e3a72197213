//! Directional (polar) profiles of a plate stiffness (paper Sec. 5.3, eqs. 22-29).
//!
//! For a direction `alpha` (counter-clockwise from the pattern's x axis) and a unit
//! prescribed magnitude, the energetically optimal state is (eq. 25)
//! `s*(alpha) = K^-1 c / (c^T K^-1 c)`, and the directional stiffness is (eq. 27)
//! `k*(alpha) = 1 / (c^T K^-1 c)`, with
//!
//! - membrane: `c_mem = (cos^2, sin^2, cos sin, 0, 0, 0)` (eq. 23),
//! - bending: `c_bend = (0, 0, 0, cos^2, sin^2, cos sin)` (eq. 24).
//!
//! These vectors are the normal strain (normal curvature) in direction `alpha` only with the
//! engineering shear `gamma_xy = 2 eps_xy` and engineering twist `k_xy = -2 w_xy` of
//! DESIGN §2, which is the convention of [`PlateStiffness`].
//!
//! Because the other five components of `s*` are free, `k*` is the stiffness under uniaxial
//! *stress* (all other generalized stresses vanish), including the relief that
//! stretch-bend coupling allows: for a flat isotropic sheet `k*_mem = E h` and
//! `k*_bend = E h^3 / 12`, not the plate moduli `E h / (1 - nu^2)`.
//!
//! Every profile is pi-periodic in `alpha` (`c(alpha + pi) = c(alpha)`); the grid still spans
//! `[0, 360)` degrees so that it plots as a closed curve.

use serde::{Deserialize, Serialize};

use super::AnalysisError;
use super::linalg::{self, M6, dot6, mul6v};
use crate::stiffness::PlateStiffness;

/// Membrane constraint vector `c_mem(alpha)` of paper eq. 23 (`alpha` in radians).
pub fn membrane_direction(alpha: f64) -> [f64; 6] {
    let (s, c) = alpha.sin_cos();
    [c * c, s * s, c * s, 0.0, 0.0, 0.0]
}

/// Bending constraint vector `c_bend(alpha)` of paper eq. 24 (`alpha` in radians).
pub fn bending_direction(alpha: f64) -> [f64; 6] {
    let (s, c) = alpha.sin_cos();
    [0.0, 0.0, 0.0, c * c, s * s, c * s]
}

/// Directional response in one direction (see [`Compliance::response`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DirectionalResponse {
    /// Directional membrane stiffness `k*_mem` \[N/m\] (eq. 27 with eq. 23).
    pub k_mem: f64,
    /// Directional bending stiffness `k*_bend` \[N m\] (eq. 27 with eq. 24).
    pub k_bend: f64,
    /// Membrane Poisson ratio `-eps(alpha + pi/2) / eps(alpha)` \[-\] (eq. 28).
    pub nu_mem: f64,
    /// Bending Poisson ratio `-kappa(alpha + pi/2) / kappa(alpha)` \[-\] (eq. 28).
    pub nu_bend: f64,
    /// Stretch-bend coupling `eta` \[1/m\] (eq. 29): curvature magnitude induced by the optimal
    /// unit stretch.
    pub eta: f64,
    /// The optimal membrane state `s*_mem` for a unit stretch (eq. 25).
    pub s_mem: [f64; 6],
    /// The optimal bending state `s*_bend` for a unit normal curvature \[1/m\] (eq. 25).
    pub s_bend: [f64; 6],
}

/// The compliance `K^-1` of a plate stiffness, checked to be positive definite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compliance {
    inv: M6,
}

impl Compliance {
    /// Inverts `K` after checking it is finite, symmetric positive definite and not singular.
    ///
    /// `singular_tolerance` is a relative pivot tolerance on the diagonally scaled matrix (the
    /// matrix with unit diagonal; see [`super::AnalysisSettings::singular_tolerance`]).
    /// A mechanism (a zero-energy macro strain) makes `K` singular, and then `k*` would be zero
    /// or undefined in some directions: this returns [`AnalysisError::SingularStiffness`]
    /// instead of NaN.
    pub fn new(k: &PlateStiffness, singular_tolerance: f64) -> Result<Self, AnalysisError> {
        match linalg::spd_inverse6(&k.k, singular_tolerance) {
            Ok(inv) => Ok(Self { inv }),
            Err(linalg::InverseFailure::NonFinite) => Err(AnalysisError::NonFiniteStiffness),
            Err(linalg::InverseFailure::NonPositiveDiagonal(index, value)) => {
                if value == 0.0 {
                    Err(AnalysisError::SingularStiffness {
                        index,
                        pivot: 0.0,
                        tolerance: singular_tolerance,
                    })
                } else {
                    Err(AnalysisError::NotPositiveDefinite { index, value })
                }
            }
            Err(linalg::InverseFailure::SmallPivot(index, pivot)) => {
                if pivot < -singular_tolerance {
                    Err(AnalysisError::NotPositiveDefinite {
                        index,
                        value: pivot,
                    })
                } else {
                    Err(AnalysisError::SingularStiffness {
                        index,
                        pivot,
                        tolerance: singular_tolerance,
                    })
                }
            }
        }
    }

    /// The 6x6 compliance `K^-1` (row major).
    pub fn matrix(&self) -> &[[f64; 6]; 6] {
        &self.inv
    }

    /// Optimal state `s* = K^-1 c / (c^T K^-1 c)` for a unit constraint and `k* = 1/(c^T K^-1 c)`.
    fn optimal(&self, c: &[f64; 6]) -> ([f64; 6], f64) {
        let w = mul6v(&self.inv, c);
        let q = dot6(c, &w);
        (w.map(|v| v / q), 1.0 / q)
    }

    /// Directional stiffnesses, Poisson ratios and coupling in direction `alpha` \[rad\].
    ///
    /// - Poisson ratios (eq. 28): the transverse strain of `s*` is its normal strain in the
    ///   perpendicular direction, `eps(alpha + pi/2) = c_mem(alpha + pi/2)^T s*_mem`, and
    ///   `eps(alpha) = 1` by construction; likewise for curvature.
    /// - Coupling (eq. 29): `eta = sqrt(k_xx^2 + k_yy^2 + 2 k_t^2)` of the curvature part of
    ///   `s*_mem` (unit stretch), where `k_t = k_xy / 2` is the *tensor* twist component.
    ///   That is the Frobenius norm of the curvature tensor `[\[k_xx, k_t\], \[k_t, k_yy\]]`,
    ///   which is what the paper calls "the magnitude of the curvature tensor" (Fig. 7) and is
    ///   invariant under rotations of the frame. Read with the engineering twist `k_xy` of
    ///   eq. 15 literally, eq. 29 would weigh twist four times too much and would not be
    ///   rotation invariant, so we take `k_xy` in eq. 29 as the tensor component:
    ///   `eta = sqrt(k_xx^2 + k_yy^2 + k_xy^2 / 2)` with engineering `k_xy`.
    pub fn response(&self, alpha: f64) -> DirectionalResponse {
        let perp = alpha + std::f64::consts::FRAC_PI_2;
        let (s_mem, k_mem) = self.optimal(&membrane_direction(alpha));
        let (s_bend, k_bend) = self.optimal(&bending_direction(alpha));
        let nu_mem = -dot6(&membrane_direction(perp), &s_mem);
        let nu_bend = -dot6(&bending_direction(perp), &s_bend);
        let kt = 0.5 * s_mem[5];
        let eta = (s_mem[3] * s_mem[3] + s_mem[4] * s_mem[4] + 2.0 * kt * kt).sqrt();
        DirectionalResponse {
            k_mem,
            k_bend,
            nu_mem,
            nu_bend,
            eta,
            s_mem,
            s_bend,
        }
    }
}

/// Polar profiles on an angle grid; field names are the JSON keys.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Profiles {
    /// Directions alpha \[deg\], counter-clockwise from the x axis, in `[0, 360)`.
    pub alpha_deg: Vec<f64>,
    /// Directional membrane stiffness k*_mem \[N/m\].
    pub k_mem: Vec<f64>,
    /// Directional bending stiffness k*_bend \[N m\].
    pub k_bend: Vec<f64>,
    /// Membrane Poisson ratio nu_mem \[-\].
    pub nu_mem: Vec<f64>,
    /// Bending Poisson ratio nu_bend \[-\].
    pub nu_bend: Vec<f64>,
    /// Stretch-bend coupling eta \[1/m\] (curvature per unit stretch).
    pub eta: Vec<f64>,
}

impl Profiles {
    /// Number of directions.
    pub fn len(&self) -> usize {
        self.alpha_deg.len()
    }

    /// True when there are no directions.
    pub fn is_empty(&self) -> bool {
        self.alpha_deg.is_empty()
    }
}

/// Number of grid points for a step of `step_deg` degrees over `[0, 360)`, or an error for a
/// step that is not positive and finite or gives fewer than 4 / more than 3.6 million points.
pub fn grid_size(step_deg: f64) -> Result<usize, AnalysisError> {
    if !(step_deg.is_finite() && step_deg > 0.0) {
        return Err(AnalysisError::BadAngleStep(step_deg));
    }
    let n = (360.0 / step_deg).round();
    if !(4.0..=3.6e6).contains(&n) {
        return Err(AnalysisError::BadAngleStep(step_deg));
    }
    Ok(n as usize)
}

/// Profiles of `K` on the grid `alpha_i = i * 360 / n` degrees, `n = round(360 / step_deg)`
/// (so the grid closes exactly; the default 1 degree gives 360 directions).
pub fn profiles(
    k: &PlateStiffness,
    step_deg: f64,
    singular_tolerance: f64,
) -> Result<Profiles, AnalysisError> {
    let compliance = Compliance::new(k, singular_tolerance)?;
    profiles_of(&compliance, step_deg)
}

/// Profiles of an already inverted stiffness (see [`profiles`]).
pub fn profiles_of(compliance: &Compliance, step_deg: f64) -> Result<Profiles, AnalysisError> {
    let n = grid_size(step_deg)?;
    let mut p = Profiles::default();
    for i in 0..n {
        let alpha_deg = i as f64 * 360.0 / n as f64;
        let r = compliance.response(alpha_deg.to_radians());
        p.alpha_deg.push(alpha_deg);
        p.k_mem.push(r.k_mem);
        p.k_bend.push(r.k_bend);
        p.nu_mem.push(r.nu_mem);
        p.nu_bend.push(r.nu_bend);
        p.eta.push(r.eta);
    }
    Ok(p)
}
