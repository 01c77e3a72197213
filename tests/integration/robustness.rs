//! Bad states and mechanisms get typed errors, never numbers.

use foldmat::homogenize::{HomogenizeError, HomogenizeSettings, homogenize};
use foldmat::mesh::mesh_pattern;
use foldmat::pattern::Pattern;
use foldmat::shell::config::CellConfig;

fn pleat() -> Pattern {
    Pattern::load(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/pleat.toml")).unwrap()
}

#[test]
fn free_creases_make_a_mechanism_and_homogenization_refuses() {
    // With zero-stiffness hinges the flat pleat folds along its creases at no first-order
    // cost: the fluctuation Hessian is singular and K is undefined.
    let p = pleat();
    let (mut mesh, _) = mesh_pattern(&p).unwrap();
    // Zero-stiffness hinges on every crease (the mesh's per-crease overrides; a pattern file
    // cannot ask for them).
    mesh.crease_stiffness = vec![Some(0.0); p.creases.len()];
    let settings = HomogenizeSettings {
        skip_relaxation: true,
        ..Default::default()
    };
    match homogenize(&mesh, &p.material, &CellConfig::flat(&mesh), &settings) {
        Err(HomogenizeError::Indefinite { inertia }) => {
            let msg = HomogenizeError::Indefinite { inertia }.to_string();
            assert!(msg.contains("not positive definite"), "{msg}");
        }
        other => panic!("expected an indefinite fluctuation Hessian, got {other:?}"),
    }
}

#[test]
fn non_finite_and_mismatched_states_are_rejected() {
    let p = pleat();
    let (mesh, _) = mesh_pattern(&p).unwrap();
    let mut c = CellConfig::flat(&mesh);
    c.positions[3].z = f64::NAN;
    assert!(matches!(
        homogenize(&mesh, &p.material, &c, &Default::default()),
        Err(HomogenizeError::NonFiniteState)
    ));
    let mut c = CellConfig::flat(&mesh);
    c.positions.pop();
    assert!(matches!(
        homogenize(&mesh, &p.material, &c, &Default::default()),
        Err(HomogenizeError::StateMismatch { .. })
    ));
    let mut c = CellConfig::flat(&mesh);
    c.edges = vec![0.0; 3];
    assert!(matches!(
        homogenize(&mesh, &p.material, &c, &Default::default()),
        Err(HomogenizeError::EdgeUnknownMismatch { .. })
    ));
    c.edges = vec![0.0; 2 * mesh.edges.len()];
    c.edges[1] = f64::NAN;
    assert!(matches!(
        homogenize(&mesh, &p.material, &c, &Default::default()),
        Err(HomogenizeError::NonFiniteState)
    ));
    let mut c = CellConfig::flat(&mesh);
    c.tb = c.ta * 2.0;
    assert!(matches!(
        homogenize(&mesh, &p.material, &c, &Default::default()),
        Err(HomogenizeError::DegenerateTiling { .. })
    ));
}

// ---------------------------------------------------------------------------------------
// Issue 16: every reproducer of the hostile-input run, as a regression test.
// ---------------------------------------------------------------------------------------

use foldmat::PlateStiffness;
use foldmat::analysis::{AnalysisError, AnalysisSettings, analyze_stiffness};
use foldmat::mesh::{MeshError, MeshingError, mesh_pattern_within};
use foldmat::pattern::PatternError;
use foldmat::state::{CellState, StateError};
use serde_json::Value;

use crate::common::{foldmat, scratch_dir};

/// The pleat's TOML with `from` replaced by `to` (each must occur).
fn pleat_with(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/pleat.toml"))
        .unwrap();
    assert!(text.contains(from), "{from}");
    text.replace(from, to)
}

/// A pattern on the pleat's 2 cm cell with the given crease tables.
fn cell_with(creases: &str) -> String {
    format!(
        "name = \"t\"\n[lattice]\na = [0.02, 0.0]\nb = [0.0, 0.02]\n[mesh]\ntarget_edge_length = 0.001\nmin_angle_deg = 25.0\n{creases}"
    )
}

fn pleat_state_json() -> Value {
    let p = pleat();
    let (mesh, _) = mesh_pattern(&p).unwrap();
    let s = CellState {
        pattern: None,
        pattern_path: None,
        material: p.material,
        config: CellConfig::flat(&mesh),
        mesh,
    };
    serde_json::from_str(&s.to_json()).unwrap()
}

#[test]
fn a_state_with_an_empty_mesh_is_refused_naming_the_file() {
    let mut v = pleat_state_json();
    v["mesh"]["rest_positions"] = Value::Array(vec![]);
    v["mesh"]["triangles"] = Value::Array(vec![]);
    v["mesh"]["creases"] = Value::Array(vec![]);
    v["config"]["positions"] = Value::Array(vec![]);
    let e = CellState::from_json(&v.to_string(), "empty.json").unwrap_err();
    assert!(
        matches!(
            e,
            StateError::Mesh {
                source: MeshError::Empty { .. },
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().starts_with("empty.json: "), "{e}");
    // Through the binary, `analyze` and `homogenize` (they panicked on positions[0]).
    let dir = scratch_dir("empty-state");
    let f = dir.join("empty.json");
    std::fs::write(&f, v.to_string()).unwrap();
    for cmd in ["analyze", "homogenize"] {
        let out = foldmat(&[cmd, f.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{cmd}: {err}");
        assert!(err.contains("empty.json") && err.contains("empty"), "{err}");
    }
}

#[test]
fn states_with_extreme_moduli_or_coordinates_are_refused_with_the_bound() {
    for (e, what) in [(1e300, "youngs_modulus"), (1e-300, "youngs_modulus")] {
        let mut v = pleat_state_json();
        v["material"]["youngs_modulus"] = e.into();
        let err = CellState::from_json(&v.to_string(), "s.json").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains(what) && msg.contains("must lie in"), "{msg}");
    }
    let mut v = pleat_state_json();
    v["config"]["positions"][3][2] = 1e300.into();
    let msg = CellState::from_json(&v.to_string(), "s.json")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("cell sizes"), "{msg}");
    let mut v = pleat_state_json();
    v["mesh"]["triangles"][0][0]["offset"] = serde_json::json!([2147483647, 0]);
    let msg = CellState::from_json(&v.to_string(), "s.json")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("cells away"), "{msg}");
}

/// An isotropic-ish K with A ~ 1e5 N/m, B = 0, D ~ 1e-3 N m, times `s`.
fn k_scaled(s: f64) -> PlateStiffness {
    let a = [[1e5, 0.3e5, 0.0], [0.3e5, 1.1e5, 0.0], [0.0, 0.0, 0.35e5]];
    let b = [[1.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, 0.5]];
    let d = [
        [1e-3, 0.2e-3, 0.0],
        [0.2e-3, 0.9e-3, 0.0],
        [0.0, 0.0, 0.4e-3],
    ];
    let m = |x: [[f64; 3]; 3]| x.map(|r| r.map(|v| v * s));
    PlateStiffness::from_blocks(m(a), m(b), m(d))
}

#[test]
fn k_of_huge_or_subnormal_entries_is_analysed_without_nan() {
    let settings = AnalysisSettings::default();
    let base = analyze_stiffness(&k_scaled(1.0), &settings).unwrap();
    for s in [1e295, 1e-300, 1e-306] {
        let an = analyze_stiffness(&k_scaled(s), &settings).unwrap();
        assert_eq!(an.first_non_finite(), None);
        // Stiffnesses scale with K; ratios, angles and relative deviations do not.
        let r = |x: f64, y: f64| ((x - y) / y).abs();
        assert!(
            r(
                an.summary.membrane_stiffness_max.value / s,
                base.summary.membrane_stiffness_max.value
            ) < 1e-6
        );
        assert!(
            r(
                an.summary.bending_stiffness_min.value / s,
                base.summary.bending_stiffness_min.value
            ) < 1e-6
        );
        assert!(
            r(
                an.summary.membrane_poisson_min.value,
                base.summary.membrane_poisson_min.value
            ) < 1e-9
        );
        assert!(r(an.coupling.ratio, base.coupling.ratio) < 1e-9);
        assert!(
            (an.membrane_symmetry.deviation.isotropic - base.membrane_symmetry.deviation.isotropic)
                .abs()
                < 1e-9
        );
    }
    // Non-finite and indefinite K are errors, never numbers.
    let mut k = k_scaled(1.0);
    k.k[4][4] = f64::INFINITY;
    assert_eq!(
        analyze_stiffness(&k, &settings).unwrap_err(),
        AnalysisError::NonFiniteStiffness
    );
    let mut k = k_scaled(1.0);
    k.k[0][0] = -1.0;
    assert!(matches!(
        analyze_stiffness(&k, &settings),
        Err(AnalysisError::NotPositiveDefinite { index: 0, value }) if value == -1.0
    ));
}

#[test]
fn analyze_names_the_k_file_and_prints_no_nan() {
    let dir = scratch_dir("k-files");
    let write = |name: &str, k: &PlateStiffness| {
        let f = dir.join(name);
        std::fs::write(&f, serde_json::json!({ "K": k.k }).to_string()).unwrap();
        f
    };
    for (name, s) in [("big.json", 1e295), ("tiny.json", 1e-300)] {
        let f = write(name, &k_scaled(s));
        for json in [false, true] {
            let mut args = vec!["analyze", f.to_str().unwrap()];
            if json {
                args.push("--json");
            }
            let out = foldmat(&args);
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
            if json {
                let v: Value = serde_json::from_str(&text).unwrap();
                assert!(v["summary"]["membrane_stiffness_max"]["value"].is_f64());
            }
        }
    }
    let mut k = k_scaled(1.0);
    k.k[0][0] = -1.0;
    let f = write("not-pd.json", &k);
    let out = foldmat(&["analyze", f.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("not-pd.json") && err.contains("not positive definite"),
        "{err}"
    );
}

#[test]
fn huge_coordinates_and_many_wraps_are_refused_at_once() {
    for (x, what) in [
        ("1e300", "cells of it"),
        ("1e6", "cells of it"),
        // TOML integers (hex, underscores) that wrap the crease ~ 50 000 times.
        ("0x3e8", "cells of it"),
        ("1_000", "cells of it"),
    ] {
        let text = cell_with(&format!(
            "[[crease]]\nassignment = \"M\"\nsegment = [[0.005, 0.0], [{x}, 0.02]]\n"
        ));
        let e = Pattern::from_toml_str(&text, "far.toml").unwrap_err();
        assert!(matches!(e, PatternError::OutOfRange { .. }), "{x}: {e:?}");
        assert!(e.to_string().contains(what), "{e}");
        assert!(e.to_string().starts_with("far.toml"), "{e}");
    }
}

#[test]
fn tiny_edge_lengths_are_refused_before_sampling() {
    let text = pleat_with("target_edge_length = 1.0e-3", "target_edge_length = 1e-300");
    let text = text.replace(
        "segment = [[0.015, 0.0], [0.015, 0.02]]",
        "bezier = [[0.015, 0.0], [0.016, 0.005], [0.014, 0.015], [0.015, 0.02]]",
    );
    let e = Pattern::from_toml_str(&text, "b.toml").unwrap_err();
    assert!(matches!(e, PatternError::MeshSettings { .. }), "{e:?}");
    assert!(e.to_string().contains("below 1e-5 of the cell size"), "{e}");
    // The sampler itself is bounded whatever it is asked for.
    let c = foldmat::pattern::CreaseCurve::CubicBezier {
        points: [(0.0, 0.0), (1.0, 1.0), (2.0, 0.0), (3.0, 1.0)]
            .map(|(x, y)| glam::DVec2::new(x, y)),
    };
    let (pts, _) = foldmat::pattern::geometry::sample_curve(&c, 1e-300, 1);
    assert_eq!(pts.len(), foldmat::pattern::geometry::MAX_CURVE_PIECES + 1);
}

/// A zigzag polyline of `n` points across the cell (no self-crossing), as TOML.
fn zigzag(n: usize) -> String {
    let pts: Vec<String> = (0..n)
        .map(|i| {
            let y = 0.02 * i as f64 / (n - 1) as f64;
            let x = 0.01 + if i % 2 == 0 { 0.0 } else { 0.002 };
            format!("[{x}, {y}]")
        })
        .collect();
    format!("polyline = [{}]", pts.join(", "))
}

#[test]
fn long_polylines_validate_in_near_linear_time_and_crossings_are_still_found() {
    // A closed loop of 50 000 points (the quadratic check took over a minute).
    let n = 50_000;
    let mut pts: Vec<glam::DVec2> = (0..=n)
        .map(|i| {
            let t = std::f64::consts::TAU * (i % n) as f64 / n as f64;
            glam::DVec2::new(0.01 + 0.005 * t.cos(), 0.01 + 0.005 * t.sin())
        })
        .collect();
    let mut p = Pattern {
        creases: vec![foldmat::pattern::Crease {
            id: None,
            assignment: foldmat::pattern::Assignment::Mountain,
            stiffness: None,
            curve: foldmat::pattern::CreaseCurve::Polyline {
                points: pts.clone(),
            },
        }],
        ..pleat()
    };
    p.validate("long.toml").unwrap();
    // The same loop going on across itself.
    pts.push(glam::DVec2::new(0.01, 0.01));
    p.creases[0].curve = foldmat::pattern::CreaseCurve::Polyline { points: pts };
    let e = p.validate("long.toml").unwrap_err();
    assert!(matches!(e, PatternError::SelfCrossing { .. }), "{e:?}");
    // Over the size caps: refused before any geometry.
    let text = cell_with(&format!(
        "[[crease]]\nassignment = \"M\"\n{}\n",
        zigzag(100_001)
    ));
    let e = Pattern::from_toml_str(&text, "huge.toml").unwrap_err();
    assert!(e.to_string().contains("at most 100000"), "{e}");
}

#[test]
fn vertex_budget_refuses_big_meshes_before_meshing_and_during_refinement() {
    // 2e-6 m on a 2 cm cell (refined for ever before) and a 1M-vertex request.
    for h in [2e-6, 2.6e-5] {
        let mut p = pleat();
        p.mesh.target_edge_length = h;
        let e = mesh_pattern_within(&p, 200_000).unwrap_err();
        match &e {
            MeshingError::VertexBudget { how, vertices, .. } => {
                assert_eq!(*how, "about");
                assert!(*vertices > 200_000);
            }
            other => panic!("{other:?}"),
        }
        assert!(e.to_string().contains("--max-vertices"), "{e}");
    }
    // Within the estimate but over a tight budget during refinement: 50 creases 0.4 mm
    // apart refine far below the edge length around their ends.
    let creases: String = (0..50)
        .map(|i| {
            let x = 0.0002 + 0.0004 * i as f64;
            let a = if i % 2 == 0 { "M" } else { "V" };
            format!("[[crease]]\nassignment = \"{a}\"\nsegment = [[{x}, 0.0], [{x}, 0.02]]\n")
        })
        .collect();
    let p = Pattern::from_toml_str(&cell_with(&creases), "many.toml").unwrap();
    let e = mesh_pattern_within(&p, 1_000).unwrap_err();
    assert!(matches!(e, MeshingError::VertexBudget { .. }), "{e:?}");
    // And before factorization, for meshes from files: the pipeline checks again.
    let (mesh, _) = mesh_pattern(&pleat()).unwrap();
    let mut s = foldmat::pipeline::RunSettings::default();
    s.mesh.max_vertices = Some(100);
    let e = foldmat::pipeline::homogenize(&mesh, &pleat().material, &CellConfig::flat(&mesh), &s)
        .unwrap_err();
    assert!(e.to_string().contains("over the budget of 100"), "{e}");
}

#[test]
fn two_vectors_must_have_exactly_two_entries() {
    for (from, to) in [
        ("b = [0.0, 0.02]", "b = [0.0, 0.02, 5.0]"),
        ("b = [0.0, 0.02]", "b = [0.02]"),
        (
            "segment = [[0.005, 0.0], [0.005, 0.02]]",
            "segment = [[0.005, 0.0], [0.005, 0.02, 1.0]]",
        ),
        (
            "segment = [[0.005, 0.0], [0.005, 0.02]]",
            "segment = [[0.005, 0.0], [0.005, 0.02], [0.0, 0.0]]",
        ),
    ] {
        let e = Pattern::from_toml_str(&pleat_with(from, to), "v.toml").unwrap_err();
        assert!(matches!(e, PatternError::Syntax { .. }), "{to}: {e:?}");
        assert!(e.to_string().contains("exactly"), "{e}");
    }
}

#[test]
fn a_closed_reader_ends_the_command_quietly() {
    use std::process::{Command, Stdio};
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/pleat.toml");
    for args in [
        vec!["pattern", "--list"],
        vec!["mesh", p, "--json"],
        vec!["pattern", "miura-ori"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_foldmat"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the reading end at once, as `| head -0` would.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn cli_messages_name_the_path_once_and_bad_numbers_say_the_range() {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/pleat.toml");
    let dir = scratch_dir("cli-messages");
    let missing = dir.join("no-such-folder/x.obj");
    let out = foldmat(&["mesh", p, "--obj", missing.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("no-such-folder/x.obj"), "{err}");
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
    for (args, want) in [
        (
            vec!["fold", p, "--steps", "-1"],
            "must lie in [1, 100000], got -1",
        ),
        (vec!["fold", p, "--steps", "0"], "got 0"),
        (vec!["fold", p, "--magnitude", "-5"], "(0, 180] deg, got -5"),
        (vec!["run", p, "--step-scale", "-1"], "got -1"),
        (
            vec!["mesh", p, "--tiles", "18446744073709551615"],
            "[1, 100]",
        ),
        (vec!["mesh", p, "--edge-length", "-1e-3"], "got -0.001"),
        (
            vec!["sweep", p, "--magnitude", "10:5:1000000000"],
            "at most 1000 values",
        ),
    ] {
        let out = foldmat(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("unexpected argument"), "{err}");
    }
}

#[test]
fn fold_outputs_are_one_unit_and_stale_temporaries_are_removed() {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/pleat.toml");
    let dir = scratch_dir("fold-unit");
    // A temporary of a killed run (no process has this PID), and one of a live process.
    let stale = dir.join(format!(".pleat.state.json.tmp{}-0", u32::MAX - 1));
    std::fs::write(&stale, "half").unwrap();
    let out = foldmat(&[
        "fold",
        p,
        "--magnitude",
        "5",
        "--steps",
        "3",
        "--quiet",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.contains(".tmp")), "{names:?}");
    for f in [
        "pleat.trajectory.jsonl",
        "pleat.state.json",
        "pleat.folded-3x3.obj",
    ] {
        assert!(names.iter().any(|n| n == f), "{f}: {names:?}");
    }
    // The state is renamed last.
    let text = String::from_utf8_lossy(&out.stdout);
    let wrote: Vec<&str> = text.lines().filter(|l| l.starts_with("wrote ")).collect();
    assert!(
        wrote.last().unwrap().ends_with("pleat.state.json"),
        "{wrote:?}"
    );
}
