//! The app's "sheet" scene (issue 15): an n x m sheet of the current material — the
//! homogenized plate of the shown step's K — under a load preset whose magnitude the user drags,
//! re-solved live from its last state; and, on request, the native tiles of the same step
//! solved on a worker thread (progress, cancel) for comparison. No numerics of its own: the
//! plate, the loads and the solves are [`crate::sheet`]'s.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::Instant;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::PlateStiffness;
use crate::mesh::PeriodicMesh;
use crate::pattern::material::Material;
use crate::pipeline::RunSettings;
use crate::sheet::load::{LoadCase, LoadKind, SheetFrame};
use crate::sheet::solve::solve_from;
use crate::sheet::{PlateSheet, SheetModel, Which, membrane_scale};
use crate::shell::config::CellConfig;

/// The load presets of the sheet scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum SheetPreset {
    /// Ends rotated about the axis across the direction (amount: total angle, deg).
    #[default]
    Bend,
    /// Ends pulled apart along the direction (amount: strain, percent).
    Stretch,
    /// Ends rotated about the direction (amount: total angle, deg).
    Twist,
    /// One corner lifted (amount: percent of the sheet size).
    PullCorner,
}

impl SheetPreset {
    /// Every preset, in menu order.
    pub const ALL: [SheetPreset; 4] = [Self::Bend, Self::Stretch, Self::Twist, Self::PullCorner];

    /// Menu label.
    pub fn label(self) -> &'static str {
        match self {
            Self::Bend => "bend",
            Self::Stretch => "stretch",
            Self::Twist => "twist",
            Self::PullCorner => "pull corner",
        }
    }

    /// Unit of the amount.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Bend | Self::Twist => "deg",
            Self::Stretch | Self::PullCorner => "%",
        }
    }

    /// Range of the amount.
    pub fn range(self) -> (f64, f64) {
        match self {
            Self::Bend => (-120.0, 120.0),
            Self::Twist => (-60.0, 60.0),
            Self::Stretch => (-5.0, 5.0),
            Self::PullCorner => (-30.0, 30.0),
        }
    }

    /// The load at `amount` along `direction_deg`.
    pub fn load(self, amount: f64, direction_deg: f64) -> LoadCase {
        let kind = match self {
            Self::Bend => LoadKind::Bend {
                angle: amount.to_radians(),
            },
            Self::Twist => LoadKind::Twist {
                angle: amount.to_radians(),
            },
            Self::Stretch => LoadKind::Stretch {
                strain: amount / 100.0,
            },
            Self::PullCorner => LoadKind::PullCorner {
                lift: amount / 100.0,
            },
        };
        LoadCase {
            kind,
            direction: direction_deg.to_radians(),
        }
    }
}

/// The sheet scene's controls (saved with the app state).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SheetControls {
    /// The 3D view shows the sheet instead of the cell.
    pub shown: bool,
    /// Cells along a and b.
    pub tiles: [usize; 2],
    /// The load preset.
    pub preset: SheetPreset,
    /// Load direction \[deg\].
    pub direction_deg: f64,
    /// Load magnitude, in the preset's unit.
    pub amount: f64,
    /// Triangles of the plate (about).
    pub plate_triangles: usize,
}

impl Default for SheetControls {
    fn default() -> Self {
        Self {
            shown: false,
            tiles: [6, 6],
            preset: SheetPreset::Bend,
            direction_deg: 0.0,
            amount: 0.0,
            plate_triangles: 1000,
        }
    }
}

/// A sheet-scene action.
#[derive(Clone, Debug, PartialEq)]
pub enum SheetCommand {
    /// Shows or hides the sheet in the 3D view.
    Show(bool),
    /// Picks a load preset (the amount goes back to zero).
    SetPreset(SheetPreset),
    /// Sets the load direction \[deg\].
    SetDirection(f64),
    /// Sets the load magnitude (a handle drag): the plate is re-solved from its last state.
    SetAmount(f64),
    /// Sets the tile counts (the plate is rebuilt).
    SetTiles([usize; 2]),
    /// Solves the native tiles of the shown step at the current load (worker thread).
    SolveNative,
    /// Cancels the native solve.
    CancelNative,
}

/// What the sheet needs from the session: the shown step's cell and its K.
pub struct SheetContext<'a> {
    /// Mesh generation and step the K is of (the plate is rebuilt when they change).
    pub key: (u64, usize),
    /// The cell mesh.
    pub mesh: Option<Arc<PeriodicMesh>>,
    /// The sheet material.
    pub material: Material,
    /// The shown step's state.
    pub config: Option<CellConfig>,
    /// K of the shown step, once the analysis has it.
    pub stiffness: Option<PlateStiffness>,
    /// Settings of homogenization and of the sheet solves.
    pub settings: &'a RunSettings,
}

