//! Symmetry laws on folded, homogenized library patterns (paper Sec. 6.1, 6.2), on meshes a
//! little coarser than shipped to keep the suite quick (about 400-600 vertices, 30 degrees).

use foldmat::analysis::symmetry::SymmetryClass;
use foldmat::fold::FoldSettings;
use foldmat::homogenize::PlasticReset;
use foldmat::pattern::Pattern;
use foldmat::pipeline::{PatternResult, run_pattern};

fn folded(name: &str) -> PatternResult {
    let mut p = Pattern::load(format!(
        "{}/patterns/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    p.mesh.target_edge_length = 1e-3;
    let s = FoldSettings {
        target_magnitude_deg: 30.0,
        ..FoldSettings::default()
    };
    run_pattern(&p, &s, PlasticReset::Auto).unwrap_or_else(|e| panic!("{name}: {e}"))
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
    let r = folded("sheared-curved-miura");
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
