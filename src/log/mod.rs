//! Logging runs to the rerun viewer (cargo feature `rerun`, off by default).
//!
//! A [`RunLogger`] writes a fold, its analysis and sweeps to an `.rrd` file
//! ([`RunLogger::to_file`]) or streams them to a running viewer ([`RunLogger::connect`]).
//! Without the feature the same API exists as a no-op: the constructors return
//! [`LogError::NotBuilt`] and [`RunLogger::disabled`] logs nothing, so callers need no `cfg`.
//!
//! Logging never fails a run: the `log_*` methods return nothing; the first error is printed
//! as one warning on stderr and logging is off for the rest of the run (see
//! [`RunLogger::error`]). The logger is `Send`; each call serializes its data on the calling
//! thread and hands it to rerun's background batcher.
//!
//! Entity layout (see also the README, "Logging to rerun"):
//!
//! | entity | what | timelines |
//! |---|---|---|
//! | `pattern/creases` | crease pattern, 2D strips, mountain #D55E00, valley #0072B2, labelled | static |
//! | `pattern/lattice` | the lattice parallelogram | static |
//! | `cell/mesh` | the folded cell, Mesh3D coloured by per-vertex max membrane strain | `step`, `fold_magnitude_mdeg` |
//! | `sheet/mesh` | a 3x3 tiled patch of it, same colours | `step`, `fold_magnitude_mdeg` |
//! | `stats/energy/{membrane,bending,crease}` \[J\], `stats/strain/{max,rms}`, `stats/newton_iterations`, `stats/step_time_s` | scalars per step | `step`, `fold_magnitude_mdeg` |
//! | `polar/{k_mem,k_bend,nu_mem,nu_bend,eta}` | polar profiles, x = r cos(alpha), y = r sin(alpha) | `step` (analysis) or `sweep_<param>` |
//! | `polar/K` | K = [\[A, B\], \[B^T, D\]] as Markdown | as above |
//! | `sweep/<param>/value`, `sweep/<param>/<profile>_{min,max}` | per sweep point | `sweep_<param>` |
//! | `sweep/<param>/error` | why a sweep point failed (text log, warning level) | `sweep_<param>` |
//!
//! 2D content is drawn with y negated, because rerun's 2D views put +y down. The strain colour
//! scale is logarithmic and fixed ([`scene::STRAIN_COLOR_MIN`]..[`scene::STRAIN_COLOR_MAX`]).

pub mod scene;

#[cfg(feature = "rerun")]
mod rerun_sink;
#[cfg(feature = "rerun")]
pub use rerun_sink::RunLogger;

#[cfg(not(feature = "rerun"))]
mod stub;
#[cfg(not(feature = "rerun"))]
pub use stub::RunLogger;

/// Whether this build logs to rerun (the `rerun` feature); without it every logger is a no-op.
pub const AVAILABLE: bool = cfg!(feature = "rerun");
/// What to do to get logging in a build without the feature (for messages and tooltips).
pub const BUILD_HINT: &str = "rebuild with `cargo build --release --features rerun`";

/// The application id of foldmat's recordings.
pub const APPLICATION_ID: &str = "foldmat";
/// Sequence timeline: the fold step (0 = flat).
pub const STEP_TIMELINE: &str = "step";
/// Sequence timeline: the folding magnitude in thousandths of a degree (rerun timelines are
/// integers or times, so the RMS crease angle in degrees is stored times 1000).
pub const FOLD_TIMELINE: &str = "fold_magnitude_mdeg";
/// Address `connect(None)` uses: a viewer on this machine, rerun's default port.
pub const DEFAULT_CONNECT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Entity paths.
pub mod paths {
    /// Crease strips of the pattern.
    pub const PATTERN_CREASES: &str = "pattern/creases";
    /// The lattice parallelogram.
    pub const PATTERN_LATTICE: &str = "pattern/lattice";
    /// The folded cell.
    pub const CELL_MESH: &str = "cell/mesh";
    /// The tiled 3x3 patch.
    pub const SHEET_MESH: &str = "sheet/mesh";
    /// Per-step scalars, by name under `stats/`.
    pub const STATS: [&str; 7] = [
        "stats/energy/membrane",
        "stats/energy/bending",
        "stats/energy/crease",
        "stats/strain/max",
        "stats/strain/rms",
        "stats/newton_iterations",
        "stats/step_time_s",
    ];
    /// The stiffness document.
    pub const POLAR_K: &str = "polar/K";
    /// Prefix of the polar profiles (`polar/k_mem`, ...).
    pub const POLAR: &str = "polar";
    /// Prefix of the sweep scalars (`sweep/<param>/...`).
    pub const SWEEP: &str = "sweep";
}

