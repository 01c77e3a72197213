//! The app state plus what works on it: the folding, modes and analysis workers, autosave and
//! the exports. The window calls [`Session::apply`] with the frame's commands after drawing
//! and [`Session::poll`] once per frame; tests do the same without a window.

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec2;

use super::autosave;
use super::command::Command;
use super::edit;
use super::fields::FieldRest;
use super::params::FamilyParams;
use super::refine::{RefineEvent, RefineJob, Refined};
use super::state::{
    DragTarget, EDITOR_SOURCE, FoldStatus, ModeSummary, RerunSink, State, Trajectory,
    is_draft_error,
};
use super::worker::{
    AnalysisKey, AnalysisRequest, AnalysisResult, AnalysisWorker, FoldEvent, FoldJob, FoldLogging,
    ModesJob,
};
use crate::analysis::plot::{PlotCrease, PlotInput, write_plot};
use crate::fold::{CreaseMode, FoldOutcome, FoldSettings, Snap, StopReason, trajectory};
use crate::library;
use crate::log::RunLogger;
use crate::pattern::Pattern;
use crate::state::CellState;

/// The app state and its workers.
pub struct Session {
    /// The state the panels draw.
    pub state: State,
    /// The fold in progress (kept until it reports that it finished).
    pub fold_job: Option<FoldJob>,
    modes_job: Option<ModesJob>,
    /// The full crease modes of the current mesh (for trajectory export).
    pub crease_modes: Vec<CreaseMode>,
    /// Settings of the last fold started.
    pub fold_settings: FoldSettings,
    /// Why the last fold stopped.
    pub fold_stop: Option<StopReason>,
    analysis: AnalysisWorker,
    /// The analysis shown (newest first) and the one before it (drawn faded).
    pub analysis_current: Option<AnalysisResult>,
    /// The previous analysis.
    pub analysis_previous: Option<AnalysisResult>,
    /// Why the last analysis failed.
    pub analysis_error: Option<String>,
    /// The background refinement of the finished fold, while it runs.
    pub refine_job: Option<RefineJob>,
    /// Its result, shown in place of the preview analysis of the fold's last step.
    pub refined: Option<Refined>,
    /// What the refinement is doing, or why it failed.
    pub refine_status: Option<String>,
    last_request: Option<AnalysisKey>,
    fields: Option<(u64, FieldRest)>,
    drag_start: Option<Pattern>,
    /// Write autosaves (off in most tests).
    pub autosave_enabled: bool,
    /// The folder autosaves go to ([`autosave::default_dir`] unless a test says otherwise).
    pub autosave_dir: PathBuf,
    last_autosave: Instant,
    /// Where the last autosave went.
    pub last_autosave_path: Option<PathBuf>,
    /// A screenshot the window is to take and save here.
    pub pending_screenshot: Option<PathBuf>,
    /// Parameters of the pattern family, when the pattern came from one.
    pub family: Option<FamilyParams>,
    /// The sheet scene (a plate of the shown step's material, the native tiles on request).
    pub sheet: super::sheet::SheetSession,
    /// The family and its values before each edit, beside `state.history.undo`.
    family_undo: Vec<FamilySnapshot>,
    /// The family and its values of each undone edit, beside `state.history.redo`.
    family_redo: Vec<FamilySnapshot>,
}

/// Which family (by name) the sliders showed, with their values; `None`: no family.
type FamilySnapshot = Option<(String, Vec<f64>)>;

impl Session {
    /// A session on `state`; meshes the pattern and starts the modes and the flat analysis.
    pub fn new(state: State) -> Self {
        Self::with_autosave_dir(state, autosave::default_dir())
    }

    /// [`Session::new`] with autosaves in `autosave_dir`.
    pub fn with_autosave_dir(state: State, autosave_dir: PathBuf) -> Self {
        let mut s = Self {
            state,
            fold_job: None,
            modes_job: None,
            crease_modes: Vec::new(),
            fold_settings: FoldSettings::default(),
            fold_stop: None,
            analysis: AnalysisWorker::new(),
            analysis_current: None,
            analysis_previous: None,
            analysis_error: None,
            refine_job: None,
            refined: None,
            refine_status: None,
            last_request: None,
            fields: None,
            drag_start: None,
            autosave_enabled: true,
            autosave_dir,
            last_autosave: Instant::now(),
            last_autosave_path: None,
            pending_screenshot: None,
            family: None,
            sheet: Default::default(),
            family_undo: Vec::new(),
            family_redo: Vec::new(),
        };
        s.pattern_changed();
        if let Some(p) = s.state.pattern_path.clone() {
            s.state.pending_restore =
                autosave::newer_autosave(&s.autosave_dir, &p, &s.state.pattern);
        }
        s
    }

    /// A session on the default pattern of library family `name`, its sliders shown.
    pub fn from_family(name: &str) -> Result<Self, String> {
        let fam = FamilyParams::library(library::family(name).map_err(|e| e.to_string())?);
        let pattern = fam.generate()?;
        let mut s = Self::new(State::new(pattern, None));
        s.family = Some(fam);
        Ok(s)
    }

    /// Opens a pattern file in a new session.
    pub fn open(path: &Path) -> Result<Self, String> {
        Self::open_with_autosave_dir(path, autosave::default_dir())
    }

