//! Newton's method with a backtracking (Armijo) line search over a sparse Hessian with a fixed
//! pattern, an optional rank-one term handled by Sherman-Morrison, and a diagonal shift when
//! the Hessian is not positive definite.

use serde::{Deserialize, Serialize};

use super::{Inertia, SolveError, SparseLdlt, SymmetricPattern};

/// A smooth objective over reduced unknowns.
pub trait Objective {
    /// The point type the objective is evaluated at.
    type State: Clone;
    /// Why the objective cannot be evaluated at a state (e.g. a degenerate element); kept,
    /// typed, as the source of [`NewtonError::Objective`].
    type Error: std::error::Error + Send + Sync + 'static;
    /// The fixed lower-triangle pattern of the Hessian.
    fn pattern(&self) -> &SymmetricPattern;
    /// Objective value.
    fn value(&mut self, state: &Self::State) -> Result<f64, Self::Error>;
    /// Value, gradient and Hessian (values in pattern order).
    fn derivatives(
        &mut self,
        state: &Self::State,
        grad: &mut [f64],
        hessian: &mut [f64],
    ) -> Result<f64, Self::Error>;
    /// An extra rank-one Hessian term `w u u^T` of the last [`Objective::derivatives`] call, if
    /// any (never added to the sparse matrix: it would couple every unknown it touches).
    fn rank_one(&self) -> Option<(&[f64], f64)> {
        None
    }
    /// Value and gradient alone, where the objective can give them for less than
    /// [`Objective::derivatives`]: Newton then checks a state it expects to be converged with
    /// them first and assembles the Hessian only if it is not. `None`: not offered (the
    /// default; an objective whose caller needs the Hessian at the minimum keeps it so).
    fn value_gradient(
        &mut self,
        _state: &Self::State,
        _grad: &mut [f64],
    ) -> Option<Result<f64, Self::Error>> {
        None
    }
    /// The state `state + step * dq`.
    fn advance(&self, state: &Self::State, dq: &[f64], step: f64) -> Self::State;
}

/// Settings of [`newton`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NewtonSettings {
    /// Converged when the largest gradient entry is at most this \[J/m or J/unit\].
    pub gradient_tolerance: f64,
    /// Most Newton iterations.
    pub max_iterations: usize,
    /// Most halvings of the step in one line search.
    pub max_line_search_steps: usize,
    /// Armijo sufficient-decrease constant.
    pub armijo: f64,
    /// Shift the Hessian by `mu * max|H_ii|` (see `max_shift_scale`; growing x10 from
    /// `initial_shift`) until it is positive definite; with `false` an indefinite Hessian is an
    /// error.
    pub allow_shift: bool,
    /// First relative shift tried when the Hessian is not positive definite.
    pub initial_shift: f64,
    /// Smallest relative shift always applied (regularizes mechanisms that a rank-one term
    /// stiffens; iterative refinement removes its effect on the step).
    pub min_shift: f64,
    /// Levenberg-Marquardt schedule of the smallest shift: it starts at `min_shift`, falls
    /// x10 after each iteration whose full step was accepted, down to this, and rises x10 (up
    /// to `min_shift`) after a backtracked one; `None`: always `min_shift`.
    #[serde(default)]
    pub min_shift_floor: Option<f64>,
    /// Iterative-refinement steps against the unshifted Hessian when a shift or a rank-one
    /// term is present.
    pub refinement_steps: usize,
    /// Modified Newton: keep using the call's last numeric factorization while the gradient
    /// contracts by `reuse_contraction` per iteration, refining each step against the current
    /// Hessian. (Reusing the previous call's factorization was measured on the folding steps:
    /// its direction needed backtracking and a refactorization at every step.)
    #[serde(default)]
    pub reuse_factorization: bool,
    /// Largest ratio of successive gradient norms (largest entries) under which a
    /// factorization is kept (with `reuse_factorization`; always refactors above it).
    #[serde(default = "default_reuse_contraction")]
    pub reuse_contraction: f64,
    /// Most refinement steps of a step computed with a reused factorization. With 0 such a
    /// step never reads the current Hessian, so an iteration that keeps the factorization
    /// evaluates the value and gradient alone ([`Objective::value_gradient`], where the
    /// objective offers it) and assembles the Hessian only when it refactors; the line search
    /// then evaluates its full step with the gradient, which the next iteration reads (for
    /// convergence, or its kept step).
    #[serde(default = "default_reuse_refinement_steps")]
    pub reuse_refinement_steps: usize,
    /// Refinement stops once the step's linear residual is at most this share of the gradient
    /// (largest entries); 0 always does every refinement step.
    #[serde(default)]
    pub refinement_tolerance: f64,
    /// Give up ([`NewtonError::StaysAbove`]) as soon as the quadratic model says the minimum
    /// stays above this value: `value + g . dq > abandon_above`, i.e. even twice the model's
    /// predicted decrease (`-g . dq / 2` for a Newton step) leaves the value above it. For a
    /// caller that only needs to know whether the minimum is below a threshold (the
    /// homogenization's stress-free test); `None`: never.
    #[serde(default)]
    pub abandon_above: Option<f64>,
    /// Upper bound on the scale that the relative shifts multiply: a shift `mu` adds
    /// `mu * min(max|H_ii|, max_shift_scale)` to the diagonal. For a caller that knows a
    /// physical curvature scale the largest diagonal entry overstates (it grows as the mesh is
    /// refined); `None`: `max|H_ii|`.
    #[serde(default)]
    pub max_shift_scale: Option<f64>,
}

