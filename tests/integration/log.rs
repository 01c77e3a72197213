//! Logging to rerun (feature `rerun`): what a fold logs, read back from a memory sink and from
//! the `.rrd` file `foldmat run --rerun` writes, through the SDK's decoder and the viewer's
//! store (`EntityDb`).

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufReader;
use std::path::Path;

use foldmat::analysis::{AnalysisSettings, analyze_stiffness};
use foldmat::fold::metrics::membrane_rest;
use foldmat::fold::{FoldSettings, StopReason, fold};
use foldmat::log::{FOLD_TIMELINE, RunLogger, STEP_TIMELINE, paths};
use foldmat::mesh::mesh_pattern;
use foldmat::pattern::Pattern;
use foldmat::stiffness::PlateStiffness;
use rerun::external::re_entity_db::EntityDb;
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};

use crate::common::{foldmat, scratch_dir};

/// What a recording holds, as the viewer's store and the chunks see it.
#[derive(Debug, Default)]
struct ReadBack {
    /// Entity paths the viewer's store knows (without the leading `/`).
    entities: BTreeSet<String>,
    /// Per entity and timeline: the distinct times logged.
    times: BTreeMap<(String, String), BTreeSet<i64>>,
    /// Per entity: component names logged.
    components: BTreeMap<String, BTreeSet<String>>,
    /// Timelines of the recording.
    timelines: BTreeSet<String>,
}

impl ReadBack {
    fn of(msgs: &[LogMsg]) -> Self {
        let mut out = Self::default();
        let mut db: Option<EntityDb> = None;
        for msg in msgs {
            if !msg.store_id().is_recording() {
                continue; // the default blueprint travels in its own store
            }
            let db = db.get_or_insert_with(|| EntityDb::new(msg.store_id().clone()));
            db.add_log_msg(msg)
                .expect("the viewer's store takes the message");
            if let LogMsg::ArrowMsg(_, arrow) = msg {
                let chunk = Chunk::from_arrow_msg(arrow).expect("a valid chunk");
                let path = chunk.entity_path().to_string();
                let path = path.trim_start_matches('/').to_owned();
                for (name, column) in chunk.timelines() {
                    out.times
                        .entry((path.clone(), name.to_string()))
                        .or_default()
                        .extend(column.times_raw().iter().copied());
                }
                out.components
                    .entry(path)
                    .or_default()
                    .extend(chunk.components_identifiers().map(|c| c.to_string()));
            }
        }
        let db = db.expect("a recording store");
        out.entities = db
            .sorted_entity_paths()
            .map(|p| p.to_string().trim_start_matches('/').to_owned())
            .collect();
        out.timelines = db.timelines().keys().map(|t| t.to_string()).collect();
        out
    }

    fn times(&self, entity: &str, timeline: &str) -> BTreeSet<i64> {
        self.times
            .get(&(entity.to_owned(), timeline.to_owned()))
            .cloned()
            .unwrap_or_default()
    }

    fn assert_has(&self, entities: &[&str]) {
        for e in entities {
            assert!(
                self.entities.contains(*e),
                "entity {e} missing; logged: {:?}",
                self.entities
            );
        }
    }
}

fn step_entities() -> Vec<&'static str> {
    let mut v = vec![paths::CELL_MESH, paths::SHEET_MESH];
    v.extend(paths::STATS);
    v
}

const PROFILE_ENTITIES: [&str; 6] = [
    "polar/k_mem",
    "polar/k_bend",
    "polar/nu_mem",
    "polar/nu_bend",
    "polar/eta",
    "polar/K",
];

fn isotropic_sheet() -> PlateStiffness {
    let (e, nu, h) = (3e9, 0.3, 1.5e-4);
    let q = e / (1.0 - nu * nu);
    let base = [[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, 0.5 * (1.0 - nu)]];
    let scale = |s: f64| base.map(|r| r.map(|x| x * q * s));
    PlateStiffness::from_blocks(scale(h), [[0.0; 3]; 3], scale(h * h * h / 12.0))
}