    /// [`Session::open`] with autosaves in `autosave_dir`.
    pub fn open_with_autosave_dir(path: &Path, autosave_dir: PathBuf) -> Result<Self, String> {
        let p = Pattern::load(path).map_err(|e| e.to_string())?;
        Ok(Self::with_autosave_dir(
            State::new(p, Some(path.to_path_buf())),
            autosave_dir,
        ))
    }

    /// Applies the commands of one frame, in order.
    pub fn apply_all(&mut self, cmds: impl IntoIterator<Item = Command>) {
        for c in cmds {
            self.apply(c);
        }
    }

    /// Applies one command. Refused commands leave the state unchanged and set an error
    /// message; the return value says whether the command took effect.
    pub fn apply(&mut self, cmd: Command) -> bool {
        match cmd {
            Command::Sheet(c) => {
                use super::sheet::SheetCommand as S;
                let reframe = matches!(c, S::Show(_) | S::SetTiles(_));
                let settings = self.state.run_settings();
                let ctx = self.sheet_context(&settings);
                let ok = self.sheet.apply(c, &ctx);
                if reframe {
                    self.apply(Command::ResetCamera);
                }
                if let (false, Some(s)) = (ok, self.sheet.status.clone()) {
                    self.state.error(s);
                }
                ok
            }
            Command::AddCrease(c) => {
                let new = edit::add_crease(&self.state.pattern, c);
                self.edit(new, "crease added")
            }
            Command::DeleteCrease(i) => match edit::delete_crease(&self.state.pattern, i) {
                Ok(new) => {
                    let ok = self.edit(new, "crease deleted");
                    if ok {
                        self.state.selected_crease = None;
                    }
                    ok
                }
                Err(e) => self.refuse(e.to_string()),
            },
            Command::ToggleAssignment(i) => match edit::toggle_assignment(&self.state.pattern, i) {
                Ok(new) => self.edit(new, "assignment flipped"),
                Err(e) => self.refuse(e.to_string()),
            },
            Command::MovePoint { point, to } => {
                match edit::move_point(&self.state.pattern, point, to, false) {
                    Ok(new) => self.edit(new, "point moved"),
                    Err(e) => self.refuse(e.to_string()),
                }
            }
            Command::SetLattice(l) => {
                let new = edit::set_lattice(&self.state.pattern, l);
                self.edit(new, "lattice changed")
            }
            Command::ReplacePattern(p) => self.edit(p, "pattern regenerated"),
            Command::ChooseFamily(name) => self.choose_family(&name),
            Command::SetFamilyParam { index, value } => self.set_family_param(index, value),
            Command::BeginDrag(t) => {
                self.drag_start = Some(self.state.pattern.clone());
                self.state.drag = Some(t);
                true
            }
            Command::DragTo(to) => self.drag_to(to),
            Command::EndDrag => self.end_drag(),
            Command::SelectCrease(i) => {
                self.state.selected_crease = i.filter(|&i| i < self.state.pattern.creases.len());
                true
            }
            Command::SetTool(t) => {
                self.state.editor.tool = t;
                true
            }
            Command::SetNewAssignment(a) => {
                self.state.editor.new_assignment = a;
                true
            }
            Command::SetSnap(b) => {
                self.state.editor.snap = b;
                true
            }
            Command::Undo => self.undo(),
            Command::Redo => self.redo(),
            Command::SetEdgeLength(l) => {
                if let Some(v) = l
                    && !(v.is_finite() && v > 0.0)
                {
                    return self.refuse(format!("edge length must be positive, got {v}"));
                }
                self.state.edge_length_override = l;
                self.pattern_changed();
                true
            }
            Command::Open(path) => self.open_file(&path),
            Command::Save => match self.state.pattern_path.clone() {
                Some(p) => self.save_to(&p),
                None => self.refuse("the pattern has no file yet: use Save as"),
            },
            Command::SaveAs(p) => self.save_to(&p),
            Command::RestoreAutosave => {
                let Some(p) = self.state.pending_restore.take() else {
                    return self.refuse("no autosave to restore");
                };
                match autosave::read(&p) {
                    Ok(pat) => self.edit(pat, "autosave restored"),
                    Err(e) => self.refuse(e),
                }
            }
            Command::DiscardAutosave => {
                self.state.pending_restore = None;
                true
            }
            Command::StartFold => self.start_fold(false),
            Command::PauseFold => match &self.fold_job {
                Some(j) => {
                    j.set_paused(true);
                    self.state.fold_status = FoldStatus::Paused;
                    true
                }
                None => false,
            },
            Command::StepFold => self.step_fold(),
            Command::CancelFold => match &self.fold_job {
                Some(j) => {
                    j.cancel();
                    self.state.info("stopping the fold after the current step");
                    true
                }
                None => false,
            },
            Command::SelectStep(n) => {
                if self.state.trajectory.is_empty() {
                    return false;
                }
                let last = self.state.trajectory.len() - 1;
                self.state.selected_step = n.min(last);
                self.state.follow_latest = self.state.selected_step == last;
                self.request_analysis();
                true
            }
            Command::SetFollowLatest(b) => {
                self.state.follow_latest = b;
                true
            }
            Command::SelectMode(r) => {
                if r >= self.state.modes.len() {
                    return self.refuse(if self.state.modes.is_empty() {
                        "the crease modes are not computed yet".to_string()
                    } else {
                        format!("there is no crease mode {r}")
                    });
                }
                self.state.selected_mode = r;
                true
            }
            Command::SetTargetMagnitude(m) => {
                if !(m > 0.0 && m < 180.0) {
                    return self.refuse(format!(
                        "target magnitude must lie in (0, 180) degrees, got {m}"
                    ));
                }
                self.state.fold.target_magnitude_deg = m;
                true
            }
            Command::SetPlasticReset(r) => {
                if self.state.plastic_reset != r {
                    self.state.plastic_reset = r;
                    self.homogenization_changed();
                }
                true
            }
            Command::SetCreaseModel(m) => {
                if self.state.crease_model != m {
                    self.state.crease_model = m;
                    self.homogenization_changed();
                }
                true
            }
            Command::SetBending(b) => {
                if self.state.bending != b {
                    self.state.bending = b;
                    self.homogenization_changed();
                }
                true
            }
            Command::SetQuality(q) => {
                if self.state.quality != q {
                    self.state.quality = q;
                    self.start_refinement();
                }
                true
            }
            Command::SetMaxSteps(n) => {
                self.state.fold.max_steps = n.max(1);
                true
            }
            Command::SetRerunLogging(on) => self.set_rerun_logging(on),
            Command::SetRerunSink(k) => {
                self.state.rerun.sink = k;
                true
            }
            Command::SetRerunPath(p) => {
                self.state.rerun.path = p.filter(|p| !p.as_os_str().is_empty());
                true
            }
            Command::SetRerunAddress(a) => {
                self.state.rerun.address = a.trim().to_owned();
                true
            }
            Command::SetTiles(t) => {
                self.state.view.tiles = [t[0].clamp(1, 12), t[1].clamp(1, 12)];
                true
            }
            Command::SetColorMode(m) => {
                self.state.view.color_mode = m;
                true
            }
            Command::SetWireframe(b) => {
                self.state.view.wireframe = b;
                true
            }
            Command::SetShowCreases(b) => {
                self.state.view.show_creases = b;
                true
            }
            Command::Orbit(d) => {
                self.state.view.camera.orbit(d);
                true
            }
            Command::Pan(d, h) => {
                self.state.view.camera.pan(d, h);
                true
            }
            Command::Zoom(f) => {
                self.state.view.camera.zoom(f);
                true
            }
            Command::ResetCamera => {
                let l = self.state.pattern.lattice;
                // The sheet scene frames its own tiles.
                let t = if self.sheet.controls.shown {
                    self.sheet.controls.tiles
                } else {
                    self.state.view.tiles
                };
                self.state.view.camera = Default::default();
                self.state.view.camera.frame_cell(&l, t);
                true
            }
            Command::Screenshot(p) => {
                self.pending_screenshot = Some(p);
                true
            }
            Command::ExportPlot(p) => self.export_plot(&p),
            Command::ExportState(p) => self.export_state(&p),
            Command::ExportSvg(p) => {
                let tiles = self.state.view.tiles;
                let svg = crate::exchange::svg::write_svg(
                    &self.state.pattern,
                    tiles,
                    crate::exchange::svg::SvgStyle::OrigamiSimulator,
                );
                self.write_export(&p, svg.as_bytes(), "crease pattern (SVG)")
            }
            Command::ExportFold(p) => {
                let fold = crate::exchange::fold::write_fold_pattern(&self.state.pattern, [1, 1]);
                self.write_export(&p, fold.as_bytes(), "cell (FOLD)")
            }
            Command::ExportStl(p) => {
                let (Some(mesh), Some(c)) = (self.state.mesh.clone(), self.state.selected_config())
                else {
                    return self.refuse("no mesh to export");
                };
                let t =
                    crate::mesh::obj::tile(&mesh, &c.positions, c.ta, c.tb, self.state.view.tiles);
                let stl = crate::exchange::stl::write_stl(&self.state.pattern.name, &t);
                self.write_export(&p, &stl, "tiled sheet (STL)")
            }
            Command::ExportTrajectory(p) => self.export_trajectory(&p),
            Command::SaveAppState(p) => {
                match crate::pattern::write_atomic(&p, self.state.to_json().as_bytes()) {
                    Ok(()) => {
                        self.state
                            .info(format!("app state written to {}", p.display()));
                        true
                    }
                    Err(e) => self.refuse(format!("{}: {e}", p.display())),
                }
            }
        }
    }

