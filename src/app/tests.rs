//! Headless tests of the app state, commands, edits and workers (no window).

use std::path::PathBuf;
use std::time::Duration;

use glam::{DVec2, Vec2};

use super::command::Command;
use super::edit::{self, SnapKind};
use super::params::{FamilyParams, Param};
use super::scene::build_scene;
use super::session::Session;
use super::state::{DragTarget, FoldStatus, LatticeVector, Level, PointRef, State};
use crate::fold::StopReason;
use crate::pattern::Assignment;
use crate::pattern::lattice::Lattice;
use crate::pattern::{Crease, CreaseCurve, Pattern};

fn pleat() -> Pattern {
    let mut p = Pattern::load(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/pleat.toml")).unwrap();
    // Coarse, so meshing, modes and folding are quick.
    p.mesh.target_edge_length = 4e-3;
    p
}

fn session(p: Pattern) -> Session {
    let mut s = Session::new(State::new(p, None));
    s.autosave_enabled = false;
    s
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("foldmat-app-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn segment(a: [f64; 2], b: [f64; 2], assignment: Assignment) -> Crease {
    Crease {
        id: None,
        stiffness: None,
        assignment,
        curve: CreaseCurve::Segment {
            from: DVec2::from(a),
            to: DVec2::from(b),
        },
    }
}

fn end_points(p: &Pattern, i: usize) -> (DVec2, DVec2) {
    (p.creases[i].curve.start(), p.creases[i].curve.end())
}

#[test]
fn add_crease_meshes_again_and_undo_redo_restore_it() {
    let mut s = session(pleat());
    let before = s.state.pattern.clone();
    let generation = s.state.mesh_generation;
    assert!(s.apply(Command::AddCrease(segment(
        [0.01, 0.0],
        [0.01, 0.02],
        Assignment::Valley
    ))));
    assert_eq!(s.state.pattern.creases.len(), 3);
    assert!(s.state.validation.is_none(), "{:?}", s.state.validation);
    assert!(s.state.mesh.is_some());
    assert!(s.state.mesh_generation > generation);
    assert!(s.state.dirty);
    let after = s.state.pattern.clone();
    assert!(s.apply(Command::Undo));
    assert_eq!(s.state.pattern, before);
    assert!(s.apply(Command::Redo));
    assert_eq!(s.state.pattern, after);
    // Nothing more to redo: refused with a message.
    assert!(!s.apply(Command::Redo));
    assert_eq!(s.state.message.as_ref().unwrap().level, Level::Error);
    assert_eq!(s.state.pattern, after);
}

#[test]
fn moving_an_end_point_moves_its_periodic_copy() {
    let mut s = session(pleat());
    // The mountain crease runs from (5 mm, 0) to (5 mm, 20 mm): its end is the translate of its
    // start by b, so moving the start moves the end with it.
    let point = PointRef {
        crease: 0,
        index: 0,
    };
    assert!(s.apply(Command::MovePoint {
        point,
        to: DVec2::new(0.007, 0.0)
    }));
    let (a, b) = end_points(&s.state.pattern, 0);
    assert_eq!(a, DVec2::new(0.007, 0.0));
    assert_eq!(b, DVec2::new(0.007, 0.02));
    assert!(s.state.validation.is_none());
    assert!(s.state.mesh.is_some());
    assert!(s.apply(Command::Undo));
    assert_eq!(end_points(&s.state.pattern, 0).0, DVec2::new(0.005, 0.0));
}

#[test]
fn toggle_flips_assignment_and_undo_flips_back() {
    let mut s = session(pleat());
    assert_eq!(s.state.pattern.creases[0].assignment, Assignment::Mountain);
    assert!(s.apply(Command::ToggleAssignment(0)));
    assert_eq!(s.state.pattern.creases[0].assignment, Assignment::Valley);
    assert!(s.apply(Command::Undo));
    assert_eq!(s.state.pattern.creases[0].assignment, Assignment::Mountain);
}

#[test]
fn undo_redo_round_trip_over_many_edits() {
    let mut s = session(pleat());
    let original = s.state.pattern.clone();
    let edits = vec![
        Command::ToggleAssignment(1),
        Command::AddCrease(segment([0.01, 0.0], [0.01, 0.02], Assignment::Mountain)),
        Command::MovePoint {
            point: PointRef {
                crease: 2,
                index: 1,
            },
            to: DVec2::new(0.011, 0.02),
        },
        Command::SetLattice(Lattice {
            a: DVec2::new(0.03, 0.0),
            b: DVec2::new(0.0, 0.02),
        }),
        Command::DeleteCrease(0),
    ];
    let mut seen = vec![original.clone()];
    for c in edits {
        assert!(s.apply(c.clone()), "{c:?}: {:?}", s.state.message);
        seen.push(s.state.pattern.clone());
    }
    let n = seen.len() - 1;
    for k in (0..n).rev() {
        assert!(s.apply(Command::Undo));
        assert_eq!(s.state.pattern, seen[k]);
    }
    assert!(!s.apply(Command::Undo));
    for k in 1..=n {
        assert!(s.apply(Command::Redo));
        assert_eq!(s.state.pattern, seen[k]);
    }
    // A new edit after undo drops the redo stack.
    s.apply(Command::Undo);
    s.apply(Command::ToggleAssignment(0));
    assert!(s.state.history.redo.is_empty());
}

#[test]
fn lattice_change_maps_creases_affinely() {
    let mut s = session(pleat());
    assert!(
        s.apply(Command::SetLattice(Lattice {
            a: DVec2::new(0.04, 0.0),
            b: DVec2::new(0.0, 0.015),
        })),
        "{:?}",
        s.state.message
    );
    let (a, b) = end_points(&s.state.pattern, 0);
    assert!((a - DVec2::new(0.01, 0.0)).length() < 1e-15);
    assert!((b - DVec2::new(0.01, 0.015)).length() < 1e-15);
    assert!(s.state.validation.is_none(), "{:?}", s.state.validation);
}

#[test]
fn invalid_edits_are_refused_with_a_message_and_change_nothing() {
    let mut s = session(pleat());
    let pattern = s.state.pattern.clone();
    let history = s.state.history.clone();
    let generation = s.state.mesh_generation;
    let bad = vec![
        // Left-handed lattice.
        Command::SetLattice(Lattice {
            a: DVec2::new(0.0, 0.02),
            b: DVec2::new(0.02, 0.0),
        }),
        // Zero-length crease.
        Command::AddCrease(segment([0.01, 0.01], [0.01, 0.01], Assignment::Valley)),
        // Not a number.
        Command::AddCrease(segment([f64::NAN, 0.0], [0.01, 0.02], Assignment::Valley)),
        // A crease on top of another.
        Command::AddCrease(segment([0.005, 0.0], [0.005, 0.02], Assignment::Valley)),
        // No such crease / point.
        Command::DeleteCrease(7),
        Command::ToggleAssignment(7),
        Command::MovePoint {
            point: PointRef {
                crease: 0,
                index: 5,
            },
            to: DVec2::ZERO,
        },
        Command::SetTargetMagnitude(200.0),
        Command::SelectMode(99),
        Command::SetEdgeLength(Some(-1.0)),
    ];
    for c in bad {
        s.state.message = None;
        assert!(!s.apply(c.clone()), "{c:?} was accepted");
        let m = s.state.message.clone().expect("a message");
        assert_eq!(m.level, Level::Error, "{c:?}");
        assert!(!m.text.is_empty());
        assert_eq!(s.state.pattern, pattern, "{c:?} changed the pattern");
        assert_eq!(s.state.history, history);
        assert_eq!(s.state.mesh_generation, generation);
    }
    // The validation message is the loader's.
    s.apply(Command::AddCrease(segment(
        [0.01, 0.01],
        [0.01, 0.01],
        Assignment::Valley,
    )));
    assert!(
        s.state
            .message
            .unwrap()
            .text
            .contains("<editor>: crease[2]"),
        "message names the crease"
    );
}

#[test]
fn dangling_crease_is_kept_as_draft_and_blocks_folding() {
    let mut s = session(pleat());
    assert!(s.apply(Command::AddCrease(segment(
        [0.005, 0.01],
        [0.012, 0.01],
        Assignment::Valley
    ))));
    let v = s.state.validation.clone().expect("draft message");
    assert!(v.contains("crease[2]"), "{v}");
    assert!(s.state.mesh.is_none());
    assert!(!s.apply(Command::StartFold));
    assert!(
        s.state
            .message
            .as_ref()
            .unwrap()
            .text
            .contains("cannot fold")
    );
    // Joining the end to the valley crease makes it valid again.
    assert!(s.apply(Command::MovePoint {
        point: PointRef {
            crease: 2,
            index: 1
        },
        to: DVec2::new(0.015, 0.01),
    }));
    assert!(s.state.validation.is_none(), "{:?}", s.state.validation);
    assert!(s.state.mesh.is_some());
}

#[test]
fn a_drag_is_one_undo_step() {
    let mut s = session(pleat());
    let before = s.state.pattern.clone();
    let p = PointRef {
        crease: 1,
        index: 0,
    };
    s.apply(Command::BeginDrag(DragTarget::Point(p)));
    for x in [0.014, 0.013, 0.0125] {
        assert!(s.apply(Command::DragTo(DVec2::new(x, 0.0))));
    }
    // A position that would lay the valley on the mountain crease is refused mid-drag.
    assert!(!s.apply(Command::DragTo(DVec2::new(0.005, 0.0))));
    assert_eq!(end_points(&s.state.pattern, 1).0.x, 0.0125);
    s.apply(Command::EndDrag);
    assert_eq!(s.state.history.undo.len(), 1);
    assert_eq!(end_points(&s.state.pattern, 1).1, DVec2::new(0.0125, 0.02));
    assert!(s.state.mesh.is_some());
    s.apply(Command::Undo);
    assert_eq!(s.state.pattern, before);
    // Lattice handle drag.
    s.apply(Command::BeginDrag(DragTarget::Lattice(LatticeVector::B)));
    s.apply(Command::DragTo(DVec2::new(0.005, 0.02)));
    s.apply(Command::EndDrag);
    assert_eq!(s.state.pattern.lattice.b, DVec2::new(0.005, 0.02));
    assert!(s.state.validation.is_none(), "{:?}", s.state.validation);
}

#[test]
fn pattern_save_and_open_round_trip() {
    let d = tmp_dir("save");
    let path = d.join("edited.toml");
    let mut s = session(pleat());
    s.apply(Command::ToggleAssignment(0));
    s.apply(Command::AddCrease(segment(
        [0.01, 0.0],
        [0.01, 0.02],
        Assignment::Mountain,
    )));
    assert!(!s.apply(Command::Save), "no path yet");
    assert!(s.apply(Command::SaveAs(path.clone())));
    assert!(!s.state.dirty);
    let edited = s.state.pattern.clone();
    let mut t =
        session(Pattern::load(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/flat.toml")).unwrap());
    assert!(t.apply(Command::Open(path.clone())));
    assert_eq!(t.state.pattern, edited);
    assert_eq!(t.state.pattern_path.as_deref(), Some(path.as_path()));
    // A missing file is refused and the open pattern stays.
    assert!(!t.apply(Command::Open(d.join("missing.toml"))));
    assert_eq!(t.state.pattern, edited);
    // A draft cannot be saved (the file would not load), and the file is untouched.
    t.apply(Command::AddCrease(segment(
        [0.005, 0.01],
        [0.008, 0.01],
        Assignment::Valley,
    )));
    assert!(!t.apply(Command::Save));
    assert_eq!(Pattern::load(&path).unwrap(), edited);
}

#[test]
fn app_state_json_round_trip() {
    let mut s = session(pleat());
    s.apply(Command::ToggleAssignment(1));
    s.apply(Command::SetTiles([2, 4]));
    s.apply(Command::SetWireframe(true));
    s.apply(Command::Orbit(Vec2::new(10.0, 5.0)));
    let json = s.state.to_json();
    let back = State::from_json(&json).unwrap();
    assert_eq!(back.pattern, s.state.pattern);
    assert_eq!(back.history, s.state.history);
    assert_eq!(back.view, s.state.view);
    assert!(
        back.mesh.as_deref() == s.state.mesh.as_deref(),
        "mesh differs"
    );
    assert_eq!(back.trajectory, s.state.trajectory);
    assert_eq!(back.to_json(), json);
    assert!(State::from_json("{\"format\": 1}").is_err());
}

#[test]
fn autosave_is_written_on_edit_and_offered_on_open() {
    let d = tmp_dir("autosave");
    let path = d.join("p.toml");
    pleat().save(&path).unwrap();
    let autosaves = d.join("autosaves");
    let mut s = Session::open_with_autosave_dir(&path, autosaves.clone()).unwrap();
    assert!(s.state.pending_restore.is_none());
    s.apply(Command::ToggleAssignment(0));
    let auto = s
        .last_autosave_path
        .clone()
        .expect("an autosave was written");
    assert_eq!(auto.parent(), Some(autosaves.as_path()));
    assert!(auto.exists());
    // Nothing is written beside the user's file.
    let beside: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(beside.len(), 2, "{beside:?}"); // p.toml and the autosave folder
    let edited = s.state.pattern.clone();
    drop(s);
    // Make sure the autosave is newer than the pattern file.
    let old = std::time::SystemTime::now() - Duration::from_secs(60);
    std::fs::File::options()
        .write(true)
        .open(&path)
        .unwrap()
        .set_modified(old)
        .unwrap();
    let mut t = Session::open_with_autosave_dir(&path, autosaves).unwrap();
    t.autosave_enabled = false;
    assert_eq!(t.state.pending_restore.as_deref(), Some(auto.as_path()));
    assert!(t.apply(Command::RestoreAutosave));
    assert_eq!(t.state.pattern, edited);
    // Restoring is an edit: undo goes back to the file's pattern.
    t.apply(Command::Undo);
    assert_eq!(t.state.pattern, Pattern::load(&path).unwrap());
    // Saving removes the autosave.
    t.autosave_enabled = true;
    t.apply(Command::Redo);
    assert!(t.apply(Command::Save));
    assert!(!auto.exists());
}

#[test]
fn fold_started_and_cancelled_on_the_worker() {
    let mut s = session(pleat());
    assert!(s.apply(Command::StartFold));
    assert_eq!(s.state.fold_status, FoldStatus::Running);
    assert!(
        s.wait_until(Duration::from_secs(60), |s| s.state.trajectory.len() >= 3),
        "no steps arrived"
    );
    assert!(s.apply(Command::CancelFold));
    assert!(
        s.wait_until(Duration::from_secs(60), |s| s.fold_job.is_none()),
        "the fold did not stop"
    );
    assert_eq!(s.state.fold_status, FoldStatus::Idle);
    assert_eq!(s.fold_stop, Some(StopReason::Cancelled));
    let t = &s.state.trajectory;
    assert!(t.len() >= 3 && t.len() < 200);
    assert_eq!(t.steps.len(), t.states.len());
    assert_eq!(t.steps[0].step, 0);
    assert!(t.steps[2].fold_magnitude_deg > t.steps[1].fold_magnitude_deg);
    assert_eq!(
        s.state.selected_step,
        t.len() - 1,
        "follows the newest step"
    );
    assert!(!s.state.modes.is_empty());
    // Scrubbing back.
    assert!(s.apply(Command::SelectStep(1)));
    assert_eq!(s.state.selected_step, 1);
    assert!(!s.state.follow_latest);
}

#[test]
fn paused_fold_takes_single_steps() {
    let mut s = session(pleat());
    assert!(s.apply(Command::StepFold));
    assert_eq!(s.state.fold_status, FoldStatus::Paused);
    assert!(s.wait_until(Duration::from_secs(60), |s| s.state.trajectory.len() == 2));
    std::thread::sleep(Duration::from_millis(300));
    s.poll();
    assert_eq!(s.state.trajectory.len(), 2, "a paused fold waits");
    assert!(s.apply(Command::StepFold));
    assert!(s.wait_until(Duration::from_secs(60), |s| s.state.trajectory.len() == 3));
    s.apply(Command::CancelFold);
    assert!(s.wait_until(Duration::from_secs(60), |s| s.fold_job.is_none()));
    assert_eq!(s.fold_stop, Some(StopReason::Cancelled));
}

#[test]
fn flat_analysis_arrives_and_exports_write_files() {
    let d = tmp_dir("export");
    let mut s = session(pleat());
    assert!(
        s.wait_until(Duration::from_secs(60), |s| s.analysis_current.is_some()
            || s.analysis_error.is_some()),
        "no analysis"
    );
    assert!(s.analysis_error.is_none(), "{:?}", s.analysis_error);
    let a = s.analysis_current.clone().unwrap();
    assert_eq!(a.key.step, 0);
    assert_eq!(a.profiles.alpha_deg.len(), 360);
    assert!(matches!(a.centrosymmetry, Ok((_, true))));
    assert!(s.apply(Command::ExportPlot(d.join("plot.png"))));
    assert!(s.apply(Command::ExportState(d.join("flat.state.json"))));
    assert!(
        !s.apply(Command::ExportTrajectory(d.join("t.jsonl"))),
        "nothing folded"
    );
    let st = crate::state::CellState::load(d.join("flat.state.json")).unwrap();
    assert_eq!(st.pattern.as_ref(), Some(&s.state.pattern));
    // Fold two steps and write the trajectory.
    s.apply(Command::StepFold);
    assert!(s.wait_until(Duration::from_secs(60), |s| s.state.trajectory.len() == 2));
    s.apply(Command::CancelFold);
    assert!(s.wait_until(Duration::from_secs(60), |s| s.fold_job.is_none()));
    assert!(s.apply(Command::ExportTrajectory(d.join("t.jsonl"))));
    let text = std::fs::read_to_string(d.join("t.jsonl")).unwrap();
    assert_eq!(text.lines().count(), 1 + s.state.trajectory.len());
    assert!(
        text.lines()
            .next()
            .unwrap()
            .contains("\"foldmat-trajectory\"")
    );
    assert!(s.apply(Command::SaveAppState(d.join("app.json"))));
    let png = d.join("shot.png");
    super::session::write_png(&png, 2, 1, &[255, 0, 0, 255, 0, 0, 255, 255]).unwrap();
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
}

#[test]
fn snapping_to_vertices_creases_and_boundary() {
    let p = pleat();
    let r = 5e-4;
    // Near the mountain crease's start: the vertex.
    let (q, k) = edit::snap(&p, DVec2::new(0.0052, 0.0003), r, None);
    assert_eq!((q, k), (DVec2::new(0.005, 0.0), SnapKind::Vertex));
    // Near the periodic copy of that vertex one cell to the right.
    let (q, _) = edit::snap(&p, DVec2::new(0.0251, 0.0002), r, None);
    assert_eq!(q, DVec2::new(0.025, 0.0));
    // Near the valley crease's middle: a point on it.
    let (q, k) = edit::snap(&p, DVec2::new(0.0153, 0.011), r, None);
    assert_eq!(k, SnapKind::Crease);
    assert_eq!(q, DVec2::new(0.015, 0.011));
    // Near the left side: the boundary, matched on the right side.
    let (q, k) = edit::snap(&p, DVec2::new(0.0002, 0.007), r, None);
    assert_eq!(q.x, 0.0);
    assert!((q.y - 0.007).abs() < 1e-15);
    let SnapKind::Boundary { matching } = k else {
        panic!("{k:?}")
    };
    assert_eq!(matching, q + p.lattice.a);
    // Far from everything: unchanged.
    let at = DVec2::new(0.01, 0.01);
    assert_eq!(edit::snap(&p, at, r, None), (at, SnapKind::None));
}

#[test]
fn hit_testing_creases_and_points() {
    let p = pleat();
    assert_eq!(
        edit::hit_crease(&p, DVec2::new(0.0051, 0.01), 3e-4),
        Some(0)
    );
    // A periodic copy of the valley crease, left of the cell.
    assert_eq!(
        edit::hit_crease(&p, DVec2::new(-0.0049, 0.01), 3e-4),
        Some(1)
    );
    assert_eq!(edit::hit_crease(&p, DVec2::new(0.01, 0.01), 3e-4), None);
    assert_eq!(
        edit::hit_point(&p, DVec2::new(0.0151, 0.0199), 3e-4, None),
        Some(PointRef {
            crease: 1,
            index: 1
        })
    );
}

#[test]
fn curved_crease_can_be_added_and_its_control_point_moved() {
    let mut s = session(pleat());
    let c = edit::new_crease(
        DVec2::new(0.005, 0.005),
        DVec2::new(0.015, 0.005),
        true,
        Assignment::Valley,
    );
    assert!(matches!(c.curve, CreaseCurve::CubicBezier { .. }));
    assert!(s.apply(Command::AddCrease(c)));
    assert!(s.state.validation.is_none(), "{:?}", s.state.validation);
    assert!(s.apply(Command::MovePoint {
        point: PointRef {
            crease: 2,
            index: 1
        },
        to: DVec2::new(0.008, 0.002),
    }));
    let CreaseCurve::CubicBezier { points } = s.state.pattern.creases[2].curve else {
        panic!()
    };
    assert_eq!(points[1], DVec2::new(0.008, 0.002));
    assert_eq!(points[0], DVec2::new(0.005, 0.005), "end points stay");
    assert!(s.state.mesh.is_some());
}

#[test]
fn scene_tiles_the_cell_and_colours_fields() {
    let mut s = session(pleat());
    let mesh = s.state.mesh.clone().unwrap();
    let config = s.state.selected_config().unwrap();
    s.apply(Command::SetTiles([2, 3]));
    let scene = build_scene(&mesh, &config, &s.state.view, None);
    assert_eq!(scene.triangles.len(), 3 * 6 * mesh.triangles.len());
    assert!(!scene.lines.is_empty(), "crease lines");
    assert!(scene.radius > 0.0);
    assert!(scene.field_range.is_none());
    s.apply(Command::SetColorMode(
        super::state::ColorMode::MembraneStrain,
    ));
    let f = s.field().unwrap();
    assert_eq!(f.len(), mesh.triangles.len());
    assert!(
        f.iter().all(|&e| e.abs() < 1e-12),
        "flat state has no strain"
    );
    s.apply(Command::SetColorMode(
        super::state::ColorMode::BendingEnergy,
    ));
    let f = s.field().unwrap();
    let scene = build_scene(&mesh, &config, &s.state.view, Some(&f));
    assert_eq!(scene.field_range, Some((0.0, 0.0)));
}

#[test]
fn camera_orbit_pan_zoom() {
    let mut s = session(pleat());
    let c0 = s.state.view.camera;
    s.apply(Command::Orbit(Vec2::new(20.0, 0.0)));
    assert!(s.state.view.camera.yaw != c0.yaw);
    s.apply(Command::Zoom(2.0));
    assert!((s.state.view.camera.distance - c0.distance / 2.0).abs() < 1e-7);
    s.apply(Command::Pan(Vec2::new(10.0, 0.0), 400.0));
    assert!(s.state.view.camera.target.length() > 0.0);
    s.apply(Command::Orbit(Vec2::new(0.0, 1e6)));
    assert!(s.state.view.camera.pitch < 1.56, "pitch is clamped");
    s.apply(Command::ResetCamera);
    assert_eq!(s.state.view.camera.target, glam::Vec3::ZERO);
    let vp = s.state.view.camera.view_projection(1.5);
    let clip = vp * glam::Vec4::new(0.0, 0.0, 0.0, 1.0);
    let z = clip.z / clip.w;
    assert!(
        (0.0..=1.0).contains(&z),
        "target lies inside the depth range: {z}"
    );
}

#[test]
fn family_parameters_regenerate_the_pattern() {
    let mut fam = FamilyParams::new(
        "pleat",
        vec![Param::new("spacing [mm]", 10.0, 4.0, 16.0)],
        Box::new(|v: &[f64]| {
            let mut p = pleat();
            let x = 0.005 + v[0] * 1e-3;
            p.creases[1].curve = CreaseCurve::Segment {
                from: DVec2::new(x, 0.0),
                to: DVec2::new(x, 0.02),
            };
            Ok(p)
        }),
    );
    let p = fam.set(0, 50.0).unwrap();
    assert_eq!(fam.params[0].value, 16.0, "clamped");
    assert_eq!(p.creases[1].curve.start().x, 0.005 + 0.016);
    let mut s = session(pleat());
    assert!(s.apply(Command::ReplacePattern(fam.set(0, 8.0).unwrap())));
    assert!((s.state.pattern.creases[1].curve.start().x - 0.013).abs() < 1e-15);
    assert!(fam.set(3, 1.0).is_err());
}

fn miura() -> &'static crate::library::Family {
    crate::library::family("miura-ori").unwrap()
}

#[test]
fn choosing_a_family_replaces_the_pattern_and_shows_its_sliders() {
    let mut s = session(pleat());
    let before = s.state.pattern.clone();
    assert!(s.apply(Command::ChooseFamily("miura-ori".into())));
    let f = miura();
    assert_eq!(s.state.pattern, f.generate(&f.defaults()).unwrap());
    assert!(s.state.mesh.is_some(), "the generated pattern is meshed");
    assert_eq!(s.state.history.undo, vec![before.clone()], "one undo step");
    let fam = s.family.as_ref().expect("sliders shown");
    assert_eq!(fam.family, "miura-ori");
    assert_eq!(fam.params.len(), f.params.len());
    for (p, spec) in fam.params.iter().zip(f.params) {
        assert!(
            p.name.starts_with(spec.name),
            "{} for {}",
            p.name,
            spec.name
        );
        assert_eq!((p.value, p.min, p.max), (spec.default, spec.min, spec.max));
    }
    assert_eq!(fam.params[2].name, "gamma [deg]");
    // Undo restores the previous pattern and hides the sliders; redo brings both back.
    assert!(s.apply(Command::Undo));
    assert_eq!(s.state.pattern, before);
    assert!(s.family.is_none());
    assert!(s.apply(Command::Redo));
    assert_eq!(s.state.pattern.name, "miura-ori");
    assert_eq!(s.family.as_ref().unwrap().family, "miura-ori");
}

#[test]
fn every_library_family_can_be_chosen() {
    let mut s = session(pleat());
    for f in crate::library::families() {
        assert!(s.apply(Command::ChooseFamily(f.name.into())), "{}", f.name);
        assert_eq!(s.family.as_ref().unwrap().family, f.name);
        assert!(s.state.pattern.validate("test").is_ok(), "{}", f.name);
    }
}

#[test]
fn an_unknown_family_is_refused_with_the_known_names() {
    let mut s = session(pleat());
    let before = s.state.pattern.clone();
    assert!(!s.apply(Command::ChooseFamily("no-such-family".into())));
    assert_eq!(s.state.pattern, before);
    assert!(s.family.is_none());
    let msg = &s.state.message.as_ref().unwrap().text;
    assert!(
        msg.contains("no-such-family") && msg.contains("miura-ori"),
        "{msg}"
    );
}

#[test]
fn moving_a_family_parameter_regenerates_a_valid_pattern() {
    let mut s = session(pleat());
    assert!(s.apply(Command::ChooseFamily("miura-ori".into())));
    let chosen = s.state.pattern.clone();
    assert!(s.apply(Command::SetFamilyParam {
        index: 2,
        value: 70.0
    }));
    let f = miura();
    let want = f.generate(&f.params(&[("gamma", 70.0)]).unwrap()).unwrap();
    assert_eq!(s.state.pattern, want);
    assert!(s.state.pattern.validate("test").is_ok());
    assert!(s.state.mesh.is_some());
    assert_eq!(s.family.as_ref().unwrap().params[2].value, 70.0);
    assert_eq!(s.state.history.undo.len(), 2, "one undo step per change");
    // Undo restores the pattern and the slider value.
    assert!(s.apply(Command::Undo));
    assert_eq!(s.state.pattern, chosen);
    assert_eq!(s.family.as_ref().unwrap().params[2].value, 60.0);
    assert!(s.apply(Command::Redo));
    assert_eq!(s.state.pattern, want);
    assert_eq!(s.family.as_ref().unwrap().params[2].value, 70.0);
}

#[test]
fn an_out_of_range_family_parameter_is_refused_and_changes_nothing() {
    let mut s = session(pleat());
    assert!(s.apply(Command::ChooseFamily("miura-ori".into())));
    let (pattern, undo) = (s.state.pattern.clone(), s.state.history.undo.len());
    for value in [90.0, 10.0, f64::NAN] {
        assert!(!s.apply(Command::SetFamilyParam { index: 2, value }));
        let msg = &s.state.message.as_ref().unwrap().text;
        assert!(
            msg.contains("out of range") && msg.contains("gamma"),
            "{msg}"
        );
        assert_eq!(s.state.pattern, pattern);
        assert_eq!(s.state.history.undo.len(), undo);
        assert_eq!(s.family.as_ref().unwrap().params[2].value, 60.0);
    }
    assert!(!s.apply(Command::SetFamilyParam {
        index: 9,
        value: 1.0
    }));
    assert_eq!(s.state.pattern, pattern);
    // Without a family there is nothing to set.
    let mut s = session(pleat());
    assert!(!s.apply(Command::SetFamilyParam {
        index: 0,
        value: 1.0
    }));
}

#[test]
fn a_session_opens_on_a_family() {
    let s = Session::from_family("miura-ori").unwrap();
    assert_eq!(s.state.pattern.name, "miura-ori");
    assert!(s.state.history.undo.is_empty());
    assert_eq!(
        s.family.as_ref().unwrap().params.len(),
        miura().params.len()
    );
    assert!(Session::from_family("nope").is_err());
}

#[test]
fn rerun_log_file_defaults_to_the_pattern_name_beside_it() {
    let r = super::state::RerunLog::default();
    assert!(!r.enabled);
    let p = std::path::Path::new("/some/where/miura.toml");
    assert_eq!(
        r.file_path(Some(p), "ignored"),
        PathBuf::from("/some/where/miura.rrd")
    );
    let untitled = r.file_path(None, "my pattern");
    assert_eq!(untitled.file_name().unwrap(), "my_pattern.rrd");
    let chosen = super::state::RerunLog {
        path: Some(PathBuf::from("x/run.rrd")),
        ..Default::default()
    };
    assert_eq!(chosen.file_path(Some(p), "n"), PathBuf::from("x/run.rrd"));
}

#[test]
fn rerun_settings_are_commands_and_survive_the_app_state_json() {
    use super::state::RerunSink;
    let mut s = session(pleat());
    assert!(s.apply(Command::SetRerunSink(RerunSink::Viewer)));
    assert!(s.apply(Command::SetRerunAddress(" 10.0.0.2:9000 ".into())));
    assert!(s.apply(Command::SetRerunPath(Some(PathBuf::new()))));
    assert_eq!(s.state.rerun.path, None, "an empty path is the default");
    assert!(s.apply(Command::SetRerunPath(Some("a.rrd".into()))));
    assert_eq!(s.state.rerun.address, "10.0.0.2:9000");
    let back = State::from_json(&s.state.to_json()).unwrap();
    assert_eq!(back.rerun, s.state.rerun);
    // App states written before the toggle existed still load (logging off).
    let mut v: serde_json::Value = serde_json::from_str(&s.state.to_json()).unwrap();
    v.as_object_mut().unwrap().remove("rerun");
    let old = State::from_json(&v.to_string()).unwrap();
    assert!(!old.rerun.enabled);
}

/// Without the `rerun` feature the toggle is refused with a message saying how to build it,
/// and folding goes on as before.
#[cfg(not(feature = "rerun"))]
#[test]
fn rerun_toggle_without_the_feature_says_how_to_get_it() {
    let mut s = session(pleat());
    assert!(!s.apply(Command::SetRerunLogging(true)));
    assert!(!s.state.rerun.enabled);
    let m = s.state.message.clone().unwrap();
    assert_eq!(m.level, Level::Error);
    assert!(m.text.contains("--features rerun"), "{}", m.text);
    // Turning it off is fine; a state that says "on" (e.g. saved by a rerun build) folds
    // with a message instead of logging.
    assert!(s.apply(Command::SetRerunLogging(false)));
    s.state.rerun.enabled = true;
    assert!(s.apply(Command::SetMaxSteps(1)));
    assert!(s.apply(Command::StartFold));
    let m = s.state.message.clone().unwrap();
    assert!(m.text.contains("not logging to rerun"), "{}", m.text);
    assert!(s.wait_until(Duration::from_secs(60), |s| s.fold_job.is_none()));
    assert_eq!(s.fold_stop, Some(StopReason::StepLimit));
    assert_eq!(s.state.trajectory.len(), 2);
}

/// With the `rerun` feature: the toggle on, a short fold on the worker writes an `.rrd` that
/// decodes into the pattern, the steps and the analysis of the last step.
#[cfg(feature = "rerun")]
#[test]
fn rerun_toggle_logs_a_fold_on_the_worker_to_an_rrd_file() {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};

    let d = tmp_dir("rerun");
    let pattern_file = d.join("pleat.toml");
    let mut s = session(pleat());
    assert!(s.apply(Command::SaveAs(pattern_file.clone())));
    assert!(s.apply(Command::SetRerunLogging(true)));
    let rrd = d.join("pleat.rrd");
    assert!(
        s.state.message.as_ref().unwrap().text.contains("pleat.rrd"),
        "{:?}",
        s.state.message
    );
    assert!(s.apply(Command::SetMaxSteps(3)));
    assert!(s.apply(Command::StartFold));
    assert!(
        s.wait_until(Duration::from_secs(120), |s| s.fold_job.is_none()),
        "the fold did not end"
    );
    assert_eq!(s.fold_stop, Some(StopReason::StepLimit));
    let m = s.state.message.clone().unwrap();
    assert!(m.text.contains("logged to rerun"), "{}", m.text);
    // The worker finished the logger before it reported: the file is complete.
    let file = std::fs::File::open(&rrd).expect("the default NAME.rrd next to the pattern");
    assert!(file.metadata().unwrap().len() > 0);
    let msgs: Vec<LogMsg> = DecoderApp::decode_eager(std::io::BufReader::new(file))
        .expect("an .rrd stream")
        .map(|m| m.expect("a decodable message"))
        .collect();
    let mut entities = std::collections::BTreeSet::new();
    for m in &msgs {
        if let LogMsg::ArrowMsg(_, arrow) = m {
            let chunk = Chunk::from_arrow_msg(arrow).unwrap();
            entities.insert(chunk.entity_path().to_string());
        }
    }
    for e in [
        "/pattern/creases",
        "/cell/mesh",
        "/stats/strain/max",
        "/polar/K",
    ] {
        assert!(entities.contains(e), "{e} missing in {entities:?}");
    }
    // Off again: the next fold logs nothing.
    assert!(s.apply(Command::SetRerunLogging(false)));
    std::fs::remove_file(&rrd).unwrap();
    assert!(s.apply(Command::StartFold));
    assert!(s.wait_until(Duration::from_secs(120), |s| s.fold_job.is_none()));
    assert!(!rrd.exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_finished_fold_is_refined_in_the_background_with_an_error_estimate() {
    let mut s = session(pleat());
    assert!(s.apply(Command::SetQuality(Some(
        crate::pipeline::estimate::Quality::Preview
    ))));
    assert!(s.apply(Command::SetTargetMagnitude(20.0)));
    assert!(s.apply(Command::StartFold));
    assert!(s.wait_until(Duration::from_secs(120), |s| s.fold_job.is_none()));
    assert!(
        s.refine_job.is_some() || s.refined.is_some(),
        "no refinement started: {:?}",
        s.refine_status
    );
    assert!(
        s.wait_until(Duration::from_secs(300), |s| s.refine_job.is_none()),
        "the refinement did not finish"
    );
    let r = s
        .refined
        .clone()
        .unwrap_or_else(|| panic!("{:?}", s.refine_status));
    let last = s.state.trajectory.len() - 1;
    assert_eq!(r.analysis.key.step, last);
    assert_eq!(r.analysis.key.generation, s.state.mesh_generation);
    let e = r.estimate.expect("an error estimate");
    assert!(e.relative.k.is_finite() && e.relative.k > 0.0, "{e:?}");
    // Met: below the target on three meshes whose observed order is asymptotic.
    assert_eq!(
        r.meets_tolerance,
        Some(e.relative.k <= 0.10 && crate::pipeline::estimate::is_asymptotic(e.observed_order))
    );
    assert!(r.levels.len() >= 3, "{:?}", r.levels);
    // Folded to the magnitude the preview reached.
    let m = s.state.trajectory.steps[last].fold_magnitude_deg;
    assert!(
        (r.analysis.magnitude_deg - m).abs() < 0.1,
        "{} vs {m}",
        r.analysis.magnitude_deg
    );
    // An edit forgets the refinement.
    assert!(s.apply(Command::ToggleAssignment(0)));
    assert!(s.refined.is_none() && s.refine_job.is_none());
}

#[test]
fn crease_model_and_bending_operator_reach_the_analysis() {
    let mut s = session(pleat());
    assert!(s.wait_until(Duration::from_secs(60), |s| s.analysis_current.is_some()));
    let hinge = s.analysis_current.clone().unwrap().stiffness;
    assert!(s.apply(Command::SetCreaseModel(
        crate::homogenize::ResetCreaseModel::Paper
    )));
    assert_eq!(
        s.state.run_settings().homogenize.crease_model,
        crate::homogenize::ResetCreaseModel::Paper
    );
    // The flat pleat bends across its creases: the paper's crease (the facets' bending
    // stiffness) differs from the physical hinge in D.
    assert!(
        s.wait_until(Duration::from_secs(60), |s| s
            .analysis_current
            .as_ref()
            .is_some_and(|a| a.stiffness != hinge)),
        "the analysis did not follow the crease model"
    );
    assert!(s.apply(Command::SetBending(
        crate::shell::energy::BendingModel::Paper
    )));
    assert_eq!(
        s.state.run_settings().homogenize.bending,
        crate::shell::energy::BendingModel::Paper
    );
}

#[test]
fn exports_of_the_exchange_formats_write_files_that_read_back() {
    let d = tmp_dir("exchange-export");
    let mut s = session(pleat());
    assert!(s.apply(Command::ExportSvg(d.join("p.svg"))));
    assert!(s.apply(Command::ExportFold(d.join("p.fold"))));
    assert!(s.apply(Command::ExportStl(d.join("p.stl"))));
    // The FOLD file carries the cell exactly.
    let back = crate::exchange::import_file(&d.join("p.fold"), &Default::default()).unwrap();
    assert_eq!(back.pattern.lattice, s.state.pattern.lattice);
    assert_eq!(back.pattern.creases.len(), s.state.pattern.creases.len());
    // Binary STL: 80-byte header, a count, 50 bytes per facet.
    let stl = std::fs::read(d.join("p.stl")).unwrap();
    let n = u32::from_le_bytes(stl[80..84].try_into().unwrap()) as usize;
    assert!(
        n > 0 && stl.len() == 84 + 50 * n,
        "{n} facets, {} bytes",
        stl.len()
    );
    assert!(
        std::fs::read_to_string(d.join("p.svg"))
            .unwrap()
            .contains("<svg")
    );
    // Opening the SVG imports its cell, unsaved, to be saved beside it as TOML.
    assert!(s.apply(Command::Open(d.join("p.svg"))));
    assert_eq!(s.state.pattern.creases.len(), pleat().creases.len());
    assert!(s.state.dirty);
    assert_eq!(s.state.pattern_path, Some(d.join("p.toml")));
}

/// The sheet scene through the session: shown once the step's K is there, bent by its handle.
#[test]
fn sheet_scene_shows_a_plate_of_the_shown_step_and_follows_the_handle() {
    let mut s = session(pleat());
    assert!(
        s.wait_until(Duration::from_secs(60), |s| s.analysis_current.is_some()),
        "no analysis of the flat step"
    );
    use crate::app::sheet::{SheetCommand, SheetPreset};
    s.apply(Command::Sheet(SheetCommand::SetTiles([3, 3])));
    assert!(s.apply(Command::Sheet(SheetCommand::Show(true))));
    assert!(s.sheet.plate_mesh().is_some());
    assert!(s.apply(Command::Sheet(SheetCommand::SetPreset(SheetPreset::Twist))));
    assert!(s.apply(Command::Sheet(SheetCommand::SetAmount(10.0))));
    let (x, t) = s.sheet.plate_mesh().unwrap();
    assert!(t.len() > 100);
    assert!(x.iter().any(|p| p.z.abs() > 1e-5), "twisted out of plane");
    assert!(
        s.state
            .message
            .as_ref()
            .is_none_or(|m| m.level != super::state::Level::Error)
    );
}

#[test]
fn a_fold_that_snapped_through_says_where_in_its_message() {
    use crate::fold::Snap;
    assert_eq!(super::session::snaps_text(&[]), "");
    let snap = |step, from_deg, to_deg| Snap {
        step,
        from_deg,
        to_deg,
        energy_j: [3.2e-3, 1.5e-3],
        newton_iterations: 95,
    };
    assert_eq!(
        super::session::snaps_text(&[snap(12, 16.384, 20.306), snap(20, 25.0, 27.5)]),
        "; snapped through to another branch at step 12 (16.38 -> 20.31 deg), step 20 (25.00 -> 27.50 deg)"
    );
}
