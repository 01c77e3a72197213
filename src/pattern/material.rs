//! Isotropic linear-elastic sheet material (SI units).

use serde::{Deserialize, Serialize};

/// An isotropic sheet: Young's modulus `E` \[Pa\], Poisson ratio `nu` \[-\], thickness `h` \[m\].
///
/// Defaults model the paper's prototypes (polymer paper, DESIGN §2): E = 3 GPa, nu = 0.3,
/// h = 0.15 mm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E \[Pa\].
    pub youngs_modulus: f64,
    /// Poisson ratio nu \[-\], in (-1, 0.5).
    pub poisson_ratio: f64,
    /// Sheet thickness h \[m\].
    pub thickness: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            youngs_modulus: 3.0e9,
            poisson_ratio: 0.3,
            thickness: 1.5e-4,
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
        } = *self;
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
