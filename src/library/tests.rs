//! Library tests: every family generates a valid, meshable pattern at its defaults and at its
//! range ends; parameter errors name the parameter; claimed symmetries map the crease set onto
//! itself modulo the lattice with M/V kept; shipped pattern files match the generators.

use std::path::PathBuf;

use glam::DVec2;

use super::symmetry::{check_op, check_symmetry};
use super::*;
use crate::mesh::mesh_pattern;
use crate::pattern::CreaseCurve;

/// Relative tolerance of the symmetry checks (of the cell size, plus curve sampling error).
const SYM_TOL: f64 = 1e-9;

fn patterns_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("patterns")
}

#[test]
fn every_family_at_defaults_validates_and_meshes_with_1k_to_3k_vertices() {
    for f in families() {
        let p = f
            .generate(&f.defaults())
            .unwrap_or_else(|e| panic!("{}: {e}", f.name));
        let (_, q) = mesh_pattern(&p).unwrap_or_else(|e| panic!("{}: {e}", f.name));
        println!(
            "{:28} {:5} vertices {:5} crease edges, min angle {:.1} deg, h = {:e} m",
            f.name, q.vertices, q.crease_edges, q.min_angle_deg, p.mesh.target_edge_length
        );
        assert!(
            (900..=3200).contains(&q.vertices),
            "{}: {} vertices",
            f.name,
            q.vertices
        );
        // The mesher asks for 25 degrees; near creases that cross the cell boundary obliquely
        // (spiral-3) its refinement sometimes stops lower, and changes with round-off.
        assert!(q.min_angle_deg > 12.0, "{}: {}", f.name, q.min_angle_deg);
        assert!(q.crease_edges > 0, "{}", f.name);
    }
}

/// Range ends the mesher refuses for a near-tangent crease (see the test below).
const KNOWN_SLIVER_RANGE_ENDS: &[&str] = &["huffman-parabolas depth = 0.012"];

#[test]
fn every_family_at_each_range_end_validates_and_meshes_or_says_why_not() {
    let mut incompatible = 0;
    let mut slivers: Vec<String> = Vec::new();
    for f in families() {
        for s in f.params {
            for v in [s.min, s.max, 0.5 * (s.min + s.max)] {
                let p = f.params(&[(s.name, v)]).unwrap();
                match f.generate(&p) {
                    Ok(pat) => {
                        let mut pat = pat;
                        // Coarser mesh: the test is about validity, not size.
                        pat.mesh.target_edge_length *= 2.0;
                        let narrow = pat.lattice.signed_area() / pat.cell_scale() / 3.0;
                        pat.mesh.target_edge_length = pat.mesh.target_edge_length.min(narrow);
                        match mesh_pattern(&pat) {
                            Ok(_) => {}
                            // Refused by the mesher's sliver check (issue 16): a crease
                            // passing a hair's breadth from the boundary. Known cases only.
                            Err(e @ crate::mesh::MeshingError::Sliver { .. }) => {
                                println!("{} {} = {v}: {e}", f.name, s.name);
                                slivers.push(format!("{} {} = {v}", f.name, s.name));
                            }
                            Err(e) => panic!("{} {} = {v}: {e}", f.name, s.name),
                        }
                    }
                    Err(LibraryError::Incompatible { message, .. }) => {
                        incompatible += 1;
                        println!("{} {} = {v}: {message}", f.name, s.name);
                    }
                    Err(e) => panic!("{} {} = {v}: {e}", f.name, s.name),
                }
            }
        }
    }
    // Each range end works with the other parameters at their defaults.
    assert_eq!(incompatible, 0, "{incompatible} incompatible range ends");
    // Range ends whose generated creases pass within ~1e-5 L of the cell boundary: the
    // mesher refuses them with the creases and the gap (they meshed with 0.06-degree
    // triangles before). To fix in the generators; this list may only shrink.
    assert_eq!(
        slivers, KNOWN_SLIVER_RANGE_ENDS,
        "range ends refused for slivers"
    );
}

#[test]
fn family_names_are_unique_and_defaults_lie_in_range() {
    let mut names: Vec<&str> = families().iter().map(|f| f.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), families().len());
    for f in families() {
        assert!(!f.description.is_empty() && !f.follows.is_empty());
        for s in f.params {
            assert!(
                s.min <= s.default && s.default <= s.max,
                "{} {}",
                f.name,
                s.name
            );
        }
    }
}

