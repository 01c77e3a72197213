//! The app state: everything a window shows, as plain data that serializes (JSON) and is tested
//! without a window. Derived data (the mesh, the analysis results) is rebuilt or recomputed by
//! the [`super::Session`]; the state holds what the user chose and what the fold computed.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::camera::OrbitCamera;
use crate::fold::{FoldSettings, FoldStep};
use crate::homogenize::{PlasticReset, ResetCreaseModel};
use crate::mesh::{MeshQuality, PeriodicMesh};
use crate::pattern::{Pattern, PatternError};
use crate::pipeline::RunSettings;
use crate::pipeline::estimate::Quality;
use crate::shell::config::CellConfig;
use crate::shell::energy::BendingModel;

/// Source name used in validation messages of the pattern being edited.
pub const EDITOR_SOURCE: &str = "<editor>";

/// Format tag of a saved app state.
pub const APP_STATE_FORMAT: &str = "foldmat-app-state";

/// One crease mode as the picker lists it (from [`crate::fold::crease_modes`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModeSummary {
    /// Rank by agreement with the M/V assignment (0 = best).
    pub rank: usize,
    /// Generalized eigenvalue.
    pub eigenvalue: f64,
    /// Agreement with the assignment, in \[0, 1\].
    pub agreement: f64,
    /// One letter per pattern crease (see [`crate::fold::CreaseMode::picture`]).
    pub picture: String,
}

impl From<&crate::fold::CreaseMode> for ModeSummary {
    fn from(m: &crate::fold::CreaseMode) -> Self {
        Self {
            rank: m.rank,
            eigenvalue: m.eigenvalue,
            agreement: m.agreement,
            picture: m.picture.clone(),
        }
    }
}

/// The computed fold: per-step statistics and states, step 0 (flat) first.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Statistics of each step.
    pub steps: Vec<FoldStep>,
    /// The state of each step.
    pub states: Vec<CellConfig>,
}

impl Trajectory {
    /// Number of steps held (0 when nothing was folded).
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// Whether no step is held.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }
}

/// What the folding worker is doing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum FoldStatus {
    /// No fold running.
    #[default]
    Idle,
    /// Steps are being computed.
    Running,
    /// The worker waits between steps.
    Paused,
}

/// Fold controls of the timeline.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FoldControls {
    /// Target folding magnitude (RMS crease angle) \[deg\].
    pub target_magnitude_deg: f64,
    /// Most steps.
    pub max_steps: usize,
    /// Step size s of d_beta = s |c|^2.
    pub step_scale: f64,
}

impl Default for FoldControls {
    /// The library's fold defaults ([`FoldSettings::default`]).
    fn default() -> Self {
        let f = FoldSettings::default();
        Self {
            target_magnitude_deg: f.target_magnitude_deg,
            max_steps: f.max_steps,
            step_scale: f.step_scale,
        }
    }
}

/// How the 3D view colours the sheet.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ColorMode {
    /// Paper colours (front and back distinct), creases in M/V colours.
    #[default]
    MountainValley,
    /// Largest principal membrane (Green) strain per triangle.
    MembraneStrain,
    /// Bending energy per unit area per triangle \[J/m^2\].
    BendingEnergy,
}

impl ColorMode {
    /// All modes, in menu order.
    pub const ALL: [ColorMode; 3] = [
        ColorMode::MountainValley,
        ColorMode::MembraneStrain,
        ColorMode::BendingEnergy,
    ];

    /// Menu label.
    pub fn label(self) -> &'static str {
        match self {
            ColorMode::MountainValley => "M/V",
            ColorMode::MembraneStrain => "membrane strain",
            ColorMode::BendingEnergy => "bending energy density",
        }
    }
}

/// Settings of the 3D view.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ViewSettings {
    /// Tiles of the folded cell shown, along a and b.
    pub tiles: [usize; 2],
    /// Colour mode.
    pub color_mode: ColorMode,
    /// Draw every triangle edge.
    pub wireframe: bool,
    /// Draw the crease lines.
    pub show_creases: bool,
    /// The camera.
    pub camera: OrbitCamera,
}

impl Default for ViewSettings {
    fn default() -> Self {
        Self {
            tiles: [3, 3],
            color_mode: ColorMode::MountainValley,
            wireframe: false,
            show_creases: true,
            camera: OrbitCamera::default(),
        }
    }
}

