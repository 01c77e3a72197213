//! The logger over the rerun SDK (feature `rerun`).

use std::collections::HashMap;
use std::path::Path;
use std::time::Duration;

use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial2DView, Spatial3DView, Tabs, TextDocumentView,
    TimeSeriesView, Vertical,
};
use rerun::{RecordingStream, RecordingStreamBuilder};

use super::scene::{self, MeshFrame, SHEET_TILES, TiledTopology};
use super::{
    APPLICATION_ID, FOLD_TIMELINE, LogError, STEP_TIMELINE, connect_url, fold_timeline_value,
    paths, sanitize_name, sweep_timeline,
};
use crate::analysis::Profiles;
use crate::fold::FoldStep;
use crate::fold::metrics::{triangle_strains, vertex_max_strain};
use crate::mesh::PeriodicMesh;
use crate::pattern::Pattern;
use crate::shell::config::CellConfig;
use crate::shell::membrane::MembraneRest;
use crate::stiffness::PlateStiffness;

/// How long [`RunLogger::finish`] waits for the sink to take everything.
const FINISH_TIMEOUT: Duration = Duration::from_secs(10);

/// Logs a run to rerun: a file, a running viewer or (for tests) memory.
///
/// Every `log_*` call is infallible: the first error prints one warning on stderr and turns
/// logging off for the rest of the run. Cheap to call when disabled.
pub struct RunLogger {
    rec: Option<RecordingStream>,
    /// Where the data goes, for messages ("rerun file x.rrd", ...).
    target: String,
    error: Option<String>,
    /// The last step logged and its value on the fold timeline.
    last_step: Option<(usize, i64)>,
    /// The next point index of each swept parameter.
    sweep_index: HashMap<String, i64>,
    /// The tiled cell and sheet of the mesh last logged, with its [`scene::topology_key`].
    topology: Option<(u64, TiledTopology, TiledTopology)>,
}

impl std::fmt::Debug for RunLogger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunLogger")
            .field("enabled", &self.rec.is_some())
            .field("target", &self.target)
            .field("error", &self.error)
            .finish()
    }
}

fn builder() -> RecordingStreamBuilder {
    RecordingStreamBuilder::new(APPLICATION_ID)
        .enabled(true)
        .with_default_blueprint(blueprint())
}

/// The default layout: the cell and the sheet in 3D, the pattern, the polar profiles and K,
/// and the per-step scalars.
fn blueprint() -> Blueprint {
    let mut polar: Vec<ContainerLike> = scene::profile_columns(&Profiles::default())
        .iter()
        .map(|(name, _, unit)| {
            Spatial2DView::new(format!("{name} [{unit}]"))
                .with_origin(format!("/{}/{name}", paths::POLAR))
                .into()
        })
        .collect();
    polar.push(
        TextDocumentView::new("K")
            .with_origin(format!("/{}", paths::POLAR_K))
            .into(),
    );
    Blueprint::new(Horizontal::new([
        Vertical::new([
            Spatial3DView::new("folded cell")
                .with_origin("/cell")
                .into(),
            Spatial3DView::new("3x3 sheet").with_origin("/sheet").into(),
        ])
        .into(),
        Vertical::new([
            Spatial2DView::new("crease pattern")
                .with_origin("/pattern")
                .into(),
            Tabs::new(polar).into(),
        ])
        .into(),
        Tabs::new([
            TimeSeriesView::new("per step").with_origin("/stats").into(),
            TimeSeriesView::new("sweeps").with_origin("/sweep").into(),
        ])
        .into(),
    ]))
}

/// The per-step part of a Mesh3D, plus the triangles when `triangles` is given (only when the
/// mesh is new: the viewer keeps the latest triangles for later steps).
fn mesh3d(f: &MeshFrame, triangles: Option<&[[u32; 3]]>) -> rerun::Mesh3D {
    let m = rerun::Mesh3D::update_fields()
        .with_vertex_positions(f.positions.iter().copied())
        .with_vertex_normals(f.normals.iter().copied())
        .with_vertex_colors(f.colors.iter().map(|&c| rgb(c)));
    match triangles {
        Some(t) => m.with_triangle_indices(t.iter().copied()),
        None => m,
    }
}

