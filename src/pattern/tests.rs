use super::*;
use crate::pattern::Assignment;

fn shipped(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("patterns")
        .join(format!("{name}.toml"))
}

const BASE: &str = r#"
name = "t"
[lattice]
a = [0.02, 0.0]
b = [0.0, 0.02]
[mesh]
target_edge_length = 0.002
min_angle_deg = 25.0
"#;

fn with_creases(creases: &str) -> String {
    format!("{BASE}\n{creases}")
}

fn parse(text: &str) -> Result<Pattern, PatternError> {
    Pattern::from_toml_str(text, "test.toml")
}

#[test]
fn shipped_patterns_load() {
    for name in ["flat", "pleat", "miura"] {
        let p = Pattern::load(shipped(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(p.name, name);
        assert_eq!(p.material, Material::default());
    }
    let pleat = Pattern::load(shipped("pleat")).unwrap();
    assert_eq!(pleat.creases.len(), 2);
    assert_eq!(pleat.creases[0].assignment, Assignment::Mountain);
    assert_eq!(pleat.creases[1].assignment, Assignment::Valley);
    assert!((pleat.total_crease_length() - 0.04).abs() < 1e-15);
}

#[test]
fn round_trip_save_load() {
    let dir = std::env::temp_dir().join(format!("foldmat-pattern-rt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in ["flat", "pleat", "miura"] {
        let p = Pattern::load(shipped(name)).unwrap();
        let path = dir.join(format!("{name}.toml"));
        p.save(&path).unwrap();
        let q = Pattern::load(&path).unwrap();
        assert_eq!(p, q, "{name}");
    }
    // A pattern with every curve kind and awkward numbers.
    let mut p = Pattern::load(shipped("pleat")).unwrap();
    p.description = "quotes \" and\nnewlines".into();
    p.creases.push(Crease {
        id: None,
        stiffness: None,
        assignment: Assignment::Valley,
        curve: CreaseCurve::CubicBezier {
            points: [
                DVec2::new(0.0101, 0.0),
                DVec2::new(0.012, 0.007),
                DVec2::new(0.0082, 0.013),
                DVec2::new(0.0101, 0.02),
            ],
        },
    });
    p.creases.push(Crease {
        id: Some("poly".into()),
        stiffness: None,
        assignment: Assignment::Mountain,
        curve: CreaseCurve::Polyline {
            points: vec![
                DVec2::new(0.005, 0.01),
                DVec2::new(1.0 / 300.0 + 0.007, 0.012),
                DVec2::new(0.0101, 0.01),
            ],
        },
    });
    p.validate("mem").unwrap();
    let path = dir.join("mixed.toml");
    p.save(&path).unwrap();
    assert_eq!(Pattern::load(&path).unwrap(), p);
    // Serde (JSON) goes through the same file structs (serde_json's default float parser is
    // not exact to the last bit, so use short decimals here).
    p.creases.pop();
    let json = serde_json::to_string(&p).unwrap();
    let back: Pattern = serde_json::from_str(&json).unwrap();
    assert_eq!(back, p);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn syntax_error_has_line() {
    let e = parse("name = \"x\"\n[lattice]\na = [0.02, 0.0\n").unwrap_err();
    match &e {
        PatternError::Syntax { line, .. } => assert!(*line >= 3, "{e}"),
        _ => panic!("{e:?}"),
    }
    assert!(e.to_string().starts_with("test.toml:"), "{e}");
}

#[test]
fn unknown_key_is_rejected() {
    let e = parse(&with_creases(
        "[[crease]]\nassignment = \"M\"\nsegmnt = [[0.005, 0.0], [0.005, 0.02]]\n",
    ))
    .unwrap_err();
    assert!(matches!(e, PatternError::UnknownKey { .. }), "{e:?}");
    assert!(e.to_string().contains("segmnt"), "{e}");
    let e = parse(&format!("{BASE}\ncolour = 3\n")).unwrap_err();
    assert!(matches!(e, PatternError::UnknownKey { .. }), "{e:?}");
}

#[test]
fn non_finite_numbers_are_rejected() {
    let e = parse(&with_creases(
        "[[crease]]\nid = \"bad\"\nassignment = \"M\"\nsegment = [[0.005, nan], [0.005, 0.02]]\n",
    ))
    .unwrap_err();
    assert!(matches!(e, PatternError::NonFinite { .. }), "{e:?}");
    assert!(e.to_string().contains("crease[0] (id \"bad\")"), "{e}");
    let text = BASE.replace("a = [0.02, 0.0]", "a = [inf, 0.0]");
    let e = parse(&text).unwrap_err();
    assert!(e.to_string().contains("lattice.a[0]"), "{e}");
}

#[test]
fn lattice_area_must_be_positive() {
    let text = BASE
        .replace("a = [0.02, 0.0]", "a = [0.0, 0.02]")
        .replace("b = [0.0, 0.02]", "b = [0.02, 0.0]");
    let e = parse(&text).unwrap_err();
    assert!(matches!(e, PatternError::LatticeArea { .. }), "{e:?}");
    assert!(e.to_string().contains("swap a and b"), "{e}");
    let text = BASE.replace("b = [0.0, 0.02]", "b = [0.04, 0.0]");
    assert!(matches!(
        parse(&text).unwrap_err(),
        PatternError::LatticeArea { .. }
    ));
}

#[test]
fn material_and_mesh_ranges() {
    let text = format!(
        "{BASE}\n[material]\nyoungs_modulus = 3e9\npoisson_ratio = 0.7\nthickness = 1e-4\n"
    );
    let e = parse(&text).unwrap_err();
    assert!(matches!(e, PatternError::Material { .. }), "{e:?}");
    assert!(e.to_string().contains("poisson_ratio"), "{e}");
    let text = BASE.replace("target_edge_length = 0.002", "target_edge_length = -1.0");
    assert!(matches!(
        parse(&text).unwrap_err(),
        PatternError::MeshSettings { .. }
    ));
    let text = BASE.replace("min_angle_deg = 25.0", "min_angle_deg = 45.0");
    assert!(matches!(
        parse(&text).unwrap_err(),
        PatternError::MeshSettings { .. }
    ));
}

#[test]
fn curve_keys() {
    let e = parse(&with_creases(
        "[[crease]]\nid = \"none\"\nassignment = \"V\"\n",
    ))
    .unwrap_err();
    assert!(matches!(e, PatternError::CurveKeys { .. }), "{e:?}");
    assert!(e.to_string().contains("\"none\""), "{e}");
    let e = parse(&with_creases(
        "[[crease]]\nassignment = \"V\"\nsegment = [[0.0, 0.0], [0.0, 0.02]]\npolyline = [[0.0, 0.0], [0.0, 0.02]]\n",
    ))
    .unwrap_err();
    assert!(matches!(e, PatternError::CurveKeys { .. }), "{e:?}");
    assert!(e.to_string().contains("crease[0]"), "{e}");
}

#[test]
fn degenerate_curves() {
    let cases = [
        "segment = [[0.005, 0.005], [0.005, 0.005]]",
        "bezier = [[0.005, 0.01], [0.005, 0.01], [0.005, 0.01], [0.005, 0.01]]",
        "bezier = [[0.005, 0.01], [0.006, 0.012], [0.004, 0.012], [0.005, 0.01]]",
        "polyline = [[0.005, 0.0]]",
        "polyline = [[0.005, 0.0], [0.005, 0.01], [0.005, 0.01], [0.005, 0.02]]",
    ];
    for c in cases {
        let text = with_creases(&format!(
            "[[crease]]\nid = \"ok\"\nassignment = \"M\"\nsegment = [[0.015, 0.0], [0.015, 0.02]]\n\n[[crease]]\nid = \"degen\"\nassignment = \"M\"\n{c}\n"
        ));
        let e = parse(&text).unwrap_err();
        assert!(
            matches!(e, PatternError::DegenerateCurve { .. }),
            "{c}: {e:?}"
        );
        assert!(e.to_string().contains("crease[1] (id \"degen\")"), "{e}");
        assert_eq!(e.crease().unwrap().index, 1);
    }
}

/// A Bezier whose handle is retracted onto its end (P0 = P1, as drawing tools write a
/// corner) or whose inner control points coincide (P1 = P2) is a regular curve: it validates
/// (meshing one: `exchange::origami_simulator_drawings_with_imprecise_cells_tiny_joins_and_
/// retracted_handles_import`, on `scale.svg`).
#[test]
fn beziers_with_coincident_control_points_are_regular_curves() {
    for c in [
        "bezier = [[0.005, 0.0], [0.005, 0.0], [0.006, 0.01], [0.005, 0.02]]",
        "bezier = [[0.005, 0.0], [0.002, 0.01], [0.002, 0.01], [0.005, 0.02]]",
        "bezier = [[0.005, 0.0], [0.007, 0.01], [0.005, 0.02], [0.005, 0.02]]",
    ] {
        let text = with_creases(&format!(
            "[[crease]]\nid = \"ok\"\nassignment = \"M\"\nsegment = [[0.015, 0.0], [0.015, 0.02]]\n\n[[crease]]\nid = \"handle\"\nassignment = \"V\"\n{c}\n"
        ));
        let p = parse(&text).unwrap_or_else(|e| panic!("{c}: {e}"));
        assert_eq!(p.creases.len(), 2);
    }
}

#[test]
fn self_crossing() {
    let cases = [
        // A bow tie.
        "polyline = [[0.002, 0.002], [0.008, 0.008], [0.008, 0.002], [0.002, 0.008]]",
        // Folding back on itself.
        "polyline = [[0.002, 0.002], [0.008, 0.002], [0.005, 0.002]]",
        // A looping Bezier.
        "bezier = [[0.004, 0.004], [0.019, 0.014], [-0.001, 0.014], [0.014, 0.004]]",
    ];
    for c in cases {
        let text = with_creases(&format!(
            "[[crease]]\nid = \"loop\"\nassignment = \"V\"\n{c}\n"
        ));
        let e = parse(&text).unwrap_err();
        assert!(matches!(e, PatternError::SelfCrossing { .. }), "{c}: {e:?}");
        assert!(e.to_string().contains("\"loop\""), "{e}");
    }
}

#[test]
fn dangling_interior_end() {
    let text = with_creases(
        "[[crease]]\nid = \"full\"\nassignment = \"M\"\nsegment = [[0.005, 0.0], [0.005, 0.02]]\n\n[[crease]]\nid = \"stub\"\nassignment = \"V\"\nsegment = [[0.005, 0.01], [0.012, 0.01]]\n",
    );
    let e = parse(&text).unwrap_err();
    match &e {
        PatternError::DanglingEnd { crease, end, .. } => {
            assert_eq!(crease.index, 1);
            assert_eq!(*end, CreaseEnd::End);
        }
        _ => panic!("{e:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("\"stub\"") && msg.contains("inside the cell"),
        "{msg}"
    );
    // Running along the other crease is an overlap.
    let e = parse(&text.replace("[0.012, 0.01]", "[0.005, 0.015]")).unwrap_err();
    assert!(matches!(e, PatternError::Overlap { .. }), "{e:?}");
    assert!(e.to_string().contains("\"stub\"") && e.to_string().contains("\"full\""));
    // Ending on the other crease (a T-junction) is fine, also across the boundary.
    let ok = with_creases(
        "[[crease]]\nassignment = \"M\"\nsegment = [[0.005, 0.0], [0.005, 0.02]]\n\n[[crease]]\nassignment = \"V\"\nsegment = [[0.005, 0.01], [0.025, 0.01]]\n",
    );
    parse(&ok).unwrap();
}

#[test]
fn unmatched_boundary_crossing() {
    // Leaves through the top at x = 6 mm but enters through the bottom at x = 5 mm.
    let text = with_creases(
        "[[crease]]\nid = \"skew\"\nassignment = \"M\"\nsegment = [[0.005, 0.0], [0.006, 0.02]]\n",
    );
    let e = parse(&text).unwrap_err();
    match &e {
        PatternError::DanglingEnd { end, detail, .. } => {
            assert_eq!(*end, CreaseEnd::Start);
            assert!(detail.contains("boundary"), "{detail}");
            assert!(detail.contains("(0.005000, 0.020000)"), "{detail}");
        }
        _ => panic!("{e:?}"),
    }
    assert!(e.to_string().contains("\"skew\""));
    // A diagonal crease through the corner, wrapping twice, is fine.
    let ok = with_creases("[[crease]]\nassignment = \"M\"\nsegment = [[0.0, 0.0], [0.02, 0.02]]\n");
    parse(&ok).unwrap();
    // One that crosses the boundary and comes back through the opposite side.
    let ok = with_creases(
        "[[crease]]\nassignment = \"V\"\npolyline = [[0.005, -0.005], [0.01, 0.01], [0.005, 0.015]]\n",
    );
    parse(&ok).unwrap();
}

#[test]
fn written_toml_reads_well() {
    let p = Pattern::load(shipped("miura")).unwrap();
    let text = p.to_toml_string();
    assert_eq!(text.matches("[[crease]]").count(), 6);
    assert!(text.contains("assignment = \"M\""));
    assert!(
        text.contains("segment = [[0.0025, 0.004330127018922193], [0.0125, 0.004330127018922193]]")
    );
    assert!(text.contains("[lattice]\na = [0.02, 0.0]\n"));
    assert_eq!(Pattern::from_toml_str(&text, "mem").unwrap(), p);
}

#[test]
fn too_coarse_mesh_is_rejected() {
    let text = BASE.replace("target_edge_length = 0.002", "target_edge_length = 0.01");
    let e = parse(&text).unwrap_err();
    assert!(matches!(e, PatternError::MeshSettings { .. }), "{e:?}");
}

/// Two straight creases across the cell (a pleat), the first with a stiffness override.
const PLEAT_CREASES: &str = r#"
[[crease]]
id = "m"
assignment = "M"
stiffness = 0.25
segment = [[0.005, 0.0], [0.005, 0.02]]
[[crease]]
assignment = "V"
segment = [[0.015, 0.0], [0.015, 0.02]]
"#;

#[test]
fn crease_stiffness_keys_round_trip() {
    for key in ["crease_stiffness = 0.125", "crease_length_scale = 0.0086"] {
        let text = format!(
            "{BASE}\n[material]\nyoungs_modulus = 3e9\npoisson_ratio = 0.3\nthickness = 1.5e-4\n{key}\n{PLEAT_CREASES}"
        );
        let p = parse(&text).unwrap();
        assert_eq!(p.creases[0].stiffness, Some(0.25));
        assert_eq!(p.creases[1].stiffness, None);
        let back = Pattern::from_toml_str(&p.to_toml_string(), "mem").unwrap();
        assert_eq!(back, p, "{key}");
    }
    let p = parse(&with_creases(PLEAT_CREASES)).unwrap();
    // Neither key: L* = 8.6 mm, kappa = D / L*.
    let m = p.material;
    assert_eq!(m.crease_hinge_stiffness(), m.bending_modulus() / 8.6e-3);
    let m = Material {
        crease_length_scale: Some(0.01),
        ..m
    };
    assert_eq!(m.crease_hinge_stiffness(), m.bending_modulus() / 0.01);
}

#[test]
fn crease_stiffness_errors_name_the_file_and_crease() {
    let text = format!(
        "{BASE}\n[material]\nyoungs_modulus = 3e9\npoisson_ratio = 0.3\nthickness = 1.5e-4\ncrease_stiffness = 0.1\ncrease_length_scale = 0.01\n{PLEAT_CREASES}"
    );
    let e = parse(&text).unwrap_err();
    assert!(matches!(e, PatternError::Material { .. }), "{e:?}");
    assert!(
        e.to_string().contains("test.toml") && e.to_string().contains("not both"),
        "{e}"
    );
    let text = format!(
        "{BASE}\n[material]\nyoungs_modulus = 3e9\npoisson_ratio = 0.3\nthickness = 1.5e-4\ncrease_length_scale = -0.01\n{PLEAT_CREASES}"
    );
    let e = parse(&text).unwrap_err();
    assert!(e.to_string().contains("crease_length_scale"), "{e}");
    let e = parse(&with_creases(
        &PLEAT_CREASES.replace("stiffness = 0.25", "stiffness = -1.0"),
    ))
    .unwrap_err();
    assert!(matches!(e, PatternError::CreaseStiffness { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains("test.toml") && msg.contains("\"m\""), "{msg}");
}
