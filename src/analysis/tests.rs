//! Tests of the stiffness analysis (profiles, symmetry classes, coupling, summary, JSON).

use super::symmetry::{self, SymmetryClass};
use super::*;
use crate::stiffness::PlateStiffness;

const E: f64 = 3e9;
const NU: f64 = 0.3;
const H: f64 = 1.5e-4;

fn q_iso() -> [[f64; 3]; 3] {
    let c = E / (1.0 - NU * NU);
    [
        [c, c * NU, 0.0],
        [c * NU, c, 0.0],
        [0.0, 0.0, c * (1.0 - NU) / 2.0],
    ]
}

fn scaled(m: &[[f64; 3]; 3], s: f64) -> [[f64; 3]; 3] {
    m.map(|row| row.map(|v| v * s))
}

fn flat_sheet() -> PlateStiffness {
    let q = q_iso();
    PlateStiffness::from_blocks(scaled(&q, H), [[0.0; 3]; 3], scaled(&q, H.powi(3) / 12.0))
}

/// Orthotropic block in its principal frame (stiffer along x), origami-like magnitudes.
fn ortho_block(scale: f64) -> [[f64; 3]; 3] {
    scaled(&[[5.0, 1.2, 0.0], [1.2, 2.0, 0.0], [0.0, 0.0, 0.9]], scale)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn max_rel_matrix(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    let norm = b.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs() / norm))
}

#[test]
fn flat_sheet_profiles_are_isotropic_uniaxial_stress() {
    let k = flat_sheet();
    let an = analyze_stiffness(&k, &AnalysisSettings::default()).unwrap();
    let p = &an.profiles;
    assert_eq!(p.len(), 360);
    assert_eq!(p.alpha_deg[1], 1.0);
    for i in 0..p.len() {
        assert!(rel(p.k_mem[i], E * H) < 1e-9, "k_mem {}", p.k_mem[i]);
        assert!(
            rel(p.k_bend[i], E * H.powi(3) / 12.0) < 1e-9,
            "k_bend {}",
            p.k_bend[i]
        );
        assert!(rel(p.nu_mem[i], NU) < 1e-9, "nu_mem {}", p.nu_mem[i]);
        assert!(rel(p.nu_bend[i], NU) < 1e-9, "nu_bend {}", p.nu_bend[i]);
        assert_eq!(p.eta[i], 0.0);
    }
    assert_eq!(an.membrane_symmetry.class, SymmetryClass::Isotropic);
    assert_eq!(an.bending_symmetry.class, SymmetryClass::Isotropic);
    assert!(an.membrane_symmetry.deviation.isotropic < 1e-12);
    assert!(an.bending_symmetry.deviation.isotropic < 1e-12);
    assert!(an.coupling.vanishes);
    assert_eq!(an.coupling.ratio, 0.0);
    assert!(rel(an.summary.membrane_stiffness_max.value, E * H) < 1e-9);
    assert!(rel(an.summary.bending_poisson_min.value, NU) < 1e-9);
}

#[test]
fn rotating_isotropic_block_leaves_it_unchanged() {
    let q = q_iso();
    for theta in [0.0, 13.0, 45.0, 90.0, 137.5, -71.0] {
        let r = symmetry::rotate_material(&q, theta);
        assert!(max_rel_matrix(&r, &q) < 1e-13, "theta {theta}: {r:?}");
    }
    // ... while an orthotropic one does change (the test can fail).
    let o = ortho_block(1.0);
    assert!(max_rel_matrix(&symmetry::rotate_material(&o, 30.0), &o) > 0.1);
    // Rotation by 90 degrees swaps the axes exactly.
    let r = symmetry::rotate_material(&o, 90.0);
    assert!((r[0][0] - o[1][1]).abs() < 1e-12 && (r[1][1] - o[0][0]).abs() < 1e-12);
    assert!(r[0][2].abs() < 1e-12 && r[1][2].abs() < 1e-12);
}

#[test]
fn rotation_agrees_with_directional_stiffness() {
    // The material turned by 20 degrees must show the same profile turned by 20 degrees: this
    // ties the Voigt rotation (engineering shear) to the constraint vectors of eqs. 23-24.
    let b = [[0.02, -0.01, 0.005], [0.0, 0.015, 0.0], [0.004, 0.0, -0.01]];
    let k = PlateStiffness::from_blocks(ortho_block(1.0), b, scaled(&ortho_block(1.0), 1e-3));
    let kr = symmetry::rotate_plate(&k, 20.0);
    let c = Compliance::new(&k, 1e-12).unwrap();
    let cr = Compliance::new(&kr, 1e-12).unwrap();
    for deg in [0.0, 17.0, 45.0, 100.0, 233.0] {
        let a = c.response(f64::to_radians(deg));
        let ar = cr.response(f64::to_radians(deg + 20.0));
        assert!(rel(ar.k_mem, a.k_mem) < 1e-10);
        assert!(rel(ar.k_bend, a.k_bend) < 1e-10);
        assert!(rel(ar.nu_mem, a.nu_mem) < 1e-9);
        assert!(rel(ar.nu_bend, a.nu_bend) < 1e-9);
        // eta is the Frobenius norm of the curvature tensor: rotation invariant.
        assert!(a.eta > 0.0);
        assert!(rel(ar.eta, a.eta) < 1e-9, "{} vs {}", ar.eta, a.eta);
    }
}