/// Why a logger could not be opened (or why logging stopped).
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// Built without the `rerun` feature.
    #[error("foldmat was built without the rerun feature")]
    NotBuilt,
    /// The rerun SDK failed.
    #[error("rerun: {0}")]
    Rerun(String),
}

/// The URL for `connect`: `None` or `""` is [`DEFAULT_CONNECT_URL`]; `host:port` becomes
/// `rerun+http://host:port/proxy`; a full `rerun+http(s)://...` URL is kept.
pub fn connect_url(addr: Option<&str>) -> String {
    match addr.map(str::trim) {
        None | Some("") => DEFAULT_CONNECT_URL.to_owned(),
        Some(a) if a.contains("://") => a.to_owned(),
        Some(a) => format!("rerun+http://{}/proxy", a.trim_end_matches('/')),
    }
}

/// A swept parameter's name as one entity path part and timeline suffix: ASCII letters,
/// digits, `_`, `-` and `.` are kept, anything else becomes `_`.
pub fn sanitize_name(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() { "param".to_owned() } else { s }
}

/// The timeline of a swept parameter (sequence: the sweep point's index, 0 for the first value
/// of `START:STOP:COUNT`, counting failed points too; the value itself is the scalar
/// `sweep/<param>/value`).
pub fn sweep_timeline(param: &str) -> String {
    format!("sweep_{}", sanitize_name(param))
}

/// The folding magnitude on [`FOLD_TIMELINE`].
pub fn fold_timeline_value(fold_magnitude_deg: f64) -> i64 {
    if fold_magnitude_deg.is_finite() {
        (fold_magnitude_deg * 1000.0).round() as i64
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connect_urls() {
        assert_eq!(connect_url(None), DEFAULT_CONNECT_URL);
        assert_eq!(connect_url(Some("")), DEFAULT_CONNECT_URL);
        assert_eq!(
            connect_url(Some("10.0.0.2:9000")),
            "rerun+http://10.0.0.2:9000/proxy"
        );
        assert_eq!(
            connect_url(Some("rerun+http://h:1/proxy")),
            "rerun+http://h:1/proxy"
        );
    }

    #[test]
    fn names_and_timelines() {
        assert_eq!(sanitize_name("magnitude deg/x"), "magnitude_deg_x");
        assert_eq!(sanitize_name(""), "param");
        assert_eq!(sweep_timeline("theta"), "sweep_theta");
        assert_eq!(fold_timeline_value(59.9996), 60000);
        assert_eq!(fold_timeline_value(f64::NAN), 0);
    }

    #[cfg(not(feature = "rerun"))]
    #[test]
    fn stub_constructors_say_why() {
        let e = RunLogger::to_file(std::path::Path::new("/tmp/x.rrd")).unwrap_err();
        assert_eq!(e.to_string(), "foldmat was built without the rerun feature");
        assert!(RunLogger::connect(None).is_err());
        let mut l = RunLogger::disabled();
        assert!(!l.is_enabled());
        let k = crate::stiffness::PlateStiffness { k: [[0.0; 6]; 6] };
        l.log_sweep_point("x", 1.0, &Default::default(), &k);
        l.log_sweep_failure("x", 2.0, "meshing: degenerate");
        l.log_analysis(0, &Default::default(), &k);
        assert_eq!(l.finish_status(), Ok(()));
        const { assert!(!AVAILABLE) };
        assert!(BUILD_HINT.contains("--features rerun"));
    }
}