/// The live homogenized plate.
struct Plate {
    key: ((u64, usize), [usize; 2], usize),
    sheet: PlateSheet,
    origin: DVec3,
    sides: [DVec3; 2],
    stiffness: f64,
    force: f64,
    state: CellConfig,
    /// The last re-solve's factorization (its symbolic analysis is reused while the loaded
    /// regions keep the sparsity pattern).
    ldlt: Option<crate::solve::SparseLdlt>,
}

/// The native solve on its worker thread.
struct NativeJob {
    cancel: Arc<AtomicBool>,
    progress: Arc<AtomicUsize>,
    total: usize,
    rx: Receiver<Result<NativeSheetResult, String>>,
}

/// A solved native sheet, for the view.
#[derive(Clone, Debug)]
pub struct NativeSheetResult {
    /// Deformed positions \[m\].
    pub positions: Vec<DVec3>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// The load it was solved under.
    pub load: LoadCase,
    /// Time per Newton iteration \[s\].
    pub step_time_s: f64,
    /// Wall time of the whole native solve \[s\].
    pub wall_s: f64,
}

/// The sheet scene: its controls, the live plate and the native job.
#[derive(Default)]
pub struct SheetSession {
    /// The controls.
    pub controls: SheetControls,
    plate: Option<Plate>,
    native: Option<NativeJob>,
    /// The last native result.
    pub native_result: Option<NativeSheetResult>,
    /// The last problem or status line.
    pub status: Option<String>,
    /// Newton iterations and wall time \[s\] of the last plate solve.
    pub last_solve: Option<(usize, f64)>,
    /// Bumped whenever what the view shows changes.
    pub version: u64,
}

impl SheetSession {
    /// Applies a command; an error is kept in [`Self::status`] and returned as `false`.
    pub fn apply(&mut self, cmd: SheetCommand, ctx: &SheetContext) -> bool {
        let c = &mut self.controls;
        match cmd {
            SheetCommand::Show(s) => c.shown = s,
            SheetCommand::SetPreset(p) => {
                c.preset = p;
                c.amount = 0.0;
            }
            SheetCommand::SetDirection(d) if d.is_finite() => c.direction_deg = d,
            SheetCommand::SetAmount(a) if a.is_finite() => {
                let (lo, hi) = c.preset.range();
                c.amount = a.clamp(lo, hi);
            }
            SheetCommand::SetTiles(t) if (1..=30).contains(&t[0]) && (1..=30).contains(&t[1]) => {
                c.tiles = t
            }
            SheetCommand::SolveNative => return self.start_native(ctx),
            SheetCommand::CancelNative => {
                if let Some(j) = &self.native {
                    j.cancel.store(true, Ordering::SeqCst);
                }
                return true;
            }
            other => {
                self.status = Some(format!("refused: {other:?}"));
                return false;
            }
        }
        self.version += 1;
        if self.controls.shown {
            return self.update(ctx);
        }
        true
    }

    /// Rebuilds the plate when the step, the tiles or K changed, and solves it at the current
    /// load from its last state (from the reference after a rebuild or a failed solve).
    pub fn update(&mut self, ctx: &SheetContext) -> bool {
        let (Some(mesh), Some(config), Some(k)) = (&ctx.mesh, &ctx.config, ctx.stiffness) else {
            self.status = Some("the sheet needs the shown step's K (analysis running)".into());
            return false;
        };
        let c = self.controls;
        let key = (ctx.key, c.tiles, c.plate_triangles);
        if self.plate.as_ref().is_none_or(|p| p.key != key) {
            let centre = config.centroid(mesh);
            let origin = centre - 0.5 * (config.ta + config.tb);
            let sides = [c.tiles[0] as f64 * config.ta, c.tiles[1] as f64 * config.tb];
            match PlateSheet::new(&k, origin, sides, c.tiles, c.plate_triangles) {
                Ok(sheet) => {
                    let a = membrane_scale(&k);
                    let state = sheet.reference().clone();
                    let size = sides[0].length().max(sides[1].length());
                    self.plate = Some(Plate {
                        key,
                        sheet,
                        origin,
                        sides,
                        stiffness: ctx.settings.sheet.penalty * a,
                        force: a * size,
                        state,
                        ldlt: None,
                    });
                }
                Err(e) => {
                    self.status = Some(format!("sheet: {e}"));
                    self.plate = None;
                    return false;
                }
            }
        }
        let plate = self.plate.as_mut().expect("built above");
        let load = c.preset.load(c.amount, c.direction_deg);
        let frame = SheetFrame::new(
            plate.origin,
            plate.sides,
            load.direction,
            ctx.settings.sheet.region_fraction,
        );
        let t = Instant::now();
        let s = &ctx.settings.sheet;
        let warm = solve_from(
            &plate.sheet,
            &load,
            &frame,
            s,
            plate.stiffness,
            plate.force,
            1.0,
            plate.state.clone(),
            &mut plate.ldlt,
        );
        let solved = match warm {
            Ok(r) => Ok(r),
            // A big jump: load in increments from the reference instead.
            Err(_) => crate::sheet::solve::solve_load(
                &plate.sheet,
                &load,
                &frame,
                s,
                plate.stiffness,
                plate.force,
                &mut |_, _| true,
            )
            .map(|r| (r.state.clone(), r.newton_steps())),
        };
        self.version += 1;
        match solved {
            Ok((state, its)) => {
                plate.state = state;
                self.last_solve = Some((its, t.elapsed().as_secs_f64()));
                self.status = None;
                true
            }
            Err(e) => {
                self.status = Some(format!("sheet solve: {e}"));
                false
            }
        }
    }