/// Where the "log to rerun" toggle sends a fold.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum RerunSink {
    /// An `.rrd` file ([`RerunLog::path`], or `NAME.rrd` next to the pattern).
    #[default]
    File,
    /// A running rerun viewer ([`RerunLog::address`]).
    Viewer,
}

/// The "log to rerun" toggle: when on, each fold started logs the pattern, every step and the
/// analysis of the last step, as `foldmat run --rerun` does (needs the `rerun` feature).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RerunLog {
    /// Log the folds started from now on.
    pub enabled: bool,
    /// File or viewer.
    pub sink: RerunSink,
    /// The `.rrd` file; `None`: `NAME.rrd` next to the pattern (see [`RerunLog::file_path`]).
    pub path: Option<PathBuf>,
    /// The viewer: `""` for this machine's default port, `host:port` or a `rerun+http://` URL.
    pub address: String,
}

impl RerunLog {
    /// The file a fold is logged to: [`RerunLog::path`], or `NAME.rrd` beside the pattern
    /// file, or `NAME.rrd` in the autosave folder for a pattern without a file
    /// (`NAME` the pattern's name).
    pub fn file_path(&self, pattern_path: Option<&Path>, pattern_name: &str) -> PathBuf {
        if let Some(p) = &self.path {
            return p.clone();
        }
        match pattern_path {
            Some(p) => {
                let stem = p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "pattern".into());
                p.with_file_name(format!("{stem}.rrd"))
            }
            None => super::autosave::data_dir()
                .join(format!("{}.rrd", crate::log::sanitize_name(pattern_name))),
        }
    }

    /// Where a fold goes, in words ("rerun file x.rrd", "the rerun viewer at ...").
    pub fn describe(&self, pattern_path: Option<&Path>, pattern_name: &str) -> String {
        match self.sink {
            RerunSink::File => format!(
                "rerun file {}",
                self.file_path(pattern_path, pattern_name).display()
            ),
            RerunSink::Viewer => format!(
                "the rerun viewer at {}",
                crate::log::connect_url(Some(&self.address))
            ),
        }
    }
}

/// The editor's drawing tool.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Tool {
    /// Click a crease to select it (and toggle M/V with a second click), drag points.
    #[default]
    Select,
    /// Drag from start to end to add a straight crease.
    AddSegment,
    /// Drag from start to end to add a cubic Bezier crease, then drag its control points.
    AddBezier,
    /// Click a crease to delete it.
    Delete,
}

/// Settings of the crease editor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EditorSettings {
    /// Current tool.
    pub tool: Tool,
    /// Snap points to crease vertices, creases and the cell boundary.
    pub snap: bool,
    /// Snap radius in screen pixels.
    pub snap_radius_px: f32,
    /// Draw the periodic copies of the creases around the cell.
    pub show_copies: bool,
    /// Assignment of new creases.
    pub new_assignment: crate::pattern::Assignment,
}

impl Default for EditorSettings {
    fn default() -> Self {
        Self {
            tool: Tool::Select,
            snap: true,
            snap_radius_px: 10.0,
            show_copies: true,
            new_assignment: crate::pattern::Assignment::Mountain,
        }
    }
}

/// A movable point of a crease: control point `index` of crease `crease` (0 = start, last =
/// end; Bezier 1 and 2 are the inner control points).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct PointRef {
    /// Crease index.
    pub crease: usize,
    /// Control point index.
    pub index: usize,
}

/// Which lattice vector a handle drags.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LatticeVector {
    /// The first lattice vector.
    A,
    /// The second lattice vector.
    B,
}

/// What the pointer is dragging.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DragTarget {
    /// A crease control point (end points move with every crease end that coincides with
    /// them, periodic copies included).
    Point(PointRef),
    /// The tip of a lattice vector (the creases follow affinely).
    Lattice(LatticeVector),
}

/// Severity of a status message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Level {
    /// Information.
    Info,
    /// Something was refused or failed.
    Error,
}

/// A status line message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Message {
    /// Severity.
    pub level: Level,
    /// Text.
    pub text: String,
}

/// Undo and redo stacks of pattern snapshots.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct History {
    /// Patterns before each edit, oldest first.
    pub undo: Vec<Pattern>,
    /// Patterns undone, most recently undone last.
    pub redo: Vec<Pattern>,
}

