//! Mesh convergence of K: the same pattern folded and homogenized on a sequence of meshes
//! (edge length divided by a fixed ratio per level, each level folded on its own mesh to the same
//! magnitude), a reference by Richardson extrapolation from the finest three levels, and per
//! level the error of K against it beside the time it took.
//!
//! Error of K: per block, relative Frobenius norms, so that A \[N/m\] and D \[N m\] weigh the
//! same whatever their units:
//!
//! ```text
//! e_A = |A - A*|_F / |A*|_F,   e_D = |D - D*|_F / |D*|_F,
//! e_B = |B - B*|_F / sqrt(|A*|_F |D*|_F),   e_K = max(e_A, e_B, e_D)
//! ```
//!
//! (B is measured against the geometric mean of A and D, the scale of the coupling ratio
//! |B| / sqrt(|A||D|): B vanishes for centrosymmetric cells, where a relative error of B alone
//! would be noise over noise.)
//!
//! Richardson extrapolation with refinement ratio r and the three finest solutions K1 (coarse),
//! K2, K3 (fine): the observed order p = ln(|K1 - K2| / |K2 - K3|) / ln r from the block-scaled
//! norm above, and K* = K3 + (K3 - K2) / (r^p - 1) entrywise. When the differences do not shrink
//! (p not in [`ORDER_RANGE`]) the sequence is not in its asymptotic range: the reference is then
//! the finest solution and the study says so.

use std::time::Instant;

use serde::Serialize;

use super::{PipelineError, RunSettings, analyze_k, fold, homogenize, mesh};
use crate::PlateStiffness;
use crate::pattern::Pattern;

/// Orders outside this range are reported as "not asymptotic" (no extrapolation).
pub const ORDER_RANGE: (f64, f64) = (0.3, 6.0);

/// Settings of a convergence study.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudySettings {
    /// Number of meshes (at least 3 for the extrapolation).
    pub levels: usize,
    /// Edge length of the coarsest mesh \[m\] (`None`: the pattern's, after the run settings'
    /// override).
    pub coarsest_edge_length: Option<f64>,
    /// Ratio of successive edge lengths (sqrt 2: about twice the vertices per level).
    pub refinement: f64,
}

impl Default for StudySettings {
    fn default() -> Self {
        Self {
            levels: 4,
            coarsest_edge_length: None,
            refinement: std::f64::consts::SQRT_2,
        }
    }
}

/// Per-block relative errors of a K against a reference (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct BlockErrors {
    /// |A - A*|_F / |A*|_F.
    pub a: f64,
    /// |B - B*|_F / sqrt(|A*|_F |D*|_F).
    pub b: f64,
    /// |D - D*|_F / |D*|_F.
    pub d: f64,
    /// max(a, b, d).
    pub k: f64,
}

fn frobenius(m: [[f64; 3]; 3]) -> f64 {
    m.iter().flatten().map(|v| v * v).sum::<f64>().sqrt()
}

fn difference(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut d = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            d[i][j] = a[i][j] - b[i][j];
        }
    }
    d
}

impl BlockErrors {
    /// The errors of `k` against `reference`.
    pub fn between(k: &PlateStiffness, reference: &PlateStiffness) -> Self {
        Self::scaled_by(k, reference, reference)
    }

    /// The difference of `k` and `other` in the block norms of `scale`.
    pub fn scaled_by(k: &PlateStiffness, other: &PlateStiffness, scale: &PlateStiffness) -> Self {
        let reference = other;
        let (na, nd) = (frobenius(scale.a()), frobenius(scale.d()));
        let a = frobenius(difference(k.a(), reference.a())) / na;
        let d = frobenius(difference(k.d(), reference.d())) / nd;
        let b = frobenius(difference(k.b(), reference.b())) / (na * nd).sqrt();
        Self {
            a,
            b,
            d,
            k: a.max(b).max(d),
        }
    }

    /// Every error scaled by `f`.
    pub fn scaled(self, f: f64) -> Self {
        Self {
            a: self.a * f,
            b: self.b * f,
            d: self.d * f,
            k: self.k * f,
        }
    }
}

/// Wall and CPU seconds of a piece of work (CPU: all threads of the process, from
/// `getrusage`; 0 where unavailable).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Timing {
    /// Wall-clock seconds.
    pub wall_s: f64,
    /// CPU seconds, user + system, of the whole process during the work.
    pub cpu_s: f64,
}