#[test]
fn parameter_errors_name_the_parameter_and_the_choices() {
    let f = family("miura-ori").unwrap();
    let e = f.params(&[("gama", 50.0)]).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, LibraryError::UnknownParameter { .. }));
    assert!(
        msg.contains("\"gama\"") && msg.contains("gamma in [35, 85] deg"),
        "{msg}"
    );
    let e = f.params(&[("gamma", 120.0)]).unwrap_err();
    match &e {
        LibraryError::OutOfRange { name, value, .. } => {
            assert_eq!(name, "gamma");
            assert_eq!(*value, 120.0);
        }
        other => panic!("{other}"),
    }
    assert!(
        e.to_string()
            .contains("gamma = 120 is out of range [35, 85] deg")
    );
    assert!(matches!(
        f.params(&[("a", f64::NAN)]),
        Err(LibraryError::OutOfRange { .. })
    ));
    let e = family("miura").unwrap_err().to_string();
    assert!(
        e.contains("unknown pattern family \"miura\"") && e.contains("miura-ori, curved-miura")
    );
    // Parameters of one family are refused by another.
    let other = family("eggbox").unwrap().defaults();
    assert!(matches!(
        family("curved-miura").unwrap().generate(&other),
        Err(LibraryError::WrongFamily { .. })
    ));
    // Jointly incompatible values say which.
    let c = family("curved-miura").unwrap();
    let p = c.params(&[("gamma", 35.0), ("curvature", 0.15)]).unwrap();
    let e = c.generate(&p).unwrap_err().to_string();
    assert!(e.contains("gamma") && e.contains("curvature"), "{e}");
}

#[test]
fn claimed_symmetries_hold_at_defaults_and_at_other_parameters() {
    for f in families() {
        let mut sets = vec![f.defaults()];
        // Move every parameter a third of the way from its default towards its maximum.
        let moved: Vec<(&str, f64)> = f
            .params
            .iter()
            .map(|s| (s.name, s.default + (s.max - s.default) / 3.0))
            .collect();
        sets.push(f.params(&moved).unwrap());
        for p in sets {
            let Ok((pat, sym)) = f.generate_with_symmetry(&p) else {
                continue;
            };
            check_symmetry(&pat, &sym, SYM_TOL)
                .unwrap_or_else(|e| panic!("{} ({:?}): {e}", f.name, p.values()));
            // Summary and operations agree.
            let rot = sym
                .ops
                .iter()
                .filter(|o| matches!(o, SymmetryOp::Rotation { .. }))
                .count();
            assert!(rot <= 1);
            assert_eq!(rot == 1, sym.rotation_order() > 1);
        }
    }
}

#[test]
fn recorded_symmetry_classes() {
    let expect = [
        ("miura-ori", 2, vec![0.0, 90.0]),
        ("curved-miura", 1, vec![0.0]),
        ("sheared-curved-miura", 1, vec![]),
        ("eggbox", 1, vec![0.0]),
        ("eggbox-grid", 4, vec![90.0, 0.0]),
        ("pleats-straight", 2, vec![0.0, 90.0]),
        ("pleats-curved", 2, vec![0.0, 90.0]),
        ("sine-waves", 2, vec![90.0, 0.0]),
        ("huffman-parabolas", 1, vec![90.0]),
        ("huffman-parabolas-straight", 1, vec![90.0]),
        ("huffman-lens", 2, vec![0.0, 90.0]),
        ("curved-squares", 4, vec![]),
        ("mitani-tri-wing", 3, vec![]),
        ("mitani-tri-wing-lens", 3, vec![]),
        ("spiral-3", 3, vec![]),
        ("spiral-4", 4, vec![]),
        ("leafy-straight", 2, vec![]),
        ("leafy-curved", 2, vec![]),
    ];
    assert_eq!(expect.len(), families().len());
    for (name, order, mirrors) in expect {
        let f = family(name).unwrap();
        let s = f.symmetry(&f.defaults()).unwrap();
        assert_eq!(s.rotation_order(), order, "{name}");
        assert_eq!(s.mirror_axes_deg(), mirrors, "{name}");
    }
    let iso = family("spiral-3").unwrap();
    assert_eq!(
        iso.symmetry(&iso.defaults()).unwrap().material_class(),
        "isotropic"
    );
}