fn default_reuse_contraction() -> f64 {
    0.25
}

fn default_reuse_refinement_steps() -> usize {
    2
}

impl Default for NewtonSettings {
    fn default() -> Self {
        Self {
            gradient_tolerance: 1e-10,
            max_iterations: 50,
            max_line_search_steps: 40,
            armijo: 1e-4,
            allow_shift: true,
            initial_shift: 1e-10,
            min_shift: 0.0,
            min_shift_floor: None,
            refinement_steps: 2,
            reuse_factorization: false,
            reuse_contraction: default_reuse_contraction(),
            reuse_refinement_steps: default_reuse_refinement_steps(),
            refinement_tolerance: 0.0,
            abandon_above: None,
            max_shift_scale: None,
        }
    }
}

/// Why Newton stopped without converging.
#[derive(Debug, thiserror::Error)]
pub enum NewtonError {
    /// The iteration limit was reached.
    #[error(
        "Newton did not converge in {iterations} iterations (largest gradient entry {gradient:.3e})"
    )]
    MaxIterations {
        /// Iterations done.
        iterations: usize,
        /// Largest gradient entry at the end.
        gradient: f64,
    },
    /// The linear solve failed.
    #[error("Newton iteration {iteration}: {source}")]
    Factorization {
        /// Iteration.
        iteration: usize,
        /// The linear-solver error.
        source: SolveError,
    },
    /// The Hessian stayed indefinite under every shift tried (or shifting was not allowed).
    #[error("Newton iteration {iteration}: the Hessian is not positive definite ({inertia:?})")]
    Indefinite {
        /// Iteration.
        iteration: usize,
        /// Inertia of the last factorization.
        inertia: Inertia,
    },
    /// No step length decreased the objective.
    #[error(
        "Newton iteration {iteration}: the line search found no decrease (directional derivative {slope:.3e})"
    )]
    LineSearch {
        /// Iteration.
        iteration: usize,
        /// g . dq of the failed direction.
        slope: f64,
    },
    /// The quadratic model's minimum stays above [`NewtonSettings::abandon_above`].
    #[error(
        "Newton iteration {iteration}: the minimum stays above the threshold (value {value:.3e}, model minimum {model_minimum:.3e})"
    )]
    StaysAbove {
        /// Iteration.
        iteration: usize,
        /// Objective value there.
        value: f64,
        /// The quadratic model's minimum `value + g . dq / 2`.
        model_minimum: f64,
    },
    /// The objective could not be evaluated (e.g. a degenerate element).
    #[error("Newton iteration {iteration}: {source}")]
    Objective {
        /// Iteration.
        iteration: usize,
        /// The objective's own error (downcast to its [`Objective::Error`] type).
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// What a converged Newton solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct NewtonReport {
    /// Newton iterations (factorizations with a successful step).
    pub iterations: usize,
    /// Numeric factorizations, shifted retries included.
    pub factorizations: usize,
    /// Final objective value.
    pub value: f64,
    /// Largest gradient entry at the end.
    pub gradient: f64,
    /// Seconds spent in numeric factorization and solves (`factorize_s + solve_s` and the
    /// vector work between them).
    pub linear_solve_s: f64,
    /// Seconds spent in numeric factorizations (shifted retries included).
    pub factorize_s: f64,
    /// Seconds spent in triangular solves (Sherman-Morrison, step, refinement).
    pub solve_s: f64,
    /// Seconds spent assembling derivatives (gradients alone included, a line search's full
    /// step evaluated with its gradient too).
    pub assembly_s: f64,
    /// States evaluated with the value and gradient alone ([`Objective::value_gradient`]):
    /// because the last contraction predicted convergence, because the next step keeps the
    /// factorization without refinement, or as a line search's full step there (its gradient
    /// is the next iteration's). Each one that converged or took that step saved a Hessian
    /// assembly; each that did neither cost a gradient.
    pub gradient_checks: usize,
    /// Iterations whose step was taken with a kept factorization and the gradient alone (see
    /// [`NewtonSettings::reuse_refinement_steps`]).
    pub gradient_steps: usize,
}