/// CPU seconds used by this process so far (user + system, all threads).
pub fn process_cpu_seconds() -> f64 {
    // SAFETY: getrusage only writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return 0.0;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// Runs `f`, timing it.
pub fn timed<T>(f: impl FnOnce() -> T) -> (T, Timing) {
    let (w, c) = (Instant::now(), process_cpu_seconds());
    let r = f();
    (
        r,
        Timing {
            wall_s: w.elapsed().as_secs_f64(),
            cpu_s: process_cpu_seconds() - c,
        },
    )
}

/// Scalar readings of one K that a designer reads off the polar plots.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Readings {
    /// Largest / smallest directional membrane stiffness \[N/m\].
    pub k_mem_max: f64,
    pub k_mem_min: f64,
    /// Largest / smallest directional bending stiffness \[N m\].
    pub k_bend_max: f64,
    pub k_bend_min: f64,
    /// Membrane Poisson ratio extremes \[-\].
    pub nu_mem_min: f64,
    pub nu_mem_max: f64,
    /// Bending Poisson ratio extremes \[-\].
    pub nu_bend_min: f64,
    pub nu_bend_max: f64,
}

impl Readings {
    /// The readings of K (NaN where K cannot be analysed).
    pub fn of(k: &PlateStiffness, settings: &RunSettings) -> Self {
        match analyze_k(k, settings) {
            Ok(a) => {
                let s = a.summary;
                Self {
                    k_mem_max: s.membrane_stiffness_max.value,
                    k_mem_min: s.membrane_stiffness_min.value,
                    k_bend_max: s.bending_stiffness_max.value,
                    k_bend_min: s.bending_stiffness_min.value,
                    nu_mem_min: s.membrane_poisson_min.value,
                    nu_mem_max: s.membrane_poisson_max.value,
                    nu_bend_min: s.bending_poisson_min.value,
                    nu_bend_max: s.bending_poisson_max.value,
                }
            }
            Err(_) => Self {
                k_mem_max: f64::NAN,
                k_mem_min: f64::NAN,
                k_bend_max: f64::NAN,
                k_bend_min: f64::NAN,
                nu_mem_min: f64::NAN,
                nu_mem_max: f64::NAN,
                nu_bend_min: f64::NAN,
                nu_bend_max: f64::NAN,
            },
        }
    }

    /// Relative differences against a reference, per reading: stiffnesses relative to their
    /// reference value, Poisson ratios absolute (they cross zero).
    pub fn errors(&self, r: &Readings) -> Readings {
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        let abs = |a: f64, b: f64| (a - b).abs();
        Readings {
            k_mem_max: rel(self.k_mem_max, r.k_mem_max),
            k_mem_min: rel(self.k_mem_min, r.k_mem_min),
            k_bend_max: rel(self.k_bend_max, r.k_bend_max),
            k_bend_min: rel(self.k_bend_min, r.k_bend_min),
            nu_mem_min: abs(self.nu_mem_min, r.nu_mem_min),
            nu_mem_max: abs(self.nu_mem_max, r.nu_mem_max),
            nu_bend_min: abs(self.nu_bend_min, r.nu_bend_min),
            nu_bend_max: abs(self.nu_bend_max, r.nu_bend_max),
        }
    }
}

/// One mesh of a study.
#[derive(Clone, Debug, Serialize)]
pub struct Level {
    /// Target edge length \[m\].
    pub edge_length: f64,
    /// Mesh vertices.
    pub vertices: usize,
    /// What the error estimate measures the mesh's refinement by.
    pub resolution: super::estimate::Resolution,
    /// Unknowns of the fluctuation system homogenization solves.
    pub unknowns: usize,
    /// Folding magnitude reached \[deg\].
    pub fold_magnitude_deg: f64,
    /// Fold time (modes and every step).
    pub fold: Timing,
    /// Homogenization time (reset, relaxation, K).
    pub homogenize: Timing,
    /// K of the folded cell.
    pub stiffness: PlateStiffness,
    /// Its polar-plot readings.
    pub readings: Readings,
    /// Error of K against the study's reference.
    pub error: BlockErrors,
    /// What a run on this mesh would estimate as its error (from the level before it, as
    /// [`super::estimate`] does; `None` on the coarsest level): compare with `error.k`.
    pub estimated_error: Option<f64>,
    /// What a run refining to a tolerance estimates on this mesh from the two levels before it,
    /// with their observed order ([`super::estimate::estimate_from_three`]; `None` on the two
    /// coarsest levels).
    pub estimated_error_three: Option<f64>,
    /// Errors of the readings against the reference's.
    pub readings_error: Readings,
    /// Whether `stiffness` is the mirror twin's of the state this level folded to: the nearer
    /// twin to the finest level's K ([`crate::analysis::twin`]; always false for patterns
    /// without twins).
    pub mirror_twin: bool,
}