    /// The step (mesh generation, step) the plate is of, once built.
    pub fn plate_key(&self) -> Option<(u64, usize)> {
        self.plate.as_ref().map(|p| p.key.0)
    }

    /// The plate's deformed positions and triangles, when it has been solved.
    pub fn plate_mesh(&self) -> Option<(&[DVec3], &[[u32; 3]])> {
        self.plate
            .as_ref()
            .map(|p| (p.state.positions.as_slice(), p.sheet.triangles()))
    }

    /// Load increments done and in all of the native solve, while it runs.
    pub fn native_progress(&self) -> Option<(usize, usize)> {
        self.native
            .as_ref()
            .map(|j| (j.progress.load(Ordering::SeqCst), j.total))
    }

    fn start_native(&mut self, ctx: &SheetContext) -> bool {
        if self.native.is_some() {
            self.status = Some("the native sheet is already being solved".into());
            return false;
        }
        let (Some(mesh), Some(config)) = (ctx.mesh.clone(), ctx.config.clone()) else {
            self.status = Some("no folded cell to tile".into());
            return false;
        };
        let c = self.controls;
        let load = c.preset.load(c.amount, c.direction_deg);
        let (material, settings) = (ctx.material, ctx.settings.clone());
        let cancel = Arc::new(AtomicBool::new(false));
        let progress = Arc::new(AtomicUsize::new(0));
        let (tx, rx) = channel();
        let total = settings.sheet.load_steps.max(1) + 1;
        let (cancel2, progress2) = (cancel.clone(), progress.clone());
        std::thread::spawn(move || {
            let t = Instant::now();
            let r = (|| -> Result<NativeSheetResult, String> {
                let h = crate::pipeline::homogenize(&mesh, &material, &config, &settings)
                    .map_err(|e| e.to_string())?;
                let which = Which {
                    native: true,
                    homogenized: false,
                };
                let cmp = crate::pipeline::sheet(
                    &mesh,
                    &h,
                    &material,
                    c.tiles,
                    &load,
                    which,
                    &settings,
                    &mut |p| {
                        if let crate::sheet::Progress::Step { done, .. } = p {
                            progress2.store(done + 1, Ordering::SeqCst);
                        }
                        !cancel2.load(Ordering::SeqCst)
                    },
                )
                .map_err(|e| e.to_string())?;
                let n = cmp.native.ok_or("no native result")?;
                Ok(NativeSheetResult {
                    positions: n.solved.state.positions,
                    triangles: n.triangles,
                    load,
                    step_time_s: n.report.step_time_s,
                    wall_s: t.elapsed().as_secs_f64(),
                })
            })();
            let _ = tx.send(r);
        });
        self.native = Some(NativeJob {
            cancel,
            progress,
            total,
            rx,
        });
        self.status = Some("solving the native tiles".into());
        true
    }

    /// Takes the native worker's result when it is there; true when something changed.
    pub fn poll(&mut self) -> bool {
        let Some(job) = &self.native else {
            return false;
        };
        match job.rx.try_recv() {
            Ok(r) => {
                self.native = None;
                match r {
                    Ok(n) => {
                        self.status = Some(format!(
                            "native tiles solved in {:.1} s ({:.3} s per Newton step)",
                            n.wall_s, n.step_time_s
                        ));
                        self.native_result = Some(n);
                    }
                    Err(e) => self.status = Some(format!("native sheet: {e}")),
                }
                self.version += 1;
                true
            }
            Err(TryRecvError::Empty) => false,
            Err(TryRecvError::Disconnected) => {
                self.native = None;
                self.status = Some("native sheet: the worker stopped".into());
                true
            }
        }
    }

