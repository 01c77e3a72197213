//! Material symmetry class of a 3x3 plate stiffness block (paper Sec. 6.1) and the size of the
//! stretch-bend coupling B.
//!
//! A block (A or D) is a symmetric 3x3 matrix in Voigt notation with engineering shear
//! (engineering twist for D). A frame rotated counter-clockwise by `theta` sees
//! `C' = T_sigma(theta) C T_sigma(theta)^T` (strains transform with `T_sigma^-T` when shear is
//! engineering, so the transformation is a congruence). All distances are measured in Mandel
//! form `M = S C S`, `S = diag(1, 1, sqrt 2)`, where rotations are orthogonal and the
//! Frobenius norm `|C|_M := |M|_F` does not depend on the frame.
//!
//! The four plane classes and their deviation measures (relative to `|C|_M`):
//!
//! - **isotropic** (eq. 30): distance from `M` to the span of the two isotropic projectors
//!   (`J = (1,1,0)(1,1,0)^T / 2` and `I - J`); no search needed.
//! - **tetragonal** (eq. 31): `min_theta` of the distance from `M(theta)` to matrices of the
//!   form `[\[a, b, 0\], \[b, a, 0\], \[0, 0, c\]]`, i.e.
//!   `sqrt((M11 - M22)^2 / 2 + 2 M13^2 + 2 M23^2)`.
//! - **orthotropic** (eq. 32): `min_theta sqrt(2 M13^2 + 2 M23^2)`.
//! - **anisotropic** (eq. 33): anything else.
//!
//! The minimum over `theta` is found by sampling every 0.25 degree and refining the best local
//! minima by golden-section search. The class is the most symmetric one whose deviation is
//! below the tolerance (default 1e-3); since isotropic ⊂ tetragonal ⊂ orthotropic, the
//! deviations are ordered `iso >= tet >= ortho`.
//!
//! Principal angles (`principal_angle_deg`):
//!
//! - orthotropic: the direction of the *stiffer* principal axis (the one with the larger
//!   normal stiffness `C'_11` in the principal frame), in `[0, 180)` degrees (an axis is a
//!   line, so the angle is defined modulo 180);
//! - tetragonal: the residual has period 45 degrees (a square-symmetric matrix is also of
//!   tetragonal form in the frame turned by 45 degrees), so of the two candidate frames we
//!   report the one with the larger `C'_11`, modulo 90 degrees, in `[0, 90)`;
//! - isotropic and anisotropic: none.

use serde::Serialize;

use super::linalg::{self, M3};

/// Plane material symmetry class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SymmetryClass {
    /// Same stiffness in every direction (two constants).
    Isotropic,
    /// Square symmetry: 90 degree rotations and four mirror lines (three constants).
    Tetragonal,
    /// Two perpendicular mirror lines (four constants).
    Orthotropic,
    /// No mirror line (six constants).
    Anisotropic,
}

/// Relative distance of a block from each symmetry class, `|C - C_class| / |C|` in Mandel
/// norm, minimized over the orientation of the class.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Deviations {
    /// Distance from the nearest isotropic matrix.
    pub isotropic: f64,
    /// Distance from the nearest tetragonal matrix in any orientation.
    pub tetragonal: f64,
    /// Distance from the nearest orthotropic matrix in any orientation.
    pub orthotropic: f64,
}

/// Symmetry class of one 3x3 block with the evidence behind it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SymmetryReport {
    /// The most symmetric class whose deviation is below `tolerance`.
    pub class: SymmetryClass,
    /// Principal angle \[deg\]: orthotropic in `[0, 180)` (stiffer axis), tetragonal in
    /// `[0, 90)`; `None` (JSON `null`) otherwise.
    pub principal_angle_deg: Option<f64>,
    /// Orientation (deg, in `[0, 180)`) of the stiffer axis of the nearest orthotropic matrix,
    /// reported for every class (meaningless for an isotropic block).
    pub nearest_orthotropic_angle_deg: f64,
    /// Relative deviation from each class.
    pub deviation: Deviations,
    /// Relative tolerance used for the decision.
    pub tolerance: f64,
    /// Rotation-invariant (Mandel-Frobenius) norm of the block, in the block's unit.
    pub norm: f64,
}