/// The reference K of a study.
#[derive(Clone, Debug, Serialize)]
pub struct Reference {
    /// Richardson-extrapolated K (or the finest K when not asymptotic).
    pub stiffness: PlateStiffness,
    /// Observed convergence order p from the three finest levels (NaN when undefined).
    pub observed_order: f64,
    /// Whether p fell in [`ORDER_RANGE`] and K was extrapolated.
    pub extrapolated: bool,
    /// Readings of the reference K.
    pub readings: Readings,
}

/// A finished study.
#[derive(Clone, Debug, Serialize)]
pub struct Study {
    /// Pattern name.
    pub pattern: String,
    /// The study's settings.
    pub study: StudySettings,
    /// Levels, coarsest first.
    pub levels: Vec<Level>,
    /// The reference.
    pub reference: Reference,
}

/// Observed convergence order from three solutions at ratio `r` (coarse to fine):
/// p = ln(|K1 - K2| / |K2 - K3|) / ln r, both differences measured in the finest level's
/// norms (so their ratio is that of the differences; the max over the blocks, as
/// [`BlockErrors`]). NaN or infinite when a difference vanishes; negative when the differences
/// grow (not asymptotic).
pub fn observed_order(
    k1: &PlateStiffness,
    k2: &PlateStiffness,
    k3: &PlateStiffness,
    r: f64,
) -> f64 {
    let d12 = BlockErrors::scaled_by(k1, k2, k3).k;
    let d23 = BlockErrors::scaled_by(k2, k3, k3).k;
    (d12 / d23).ln() / r.ln()
}

/// Observed order and extrapolated K from three solutions at ratio `r` (coarse to fine).
pub fn richardson(
    k1: &PlateStiffness,
    k2: &PlateStiffness,
    k3: &PlateStiffness,
    r: f64,
) -> (f64, Option<PlateStiffness>) {
    let p = observed_order(k1, k2, k3, r);
    if !(p.is_finite() && p >= ORDER_RANGE.0 && p <= ORDER_RANGE.1) {
        return (p, None);
    }
    let f = 1.0 / (r.powf(p) - 1.0);
    let mut k = k3.k;
    for i in 0..6 {
        for j in 0..6 {
            k[i][j] += (k3.k[i][j] - k2.k[i][j]) * f;
        }
    }
    (p, Some(PlateStiffness { k }))
}

