//! `foldmat pattern`: list, write (and read back), and clear errors on bad input.

use foldmat::pattern::Pattern;

use crate::common::{foldmat, scratch_dir};

#[test]
fn list_shows_every_family_with_parameters_and_symmetry() {
    let out = foldmat(&["pattern", "--list"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    for f in foldmat::library::families() {
        assert!(text.contains(&format!("{}\n", f.name)), "{}", f.name);
    }
    assert!(
        text.contains("--param gamma = 60 deg in [35, 85]"),
        "{text}"
    );
    assert!(
        text.contains("symmetry: 3-fold rotation, no mirror (isotropic)"),
        "{text}"
    );
    assert!(
        text.contains("symmetry: 4-fold rotation, no mirror (tetragonal)"),
        "{text}"
    );
}

#[test]
fn writes_a_pattern_that_loads_back_with_the_given_parameter() {
    let dir = scratch_dir("lib");
    let file = dir.join("s.toml");
    let out = foldmat(&[
        "pattern",
        "sine-waves",
        "--param",
        "amplitude=0.002",
        "--param",
        "wavelength=0.03",
        "-o",
        file.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let msg = String::from_utf8_lossy(&out.stdout);
    assert!(
        msg.contains("amplitude = 0.002 m") && msg.contains("vertices"),
        "{msg}"
    );
    let p = Pattern::load(&file).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(p.name, "sine-waves");
    assert!((p.lattice.a.x - 0.03).abs() < 1e-15);
    let ys: Vec<f64> = p
        .creases
        .iter()
        .map(|c| c.curve.start().y.max(c.curve.end().y))
        .collect();
    let top = ys.iter().cloned().fold(f64::MIN, f64::max);
    // The valley row sits at 1.5 spacing = 7.5 mm; its crest is 2 mm above.
    assert!((top - 0.0095).abs() < 1e-12, "{top}");
}

#[test]
fn bad_family_parameter_or_value_fails_listing_the_choices() {
    let out = foldmat(&["pattern", "miura"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown pattern family \"miura\"") && err.contains("miura-ori"),
        "{err}"
    );

    let out = foldmat(&["pattern", "miura-ori", "--param", "gama=50"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown parameter \"gama\"") && err.contains("gamma in [35, 85] deg"),
        "{err}"
    );

    let out = foldmat(&["pattern", "miura-ori", "--param", "gamma=95"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("gamma = 95 is out of range [35, 85] deg"),
        "{err}"
    );

    let out = foldmat(&["pattern", "miura-ori", "--param", "gamma"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("expected NAME=VALUE"));
}

#[test]
fn shipped_library_files_load_and_mesh() {
    for (stem, _, _) in foldmat::library::shipped_files() {
        let path = format!("patterns/{stem}.toml");
        let out = foldmat(&["mesh", &path, "--json"]);
        assert!(
            out.status.success(),
            "{stem}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let n = v["mesh"]["vertices"].as_u64().unwrap();
        assert!((900..=3200).contains(&n), "{stem}: {n} vertices");
    }
}

/// The classic egg-box is not developable; pressed into shape (the flat grid lifted onto the
/// egg-box surface, the formed shape stress free by the full reset) it is the positive-Poisson
/// classic: its in-plane Poisson ratio is positive in every direction, its bending Poisson
/// ratio negative (synclastic), and the creases are folded as assigned.
#[test]
fn pressed_eggbox_has_a_positive_in_plane_poisson_ratio() {
    use foldmat::analysis::{AnalysisSettings, analyze_stiffness};
    use foldmat::homogenize::{HomogenizeSettings, PlasticReset, homogenize};
    use foldmat::library::eggbox_grid::pressed_state;
    use foldmat::mesh::mesh_pattern;
    use foldmat::shell::energy::edge_angles;

    let family = foldmat::library::family("eggbox-grid").unwrap();
    let mut pattern = family.generate(&family.defaults()).unwrap();
    pattern.mesh.target_edge_length = 1e-3;
    let side = 0.01;
    let (mesh, _) = mesh_pattern(&pattern).unwrap();
    let state = pressed_state(
        &mesh,
        side,
        foldmat::library::eggbox_grid::PRESS_DEPTH_PER_SIDE * side,
    );
    let angles = edge_angles(&mesh, &state).unwrap();
    for (e, edge) in mesh.edges.iter().enumerate() {
        if let Some(c) = edge.crease {
            assert!(
                angles[e] * c.assignment.sign() > 0.1,
                "crease edge {e}: angle {} vs {:?}",
                angles[e],
                c.assignment
            );
        }
    }
    let h = homogenize(
        &mesh,
        &pattern.material,
        &state,
        &HomogenizeSettings {
            reset: PlasticReset::Full,
            ..HomogenizeSettings::default()
        },
    )
    .unwrap();
    let a = analyze_stiffness(&h.stiffness, &AnalysisSettings::default()).unwrap();
    // Measured: nu_mem = +0.95 along the crease lines (A12 / A22 of a near-mechanism; the rigid
    // egg-box has +1), -0.56 along the diagonals; nu_bend = -0.95 along the lines (synclastic),
    // the opposite signs of the Miura-ori (nu_mem < 0 everywhere, nu_bend > 0).
    let s = &a.summary;
    let along_lines = |deg: f64| {
        let r = deg.rem_euclid(90.0);
        r.min(90.0 - r) < 1.0
    };
    assert!(s.membrane_poisson_max.value > 0.5, "{s:?}");
    assert!(along_lines(s.membrane_poisson_max.alpha_deg), "{s:?}");
    assert!(s.bending_poisson_min.value < -0.5, "{s:?}");
    assert!(along_lines(s.bending_poisson_min.alpha_deg), "{s:?}");
    assert_eq!(
        a.membrane_symmetry.class,
        foldmat::analysis::symmetry::SymmetryClass::Tetragonal,
        "{:?}",
        a.membrane_symmetry
    );
}

/// `foldmat pattern eggbox-grid --pressed-state` writes a state that `foldmat analyze` reads
/// back as the positive-Poisson egg-box (the auto reset takes the formed shape as stress free);
/// other families refuse the option and say which family has it.
#[test]
fn pressed_state_command_round_trip() {
    let dir = scratch_dir("press");
    let toml = dir.join("egg.toml");
    let state = dir.join("egg.state.json");
    let out = foldmat(&[
        "pattern",
        "eggbox-grid",
        "-o",
        toml.to_str().unwrap(),
        "--pressed-state",
        state.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let analysed = foldmat(&["analyze", state.to_str().unwrap(), "--json"]);
    assert!(
        analysed.status.success(),
        "{}",
        String::from_utf8_lossy(&analysed.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&analysed.stdout).unwrap();
    let nu_max = v["summary"]["membrane_poisson_max"]["value"]
        .as_f64()
        .unwrap();
    assert!(nu_max > 0.5, "{v}");

    let refused = foldmat(&[
        "pattern",
        "miura-ori",
        "--pressed-state",
        dir.join("m.json").to_str().unwrap(),
    ]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("eggbox-grid"), "{err}");
}
