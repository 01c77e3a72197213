//! Background refinement: the app folds at its interactive mesh (a preview); when a fold has
//! finished, the same pattern and settings go through [`pipeline::run_accurately`] to the
//! app's quality target on a worker thread (meshes refined until K's estimated error meets
//! it, each folded to the same magnitude), and the plots switch to that result, labelled
//! with its error estimate and drawn with its error band.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, channel};
use std::time::Instant;

use super::worker::{AnalysisKey, AnalysisResult};
use crate::pattern::Pattern;
use crate::pipeline::estimate::ErrorEstimate;
use crate::pipeline::{self, LevelSummary, Progress, RunSettings};

/// A refined result of the fold's last step.
#[derive(Clone, Debug)]
pub struct Refined {
    /// What the plots show (its key: the mesh generation and step it refines).
    pub analysis: AnalysisResult,
    /// Vertices of the refined mesh.
    pub vertices: usize,
    /// K's estimated error there.
    pub estimate: Option<ErrorEstimate>,
    /// Whether the estimate met the target.
    pub meets_tolerance: Option<bool>,
    /// Every mesh computed.
    pub levels: Vec<LevelSummary>,
}

/// Messages of a refinement.
pub enum RefineEvent {
    /// A mesh is being folded.
    Level {
        /// Its index.
        index: usize,
        /// Its vertices.
        vertices: usize,
    },
    /// The refinement ended (`Err`: why).
    Done(Box<Result<Refined, String>>),
}

/// A refinement on a worker thread.
pub struct RefineJob {
    cancel: Arc<AtomicBool>,
    /// Its events.
    pub events: Receiver<RefineEvent>,
    /// Which step of which mesh it refines.
    pub key: AnalysisKey,
}

impl RefineJob {
    /// Starts refining `pattern` folded to `settings.fold.target_magnitude_deg` until K's
    /// estimated error meets `settings.accuracy.tolerance`.
    pub fn start(pattern: Pattern, settings: RunSettings, key: AnalysisKey) -> Self {
        let cancel = Arc::new(AtomicBool::new(false));
        let (tx, rx) = channel();
        let stop = cancel.clone();
        std::thread::Builder::new()
            .name("foldmat-refine".into())
            .spawn(move || {
                let t = Instant::now();
                let level_tx = tx.clone();
                let run = pipeline::run_accurately(&pattern, &settings, &mut |p| {
                    if let Progress::Level {
                        index, vertices, ..
                    } = p
                    {
                        let _ = level_tx.send(RefineEvent::Level { index, vertices });
                    }
                    !stop.load(Ordering::SeqCst)
                });
                if stop.load(Ordering::SeqCst) {
                    return;
                }
                let done = run.map_err(|e| e.to_string()).and_then(|r| {
                    let magnitude = r.fold.last_step().fold_magnitude_deg;
                    let vertices = r.meshed.quality.vertices;
                    Ok(Refined {
                        analysis: AnalysisResult::of(key, magnitude, r.material, t)?,
                        vertices,
                        estimate: r.estimate,
                        meets_tolerance: r.meets_tolerance,
                        levels: r.levels,
                    })
                });
                let _ = tx.send(RefineEvent::Done(Box::new(done)));
            })
            .expect("spawning the refinement worker");
        Self {
            cancel,
            events: rx,
            key,
        }
    }

    /// Asks the worker to stop (its result is dropped).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::SeqCst);
    }
}

impl Drop for RefineJob {
    fn drop(&mut self) {
        self.cancel();
    }
}