/// Runs the study: level `i` meshes with edge length `h0 / refinement^i`, folds to the run
/// settings' magnitude and homogenizes; `progress(i)` is called as each level finishes.
pub fn study(
    pattern: &Pattern,
    settings: &RunSettings,
    study: &StudySettings,
    progress: &mut dyn FnMut(usize),
) -> Result<Study, PipelineError> {
    if study.levels < 3 || !(study.refinement > 1.0 && study.refinement.is_finite()) {
        return Err(PipelineError::Study {
            levels: study.levels,
            refinement: study.refinement,
        });
    }
    let h0 = study
        .coarsest_edge_length
        .or(settings.mesh.edge_length)
        .unwrap_or(pattern.mesh.target_edge_length);
    let mut levels = Vec::with_capacity(study.levels);
    for i in 0..study.levels {
        let mut s = settings.clone();
        let h = h0 / study.refinement.powi(i as i32);
        s.mesh = settings.mesh.at_edge_length(pattern, h);
        let meshed = mesh(pattern, &s)?;
        let m = meshed.pattern.material;
        let (folded, fold_t) = timed(|| fold(&meshed.mesh, &m, &s, &mut |_, _| true));
        let at_level = |e: PipelineError| PipelineError::StudyLevel {
            level: i,
            edge_length: h,
            vertices: meshed.quality.vertices,
            source: Box::new(e),
        };
        let folded = folded.map_err(at_level)?;
        let (h_result, hom_t) = timed(|| homogenize(&meshed.mesh, &m, folded.last_state(), &s));
        let h_result = h_result.map_err(at_level)?;
        levels.push(Level {
            edge_length: h,
            vertices: meshed.quality.vertices,
            resolution: super::estimate::Resolution::of(
                &meshed.quality,
                meshed.pattern.mesh.is_graded(),
            ),
            unknowns: h_result.fluctuation_unknowns,
            fold_magnitude_deg: folded.last_step().fold_magnitude_deg,
            fold: fold_t,
            homogenize: hom_t,
            stiffness: h_result.stiffness,
            // Read after the levels are put on one twin (below).
            readings: Readings::default(),
            error: BlockErrors::default(),
            estimated_error: None,
            estimated_error_three: None,
            readings_error: Readings::default(),
            mirror_twin: false,
        });
        progress(i);
    }
    let n = levels.len();
    // Compare the levels on one twin: the finest level's (the sign of B is a branch).
    let twins = crate::analysis::twin::MirrorTwins::of(pattern);
    let finest = levels[n - 1].stiffness;
    for l in &mut levels {
        let aligned = twins.align(&l.stiffness, &finest);
        l.stiffness = aligned.stiffness;
        l.mirror_twin = aligned.twin;
        l.readings = Readings::of(&l.stiffness, settings);
    }
    let (p, extrapolated) = richardson(
        &levels[n - 3].stiffness,
        &levels[n - 2].stiffness,
        &levels[n - 1].stiffness,
        study.refinement,
    );
    let reference_k = extrapolated.unwrap_or(levels[n - 1].stiffness);
    let reference = Reference {
        stiffness: reference_k,
        observed_order: p,
        extrapolated: extrapolated.is_some(),
        readings: Readings::of(&reference_k, settings),
    };
    for l in &mut levels {
        l.error = BlockErrors::between(&l.stiffness, &reference.stiffness);
        l.readings_error = l.readings.errors(&reference.readings);
    }
    for i in 1..n {
        let (c, f) = (&levels[i - 1], &levels[i]);
        let e = super::estimate::estimate_between(
            (&f.stiffness, f.resolution, f.edge_length),
            (&c.stiffness, c.resolution, c.edge_length, c.fold),
            settings.accuracy.assumed_order,
        );
        let e3 = (i >= 2).then(|| {
            super::estimate::estimate_from_three(
                (&f.stiffness, f.resolution, f.edge_length),
                (&c.stiffness, c.resolution, c.edge_length, c.fold),
                &levels[i - 2].stiffness,
                settings.accuracy.assumed_order,
            )
            .relative
            .k
        });
        levels[i].estimated_error = Some(e.relative.k);
        levels[i].estimated_error_three = e3;
    }
    Ok(Study {
        pattern: pattern.name.clone(),
        study: *study,
        levels,
        reference,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k_of(f: impl Fn(usize, usize) -> f64) -> PlateStiffness {
        let mut k = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                k[i][j] = f(i, j);
            }
        }
        PlateStiffness { k }
    }

    /// K(h) = K* + C h^p exactly: the extrapolation recovers p and K* to round-off.
    #[test]
    fn richardson_recovers_order_and_limit_of_a_power_law() {
        let exact = k_of(|i, j| {
            if i == j {
                if i < 3 { 1e5 } else { 1e-3 }
            } else {
                0.1 * (i + j) as f64 * if i < 3 && j < 3 { 1e4 } else { 1e-4 }
            }
        });
        let c = k_of(|i, j| if i < 3 && j < 3 { 3e4 } else { 2e-4 } * (1 + i * j) as f64);
        let r = std::f64::consts::SQRT_2;
        for p in [1.0, 2.0, 1.5] {
            let at = |h: f64| k_of(|i, j| exact.k[i][j] + c.k[i][j] * h.powf(p));
            let (q, k) = richardson(&at(1.0), &at(1.0 / r), &at(0.5), r);
            assert!((q - p).abs() < 1e-9, "order {q} vs {p}");
            let e = BlockErrors::between(&k.unwrap(), &exact);
            assert!(e.k < 1e-12, "{e:?}");
        }
    }

    #[test]
    fn differences_that_do_not_shrink_are_not_extrapolated() {
        let a = k_of(|i, j| if i == j { 1.0 } else { 0.0 });
        let b = k_of(|i, j| if i == j { 1.1 } else { 0.0 });
        let (p, k) = richardson(&a, &b, &a, 2f64.sqrt());
        assert!(k.is_none(), "order {p}");
    }

    #[test]
    fn block_errors_weigh_a_and_d_by_their_own_norms() {
        let reference = k_of(|i, j| {
            if i == j {
                if i < 3 { 1e5 } else { 1e-3 }
            } else {
                0.0
            }
        });
        // 1 % on every diagonal entry of D only.
        let k = k_of(|i, j| reference.k[i][j] * if i == j && i >= 3 { 1.01 } else { 1.0 });
        let e = BlockErrors::between(&k, &reference);
        assert!(
            (e.d - 0.01).abs() < 1e-12 && e.a == 0.0 && e.b == 0.0,
            "{e:?}"
        );
        assert_eq!(e.k, e.d);
    }

    #[test]
    fn cpu_time_advances_with_work() {
        let (s, t) = timed(|| {
            std::hint::black_box((0..2_000_000u64).map(|i| (i as f64).sqrt()).sum::<f64>())
        });
        assert!(s > 0.0);
        assert!(t.cpu_s > 0.0 && t.wall_s > 0.0, "{t:?}");
    }
}