/// Per-iteration diagnostics on stderr when `FOLDMAT_NEWTON_DEBUG` is set.
fn debug_enabled() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("FOLDMAT_NEWTON_DEBUG").is_some())
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// [`Objective::value_gradient`] at `state` into `grad`, its time added to the report's
/// assembly and counted as a gradient check; `offers` turns false once the objective has no
/// gradient alone.
fn gradient_alone<O: Objective>(
    objective: &mut O,
    state: &O::State,
    grad: &mut [f64],
    report: &mut NewtonReport,
    offers: &mut bool,
) -> Option<Result<f64, O::Error>> {
    let t = std::time::Instant::now();
    let evaluated = objective.value_gradient(state, grad);
    report.assembly_s += t.elapsed().as_secs_f64();
    report.gradient_checks += usize::from(evaluated.is_some());
    *offers &= evaluated.is_some();
    evaluated
}

/// Minimizes `objective` from `state` with a reused symbolic factorization `ldlt` (built once
/// for `objective.pattern()`). Returns the minimizer and a report.
///
/// Each iteration assembles the gradient and Hessian. With
/// [`NewtonSettings::reuse_factorization`] it is a modified Newton method: the call's last
/// numeric factorization stays in use while the gradient drops by
/// [`NewtonSettings::reuse_contraction`] per iteration, and the step is refined against the
/// current Hessian (a preconditioned Richardson iteration, at most
/// [`NewtonSettings::reuse_refinement_steps`]; with none, such an iteration needs no Hessian and
/// evaluates the gradient alone where the objective offers it); a stalled contraction, a
/// backtracked line search or a failed direction refactors.
pub fn newton<O: Objective>(
    objective: &mut O,
    state: O::State,
    ldlt: &mut SparseLdlt,
    settings: &NewtonSettings,
) -> Result<(O::State, NewtonReport), NewtonError> {
    let mut report = NewtonReport::default();
    newton_counted(objective, state, ldlt, settings, &mut report).map(|s| (s, report))
}