/// Most undo steps kept.
pub const HISTORY_LIMIT: usize = 200;

impl History {
    /// Records `before` as the state before a new edit (and drops the redo stack).
    pub fn push(&mut self, before: Pattern) {
        self.undo.push(before);
        if self.undo.len() > HISTORY_LIMIT {
            self.undo.remove(0);
        }
        self.redo.clear();
    }
}

/// The app refines finished folds to the standard target (3 %) by default.
fn default_quality() -> Option<Quality> {
    Some(Quality::Standard)
}

/// The app state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct State {
    /// Format tag ([`APP_STATE_FORMAT`]).
    pub format: String,
    /// The pattern being edited (possibly a draft with dangling crease ends).
    pub pattern: Pattern,
    /// Where the pattern was opened from or last saved to.
    pub pattern_path: Option<PathBuf>,
    /// Edited since the last open or save.
    pub dirty: bool,
    /// The loader's message for the current pattern when it does not validate (a draft).
    pub validation: Option<String>,
    /// The mesh of the last valid pattern (`None` while the pattern is a draft).
    #[serde(with = "arc_mesh")]
    pub mesh: Option<Arc<PeriodicMesh>>,
    /// Quality of that mesh.
    pub mesh_quality: Option<MeshQuality>,
    /// Counts mesh rebuilds; worker results for an older mesh are ignored.
    pub mesh_generation: u64,
    /// Overrides the pattern's target edge length when meshing \[m\] (app state only: the
    /// pattern and its file keep their own).
    pub edge_length_override: Option<f64>,
    /// The plastic reset the analysis homogenizes with.
    #[serde(default)]
    pub plastic_reset: PlasticReset,
    /// How creases resist after the plastic reset (the physical hinge, or the paper's).
    #[serde(default)]
    pub crease_model: ResetCreaseModel,
    /// The bending operator K is computed with.
    #[serde(default)]
    pub bending: BendingModel,
    /// The accuracy a finished fold is refined to in the background (`None`: the interactive
    /// mesh only).
    #[serde(default = "default_quality")]
    pub quality: Option<Quality>,
    /// The computed fold.
    pub trajectory: Trajectory,
    /// The step shown (in the 3D view and the plots).
    pub selected_step: usize,
    /// Follow the newest step while folding.
    pub follow_latest: bool,
    /// Ranked crease modes of the current mesh.
    pub modes: Vec<ModeSummary>,
    /// The mode the next fold follows (rank).
    pub selected_mode: usize,
    /// Fold controls.
    pub fold: FoldControls,
    /// What the folding worker is doing.
    pub fold_status: FoldStatus,
    /// 3D view settings.
    pub view: ViewSettings,
    /// Editor settings.
    pub editor: EditorSettings,
    /// The selected crease.
    pub selected_crease: Option<usize>,
    /// The drag in progress.
    pub drag: Option<DragTarget>,
    /// Undo / redo.
    pub history: History,
    /// The last status message.
    pub message: Option<Message>,
    /// A newer autosave of the opened pattern, offered for restoring.
    pub pending_restore: Option<PathBuf>,
    /// The "log to rerun" toggle and where it logs.
    #[serde(default)]
    pub rerun: RerunLog,
}

mod arc_mesh {
    //! The mesh as the state files write it ([`MeshRecord`]: the derived edges are rebuilt and
    //! the crease edges kept).
    use std::sync::Arc;

    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use crate::mesh::PeriodicMesh;
    use crate::mesh::record::MeshRecord;

