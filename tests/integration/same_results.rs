//! Issue 14 (speed): the folded states and the stiffness K of shipped patterns agree with the
//! ones computed before the speed work (reference values computed at commit 5cf0444, whose
//! numerics are those of 913e264: AMD ordering, a factorization per Newton iteration, no
//! predictor), to the solver tolerance, and the folds still land on their target magnitude.
//!
//! The mitani-tri-wing record was recomputed after main changed the eigensolver's default shift
//! (`-1e-6 sum |H_ii| / sum M_ii` instead of the plain mean of `H_ii / M_ii`): its fold follows
//! the assignment response `(H - sigma M)^-1 J^T L s`, which depends on the shift, and moved by
//! 2.3e-5 of the cell (8.9e-4 in the folded K). With the old shift the speed work matched the
//! 5cf0444 record within 1e-9 of the cell (state) and 5e-8 (folded K) with the predictor or the
//! modified Newton on, 7e-12 and 1.5e-10 with both off. The new record is from this branch with the
//! speed levers off (no predictor, a factorization per iteration, every refinement step; AMD,
//! the case being below the nested-dissection threshold). Issue 18 made the assignment response
//! the static `H^-1 J^T L s` where `H` has no mechanism (the shifted one depends on the gauge);
//! the tri-wing's fold moved by 2.0e-5 of the cell (7.0e-4 in the folded K), and its record was
//! rewritten with the default settings (the other four records are unchanged).
//!
//! `FOLDMAT_WRITE_SAME_RESULTS=1 cargo test --test integration same_results` rewrites
//! `tests/data/same_results.json` from the code it runs (only for a deliberate change of
//! results).

use foldmat::pattern::Pattern;
use foldmat::pipeline::{self, RunSettings};
use foldmat::shell::config::CellConfig;
use foldmat::shell::energy::BendingModel;
use serde::{Deserialize, Serialize};

/// One fold + homogenization case.
struct Case {
    pattern: &'static str,
    edge: f64,
    target_deg: f64,
    bending: BendingModel,
}

/// Miura-ori below and above the nested-dissection threshold (2,000 unknowns), with each
/// bending operator folding, and two curved patterns.
const CASES: [Case; 5] = [
    Case {
        pattern: "miura",
        edge: 1.5e-3,
        target_deg: 40.0,
        bending: BendingModel::Paper,
    },
    Case {
        pattern: "miura",
        edge: 7.8e-4,
        target_deg: 20.0,
        bending: BendingModel::Paper,
    },
    Case {
        pattern: "miura",
        edge: 1.5e-3,
        target_deg: 20.0,
        bending: BendingModel::Midedge,
    },
    Case {
        pattern: "curved-pleat",
        edge: 1.5e-3,
        target_deg: 30.0,
        bending: BendingModel::Paper,
    },
    Case {
        pattern: "mitani-tri-wing",
        edge: 2.0e-3,
        target_deg: 20.0,
        bending: BendingModel::Paper,
    },
];

/// What a case computes.
#[derive(Serialize, Deserialize)]
struct Record {
    pattern: String,
    bending: String,
    edge: f64,
    steps: usize,
    magnitude_deg: f64,
    state: CellConfig,
    k_flat: [[f64; 6]; 6],
    k_folded: [[f64; 6]; 6],
}

/// Runs a case with the default settings, the fold's Newton tolerance divided by `tighten`.
fn run(case: &Case, tighten: f64) -> Record {
    let p = Pattern::load(format!(
        "{}/patterns/{}.toml",
        env!("CARGO_MANIFEST_DIR"),
        case.pattern
    ))
    .unwrap();
    let mut s = RunSettings::default();
    // Uniform meshes, as the reference was computed on (the shipped Miura-ori is graded now).
    s.mesh.edge_length = Some(case.edge);
    s.mesh.crease_refinement = Some(1.0);
    s.mesh.vertex_refinement = Some(1.0);
    // The records were computed on the Delaunay mesher's meshes (before symmetric meshes).
    s.mesh.no_symmetric_mesh = true;
    s.fold.target_magnitude_deg = case.target_deg;
    s.fold.bending = case.bending;
    s.fold.newton.gradient_tolerance /= tighten;
    let mesh = pipeline::mesh(&p, &s).unwrap().mesh;
    let out = pipeline::fold(&mesh, &p.material, &s, &mut |_, _| true).unwrap();
    let k = |state: &CellConfig| {
        pipeline::homogenize(&mesh, &p.material, state, &s)
            .unwrap()
            .stiffness
            .k
    };
    Record {
        pattern: case.pattern.into(),
        bending: case.bending.name().into(),
        edge: case.edge,
        steps: out.steps.len() - 1,
        magnitude_deg: out.last_step().fold_magnitude_deg,
        state: out.last_state().clone(),
        k_flat: k(&CellConfig::flat(&mesh)),
        k_folded: k(out.last_state()),
    }
}