/// [`newton`] that leaves its report in `report` whether it converges or fails, so that a
/// caller retrying a failed call (a halved fold step) can count the work the failure cost.
pub fn newton_counted<O: Objective>(
    objective: &mut O,
    state: O::State,
    ldlt: &mut SparseLdlt,
    settings: &NewtonSettings,
    report: &mut NewtonReport,
) -> Result<O::State, NewtonError> {
    *report = NewtonReport::default();
    let n = objective.pattern().dim();
    let mut grad = vec![0.0; n];
    let mut hess = vec![0.0; objective.pattern().nnz()];
    let mut shifted = vec![0.0; hess.len()];
    let diag_slots: Vec<usize> = (0..n)
        .map(|i| objective.pattern().slot(i, i).expect("diagonal in pattern"))
        .collect();
    let mut dq = vec![0.0; n];
    let mut hd = vec![0.0; n];
    let mut r = vec![0.0; n];
    let mut state = state;
    let mut shift = 0.0f64;
    // The smallest shift of the next fresh factorization (see `min_shift_floor`).
    let mut floor = settings.min_shift;
    let reuse = settings.reuse_factorization;
    // Whether this call has a factorization the next iteration may use (modified Newton),
    // whether it is of the unshifted Hessian, and whether the next iteration must refactor.
    let mut have_factor = false;
    let mut factor_exact = false;
    let mut refactor = true;
    let mut previous_gradient = f64::INFINITY;
    let mut iteration = 0;
    let mut value = 0.0;
    let mut assembled = false;
    // Whether the last iteration's contraction, repeated, brings the gradient under the
    // tolerance: the next state is then checked with the gradient alone first (the Hessian
    // at a converged state is never used), and assembled in full only when it is not.
    let mut expect_converged = false;
    // Whether this iteration's derivatives are the value and gradient alone: a reused
    // factorization's step that is not refined needs no Hessian (`reuse_refinement_steps`
    // 0).
    let mut gradient_only = false;
    // With unrefined kept steps, the line search evaluates its full step with the gradient
    // (the next iteration reads it first, for convergence or a kept step): `ahead` is that
    // value, the gradient in `grad`; `trial_grad` its buffer. `offers_gradient` turns false
    // once the objective says it has no gradient alone.
    let lean_reuse = reuse && settings.reuse_refinement_steps == 0;
    let mut offers_gradient = true;
    let mut ahead: Option<f64> = None;
    let mut trial_grad = if lean_reuse { vec![0.0; n] } else { Vec::new() };
    loop {
        // The next step may keep the factorization and take no refinement: its Hessian would
        // never be read.
        let hessian_free = lean_reuse && have_factor && !refactor;
        let known = ahead.take();
        if !assembled && (expect_converged || hessian_free || known.is_some()) {
            let checked = match known {
                Some(v) => Some(v),
                None => gradient_alone(objective, &state, &mut grad, report, &mut offers_gradient)
                    .transpose()
                    .map_err(|e| NewtonError::Objective {
                        iteration,
                        source: Box::new(e),
                    })?,
            };
            if let Some(v) = checked {
                let gradient = inf_norm(&grad);
                if gradient <= settings.gradient_tolerance {
                    report.value = v;
                    report.gradient = gradient;
                    return Ok(state);
                }
                if hessian_free
                    && iteration < settings.max_iterations
                    && gradient <= settings.reuse_contraction * previous_gradient
                {
                    value = v;
                    report.value = v;
                    report.gradient = gradient;
                    assembled = true;
                    gradient_only = true;
                }
            }
        }
        if !assembled {
            let t = std::time::Instant::now();
            value = objective
                .derivatives(&state, &mut grad, &mut hess)
                .map_err(|e| NewtonError::Objective {
                    iteration,
                    source: Box::new(e),
                })?;
            report.assembly_s += t.elapsed().as_secs_f64();
            report.value = value;
            report.gradient = inf_norm(&grad);
            if report.gradient <= settings.gradient_tolerance {
                return Ok(state);
            }
            if iteration == settings.max_iterations {
                break;
            }
            if report.gradient > settings.reuse_contraction * previous_gradient {
                refactor = true;
            }
            assembled = true;
        }
        let t = std::time::Instant::now();
        let fresh = !reuse || refactor || !have_factor;
        let mut tries = 0;
        if fresh {
            let scale = diag_slots
                .iter()
                .fold(0.0f64, |m, &k| m.max(hess[k].abs()))
                .min(settings.max_shift_scale.unwrap_or(f64::INFINITY))
                .max(f64::MIN_POSITIVE);
            // Factor H + shift * scale * I, raising the shift until it is positive definite;
            // the shift relaxes again after a success.
            shift = if shift > 0.0 { shift * 0.1 } else { 0.0 };
            if shift < settings.initial_shift {
                shift = 0.0;
            }
            shift = shift.max(floor);
            loop {
                shifted.copy_from_slice(&hess);
                if shift > 0.0 {
                    for &k in &diag_slots {
                        shifted[k] += shift * scale;
                    }
                }
                report.factorizations += 1;
                let tf = std::time::Instant::now();
                let outcome = ldlt.factorize(&shifted);
                report.factorize_s += tf.elapsed().as_secs_f64();
                let inertia = match outcome {
                    Ok(i) => i,
                    Err(SolveError::ZeroPivot(_)) => Inertia {
                        positive: 0,
                        negative: 0,
                        zero: n,
                    },
                    Err(source) => return Err(NewtonError::Factorization { iteration, source }),
                };
                if inertia.is_positive_definite() {
                    break;
                }
                tries += 1;
                if !settings.allow_shift || tries > 30 {
                    return Err(NewtonError::Indefinite { iteration, inertia });
                }
                // Below `min_shift` (the shift schedule's floor) the next try is `min_shift`.
                shift = if shift == 0.0 {
                    settings.initial_shift
                } else {
                    shift * 10.0
                }
                .max(settings.min_shift);
            }
            have_factor = true;
            factor_exact = shift == 0.0;
            refactor = false;
        }
        // dq = -(H + w u u^T)^-1 g by Sherman-Morrison on the sparse factorization of the
        // (possibly shifted, possibly older) H, then iterative refinement against the current,
        // unshifted H + w u u^T: H may be singular along mechanisms that only the rank-one
        // term stiffens, where the shifted solve alone loses digits. The preconditioner is
        // (H0 + w u u^T)^-1 with the current rank-one term and z = H0^-1 u.
        let rank_one = objective.rank_one().map(|(u, w)| (u.to_vec(), w));
        let mut solve_s = 0.0;
        for (d, g) in dq.iter_mut().zip(&grad) {
            *d = -g;
        }
        let sm = |v: &mut [f64], pre: &Option<(Vec<f64>, f64, Vec<f64>)>| {
            if let Some((u, w, z)) = pre {
                let coef = w * dot(u, v) / (1.0 + w * dot(u, z));
                for (d, zi) in v.iter_mut().zip(z) {
                    *d -= coef * zi;
                }
            }
        };
        let factorization_error = |source| NewtonError::Factorization { iteration, source };
        // The current rank-one term (u, w) and z = H0^-1 u with the factorization in use.
        let preconditioner = match &rank_one {
            Some((u, w)) => {
                // z = H0^-1 u and H0^-1 (-g) in one two-column solve.
                let mut block = Vec::with_capacity(2 * n);
                block.extend_from_slice(u);
                block.extend_from_slice(&dq);
                let ts = std::time::Instant::now();
                ldlt.solve_in_place(faer::MatMut::from_column_major_slice_mut(&mut block, n, 2))
                    .map_err(factorization_error)?;
                solve_s += ts.elapsed().as_secs_f64();
                dq.copy_from_slice(&block[n..]);
                block.truncate(n);
                let pre = Some((u.clone(), *w, block));
                sm(&mut dq, &pre);
                pre
            }
            None => {
                let ts = std::time::Instant::now();
                ldlt.solve_vec(&mut dq).map_err(factorization_error)?;
                solve_s += ts.elapsed().as_secs_f64();
                None
            }
        };
        let refine = !gradient_only && (!fresh || !factor_exact || rank_one.is_some());
        let steps = if fresh {
            settings.refinement_steps
        } else {
            settings.reuse_refinement_steps
        };
        let mut refinements = 0;
        if refine {
            let pattern = objective.pattern();
            let gnorm = inf_norm(&grad);
            for _ in 0..steps {
                pattern.mul_vec(&hess, &dq, &mut hd);
                if let Some((u, w)) = &rank_one {
                    let ud = w * dot(u, &dq);
                    for (h, ui) in hd.iter_mut().zip(u) {
                        *h += ud * ui;
                    }
                }
                for ((ri, g), h) in r.iter_mut().zip(&grad).zip(&hd) {
                    *ri = -g - h;
                }
                // Refine only as far as the step needs.
                if inf_norm(&r) <= settings.refinement_tolerance * gnorm {
                    break;
                }
                let ts = std::time::Instant::now();
                ldlt.solve_vec(&mut r).map_err(factorization_error)?;
                solve_s += ts.elapsed().as_secs_f64();
                sm(&mut r, &preconditioner);
                for (d, ri) in dq.iter_mut().zip(&r) {
                    *d += ri;
                }
                refinements += 1;
            }
        }
        report.solve_s += solve_s;
        report.linear_solve_s += t.elapsed().as_secs_f64();
        let slope = dot(&grad, &dq);
        if !(slope < 0.0) {
            if !fresh {
                refactor = true;
                // A fresh factorization needs this state's Hessian.
                if gradient_only {
                    (assembled, gradient_only) = (false, false);
                }
                continue;
            }
            return Err(NewtonError::LineSearch { iteration, slope });
        }
        if settings.abandon_above.is_some_and(|t| value + slope > t) {
            return Err(NewtonError::StaysAbove {
                iteration,
                value,
                model_minimum: value + 0.5 * slope,
            });
        }
        let mut step = 1.0;
        let mut accepted = None;
        // Whether the objective's last evaluation is a rejected trial's with its gradient
        // (its rank-one term then is that trial's: a refactorization here re-evaluates).
        let mut left_behind = false;
        // Near the minimum the predicted decrease drops below the round-off of the objective
        // and Armijo cannot tell; the Newton step is then taken as it is.
        if -slope <= 1e-13 * value.abs() {
            let trial = objective.advance(&state, &dq, 1.0);
            if objective.value(&trial).is_ok_and(|v| v.is_finite()) {
                accepted = Some(trial);
            }
        }
        for _ in 0..settings.max_line_search_steps {
            if accepted.is_some() {
                break;
            }
            let trial = objective.advance(&state, &dq, step);
            let evaluated = if lean_reuse && offers_gradient && step == 1.0 {
                gradient_alone(
                    objective,
                    &trial,
                    &mut trial_grad,
                    report,
                    &mut offers_gradient,
                )
            } else {
                None
            };
            let with_gradient = evaluated.is_some();
            if let Ok(v) = evaluated.unwrap_or_else(|| objective.value(&trial))
                && v.is_finite()
                && v <= value + settings.armijo * step * slope
            {
                accepted = Some(trial);
                if with_gradient {
                    std::mem::swap(&mut grad, &mut trial_grad);
                    ahead = Some(v);
                }
                break;
            }
            left_behind |= with_gradient;
            step *= 0.5;
            if !fresh {
                // A reused factorization's direction that needs backtracking: refactor.
                break;
            }
        }
        if debug_enabled() {
            eprintln!(
                "newton it {iteration}: value {value:.6e} |g| {:.3e} fresh {fresh} refinements {refinements} shift {shift:.1e} tries {tries} step {step:.3e} slope {slope:.3e}",
                report.gradient
            );
        }
        match accepted {
            Some(s) => {
                state = s;
                report.gradient_steps += usize::from(gradient_only);
            }
            None if !fresh => {
                refactor = true;
                if gradient_only || left_behind {
                    (assembled, gradient_only) = (false, false);
                }
                continue;
            }
            None => return Err(NewtonError::LineSearch { iteration, slope }),
        }
        if reuse && step < 1.0 {
            refactor = true;
        }
        if let Some(lowest) = settings.min_shift_floor {
            floor = if step < 1.0 {
                (floor * 10.0).min(settings.min_shift)
            } else {
                (floor * 0.1).max(lowest)
            };
        }
        // The gradient at the new state, had it contracted like the last one.
        let contraction = report.gradient / previous_gradient;
        expect_converged = step == 1.0
            && previous_gradient.is_finite()
            && contraction < 1.0
            && report.gradient * contraction <= settings.gradient_tolerance;
        previous_gradient = report.gradient;
        report.iterations += 1;
        iteration += 1;
        assembled = false;
        gradient_only = false;
    }
    Err(NewtonError::MaxIterations {
        iterations: report.iterations,
        gradient: report.gradient,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state the last contraction predicts converged is checked with its gradient alone: the
    /// same iterates and minimizer, one Hessian assembly fewer (the one at the minimum, which
    /// the plain loop assembles only to read its gradient).
    #[test]
    fn a_predicted_convergence_is_checked_without_the_hessian() {
        let b = vec![0.5, 2.0, 10.0, -3.0];
        let settings = NewtonSettings {
            gradient_tolerance: 1e-12,
            ..NewtonSettings::default()
        };
        let (x0, plain, hessians0, gradients0) = solve_quartic(&b, false, &settings);
        let (x1, checked, hessians1, gradients1) = solve_quartic(&b, true, &settings);
        assert!(plain.iterations >= 3, "{plain:?}");
        assert_eq!(x0, x1);
        assert_eq!(plain.iterations, checked.iterations);
        assert_eq!(
            (hessians0, gradients0, plain.gradient_checks),
            (plain.iterations + 1, 0, 0)
        );
        assert_eq!(hessians1, checked.iterations, "{checked:?}");
        assert_eq!((gradients1, checked.gradient_checks), (1, 1));
        assert!(checked.gradient <= 1e-12);
        assert_minimizes_quartic(&b, &x1);
    }

    /// Newton on the quartic with linear terms `b` from 0 (offering the gradient alone or
    /// not): the minimizer, the report, and the quartic's Hessian and gradient-alone counts.
    fn solve_quartic(
        b: &[f64],
        offers: bool,
        settings: &NewtonSettings,
    ) -> (Vec<f64>, NewtonReport, usize, usize) {
        let mut q = Quartic::new(b.to_vec(), offers);
        let mut ldlt = SparseLdlt::new(q.pattern().clone()).unwrap();
        let (x, report) = newton(&mut q, vec![0.0; b.len()], &mut ldlt, settings).unwrap();
        (x, report, q.hessians, q.gradients)
    }

    /// Every gradient entry of the quartic with linear terms `b` is at most 1e-12 at `x`.
    fn assert_minimizes_quartic(b: &[f64], x: &[f64]) {
        let mut g = vec![0.0; b.len()];
        Quartic::new(b.to_vec(), false).gradient(x, &mut g);
        assert!(g.iter().all(|g| g.abs() <= 1e-12), "{g:?}");
    }

    /// With a kept factorization's steps unrefined, those iterations read the gradient alone:
    /// the same iterates, factorizations and minimizer as the loop that assembles every
    /// Hessian, and every Hessian assembled is one that is factored. The quartic stiffens
    /// away from 0, so the third iteration's kept step overshoots, backtracks and refactors
    /// at the same state (its Hessian assembled then, the rejected trial's gradient dropped).
    #[test]
    fn an_unrefined_kept_factorization_steps_on_the_gradient_alone() {
        let b = vec![0.5, 2.0, 10.0, -3.0, 40.0];
        let settings = NewtonSettings {
            gradient_tolerance: 1e-12,
            reuse_factorization: true,
            reuse_refinement_steps: 0,
            ..NewtonSettings::default()
        };
        let (x0, plain, hessians0, _) = solve_quartic(&b, false, &settings);
        let (x1, lean, hessians1, gradients1) = solve_quartic(&b, true, &settings);
        assert_eq!(x0, x1);
        assert_eq!(
            (plain.iterations, plain.factorizations),
            (lean.iterations, lean.factorizations)
        );
        assert_eq!(plain.gradient_steps, 0);
        assert!(lean.gradient_steps >= 2, "{lean:?}");
        assert_eq!(hessians1, lean.factorizations, "{lean:?}");
        assert_eq!(hessians0, plain.iterations + 1);
        assert_eq!(lean.gradient_steps + lean.factorizations, lean.iterations);
        // Each gradient alone is a line search's full step, which the next iteration reads:
        // one per iteration and the overshooting one (no state's gradient evaluated twice).
        assert_eq!(gradients1, lean.iterations + 1, "{lean:?}");
        assert_minimizes_quartic(&b, &x1);
    }

    // f(x) = 1 + sum_i a_i (x_i - 1)^2 / 2 (minimum 1 at x = 1).
    use crate::solve::bowl::{Bowl, Quartic};

    /// From f = 1.5 (model minimum 1, so value + g . dq = 0.5): a threshold of 0.4 gives up at
    /// once with the model's minimum; 0.6 (below twice the decrease) goes on to converge.
    #[test]
    fn newton_gives_up_only_when_the_model_minimum_stays_above_the_threshold() {
        let mut bowl = Bowl::new(vec![1.0, 2.0, 4.0], 1.0);
        // sum a_i d_i^2 / 2 = 0.5 with d = x - 1.
        let d = (1.0f64 / 7.0).sqrt();
        let x0 = vec![1.0 + d; 3];
        assert!((bowl.value(&x0).unwrap() - 1.5).abs() < 1e-12);
        let mut ldlt = SparseLdlt::new(bowl.pattern.clone()).unwrap();
        let settings = |t| NewtonSettings {
            abandon_above: Some(t),
            ..NewtonSettings::default()
        };
        match newton(&mut bowl, x0.clone(), &mut ldlt, &settings(0.4)) {
            Err(NewtonError::StaysAbove {
                iteration,
                value,
                model_minimum,
            }) => {
                assert_eq!(iteration, 0);
                assert!((value - 1.5).abs() < 1e-12, "{value}");
                assert!((model_minimum - 1.0).abs() < 1e-12, "{model_minimum}");
            }
            other => panic!("expected StaysAbove, got {other:?}"),
        }
        let (x, report) = newton(&mut bowl, x0, &mut ldlt, &settings(0.6)).unwrap();
        assert!((report.value - 1.0).abs() < 1e-12, "{report:?}");
        assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-9), "{x:?}");
    }

    /// The shift damps each direction by shift / (curvature + shift) per iteration (no
    /// refinement here): 1e-6 of the largest diagonal 1e4 is 1 % of the soft curvature 1, and
    /// the soft unknown contracts by 1e-2 per iteration; with the scale limited to 1 the shift
    /// is 1e-6 of it and Newton is done in two.
    #[test]
    fn a_limited_shift_scale_damps_the_soft_direction_less() {
        let run = |max_shift_scale| {
            let mut bowl = Bowl::new(vec![1.0, 1e4], 0.0);
            let mut ldlt = SparseLdlt::new(bowl.pattern.clone()).unwrap();
            let settings = NewtonSettings {
                gradient_tolerance: 1e-11,
                min_shift: 1e-6,
                refinement_steps: 0,
                max_shift_scale,
                ..NewtonSettings::default()
            };
            newton(&mut bowl, vec![3.0, 3.0], &mut ldlt, &settings).unwrap()
        };
        let (x_full, full) = run(None);
        let (x_limited, limited) = run(Some(1.0));
        // From |g| = 2 the soft unknown needs 6 contractions by 1e-2 to reach 1e-11.
        assert!(full.iterations >= 6, "{full:?}");
        assert!(limited.iterations <= 2, "{limited:?}");
        for x in [x_full, x_limited] {
            assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-11), "{x:?}");
        }
    }
}
