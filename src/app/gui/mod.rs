//! The window (cargo feature `app`): eframe on wgpu. Panels read the [`Session`]'s state and
//! push [`Command`]s while drawing; the commands are applied after the frame.
//!
//! Layout: file and export bar on top; the crease editor on the left; the 3D view in the
//! centre; the live polar plots on the right; the folding timeline at the bottom, with the
//! "log to rerun" row under it.

mod editor;
mod plots;
mod rerun_panel;
mod timeline;
mod view3d;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use eframe::egui::{self, Color32};

use super::command::Command;
use super::session::{Session, write_png};
use super::state::{ColorMode, FoldStatus};
use timeline::FrameStats;

/// Options of `foldmat view`.
#[derive(Clone, Debug, Default)]
pub struct ViewOptions {
    /// Pattern file to open (none: an empty flat cell).
    pub pattern: Option<PathBuf>,
    /// Override of the target edge length \[m\].
    pub edge_length: Option<f64>,
    /// Fold this many steps at start-up (scripted runs).
    pub fold_steps: Option<usize>,
    /// The accuracy finished folds are refined to in the background (`None`: off).
    pub refine: Option<crate::pipeline::estimate::Quality>,
    /// Save a screenshot here once the fold and its analysis are shown.
    pub screenshot: Option<PathBuf>,
    /// Exit after the screenshot.
    pub exit: bool,
    /// Log frame times to stderr once a second.
    pub frame_log: bool,
    /// Window size \[points\].
    pub size: [f32; 2],
    /// Open on the default pattern of this library family, its sliders shown.
    pub family: Option<String>,
    /// Scripted runs: show the sheet scene under this load (`bend:0:40`, ...) before the
    /// screenshot.
    pub sheet: Option<crate::sheet::LoadCase>,
    /// Scripted runs: solve the native tiles of the sheet too (the screenshot waits for them).
    pub sheet_native: bool,
}

/// Handle moves of a scripted sheet drag, one per frame (the frame log times them).
const SCRIPT_DRAG_MOVES: usize = 30;

/// Color32 of an f32 RGB colour, scaled.
pub(crate) fn color(c: [f32; 3], k: f32) -> Color32 {
    let f = |x: f32| ((x * k).clamp(0.0, 1.0) * 255.0).round() as u8;
    Color32::from_rgb(f(c[0]), f(c[1]), f(c[2]))
}