#[test]
fn orthotropic_rotated_by_20_degrees() {
    let settings = AnalysisSettings::default();
    let a = symmetry::rotate_material(&ortho_block(1e5), 20.0);
    let d = symmetry::rotate_material(&ortho_block(1e-3), 20.0);
    let k = PlateStiffness::from_blocks(a, [[0.0; 3]; 3], d);
    let an = analyze_stiffness(&k, &settings).unwrap();
    for rep in [&an.membrane_symmetry, &an.bending_symmetry] {
        assert_eq!(rep.class, SymmetryClass::Orthotropic, "{rep:?}");
        let angle = rep.principal_angle_deg.unwrap();
        assert!((angle - 20.0).abs() < 1e-6, "angle {angle}");
        assert!(rep.deviation.orthotropic < 1e-9);
        assert!(rep.deviation.tetragonal > 0.1);
    }
    // The stiffest direction of k*_mem lies along the stiffer axis.
    assert!((an.summary.membrane_stiffness_max.alpha_deg - 20.0).abs() < 1e-3);
    assert!((an.summary.membrane_stiffness_min.alpha_deg - 110.0).abs() < 1e-3);

    // Stiffer axis along y in the principal frame: reported angle is 110 (mod 180).
    let o = ortho_block(1.0);
    let swapped = [
        [o[1][1], o[0][1], 0.0],
        [o[0][1], o[0][0], 0.0],
        [0.0, 0.0, o[2][2]],
    ];
    let rep = symmetry::classify(&symmetry::rotate_material(&swapped, 20.0), 1e-3);
    assert_eq!(rep.class, SymmetryClass::Orthotropic);
    assert!((rep.principal_angle_deg.unwrap() - 110.0).abs() < 1e-6);
    // Negative angles wrap into [0, 180).
    let rep = symmetry::classify(&symmetry::rotate_material(&o, -35.0), 1e-3);
    assert!((rep.principal_angle_deg.unwrap() - 145.0).abs() < 1e-6);
}

#[test]
fn tetragonal_and_anisotropic_blocks() {
    // Square symmetry, stiffer along the axes than along the diagonals (C33 small).
    let tet = [[4.0, 1.0, 0.0], [1.0, 4.0, 0.0], [0.0, 0.0, 0.6]];
    for theta in [0.0, 20.0, 65.0] {
        let rep = symmetry::classify(&symmetry::rotate_material(&tet, theta), 1e-3);
        assert_eq!(rep.class, SymmetryClass::Tetragonal, "{rep:?}");
        let angle = rep.principal_angle_deg.unwrap();
        assert!((angle - theta).abs() < 1e-6, "theta {theta}: {angle}");
        assert!(rep.deviation.isotropic > 0.1);
    }
    // Isotropic C33 = (C11 - C12)/2 = 1.5 would be isotropic, and is classed so.
    let iso = [[4.0, 1.0, 0.0], [1.0, 4.0, 0.0], [0.0, 0.0, 1.5]];
    let rep = symmetry::classify(&symmetry::rotate_material(&iso, 33.0), 1e-3);
    assert_eq!(rep.class, SymmetryClass::Isotropic);
    assert!(rep.principal_angle_deg.is_none());

    let generic = [[5.0, 1.2, 0.7], [1.2, 2.0, -0.4], [0.7, -0.4, 0.9]];
    let rep = symmetry::classify(&generic, 1e-3);
    assert_eq!(rep.class, SymmetryClass::Anisotropic, "{rep:?}");
    assert!(rep.deviation.orthotropic > 1e-2);
    assert!(rep.deviation.orthotropic <= rep.deviation.tetragonal);
    assert!(rep.deviation.tetragonal <= rep.deviation.isotropic);

    // A small perturbation of an orthotropic block is reported with its deviation, and the
    // tolerance decides.
    let mut near = symmetry::rotate_material(&ortho_block(1.0), 20.0);
    near[0][2] += 1e-4 * 6.0;
    near[2][0] += 1e-4 * 6.0;
    let loose = symmetry::classify(&near, 1e-3);
    let strict = symmetry::classify(&near, 1e-6);
    assert_eq!(loose.class, SymmetryClass::Orthotropic);
    assert_eq!(strict.class, SymmetryClass::Anisotropic);
    assert!(loose.deviation.orthotropic > 1e-6 && loose.deviation.orthotropic < 1e-3);
}