/// Symmetries a pattern must *not* have: the checker finds them broken.
#[test]
fn broken_symmetries_are_detected() {
    let gen_ = |name: &str| {
        let f = family(name).unwrap();
        f.generate_with_symmetry(&f.defaults()).unwrap()
    };
    // Shearing removes the curved Miura's mirror along the row line.
    let (curved, sym) = gen_("curved-miura");
    let SymmetryOp::Mirror { point, .. } = sym.ops[0] else {
        panic!()
    };
    let (sheared, _) = gen_("sheared-curved-miura");
    check_op(&curved, &ops::Affine::mirror(point, 0.0, 0.0), SYM_TOL).unwrap();
    assert!(check_op(&sheared, &ops::Affine::mirror(point, 0.0, 0.0), SYM_TOL).is_err());
    // The bowed zigzags remove the Miura rotation.
    let (miura, msym) = gen_("miura-ori");
    let SymmetryOp::Rotation { center, .. } = msym.ops[0] else {
        panic!()
    };
    let half_turn = ops::Affine::rotation(center, std::f64::consts::PI);
    check_op(&miura, &half_turn, SYM_TOL).unwrap();
    assert!(check_op(&curved, &half_turn, SYM_TOL).is_err());
    // A four-fold rotation of the Miura cell, or its rotation with M and V swapped, fails.
    let quarter = ops::Affine::rotation(center, std::f64::consts::FRAC_PI_2);
    assert!(check_op(&miura, &quarter, SYM_TOL).is_err());
    // Flipping one row segment (lower-0: V -> M) breaks the half-turn, which maps it onto a
    // V segment of the upper row.
    let mut swapped = miura.clone();
    assert_eq!(swapped.creases[2].id.as_deref(), Some("lower-0"));
    swapped.creases[2].assignment = crate::pattern::Assignment::Mountain;
    assert!(check_op(&swapped, &half_turn, SYM_TOL).is_err());
    // The three-fold patterns have no mirror along the honeycomb edge / lattice axes, and no
    // six-fold rotation.
    for name in ["mitani-tri-wing", "spiral-3"] {
        let (p, s) = gen_(name);
        let SymmetryOp::Rotation { center, .. } = s.ops[0] else {
            panic!()
        };
        for ang in [0.0, 30.0, 60.0, 90.0] {
            assert!(check_op(&p, &ops::Affine::mirror(center, ang, 0.0), SYM_TOL).is_err());
        }
        let sixth = ops::Affine::rotation(center, std::f64::consts::PI / 3.0);
        assert!(check_op(&p, &sixth, SYM_TOL).is_err(), "{name}");
    }
    // The spirals and curved squares are chiral.
    for name in ["spiral-4", "curved-squares"] {
        let (p, s) = gen_(name);
        let SymmetryOp::Rotation { center, .. } = s.ops[0] else {
            panic!()
        };
        for ang in [0.0, 45.0, 90.0, 135.0] {
            assert!(check_op(&p, &ops::Affine::mirror(center, ang, 0.0), SYM_TOL).is_err());
        }
    }
}

fn same_creases(a: &Pattern, b: &Pattern, tol: f64) -> Result<(), String> {
    let pts = |c: &CreaseCurve| -> Vec<DVec2> {
        match c {
            CreaseCurve::Segment { from, to } => vec![*from, *to],
            CreaseCurve::CubicBezier { points } => points.to_vec(),
            CreaseCurve::Polyline { points } => points.clone(),
        }
    };
    if a.creases.len() != b.creases.len() {
        return Err(format!(
            "{} vs {} creases",
            a.creases.len(),
            b.creases.len()
        ));
    }
    for (i, (x, y)) in a.creases.iter().zip(&b.creases).enumerate() {
        let (px, py) = (pts(&x.curve), pts(&y.curve));
        let same_kind = std::mem::discriminant(&x.curve) == std::mem::discriminant(&y.curve);
        if x.assignment != y.assignment || !same_kind || px.len() != py.len() {
            return Err(format!("crease {i} differs: {x:?} vs {y:?}"));
        }
        for (p, q) in px.iter().zip(&py) {
            if (*p - *q).length() > tol {
                return Err(format!("crease {i}: point {p} vs {q}"));
            }
        }
    }
    Ok(())
}

