//! The one finite-difference checker every kernel is tested with (DESIGN §4 and "Do this" item 5).
//!
//! # What it checks
//!
//! For a kernel `eval(q, order) -> LocalEval<N>` at a state `q` (N flat coordinates \[m\]):
//!
//! 1. the gradient against differences of the energy,
//! 2. the Hessian against differences of the *analytic gradient* (column by column),
//! 3. the Hessian's symmetry,
//! 4. that the three [`Order`]s agree (the cheap energy-only path computes the same energy,
//!    the gradient of `Gradient` and `Hessian` agree, unrequested entries are zero),
//! 5. a guard against trivially passing: unless the caller says zero is expected, the analytic
//!    derivative must stand well clear of the finite-difference noise floor.
//!
//! # Differences and step
//!
//! Fourth-order central differences,
//! `f'(q) ~ (f(q - 2s) - 8 f(q - s) + 8 f(q + s) - f(q + 2s)) / (12 s)`,
//! with one step `s = relative_step * length_scale` for all coordinates. `length_scale` \[m\] is
//! the configuration's smallest relevant feature (e.g. the smallest triangle height, see
//! [`min_triangle_height`]), so the step scales with the geometry: the same relative accuracy at
//! 1e-6 m and at 1 m, and slivers are resolved. The truncation error is
//! `O((s/l)^4)` relative and the round-off error `O(eps/(s/l))` relative; the default
//! `relative_step = 1e-4` puts both near 1e-12 to 1e-16 for well-scaled kernels.
//!
//! # Tolerance
//!
//! An entry passes when `|analytic - fd| <= rtol * ref + noise_factor * noise` with
//! `ref = max(|analytic|_inf, |fd|_inf)` (the magnitude of the whole derivative, not of the
//! entry: entries that vanish by symmetry would otherwise make a relative test meaningless) and
//! `noise = 1.5 eps max|f(samples)| / s` the round-off level of the difference quotient
//! (1.5 = sum of |stencil weights| / 12). The default `rtol = 1e-6` leaves about four decades over
//! the ideal difference error for the error amplification of thin or nearly folded geometry,
//! while a wrong term in a derivative (errors of order 1e-3 to 1 relative) fails clearly.
//!
//! # Limits
//!
//! The checker cannot see a branch cut: near theta = +-pi a dihedral angle jumps by 2 pi when
//! `2 s |dtheta/dq|` exceeds the margin `pi - |theta|`. Callers keep
//! `2 s / length_scale < pi - |theta|` (with `length_scale` the smallest height, which bounds
//! `|dtheta/dq| <= 1/length_scale` per coordinate) — with the default step this holds for margins
//! above ~2e-4 rad.

use glam::DVec3;

use super::error::ShellError;
use super::{LocalEval, Order};

/// Settings of a finite-difference check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FdSettings {
    /// Characteristic (smallest relevant) length of the configuration \[m\].
    pub length_scale: f64,
    /// Difference step relative to `length_scale` \[-\].
    pub relative_step: f64,
    /// Tolerance relative to the magnitude of the derivative \[-\].
    pub rtol: f64,
    /// Multiple of the round-off noise floor allowed as absolute error \[-\].
    pub noise_factor: f64,
    /// The gradient is expected to be zero (skips the trivial-derivative guard for it).
    pub expect_zero_gradient: bool,
    /// The Hessian is expected to be zero (skips the trivial-derivative guard for it).
    pub expect_zero_hessian: bool,
}

impl FdSettings {
    /// Defaults (`relative_step = 1e-4`, `rtol = 1e-6`, `noise_factor = 100`, non-zero
    /// derivatives expected) for a configuration of characteristic length `length_scale` \[m\].
    pub fn new(length_scale: f64) -> Self {
        Self {
            length_scale,
            relative_step: 1e-4,
            rtol: 1e-6,
            noise_factor: 100.0,
            expect_zero_gradient: false,
            expect_zero_hessian: false,
        }
    }

    fn step(&self) -> f64 {
        self.relative_step * self.length_scale
    }
}

/// Result of comparing one analytic derivative with its differences.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FdReport {
    /// Largest `|analytic - fd|` over all entries (units of the derivative).
    pub max_abs_error: f64,
    /// `max_abs_error / reference_norm` \[-\].
    pub max_rel_error: f64,
    /// Entry with the largest error: `(i, 0)` for a gradient, `(row, column)` for a Hessian.
    pub worst: (usize, usize),
    /// `max(|analytic|_inf, |fd|_inf)`.
    pub reference_norm: f64,
    /// Largest analytic entry `|analytic|_inf`.
    pub analytic_norm: f64,
    /// Round-off noise floor of the difference quotient.
    pub noise_floor: f64,
    /// The tolerance applied to every entry.
    pub tolerance: f64,
}

/// Reports of a full kernel check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelFdReport {
    /// Gradient vs differences of the energy.
    pub gradient: FdReport,
    /// Hessian vs differences of the analytic gradient.
    pub hessian: FdReport,
    /// `max |H - H^T| / max |H|` \[-\].
    pub hessian_asymmetry: f64,
}