#[test]
fn coupling_eta_follows_b() {
    let settings = AnalysisSettings::default();
    let a = ortho_block(1e5);
    let d = ortho_block(1e-3);
    // |A| ~ 6e5, |D| ~ 6e-3: sqrt ~ 60 N; B of a few N is a ratio of a few percent.
    let b = [[2.0, -1.0, 0.0], [0.5, 1.5, 0.0], [0.0, 0.0, -1.0]];
    let an = analyze_stiffness(&PlateStiffness::from_blocks(a, b, d), &settings).unwrap();
    let eta_max = an.profiles.eta.iter().fold(0.0f64, |m, &v| m.max(v));
    assert!(eta_max > 1e-3, "eta max {eta_max}");
    assert!(!an.coupling.vanishes);
    assert!(an.coupling.ratio > 1e-2 && an.coupling.ratio < 1.0);
    assert!(rel(an.summary.coupling_max.value, eta_max) < 1e-3);

    let an0 =
        analyze_stiffness(&PlateStiffness::from_blocks(a, [[0.0; 3]; 3], d), &settings).unwrap();
    assert!(an0.profiles.eta.iter().all(|&v| v == 0.0));
    assert!(an0.coupling.vanishes);
}

#[test]
fn poisson_ratio_sign_and_value() {
    // Auxetic membrane: C12 < 0 gives nu_mem = -C12/C22 along x (uniaxial stress).
    let a = [[1e5, -0.5e5, 0.0], [-0.5e5, 1e5, 0.0], [0.0, 0.0, 0.4e5]];
    let d = scaled(&q_iso(), H.powi(3) / 12.0);
    let k = PlateStiffness::from_blocks(a, [[0.0; 3]; 3], d);
    let c = Compliance::new(&k, 1e-12).unwrap();
    let r = c.response(0.0);
    assert!(rel(r.nu_mem, -0.5) < 1e-12, "{}", r.nu_mem);
    assert!(rel(r.k_mem, 1e5 * (1.0 - 0.25)) < 1e-12);
}

#[test]
fn singular_and_bad_stiffness_are_errors() {
    let settings = AnalysisSettings::default();
    // A mechanism: zero shear stiffness.
    let mut a = ortho_block(1e5);
    a[2][2] = 0.0;
    let k = PlateStiffness::from_blocks(a, [[0.0; 3]; 3], ortho_block(1e-3));
    assert!(matches!(
        analyze_stiffness(&k, &settings),
        Err(AnalysisError::SingularStiffness { index: 2, .. })
    ));
    // Singular but with a positive diagonal: two identical rows.
    let a = [[1e5, 1e5, 0.0], [1e5, 1e5, 0.0], [0.0, 0.0, 1e5]];
    let k = PlateStiffness::from_blocks(a, [[0.0; 3]; 3], ortho_block(1e-3));
    assert!(matches!(
        analyze_stiffness(&k, &settings),
        Err(AnalysisError::SingularStiffness { index: 1, .. })
    ));
    // Indefinite.
    let a = [[1e5, 2e5, 0.0], [2e5, 1e5, 0.0], [0.0, 0.0, 1e5]];
    let k = PlateStiffness::from_blocks(a, [[0.0; 3]; 3], ortho_block(1e-3));
    assert!(matches!(
        analyze_stiffness(&k, &settings),
        Err(AnalysisError::NotPositiveDefinite { .. })
    ));
    let mut k = flat_sheet();
    k.k[4][4] = f64::NAN;
    assert_eq!(
        analyze_stiffness(&k, &settings),
        Err(AnalysisError::NonFiniteStiffness)
    );
    let bad = AnalysisSettings {
        angle_step_deg: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        analyze_stiffness(&flat_sheet(), &bad),
        Err(AnalysisError::BadAngleStep(_))
    ));
}

#[test]
fn angle_grid_is_configurable() {
    let settings = AnalysisSettings {
        angle_step_deg: 5.0,
        ..Default::default()
    };
    let an = analyze_stiffness(&flat_sheet(), &settings).unwrap();
    assert_eq!(an.profiles.len(), 72);
    assert_eq!(an.profiles.alpha_deg[71], 355.0);
}

#[test]
fn json_field_names() {
    let an = analyze_stiffness(&flat_sheet(), &AnalysisSettings::default()).unwrap();
    let v = serde_json::to_value(&an).unwrap();
    for key in ["alpha_deg", "k_mem", "k_bend", "nu_mem", "nu_bend", "eta"] {
        assert_eq!(v["profiles"][key].as_array().unwrap().len(), 360, "{key}");
    }
    assert_eq!(v["membrane_symmetry"]["class"], "isotropic");
    assert!(v["membrane_symmetry"]["principal_angle_deg"].is_null());
    assert!(v["bending_symmetry"]["deviation"]["orthotropic"].is_number());
    assert!(v["coupling"]["ratio"].is_number());
    assert!(v["summary"]["membrane_stiffness_max"]["alpha_deg"].is_number());
    assert!(v["settings"]["angle_step_deg"].is_number());
    assert_eq!(v["units"]["k_bend"], "N m");
}