#[test]
fn log_short_fold_into_memory_and_read_back_entities_and_steps() {
    let pattern = Pattern::load(format!(
        "{}/patterns/pleat.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let (mesh, _) = mesh_pattern(&pattern).unwrap();
    let rest = membrane_rest(&mesh).unwrap();
    let (mut log, storage) = RunLogger::memory().unwrap();
    assert!(log.is_enabled());
    log.log_pattern(&pattern);
    let settings = FoldSettings {
        max_steps: 3,
        ..FoldSettings::default()
    };
    let mut observed = Vec::new();
    let out = fold(&mesh, &pattern.material, &settings, &mut |step, config| {
        observed.push(step.step as i64);
        log.log_step(step, &mesh, config, &rest);
        true
    })
    .unwrap();
    assert_eq!(out.stop, StopReason::StepLimit);
    assert_eq!(observed, vec![0, 1, 2, 3]);

    let k = isotropic_sheet();
    let analysis = analyze_stiffness(&k, &AnalysisSettings::default()).unwrap();
    log.log_analysis(3, &analysis.profiles, &k);
    for h in [1e-4, 2e-4] {
        log.log_sweep_point("thickness", h, &analysis.profiles, &k);
    }
    assert!(log.error().is_none());
    log.finish();

    let back = ReadBack::of(&storage.take());
    back.assert_has(&[paths::PATTERN_CREASES, paths::PATTERN_LATTICE]);
    back.assert_has(&step_entities());
    back.assert_has(&PROFILE_ENTITIES);
    back.assert_has(&["sweep/thickness/value", "sweep/thickness/k_mem_max"]);
    assert!(back.timelines.contains(STEP_TIMELINE));
    assert!(back.timelines.contains(FOLD_TIMELINE));
    assert!(back.timelines.contains("sweep_thickness"));

    // One row per fold step on both fold timelines, for the meshes and every scalar.
    let steps: BTreeSet<i64> = (0..=3).collect();
    for e in step_entities() {
        assert_eq!(back.times(e, STEP_TIMELINE), steps, "{e}");
        assert_eq!(back.times(e, FOLD_TIMELINE).len(), 4, "{e}");
    }
    let magnitudes: Vec<i64> = back
        .times(paths::CELL_MESH, FOLD_TIMELINE)
        .into_iter()
        .collect();
    let want: Vec<i64> = out
        .steps
        .iter()
        .map(|s| (s.fold_magnitude_deg * 1000.0).round() as i64)
        .collect();
    assert_eq!(magnitudes, want);
    // The analysis sits at its step; the sweep has one point per call.
    assert_eq!(
        back.times("polar/k_mem", STEP_TIMELINE),
        BTreeSet::from([3])
    );
    assert_eq!(
        back.times("sweep/thickness/value", "sweep_thickness"),
        BTreeSet::from([0, 1])
    );
    // The pattern is static: no times at all.
    assert!(back.times(paths::PATTERN_CREASES, STEP_TIMELINE).is_empty());
    // The meshes carry strain colours and normals.
    let comps = &back.components[paths::CELL_MESH];
    for c in [
        "vertex_positions",
        "triangle_indices",
        "vertex_colors",
        "vertex_normals",
    ] {
        assert!(
            comps.iter().any(|x| x.ends_with(c)),
            "{c} missing in {comps:?}"
        );
    }
}

#[test]
fn log_failed_sweep_point_keeps_its_index() {
    let k = isotropic_sheet();
    let analysis = analyze_stiffness(&k, &AnalysisSettings::default()).unwrap();
    let (mut log, storage) = RunLogger::memory().unwrap();
    log.log_sweep_point("gamma", 50.0, &analysis.profiles, &k);
    log.log_sweep_failure("gamma", 60.0, "folding: step 3 failed");
    log.log_sweep_point("gamma", 70.0, &analysis.profiles, &k);
    assert_eq!(log.finish_status(), Ok(()));
    let back = ReadBack::of(&storage.take());
    assert_eq!(
        back.times("sweep/gamma/value", "sweep_gamma"),
        BTreeSet::from([0, 1, 2])
    );
    assert_eq!(
        back.times("sweep/gamma/error", "sweep_gamma"),
        BTreeSet::from([1])
    );
    assert_eq!(
        back.times("sweep/gamma/k_mem_max", "sweep_gamma"),
        BTreeSet::from([0, 2])
    );
}

fn decode_rrd(path: &Path) -> Vec<LogMsg> {
    let file = std::fs::File::open(path).unwrap();
    DecoderApp::decode_eager(BufReader::new(file))
        .expect("an .rrd stream")
        .map(|m| m.expect("a decodable message"))
        .collect()
}

#[test]
fn log_run_miura_writes_an_rrd_the_viewer_store_loads() {
    let dir = scratch_dir("log");
    let rrd = dir.join("miura.rrd");
    let out = foldmat(&[
        "run",
        "patterns/miura.toml",
        "--magnitude",
        "20",
        "--quiet",
        "--json",
        "--rerun",
        rrd.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let steps = v["fold"]["steps"].as_u64().unwrap() as i64;
    assert!(steps >= 5, "{steps} steps");

    let msgs = decode_rrd(&rrd);
    std::fs::remove_dir_all(&dir).ok();
    let back = ReadBack::of(&msgs);
    back.assert_has(&[paths::PATTERN_CREASES, paths::PATTERN_LATTICE]);
    back.assert_has(&step_entities());
    back.assert_has(&PROFILE_ENTITIES);
    let all: BTreeSet<i64> = (0..=steps).collect();
    for e in step_entities() {
        assert_eq!(back.times(e, STEP_TIMELINE), all, "{e}");
    }
    assert_eq!(
        back.times("polar/K", STEP_TIMELINE),
        BTreeSet::from([steps])
    );
    // The recording carries its name and the default layout (blueprint store).
    assert!(msgs.iter().any(|m| !m.store_id().is_recording()));
}

#[test]
fn log_failure_is_one_warning_not_an_error() {
    let dir = std::env::temp_dir().join(format!("foldmat-logfail-{}", std::process::id()));
    let out = foldmat(&[
        "fold",
        "patterns/pleat.toml",
        "--steps",
        "2",
        "--quiet",
        "-o",
        dir.to_str().unwrap(),
        "--rerun",
        "/nonexistent-folder/x.rrd",
    ]);
    std::fs::remove_dir_all(&dir).ok();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(stderr.matches("warning").count(), 1, "{stderr}");
    assert!(stderr.contains("x.rrd"), "{stderr}");
}

#[test]
fn log_sweep_points_in_sweep_order_on_the_sweep_timeline() {
    let dir = scratch_dir("logsweep");
    let rrd = dir.join("sweep.rrd");
    let out = foldmat(&[
        "sweep",
        "patterns/pleat.toml",
        "--magnitude",
        "4:12:3",
        "--quiet",
        "-o",
        dir.to_str().unwrap(),
        "--rerun",
        rrd.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
    let msgs = decode_rrd(&rrd);
    std::fs::remove_dir_all(&dir).ok();
    let back = ReadBack::of(&msgs);
    let timeline = "sweep_fold_magnitude_deg";
    assert!(back.timelines.contains(timeline), "{:?}", back.timelines);
    back.assert_has(&[
        "sweep/fold_magnitude_deg/value",
        "sweep/fold_magnitude_deg/k_mem_max",
        "sweep/fold_magnitude_deg/k_bend_min",
    ]);
    back.assert_has(&PROFILE_ENTITIES);
    // A magnitude sweep folds one pattern: logged once, static.
    back.assert_has(&[paths::PATTERN_CREASES]);
    let points = BTreeSet::from([0, 1, 2]);
    assert_eq!(
        back.times("sweep/fold_magnitude_deg/value", timeline),
        points
    );
    assert_eq!(back.times("polar/K", timeline), points);
    // Nothing of a sweep is on the fold timelines.
    assert!(back.times("polar/K", STEP_TIMELINE).is_empty());
}

#[test]
fn log_sweep_to_an_unwritable_file_is_one_warning() {
    let dir = std::env::temp_dir().join(format!("foldmat-logsweepfail-{}", std::process::id()));
    let out = foldmat(&[
        "sweep",
        "patterns/pleat.toml",
        "--magnitude",
        "2:4:2",
        "--quiet",
        "-o",
        dir.to_str().unwrap(),
        "--rerun",
        "/nonexistent-folder/sweep.rrd",
    ]);
    std::fs::remove_dir_all(&dir).ok();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(stderr.matches("warning").count(), 1, "{stderr}");
    assert!(stderr.contains("sweep.rrd"), "{stderr}");
}

/// The cost of logging a fold: the Miura-ori folded to 60 degrees with and without logging
/// every step to an `.rrd` file, alternated three times. Run with
/// `cargo test --features rerun log_overhead -- --ignored --nocapture` (the test profile is
/// optimized).
#[test]
#[ignore = "timing; run by hand"]
fn log_overhead_on_the_miura_fold() {
    use std::time::Instant;
    let pattern = Pattern::load(format!(
        "{}/patterns/miura.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let (mesh, _) = mesh_pattern(&pattern).unwrap();
    let rest = membrane_rest(&mesh).unwrap();
    let settings = FoldSettings::default();
    let rrd = std::env::temp_dir().join(format!("foldmat-overhead-{}.rrd", std::process::id()));
    println!("| run | fold [s] | in log_step [s] | steps | finish [s] |");
    let (mut plain, mut logged) = (Vec::new(), Vec::new());
    for round in 0..3 {
        let t = Instant::now();
        let out = fold(&mesh, &pattern.material, &settings, &mut |_, _| true).unwrap();
        let a = t.elapsed().as_secs_f64();
        println!("| {round} off | {a:.3} | - | {} | - |", out.steps.len());
        plain.push(a);

        let mut log = RunLogger::to_file(&rrd).unwrap();
        log.log_pattern(&pattern);
        let mut in_log = 0.0;
        let t = Instant::now();
        let out = fold(&mesh, &pattern.material, &settings, &mut |step, config| {
            let t = Instant::now();
            log.log_step(step, &mesh, config, &rest);
            in_log += t.elapsed().as_secs_f64();
            true
        })
        .unwrap();
        let b = t.elapsed().as_secs_f64();
        let t = Instant::now();
        log.finish();
        let f = t.elapsed().as_secs_f64();
        println!(
            "| {round} on | {b:.3} | {in_log:.4} | {} | {f:.3} |",
            out.steps.len()
        );
        logged.push(b + f);
    }
    let size = std::fs::metadata(&rrd).map(|m| m.len()).unwrap_or(0);
    std::fs::remove_file(&rrd).ok();
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "best of 3: {:.3} s plain, {:.3} s logged (incl. finish), ratio {:.3}; file {} kB",
        min(&plain),
        min(&logged),
        min(&logged) / min(&plain),
        size / 1000
    );
}
