//! One road: `run`, `analyze` of the state `run` wrote, `sweep` at one point and the app
//! (its fold worker, then its analysis worker) give the same K and the same analysis verdicts
//! for one pattern and one settings object, with the default reset and with `--reset full`.
//!
//! Every front end fills the same `RunSettings` and calls the same stage functions, so the
//! numbers agree to round-off: the tolerance 1e-12 relative to |K| (max norm of the scaled
//! entries) allows only for summation order in the parallel assembly.

use std::time::Duration;

use foldmat::PlateStiffness;
use foldmat::app::{Command, Session, State};
use foldmat::homogenize::PlasticReset;
use foldmat::pattern::Pattern;
use serde_json::Value;

use crate::common::{foldmat, scratch_dir};

const MAGNITUDE: &str = "30";

fn k_of(v: &Value) -> [[f64; 6]; 6] {
    let mut k = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            k[i][j] = v[i][j].as_f64().unwrap();
        }
    }
    k
}

/// Largest difference of the entries of K scaled to unit diagonal (A, B, D compared fairly).
fn scaled_difference(a: &[[f64; 6]; 6], b: &[[f64; 6]; 6]) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..6 {
        for j in 0..6 {
            let s = (a[i][i] * a[j][j]).sqrt();
            worst = worst.max((a[i][j] - b[i][j]).abs() / s);
        }
    }
    worst
}