#[test]
fn miura_and_pleat_defaults_reproduce_the_hand_written_files() {
    for (family_name, file) in [
        ("miura-ori", "miura.toml"),
        ("pleats-straight", "pleat.toml"),
    ] {
        let f = family(family_name).unwrap();
        let g = f.generate(&f.defaults()).unwrap();
        let hand = Pattern::load(patterns_dir().join(file)).unwrap();
        assert_eq!(g.lattice, hand.lattice, "{file}");
        // The hand-written files order their creases differently; compare as sets.
        for c in &hand.creases {
            let found = g.creases.iter().any(|d| {
                d.assignment == c.assignment
                    && same_creases(
                        &pattern_with(&g, d.clone()),
                        &pattern_with(&g, c.clone()),
                        1e-15,
                    )
                    .is_ok()
            });
            assert!(found, "{file}: no generated crease matches {c:?}");
        }
        assert_eq!(g.creases.len(), hand.creases.len());
    }
}

fn pattern_with(p: &Pattern, c: crate::pattern::Crease) -> Pattern {
    let mut q = p.clone();
    q.creases = vec![c];
    q
}

/// The pattern a shipped file must hold.
fn shipped(stem: &str, fam: &str, over: &[(&str, f64)]) -> Pattern {
    let f = family(fam).unwrap();
    let mut p = f.generate(&f.params(over).unwrap()).unwrap();
    p.name = stem.to_owned();
    p
}

#[test]
fn shipped_pattern_files_match_their_generators() {
    for (stem, fam, over) in shipped_files() {
        let want = shipped(stem, fam, &over);
        let path = patterns_dir().join(format!("{stem}.toml"));
        let got = Pattern::load(&path).unwrap_or_else(|e| {
            panic!(
                "{e}\n(regenerate with `cargo test --lib regenerate_pattern_files -- --ignored`)"
            )
        });
        assert_eq!(got.name, want.name, "{stem}");
        assert_eq!(got.description, want.description, "{stem}");
        assert_eq!(got.lattice, want.lattice, "{stem}");
        assert_eq!(got.mesh, want.mesh, "{stem}");
        assert_eq!(got.material, want.material, "{stem}");
        same_creases(&got, &want, 1e-12 * want.cell_scale()).unwrap_or_else(|e| {
            panic!("{stem}: {e}\n(regenerate with `cargo test --lib regenerate_pattern_files -- --ignored`)")
        });
    }
}

/// Rewrites the shipped pattern files from the generators.
#[test]
#[ignore = "writes patterns/*.toml; run on purpose"]
fn regenerate_pattern_files() {
    for (stem, fam, over) in shipped_files() {
        let p = shipped(stem, fam, &over);
        p.save(patterns_dir().join(format!("{stem}.toml"))).unwrap();
    }
}

/// Detection on the generated patterns finds at least the group the generator records (the
/// recorded operations are generators; detection may find more, e.g. mirrors), and nothing on
/// the sheared curved Miura.
#[test]
fn detected_symmetry_contains_the_recorded_one() {
    use crate::pattern::symmetry::{DETECT_REL_TOL, detect};
    for f in families() {
        let (pat, sym) = f.generate_with_symmetry(&f.defaults()).unwrap();
        let recorded = sym.group(&pat.lattice).unwrap();
        let found = detect(&pat, DETECT_REL_TOL);
        println!(
            "{:28} recorded order {:2}, detected order {:2}: {}",
            f.name,
            recorded.order(),
            found.group.order(),
            found.symmetry
        );
        for e in &recorded.elements {
            assert!(
                found.group.index_of(e).is_some(),
                "{}: recorded {:?} not detected",
                f.name,
                recorded.describe(e)
            );
        }
        // Everything detected holds at the library's tight tolerance.
        check_symmetry(&pat, &found.symmetry, SYM_TOL)
            .unwrap_or_else(|e| panic!("{}: detected {e}", f.name));
    }
    let f = family("sheared-curved-miura").unwrap();
    let pat = f.generate(&f.defaults()).unwrap();
    assert_eq!(detect(&pat, DETECT_REL_TOL).group.order(), 1);
}