    /// Whether the native solve runs.
    pub fn is_working(&self) -> bool {
        self.native.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pattern::lattice::Lattice;
    use glam::DVec2;

    fn flat() -> (Arc<PeriodicMesh>, CellConfig, PlateStiffness, Material) {
        let l = 0.01;
        let mesh = PeriodicMesh::regular(
            Lattice {
                a: DVec2::new(l, 0.0),
                b: DVec2::new(0.0, l),
            },
            4,
            4,
        )
        .unwrap();
        let m = Material::default();
        let config = CellConfig::flat(&mesh);
        let h = crate::pipeline::homogenize(&mesh, &m, &config, &RunSettings::default()).unwrap();
        (Arc::new(mesh), config, h.stiffness, m)
    }

    #[test]
    fn dragging_the_bend_handle_bends_the_plate_and_the_native_tiles_follow() {
        let (mesh, config, k, m) = flat();
        let mut settings = RunSettings::default();
        settings.sheet.load_steps = 2;
        let ctx = SheetContext {
            key: (1, 0),
            mesh: Some(mesh),
            material: m,
            config: Some(config),
            stiffness: Some(k),
            settings: &settings,
        };
        let mut s = SheetSession::default();
        s.controls.tiles = [3, 3];
        s.controls.plate_triangles = 300;
        assert!(s.apply(SheetCommand::Show(true), &ctx));
        let v0 = s.version;
        let z_span = |s: &SheetSession| {
            let (x, _) = s.plate_mesh().unwrap();
            let z = x.iter().map(|p| p.z);
            z.clone().fold(f64::NEG_INFINITY, f64::max) - z.fold(f64::INFINITY, f64::min)
        };
        assert!(z_span(&s) < 1e-12, "flat before the drag");
        // A drag in small moves, each re-solved from the last state.
        for a in [10.0, 20.0, 30.0] {
            assert!(s.apply(SheetCommand::SetAmount(a), &ctx), "{:?}", s.status);
        }
        assert!(s.version > v0);
        assert!(z_span(&s) > 1e-3, "bent: z span {}", z_span(&s));
        let (its, _) = s.last_solve.unwrap();
        assert!(its > 0);
        // Out-of-range amounts are clamped, NaN refused.
        assert!(s.apply(SheetCommand::SetAmount(1e9), &ctx));
        assert_eq!(s.controls.amount, 120.0);
        assert!(!s.apply(SheetCommand::SetAmount(f64::NAN), &ctx));
        assert!(s.apply(SheetCommand::SetAmount(30.0), &ctx));
        // The native tiles on the worker, with progress, to completion.
        assert!(s.apply(SheetCommand::SolveNative, &ctx));
        let t = Instant::now();
        while s.is_working() && t.elapsed().as_secs() < 60 {
            s.poll();
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        let n = s.native_result.as_ref().expect("native result");
        assert_eq!(n.load, SheetPreset::Bend.load(30.0, 0.0));
        assert!(n.positions.iter().any(|p| p.z.abs() > 1e-4));
        // A cancelled native solve reports it and leaves the old result.
        assert!(s.apply(SheetCommand::SolveNative, &ctx));
        assert!(s.apply(SheetCommand::CancelNative, &ctx));
        let t = Instant::now();
        while s.is_working() && t.elapsed().as_secs() < 60 {
            s.poll();
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        assert!(
            s.status.as_deref().unwrap_or("").contains("cancelled"),
            "{:?}",
            s.status
        );
        assert!(s.native_result.is_some());
    }

    /// Cost of one handle move (a 1 deg drag step re-solved from the last state) on a plate of
    /// about 1000 triangles: what a frame of the sheet scene waits for while dragging (slow
    /// timing study: `--ignored --nocapture`).
    #[test]
    #[ignore]
    fn handle_move_cost_at_1k_triangles() {
        let (mesh, config, k, m) = flat();
        let settings = RunSettings::default();
        let ctx = SheetContext {
            key: (1, 0),
            mesh: Some(mesh),
            material: m,
            config: Some(config),
            stiffness: Some(k),
            settings: &settings,
        };
        let mut s = SheetSession::default();
        s.apply(SheetCommand::Show(true), &ctx);
        let t = Instant::now();
        let mut its = 0;
        for a in 1..=40 {
            s.apply(SheetCommand::SetAmount(a as f64), &ctx);
            its += s.last_solve.unwrap().0;
        }
        let dt = t.elapsed().as_secs_f64() / 40.0;
        println!(
            "plate {} triangles: {:.1} ms per 1 deg handle move, {:.1} Newton its per move",
            s.plate_mesh().unwrap().1.len(),
            1e3 * dt,
            its as f64 / 40.0
        );
    }

    #[test]
    fn without_k_the_sheet_waits_for_the_analysis() {
        let settings = RunSettings::default();
        let ctx = SheetContext {
            key: (1, 0),
            mesh: None,
            material: Material::default(),
            config: None,
            stiffness: None,
            settings: &settings,
        };
        let mut s = SheetSession::default();
        assert!(!s.apply(SheetCommand::Show(true), &ctx));
        assert!(s.plate_mesh().is_none());
        assert!(s.status.is_some());
    }
}