fn run_json(args: &[&str]) -> Value {
    let out = foldmat(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn verdicts(v: &Value) -> (Value, Value, Value) {
    (
        v["symmetry"]["A"]["class"].clone(),
        v["symmetry"]["D"]["class"].clone(),
        v["centrosymmetry"]["centrosymmetric"].clone(),
    )
}

/// Runs the four front ends on `patterns/{stem}.toml` meshed at edge length `edge` [m].
fn check_one_road(stem: &str, edge: &str, reset: PlasticReset) -> String {
    let pattern_file = format!("patterns/{stem}.toml");
    let pattern = pattern_file.as_str();
    let dir = scratch_dir(&format!("road-{}", reset.name()));
    let d = dir.to_str().unwrap();
    let common = [
        "--magnitude",
        MAGNITUDE,
        "--edge-length",
        edge,
        "--reset",
        reset.name(),
    ];
    // 1. run, writing its state.
    let mut args = vec!["run", pattern, "--json", "--quiet", "-o", d];
    args.extend(common);
    let run = run_json(&args);
    assert_eq!(run["settings"]["homogenize"]["reset"], reset.name());
    let k_run = k_of(&run["stiffness"]["K"]);

    // 2. analyze of the state run wrote.
    let state = dir.join(format!("{stem}.state.json"));
    let analyzed = run_json(&[
        "analyze",
        state.to_str().unwrap(),
        "--json",
        "--reset",
        reset.name(),
    ]);
    let k_analyze = k_of(&analyzed["K"]);
    assert!(
        scaled_difference(&k_run, &k_analyze) < 1e-12,
        "{reset:?}: run vs analyze {:e}",
        scaled_difference(&k_run, &k_analyze)
    );
    assert_eq!(
        verdicts(&run),
        verdicts(&analyzed),
        "run vs analyze verdicts"
    );

    // 3. sweep: two points at the same magnitude; its CSV rows against run's summary.
    let args = [
        "sweep",
        pattern,
        "--quiet",
        "-o",
        d,
        "--magnitude",
        "30:30:2",
        "--edge-length",
        edge,
        "--reset",
        reset.name(),
    ];
    let out = foldmat(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv =
        std::fs::read_to_string(dir.join(format!("{stem}-sweep-fold_magnitude_deg.csv"))).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let col = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    let summary = &run["summary"];
    for (csv_name, json_name) in [
        ("k_mem_max_N_per_m", "membrane_stiffness_max"),
        ("k_mem_min_N_per_m", "membrane_stiffness_min"),
        ("k_bend_max_Nm", "bending_stiffness_max"),
        ("k_bend_min_Nm", "bending_stiffness_min"),
    ] {
        let a: f64 = col(csv_name).parse().unwrap();
        let b = summary[json_name]["value"].as_f64().unwrap();
        // The sweep meshes and folds each point again on rayon's threads, two points at once;
        // its folds differ from run's by round-off (1e-15 in the magnitude on the graded Miura,
        // already before the tree-parallel factorization), and that can move the last Newton
        // stop of the landing step: the Miura at 30 deg then lands at 29.9999890 or 29.9999897
        // deg, K 1.6e-7 apart, both within the fold's tolerance. So sweep and run agree to 1e-6,
        // not to round-off (run and analyze of one state agree to 1e-12 above).
        assert!(
            (a - b).abs() <= 1e-6 * b.abs(),
            "{reset:?}: sweep {csv_name} {a} vs run {b}"
        );
    }
    assert_eq!(
        col("reset"),
        run["stiffness"]["plastic_reset"]["applied"]
            .as_str()
            .unwrap()
    );
    assert_eq!(
        col("A_class"),
        run["symmetry"]["A"]["class"].as_str().unwrap()
    );
    assert_eq!(
        col("D_class"),
        run["symmetry"]["D"]["class"].as_str().unwrap()
    );
    assert_eq!(
        col("centrosymmetric"),
        run["centrosymmetry"]["centrosymmetric"].to_string()
    );

    // 4. The app: the same pattern, the same controls, folded on its worker and analysed on
    //    its analysis worker.
    let loaded = Pattern::load(format!("{}/{pattern}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let mut s = Session::new(State::new(loaded, None));
    s.autosave_enabled = false;
    assert!(s.apply(Command::SetEdgeLength(Some(edge.parse().unwrap()))));
    assert!(s.apply(Command::SetTargetMagnitude(MAGNITUDE.parse().unwrap())));
    assert!(s.apply(Command::SetPlasticReset(reset)));
    assert!(s.apply(Command::StartFold));
    assert!(
        s.wait_until(Duration::from_secs(300), |s| s.fold_job.is_none()),
        "the app's fold did not finish"
    );
    let last = s.state.trajectory.len() - 1;
    assert!(s.apply(Command::SelectStep(last)));
    assert!(
        s.wait_until(Duration::from_secs(300), |s| {
            s.analysis_error.is_some()
                || s.analysis_current
                    .as_ref()
                    .is_some_and(|a| a.key.step == last)
        }),
        "no analysis of the last step"
    );
    assert!(s.analysis_error.is_none(), "{:?}", s.analysis_error);
    let a = s.analysis_current.clone().unwrap();
    let PlateStiffness { k: k_app } = a.stiffness;
    // As the sweep above: the app folds and analyses on its worker threads, and on the graded
    // mesh the round-off between runs, which Newton steps no longer overshoot by orders of
    // magnitude (modified Newton stops at the tolerance), shows at ~1e-11 in K.
    assert!(
        scaled_difference(&k_run, &k_app) < 1e-10,
        "{reset:?}: run vs app {:e}",
        scaled_difference(&k_run, &k_app)
    );
    let class = |c| serde_json::to_value(c).unwrap();
    assert_eq!(class(a.membrane_symmetry.0), run["symmetry"]["A"]["class"]);
    assert_eq!(class(a.bending_symmetry.0), run["symmetry"]["D"]["class"]);
    assert_eq!(
        a.centrosymmetry.as_ref().map(|c| c.1).ok(),
        run["centrosymmetry"]["centrosymmetric"].as_bool()
    );
    assert_eq!(
        a.reset.0.name(),
        run["stiffness"]["plastic_reset"]["applied"]
            .as_str()
            .unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
    run["stiffness"]["plastic_reset"]["applied"]
        .as_str()
        .unwrap()
        .to_string()
}

/// The default (`auto`) on the Miura-ori, whose fold is isometric: the paper's creases-only
/// reset is kept.
#[test]
fn run_analyze_sweep_and_app_agree_with_the_default_reset() {
    let applied = check_one_road("miura", "0.004", PlasticReset::Auto);
    assert_eq!(applied, "creases-only");
}

/// `--reset full` on the curved pleat, whose facets bend and stretch.
#[test]
fn run_analyze_sweep_and_app_agree_with_the_full_reset() {
    let applied = check_one_road("curved-pleat", "0.0016", PlasticReset::Full);
    assert_eq!(applied, "full");
}
