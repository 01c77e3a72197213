//! Every user action as a value. Panels push commands while they draw a frame; the session
//! applies them after the frame ([`super::Session::apply`]), so the state never changes while
//! it is being drawn and every action can be replayed in a test.

use std::path::PathBuf;

use glam::{DVec2, Vec2};

use super::state::{ColorMode, DragTarget, RerunSink, Tool};
use crate::pattern::lattice::Lattice;
use crate::pattern::{Crease, Pattern};

/// A user action.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    // --- editing (each accepted edit is one undo step) ---
    /// Adds a crease.
    AddCrease(Crease),
    /// Deletes crease `index`.
    DeleteCrease(usize),
    /// Flips crease `index` between mountain and valley.
    ToggleAssignment(usize),
    /// Moves a control point (one undo step); end points move as vertices (see
    /// [`super::edit::move_point`]).
    MovePoint {
        /// The point.
        point: super::state::PointRef,
        /// Where to \[m\].
        to: DVec2,
    },
    /// Sets both lattice vectors (creases follow affinely).
    SetLattice(Lattice),
    /// Replaces the whole pattern (e.g. regenerated from family parameters).
    ReplacePattern(Pattern),
    /// Replaces the pattern with the default pattern of a library family (one undo step) and
    /// shows the family's parameter sliders.
    ChooseFamily(String),
    /// Sets parameter `index` of the shown family and regenerates the pattern (one undo step);
    /// a value outside the parameter's range is refused.
    SetFamilyParam {
        /// The parameter (order of the family's list).
        index: usize,
        /// Its new value.
        value: f64,
    },
    /// A sheet-scene action (issue 15, [`super::sheet`]).
    Sheet(super::sheet::SheetCommand),
    /// Starts dragging a point or a lattice handle (the drag is one undo step).
    BeginDrag(DragTarget),
    /// Moves the dragged thing to a position \[m\].
    DragTo(DVec2),
    /// Ends the drag: the pattern is meshed again.
    EndDrag,
    /// Selects a crease (or none).
    SelectCrease(Option<usize>),
    /// Picks the editor tool.
    SetTool(Tool),
    /// Assignment of new creases.
    SetNewAssignment(crate::pattern::Assignment),
    /// Snapping on or off.
    SetSnap(bool),
    /// Undoes the last edit.
    Undo,
    /// Redoes the last undone edit.
    Redo,
    /// Overrides the mesher's target edge length \[m\] (`None`: the pattern's); app state
    /// only, the pattern keeps its own.
    SetEdgeLength(Option<f64>),
    /// The plastic reset the stiffness analysis homogenizes with.
    SetPlasticReset(crate::homogenize::PlasticReset),
    /// How creases resist after the plastic reset.
    SetCreaseModel(crate::homogenize::ResetCreaseModel),
    /// The bending operator K is computed with.
    SetBending(crate::shell::energy::BendingModel),
    /// The accuracy a finished fold is refined to in the background (`None`: off).
    SetQuality(Option<crate::pipeline::estimate::Quality>),

    // --- files ---
    /// Opens a pattern file.
    Open(PathBuf),
    /// Saves to the current path.
    Save,
    /// Saves to a new path (which becomes the current one).
    SaveAs(PathBuf),
    /// Replaces the pattern with the newer autosave offered at open.
    RestoreAutosave,
    /// Declines the offered autosave.
    DiscardAutosave,

    // --- folding ---
    /// Starts folding from the flat state (or resumes a paused fold).
    StartFold,
    /// Pauses the running fold.
    PauseFold,
    /// Takes one step (starting a paused fold when none runs).
    StepFold,
    /// Stops the fold (the computed steps are kept).
    CancelFold,
    /// Shows step `n` of the trajectory.
    SelectStep(usize),
    /// Follows the newest step while folding.
    SetFollowLatest(bool),
    /// Picks the crease mode (rank) the next fold follows.
    SelectMode(usize),
    /// Target folding magnitude \[deg\].
    SetTargetMagnitude(f64),
    /// Most fold steps.
    SetMaxSteps(usize),
    /// Turns the "log to rerun" toggle on or off (for the folds started from then on); refused
    /// with a message in a build without the `rerun` feature.
    SetRerunLogging(bool),
    /// Logs to a file or to a running viewer.
    SetRerunSink(RerunSink),
    /// The `.rrd` file (`None`: `NAME.rrd` next to the pattern).
    SetRerunPath(Option<PathBuf>),
    /// The viewer's address (`""`: this machine, rerun's default port).
    SetRerunAddress(String),

    // --- 3D view ---
    /// Tiles shown along a and b.
    SetTiles([usize; 2]),
    /// Colour mode.
    SetColorMode(ColorMode),
    /// Wireframe on or off.
    SetWireframe(bool),
    /// Crease lines on or off.
    SetShowCreases(bool),
    /// Orbits the camera by a pointer drag \[px\].
    Orbit(Vec2),
    /// Pans by a drag \[px\] in a view of the given height \[px\].
    Pan(Vec2, f32),
    /// Zooms by a factor (> 1 closer).
    Zoom(f32),
    /// Frames the tiled cell.
    ResetCamera,

    // --- exports ---
    /// Saves a screenshot of the window as PNG (taken by the window, written by the session).
    Screenshot(PathBuf),
    /// Writes the analysis plot of the shown step (PNG or SVG by extension).
    ExportPlot(PathBuf),
    /// Writes the shown step as a cell state file (JSON, as `foldmat fold` writes).
    ExportState(PathBuf),
    /// Writes the trajectory (JSON lines, as `foldmat fold` writes).
    ExportTrajectory(PathBuf),
    /// Saves the whole app state (JSON).
    SaveAppState(PathBuf),
    /// Writes the crease pattern tiled as the 3D view tiles it, as SVG for fabrication
    /// (Origami Simulator's colours; `foldmat export --svg`).
    ExportSvg(PathBuf),
    /// Writes the cell as a FOLD file with the foldmat lattice (`foldmat export --fold`).
    ExportFold(PathBuf),
    /// Writes the shown step, tiled as the 3D view tiles it, as binary STL.
    ExportStl(PathBuf),
}

impl Command {
    /// Whether the command edits the pattern (and so makes one undo step).
    pub fn is_edit(&self) -> bool {
        matches!(
            self,
            Command::AddCrease(_)
                | Command::DeleteCrease(_)
                | Command::ToggleAssignment(_)
                | Command::MovePoint { .. }
                | Command::SetLattice(_)
                | Command::ReplacePattern(_)
                | Command::ChooseFamily(_)
                | Command::SetFamilyParam { .. }
        )
    }
}