/// Where the app finds its font: `$FOLDMAT_FONT`, `assets/` beside the executable's repository
/// (`target/<profile>/../../assets`), the source tree it was built from, or `./assets`.
fn font_bytes() -> Result<Vec<u8>, String> {
    let mut candidates: Vec<PathBuf> = Vec::new();
    if let Some(p) = std::env::var_os("FOLDMAT_FONT") {
        candidates.push(p.into());
    }
    if let Ok(exe) = std::env::current_exe() {
        for up in exe.ancestors().skip(1).take(4) {
            candidates.push(up.join("assets/DejaVuSans.ttf"));
        }
    }
    candidates.push(PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/DejaVuSans.ttf"
    )));
    candidates.push(PathBuf::from("assets/DejaVuSans.ttf"));
    for c in &candidates {
        if let Ok(b) = std::fs::read(c) {
            return Ok(b);
        }
    }
    Err(format!(
        "no font found (looked at {}); set FOLDMAT_FONT to a TTF file",
        candidates
            .iter()
            .map(|c| c.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

fn install_fonts(ctx: &egui::Context, bytes: Vec<u8>) {
    let mut fonts = egui::FontDefinitions::empty();
    fonts
        .font_data
        .insert("dejavu".into(), Arc::new(egui::FontData::from_owned(bytes)));
    for fam in [egui::FontFamily::Proportional, egui::FontFamily::Monospace] {
        fonts.families.insert(fam, vec!["dejavu".into()]);
    }
    ctx.set_fonts(fonts);
}

/// Opens the window and runs until it is closed.
pub fn run(opts: ViewOptions) -> Result<(), String> {
    let font = font_bytes()?;
    let mut session = match (&opts.family, &opts.pattern) {
        (Some(name), _) => {
            let mut s = Session::from_family(name)?;
            if let Some(l) = opts.edge_length {
                s.apply(Command::SetEdgeLength(Some(l)));
            }
            s
        }
        (None, Some(p)) => {
            let pat = crate::pattern::Pattern::load(p).map_err(|e| e.to_string())?;
            let mut s = Session::new(super::State::new(pat, Some(p.clone())));
            // The override lives in the app state (validated there), never in the pattern.
            if let Some(l) = opts.edge_length {
                s.apply(Command::SetEdgeLength(Some(l)));
            }
            s
        }
        (None, None) => Session::new(super::State::new(empty_pattern(), None)),
    };
    session.apply(Command::SetQuality(opts.refine));
    if opts.screenshot.is_some() && opts.exit {
        // A scripted run must not leave autosaves behind.
        session.autosave_enabled = false;
    }
    let size = if opts.size[0] > 0.0 {
        opts.size
    } else {
        [1600.0, 1000.0]
    };
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size(size)
            .with_title("foldmat"),
        depth_buffer: 32,
        ..Default::default()
    };
    eframe::run_native(
        "foldmat",
        native,
        Box::new(move |cc| {
            install_fonts(&cc.egui_ctx, font);
            let rs = cc
                .wgpu_render_state
                .as_ref()
                .ok_or("the wgpu renderer is not available")?;
            let info = rs.adapter.get_info();
            eprintln!(
                "wgpu adapter: {} ({:?}, {:?}), target format {:?}",
                info.name, info.backend, info.device_type, rs.target_format
            );
            view3d::init(rs);
            Ok(Box::new(FoldmatApp::new(session, opts)))
        }),
    )
    .map_err(|e| format!("the window failed: {e}"))
}

/// A flat square cell without creases.
fn empty_pattern() -> crate::pattern::Pattern {
    crate::pattern::Pattern {
        name: "untitled".into(),
        description: String::new(),
        lattice: crate::pattern::lattice::Lattice {
            a: glam::DVec2::new(0.02, 0.0),
            b: glam::DVec2::new(0.0, 0.02),
        },
        material: Default::default(),
        creases: Vec::new(),
        mesh: Default::default(),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Script {
    WaitModes,
    Folding,
    WaitAnalysis(usize),
    /// The sheet's handle is dragged to the scripted load, one move per frame (move k of
    /// [`SCRIPT_DRAG_MOVES`]).
    Dragging(usize),
    WaitShot,
    Done,
}

struct FrameClock {
    last: Option<Instant>,
    window_start: Instant,
    intervals: Vec<f64>,
    ui: Vec<f64>,
    shown: FrameStats,
}

struct FoldmatApp {
    session: Session,
    opts: ViewOptions,
    editor: editor::EditorPanel,
    view: view3d::View3d,
    rerun: rerun_panel::RerunPanel,
    path_text: String,
    export_dir: String,
    script: Script,
    script_start: Instant,
    shot_done: Arc<AtomicBool>,
    clock: FrameClock,
}

impl FoldmatApp {
    fn new(session: Session, opts: ViewOptions) -> Self {
        let path_text = session
            .state
            .pattern_path
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "untitled.toml".into());
        let scripted = opts.screenshot.is_some() || opts.fold_steps.is_some();
        Self {
            session,
            editor: Default::default(),
            view: Default::default(),
            rerun: Default::default(),
            path_text,
            export_dir: "foldmat-out".into(),
            script: if scripted {
                Script::WaitModes
            } else {
                Script::Done
            },
            script_start: Instant::now(),
            shot_done: Arc::new(AtomicBool::new(false)),
            clock: FrameClock {
                last: None,
                window_start: Instant::now(),
                intervals: Vec::new(),
                ui: Vec::new(),
                shown: FrameStats::default(),
            },
            opts,
        }
    }

    fn export_path(&self, suffix: &str) -> PathBuf {
        let st = &self.session.state;
        let stem = st
            .pattern_path
            .as_ref()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| st.pattern.name.clone());
        let _ = std::fs::create_dir_all(&self.export_dir);
        Path::new(&self.export_dir).join(format!("{stem}.step{}.{suffix}", st.selected_step))
    }

    fn top_bar(&mut self, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
        ui.horizontal_wrapped(|ui| {
            ui.strong("foldmat");
            ui.separator();
            ui.label("pattern file");
            ui.add(egui::TextEdit::singleline(&mut self.path_text).desired_width(260.0));
            let path = PathBuf::from(self.path_text.trim());
            if ui.button("open").clicked() {
                cmds.push(Command::Open(path.clone()));
            }
            if ui.button("save").clicked() {
                cmds.push(Command::Save);
            }
            if ui.button("save as").clicked() {
                cmds.push(Command::SaveAs(path));
            }
            if self.session.state.dirty {
                ui.label("(unsaved changes, autosaved)");
            }
            ui.separator();
            ui.label("export to");
            ui.add(egui::TextEdit::singleline(&mut self.export_dir).desired_width(110.0));
            if ui.button("screenshot").clicked() {
                cmds.push(Command::Screenshot(self.export_path("screenshot.png")));
            }
            if ui.button("plot").clicked() {
                cmds.push(Command::ExportPlot(self.export_path("plot.png")));
            }
            if ui.button("state").clicked() {
                cmds.push(Command::ExportState(self.export_path("state.json")));
            }
            if ui.button("trajectory").clicked() {
                cmds.push(Command::ExportTrajectory(
                    self.export_path("trajectory.jsonl"),
                ));
            }
            if ui.button("app state").clicked() {
                cmds.push(Command::SaveAppState(self.export_path("app.json")));
            }
            ui.separator();
            if ui
                .button("svg")
                .on_hover_text(
                    "the tiled crease pattern for fabrication (Origami Simulator colours)",
                )
                .clicked()
            {
                cmds.push(Command::ExportSvg(self.export_path("svg")));
            }
            if ui
                .button("fold")
                .on_hover_text("the cell as a FOLD file")
                .clicked()
            {
                cmds.push(Command::ExportFold(self.export_path("fold")));
            }
            if ui
                .button("stl")
                .on_hover_text("the shown step, tiled")
                .clicked()
            {
                cmds.push(Command::ExportStl(self.export_path("stl")));
            }
        });
        if let Some(m) = &self.session.state.message {
            let c = match m.level {
                super::state::Level::Info => ui.visuals().text_color(),
                super::state::Level::Error => Color32::from_rgb(240, 90, 80),
            };
            ui.colored_label(c, &m.text);
        }
    }

    fn view_settings(&self, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
        let v = &self.session.state.view;
        ui.horizontal_wrapped(|ui| {
            ui.strong("3D");
            ui.label("tiles");
            let mut t = v.tiles;
            let a = ui.add(egui::DragValue::new(&mut t[0]).range(1..=12));
            ui.label("x");
            let b = ui.add(egui::DragValue::new(&mut t[1]).range(1..=12));
            if a.changed() || b.changed() {
                cmds.push(Command::SetTiles(t));
            }
            egui::ComboBox::from_id_salt("colour-mode")
                .selected_text(v.color_mode.label())
                .show_ui(ui, |ui| {
                    for m in ColorMode::ALL {
                        if ui.selectable_label(m == v.color_mode, m.label()).clicked() {
                            cmds.push(Command::SetColorMode(m));
                        }
                    }
                });
            let mut w = v.wireframe;
            if ui.checkbox(&mut w, "wireframe").changed() {
                cmds.push(Command::SetWireframe(w));
            }
            let mut c = v.show_creases;
            if ui.checkbox(&mut c, "creases").changed() {
                cmds.push(Command::SetShowCreases(c));
            }
            if ui.button("reset camera").clicked() {
                cmds.push(Command::ResetCamera);
            }
        });
        self.sheet_controls(ui, cmds);
    }

    /// The sheet scene's row: show, preset, direction, the load handle, tiles, native tiles.
    fn sheet_controls(&self, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
        use crate::app::sheet::{SheetCommand as S, SheetPreset};
        let sh = &self.session.sheet;
        let c = sh.controls;
        ui.horizontal_wrapped(|ui| {
            let mut shown = c.shown;
            if ui
                .checkbox(&mut shown, "sheet")
                .on_hover_text("a sheet of the shown step's homogenized material")
                .changed()
            {
                cmds.push(Command::Sheet(S::Show(shown)));
            }
            if !c.shown {
                return;
            }
            egui::ComboBox::from_id_salt("sheet-preset")
                .selected_text(c.preset.label())
                .show_ui(ui, |ui| {
                    for p in SheetPreset::ALL {
                        if ui.selectable_label(p == c.preset, p.label()).clicked() {
                            cmds.push(Command::Sheet(S::SetPreset(p)));
                        }
                    }
                });
            let (lo, hi) = c.preset.range();
            let mut a = c.amount;
            if ui
                .add(egui::Slider::new(&mut a, lo..=hi).suffix(format!(" {}", c.preset.unit())))
                .changed()
            {
                cmds.push(Command::Sheet(S::SetAmount(a)));
            }
            ui.label("along");
            let mut d = c.direction_deg;
            if ui
                .add(
                    egui::DragValue::new(&mut d)
                        .range(-180.0..=180.0)
                        .suffix(" deg"),
                )
                .changed()
            {
                cmds.push(Command::Sheet(S::SetDirection(d)));
            }
            let mut t = c.tiles;
            let a0 = ui.add(egui::DragValue::new(&mut t[0]).range(1..=30));
            ui.label("x");
            let b0 = ui.add(egui::DragValue::new(&mut t[1]).range(1..=30));
            if a0.changed() || b0.changed() {
                cmds.push(Command::Sheet(S::SetTiles(t)));
            }
            match sh.native_progress() {
                Some((done, total)) => {
                    ui.add(
                        egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                            .desired_width(90.0)
                            .text(format!("native {done}/{total}")),
                    );
                    if ui.button("cancel").clicked() {
                        cmds.push(Command::Sheet(S::CancelNative));
                    }
                }
                None => {
                    if ui
                        .button("native tiles")
                        .on_hover_text(
                            "solve the folded cell tiled at native scale under this load",
                        )
                        .clicked()
                    {
                        cmds.push(Command::Sheet(S::SolveNative));
                    }
                }
            }
            if let Some((its, t)) = sh.last_solve {
                ui.label(format!("plate: {its} Newton its, {:.0} ms", 1e3 * t));
            }
            if let Some(m) = &sh.status {
                ui.label(m);
            }
        });
    }

    fn family_panel(&mut self, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
        ui.separator();
        let current = self.session.family.as_ref().map(|f| f.family.clone());
        ui.horizontal(|ui| {
            ui.label("library");
            egui::ComboBox::from_id_salt("library-family")
                .selected_text(current.as_deref().unwrap_or("(none)"))
                .show_ui(ui, |ui| {
                    for f in crate::library::families() {
                        let on = current.as_deref() == Some(f.name);
                        if ui
                            .selectable_label(on, f.name)
                            .on_hover_text(f.description)
                            .clicked()
                        {
                            cmds.push(Command::ChooseFamily(f.name.to_string()));
                        }
                    }
                });
        });
        let Some(fam) = &self.session.family else {
            return;
        };
        ui.strong(format!("family: {}", fam.family));
        for (i, p) in fam.params.iter().enumerate() {
            let mut v = p.value;
            let r = ui.add(egui::Slider::new(&mut v, p.min..=p.max).text(&p.name));
            // Regenerate once the slider is released (or after a typed value), one undo step.
            if (r.drag_stopped() || (r.changed() && !r.dragged())) && v != p.value {
                cmds.push(Command::SetFamilyParam { index: i, value: v });
            }
        }
    }

    fn restore_prompt(&self, ui: &mut egui::Ui, cmds: &mut Vec<Command>) {
        let Some(p) = &self.session.state.pending_restore else {
            return;
        };
        egui::Window::new("Restore autosave?")
            .collapsible(false)
            .show(ui.ctx(), |ui| {
                ui.label(format!(
                    "{} is newer than the pattern file and differs from it.",
                    p.display()
                ));
                ui.horizontal(|ui| {
                    if ui.button("restore").clicked() {
                        cmds.push(Command::RestoreAutosave);
                    }
                    if ui.button("discard").clicked() {
                        cmds.push(Command::DiscardAutosave);
                    }
                });
            });
    }

    fn tick_clock(&mut self, ui_s: f64) {
        let now = Instant::now();
        let c = &mut self.clock;
        if let Some(l) = c.last {
            c.intervals.push((now - l).as_secs_f64() * 1e3);
        }
        c.last = Some(now);
        c.ui.push(ui_s * 1e3);
        if now - c.window_start >= Duration::from_secs(1) && !c.intervals.is_empty() {
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
            c.shown = FrameStats {
                interval_ms: mean(&c.intervals),
                ui_ms: mean(&c.ui),
                max_interval_ms: c.intervals.iter().copied().fold(0.0, f64::max),
            };
            if self.opts.frame_log {
                let st = &self.session.state;
                eprintln!(
                    "frame-times: {} frames in {:.2} s, interval mean {:.1} ms max {:.1} ms, ui mean {:.2} ms; fold {:?}, {} steps, {} vertices x {} tiles",
                    c.intervals.len(),
                    (now - c.window_start).as_secs_f64(),
                    c.shown.interval_ms,
                    c.shown.max_interval_ms,
                    c.shown.ui_ms,
                    st.fold_status,
                    st.trajectory.len(),
                    st.mesh_quality.map_or(0, |q| q.vertices),
                    st.view.tiles[0] * st.view.tiles[1],
                );
                let sh = &self.session.sheet;
                if let (true, Some((_, tris))) = (sh.controls.shown, sh.plate_mesh()) {
                    let (its, solve_s) = sh.last_solve.unwrap_or((0, 0.0));
                    eprintln!(
                        "frame-times: sheet scene {}x{} tiles, plate {} triangles, native {} triangles, amount {:.2} {}, last plate solve {:.1} ms ({its} Newton its)",
                        sh.controls.tiles[0],
                        sh.controls.tiles[1],
                        tris.len(),
                        sh.native_result.as_ref().map_or(0, |n| n.triangles.len()),
                        sh.controls.amount,
                        sh.controls.preset.unit(),
                        1e3 * solve_s,
                    );
                }
            }
            c.intervals.clear();
            c.ui.clear();
            c.window_start = now;
        }
    }

    /// Drives a scripted run: fold N steps, wait for the analysis, take the screenshot, exit.
    fn drive_script(&mut self, ctx: &egui::Context, cmds: &mut Vec<Command>) {
        let s = &self.session;
        let timed_out = self.script_start.elapsed() > Duration::from_secs(900);
        self.script = match self.script {
            Script::WaitModes => {
                let ready = s.state.mesh.is_none() || !s.state.modes.is_empty();
                match (ready, self.opts.fold_steps) {
                    (true, Some(n)) if n > 0 && s.state.mesh.is_some() => {
                        cmds.push(Command::SetMaxSteps(n));
                        cmds.push(Command::StartFold);
                        Script::Folding
                    }
                    (true, _) => Script::WaitAnalysis(0),
                    _ if timed_out => Script::WaitAnalysis(0),
                    _ => Script::WaitModes,
                }
            }
            Script::Folding => {
                if s.fold_job.is_none() && s.state.fold_status == FoldStatus::Idle || timed_out {
                    Script::WaitAnalysis(0)
                } else {
                    Script::Folding
                }
            }
            Script::WaitAnalysis(frames) => {
                let shown = s
                    .analysis_current
                    .as_ref()
                    .is_some_and(|a| a.key.step == s.state.selected_step);
                let settled = (shown || s.state.mesh.is_none() || timed_out) && !s.is_working();
                let sheet_pending = self.opts.sheet.is_some() && !s.sheet.controls.shown;
                if settled && frames >= 5 && sheet_pending {
                    // Show the sheet at no load, then drag its handle (Dragging).
                    use crate::app::sheet::SheetCommand as C;
                    let (preset, _) = script_sheet_amount(self.opts.sheet.expect("checked"));
                    cmds.push(Command::Sheet(C::Show(true)));
                    cmds.push(Command::Sheet(C::SetPreset(preset)));
                    let direction = self.opts.sheet.expect("checked").direction;
                    cmds.push(Command::Sheet(C::SetDirection(direction.to_degrees())));
                    Script::Dragging(0)
                } else if settled && frames >= 5 {
                    match &self.opts.screenshot {
                        Some(p) => {
                            cmds.push(Command::Screenshot(p.clone()));
                            Script::WaitShot
                        }
                        None => Script::Done,
                    }
                } else if settled {
                    Script::WaitAnalysis(frames + 1)
                } else {
                    Script::WaitAnalysis(0)
                }
            }
            Script::Dragging(k) => {
                use crate::app::sheet::SheetCommand as C;
                let (_, amount) = script_sheet_amount(self.opts.sheet.expect("dragging a sheet"));
                if k < SCRIPT_DRAG_MOVES {
                    let f = (k + 1) as f64 / SCRIPT_DRAG_MOVES as f64;
                    cmds.push(Command::Sheet(C::SetAmount(amount * f)));
                    Script::Dragging(k + 1)
                } else {
                    if self.opts.sheet_native {
                        // The screenshot waits for them (the session is working until they
                        // are in).
                        cmds.push(Command::Sheet(C::SolveNative));
                    }
                    Script::WaitAnalysis(0)
                }
            }
            Script::WaitShot => {
                if self.shot_done.load(Ordering::SeqCst) {
                    if self.opts.exit {
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                    }
                    Script::Done
                } else {
                    Script::WaitShot
                }
            }
            Script::Done => Script::Done,
        };
    }

    fn take_screenshot(&mut self, ctx: &egui::Context) {
        let Some(path) = self.session.pending_screenshot.take() else {
            return;
        };
        let done = self.shot_done.clone();
        done.store(false, Ordering::SeqCst);
        let repaint = ctx.clone();
        ctx.request_screenshot(move |img| {
            let [w, h] = img.resolution();
            let mut rgba = Vec::with_capacity(w * h * 4);
            for p in img.pixels() {
                rgba.extend_from_slice(&p.to_srgba_unmultiplied());
            }
            match write_png(&path, w as u32, h as u32, &rgba) {
                Ok(()) => eprintln!("screenshot written to {} ({w} x {h})", path.display()),
                Err(e) => eprintln!("screenshot failed: {e}"),
            }
            done.store(true, Ordering::SeqCst);
            repaint.request_repaint();
        });
    }
}

/// The sheet scene's preset and handle amount (in the preset's unit) of a scripted load.
fn script_sheet_amount(load: crate::sheet::LoadCase) -> (crate::app::sheet::SheetPreset, f64) {
    use crate::app::sheet::SheetPreset as P;
    use crate::sheet::LoadKind as K;
    match load.kind {
        K::Bend { angle } => (P::Bend, angle.to_degrees()),
        K::Twist { angle } => (P::Twist, angle.to_degrees()),
        K::Stretch { strain } => (P::Stretch, 100.0 * strain),
        K::PullCorner { lift } => (P::PullCorner, 100.0 * lift),
    }
}

impl eframe::App for FoldmatApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let t0 = Instant::now();
        let ctx = ui.ctx().clone();
        self.session.poll();
        let mut cmds: Vec<Command> = Vec::new();
        egui::Panel::top("top-bar").show(ui, |ui| self.top_bar(ui, &mut cmds));
        let stats = self.clock.shown;
        egui::Panel::bottom("timeline")
            .resizable(false)
            .show(ui, |ui| {
                ui.add_space(3.0);
                timeline::ui(ui, &self.session, stats, &mut cmds);
                self.rerun.ui(ui, &self.session.state, &mut cmds);
                ui.add_space(3.0);
            });
        egui::Panel::left("editor")
            .default_size(470.0)
            .resizable(true)
            .show(ui, |ui| {
                // Keep the width when the content is narrow (e.g. before the first analysis).
                ui.set_min_width(400.0);
                ui.strong("Crease editor");
                self.editor.ui(ui, &self.session.state, &mut cmds);
                self.family_panel(ui, &mut cmds);
            });
        egui::Panel::right("plots")
            .default_size(520.0)
            .resizable(true)
            .show(ui, |ui| {
                ui.set_min_width(480.0);
                egui::ScrollArea::vertical().show(ui, |ui| {
                    ui.set_min_width(470.0);
                    plots::ui(ui, &self.session, &mut cmds)
                });
            });
        egui::CentralPanel::default().show(ui, |ui| {
            self.view_settings(ui, &mut cmds);
            self.view.ui(ui, &mut self.session, &mut cmds);
        });
        self.restore_prompt(ui, &mut cmds);
        self.drive_script(&ctx, &mut cmds);
        // Commands are applied after the frame's panels have drawn.
        self.session.apply_all(cmds);
        self.take_screenshot(&ctx);
        if self.session.is_working()
            || self.script != Script::Done
            || self.session.state.drag.is_some()
        {
            ctx.request_repaint();
        } else {
            ctx.request_repaint_after(Duration::from_secs(1));
        }
        self.tick_clock(t0.elapsed().as_secs_f64());
    }
}