fn rgb(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

impl RunLogger {
    fn with_stream(rec: RecordingStream, target: String) -> Self {
        let mut logger = Self {
            rec: Some(rec),
            target,
            error: None,
            last_step: None,
            sweep_index: HashMap::new(),
            topology: None,
        };
        logger.guard("view coordinates", |rec| {
            for root in ["cell", "sheet"] {
                rec.log_static(root, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
            }
            Ok(())
        });
        logger
    }

    /// A logger that logs nothing.
    pub fn disabled() -> Self {
        Self {
            rec: None,
            target: "nothing".to_owned(),
            error: None,
            last_step: None,
            sweep_index: HashMap::new(),
            topology: None,
        }
    }

    /// Logs into an `.rrd` file (created or truncated now), which the rerun viewer opens.
    pub fn to_file(path: &Path) -> Result<Self, LogError> {
        let rec = builder()
            .save(path)
            .map_err(|e| LogError::Rerun(format!("{}: {e}", path.display())))?;
        Ok(Self::with_stream(
            rec,
            format!("rerun file {}", path.display()),
        ))
    }

    /// Streams to a running viewer: `None` for one on this machine at rerun's default port,
    /// `host:port`, or a full `rerun+http://host:port/proxy` URL (see [`connect_url`]). The
    /// connection is made in the background; if no viewer answers, [`Self::finish`] warns.
    pub fn connect(addr: Option<&str>) -> Result<Self, LogError> {
        let url = connect_url(addr);
        let rec = builder()
            .connect_grpc_opts(url.clone())
            .map_err(|e| LogError::Rerun(format!("{url}: {e}")))?;
        Ok(Self::with_stream(rec, format!("rerun viewer at {url}")))
    }

    /// Logs into memory; the storage gives the messages back (for tests and embedding).
    pub fn memory() -> Result<(Self, rerun::sink::MemorySinkStorage), LogError> {
        let (rec, storage) = builder()
            .memory()
            .map_err(|e| LogError::Rerun(e.to_string()))?;
        Ok((Self::with_stream(rec, "memory".to_owned()), storage))
    }

    /// Whether calls still log (false when disabled or after an error).
    pub fn is_enabled(&self) -> bool {
        self.rec.is_some()
    }

    /// The error that turned logging off, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// The underlying stream, for logging more than this API covers.
    pub fn stream(&self) -> Option<&RecordingStream> {
        self.rec.as_ref()
    }

    /// Names the recording (shown in the viewer's recording list).
    pub fn set_recording_name(&mut self, name: &str) {
        self.guard("recording name", |rec| rec.send_recording_name(name));
    }

    /// Runs `f` on the stream; the first error warns once and disables the logger.
    fn guard(
        &mut self,
        what: &str,
        f: impl FnOnce(&RecordingStream) -> Result<(), rerun::RecordingStreamError>,
    ) {
        let Some(rec) = &self.rec else { return };
        if let Err(e) = f(rec) {
            self.fail(what, &e.to_string());
        }
    }

    fn fail(&mut self, what: &str, message: &str) {
        eprintln!(
            "warning: logging to {} failed ({what}: {message}); rerun logging is off for the rest of this run",
            self.target
        );
        self.error = Some(format!("{what}: {message}"));
        self.rec = None;
    }

    /// The crease pattern (static): `pattern/creases` (M/V coloured, labelled strips) and
    /// `pattern/lattice` (the cell parallelogram).
    pub fn log_pattern(&mut self, pattern: &Pattern) {
        if self.rec.is_none() {
            return;
        }
        let strips = scene::crease_strips(pattern);
        let lattice = scene::lattice_strip(pattern.lattice.a, pattern.lattice.b);
        self.guard("pattern", |rec| {
            rec.log_static(
                paths::PATTERN_CREASES,
                &rerun::LineStrips2D::new(
                    strips
                        .iter()
                        .map(|s| rerun::LineStrip2D::from_iter(s.points.iter().copied())),
                )
                .with_colors(strips.iter().map(|s| rgb(s.rgb)))
                .with_labels(strips.iter().map(|s| s.label.clone()))
                .with_radii([rerun::Radius::new_ui_points(2.0)])
                .with_draw_order(2.0),
            )?;
            rec.log_static(
                paths::PATTERN_LATTICE,
                &rerun::LineStrips2D::new([rerun::LineStrip2D::from_iter(lattice)])
                    .with_colors([rgb(scene::LATTICE_RGB)])
                    .with_radii([rerun::Radius::new_ui_points(1.0)])
                    .with_draw_order(1.0),
            )
        });
    }

    /// One fold step on the `step` and `fold_magnitude_mdeg` timelines: the cell and a 3x3
    /// sheet coloured by per-vertex max membrane strain (from `membrane_rest`, one per
    /// triangle in mesh order, e.g. [`crate::fold::metrics::membrane_rest`]), and the
    /// `stats/*` scalars.
    pub fn log_step(
        &mut self,
        step: &FoldStep,
        mesh: &PeriodicMesh,
        config: &CellConfig,
        membrane_rest: &[MembraneRest],
    ) {
        if self.rec.is_none() {
            return;
        }
        let strains = vertex_max_strain(mesh, &triangle_strains(membrane_rest, mesh, config));
        let key = scene::topology_key(mesh);
        let new_mesh = self.topology.as_ref().is_none_or(|(k, _, _)| *k != key);
        if new_mesh {
            self.topology = Some((
                key,
                TiledTopology::new(mesh, 1),
                TiledTopology::new(mesh, SHEET_TILES),
            ));
        }
        let (_, cell_topo, sheet_topo) = self.topology.as_ref().expect("set above");
        let cell = mesh3d(
            &cell_topo.frame(config, &strains),
            new_mesh.then_some(&cell_topo.triangles[..]),
        );
        let sheet = mesh3d(
            &sheet_topo.frame(config, &strains),
            new_mesh.then_some(&sheet_topo.triangles[..]),
        );
        let fold_time = fold_timeline_value(step.fold_magnitude_deg);
        self.last_step = Some((step.step, fold_time));
        let stats = [
            step.energy.membrane,
            step.energy.bending,
            step.energy.crease,
            step.strain.max,
            step.strain.rms,
            step.newton_iterations as f64,
            step.time_s,
        ];
        self.guard("fold step", |rec| {
            rec.reset_time();
            rec.set_time_sequence(STEP_TIMELINE, step.step as i64);
            rec.set_time_sequence(FOLD_TIMELINE, fold_time);
            rec.log(paths::CELL_MESH, &cell)?;
            rec.log(paths::SHEET_MESH, &sheet)?;
            for (path, value) in paths::STATS.iter().zip(stats) {
                rec.log(*path, &rerun::Scalars::single(value))?;
            }
            rec.reset_time();
            Ok(())
        });
    }

    fn log_profiles(
        rec: &RecordingStream,
        profiles: &Profiles,
        k: &PlateStiffness,
        title: &str,
    ) -> Result<(), rerun::RecordingStreamError> {
        for (name, values, _) in scene::profile_columns(profiles) {
            let strip = scene::polar_strip(&profiles.alpha_deg, values);
            rec.log(
                format!("{}/{name}", paths::POLAR),
                &rerun::LineStrips2D::new([rerun::LineStrip2D::from_iter(strip)]),
            )?;
        }
        rec.log(
            paths::POLAR_K,
            &rerun::TextDocument::from_markdown(scene::stiffness_markdown(k, title)),
        )
    }

    /// The analysis of the state reached at `step`: `polar/*` profiles and `polar/K`, on the
    /// `step` timeline (and the fold timeline when `step` was the last one logged).
    pub fn log_analysis(&mut self, step: usize, profiles: &Profiles, k: &PlateStiffness) {
        if self.rec.is_none() {
            return;
        }
        let fold_time = self.last_step.and_then(|(s, t)| (s == step).then_some(t));
        self.guard("analysis", |rec| {
            rec.reset_time();
            rec.set_time_sequence(STEP_TIMELINE, step as i64);
            if let Some(t) = fold_time {
                rec.set_time_sequence(FOLD_TIMELINE, t);
            }
            let title = format!("K at step {step}");
            Self::log_profiles(rec, profiles, k, &title)?;
            rec.reset_time();
            Ok(())
        });
    }

    /// The next point of a sweep over `param`: its entity path base `sweep/<param>`, its
    /// timeline and index (counted per parameter, from 0). `None` when disabled or when the
    /// timeline name is refused (which turns logging off).
    fn next_sweep_point(&mut self, param: &str) -> Option<(String, rerun::TimelineName, i64)> {
        self.rec.as_ref()?;
        let name = sanitize_name(param);
        let index = self.sweep_index.entry(name.clone()).or_insert(0);
        let i = *index;
        *index += 1;
        match rerun::TimelineName::try_new(sweep_timeline(param)) {
            Ok(t) => Some((format!("{}/{name}", paths::SWEEP), t, i)),
            Err(e) => {
                self.fail("sweep timeline", &e.to_string());
                None
            }
        }
    }

    /// One point of a sweep over `param`: on the timeline `sweep_<param>` (sequence: the
    /// point's index, counted per parameter), `sweep/<param>/value` = `value`, the profiles'
    /// extrema as `sweep/<param>/<profile>_{min,max}`, and `polar/*` with `polar/K`.
    pub fn log_sweep_point(
        &mut self,
        param: &str,
        value: f64,
        profiles: &Profiles,
        k: &PlateStiffness,
    ) {
        let Some((base, timeline, i)) = self.next_sweep_point(param) else {
            return;
        };
        let extrema = scene::profile_extrema(profiles);
        self.guard("sweep point", |rec| {
            rec.reset_time();
            rec.set_time_sequence(timeline, i);
            rec.log(format!("{base}/value"), &rerun::Scalars::single(value))?;
            for (what, v) in extrema {
                rec.log(format!("{base}/{what}"), &rerun::Scalars::single(v))?;
            }
            Self::log_profiles(rec, profiles, k, &format!("K at {param} = {value}"))?;
            rec.reset_time();
            Ok(())
        });
    }

    /// A sweep point that failed: it takes its index on `sweep_<param>` like
    /// [`Self::log_sweep_point`] (so indices stay the positions in the sweep), with
    /// `sweep/<param>/value` and the reason as a warning on `sweep/<param>/error`.
    pub fn log_sweep_failure(&mut self, param: &str, value: f64, error: &str) {
        let Some((base, timeline, i)) = self.next_sweep_point(param) else {
            return;
        };
        self.guard("sweep point", |rec| {
            rec.reset_time();
            rec.set_time_sequence(timeline, i);
            rec.log(format!("{base}/value"), &rerun::Scalars::single(value))?;
            rec.log(
                format!("{base}/error"),
                &rerun::TextLog::new(format!("{param} = {value}: {error}"))
                    .with_level(rerun::TextLogLevel::WARN),
            )?;
            rec.reset_time();
            Ok(())
        });
    }

    /// Flushes everything to the sink (waiting up to 10 s) and closes it; a sink that did not
    /// take everything (a file that could not be written, no viewer listening) warns.
    pub fn finish(self) {
        let _ = self.finish_status();
    }

    /// [`Self::finish`], returning the error that turned logging off during the run or while
    /// finishing (already printed as the warning), if any.
    pub fn finish_status(mut self) -> Result<(), String> {
        if let Some(rec) = self.rec.take()
            && let Err(e) = rec.flush_with_timeout(FINISH_TIMEOUT)
        {
            self.rec = Some(rec);
            self.fail("finishing", &e.to_string());
        }
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}
