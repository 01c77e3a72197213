//! Isotropic linear-elastic sheet material (SI units).

use serde::{Deserialize, Serialize};

/// An isotropic sheet: Young's modulus `E` \[Pa\], Poisson ratio `nu` \[-\], thickness `h` \[m\].
///
/// Defaults model the paper's prototypes (polymer paper, DESIGN §2): E = 3 GPa, nu = 0.3,
/// h = 0.15 mm.
///
/// The crease hinge (DESIGN §4 item 3) is given by at most one of `crease_stiffness` (kappa)
/// or `crease_length_scale` (L* = D / kappa); with neither, L* = [`DEFAULT_CREASE_LENGTH_SCALE`]
/// (see [`Material::crease_hinge_stiffness`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E \[Pa\].
    pub youngs_modulus: f64,
    /// Poisson ratio nu \[-\], in (-1, 0.5).
    pub poisson_ratio: f64,
    /// Sheet thickness h \[m\].
    pub thickness: f64,
    /// Crease rotational stiffness per unit length kappa \[N m / (m rad)\] after the plastic
    /// reset (DESIGN §4 item 3); exclusive with `crease_length_scale`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crease_stiffness: Option<f64>,
    /// Crease length scale L* = D / kappa \[m\] (Lechenault, Thiria & Adda-Bedia, PRL 2014);
    /// exclusive with `crease_stiffness`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crease_length_scale: Option<f64>,
}

/// Default crease length scale L* = D / kappa \[m\]: 8.6 mm, measured on scored 0.13 mm Mylar
/// by Li, Jamalimehr, Legrand & Pasini (JMPS 2026): 1.98 N mm/rad over a 20 mm crease, i.e.
/// kappa = 0.099 N m/(m rad). The default is a length, not a kappa, so that the crease scales
/// with the sheet's bending modulus D: a stiffer or thicker sheet gets a proportionally
/// stiffer crease, and the ratio of crease to facet compliance (L* against the facet size)
/// stays that of the measured sheet. For the default material (D = 9.27e-4 N m) it gives
/// kappa = 0.108 N m/(m rad).
pub const DEFAULT_CREASE_LENGTH_SCALE: f64 = 8.6e-3;

impl Default for Material {
    fn default() -> Self {
        Self {
            youngs_modulus: 3.0e9,
            poisson_ratio: 0.3,
            thickness: 1.5e-4,
            crease_stiffness: None,
            crease_length_scale: None,
        }
    }
}

impl Material {
    /// Shear modulus mu = E / (2 (1 + nu)) \[Pa\].
    pub fn mu(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Plane-stress Lamé parameter lambda = E nu / (1 - nu^2) \[Pa\].
    pub fn lambda_plane_stress(&self) -> f64 {
        let nu = self.poisson_ratio;
        self.youngs_modulus * nu / (1.0 - nu * nu)
    }

    /// Plate bending modulus D = E h^3 / (12 (1 - nu^2)) \[N m\].
    pub fn bending_modulus(&self) -> f64 {
        let nu = self.poisson_ratio;
        self.youngs_modulus * self.thickness.powi(3) / (12.0 * (1.0 - nu * nu))
    }

    /// Plane-stress stiffness Q = E/(1-nu^2) [\[1,nu,0\],\[nu,1,0\],\[0,0,(1-nu)/2\]] \[Pa\], engineering shear.
    pub fn plane_stress_matrix(&self) -> [[f64; 3]; 3] {
        let nu = self.poisson_ratio;
        let c = self.youngs_modulus / (1.0 - nu * nu);
        [
            [c, c * nu, 0.0],
            [c * nu, c, 0.0],
            [0.0, 0.0, c * (1.0 - nu) / 2.0],
        ]
    }

    /// Crease hinge stiffness per unit length kappa \[N m / (m rad)\]: `crease_stiffness`,
    /// or D / `crease_length_scale`, or D / [`DEFAULT_CREASE_LENGTH_SCALE`].
    pub fn crease_hinge_stiffness(&self) -> f64 {
        match (self.crease_stiffness, self.crease_length_scale) {
            (Some(k), _) => k,
            (None, Some(l)) => self.bending_modulus() / l,
            (None, None) => self.bending_modulus() / DEFAULT_CREASE_LENGTH_SCALE,
        }
    }

    /// Range of Young's modulus a real sheet can have \[Pa\]: from soft gels to graphene,
    /// with a decade to spare. Outside it the energy scales over- or underflow.
    pub const YOUNGS_MODULUS_RANGE: (f64, f64) = (1e2, 1e13);
    /// Range of the Poisson ratio: inside (-1, 0.5), kept away from the ends where
    /// 1 / (1 + nu) and the plane-stress moduli blow up.
    pub const POISSON_RATIO_RANGE: (f64, f64) = (-0.99, 0.499);
    /// Range of the thickness \[m\] (absolute; validation of a pattern also bounds it
    /// relative to the cell).
    pub const THICKNESS_RANGE: (f64, f64) = (1e-9, 10.0);

    /// Checks that every field is finite and within the ranges above; returns a description
    /// of the first problem, with the bound.
    pub fn validate(&self) -> Result<(), String> {
        let Material {
            youngs_modulus: e,
            poisson_ratio: nu,
            thickness: h,
            crease_stiffness,
            crease_length_scale,
        } = *self;
        match (crease_stiffness, crease_length_scale) {
            (Some(_), Some(_)) => {
                return Err(
                    "give crease_stiffness or crease_length_scale, not both (L* = D / kappa)"
                        .into(),
                );
            }
            (Some(k), None) if !(k.is_finite() && k > 0.0) => {
                return Err(format!(
                    "crease_stiffness must be a positive number of N m/(m rad), got {k}"
                ));
            }
            (None, Some(l)) if !(l.is_finite() && l > 0.0) => {
                return Err(format!(
                    "crease_length_scale must be a positive number of metres, got {l}"
                ));
            }
            _ => {}
        }
        let within = |x: f64, (lo, hi): (f64, f64)| x.is_finite() && x >= lo && x <= hi;
        if !within(e, Self::YOUNGS_MODULUS_RANGE) {
            let (lo, hi) = Self::YOUNGS_MODULUS_RANGE;
            return Err(format!(
                "youngs_modulus must lie in [{lo:e}, {hi:e}] Pa, got {e:e}"
            ));
        }
        if !within(nu, Self::POISSON_RATIO_RANGE) {
            let (lo, hi) = Self::POISSON_RATIO_RANGE;
            return Err(format!("poisson_ratio must lie in [{lo}, {hi}], got {nu}"));
        }
        if !within(h, Self::THICKNESS_RANGE) {
            let (lo, hi) = Self::THICKNESS_RANGE;
            return Err(format!(
                "thickness must lie in [{lo:e}, {hi:e}] m, got {h:e}"
            ));
        }
        Ok(())
    }
}
