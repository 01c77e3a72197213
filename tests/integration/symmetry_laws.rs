//! Symmetry laws on folded, homogenized library patterns (paper Sec. 6.1, 6.2), on meshes a
//! little coarser than shipped to keep the suite quick (about 400-600 vertices, 30 degrees).

use foldmat::analysis::symmetry::SymmetryClass;
use foldmat::pattern::Pattern;
use foldmat::pipeline::{PatternResult, RunSettings, run_pattern};

fn folded(name: &str) -> PatternResult {
    folded_with(name, RunSettings::default())
}

fn folded_with(name: &str, mut s: RunSettings) -> PatternResult {
    let p = Pattern::load(format!(
        "{}/patterns/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    s.mesh.edge_length = Some(1e-3);
    s.fold.target_magnitude_deg = 30.0;
    // The symmetry laws need K, not its error estimate (a coarser fold).
    s.accuracy.estimate = false;
    run_pattern(&p, &s, &mut |_| true).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Distance of an angle from the nearest multiple of 90 degrees.
fn off_axis(deg: f64) -> f64 {
    let r = deg.rem_euclid(90.0);
    r.min(90.0 - r)
}

#[test]
fn mirror_symmetric_patterns_are_orthotropic_about_their_mirrors() {
    for name in ["sine-wave-1", "miura-ori", "curved-miura"] {
        let r = folded(name);
        for (block, sym) in [
            ("A", &r.analysis.membrane_symmetry),
            ("D", &r.analysis.bending_symmetry),
        ] {
            assert_eq!(
                sym.class,
                SymmetryClass::Orthotropic,
                "{name} {block}: {sym:?}"
            );
            let angle = sym.principal_angle_deg.unwrap();
            assert!(
                off_axis(angle) < 1.0,
                "{name} {block}: principal axis {angle} deg is not the mirror (0 or 90)"
            );
        }
    }
}

#[test]
fn shearing_the_curved_miura_makes_it_anisotropic() {
    // The paper's crease model (its Sec. 6.1 figure). With the softer physical hinge
    // (L* = 8.6 mm) the membrane block of this 30 degree fold comes out within 0.7 % of
    // orthotropic, below the classifier's 2 % tolerance: the anisotropy is still there, but
    // the creases that carry it are softer.
    let mut s = RunSettings::default();
    s.homogenize.crease_model = foldmat::homogenize::ResetCreaseModel::Paper;
    let r = folded_with("sheared-curved-miura", s);
    assert_eq!(
        r.analysis.membrane_symmetry.class,
        SymmetryClass::Anisotropic,
        "{:?}",
        r.analysis.membrane_symmetry
    );
    assert_eq!(
        r.analysis.bending_symmetry.class,
        SymmetryClass::Anisotropic,
        "{:?}",
        r.analysis.bending_symmetry
    );
    assert!(!r.centrosymmetry.centrosymmetric);
}

#[test]
fn centrosymmetric_folded_states_have_no_stretch_bend_coupling() {
    for name in ["miura-ori", "sine-wave-1"] {
        let r = folded(name);
        assert!(
            r.centrosymmetry.centrosymmetric,
            "{name}: d_avg/L = {}",
            r.centrosymmetry.d_avg_over_l
        );
        assert!(
            r.analysis.coupling.vanishes,
            "{name}: |B| ratio {}",
            r.analysis.coupling.ratio
        );
    }
    // Paper Sec. 6.2 (ii): the curved Miura-ori is not centrosymmetric, yet B ~ 0.
    let r = folded("curved-miura");
    assert!(!r.centrosymmetry.centrosymmetric);
    assert!(
        r.analysis.coupling.vanishes,
        "curved Miura |B| ratio {}",
        r.analysis.coupling.ratio
    );
}

/// Paper Sec. 6.1: three-fold rotational symmetry makes A and D isotropic. The tri-wing's crease
/// modes come in symmetry-breaking degenerate pairs; the assignment response is the symmetric
/// direction, and the auto reset removes the residual facet stress (with it, D is 5-8 % off
/// isotropic at any mesh size). Measured here: A 0.5 %, D 0.5 % from isotropic (tolerance 2 %,
/// the analysis default; a flat sheet's own discretization anisotropy is 0.7 %).
#[test]
fn three_fold_tri_wing_is_isotropic_in_stretching_and_bending() {
    let r = folded("mitani-tri-wing");
    for (block, sym) in [
        ("A", &r.analysis.membrane_symmetry),
        ("D", &r.analysis.bending_symmetry),
    ] {
        assert_eq!(sym.class, SymmetryClass::Isotropic, "{block}: {sym:?}");
    }
    // Not trivially so: the in-plane Poisson ratio is the same negative value everywhere.
    let s = &r.analysis.summary;
    assert!(s.membrane_poisson_max.value < -0.2, "{s:?}");
    assert!(s.membrane_poisson_max.value - s.membrane_poisson_min.value < 0.05);
}

/// Four-fold rotational symmetry makes A and D tetragonal (and not isotropic). Curved squares,
/// measured here: tetragonal deviation A 1.6 %, D 2.1 %, isotropic deviation 34 % and 21 %.
/// Tolerance 3 %: the unstructured mesh is not four-fold symmetric, and the fold of this
/// non-isometric design (peak strain 1.4 %) carries that into K at a few percent.
#[test]
fn four_fold_curved_squares_are_tetragonal_not_isotropic() {
    let r = folded("curved-squares");
    for (block, sym) in [
        ("A", &r.analysis.membrane_symmetry),
        ("D", &r.analysis.bending_symmetry),
    ] {
        assert!(sym.deviation.tetragonal < 0.03, "{block}: {sym:?}");
        assert!(sym.deviation.isotropic > 0.1, "{block}: {sym:?}");
    }
}

/// A Lukasheva-style spiral (three-fold, chiral) is not centrosymmetric and couples stretching
/// to bending: |B| / sqrt(|A| |D|) = 0.17 here, against 5e-3 of mesh noise on the
/// centrosymmetric Miura-ori.
#[test]
fn spiral_couples_stretching_and_bending() {
    let r = folded("spiral-3");
    assert!(
        !r.centrosymmetry.centrosymmetric,
        "d_avg/L = {}",
        r.centrosymmetry.d_avg_over_l
    );
    assert!(!r.analysis.coupling.vanishes);
    assert!(
        r.analysis.coupling.ratio > 0.05,
        "|B| ratio {}",
        r.analysis.coupling.ratio
    );
}

/// In-plane Poisson ratios (paper Sec. 6.3). Folding the Miura-ori shortens the projected sheet
/// in every direction, and stretching it unfolds: nu_mem < 0 in every direction. Straight pleats
/// are the closed-form exception: along the creases the projected length does not change with
/// folding, and stretching along them contracts each facet across by the sheet's own Poisson
/// ratio, which projects unchanged onto the cross direction: nu_mem(along) = nu = 0.3 exactly
/// (measured 0.3 to 1e-12; asserted to 1e-6, the scale of the analysis' angle sampling), while
/// across the pleats nu_mem is large and negative.
#[test]
fn poisson_ratios_of_miura_and_straight_pleats() {
    let miura = folded("miura-ori");
    let s = &miura.analysis.summary;
    assert!(s.membrane_poisson_max.value < 0.0, "{s:?}");

    let pleats = folded("pleats-straight");
    let s = &pleats.analysis.summary;
    assert!(
        (s.membrane_poisson_max.value - 0.3).abs() < 1e-6,
        "{:?}",
        s.membrane_poisson_max
    );
    assert!(off_axis(s.membrane_poisson_max.alpha_deg) < 1.0);
    assert!(s.membrane_poisson_min.value < -1.0, "{s:?}");
}

/// spiral-4 on its symmetric mesh at h = 0.41 mm: the free fold leaves the symmetric states
/// inside the step from 3.46 to 5.25 deg (where the symmetric branch's negative-eigenvalue
/// count rises, issue 18's two-mesh study), and the fold says so; the symmetric branch stays
/// and records no departure.
#[test]
fn the_free_branch_reports_where_it_leaves_the_symmetric_states() {
    let p = Pattern::load(format!(
        "{}/patterns/spiral-4.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut s = RunSettings::default();
    s.mesh.edge_length = Some(4.1e-4);
    s.fold.target_magnitude_deg = 6.0;
    let m = foldmat::pipeline::mesh(&p, &s).unwrap();
    let free = foldmat::pipeline::fold(&m.mesh, &m.pattern.material, &s, &mut |_, _| true).unwrap();
    let d = free.departures.first().expect("the free branch departs");
    assert!(d.from_deg < 5.3 && d.to_deg > 3.4, "{d:?}");
    assert!(d.asymmetry > foldmat::fold::DEPARTURE_ASYMMETRY, "{d:?}");
    s.fold.branch = foldmat::fold::Branch::Symmetric;
    let sym = foldmat::pipeline::fold(&m.mesh, &m.pattern.material, &s, &mut |_, _| true).unwrap();
    assert!(sym.departures.is_empty(), "{:?}", sym.departures);
}