/// Why a finite-difference check failed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum FdError {
    /// The kernel failed at the state or at a perturbed state.
    #[error("kernel failed during the check: {0}")]
    Kernel(#[from] ShellError),
    /// Settings are not positive and finite.
    #[error("finite-difference settings must be positive and finite: {0:?}")]
    BadSettings(FdSettings),
    /// The analytic gradient disagrees with differences of the energy.
    #[error("gradient mismatch: {0:?}")]
    GradientMismatch(FdReport),
    /// The analytic Hessian disagrees with differences of the analytic gradient.
    #[error("hessian mismatch: {0:?}")]
    HessianMismatch(FdReport),
    /// The analytic gradient is indistinguishable from zero although it was not expected to be.
    #[error("trivial gradient (norm {0:?}): the check would pass vacuously")]
    TrivialGradient(FdReport),
    /// The analytic Hessian is indistinguishable from zero although it was not expected to be.
    #[error("trivial hessian (norm {0:?}): the check would pass vacuously")]
    TrivialHessian(FdReport),
    /// The analytic Hessian is not symmetric.
    #[error("hessian asymmetry {asymmetry:e} exceeds {tolerance:e}")]
    Asymmetric {
        /// `max |H - H^T| / max |H|`.
        asymmetry: f64,
        /// Allowed value (`rtol`).
        tolerance: f64,
    },
    /// Evaluations of different [`Order`]s disagree, or unrequested entries are not zero.
    #[error("evaluation orders disagree on the {what}")]
    OrderMismatch {
        /// "energy", "gradient" or "unrequested entries".
        what: &'static str,
    },
}

/// Smallest height of the triangle (a, b, c) \[m\]: `2 area / longest edge`. Use the minimum
/// over a stencil's triangles as [`FdSettings::length_scale`].
pub fn min_triangle_height(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let twice_area = (b - a).cross(c - a).length();
    let lmax = (b - a).length().max((c - b).length()).max((a - c).length());
    twice_area / lmax
}

fn validate(s: &FdSettings) -> Result<(), FdError> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if pos(s.length_scale) && pos(s.relative_step) && pos(s.rtol) && s.noise_factor >= 0.0 {
        Ok(())
    } else {
        Err(FdError::BadSettings(*s))
    }
}

/// Fourth-order central difference of `f` along coordinate `i`, with the noise floor.
fn difference<const N: usize, T: Copy, F>(
    q: &[f64; N],
    i: usize,
    s: f64,
    f: &F,
    combine: impl Fn(T, T, T, T) -> T,
) -> Result<(T, f64), FdError>
where
    F: Fn(&[f64; N]) -> Result<(T, f64), ShellError>,
{
    // Exact representable step at this coordinate.
    let h = (q[i] + s) - q[i];
    let at = |k: f64| -> Result<(T, f64), ShellError> {
        let mut p = *q;
        p[i] = q[i] + k * h;
        f(&p)
    };
    let (m2, a) = at(-2.0)?;
    let (m1, b) = at(-1.0)?;
    let (p1, c) = at(1.0)?;
    let (p2, d) = at(2.0)?;
    let scale = a.max(b).max(c).max(d);
    Ok((
        combine(m2, m1, p1, p2),
        1.5 * f64::EPSILON * scale / h.abs(),
    ))
}

fn compare(
    analytic: &[f64],
    fd: &[f64],
    noise: f64,
    settings: &FdSettings,
    width: usize,
) -> FdReport {
    let inf = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let analytic_norm = inf(analytic);
    let reference_norm = analytic_norm.max(inf(fd));
    let tolerance = settings.rtol * reference_norm + settings.noise_factor * noise;
    let mut max_abs_error: f64 = 0.0;
    let mut worst = (0, 0);
    for (k, (a, d)) in analytic.iter().zip(fd).enumerate() {
        let e = (a - d).abs();
        // NaN compares false: record it as infinitely wrong.
        let e = if e.is_nan() { f64::INFINITY } else { e };
        if e > max_abs_error {
            max_abs_error = e;
            worst = (k / width, k % width);
        }
    }
    FdReport {
        max_abs_error,
        max_rel_error: if reference_norm > 0.0 {
            max_abs_error / reference_norm
        } else {
            max_abs_error
        },
        worst,
        reference_norm,
        analytic_norm,
        noise_floor: noise,
        tolerance,
    }
}

fn passes(r: &FdReport) -> bool {
    r.max_abs_error <= r.tolerance
}

/// Whether the analytic derivative stands clear of the difference noise (guard against
/// vacuous passes): `|analytic|_inf > 10 * noise_factor * noise` and `> 0`.
fn nontrivial(r: &FdReport, s: &FdSettings) -> bool {
    r.analytic_norm > 0.0 && r.analytic_norm > 10.0 * s.noise_factor.max(1.0) * r.noise_floor
}