/// Largest relative difference of the A, B and D blocks of two stiffness matrices, each block
/// measured against its own largest entry (B against A's and D's scale when it is ~0).
fn k_difference(a: &[[f64; 6]; 6], b: &[[f64; 6]; 6]) -> f64 {
    let block = |k: &[[f64; 6]; 6], r: usize, c: usize| -> Vec<f64> {
        (0..3)
            .flat_map(|i| (0..3).map(move |j| k[r + i][c + j]))
            .collect()
    };
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let scale_a = max_abs(&block(a, 0, 0));
    let scale_d = max_abs(&block(a, 3, 3));
    let mut worst = 0.0f64;
    for (r, c, scale) in [
        (0, 0, scale_a),
        (3, 3, scale_d),
        (0, 3, (scale_a * scale_d).sqrt()),
    ] {
        let (x, y) = (block(a, r, c), block(b, r, c));
        let diff = x
            .iter()
            .zip(&y)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        worst = worst.max(diff / scale);
    }
    worst
}

/// Differences between two records: fold magnitude \[deg\], state (largest vertex or tiling
/// vector displacement over the cell size), flat K and folded K (largest relative block error).
fn differences(got: &Record, want: &Record) -> [f64; 4] {
    let cell = (want.state.ta.cross(want.state.tb)).length().sqrt();
    let dx = got
        .state
        .positions
        .iter()
        .zip(&want.state.positions)
        .map(|(a, b)| (*a - *b).length())
        .chain([
            (got.state.ta - want.state.ta).length(),
            (got.state.tb - want.state.tb).length(),
        ])
        .fold(0.0f64, f64::max)
        / cell;
    [
        (got.magnitude_deg - want.magnitude_deg).abs(),
        dx,
        k_difference(&got.k_flat, &want.k_flat),
        k_difference(&got.k_folded, &want.k_folded),
    ]
}

/// The new solver stops as soon as the gradient meets the fold tolerance (1e-9 E h L), where
/// the old one, refactoring at every iteration, usually overshot it by orders of magnitude: the
/// results agree within what that tolerance allows (bounds below, 4-6x the largest difference
/// measured), and with a 100x tighter fold tolerance the new code lands on the old results
/// more closely (printed).
#[test]
fn folded_states_and_stiffness_match_the_reference() {
    let path = format!(
        "{}/tests/data/same_results.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let records: Vec<Record> = CASES.iter().map(|c| run(c, 1.0)).collect();
    if std::env::var_os("FOLDMAT_WRITE_SAME_RESULTS").is_some() {
        std::fs::write(&path, serde_json::to_string(&records).unwrap()).unwrap();
        return;
    }
    let reference: Vec<Record> =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(reference.len(), records.len());
    let names = ["magnitude deg", "state / cell", "flat K", "folded K"];
    // Measured at most 7.7e-6 deg, 9.4e-8, 3e-13 and 1.7e-6 (and with the tighter tolerance
    // at most 2.9e-7 deg, 1.8e-8, 3e-13 and 2.7e-7).
    let bounds = [3e-5, 5e-7, 1e-11, 1e-5];
    for (case, (got, want)) in CASES.iter().zip(records.iter().zip(&reference)) {
        let label = format!("{} ({}, edge {})", want.pattern, want.bending, want.edge);
        assert_eq!((&got.pattern, got.edge), (&want.pattern, want.edge));
        // Lands on its target, in the same number of steps as before.
        assert!(
            (got.magnitude_deg - case.target_deg).abs() <= 0.05,
            "{label}: folded to {} deg, target {}",
            got.magnitude_deg,
            case.target_deg
        );
        assert_eq!(got.steps, want.steps, "{label}: steps");
        let d = differences(got, want);
        let tight = differences(&run(case, 100.0), want);
        let e = |v: [f64; 4]| v.map(|x| format!("{x:.1e}")).join(", ");
        eprintln!(
            "{label} ({}): new - old {}; new at 100x tighter tolerance - old {}",
            names.join(", "),
            e(d),
            e(tight)
        );
        for k in 0..4 {
            assert!(
                d[k] <= bounds[k],
                "{label}: {} differs from the reference by {:e} (bound {:e})",
                names[k],
                d[k],
                bounds[k]
            );
        }
    }
}
