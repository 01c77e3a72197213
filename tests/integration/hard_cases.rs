//! Hard cases (issue 16): each converges or gives a typed error that names the cause.
//! The expensive ones are `#[ignore]`d (`cargo test --release --test integration hard_cases
//! -- --ignored`).

use foldmat::analysis::AnalysisSettings;
use foldmat::mesh::{MeshingError, mesh_pattern, mesh_pattern_within};
use foldmat::pattern::{Pattern, PatternError};
use foldmat::pipeline::{self, PipelineError, RunSettings};
use foldmat::shell::config::CellConfig;

use crate::common::foldmat;

fn shipped(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/patterns/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// A 2 cm square cell with edge length `h`, minimum angle `angle` and the given creases.
fn cell(h: f64, angle: f64, creases: &str) -> String {
    format!(
        "name = \"hard\"\n[lattice]\na = [0.02, 0.0]\nb = [0.0, 0.02]\n[mesh]\ntarget_edge_length = {h}\nmin_angle_deg = {angle}\n{creases}"
    )
}

fn crease(a: &str, id: &str, curve: &str) -> String {
    format!("[[crease]]\nid = \"{id}\"\nassignment = \"{a}\"\n{curve}\n")
}

/// The pleat's two creases, the mountain one at x = `xm`.
fn pleat_at(xm: f64) -> String {
    crease("M", "m", &format!("segment = [[{xm}, 0.0], [{xm}, 0.02]]"))
        + &crease("V", "v", "segment = [[0.015, 0.0], [0.015, 0.02]]")
}

/// Homogenizes the flat cell of `p`: K must be finite and positive definite.
fn flat_k(p: &Pattern) -> foldmat::PlateStiffness {
    let (mesh, _) = mesh_pattern(p).unwrap();
    let s = RunSettings::default();
    let h = pipeline::homogenize(&mesh, &p.material, &CellConfig::flat(&mesh), &s).unwrap();
    let k = h.stiffness;
    assert!(k.k.iter().flatten().all(|x| x.is_finite()));
    let an = foldmat::analysis::analyze_stiffness(&k, &AnalysisSettings::default()).unwrap();
    assert_eq!(an.first_non_finite(), None);
    k
}

#[test]
fn a_crease_a_millionth_of_the_cell_from_the_boundary_is_refused_with_the_gap() {
    // 1e-6 L from the side x = 0: it meshed with a 0.02 degree triangle before.
    let e = Pattern::from_toml_str(&cell(1e-3, 25.0, &pleat_at(2e-8)), "near.toml").unwrap_err();
    match &e {
        PatternError::NearBoundary { crease, gap, .. } => {
            assert_eq!(crease.index, 0);
            assert!((gap - 2e-8).abs() < 1e-12, "{gap}");
        }
        other => panic!("{other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("near.toml") && msg.contains("crease[0] (id \"m\")"),
        "{msg}"
    );
    assert!(msg.contains("2.000e-8 m from the cell boundary"), "{msg}");
    // 1e-3 L: it passes validation, but the mesher cannot refine the gap away and says so
    // (a 1.15 degree triangle before), naming the crease, the boundary and the gap.
    let p = Pattern::from_toml_str(&cell(1e-3, 25.0, &pleat_at(2e-5)), "near.toml").unwrap();
    let e = mesh_pattern(&p).unwrap_err();
    match &e {
        MeshingError::Sliver { angle_deg, gap, .. } => {
            assert!(*angle_deg < 2.5, "{angle_deg}");
            assert!((gap - 2e-5).abs() < 1e-6, "{gap}");
        }
        other => panic!("{other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("crease[0] (id \"m\") and the cell boundary"),
        "{msg}"
    );
    // On the boundary it is fine (a crease along the side), and so is a gap the mesher can
    // grade to.
    for x in [0.0, 2e-4] {
        let p = Pattern::from_toml_str(&cell(1e-3, 25.0, &pleat_at(x)), "ok.toml").unwrap();
        let (_, q) = mesh_pattern(&p).unwrap();
        assert!(q.min_angle_deg > 10.0, "x = {x}: {q:?}");
    }
}

#[test]
fn a_five_degree_minimum_angle_meshes_and_homogenizes() {
    let p = Pattern::from_toml_str(&cell(1e-3, 5.0, &pleat_at(0.005)), "a5.toml").unwrap();
    let (mesh, q) = mesh_pattern(&p).unwrap();
    assert!(q.min_angle_deg >= 4.0, "{q:?}");
    assert!(mesh.vertex_count() > 100);
    flat_k(&p);
}

#[test]
fn a_one_degree_crease_intersection_meshes_and_homogenizes() {
    // A crease leaving the mountain line at 1 degree, ending on a horizontal crease.
    let dx = 0.018 * 1f64.to_radians().tan();
    let creases = pleat_at(0.005)
        + &crease("M", "h", "segment = [[0.0, 0.019], [0.02, 0.019]]")
        + &crease(
            "V",
            "slant",
            &format!("segment = [[0.005, 0.001], [{}, 0.019]]", 0.005 + dx),
        );
    let p = Pattern::from_toml_str(&cell(1e-3, 25.0, &creases), "one-degree.toml").unwrap();
    let (_, q) = mesh_pattern(&p).unwrap();
    // The input angle stays (it cannot be refined away); no sliver below it.
    assert!(q.min_angle_deg > 0.9 && q.min_angle_deg < 1.1, "{q:?}");
    flat_k(&p);
}

#[test]
fn a_thick_sheet_h_over_l_one_tenth_homogenizes() {
    let mut p = Pattern::from_toml_str(&shipped("pleat"), "pleat.toml").unwrap();
    p.material.thickness = 0.1 * p.cell_scale();
    p.validate("thick.toml").unwrap();
    let k = flat_k(&p);
    // Flat sheet: D / A = h^2 / 12 on the diagonal, in the direction the creases run (y: the
    // hinges do not rotate there; across them the physical hinges soften D).
    let ratio = k.d()[1][1] / k.a()[1][1];
    let h = p.material.thickness;
    assert!((ratio / (h * h / 12.0) - 1.0).abs() < 0.3, "{ratio}");
}

#[test]
fn a_million_vertex_request_is_refused_at_once() {
    let mut p = Pattern::from_toml_str(&shipped("pleat"), "pleat.toml").unwrap();
    p.mesh.target_edge_length = (1.75 * 4e-4 / 1e6f64).sqrt();
    let e = mesh_pattern_within(&p, foldmat::mesh::DEFAULT_MAX_VERTICES).unwrap_err();
    assert!(
        matches!(e, MeshingError::VertexBudget { vertices, .. } if vertices >= 999_000),
        "{e:?}"
    );
    // The command line says how to raise it.
    let out = foldmat(&["mesh", "patterns/pleat.toml", "--edge-length", "2.6e-5"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("patterns/pleat.toml") && err.contains("--max-vertices"),
        "{err}"
    );
}

#[test]
fn a_very_thin_sheet_folds_or_says_why_not() {
    // h / L = 1e-5: membrane stiffer than bending by (L / h)^2 = 1e10.
    let mut p = Pattern::from_toml_str(&shipped("pleat"), "pleat.toml").unwrap();
    p.material.thickness = 1e-5 * p.cell_scale();
    p.mesh.target_edge_length = 2e-3;
    let mut s = RunSettings::default();
    s.fold.target_magnitude_deg = 5.0;
    s.fold.max_steps = 4;
    let m = pipeline::mesh(&p, &s).unwrap();
    match pipeline::fold(&m.mesh, &p.material, &s, &mut |_, _| true) {
        Ok(outcome) => assert!(outcome.last_state().is_finite()),
        Err(e) => {
            let msg = e.to_string();
            assert!(
                matches!(e, PipelineError::ThinSheet { .. }) && msg.contains("h / L"),
                "{msg}"
            );
        }
    }
}

#[test]
#[ignore = "20k vertices: a few seconds in release"]
fn a_twenty_thousand_vertex_cell_homogenizes() {
    let mut p = Pattern::from_toml_str(&shipped("miura"), "miura.toml").unwrap();
    let area = p.lattice.signed_area();
    p.mesh.target_edge_length = (1.75 * area / 20_000.0).sqrt();
    let (mesh, _) = mesh_pattern(&p).unwrap();
    assert!(mesh.vertex_count() > 15_000, "{}", mesh.vertex_count());
    flat_k(&p);
}

#[test]
#[ignore = "a long fold: 95 steps, about 7 s"]
fn the_miura_folds_to_170_degrees() {
    let out = foldmat(&[
        "run",
        "patterns/miura.toml",
        "--magnitude",
        "170",
        "--steps",
        "2000",
        "--quiet",
        "--json",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let m = v["fold"]["fold_magnitude_deg"].as_f64().unwrap();
    assert!((m - 170.0).abs() < 1.0, "{m}");
}

/// A tolerance that no mesh within the vertex budget reaches: the ladder stops before the mesh
/// the mesher would refuse and reports the target NOT met, with K and the meshes it made (it
/// used to fail with the mesher's budget error at the next level).
#[test]
fn a_ladder_that_reaches_the_vertex_budget_stops_not_met() {
    let pattern = Pattern::from_toml_str(&shipped("pleat"), "pleat.toml").unwrap();
    let mut settings = RunSettings::default();
    settings.fold.target_magnitude_deg = 10.0;
    settings.accuracy.tolerance = Some(1e-9);
    settings.mesh.max_vertices = Some(3_000);
    let run = pipeline::run_accurately(&pattern, &settings, &mut |_| true)
        .expect("a ladder within the budget is no error");
    assert_eq!(run.meets_tolerance, Some(false));
    assert!(run.levels.len() >= 3, "{:?}", run.levels);
    assert!(
        run.levels.iter().all(|l| l.vertices <= 3_000),
        "{:?}",
        run.levels
    );
    let e = run.estimate.expect("an estimate");
    assert!(e.relative.k.is_finite() && e.relative.k > 1e-9, "{e:?}");
}

/// A fold the sheet cannot follow without stretching (Origami Simulator's `scale.svg`: the tip
/// of one scale touches the crossing of its neighbours, three curved creases through one
/// point to the drawing's 10 um) stops at the step Newton cannot converge; the error keeps
/// every step before it, says the fold stopped there, and names where the membrane strain
/// peaks: at that point, at tens of percent, where the rest of the sheet strains 1e-3.
#[test]
fn a_fold_that_fails_at_a_step_keeps_the_steps_before_it_and_names_the_strain_peak() {
    use foldmat::exchange::{ImportOptions, import_drawing, read_drawing};
    use foldmat::fold::{FoldError, StopReason};
    let path = format!(
        "{}/tests/data/exchange/scale.svg",
        env!("CARGO_MANIFEST_DIR")
    );
    let d = read_drawing(std::path::Path::new(&path)).unwrap();
    let p = import_drawing(&d, &ImportOptions::default())
        .unwrap()
        .pattern;
    let mut s = RunSettings::default();
    s.mesh.edge_length = Some(4e-3);
    s.fold.step_scale = 200.0;
    s.fold.max_step_halvings = 1;
    s.fold.newton.max_iterations = 20;
    s.fold.snap_iterations = 0;
    let m = pipeline::mesh(&p, &s).unwrap();
    let err = pipeline::fold(&m.mesh, &p.material, &s, &mut |_, _| true).unwrap_err();
    let text = err.to_string();
    let PipelineError::Fold(FoldError::StepFailed {
        step,
        outcome,
        peak_strain: Some(peak),
        ..
    }) = &err
    else {
        panic!("{text}")
    };
    assert!(*step >= 2, "{text}");
    assert_eq!(outcome.steps.len(), *step, "{text}");
    assert_eq!(outcome.states.len(), *step);
    assert_eq!(outcome.stop, StopReason::StepFailed);
    assert!(outcome.time_s > 0.0);
    assert_eq!(err.partial_fold().map(|o| o.steps.len()), Some(*step));
    // The scales' junction is at (22.81, 38.10) mm of the imported cell.
    let junction = glam::DVec2::new(0.02281, 0.03810);
    assert!((peak.at - junction).length() < 1e-3, "{text}");
    let last = outcome.last_step();
    assert!(
        peak.strain > 0.05 && peak.strain >= last.strain.max * (1.0 - 1e-9),
        "{text}"
    );
    assert!(last.strain.rms < 0.01 * peak.strain, "{text}");
    assert!(text.contains("membrane strain peaks at"), "{text}");
    // The failed step's tries count in the work reported: the same fold stopped before that
    // step made at least one factorization fewer per try (two tries: the step and its half).
    let mut before = s.clone();
    before.fold.max_steps = step - 1;
    let good = pipeline::fold(&m.mesh, &p.material, &before, &mut |_, _| true).unwrap();
    assert_eq!(good.steps.len(), *step);
    assert!(
        outcome.factorizations >= good.factorizations + 2,
        "{} against {} before the failed step",
        outcome.factorizations,
        good.factorizations
    );
}

/// Origami Simulator's Huffman rectangular weave and its hinge sheet (`doc/hinges.svg`, hundreds
/// of equal flat-state mechanisms, whose crease modes needed the eigensolver's widened
/// budget): folded to 30 deg with the default settings, each reaches it or stops at a step
/// after at least five good ones, keeping them, with the error naming the strain peak. The
/// weave snaps through at 16.4 deg (its halved steps all fail there): it must reach 30 deg
/// through the long last try, with that step recorded as a snap that lowers the energy.
#[test]
#[ignore = "two folds of 70-90 s each in release"]
fn origami_simulators_hard_tessellations_fold_or_stop_with_their_steps() {
    use foldmat::exchange::{ImportOptions, import_drawing, read_drawing};
    for name in ["huffmanRectangularWeave.svg", "hinges.svg"] {
        let path = format!("{}/tests/data/exchange/{name}", env!("CARGO_MANIFEST_DIR"));
        let d = read_drawing(std::path::Path::new(&path)).unwrap();
        let p = import_drawing(&d, &ImportOptions::default())
            .unwrap()
            .pattern;
        let mut s = RunSettings::default();
        s.fold.target_magnitude_deg = 30.0;
        let m = pipeline::mesh(&p, &s).unwrap();
        match pipeline::fold(&m.mesh, &p.material, &s, &mut |_, _| true) {
            Ok(o) => {
                assert!(o.last_step().fold_magnitude_deg > 29.9, "{name}");
                if name.contains("Weave") {
                    let snap = o.snaps.first().unwrap_or_else(|| panic!("{name}: no snap"));
                    assert!(snap.to_deg > snap.from_deg + 1.0, "{snap:?}");
                    assert!(snap.energy_j[1] < 0.8 * snap.energy_j[0], "{snap:?}");
                }
            }
            Err(e) => {
                let text = e.to_string();
                let partial = e.partial_fold().unwrap_or_else(|| panic!("{name}: {text}"));
                assert!(partial.steps.len() > 5, "{name}: {text}");
                assert!(text.contains("membrane strain peaks at"), "{name}: {text}");
            }
        }
    }
}