/// Whether B vanishes relative to A and D.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CouplingReport {
    /// `|B| / sqrt(|A| |D|)` with rotation-invariant Mandel-Frobenius norms (dimensionless:
    /// B is in N, sqrt(N/m * N m) is in N). Note B depends on the reference plane (DESIGN §2).
    pub ratio: f64,
    /// `ratio < tolerance`.
    pub vanishes: bool,
    /// Relative tolerance used.
    pub tolerance: f64,
}

/// The block in a frame turned counter-clockwise by `theta_deg` degrees:
/// `T_sigma C T_sigma^T` (engineering shear).
pub fn in_rotated_frame(c: &M3, theta_deg: f64) -> M3 {
    linalg::to_rotated_frame(c, theta_deg.to_radians())
}

/// The block of a material turned counter-clockwise by `theta_deg` degrees, seen in the fixed
/// frame: a material whose principal axis is the x axis becomes one whose principal axis lies
/// at `theta_deg`. (Equal to [`in_rotated_frame`] with `-theta_deg`.)
pub fn rotate_material(c: &M3, theta_deg: f64) -> M3 {
    in_rotated_frame(c, -theta_deg)
}

/// The full plate stiffness of a material turned by `theta_deg` degrees (every block
/// transforms as in [`rotate_material`], B included).
pub fn rotate_plate(
    k: &crate::stiffness::PlateStiffness,
    theta_deg: f64,
) -> crate::stiffness::PlateStiffness {
    let t = linalg::t_sigma(-theta_deg.to_radians());
    let tt = linalg::transpose3(&t);
    let rot = |c: &M3| linalg::mul3(&linalg::mul3(&t, c), &tt);
    crate::stiffness::PlateStiffness::from_blocks(rot(&k.a()), rot(&k.b()), rot(&k.d()))
}

fn tetragonal_residual2(m: &M3) -> f64 {
    let d = m[0][0] - m[1][1];
    0.5 * d * d + 2.0 * m[0][2] * m[0][2] + 2.0 * m[1][2] * m[1][2]
}

fn orthotropic_residual2(m: &M3) -> f64 {
    2.0 * m[0][2] * m[0][2] + 2.0 * m[1][2] * m[1][2]
}

/// Relative distance of the block from the isotropic class.
fn isotropic_deviation(m: &M3, norm: f64) -> f64 {
    // Projection onto span{J, I - J}: J = v v^T / 2 with v = (1, 1, 0) (unit-trace projector),
    // K = I - J (trace 2).
    let sym = |i: usize, j: usize| 0.5 * (m[i][j] + m[j][i]);
    let mj = 0.5 * (sym(0, 0) + sym(1, 1) + 2.0 * sym(0, 1)); // M : J
    let trace = sym(0, 0) + sym(1, 1) + sym(2, 2);
    let mk = trace - mj; // M : (I - J)
    let p = mj; // coefficient of J (|J|^2 = 1)
    let q = mk / 2.0; // coefficient of K (|K|^2 = 2)
    let j = [[0.5, 0.5, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 0.0]];
    let mut r2 = 0.0;
    for a in 0..3 {
        for b in 0..3 {
            let id = if a == b { 1.0 } else { 0.0 };
            let proj = p * j[a][b] + q * (id - j[a][b]);
            let e = m[a][b] - proj;
            r2 += e * e;
        }
    }
    r2.sqrt() / norm
}