    /// Writes an export atomically and says so (or why not).
    fn write_export(&mut self, path: &Path, bytes: &[u8], what: &str) -> bool {
        if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            let _ = std::fs::create_dir_all(d);
        }
        match crate::pattern::write_atomic(path, bytes) {
            Ok(()) => {
                self.state
                    .info(format!("{what} written to {}", path.display()));
                true
            }
            Err(e) => self.refuse(format!("{}: {e}", path.display())),
        }
    }

    fn refuse(&mut self, message: impl Into<String>) -> bool {
        self.state.error(message);
        false
    }

    /// Accepts `new` as an edit unless it fails validation for a reason other than a crease
    /// end still to be joined (a draft); one undo step; meshes again and autosaves.
    fn edit(&mut self, new: Pattern, what: &str) -> bool {
        if let Err(e) = new.validate(EDITOR_SOURCE)
            && !is_draft_error(&e)
        {
            return self.refuse(format!("edit refused: {e}"));
        }
        if new == self.state.pattern {
            return false;
        }
        let old = std::mem::replace(&mut self.state.pattern, new);
        self.push_history(old);
        self.state.dirty = true;
        self.pattern_changed();
        self.state.info(what);
        self.autosave();
        true
    }

    /// Records `before` (and the family shown) as one undo step.
    fn push_history(&mut self, before: Pattern) {
        self.state.history.push(before);
        // Keep one snapshot per undo step, aligned with the newest steps (steps from before
        // this session, e.g. of a loaded app state, show no family).
        let older = self.state.history.undo.len() - 1;
        if self.family_undo.len() > older {
            let excess = self.family_undo.len() - older;
            self.family_undo.drain(..excess);
        } else {
            let missing = older - self.family_undo.len();
            self.family_undo
                .splice(0..0, std::iter::repeat_n(None, missing));
        }
        self.family_undo.push(self.family_snapshot());
        self.family_redo.clear();
    }

    fn family_snapshot(&self) -> FamilySnapshot {
        self.family.as_ref().map(|f| (f.family.clone(), f.values()))
    }

    /// Shows the family of a snapshot again (rebuilt from the library when another one is
    /// shown now).
    fn restore_family(&mut self, snapshot: FamilySnapshot) {
        let Some((name, values)) = snapshot else {
            self.family = None;
            return;
        };
        if let Some(f) = &mut self.family
            && f.family == name
        {
            f.set_values(&values);
            return;
        }
        self.family = library::family(&name).ok().map(|f| {
            let mut p = FamilyParams::library(f);
            p.set_values(&values);
            p
        });
    }

    fn choose_family(&mut self, name: &str) -> bool {
        let fam = match library::family(name) {
            Ok(f) => FamilyParams::library(f),
            Err(e) => return self.refuse(e.to_string()),
        };
        let pattern = match fam.generate() {
            Ok(p) => p,
            Err(e) => return self.refuse(e),
        };
        if pattern != self.state.pattern && !self.edit(pattern, &format!("family {name}")) {
            return false;
        }
        self.family = Some(fam);
        true
    }

    fn set_family_param(&mut self, index: usize, value: f64) -> bool {
        let Some(fam) = &self.family else {
            return self.refuse("no pattern family is shown");
        };
        let pattern = match fam.try_value(index, value) {
            Ok(p) => p,
            Err(e) => return self.refuse(e),
        };
        if pattern != self.state.pattern && !self.edit(pattern, "pattern regenerated") {
            return false;
        }
        if let Some(f) = &mut self.family {
            f.params[index].value = value;
        }
        true
    }

    fn drag_to(&mut self, to: DVec2) -> bool {
        let Some(target) = self.state.drag else {
            return false;
        };
        let Some(start) = &self.drag_start else {
            return false;
        };
        let new = match target {
            // Move from the drag's start pattern, so vertex groups stay those at the start.
            DragTarget::Point(p) => match edit::move_point(start, p, to, false) {
                Ok(n) => n,
                Err(e) => return self.refuse(e.to_string()),
            },
            DragTarget::Lattice(v) => {
                let l = edit::lattice_with(&start.lattice, v, to);
                edit::set_lattice(start, l)
            }
        };
        match new.validate(EDITOR_SOURCE) {
            Err(e) if !is_draft_error(&e) => {
                // Keep the last good position; say why this one is refused.
                self.state.error(format!("edit refused: {e}"));
                false
            }
            r => {
                self.state.validation = r.err().map(|e| e.to_string());
                self.state.pattern = new;
                true
            }
        }
    }

    fn end_drag(&mut self) -> bool {
        self.state.drag = None;
        let Some(start) = self.drag_start.take() else {
            return false;
        };
        if start == self.state.pattern {
            return false;
        }
        self.push_history(start);
        self.state.dirty = true;
        self.pattern_changed();
        self.autosave();
        true
    }

    fn undo(&mut self) -> bool {
        let Some(prev) = self.state.history.undo.pop() else {
            return self.refuse("nothing to undo");
        };
        let cur = std::mem::replace(&mut self.state.pattern, prev);
        self.state.history.redo.push(cur);
        let snapshot = if self.family_undo.len() > self.state.history.undo.len() {
            self.family_undo.pop()
        } else {
            None
        };
        self.family_redo.push(self.family_snapshot());
        if let Some(f) = snapshot {
            self.restore_family(f);
        }
        self.after_history_move();
        true
    }

    fn redo(&mut self) -> bool {
        let Some(next) = self.state.history.redo.pop() else {
            return self.refuse("nothing to redo");
        };
        let cur = std::mem::replace(&mut self.state.pattern, next);
        self.state.history.undo.push(cur);
        let snapshot = if self.family_redo.len() > self.state.history.redo.len() {
            self.family_redo.pop()
        } else {
            None
        };
        self.family_undo.push(self.family_snapshot());
        if let Some(f) = snapshot {
            self.restore_family(f);
        }
        self.after_history_move();
        true
    }

    fn after_history_move(&mut self) {
        self.state.dirty = true;
        if self
            .state
            .selected_crease
            .is_some_and(|i| i >= self.state.pattern.creases.len())
        {
            self.state.selected_crease = None;
        }
        self.pattern_changed();
        self.autosave();
    }

    /// The pattern (or mesh settings) changed: stop the fold, mesh again, start the modes and
    /// the flat analysis.
    fn pattern_changed(&mut self) {
        if let Some(j) = self.fold_job.take() {
            j.cancel();
        }
        self.stop_refinement();
        self.state.fold_status = FoldStatus::Idle;
        self.fold_stop = None;
        self.crease_modes.clear();
        self.fields = None;
        self.analysis_previous = self.analysis_current.take();
        self.analysis_error = None;
        if self.state.remesh() {
            let mesh = self.state.mesh.clone().expect("meshed");
            self.modes_job = Some(ModesJob::start(
                mesh,
                self.state.pattern.material,
                self.state.run_settings(),
                self.state.mesh_generation,
            ));
        } else {
            self.modes_job = None;
        }
        if self.state.selected_mode >= self.state.modes.len().max(1) {
            self.state.selected_mode = 0;
        }
        self.request_analysis();
    }

    fn open_file(&mut self, path: &Path) -> bool {
        // A drawing of another tool (SVG, FOLD) is imported: its unit cell is found and the
        // pattern is kept unsaved, to be saved as NAME.toml beside the drawing.
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let imported = matches!(ext.as_deref(), Some("svg" | "fold"));
        let loaded = if imported {
            crate::exchange::import_file(path, &Default::default())
                .map(|i| (i.pattern, path.with_extension("toml")))
                .map_err(|e| e.to_string())
        } else {
            Pattern::load(path)
                .map(|p| (p, path.to_path_buf()))
                .map_err(|e| e.to_string())
        };
        match loaded {
            Ok((p, pattern_path)) => {
                if let Some(j) = self.fold_job.take() {
                    j.cancel();
                }
                let mut st = State::new(p, Some(pattern_path.clone()));
                st.dirty = imported;
                st.view.tiles = self.state.view.tiles;
                st.view.color_mode = self.state.view.color_mode;
                st.fold = self.state.fold;
                st.editor = self.state.editor;
                st.rerun = self.state.rerun.clone();
                self.state = st;
                self.family = None;
                self.family_undo.clear();
                self.family_redo.clear();
                self.analysis_current = None;
                self.pattern_changed();
                self.analysis_previous = None;
                self.state.pending_restore = autosave::newer_autosave(
                    &self.autosave_dir,
                    &pattern_path,
                    &self.state.pattern,
                );
                self.state.info(if imported {
                    format!(
                        "imported {} (its unit cell); Save writes {}",
                        path.display(),
                        pattern_path.display()
                    )
                } else {
                    format!("opened {}", path.display())
                });
                true
            }
            Err(e) => self.refuse(e),
        }
    }

    fn save_to(&mut self, path: &Path) -> bool {
        match self.state.pattern.save(path) {
            Ok(()) => {
                let dir = &self.autosave_dir;
                let old_autosave = autosave::path_for(dir, self.state.pattern_path.as_deref());
                self.state.pattern_path = Some(path.to_path_buf());
                self.state.dirty = false;
                for a in [old_autosave, autosave::path_for(dir, Some(path))] {
                    if a.exists() {
                        let _ = std::fs::remove_file(&a);
                    }
                }
                self.state.info(format!("saved {}", path.display()));
                true
            }
            Err(e) => self.refuse(format!("not saved: {e}")),
        }
    }

    /// Writes the autosave now (when enabled and there are unsaved changes).
    pub fn autosave(&mut self) {
        self.last_autosave = Instant::now();
        if !self.autosave_enabled || !self.state.dirty {
            return;
        }
        let path = autosave::path_for(&self.autosave_dir, self.state.pattern_path.as_deref());
        match autosave::write(&path, &self.state.pattern) {
            Ok(()) => self.last_autosave_path = Some(path),
            Err(e) => self
                .state
                .error(format!("autosave to {} failed: {e}", path.display())),
        }
    }

    fn start_fold(&mut self, single: bool) -> bool {
        if let Some(j) = &self.fold_job {
            if single {
                j.set_paused(true);
                j.single_step();
                self.state.fold_status = FoldStatus::Paused;
            } else {
                j.set_paused(false);
                self.state.fold_status = FoldStatus::Running;
            }
            return true;
        }
        let Some(mesh) = self.state.mesh.clone() else {
            let why = self
                .state
                .validation
                .clone()
                .unwrap_or_else(|| "the pattern has no mesh".into());
            return self.refuse(format!("cannot fold: {why}"));
        };
        let settings = self.state.run_settings();
        self.fold_settings = settings.fold;
        self.fold_stop = None;
        self.state.trajectory = Trajectory::default();
        self.state.selected_step = 0;
        self.state.follow_latest = true;
        let (logging, log_message) = self.open_fold_log();
        self.fold_job = Some(FoldJob::start(
            mesh,
            self.state.pattern.material,
            settings,
            self.state.mesh_generation,
            (single, usize::from(single)),
            logging,
        ));
        self.state.fold_status = if single {
            FoldStatus::Paused
        } else {
            FoldStatus::Running
        };
        match log_message {
            None => self.state.info("folding"),
            Some(Ok(to)) => self.state.info(format!("folding, logging to {to}")),
            Some(Err(e)) => self
                .state
                .error(format!("folding, but not logging to rerun: {e}")),
        }
        true
    }

    /// Opens the rerun logger of a fold about to start when the toggle is on: the logging to
    /// hand the worker, and what to tell the user (`Ok`: where it logs).
    fn open_fold_log(&self) -> (Option<FoldLogging>, Option<Result<String, String>>) {
        let r = &self.state.rerun;
        if !r.enabled {
            return (None, None);
        }
        let (path, name) = (self.state.pattern_path.as_deref(), &self.state.pattern.name);
        let opened = match r.sink {
            RerunSink::File => {
                let file = r.file_path(path, name);
                if let Some(d) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
                    let _ = std::fs::create_dir_all(d);
                }
                RunLogger::to_file(&file)
            }
            RerunSink::Viewer => RunLogger::connect(Some(&r.address)),
        };
        match opened {
            Ok(mut logger) => {
                logger.set_recording_name(name);
                let logging = FoldLogging {
                    logger,
                    pattern: self.state.pattern.clone(),
                };
                (Some(logging), Some(Ok(r.describe(path, name))))
            }
            Err(e) => (None, Some(Err(e.to_string()))),
        }
    }

    /// The "log to rerun" toggle; refused with a message saying how to get it in a build
    /// without the `rerun` feature.
    fn set_rerun_logging(&mut self, on: bool) -> bool {
        if on && !crate::log::AVAILABLE {
            return self.refuse(format!(
                "foldmat was built without the rerun feature: {} to log folds to rerun",
                crate::log::BUILD_HINT
            ));
        }
        self.state.rerun.enabled = on;
        if on {
            let to = self
                .state
                .rerun
                .describe(self.state.pattern_path.as_deref(), &self.state.pattern.name);
            let when = if self.fold_job.is_some() {
                "the next fold"
            } else {
                "folds"
            };
            self.state.info(format!("{when} will be logged to {to}"));
        } else {
            self.state.info("not logging to rerun");
        }
        true
    }

    fn step_fold(&mut self) -> bool {
        if self.fold_job.is_none()
            && !self.state.trajectory.is_empty()
            && self.state.selected_step + 1 < self.state.trajectory.len()
        {
            let n = self.state.selected_step + 1;
            return self.apply(Command::SelectStep(n));
        }
        self.start_fold(true)
    }

    /// Takes what the workers sent and runs the timed autosave; returns whether anything
    /// changed (so the window repaints).
    pub fn poll(&mut self) -> bool {
        let mut changed = self.poll_refinement() | self.poll_sheet();
        // Fold events.
        let mut finished = None;
        if let Some(job) = &self.fold_job {
            let generation = job.generation;
            while let Ok(ev) = job.events.try_recv() {
                changed = true;
                match ev {
                    FoldEvent::Step(b) if generation == self.state.mesh_generation => {
                        let (step, config) = *b;
                        self.state.trajectory.steps.push(step);
                        self.state.trajectory.states.push(config);
                        if self.state.follow_latest {
                            self.state.selected_step = self.state.trajectory.len() - 1;
                        }
                    }
                    FoldEvent::Step(_) => {}
                    FoldEvent::Finished(f) => finished = Some(f),
                }
            }
        }
        if changed && self.state.follow_latest {
            self.request_analysis();
        }
        if let Some(f) = finished {
            self.fold_job = None;
            self.state.fold_status = FoldStatus::Idle;
            if !f.modes.is_empty() {
                self.state.modes = f.modes.iter().map(ModeSummary::from).collect();
                self.crease_modes = f.modes;
            }
            let last = self
                .state
                .trajectory
                .steps
                .last()
                .copied()
                .unwrap_or_default();
            let logged = match &f.log {
                None => String::new(),
                Some(Ok(())) => "; logged to rerun".to_owned(),
                Some(Err(e)) => format!("; rerun logging stopped: {e}"),
            };
            let logged = format!("{}{logged}", snaps_text(&f.snaps));
            match f.stop {
                Ok(stop) => {
                    self.fold_stop = Some(stop);
                    if stop != StopReason::Cancelled {
                        self.start_refinement();
                    }
                    let text = format!(
                        "fold stopped ({stop:?}) at {:.2} deg after {} steps in {:.1} s{logged}",
                        last.fold_magnitude_deg, last.step, f.time_s
                    );
                    if matches!(f.log, Some(Err(_))) {
                        self.state.error(text);
                    } else {
                        self.state.info(text);
                    }
                }
                Err(e) => {
                    // The steps before the failed one stay, and export as a stopped fold.
                    if !self.state.trajectory.is_empty() {
                        self.fold_stop = Some(StopReason::StepFailed);
                    }
                    self.state.error(format!("{e}{logged}"));
                }
            }
        }
        // Modes.
        if let Some(job) = &self.modes_job
            && let Ok(r) = job.result.try_recv()
        {
            changed = true;
            let generation = job.generation;
            self.modes_job = None;
            if generation == self.state.mesh_generation {
                match r {
                    Ok(m) => {
                        self.state.modes = m.iter().map(ModeSummary::from).collect();
                        self.crease_modes = m;
                        if self.state.selected_mode >= self.state.modes.len() {
                            self.state.selected_mode = 0;
                        }
                    }
                    Err(e) => self.state.error(format!("crease modes: {e}")),
                }
            }
        }
        // Analyses.
        while let Ok((key, r)) = self.analysis.results.try_recv() {
            changed = true;
            if key.generation != self.state.mesh_generation {
                continue;
            }
            match r {
                Ok(a) => {
                    if let Some(cur) = self.analysis_current.take()
                        && cur.key != a.key
                    {
                        self.analysis_previous = Some(cur);
                    }
                    self.analysis_current = Some(a);
                    self.analysis_error = None;
                }
                Err(e) => self.analysis_error = Some(format!("step {}: {e}", key.step)),
            }
        }
        if self.last_autosave.elapsed() >= autosave::INTERVAL {
            self.autosave();
        }
        changed
    }

    /// What the sheet scene needs of the shown step: its cell and, once analysed, its K.
    pub fn sheet_context<'a>(
        &self,
        settings: &'a crate::pipeline::RunSettings,
    ) -> super::sheet::SheetContext<'a> {
        let key = (self.state.mesh_generation, self.state.selected_step);
        let stiffness = self
            .analysis_current
            .as_ref()
            .filter(|a| a.key.generation == key.0 && a.key.step == key.1)
            .map(|a| a.stiffness);
        super::sheet::SheetContext {
            key,
            mesh: self.state.mesh.clone(),
            material: self.state.pattern.material,
            config: self.state.selected_config(),
            stiffness,
            settings,
        }
    }

    /// Rebuilds and solves the shown sheet when the shown step's K arrived or changed.
    fn poll_sheet(&mut self) -> bool {
        let mut changed = self.sheet.poll();
        if self.sheet.controls.shown {
            let settings = self.state.run_settings();
            let ctx = self.sheet_context(&settings);
            if ctx.stiffness.is_some() && self.sheet.plate_key() != Some(ctx.key) {
                self.sheet.update(&ctx);
                changed = true;
            }
        }
        changed
    }

    /// Whether a worker is busy (the window keeps repainting while one is).
    pub fn is_working(&self) -> bool {
        self.sheet.is_working()
            || self.fold_job.is_some()
            || self.modes_job.is_some()
            || self.refine_job.is_some()
            || self.analysis.is_working()
    }

    /// A homogenization setting changed: the same step is analysed (and refined) again.
    fn homogenization_changed(&mut self) {
        self.last_request = None;
        self.request_analysis();
        self.start_refinement();
    }

    /// Stops the background refinement and forgets its result.
    fn stop_refinement(&mut self) {
        if let Some(j) = self.refine_job.take() {
            j.cancel();
        }
        self.refined = None;
        self.refine_status = None;
    }

    /// Starts refining the fold's last step to the quality target (when one is set and a fold
    /// reached a step): the same pattern and settings, folded on finer meshes until K's
    /// estimated error meets the target.
    fn start_refinement(&mut self) {
        self.stop_refinement();
        let (Some(q), Some(last)) = (self.state.quality, self.state.trajectory.steps.last()) else {
            return;
        };
        if last.step == 0 || self.state.mesh.is_none() || self.fold_job.is_some() {
            return;
        }
        let mut settings = self.state.run_settings();
        // Refine from the preview's mesh size up (not from a coarser start).
        settings.mesh.edge_length = Some(
            self.state
                .edge_length_override
                .unwrap_or(self.state.pattern.mesh.target_edge_length),
        );
        settings.fold.target_magnitude_deg = last.fold_magnitude_deg;
        settings.accuracy.estimate = true;
        settings.accuracy.tolerance = Some(q.tolerance());
        let key = AnalysisKey {
            generation: self.state.mesh_generation,
            step: self.state.trajectory.len() - 1,
        };
        self.refine_status = Some(format!("refining to {:.0} % ...", 100.0 * q.tolerance()));
        self.refine_job = Some(RefineJob::start(self.state.pattern.clone(), settings, key));
    }

    /// Takes the refinement's events.
    fn poll_refinement(&mut self) -> bool {
        let Some(job) = &self.refine_job else {
            return false;
        };
        let mut changed = false;
        let mut done = None;
        while let Ok(ev) = job.events.try_recv() {
            changed = true;
            match ev {
                RefineEvent::Level { index, vertices } => {
                    self.refine_status =
                        Some(format!("refining: mesh {index}, {vertices} vertices ..."));
                }
                RefineEvent::Done(r) => done = Some(*r),
            }
        }
        if let Some(r) = done {
            self.refine_job = None;
            match r {
                Ok(refined) => {
                    self.refine_status = None;
                    self.refined = Some(refined);
                }
                Err(e) => self.refine_status = Some(format!("refinement failed: {e}")),
            }
        }
        changed
    }

    /// Asks for the analysis of the selected step (unless it was the last request).
    pub fn request_analysis(&mut self) {
        let Some(mesh) = self.state.mesh.clone() else {
            return;
        };
        let key = AnalysisKey {
            generation: self.state.mesh_generation,
            step: self.state.selected_step,
        };
        if self.last_request == Some(key) {
            return;
        }
        let Some(config) = self.state.selected_config() else {
            return;
        };
        self.last_request = Some(key);
        let magnitude_deg = self
            .state
            .trajectory
            .steps
            .get(self.state.selected_step)
            .map_or(0.0, |s| s.fold_magnitude_deg);
        self.analysis.request(AnalysisRequest {
            key,
            mesh,
            material: self.state.pattern.material,
            config,
            settings: self.state.run_settings(),
            magnitude_deg,
        });
    }

    /// Waits (polling) until `done` holds or `timeout` passes; for tests and scripted runs.
    pub fn wait_until(
        &mut self,
        timeout: std::time::Duration,
        mut done: impl FnMut(&Session) -> bool,
    ) -> bool {
        let t = Instant::now();
        loop {
            self.poll();
            if done(self) {
                return true;
            }
            if t.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }

    /// The per-triangle colour field of the selected step for the current colour mode.
    pub fn field(&mut self) -> Option<Vec<f64>> {
        use super::state::ColorMode;
        let mesh = self.state.mesh.clone()?;
        if self.state.view.color_mode == ColorMode::MountainValley {
            return None;
        }
        if self
            .fields
            .as_ref()
            .is_none_or(|(g, _)| *g != self.state.mesh_generation)
        {
            let rest = FieldRest::new(&mesh, self.state.pattern.material).ok()?;
            self.fields = Some((self.state.mesh_generation, rest));
        }
        let config = self.state.selected_config()?;
        let rest = &self.fields.as_ref()?.1;
        Some(match self.state.view.color_mode {
            ColorMode::MembraneStrain => rest.membrane_strain(&config),
            _ => rest.bending_density(&config, mesh.triangles.len()),
        })
    }

    /// The creases of the pattern as polylines, for the analysis plot.
    pub fn plot_creases(&self) -> Vec<PlotCrease> {
        let scale = self.state.pattern.cell_scale();
        self.state
            .pattern
            .creases
            .iter()
            .map(|c| PlotCrease {
                points: edit::polyline(&c.curve, scale),
                assignment: c.assignment,
            })
            .collect()
    }

    fn export_plot(&mut self, path: &Path) -> bool {
        let Some(a) = &self.analysis_current else {
            return self.refuse("no analysis to plot yet");
        };
        let creases = self.plot_creases();
        let title = format!(
            "{}: step {}, folding magnitude {:.1} deg",
            self.state.pattern.name, a.key.step, a.magnitude_deg
        );
        let input = PlotInput {
            title: Some(&title),
            lattice: Some(self.state.pattern.lattice),
            creases: &creases,
            profiles: &a.profiles,
            previous: self.analysis_previous.as_ref().map(|p| &p.profiles),
            folded: None,
        };
        match write_plot(path, &input) {
            Ok(()) => {
                self.state
                    .info(format!("plot written to {}", path.display()));
                true
            }
            Err(e) => self.refuse(e.to_string()),
        }
    }

    fn export_state(&mut self, path: &Path) -> bool {
        let (Some(mesh), Some(config)) = (self.state.mesh.clone(), self.state.selected_config())
        else {
            return self.refuse("no meshed state to export");
        };
        let cs = CellState {
            pattern: Some(self.state.pattern.clone()),
            pattern_path: self
                .state
                .pattern_path
                .as_ref()
                .map(|p| p.display().to_string()),
            material: self.state.pattern.material,
            mesh: (*mesh).clone(),
            config,
        };
        match cs.save(path) {
            Ok(()) => {
                self.state
                    .info(format!("state written to {}", path.display()));
                true
            }
            Err(e) => self.refuse(e.to_string()),
        }
    }

    fn export_trajectory(&mut self, path: &Path) -> bool {
        let Some(mesh) = self.state.mesh.clone() else {
            return self.refuse("no mesh");
        };
        if self.state.trajectory.is_empty() {
            return self.refuse("nothing folded yet");
        }
        let outcome = FoldOutcome {
            time_s: self.state.trajectory.steps.iter().map(|s| s.time_s).sum(),
            ..FoldOutcome::new(
                self.crease_modes.clone(),
                self.fold_settings.mode,
                self.state.trajectory.steps.clone(),
                self.state.trajectory.states.clone(),
                self.fold_stop.unwrap_or(StopReason::Cancelled),
            )
        };
        match trajectory::write(
            path,
            &outcome,
            &mesh,
            &self.state.pattern.material,
            Some(&self.state.pattern),
            &self.fold_settings,
        ) {
            Ok(()) => {
                self.state
                    .info(format!("trajectory written to {}", path.display()));
                true
            }
            Err(e) => self.refuse(format!("{}: {e}", path.display())),
        }
    }
}

/// Writes RGBA8 pixels as a PNG file (atomically).
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), String> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(rgba).map_err(|e| e.to_string())?;
    }
    crate::pattern::write_atomic(path, &bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// "; snapped through at step 12 (16.38 -> 20.31 deg)" for every step of a fold that left its
/// branch for another (see [`Snap`]), nothing when none did.
pub(super) fn snaps_text(snaps: &[Snap]) -> String {
    let list: Vec<String> = snaps
        .iter()
        .map(|s| format!("step {} ({:.2} -> {:.2} deg)", s.step, s.from_deg, s.to_deg))
        .collect();
    if list.is_empty() {
        String::new()
    } else {
        format!("; snapped through to another branch at {}", list.join(", "))
    }
}