    pub fn serialize<S: Serializer>(
        m: &Option<Arc<PeriodicMesh>>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        m.as_deref().map(MeshRecord::from_mesh).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<Arc<PeriodicMesh>>, D::Error> {
        match Option::<MeshRecord>::deserialize(d)? {
            Some(r) => Ok(Some(Arc::new(
                r.to_mesh().map_err(serde::de::Error::custom)?,
            ))),
            None => Ok(None),
        }
    }
}

impl State {
    /// A state editing `pattern` (not yet meshed: see [`State::remesh`]).
    pub fn new(pattern: Pattern, pattern_path: Option<PathBuf>) -> Self {
        let mut s = Self {
            format: APP_STATE_FORMAT.into(),
            pattern,
            pattern_path,
            dirty: false,
            validation: None,
            mesh: None,
            mesh_quality: None,
            mesh_generation: 0,
            edge_length_override: None,
            plastic_reset: PlasticReset::default(),
            crease_model: ResetCreaseModel::default(),
            bending: BendingModel::default(),
            quality: default_quality(),
            trajectory: Trajectory::default(),
            selected_step: 0,
            follow_latest: true,
            modes: Vec::new(),
            selected_mode: 0,
            fold: FoldControls::default(),
            fold_status: FoldStatus::Idle,
            view: ViewSettings::default(),
            editor: EditorSettings::default(),
            selected_crease: None,
            drag: None,
            history: History::default(),
            message: None,
            pending_restore: None,
            rerun: RerunLog::default(),
        };
        s.view.camera.frame_cell(&s.pattern.lattice, s.view.tiles);
        s
    }

    /// Validates the pattern, and meshes it when valid; clears the trajectory and modes, which
    /// belonged to the old mesh. Returns whether a new mesh was built.
    pub fn remesh(&mut self) -> bool {
        self.trajectory = Trajectory::default();
        self.selected_step = 0;
        self.modes.clear();
        self.mesh_generation += 1;
        match self.pattern.validate(EDITOR_SOURCE) {
            Err(e) => {
                self.validation = Some(e.to_string());
                self.mesh = None;
                self.mesh_quality = None;
                false
            }
            Ok(()) => {
                self.validation = None;
                match crate::pipeline::mesh(&self.pattern, &self.run_settings()) {
                    Ok(m) => {
                        self.mesh = Some(Arc::new(m.mesh));
                        self.mesh_quality = Some(m.quality);
                        true
                    }
                    Err(e) => {
                        self.validation = Some(e.to_string());
                        self.mesh = None;
                        self.mesh_quality = None;
                        false
                    }
                }
            }
        }
    }

    /// The settings the app's stages run with: the library defaults with the app's controls
    /// (mesh-size override, fold controls, the selected mode, the plastic reset) written in.
    pub fn run_settings(&self) -> RunSettings {
        let mut s = RunSettings::default();
        s.mesh.edge_length = self.edge_length_override;
        s.fold.target_magnitude_deg = self.fold.target_magnitude_deg;
        s.fold.max_steps = self.fold.max_steps;
        s.fold.step_scale = self.fold.step_scale;
        s.fold.mode = self.selected_mode;
        s.homogenize.reset = self.plastic_reset;
        s.homogenize.crease_model = self.crease_model;
        s.homogenize.bending = self.bending;
        // The interactive analysis is a preview: no coarser solve per shown step (the
        // background refinement gives the error estimate).
        s.accuracy.estimate = false;
        s
    }

    /// The state of the selected step, or the flat state of the mesh when nothing was folded.
    pub fn selected_config(&self) -> Option<CellConfig> {
        if let Some(c) = self.trajectory.states.get(self.selected_step) {
            return Some(c.clone());
        }
        self.mesh.as_deref().map(CellConfig::flat)
    }

    /// Sets an information message.
    pub fn info(&mut self, text: impl Into<String>) {
        self.message = Some(Message {
            level: Level::Info,
            text: text.into(),
        });
    }

    /// Sets an error message.
    pub fn error(&mut self, text: impl Into<String>) {
        self.message = Some(Message {
            level: Level::Error,
            text: text.into(),
        });
    }

    /// The state as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("app state serializes")
    }

    /// Parses a state written by [`State::to_json`].
    pub fn from_json(text: &str) -> Result<Self, String> {
        let mut s: State = serde_json::from_str(text).map_err(|e| e.to_string())?;
        if s.format != APP_STATE_FORMAT {
            return Err(format!("not a foldmat app state (format {:?})", s.format));
        }
        // The mesh's symmetry is not written; a symmetric mesh gets it back.
        if let Some(m) = s.mesh.as_mut() {
            crate::mesh::symmetric::restore_symmetry(Arc::make_mut(m), &s.pattern);
        }
        Ok(s)
    }
}

/// Whether a validation error only says that a crease end is not (yet) joined to another
/// crease: such a pattern is kept as a draft while the user edits; every other error rejects
/// the edit.
pub fn is_draft_error(e: &PatternError) -> bool {
    matches!(e, PatternError::DanglingEnd { .. })
}