/// Classifies one 3x3 block (A or D). `tolerance` is relative to the block's Mandel norm.
/// A zero block is reported isotropic with zero deviations.
pub fn classify(c: &M3, tolerance: f64) -> SymmetryReport {
    let m0 = linalg::mandel(c);
    let norm = linalg::frobenius3(&m0);
    if norm == 0.0 || !norm.is_finite() {
        let dev = if norm == 0.0 { 0.0 } else { f64::NAN };
        return SymmetryReport {
            class: if norm == 0.0 {
                SymmetryClass::Isotropic
            } else {
                SymmetryClass::Anisotropic
            },
            principal_angle_deg: None,
            nearest_orthotropic_angle_deg: 0.0,
            deviation: Deviations {
                isotropic: dev,
                tetragonal: dev,
                orthotropic: dev,
            },
            tolerance,
            norm,
        };
    }
    let mandel_at = |theta_deg: f64| linalg::mandel(&in_rotated_frame(c, theta_deg));
    let iso = isotropic_deviation(&m0, norm);
    let (tet_angle, tet_r2) =
        linalg::periodic_min(|t| tetragonal_residual2(&mandel_at(t)), 45.0, 180);
    let (ortho_angle, ortho_r2) =
        linalg::periodic_min(|t| orthotropic_residual2(&mandel_at(t)), 90.0, 360);
    let tet = tet_r2.max(0.0).sqrt() / norm;
    let ortho = ortho_r2.max(0.0).sqrt() / norm;
    // Keep the ordering exact (the searches are independent and each accurate to round-off).
    let tet = tet.min(iso);
    let ortho = ortho.min(tet);

    // Stiffer axis of the nearest orthotropic frame, modulo 180.
    let stiffer = |angle: f64, period: f64| {
        let m = mandel_at(angle);
        let other = mandel_at(angle + period);
        if m[0][0] >= other[0][0] {
            angle
        } else {
            angle + period
        }
    };
    let ortho_axis = stiffer(ortho_angle, 90.0).rem_euclid(180.0);
    let tet_axis = stiffer(tet_angle, 45.0).rem_euclid(90.0);

    let (class, principal) = if iso < tolerance {
        (SymmetryClass::Isotropic, None)
    } else if tet < tolerance {
        (SymmetryClass::Tetragonal, Some(tet_axis))
    } else if ortho < tolerance {
        (SymmetryClass::Orthotropic, Some(ortho_axis))
    } else {
        (SymmetryClass::Anisotropic, None)
    };
    SymmetryReport {
        class,
        principal_angle_deg: principal
            .map(|a| clean_angle(a, if tet < tolerance { 90.0 } else { 180.0 })),
        nearest_orthotropic_angle_deg: clean_angle(ortho_axis, 180.0),
        deviation: Deviations {
            isotropic: iso,
            tetragonal: tet,
            orthotropic: ortho,
        },
        tolerance,
        norm,
    }
}

/// Rounds angles within 1e-9 degree of an integer to it (so 19.9999999999 prints as 20) and
/// wraps into `[0, period)`.
fn clean_angle(a: f64, period: f64) -> f64 {
    let r = a.round();
    let a = if (a - r).abs() < 1e-9 { r } else { a };
    let a = a.rem_euclid(period);
    if a == 0.0 { 0.0 } else { a }
}

/// Size of B relative to A and D: `|B|_M / sqrt(|A|_M |D|_M)`.
pub fn coupling(k: &crate::stiffness::PlateStiffness, tolerance: f64) -> CouplingReport {
    let na = linalg::frobenius3(&linalg::mandel(&k.a()));
    let nb = linalg::frobenius3(&linalg::mandel(&k.b()));
    let nd = linalg::frobenius3(&linalg::mandel(&k.d()));
    let denom = (na * nd).sqrt();
    let ratio = if nb == 0.0 {
        0.0
    } else if denom > 0.0 {
        nb / denom
    } else {
        f64::INFINITY
    };
    CouplingReport {
        ratio,
        vanishes: ratio < tolerance,
        tolerance,
    }
}
