//! Background work: folding (through [`crate::fold::fold`]'s observer), crease modes, and the
//! stiffness analysis of a step (homogenize + analyze + centrosymmetry). Each job sends its
//! results over a channel; the UI polls the channels once per frame and never blocks.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::analysis::Profiles;
use crate::analysis::symmetry::SymmetryClass;
use crate::fold::metrics::membrane_rest;
use crate::fold::{CreaseMode, FoldOutcome, FoldStep, Snap, StopReason};
use crate::homogenize::PlasticReset;
use crate::log::RunLogger;
use crate::mesh::PeriodicMesh;
use crate::pattern::{Material, Pattern};
use crate::pipeline::{self, RunSettings};
use crate::shell::config::CellConfig;

/// Shared controls of a running fold: cancel, pause, and a budget of single steps.
#[derive(Debug, Default)]
pub struct FoldControl {
    /// Set to stop the fold (the observer returns false).
    pub cancel: AtomicBool,
    /// While set, the worker waits after each step.
    pub paused: AtomicBool,
    /// Steps the worker may take while paused.
    pub step_budget: AtomicUsize,
}

impl FoldControl {
    /// Called by the observer after each step: waits while paused (unless a single step is
    /// allowed); returns false when the fold is to stop.
    fn proceed(&self) -> bool {
        loop {
            if self.cancel.load(Ordering::SeqCst) {
                return false;
            }
            if !self.paused.load(Ordering::SeqCst) {
                return true;
            }
            if self
                .step_budget
                .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |b| b.checked_sub(1))
                .is_ok()
            {
                return true;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

/// How a fold ended.
#[derive(Clone, Debug)]
pub struct FoldFinished {
    /// Why it stopped (`Err`: the message of a failure; the steps before it were sent).
    pub stop: Result<StopReason, String>,
    /// The ranked crease modes of the fold.
    pub modes: Vec<CreaseMode>,
    /// Total wall time \[s\].
    pub time_s: f64,
    /// The steps that snapped through to another branch (kept on a failure too).
    pub snaps: Vec<Snap>,
    /// How logging to rerun went, when the fold was logged: `Ok` once everything reached the
    /// sink (the logger is finished before this event is sent), `Err` with the reason logging
    /// stopped (the fold itself is unaffected).
    pub log: Option<Result<(), String>>,
}

/// Logging a fold to rerun from the worker: the pattern first, every step as it is accepted,
/// and at the end the analysis (homogenize + polar profiles) of the last step, as
/// `foldmat run --rerun` logs them.
pub struct FoldLogging {
    /// An open logger (see [`crate::log::RunLogger`]).
    pub logger: RunLogger,
    /// The pattern that was meshed.
    pub pattern: Pattern,
}

/// Messages of a fold job.
#[derive(Clone, Debug)]
pub enum FoldEvent {
    /// An accepted step and its state (step 0, the flat state, first).
    Step(Box<(FoldStep, CellConfig)>),
    /// The fold ended.
    Finished(FoldFinished),
}

/// A fold on a worker thread.
pub struct FoldJob {
    /// Controls shared with the worker.
    pub control: Arc<FoldControl>,
    /// Events from the worker.
    pub events: Receiver<FoldEvent>,
    /// Mesh generation the fold belongs to.
    pub generation: u64,
    handle: Option<JoinHandle<()>>,
}

impl FoldJob {
    /// Starts folding `mesh` with `settings` (through [`pipeline::fold`]); `paused` with
    /// `step_budget` steps lets it take only that many; `logging` logs the fold to rerun on
    /// the worker thread.
    pub fn start(
        mesh: Arc<PeriodicMesh>,
        material: Material,
        settings: RunSettings,
        generation: u64,
        (paused, step_budget): (bool, usize),
        logging: Option<FoldLogging>,
    ) -> Self {
        let control = Arc::new(FoldControl::default());
        control.paused.store(paused, Ordering::SeqCst);
        control.step_budget.store(step_budget, Ordering::SeqCst);
        let (tx, rx) = channel();
        let c = control.clone();
        let handle = std::thread::Builder::new()
            .name("foldmat-fold".into())
            .spawn(move || run_fold(&mesh, &material, &settings, &c, &tx, logging))
            .expect("spawning the fold worker");
        Self {
            control,
            events: rx,
            generation,
            handle: Some(handle),
        }
    }

    /// Asks the worker to stop after the step it is computing.
    pub fn cancel(&self) {
        self.control.cancel.store(true, Ordering::SeqCst);
    }

    /// Pauses or resumes.
    pub fn set_paused(&self, paused: bool) {
        self.control.paused.store(paused, Ordering::SeqCst);
    }

    /// Lets a paused worker take one more step.
    pub fn single_step(&self) {
        self.control.step_budget.fetch_add(1, Ordering::SeqCst);
    }

    /// Whether the worker thread has ended.
    pub fn is_finished(&self) -> bool {
        self.handle.as_ref().is_none_or(|h| h.is_finished())
    }

    /// Cancels and waits for the worker to end.
    pub fn cancel_and_join(mut self) {
        self.cancel();
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

impl Drop for FoldJob {
    fn drop(&mut self) {
        // A dropped job must not keep folding in the background.
        self.cancel();
    }
}

fn run_fold(
    mesh: &PeriodicMesh,
    material: &Material,
    settings: &RunSettings,
    control: &FoldControl,
    tx: &Sender<FoldEvent>,
    mut logging: Option<FoldLogging>,
) {
    let t = Instant::now();
    // Rest data for the strain colours, only when logging (a degenerate mesh fails the fold
    // itself with a proper error).
    let rest = match &mut logging {
        Some(l) => {
            l.logger.log_pattern(&l.pattern);
            membrane_rest(mesh).unwrap_or_default()
        }
        None => Vec::new(),
    };
    let mut listening = true;
    let result = pipeline::fold(mesh, material, settings, &mut |step, config| {
        if let Some(l) = &mut logging {
            l.logger.log_step(step, mesh, config, &rest);
        }
        // A closed receiver means nobody listens any more: stop.
        if tx
            .send(FoldEvent::Step(Box::new((*step, config.clone()))))
            .is_err()
        {
            listening = false;
            return false;
        }
        control.proceed()
    });
    let log = logging.map(|mut l| {
        if listening && let Ok(o) = &result {
            log_last_analysis(&mut l.logger, mesh, material, settings, o);
        }
        l.logger.finish_status()
    });
    let finished = match result {
        Ok(o) => FoldFinished {
            stop: Ok(o.stop),
            modes: o.modes,
            time_s: o.time_s,
            snaps: o.snaps,
            log,
        },
        Err(e) if e.partial_fold().is_some() => FoldFinished {
            stop: Err(e.to_string()),
            modes: e
                .partial_fold()
                .map(|o| o.modes.clone())
                .unwrap_or_default(),
            time_s: t.elapsed().as_secs_f64(),
            snaps: e
                .partial_fold()
                .map(|o| o.snaps.clone())
                .unwrap_or_default(),
            log,
        },
        Err(e) => FoldFinished {
            stop: Err(e.to_string()),
            modes: Vec::new(),
            time_s: t.elapsed().as_secs_f64(),
            snaps: Vec::new(),
            log,
        },
    };
    let _ = tx.send(FoldEvent::Finished(finished));
}

/// Logs the analysis of the fold's last step (homogenized and analysed through
/// [`pipeline::material`] with the fold's settings, as `foldmat run` does); a state that cannot
/// be homogenized or analysed is logged as nothing.
fn log_last_analysis(
    logger: &mut RunLogger,
    mesh: &PeriodicMesh,
    material: &Material,
    settings: &RunSettings,
    outcome: &FoldOutcome,
) {
    if !logger.is_enabled() {
        return;
    }
    let Ok(m) = pipeline::material(mesh, material, outcome.last_state(), settings) else {
        return;
    };
    if let Ok(a) = &m.analysis {
        logger.log_analysis(
            outcome.last_step().step,
            &a.stiffness.profiles,
            &m.homogenized.stiffness,
        );
    }
}

/// The crease modes of a mesh at its flat state, computed on a worker thread.
pub struct ModesJob {
    /// The result.
    pub result: Receiver<Result<Vec<CreaseMode>, String>>,
    /// Mesh generation.
    pub generation: u64,
}

impl ModesJob {
    /// Starts computing the crease modes ([`pipeline::crease_modes`]: free creases, as the
    /// fold does).
    pub fn start(
        mesh: Arc<PeriodicMesh>,
        material: Material,
        settings: RunSettings,
        generation: u64,
    ) -> Self {
        let (tx, rx) = channel();
        std::thread::Builder::new()
            .name("foldmat-modes".into())
            .spawn(move || {
                let r =
                    pipeline::crease_modes(&mesh, &material, &settings).map_err(|e| e.to_string());
                let _ = tx.send(r);
            })
            .expect("spawning the modes worker");
        Self {
            result: rx,
            generation,
        }
    }
}

/// Which step of which mesh an analysis is of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AnalysisKey {
    /// Mesh generation.
    pub generation: u64,
    /// Step index.
    pub step: usize,
}

/// A request for the analysis worker.
#[derive(Clone)]
pub struct AnalysisRequest {
    /// What it is of.
    pub key: AnalysisKey,
    /// The mesh.
    pub mesh: Arc<PeriodicMesh>,
    /// The material.
    pub material: Material,
    /// The state to homogenize.
    pub config: CellConfig,
    /// The settings to homogenize and analyse it with.
    pub settings: RunSettings,
    /// Folding magnitude of the state \[deg\] (for the caption).
    pub magnitude_deg: f64,
}

/// What the plots show for one step.
#[derive(Clone, Debug)]
pub struct AnalysisResult {
    /// What it is of.
    pub key: AnalysisKey,
    /// Folding magnitude \[deg\].
    pub magnitude_deg: f64,
    /// K of the step.
    pub stiffness: crate::PlateStiffness,
    /// Polar profiles.
    pub profiles: Profiles,
    /// Symmetry class of A, with the principal angle when it has one.
    pub membrane_symmetry: (SymmetryClass, Option<f64>),
    /// Symmetry class of D.
    pub bending_symmetry: (SymmetryClass, Option<f64>),
    /// |B| / sqrt(|A| |D|).
    pub coupling_ratio: f64,
    /// Centrosymmetry: d_avg / L and the verdict, or why it failed.
    pub centrosymmetry: Result<(f64, bool), String>,
    /// The plastic reset the auto policy applied, and whether it had to leave the paper's
    /// creases-only reset.
    pub reset: (PlasticReset, bool),
    /// Wall time of the analysis \[s\].
    pub time_s: f64,
}

/// Runs one analysis through [`pipeline::material`] (homogenize, analyse the stiffness, check
/// the centrosymmetry of the relaxed cell).
pub fn analyze(req: &AnalysisRequest) -> Result<AnalysisResult, String> {
    let t = Instant::now();
    let m = pipeline::material(&req.mesh, &req.material, &req.config, &req.settings)
        .map_err(|e| e.to_string())?;
    AnalysisResult::of(req.key, req.magnitude_deg, m, t)
}

impl AnalysisResult {
    /// What the plots show of a pipeline result (`started`: when its work began).
    pub fn of(
        key: AnalysisKey,
        magnitude_deg: f64,
        m: pipeline::StateMaterial,
        started: Instant,
    ) -> Result<Self, String> {
        let h = m.homogenized;
        let cell = m.analysis.map_err(|e| e.to_string())?;
        let a = cell.stiffness;
        let centro = cell
            .centrosymmetry
            .map(|r| (r.d_avg_over_l, r.centrosymmetric))
            .map_err(|e| e.to_string());
        Ok(Self {
            key,
            magnitude_deg,
            stiffness: h.stiffness,
            profiles: a.profiles,
            membrane_symmetry: (
                a.membrane_symmetry.class,
                a.membrane_symmetry.principal_angle_deg,
            ),
            bending_symmetry: (
                a.bending_symmetry.class,
                a.bending_symmetry.principal_angle_deg,
            ),
            coupling_ratio: a.coupling.ratio,
            centrosymmetry: centro,
            reset: (h.reset, h.reset_fallback.is_some()),
            time_s: started.elapsed().as_secs_f64(),
        })
    }
}

struct Slot {
    request: Option<AnalysisRequest>,
    quit: bool,
}

/// A long-lived analysis thread that works on the newest request only: requests made while it
/// is busy replace each other, so it never falls behind a running fold.
pub struct AnalysisWorker {
    slot: Arc<(Mutex<Slot>, Condvar)>,
    /// Results, with the key they are of.
    pub results: Receiver<(AnalysisKey, Result<AnalysisResult, String>)>,
    /// Set while an analysis runs.
    pub busy: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl Default for AnalysisWorker {
    fn default() -> Self {
        Self::new()
    }
}

impl AnalysisWorker {
    /// Starts the thread.
    pub fn new() -> Self {
        let slot = Arc::new((
            Mutex::new(Slot {
                request: None,
                quit: false,
            }),
            Condvar::new(),
        ));
        let busy = Arc::new(AtomicBool::new(false));
        let (tx, rx) = channel();
        let (s, b) = (slot.clone(), busy.clone());
        let handle = std::thread::Builder::new()
            .name("foldmat-analysis".into())
            .spawn(move || {
                loop {
                    let req = {
                        let (m, cv) = &*s;
                        let mut g = m.lock().expect("analysis slot");
                        while g.request.is_none() && !g.quit {
                            g = cv.wait(g).expect("analysis slot");
                        }
                        if g.quit {
                            return;
                        }
                        b.store(true, Ordering::SeqCst);
                        g.request.take().expect("a request")
                    };
                    let r = analyze(&req);
                    b.store(false, Ordering::SeqCst);
                    if tx.send((req.key, r)).is_err() {
                        return;
                    }
                }
            })
            .expect("spawning the analysis worker");
        Self {
            slot,
            results: rx,
            busy,
            handle: Some(handle),
        }
    }

    /// Replaces the pending request.
    pub fn request(&self, req: AnalysisRequest) {
        let (m, cv) = &*self.slot;
        m.lock().expect("analysis slot").request = Some(req);
        cv.notify_one();
    }

    /// Whether a request waits or runs.
    pub fn is_working(&self) -> bool {
        self.busy.load(Ordering::SeqCst)
            || self
                .slot
                .0
                .lock()
                .map(|g| g.request.is_some())
                .unwrap_or(false)
    }
}

impl Drop for AnalysisWorker {
    fn drop(&mut self) {
        let (m, cv) = &*self.slot;
        if let Ok(mut g) = m.lock() {
            g.quit = true;
            g.request = None;
        }
        cv.notify_one();
        // Do not join: an analysis in progress may take a while; the thread ends after it.
        drop(self.handle.take());
    }
}
