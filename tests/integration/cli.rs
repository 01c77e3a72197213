//! The `foldmat` binary: JSON schema of `homogenize --json`, and clear errors on bad input.

use crate::common::{foldmat, scratch_dir};

#[test]
fn homogenize_json_has_the_documented_fields() {
    let out = foldmat(&["homogenize", "patterns/flat.toml", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "A",
        "B",
        "D",
        "K",
        "reference_plane_z",
        "cell_area",
        "mesh",
        "material",
        "timings_s",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    // A flat sheet is stress free: the auto reset keeps the paper's creases-only reset.
    assert_eq!(v["plastic_reset"]["applied"], "creases-only", "{v}");
    assert!(v["plastic_reset"]["fallback_reason"].is_null());
    let a = v["A"].as_array().unwrap();
    assert_eq!(a.len(), 3);
    let k = v["K"].as_array().unwrap();
    assert_eq!(k.len(), 6);
    // A11 = E h / (1 - nu^2) for the default material.
    let a11 = a[0][0].as_f64().unwrap();
    let want = 3e9 * 1.5e-4 / (1.0 - 0.09);
    assert!((a11 / want - 1.0).abs() < 1e-9, "{a11} vs {want}");
    assert!(v["mesh"]["vertices"].as_u64().unwrap() > 100);
    assert!((v["cell_area"].as_f64().unwrap() - 4e-4).abs() < 1e-15);
}

#[test]
fn bad_pattern_file_fails_with_a_message_naming_the_file_and_line() {
    let dir = scratch_dir("cli");
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"x\"\n[lattice]\na = [0.02, 0.0]\nb = [0.0, 0.02]\nwobble = 3\n",
    )
    .unwrap();
    let out = foldmat(&["homogenize", bad.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml") && err.contains("wobble"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn unknown_input_kind_is_rejected() {
    let out = foldmat(&["homogenize", "README.md"]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("expected a pattern (.toml) or a cell state (.json)")
    );
}

#[test]
fn mesh_command_reports_counts_and_writes_obj() {
    let dir = scratch_dir("mesh");
    let obj = dir.join("cell.obj");
    let tiled = dir.join("tiled.obj");
    let out = foldmat(&[
        "mesh",
        "patterns/miura.toml",
        "--obj",
        obj.to_str().unwrap(),
        "--tiled-obj",
        tiled.to_str().unwrap(),
        "--tiles",
        "2",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["mesh"]["crease_edges"].as_u64().unwrap() > 0);
    let cell = std::fs::read_to_string(&obj).unwrap();
    let patch = std::fs::read_to_string(&tiled).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let faces = |s: &str| s.lines().filter(|l| l.starts_with("f ")).count();
    assert_eq!(faces(&patch), 4 * faces(&cell));
}

#[test]
fn analyze_reads_states_and_stiffness_json_and_plots() {
    let dir = scratch_dir("analyze");
    // A hand-folded zigzag state: centrosymmetric, B vanishes, A and D orthotropic.
    let state = crate::fixtures::pleat_zigzag(0.02, 60.0, 8).unwrap();
    let state_path = dir.join("zigzag.json");
    state.save(&state_path).unwrap();
    let png = dir.join("zigzag.png");
    let out = foldmat(&[
        "analyze",
        state_path.to_str().unwrap(),
        "--json",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["centrosymmetry"]["centrosymmetric"], true);
    assert_eq!(v["coupling"]["vanishes"], true);
    assert_eq!(v["symmetry"]["A"]["class"], "orthotropic");
    for key in ["k_mem", "k_bend", "nu_mem", "nu_bend", "eta", "alpha_deg"] {
        assert_eq!(v["profiles"][key].as_array().unwrap().len(), 360, "{key}");
    }
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    // The flat sheet's stiffness from homogenize --json: isotropic, nu = 0.3 everywhere.
    let k = foldmat(&["homogenize", "patterns/flat.toml", "--json"]);
    let k_path = dir.join("flat-k.json");
    std::fs::write(&k_path, &k.stdout).unwrap();
    let out = foldmat(&["analyze", k_path.to_str().unwrap(), "--json"]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["symmetry"]["A"]["class"], "isotropic");
    for nu in v["profiles"]["nu_mem"].as_array().unwrap() {
        assert!((nu.as_f64().unwrap() - 0.3).abs() < 1e-9);
    }
    assert!(v["centrosymmetry"].is_null());
}

/// Without the `rerun` feature, `--rerun` is a warning that says how to get it, not an error.
#[cfg(not(feature = "rerun"))]
#[test]
fn rerun_flag_without_the_feature_warns_and_runs() {
    let dir = std::env::temp_dir().join(format!("foldmat-norerun-{}", std::process::id()));
    let out = foldmat(&[
        "fold",
        "patterns/pleat.toml",
        "--steps",
        "1",
        "--quiet",
        "-o",
        dir.to_str().unwrap(),
        "--rerun",
        "unused.rrd",
    ]);
    std::fs::remove_dir_all(&dir).ok();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("foldmat was built without the rerun feature"),
        "{stderr}"
    );
    assert!(!std::path::Path::new("unused.rrd").exists());
}

/// The leafy (straight) design keeps facet stress after the creases-only reset, enough to make
/// K indefinite even on a coarse mesh at 20 deg: `--reset auto` (the default) must take the
/// full reset, say why, and analyse a positive definite K; `--reset creases-only` must stop
/// with the analysis error and the hint.
#[test]
fn auto_reset_takes_the_full_reset_for_a_stressed_cell() {
    let common = [
        "run",
        "patterns/leafy-straight.toml",
        "--edge-length",
        "0.0016",
        "--magnitude",
        "20",
        "--quiet",
    ];
    let out = foldmat(&[&common[..], &["--json"]].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stiffness"]["plastic_reset"]["applied"], "full");
    let why = v["stiffness"]["plastic_reset"]["fallback_reason"]
        .as_str()
        .unwrap();
    assert!(why.contains("facets keep stress"), "{why}");
    assert!(
        v["stiffness"]["plastic_reset"]["residual_energy_J"]
            .as_f64()
            .unwrap()
            .abs()
            < 1e-12,
        "the full reset leaves the cell stress free: {v}"
    );
    assert!(v.get("analysis_error").is_none(), "{v}");
    assert!(v["summary"].is_object(), "{v}");

    let strict = foldmat(&[&common[..], &["--reset", "creases-only"]].concat());
    assert!(!strict.status.success());
    let err = String::from_utf8_lossy(&strict.stderr);
    assert!(err.contains("not positive definite"), "{err}");
    assert!(err.contains("--reset auto"), "{err}");
    let text = String::from_utf8_lossy(&strict.stdout);
    assert!(text.contains("plastic reset: creases-only"), "{text}");
}

/// `sweep --rerun` without the feature: one warning, and the sweep's CSV is written.
#[cfg(not(feature = "rerun"))]
#[test]
fn sweep_rerun_flag_without_the_feature_warns_and_sweeps() {
    let dir = std::env::temp_dir().join(format!("foldmat-norerun-sweep-{}", std::process::id()));
    let out = foldmat(&[
        "sweep",
        "patterns/pleat.toml",
        "--magnitude",
        "2:4:2",
        "--quiet",
        "-o",
        dir.to_str().unwrap(),
        "--rerun-connect",
    ]);
    let csv = dir.join("pleat-sweep-fold_magnitude_deg.csv");
    let wrote = csv.exists();
    std::fs::remove_dir_all(&dir).ok();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(stderr.matches("warning").count(), 1, "{stderr}");
    assert!(stderr.contains("--features rerun"), "{stderr}");
    assert!(wrote, "no CSV");
}

/// `foldmat sheet` on the uncreased pattern (no fold): both models, JSON keys of issue 15, and
/// the files of `-o`.
#[test]
fn sheet_command_writes_meshes_overlay_and_json() {
    let dir = std::env::temp_dir().join(format!("foldmat-sheet-cli-{}", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_foldmat"))
        .args([
            "sheet",
            concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/flat.toml"),
        ])
        .args([
            "--edge-length",
            "4e-3",
            "--tiles",
            "2x2",
            "--load",
            "bend:0:20",
        ])
        .args([
            "--load-steps",
            "2",
            "--plate-triangles",
            "200",
            "--json",
            "--quiet",
            "-o",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for model in ["native", "homogenized"] {
        for key in [
            "orthogonal_curvature",
            "step_time_s",
            "newton_steps",
            "energy_J",
        ] {
            assert!(v[model][key].is_number(), "{model}.{key}: {v}");
        }
    }
    assert!(v["rms_distance_over_size"].as_f64().unwrap() < 1e-2);
    assert_eq!(v["tiles"], "2x2");
    assert_eq!(v["load"], "bend:0:20");
    for f in [
        "native.obj",
        "native.ply",
        "homogenized.obj",
        "homogenized.ply",
        "overlay.png",
        "sheet.json",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    // One model only: the other and the comparison are null; a bad load is refused.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_foldmat"))
        .args([
            "sheet",
            concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/flat.toml"),
        ])
        .args([
            "--edge-length",
            "4e-3",
            "--tiles",
            "2x2",
            "--load",
            "stretch:0:0.01",
        ])
        .args([
            "--homogenized",
            "--plate-triangles",
            "200",
            "--json",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["native"].is_null() && v["rms_distance_over_size"].is_null());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_foldmat"))
        .args([
            "sheet",
            concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/flat.toml"),
        ])
        .args(["--load", "bend:0"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("bend:ANGLE:DEG"));
}