/// Checks an analytic gradient against fourth-order central differences of `energy` at `q`.
pub fn check_gradient<const N: usize>(
    q: &[f64; N],
    energy: impl Fn(&[f64; N]) -> Result<f64, ShellError>,
    analytic: &[f64; N],
    settings: &FdSettings,
) -> Result<FdReport, FdError> {
    validate(settings)?;
    let s = settings.step();
    let f = |p: &[f64; N]| energy(p).map(|e| (e, e.abs()));
    let mut fd = [0.0; N];
    let mut noise: f64 = 0.0;
    for (i, fdi) in fd.iter_mut().enumerate() {
        let h = (q[i] + s) - q[i];
        let (v, n) = difference(q, i, s, &f, |a, b, c, d| {
            (a - 8.0 * b + 8.0 * c - d) / (12.0 * h)
        })?;
        *fdi = v;
        noise = noise.max(n);
    }
    let report = compare(analytic, &fd, noise, settings, 1);
    if !passes(&report) {
        return Err(FdError::GradientMismatch(report));
    }
    if !settings.expect_zero_gradient && !nontrivial(&report, settings) {
        return Err(FdError::TrivialGradient(report));
    }
    Ok(report)
}

/// Checks an analytic Hessian against fourth-order central differences of the analytic
/// `gradient` at `q` (column `j` of the Hessian from differences along coordinate `j`).
pub fn check_hessian<const N: usize>(
    q: &[f64; N],
    gradient: impl Fn(&[f64; N]) -> Result<[f64; N], ShellError>,
    analytic: &[[f64; N]; N],
    settings: &FdSettings,
) -> Result<FdReport, FdError> {
    validate(settings)?;
    let s = settings.step();
    let f = |p: &[f64; N]| {
        gradient(p).map(|g| {
            let m = g.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            (g, m)
        })
    };
    // fd[r][c] = d g_r / d q_c.
    let mut fd = [[0.0; N]; N];
    let mut noise: f64 = 0.0;
    for c in 0..N {
        let h = (q[c] + s) - q[c];
        let (col, n) = difference(q, c, s, &f, |a, b, cc, d| {
            std::array::from_fn(|r| (a[r] - 8.0 * b[r] + 8.0 * cc[r] - d[r]) / (12.0 * h))
        })?;
        for r in 0..N {
            fd[r][c] = col[r];
        }
        noise = noise.max(n);
    }
    let report = compare(
        analytic.as_flattened(),
        fd.as_flattened(),
        noise,
        settings,
        N,
    );
    if !passes(&report) {
        return Err(FdError::HessianMismatch(report));
    }
    if !settings.expect_zero_hessian && !nontrivial(&report, settings) {
        return Err(FdError::TrivialHessian(report));
    }
    Ok(report)
}

/// Full check of a kernel at `q`: order consistency, gradient, Hessian and its symmetry
/// (see the module docs). `eval` is the kernel with its rest data and material bound, taking the
/// flat local coordinates.
pub fn check_kernel<const N: usize>(
    q: &[f64; N],
    eval: impl Fn(&[f64; N], Order) -> Result<LocalEval<N>, ShellError>,
    settings: &FdSettings,
) -> Result<KernelFdReport, FdError> {
    validate(settings)?;
    let e0 = eval(q, Order::Energy)?;
    let e1 = eval(q, Order::Gradient)?;
    let e2 = eval(q, Order::Hessian)?;
    let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale;
    let escale = e2.energy.abs();
    if !(close(e0.energy, e2.energy, escale) && close(e1.energy, e2.energy, escale)) {
        return Err(FdError::OrderMismatch { what: "energy" });
    }
    let gscale = e2.gradient.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if !e1
        .gradient
        .iter()
        .zip(&e2.gradient)
        .all(|(a, b)| close(*a, *b, gscale))
    {
        return Err(FdError::OrderMismatch { what: "gradient" });
    }
    if e0.gradient.iter().any(|&g| g != 0.0)
        || e0.hessian.iter().flatten().any(|&h| h != 0.0)
        || e1.hessian.iter().flatten().any(|&h| h != 0.0)
    {
        return Err(FdError::OrderMismatch {
            what: "unrequested entries",
        });
    }

    let gradient = check_gradient(
        q,
        |p| eval(p, Order::Energy).map(|e| e.energy),
        &e2.gradient,
        settings,
    )?;
    let hessian = check_hessian(
        q,
        |p| eval(p, Order::Gradient).map(|e| e.gradient),
        &e2.hessian,
        settings,
    )?;
    let hmax = hessian.analytic_norm;
    let mut asym: f64 = 0.0;
    for r in 0..N {
        for c in (r + 1)..N {
            asym = asym.max((e2.hessian[r][c] - e2.hessian[c][r]).abs());
        }
    }
    let hessian_asymmetry = if hmax > 0.0 { asym / hmax } else { asym };
    if hessian_asymmetry.is_nan() || hessian_asymmetry > settings.rtol {
        return Err(FdError::Asymmetric {
            asymmetry: hessian_asymmetry,
            tolerance: settings.rtol,
        });
    }
    Ok(KernelFdReport {
        gradient,
        hessian,
        hessian_asymmetry,
    })
}
