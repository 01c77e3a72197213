//! The few smallest eigenpairs of a sparse generalized symmetric eigenproblem by shift-invert
//! Lanczos on a sparse LDL^T factorization (DESIGN.md §5.1: crease modes).
//!
//! # The problem
//!
//! Find the `k` smallest eigenvalues `lambda` and their eigenvectors `v` of
//!
//! ```text
//!     H v = lambda M v,
//! ```
//!
//! with `H` sparse and symmetric (a stiffness matrix: positive semi-definite with a few
//! near-zero modes, or slightly indefinite away from equilibrium) and `M` diagonal non-negative
//! (a lumped mass).
//!
//! # Massless unknowns
//!
//! Some unknowns may carry no mass (the mid-edge normal tilts of the shell, DESIGN §4.2): the
//! massless-DOF case of structural dynamics. Their eigenvalues are infinite and drop out of
//! shift-invert (`C` below maps them to zero, `mu = 0`); the finite pairs are unchanged, and
//! the massless part of each eigenvector is the static response of the rest, recovered as
//! `v = A^-1 M v / mu = A^-1 M^{1/2} y / mu` (one more solve per accepted pair). The Sturm
//! count stays valid as long as `H` restricted to the massless unknowns is positive definite
//! (by the inertia of the Schur complement). With `M` positive definite the pencil is symmetric-definite: all `lambda` are
//! real and the eigenvectors can be chosen `M`-orthonormal, `V^T M V = I`.
//!
//! # Shift-invert
//!
//! The smallest `lambda` are badly separated relative to `||H||` (Lanczos on `H` itself would
//! need thousands of steps), so the spectrum is transformed. For a shift `sigma` let
//! `A = H - sigma M`. Then `H v = lambda M v` is equivalent to
//!
//! ```text
//!     A^-1 M v = mu v,    mu = 1 / (lambda - sigma),
//! ```
//!
//! and the eigenvalues nearest `sigma` become the largest in magnitude. `sigma` is placed just
//! *below* the spectrum (default `sigma = -1e-6 * sum |H_ii| / sum M_ii`): then `A` is positive
//! definite for positive semi-definite `H` (its smallest eigenvalue is `-sigma * min M_ii > 0`
//! even on an exact null space), every `mu` is positive, and the largest `mu` are exactly the
//! smallest `lambda`. The sparse LDL^T factorization of `A` reports its inertia; if `A` is not
//! positive definite (a zero pivot, or negative pivots: `H` has eigenvalues below `sigma`),
//! `sigma` is moved down by growing steps and `A` is refactored (see [`EigenSettings::shift`]).
//!
//! # Why the operator is symmetric
//!
//! `A^-1 M` is not symmetric, but it is similar to
//!
//! ```text
//!     C = M^{1/2} A^-1 M^{1/2} = M^{1/2} (A^-1 M) M^{-1/2},
//! ```
//!
//! which is symmetric because `A` is and `M^{1/2}` is diagonal, and positive definite when `A`
//! is. `C y = mu y` holds exactly for `y = M^{1/2} v`, so ordinary Lanczos with the Euclidean
//! inner product applies to `C`; Euclidean-orthonormal `y` give `M`-orthonormal `v = M^{-1/2} y`.
//! One application of `C` is a diagonal scaling, one sparse triangular solve pair with the
//! factor computed once, and another scaling.
//!
//! # Lanczos
//!
//! Thick-restart Lanczos with full (twice-repeated classical Gram-Schmidt) reorthogonalization,
//! and locking: a Ritz pair `(theta, y)` is accepted when its Lanczos residual estimate
//! `|beta_m s_m| <= tol * theta` *and* its residual in the original problem passes (below).
//! Accepted vectors are locked: later Krylov vectors are kept orthogonal to them, so the search
//! continues in their complement. On restart the best Ritz vectors are kept and the basis is
//! re-expanded; the projected matrix then has an arrowhead, and is handled as a small dense
//! symmetric matrix.
//!
//! # Checks
//!
//! * Residual of every returned pair, as the normwise backward error
//!   `eta = ||H v - lambda M v|| / ((||H||_inf + |lambda| ||M||_inf) ||v||)` with `lambda` the
//!   Rayleigh quotient `v^T H v`. (The ratio `||r|| / (||H v|| + |lambda| ||M v||)` is 0/0 for
//!   an exact null mode, which this problem has; the backward error is the standard measure and
//!   is `O(machine epsilon)` for a correct null mode.)
//! * An eigenvalue error bound `|lambda - lambda_exact| <= ||M^{-1/2} r||_2` (the residual bound
//!   of the equivalent standard problem `M^{-1/2} H M^{-1/2} u = lambda u`, `u = M^{1/2} v`).
//! * Single-vector Lanczos finds only one vector of a multiple eigenvalue in exact arithmetic
//!   (the others enter by rounding, if at all). So the result is verified by a Sturm count:
//!   `H - tau M` is factored at a `tau` in a gap just above the `k` found values, and by
//!   Sylvester's law of inertia its number of negative pivots is the number of eigenvalues below
//!   `tau`. If that exceeds the number found, Lanczos is restarted from a fresh random vector
//!   orthogonal to the locked ones (which contains the missing directions) until the counts
//!   agree. This is the structural engineers' "Sturm sequence check".
//!
//! Failure is a typed [`EigenError`], never a silently wrong answer.

use faer::{Mat, Side};

use super::{Inertia, SolveError, SparseLdlt, SymmetricPattern};

/// Settings of [`smallest_eigenpairs`].
#[derive(Clone, Debug, PartialEq)]
pub struct EigenSettings {
    /// How many of the smallest eigenpairs, `k` (1 ..= dimension).
    pub count: usize,
    /// The first shift `sigma` tried; `None` for `-1e-6 * sum |H_ii| / sum M_ii` (over the
    /// unknowns with mass). If `H - sigma M` is not positive definite, shifts
    /// `sigma_a = sigma_0 - d (10^a - 1)`, `a = 1, 2, ..`, with
    /// `d = max(|sigma_0|, 1e-6 * sum |H_ii| / sum M_ii)` are tried in turn.
    pub shift: Option<f64>,
    /// How many more shifts to try after the first one fails.
    pub shift_retries: usize,
    /// Accepted backward error of each pair (see the module docs); default 1e-8.
    pub tolerance: f64,
    /// Lanczos basis size before a restart; `None` for `max(2 (k + 1) + 8, 20)` (capped by the
    /// dimension).
    pub subspace: Option<usize>,
    /// Most applications of the shift-inverted operator (one sparse solve each) before
    /// [`EigenError::NotConverged`], for `count` pairs (raised by 10 per pair when the Sturm
    /// check finds a cluster that widens the count).
    pub max_operator_applications: usize,
    /// Verify by a Sturm (inertia) count that no eigenvalue below the returned ones was missed
    /// (one extra numeric factorization, more if one was missed). On by default.
    pub sturm_check: bool,
    /// Seed of the start vector (the result does not depend on it beyond the tolerance).
    pub seed: u64,
}

impl Default for EigenSettings {
    fn default() -> Self {
        Self {
            count: 6,
            shift: None,
            shift_retries: 6,
            tolerance: 1e-8,
            subspace: None,
            max_operator_applications: 1000,
            sturm_check: true,
            seed: 0x5eed_f01d,
        }
    }
}

impl EigenSettings {
    /// Default settings for the `count` smallest pairs.
    pub fn with_count(count: usize) -> Self {
        Self {
            count,
            ..Self::default()
        }
    }
}

/// Operator applications allowed per pair that the Sturm check adds to the target. A thick
/// restart locks a cluster's pairs a basis at a time; Origami Simulator's `polygami.svg`
/// (298 pairs added) converged within it.
const APPLICATIONS_PER_WIDENED_PAIR: usize = 10;

/// The Sturm count that verified a result: `below` eigenvalues lie below `point`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SturmCheck {
    /// Where `H - point M` was factored (between two found eigenvalues).
    pub point: f64,
    /// Negative pivots of `H - point M` = eigenvalues below `point` = eigenvalues found below it.
    pub below: usize,
}

/// The smallest eigenpairs of `H v = lambda M v`.
#[derive(Clone, Debug)]
pub struct EigenPairs {
    /// Eigenvalues, ascending.
    pub values: Vec<f64>,
    /// Eigenvectors, `M`-orthonormal (`v_i^T M v_j = delta_ij`), one per value.
    pub vectors: Vec<Vec<f64>>,
    /// Backward error of each pair (see the module docs), each at most the tolerance.
    pub residuals: Vec<f64>,
    /// Bound on each eigenvalue's absolute error, `||M^{-1/2} (H v - lambda M v)||`.
    pub error_bounds: Vec<f64>,
    /// The shift `sigma` of the factorization used.
    pub shift: f64,
    /// Shifts tried before that one succeeded (0: the first one did).
    pub shift_retries: usize,
    /// Applications of the shift-inverted operator (sparse solves).
    pub operator_applications: usize,
    /// Numeric factorizations (shift attempts and Sturm counts).
    pub factorizations: usize,
    /// Lanczos restarts.
    pub restarts: usize,
    /// The Sturm count that verified the result; `None` if the check was off or every
    /// eigenpair was computed.
    pub sturm: Option<SturmCheck>,
}

/// Failures of [`smallest_eigenpairs`].
#[derive(Debug, thiserror::Error)]
pub enum EigenError {
    /// Inconsistent dimensions, non-finite values, a pattern without a diagonal entry, or bad
    /// settings.
    #[error("bad input: {0}")]
    BadInput(String),
    /// A lumped mass entry that is negative or not finite.
    #[error("mass entry {index} is {value}: the lumped mass must be non-negative and finite")]
    BadMass {
        /// Index of the entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// `H - sigma M` was not positive definite (or did not factor) for any shift tried.
    #[error("H - sigma M is not positive definite for any shift tried {shifts:?}: {last}")]
    Factorization {
        /// The shifts tried, in order.
        shifts: Vec<f64>,
        /// What the last attempt reported.
        last: String,
    },
    /// The iteration limit was reached before `requested` pairs met the tolerance.
    #[error(
        "{converged} of {requested} eigenpairs converged in {operator_applications} operator \
         applications (best pending backward error {pending_residual:e})"
    )]
    NotConverged {
        /// Pairs asked for (including any needed for the Sturm check).
        requested: usize,
        /// Pairs that met the tolerance.
        converged: usize,
        /// Operator applications spent.
        operator_applications: usize,
        /// Smallest backward error among the pairs not yet accepted (infinite if none was tried).
        pending_residual: f64,
    },
    /// The Sturm count could not be made or contradicts the computed eigenvalues.
    #[error("Sturm check failed: {0}")]
    Verification(String),
}

/// The `settings.count` smallest eigenpairs of `H v = lambda M v`, with `H` given by its lower
/// triangle `h_values` on `pattern` (which must hold every diagonal entry) and `M = diag(mass)`.
/// See the module docs for the method and the checks.
pub fn smallest_eigenpairs(
    pattern: &SymmetricPattern,
    h_values: &[f64],
    mass: &[f64],
    settings: &EigenSettings,
) -> Result<EigenPairs, EigenError> {
    let mut ldlt = SparseLdlt::new(pattern.clone())
        .map_err(|e| EigenError::BadInput(format!("symbolic analysis failed: {e}")))?;
    smallest_eigenpairs_with(&mut ldlt, h_values, mass, settings, &mut [])
}

/// As [`smallest_eigenpairs`], on the pattern and symbolic factorization of `ldlt` (reused:
/// no symbolic analysis here). Each vector of `extra_rhs` is replaced by its solution
/// `(H - sigma M)^-1 b` with the returned shift `sigma` (solved with the factorization the
/// eigenpairs came from, before any Sturm-check factorization). `ldlt` is left holding the last
/// numeric factorization made (of `H - sigma M`, or of a Sturm-check shift).
pub fn smallest_eigenpairs_with(
    ldlt: &mut SparseLdlt,
    h_values: &[f64],
    mass: &[f64],
    settings: &EigenSettings,
    extra_rhs: &mut [Vec<f64>],
) -> Result<EigenPairs, EigenError> {
    let pattern = &ldlt.pattern().clone();
    let n = pattern.dim();
    let k = settings.count;
    if h_values.len() != pattern.nnz() {
        return Err(EigenError::BadInput(format!(
            "{} values for a pattern with {} entries",
            h_values.len(),
            pattern.nnz()
        )));
    }
    if mass.len() != n {
        return Err(EigenError::BadInput(format!(
            "{} mass entries for dimension {n}",
            mass.len()
        )));
    }
    if k == 0 || k > n {
        return Err(EigenError::BadInput(format!("count {k} outside 1..={n}")));
    }
    if !(settings.tolerance > 0.0 && settings.tolerance.is_finite()) {
        return Err(EigenError::BadInput(format!(
            "tolerance {} is not positive",
            settings.tolerance
        )));
    }
    if let Some((index, &value)) = mass
        .iter()
        .enumerate()
        .find(|(_, m)| !(m.is_finite() && **m >= 0.0))
    {
        return Err(EigenError::BadMass { index, value });
    }
    let massive = mass.iter().filter(|m| **m > 0.0).count();
    if k > massive {
        return Err(EigenError::BadInput(format!(
            "count {k} above the {massive} unknowns with mass"
        )));
    }
    if let Some(i) = h_values.iter().position(|v| !v.is_finite()) {
        return Err(EigenError::BadInput(format!("H value {i} is not finite")));
    }
    let mut diag_slots = Vec::with_capacity(n);
    for i in 0..n {
        match pattern.slot(i, i) {
            Some(s) => diag_slots.push(s),
            None => {
                return Err(EigenError::BadInput(format!(
                    "the pattern has no diagonal entry ({i}, {i})"
                )));
            }
        }
    }
    let abs_values: Vec<f64> = h_values.iter().map(|v| v.abs()).collect();
    let mut row_sums = vec![0.0; n];
    pattern.mul_vec(&abs_values, &vec![1.0; n], &mut row_sums);
    let h_norm = row_sums.iter().fold(0.0f64, |m, v| m.max(*v));
    let mut op = ShiftInvert {
        pattern,
        h_values,
        mass,
        sqrt_mass: mass.iter().map(|m| m.sqrt()).collect(),
        diag_slots,
        h_norm,
        mass_max: mass.iter().fold(0.0f64, |m, v| m.max(*v)),
        ratio_scale: 1.0,
        massless: massive < n,
        ldlt,
        shifted: h_values.to_vec(),
        applications: 0,
        factorizations: 0,
        h_v: vec![0.0; n],
        extra: extra_rhs.iter_mut().map(std::mem::take).collect(),
        extra_solved: false,
    };
    if let Some(b) = op.extra.iter().find(|b| b.len() != n) {
        return Err(EigenError::BadInput(format!(
            "extra right-hand side of length {} for dimension {n}",
            b.len()
        )));
    }

    // The mass-weighted mean of |H_ii| / M_ii, sum |H_ii| / sum M_ii: on a graded mesh the
    // plain mean is ruled by the few tiny-mass unknowns at the finest triangles (H_ii / M_ii
    // ~ 1 / size^2 there), and a shift that far below the spectrum maps all the wanted
    // eigenvalues onto one cluster of the shift-inverted operator (Lanczos then stalls).
    let ratio_scale = {
        let (h_sum, m_sum) = (0..n)
            .filter(|&i| mass[i] > 0.0)
            .fold((0.0, 0.0), |(h, m), i| {
                (h + h_values[op.diag_slots[i]].abs(), m + mass[i])
            });
        let s = h_sum / m_sum;
        if s > 0.0 && s.is_finite() { s } else { 1.0 }
    };
    op.ratio_scale = ratio_scale;
    let sigma0 = settings.shift.unwrap_or(-1e-6 * ratio_scale);
    if !sigma0.is_finite() {
        return Err(EigenError::BadInput(format!(
            "shift {sigma0} is not finite"
        )));
    }
    let step = sigma0.abs().max(1e-6 * ratio_scale);
    let mut shifts = Vec::new();
    let mut sigma = None;
    for a in 0..=settings.shift_retries {
        let s = sigma0 - step * (10f64.powi(a as i32) - 1.0);
        shifts.push(s);
        match op.factor_at(s) {
            Ok(inertia) if inertia.is_positive_definite() => {
                sigma = Some((s, a));
                break;
            }
            Ok(inertia) => {
                if a == settings.shift_retries {
                    return Err(EigenError::Factorization {
                        shifts,
                        last: format!("inertia {inertia:?}"),
                    });
                }
            }
            Err(e) => {
                if a == settings.shift_retries {
                    return Err(EigenError::Factorization {
                        shifts,
                        last: e.to_string(),
                    });
                }
            }
        }
    }
    let (sigma, shift_retries) = sigma.expect("a shift succeeded or we returned");

    let mut lanczos = Lanczos::new(n, settings, sigma);
    lanczos.massive = mass.iter().map(|m| *m > 0.0).collect();
    let found = lanczos.run(&mut op);
    for (slot, b) in extra_rhs.iter_mut().zip(std::mem::take(&mut op.extra)) {
        *slot = b;
    }
    let (first, sturm) = found?;
    let mut pairs = EigenPairs {
        values: Vec::with_capacity(k),
        vectors: Vec::with_capacity(k),
        residuals: Vec::with_capacity(k),
        error_bounds: Vec::with_capacity(k),
        shift: sigma,
        shift_retries,
        operator_applications: op.applications,
        factorizations: op.factorizations,
        restarts: lanczos.restarts,
        sturm,
    };
    for p in first.into_iter().take(k) {
        pairs.values.push(p.lambda);
        pairs.vectors.push(p.v);
        pairs.residuals.push(p.residual);
        pairs.error_bounds.push(p.bound);
    }
    Ok(pairs)
}

/// `H`, `M` and the factorization of `H - s M`, with the operator `C` of the module docs.
struct ShiftInvert<'a> {
    pattern: &'a SymmetricPattern,
    h_values: &'a [f64],
    mass: &'a [f64],
    sqrt_mass: Vec<f64>,
    diag_slots: Vec<usize>,
    h_norm: f64,
    mass_max: f64,
    /// Scale of the spectrum, `sum |H_ii| / sum M_ii` over the unknowns with mass.
    ratio_scale: f64,
    /// Some unknowns carry no mass.
    massless: bool,
    ldlt: &'a mut SparseLdlt,
    shifted: Vec<f64>,
    applications: usize,
    factorizations: usize,
    h_v: Vec<f64>,
    /// Extra right-hand sides, solved in place at the final shift (see
    /// [`smallest_eigenpairs_with`]).
    extra: Vec<Vec<f64>>,
    extra_solved: bool,
}

impl ShiftInvert<'_> {
    /// Solves the extra right-hand sides with the current factorization (of `H - sigma M`),
    /// once.
    fn solve_extra(&mut self) {
        if self.extra_solved {
            return;
        }
        for b in &mut self.extra {
            self.ldlt
                .solve_vec(b)
                .expect("the factorization succeeded before any solve");
        }
        self.extra_solved = true;
    }

    /// Factors `H - s M`.
    fn factor_at(&mut self, s: f64) -> Result<Inertia, SolveError> {
        self.shifted.copy_from_slice(self.h_values);
        for (i, &slot) in self.diag_slots.iter().enumerate() {
            self.shifted[slot] -= s * self.mass[i];
        }
        self.factorizations += 1;
        self.ldlt.factorize(&self.shifted)
    }

    /// `out = C y = M^{1/2} (H - sigma M)^-1 M^{1/2} y` (the factor must be that of sigma).
    fn apply(&mut self, y: &[f64], out: &mut [f64]) {
        for ((o, yi), s) in out.iter_mut().zip(y).zip(&self.sqrt_mass) {
            *o = yi * s;
        }
        self.ldlt
            .solve_vec(out)
            .expect("the factorization succeeded before any solve");
        for (o, s) in out.iter_mut().zip(&self.sqrt_mass) {
            *o *= s;
        }
        self.applications += 1;
    }

    /// The eigenpair of the original problem for a unit vector `y` of the operator's space.
    fn pair(&mut self, y: Vec<f64>) -> Pair {
        let mut v: Vec<f64> = if self.massless {
            // v = A^-1 M^{1/2} y / mu, mu = y^T C y (module docs, massless unknowns).
            let mut w: Vec<f64> = y.iter().zip(&self.sqrt_mass).map(|(a, s)| a * s).collect();
            self.ldlt
                .solve_vec(&mut w)
                .expect("the factorization succeeded before any solve");
            let mu: f64 = w
                .iter()
                .zip(&y)
                .zip(&self.sqrt_mass)
                .map(|((a, b), s)| a * b * s)
                .sum();
            w.iter_mut().for_each(|a| *a /= mu);
            w
        } else {
            y.iter().zip(&self.sqrt_mass).map(|(a, s)| a / s).collect()
        };
        let m_norm = v
            .iter()
            .zip(self.mass)
            .map(|(a, m)| a * a * m)
            .sum::<f64>()
            .sqrt();
        v.iter_mut().for_each(|a| *a /= m_norm);
        self.pattern.mul_vec(self.h_values, &v, &mut self.h_v);
        let lambda = dot(&v, &self.h_v);
        let mut r2 = 0.0;
        let mut bound2 = 0.0;
        for ((hv, m), vi) in self.h_v.iter().zip(self.mass).zip(&v) {
            let r = hv - lambda * m * vi;
            r2 += r * r;
            if *m > 0.0 {
                bound2 += r * r / m;
            }
        }
        let denom = (self.h_norm + lambda.abs() * self.mass_max) * norm(&v);
        let residual = if denom > 0.0 { r2.sqrt() / denom } else { 0.0 };
        let y = v
            .iter()
            .zip(&self.sqrt_mass)
            .map(|(a, s)| a * s)
            .collect::<Vec<_>>();
        Pair {
            lambda,
            y,
            v,
            residual,
            bound: bound2.sqrt(),
        }
    }
}

/// An accepted eigenpair.
struct Pair {
    lambda: f64,
    /// `M^{1/2} v`, unit length.
    y: Vec<f64>,
    /// `M`-normalized eigenvector.
    v: Vec<f64>,
    residual: f64,
    bound: f64,
}

/// The state of thick-restart Lanczos with locking on `C`.
struct Lanczos<'s> {
    n: usize,
    settings: &'s EigenSettings,
    sigma: f64,
    rng: SplitMix,
    locked: Vec<Pair>,
    /// How many pairs to lock before the Sturm check.
    target: usize,
    /// The target before any Sturm check widened it.
    initial_target: usize,
    /// Active orthonormal basis, orthogonal to the locked vectors.
    basis: Vec<Vec<f64>>,
    /// Ritz values of the kept basis vectors after a restart (diagonal of the projection).
    kept_theta: Vec<f64>,
    /// Couplings of the kept vectors to `next` after a restart.
    couplings: Vec<f64>,
    /// The next basis vector (unit, orthogonal to basis and locked).
    next: Vec<f64>,
    restarts: usize,
    pending_residual: f64,
    /// Unknowns with mass (start vectors have no massless part: `C` maps it to zero).
    massive: Vec<bool>,
}

impl<'s> Lanczos<'s> {
    fn new(n: usize, settings: &'s EigenSettings, sigma: f64) -> Self {
        let k = settings.count;
        let target = if k < n && settings.sturm_check {
            k + 1
        } else {
            k
        };
        Self {
            n,
            settings,
            sigma,
            rng: SplitMix(settings.seed),
            locked: Vec::new(),
            target,
            initial_target: target,
            basis: Vec::new(),
            kept_theta: Vec::new(),
            couplings: Vec::new(),
            next: Vec::new(),
            restarts: 0,
            pending_residual: f64::INFINITY,
            massive: vec![true; n],
        }
    }

    /// Most operator applications: [`EigenSettings::max_operator_applications`], plus
    /// [`APPLICATIONS_PER_WIDENED_PAIR`] for every pair the Sturm check adds to the target (a
    /// cluster of equal eigenvalues, such as a flat sheet's hundreds of independent
    /// crease mechanisms, must be found whole).
    fn budget(&self) -> usize {
        let widened = self.target.saturating_sub(self.initial_target);
        self.settings.max_operator_applications + APPLICATIONS_PER_WIDENED_PAIR * widened
    }

    fn subspace(&self) -> usize {
        self.settings
            .subspace
            .unwrap_or((2 * self.target + 8).max(20))
            .max(self.target.saturating_sub(self.locked.len()) + 2)
    }

    /// A random unit vector orthogonal to the locked and basis vectors.
    fn random_orthogonal(&mut self) -> Option<Vec<f64>> {
        for _ in 0..5 {
            let mut w: Vec<f64> = (0..self.n).map(|_| self.rng.uniform()).collect();
            for (x, &m) in w.iter_mut().zip(&self.massive) {
                if !m {
                    *x = 0.0;
                }
            }
            let before = norm(&w);
            orthogonalize(&mut w, &self.locked, &self.basis);
            let after = norm(&w);
            if after > 1e-6 * before {
                w.iter_mut().for_each(|a| *a /= after);
                return Some(w);
            }
        }
        None
    }

    /// Runs until the wanted pairs are found and verified; returns all locked pairs ascending.
    fn run(
        &mut self,
        op: &mut ShiftInvert<'_>,
    ) -> Result<(Vec<Pair>, Option<SturmCheck>), EigenError> {
        let tol = self.settings.tolerance;
        let k = self.settings.count;
        self.next = self.random_orthogonal().expect("dimension is at least 1");
        let mut w = vec![0.0; self.n];
        let mut sturm_rounds = 0;
        loop {
            if self.locked.len() >= self.target {
                // The factorization is still that of the shift: solve the extra systems
                // before a Sturm count replaces it.
                op.solve_extra();
                self.locked
                    .sort_by(|a, b| a.lambda.partial_cmp(&b.lambda).expect("finite"));
                if self.locked.len() == self.n || !self.settings.sturm_check {
                    return Ok((std::mem::take(&mut self.locked), None));
                }
                match self.sturm(op, k)? {
                    SturmOutcome::Verified(check) => {
                        return Ok((std::mem::take(&mut self.locked), Some(check)));
                    }
                    SturmOutcome::NoGap => {
                        self.target = self.locked.len() + 1;
                        continue;
                    }
                    SturmOutcome::Missing(missing) => {
                        sturm_rounds += 1;
                        if sturm_rounds > 8 {
                            return Err(EigenError::Verification(format!(
                                "{missing} eigenvalues still missing after {sturm_rounds} \
                                 restarts"
                            )));
                        }
                        self.target = (self.locked.len() + missing).min(self.n);
                        op.factor_at(self.sigma).map_err(|e| {
                            EigenError::Verification(format!("refactoring at the shift: {e}"))
                        })?;
                        self.basis.clear();
                        self.kept_theta.clear();
                        self.couplings.clear();
                        self.next = self.random_orthogonal().ok_or_else(|| {
                            EigenError::Verification("no room for a new start vector".into())
                        })?;
                        continue;
                    }
                }
            }
            if op.applications >= self.budget() {
                return Err(EigenError::NotConverged {
                    requested: self.target,
                    converged: self.locked.len(),
                    operator_applications: op.applications,
                    pending_residual: self.pending_residual,
                });
            }

            // Expand the basis to m vectors.
            let cap = self.n - self.locked.len();
            let p = self.basis.len();
            let m = self.subspace().min(cap).max(p + 1);
            let mut t = Mat::<f64>::zeros(m, m);
            for i in 0..p {
                t[(i, i)] = self.kept_theta[i];
                t[(i, p)] = self.couplings[i];
                t[(p, i)] = self.couplings[i];
            }
            let mut beta_last = 0.0;
            for j in p..m {
                let q = std::mem::take(&mut self.next);
                op.apply(&q, &mut w);
                self.basis.push(q);
                let before = norm(&w);
                let h = orthogonalize(&mut w, &self.locked, &self.basis);
                // Full reorthogonalization: the coefficients off the tridiagonal (and arrow)
                // are rounding errors and are dropped.
                t[(j, j)] = h[j];
                let beta = norm(&w);
                if j + 1 == cap {
                    // The basis spans the whole complement of the locked vectors.
                    beta_last = 0.0;
                    break;
                }
                let (next, b) = if beta > 1e-12 * before {
                    w.iter_mut().for_each(|a| *a /= beta);
                    (w.clone(), beta)
                } else {
                    // Invariant subspace: continue with a fresh direction.
                    let r = self.random_orthogonal().ok_or_else(|| {
                        EigenError::Verification("no room for a new Lanczos vector".into())
                    })?;
                    (r, 0.0)
                };
                self.next = next;
                if j + 1 < m {
                    t[(j + 1, j)] = b;
                    t[(j, j + 1)] = b;
                }
                beta_last = b;
                if op.applications >= self.budget() {
                    // Evaluate what there is, then stop at the top of the loop.
                    break;
                }
            }
            let m = self.basis.len();
            let eig = t
                .as_ref()
                .submatrix(0, 0, m, m)
                .self_adjoint_eigen(Side::Lower)
                .map_err(|e| EigenError::Verification(format!("projected eigenproblem: {e:?}")))?;
            let theta: Vec<f64> = (0..m).map(|i| eig.S().column_vector()[i]).collect();
            let s = eig.U();

            // Lock converged wanted pairs (largest theta first).
            let want = self.target - self.locked.len();
            let mut is_locked = vec![false; m];
            self.pending_residual = f64::INFINITY;
            for r in (0..m).rev().take(want) {
                let est = (beta_last * s[(m - 1, r)]).abs();
                if est <= tol * theta[r].abs() {
                    let y = combine(&self.basis, s, r);
                    let pair = op.pair(y);
                    if pair.residual <= tol {
                        self.locked.push(pair);
                        is_locked[r] = true;
                    } else {
                        self.pending_residual = self.pending_residual.min(pair.residual);
                    }
                }
            }

            // Thick restart: keep the best unlocked Ritz vectors.
            self.restarts += 1;
            let cap = self.n - self.locked.len();
            if cap == 0 {
                self.basis.clear();
                continue;
            }
            let want = self.target.saturating_sub(self.locked.len());
            let m_next = self.subspace().min(cap);
            let keep = (want + (m_next.saturating_sub(want)) / 2)
                .min(cap - 1)
                .min(m_next.saturating_sub(1));
            let order: Vec<usize> = (0..m).rev().filter(|&r| !is_locked[r]).take(keep).collect();
            let new_basis: Vec<Vec<f64>> =
                order.iter().map(|&r| combine(&self.basis, s, r)).collect();
            self.kept_theta = order.iter().map(|&r| theta[r]).collect();
            self.couplings = order.iter().map(|&r| beta_last * s[(m - 1, r)]).collect();
            self.basis = new_basis;
            if beta_last == 0.0 {
                self.couplings.iter_mut().for_each(|c| *c = 0.0);
                self.next = self.random_orthogonal().ok_or_else(|| {
                    EigenError::Verification("no room for a restart vector".into())
                })?;
            } else {
                // Re-orthogonalize the kept residual direction against new locked vectors
                // (it is orthogonal to them in exact arithmetic).
                let mut f = std::mem::take(&mut self.next);
                orthogonalize(&mut f, &self.locked, &self.basis);
                let nf = norm(&f);
                f.iter_mut().for_each(|a| *a /= nf);
                self.next = f;
            }
        }
    }

    /// Sturm count at a gap above the `k`-th found eigenvalue (locked sorted ascending).
    fn sturm(&mut self, op: &mut ShiftInvert<'_>, k: usize) -> Result<SturmOutcome, EigenError> {
        // Absolute floor of a gap (separates clusters of zeros): relative to the spectrum's
        // scale, not to ||H|| / min M, which on a graded mesh (masses over four decades) is so
        // large that no gap at the bottom of the spectrum counts and the count grows forever.
        let scale = op.ratio_scale;
        let mut gap = None;
        for j in k..self.locked.len() {
            let (a, b) = (&self.locked[j - 1], &self.locked[j]);
            let lo = a.lambda + 2.0 * a.bound;
            let hi = b.lambda - 2.0 * b.bound;
            if hi - lo > 1e-10 * scale.max(b.lambda.abs()) {
                gap = Some((j, lo, hi));
                break;
            }
        }
        let Some((j, lo, hi)) = gap else {
            return Ok(SturmOutcome::NoGap);
        };
        let mut last = String::new();
        for frac in [0.5, 0.3, 0.7] {
            let tau = lo + frac * (hi - lo);
            match op.factor_at(tau) {
                Ok(inertia) if inertia.zero == 0 => {
                    let below = inertia.negative;
                    return match below.cmp(&j) {
                        std::cmp::Ordering::Equal => {
                            Ok(SturmOutcome::Verified(SturmCheck { point: tau, below }))
                        }
                        std::cmp::Ordering::Greater => Ok(SturmOutcome::Missing(below - j)),
                        std::cmp::Ordering::Less => Err(EigenError::Verification(format!(
                            "{below} eigenvalues below {tau:e} but {j} were found there"
                        ))),
                    };
                }
                Ok(inertia) => last = format!("zero pivots at {tau:e}: {inertia:?}"),
                Err(e) => last = format!("factorization at {tau:e}: {e}"),
            }
        }
        Err(EigenError::Verification(last))
    }
}

enum SturmOutcome {
    Verified(SturmCheck),
    NoGap,
    Missing(usize),
}

/// Removes from `w` its components along the locked vectors and the basis (classical
/// Gram-Schmidt, twice); returns the total coefficients along the basis.
fn orthogonalize(w: &mut [f64], locked: &[Pair], basis: &[Vec<f64>]) -> Vec<f64> {
    let mut h = vec![0.0; basis.len()];
    for _ in 0..2 {
        let cl: Vec<f64> = locked.iter().map(|p| dot(&p.y, w)).collect();
        let cb: Vec<f64> = basis.iter().map(|q| dot(q, w)).collect();
        for (p, c) in locked.iter().zip(&cl) {
            axpy(-c, &p.y, w);
        }
        for ((q, c), hi) in basis.iter().zip(&cb).zip(h.iter_mut()) {
            axpy(-c, q, w);
            *hi += c;
        }
    }
    h
}

/// `sum_i s_(i, r) q_i`: the Ritz vector of column `r` of `s`.
fn combine(basis: &[Vec<f64>], s: faer::MatRef<'_, f64>, r: usize) -> Vec<f64> {
    let mut y = vec![0.0; basis[0].len()];
    for (i, q) in basis.iter().enumerate() {
        axpy(s[(i, r)], q, &mut y);
    }
    y
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// SplitMix64: a small deterministic generator for start vectors.
struct SplitMix(u64);

impl SplitMix {
    /// Uniform in [-1, 1).
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    /// A symmetric matrix from (row, col, value) triplets (either triangle, duplicates summed).
    fn assemble(n: usize, triplets: &[(usize, usize, f64)]) -> (SymmetricPattern, Vec<f64>) {
        let entries: Vec<(u32, u32)> = triplets
            .iter()
            .map(|&(r, c, _)| (r as u32, c as u32))
            .collect();
        let (p, slots) = SymmetricPattern::from_entries(n, &entries);
        let mut values = vec![0.0; p.nnz()];
        for (s, t) in slots.iter().zip(triplets) {
            values[*s as usize] += t.2;
        }
        (p, values)
    }

    /// Graph Laplacian terms of an edge with weight w.
    fn edge(t: &mut Vec<(usize, usize, f64)>, a: usize, b: usize, w: f64) {
        t.extend([(a, a, w), (b, b, w), (a, b, -w)]);
    }

    /// 1D Dirichlet Laplacian (tridiagonal 2, -1).
    fn laplacian_1d(n: usize) -> (SymmetricPattern, Vec<f64>) {
        let mut t = vec![];
        for i in 0..n {
            t.push((i, i, 2.0));
            if i + 1 < n {
                t.push((i + 1, i, -1.0));
            }
        }
        assemble(n, &t)
    }

    /// 2D Dirichlet 5-point Laplacian on an nx x ny grid.
    fn laplacian_2d(nx: usize, ny: usize) -> (SymmetricPattern, Vec<f64>) {
        let idx = |i: usize, j: usize| i + nx * j;
        let mut t = vec![];
        for j in 0..ny {
            for i in 0..nx {
                t.push((idx(i, j), idx(i, j), 4.0));
                if i + 1 < nx {
                    t.push((idx(i + 1, j), idx(i, j), -1.0));
                }
                if j + 1 < ny {
                    t.push((idx(i, j + 1), idx(i, j), -1.0));
                }
            }
        }
        assemble(nx * ny, &t)
    }

    /// Periodic 2D grid Laplacian kron I_3 (three displacement components): exactly three
    /// null vectors (a constant per component, the translations).
    fn periodic_kron3(m: usize) -> (SymmetricPattern, Vec<f64>) {
        let node = |i: usize, j: usize| (i % m) + m * (j % m);
        let mut t = vec![];
        for j in 0..m {
            for i in 0..m {
                for (a, b) in [(node(i, j), node(i + 1, j)), (node(i, j), node(i, j + 1))] {
                    for c in 0..3 {
                        edge(&mut t, 3 * a + c, 3 * b + c, 1.0);
                    }
                }
            }
        }
        assemble(3 * m * m, &t)
    }

    fn random_mass(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = StdRng::seed_from_u64(seed);
        (0..n).map(|_| rng.random_range(0.3..3.0)).collect()
    }

    /// Dense reference: eigenvalues (ascending) and M-orthonormal eigenvectors of H v = l M v
    /// from faer's dense solver on K = M^-1/2 H M^-1/2.
    fn dense_reference(p: &SymmetricPattern, h: &[f64], mass: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let n = p.dim();
        let mut k = Mat::<f64>::zeros(n, n);
        let mut e = vec![0.0; n];
        let mut col = vec![0.0; n];
        for j in 0..n {
            e.fill(0.0);
            e[j] = 1.0;
            p.mul_vec(h, &e, &mut col);
            for i in 0..n {
                k[(i, j)] = col[i] / (mass[i] * mass[j]).sqrt();
            }
        }
        let eig = k.self_adjoint_eigen(Side::Lower).unwrap();
        let values = (0..n).map(|i| eig.S().column_vector()[i]).collect();
        let vectors = (0..n)
            .map(|c| (0..n).map(|i| eig.U()[(i, c)] / mass[i].sqrt()).collect())
            .collect();
        (values, vectors)
    }

    fn m_dot(a: &[f64], b: &[f64], mass: &[f64]) -> f64 {
        a.iter().zip(b).zip(mass).map(|((x, y), m)| x * y * m).sum()
    }

    /// Root of the sum of squared sines of the principal angles (at least the sine of the
    /// largest) between the spans of two M-orthonormal families of equal size:
    /// `sqrt(p - ||A^T M B||_F^2)`.
    fn subspace_sine(a: &[&Vec<f64>], b: &[&Vec<f64>], mass: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        let mut f2 = 0.0;
        for x in a {
            for y in b {
                f2 += m_dot(x, y, mass).powi(2);
            }
        }
        (a.len() as f64 - f2).max(0.0).sqrt()
    }

    /// The largest sine between each computed vector and the span of `b` (computed vectors
    /// that must lie in a reference eigenspace of larger dimension).
    fn containment_sine(a: &[&Vec<f64>], b: &[&Vec<f64>], mass: &[f64]) -> f64 {
        a.iter()
            .map(|x| {
                let inside: f64 = b.iter().map(|y| m_dot(x, y, mass).powi(2)).sum();
                (1.0 - inside).max(0.0).sqrt()
            })
            .fold(0.0, f64::max)
    }

    /// Eigenvalue tolerance: 1e-8 relative, with an absolute floor of 1e-12 times the spectral
    /// radius. Shift-invert Lanczos Ritz values converge quadratically in the residual (the
    /// accepted backward error is 1e-8), so their error is far below 1e-8 relative; the floor
    /// is there because a backward-stable dense solver itself is only accurate to about
    /// eps * ||K|| in absolute terms, which makes zero eigenvalues carry no relative accuracy.
    const VALUE_TOL: f64 = 1e-8;
    /// Eigenvector tolerance (sine of principal angles): the residual over the relative gap,
    /// 1e-8 / 1e-2 at worst here, with margin.
    const VECTOR_TOL: f64 = 1e-5;

    /// Checks a result against the dense reference: values, residuals, M-orthonormality, and
    /// eigenvectors cluster by cluster (a cluster cut by the k-th value: containment).
    fn check_against_dense(
        p: &SymmetricPattern,
        h: &[f64],
        mass: &[f64],
        pairs: &EigenPairs,
        settings: &EigenSettings,
    ) {
        let k = settings.count;
        let (dv, dvec) = dense_reference(p, h, mass);
        let rho = dv.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert_eq!(pairs.values.len(), k);
        assert_eq!(pairs.vectors.len(), k);
        for (i, &di) in dv.iter().enumerate().take(k) {
            let err = (pairs.values[i] - di).abs();
            assert!(
                err <= VALUE_TOL * di.abs() + 1e-12 * rho,
                "value {i}: {} vs dense {di} (error {err:e})",
                pairs.values[i],
            );
            assert!(err <= pairs.error_bounds[i] + 1e-12 * rho, "bound {i}");
            assert!(
                pairs.residuals[i] <= settings.tolerance,
                "residual {i}: {:e}",
                pairs.residuals[i]
            );
            if i > 0 {
                assert!(pairs.values[i] >= pairs.values[i - 1], "not ascending");
            }
        }
        // Independent residual check.
        let mut hv = vec![0.0; p.dim()];
        for (i, v) in pairs.vectors.iter().enumerate() {
            p.mul_vec(h, v, &mut hv);
            let r: f64 = hv
                .iter()
                .zip(v)
                .zip(mass)
                .map(|((a, x), m)| (a - pairs.values[i] * m * x).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(r <= 1e-6 * rho.max(1.0), "raw residual {i}: {r:e}");
        }
        for i in 0..k {
            for j in 0..k {
                let g = m_dot(&pairs.vectors[i], &pairs.vectors[j], mass);
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((g - want).abs() < 1e-10, "V^T M V [{i},{j}] = {g}");
            }
        }
        // Clusters of the dense spectrum (relative gap 1e-6, absolute floor for zeros).
        let mut start = 0;
        while start < k {
            let mut end = start + 1;
            while end < dv.len() && dv[end] - dv[end - 1] <= 1e-6 * dv[end].abs() + 1e-9 * rho {
                end += 1;
            }
            let ours: Vec<&Vec<f64>> = pairs.vectors[start..end.min(k)].iter().collect();
            let theirs: Vec<&Vec<f64>> = dvec[start..end].iter().collect();
            let sine = if end <= k {
                subspace_sine(&ours, &theirs, mass)
            } else {
                containment_sine(&ours, &theirs, mass)
            };
            assert!(
                sine < VECTOR_TOL,
                "cluster {start}..{end} (values {:?}): sine {sine:e}",
                &dv[start..end]
            );
            start = end;
        }
    }

    fn solve_and_check(
        p: &SymmetricPattern,
        h: &[f64],
        mass: &[f64],
        settings: &EigenSettings,
    ) -> EigenPairs {
        let pairs = smallest_eigenpairs(p, h, mass, settings).unwrap();
        check_against_dense(p, h, mass, &pairs, settings);
        pairs
    }

    #[test]
    fn laplacian_1d_with_random_mass_matches_dense() {
        let (p, h) = laplacian_1d(200);
        let mass = random_mass(200, 1);
        let pairs = solve_and_check(&p, &h, &mass, &EigenSettings::default());
        assert!(pairs.sturm.is_some());
        assert_eq!(pairs.shift_retries, 0);
        assert!(pairs.shift < 0.0);
    }

    /// Masses over nine decades, as a strongly graded mesh's lumped masses (a few unknowns at
    /// the finest triangles): the gap floor of the Sturm check and the default shift follow
    /// the spectrum's scale, not `||H|| / min M` (which made every gap at the bottom too small
    /// to count, and the eigensolver ask for ever more pairs).
    #[test]
    fn masses_over_many_decades_are_solved() {
        let (p, h) = laplacian_2d(15, 14);
        let mut mass = random_mass(210, 4);
        for i in (0..210).step_by(17) {
            mass[i] *= 1e-9;
        }
        let pairs = solve_and_check(&p, &h, &mass, &EigenSettings::with_count(6));
        assert!(pairs.sturm.is_some());
    }

    #[test]
    fn laplacian_2d_with_random_mass_matches_dense() {
        let (p, h) = laplacian_2d(15, 14);
        let mass = random_mass(210, 2);
        for count in [1, 6, 12] {
            solve_and_check(&p, &h, &mass, &EigenSettings::with_count(count));
        }
    }

    #[test]
    fn exact_three_dimensional_null_space_is_found() {
        let (p, h) = periodic_kron3(8);
        let mass = random_mass(p.dim(), 3);
        let pairs = solve_and_check(&p, &h, &mass, &EigenSettings::default());
        let (dv, _) = dense_reference(&p, &h, &mass);
        assert!(
            dv[2].abs() < 1e-12 && dv[3] > 1e-3,
            "reference {:?}",
            &dv[..4]
        );
        for i in 0..3 {
            assert!(pairs.values[i].abs() < 1e-10, "{:?}", pairs.values);
        }
        assert!(pairs.values[3] > 1e-3);
        // Fewer pairs than the null space: both must lie in it.
        let two = solve_and_check(&p, &h, &mass, &EigenSettings::with_count(2));
        assert!(two.values.iter().all(|v| v.abs() < 1e-10));
    }

    #[test]
    fn degenerate_pairs_of_a_square_grid_are_all_found() {
        // Uniform mass: eigenvalues 2(2 - cos(pi i/(m+1)) - cos(pi j/(m+1))) / mass, with
        // (i, j) and (j, i) equal: 6 smallest = (1,1), (1,2)x2, (2,2), (1,3)x2.
        let m = 14;
        let (p, h) = laplacian_2d(m, m);
        let mass = vec![1.7; m * m];
        let pairs = solve_and_check(&p, &h, &mass, &EigenSettings::default());
        let (dv, _) = dense_reference(&p, &h, &mass);
        assert!((dv[1] - dv[2]).abs() < 1e-12 && (dv[4] - dv[5]).abs() < 1e-12);
        assert!((pairs.values[1] - pairs.values[2]).abs() < 1e-10);
        assert!((pairs.values[4] - pairs.values[5]).abs() < 1e-10);
        // Counts that cut a pair (5) or need a whole pair beyond (4, 7).
        for count in [2, 4, 5, 7] {
            solve_and_check(&p, &h, &mass, &EigenSettings::with_count(count));
        }
    }

    #[test]
    fn clustered_eigenvalues_of_weakly_coupled_chains() {
        // Two weakly coupled identical chains: pairs split by 1e-7 relative.
        let n = 100;
        let mut t = vec![];
        for c in 0..2 {
            for i in 0..n {
                t.push((c * n + i, c * n + i, 2.0));
                if i + 1 < n {
                    t.push((c * n + i + 1, c * n + i, -1.0));
                }
            }
        }
        edge(&mut t, 0, n, 1e-7);
        let (p, h) = assemble(2 * n, &t);
        let mass = vec![1.0; 2 * n];
        solve_and_check(&p, &h, &mass, &EigenSettings::default());
    }

    #[test]
    fn slightly_indefinite_matrix_moves_the_shift() {
        let (p, mut h) = laplacian_1d(200);
        let mass = random_mass(200, 4);
        // H - 2e-4 M has a negative eigenvalue (the smallest of the 1D problem is ~2.5e-4).
        for (i, m) in mass.iter().enumerate() {
            h[p.slot(i, i).unwrap()] -= 3e-4 * m;
        }
        let pairs = solve_and_check(&p, &h, &mass, &EigenSettings::default());
        assert!(pairs.values[0] < 0.0);
        assert!(pairs.shift_retries > 0);
        assert!(pairs.shift < pairs.values[0]);
    }

    #[test]
    fn massless_unknowns_give_the_condensed_problem() {
        // Every third unknown massless: the finite pairs are those of the Schur complement
        // H_mm - H_m0 H_00^-1 H_0m with M_mm (static condensation), computed densely here.
        let n = 60;
        let (p, h) = laplacian_1d(n);
        let mut mass = random_mass(n, 9);
        for i in (1..n).step_by(3) {
            mass[i] = 0.0;
        }
        let pairs = smallest_eigenpairs(&p, &h, &mass, &EigenSettings::with_count(5)).unwrap();
        let mut dense = Mat::<f64>::zeros(n, n);
        let mut e = vec![0.0; n];
        let mut col = vec![0.0; n];
        for j in 0..n {
            e.fill(0.0);
            e[j] = 1.0;
            p.mul_vec(&h, &e, &mut col);
            for i in 0..n {
                dense[(i, j)] = col[i];
            }
        }
        let m_idx: Vec<usize> = (0..n).filter(|&i| mass[i] > 0.0).collect();
        let z_idx: Vec<usize> = (0..n).filter(|&i| mass[i] == 0.0).collect();
        let sub = |r: &[usize], c: &[usize]| {
            Mat::<f64>::from_fn(r.len(), c.len(), |i, j| dense[(r[i], c[j])])
        };
        let h00 = sub(&z_idx, &z_idx);
        let h0m = sub(&z_idx, &m_idx);
        let x = h00.llt(Side::Lower).unwrap().solve(&h0m);
        let schur = sub(&m_idx, &m_idx) - sub(&m_idx, &z_idx) * &x;
        let k = Mat::<f64>::from_fn(m_idx.len(), m_idx.len(), |i, j| {
            schur[(i, j)] / (mass[m_idx[i]] * mass[m_idx[j]]).sqrt()
        });
        let eig = k.self_adjoint_eigen(Side::Lower).unwrap();
        let scale = eig.S().column_vector()[m_idx.len() - 1];
        for (i, &l) in pairs.values.iter().enumerate() {
            let want = eig.S().column_vector()[i];
            assert!((l - want).abs() <= 1e-9 * scale, "pair {i}: {l} vs {want}");
            // The massless part is the static response: H_00 v_0 + H_0m v_m = 0.
            let v = &pairs.vectors[i];
            let mut hv = vec![0.0; n];
            p.mul_vec(&h, v, &mut hv);
            let vmax = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            for &z in &z_idx {
                assert!(
                    hv[z].abs() <= 1e-8 * scale * vmax,
                    "pair {i} row {z}: {}",
                    hv[z]
                );
            }
        }
        assert!(pairs.sturm.is_some());
    }

    #[test]
    fn negative_or_nan_mass_is_a_typed_error() {
        let (p, h) = laplacian_1d(20);
        for bad in [-1.0, f64::NAN] {
            let mut mass = vec![1.0; 20];
            mass[7] = bad;
            match smallest_eigenpairs(&p, &h, &mass, &EigenSettings::default()) {
                Err(EigenError::BadMass { index: 7, .. }) => {}
                other => panic!("expected BadMass, got {:?}", other.map(|p| p.values)),
            }
        }
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let (p, h) = laplacian_1d(20);
        let mass = vec![1.0; 20];
        for count in [0, 21] {
            let r = smallest_eigenpairs(&p, &h, &mass, &EigenSettings::with_count(count));
            assert!(matches!(r, Err(EigenError::BadInput(_))));
        }
        let r = smallest_eigenpairs(&p, &h[1..], &mass, &EigenSettings::default());
        assert!(matches!(r, Err(EigenError::BadInput(_))));
        let r = smallest_eigenpairs(&p, &h, &mass[1..], &EigenSettings::default());
        assert!(matches!(r, Err(EigenError::BadInput(_))));
        // No diagonal entry for unknown 0.
        let (p2, h2) = assemble(3, &[(1, 0, -1.0), (1, 1, 2.0), (2, 2, 2.0)]);
        let r = smallest_eigenpairs(&p2, &h2, &[1.0; 3], &EigenSettings::with_count(1));
        assert!(matches!(r, Err(EigenError::BadInput(_))));
    }

    #[test]
    fn iteration_limit_gives_not_converged() {
        let (p, h) = laplacian_2d(15, 14);
        let mass = random_mass(210, 5);
        let settings = EigenSettings {
            max_operator_applications: 5,
            ..EigenSettings::default()
        };
        match smallest_eigenpairs(&p, &h, &mass, &settings) {
            Err(EigenError::NotConverged {
                requested: 7,
                operator_applications,
                ..
            }) => assert!(operator_applications <= 5 + 1),
            other => panic!("expected NotConverged, got {:?}", other.map(|p| p.values)),
        }
    }

    #[test]
    fn too_indefinite_matrix_is_a_factorization_error() {
        let (p, mut h) = laplacian_1d(50);
        let mass = vec![1.0; 50];
        for i in 0..50 {
            h[p.slot(i, i).unwrap()] -= 10.0;
        }
        let settings = EigenSettings {
            shift_retries: 2,
            ..EigenSettings::default()
        };
        match smallest_eigenpairs(&p, &h, &mass, &settings) {
            Err(EigenError::Factorization { shifts, .. }) => assert_eq!(shifts.len(), 3),
            other => panic!("expected Factorization, got {:?}", other.map(|p| p.values)),
        }
    }

    #[test]
    fn extra_right_hand_sides_are_solved_at_the_final_shift() {
        let (p, h) = laplacian_2d(9, 7);
        let n = p.dim();
        let mass = random_mass(n, 11);
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.61).cos()).collect();
        let mut extra = [b.clone()];
        let mut ldlt = SparseLdlt::new(p.clone()).unwrap();
        let pairs = smallest_eigenpairs_with(
            &mut ldlt,
            &h,
            &mass,
            &EigenSettings::with_count(3),
            &mut extra,
        )
        .unwrap();
        assert!(
            pairs.sturm.is_some(),
            "the Sturm check refactored afterwards"
        );
        // (H - sigma M) x = b.
        let mut hx = vec![0.0; n];
        p.mul_vec(&h, &extra[0], &mut hx);
        let err = (0..n)
            .map(|i| (hx[i] - pairs.shift * mass[i] * extra[0][i] - b[i]).abs())
            .fold(0.0f64, f64::max);
        assert!(err < 1e-10, "residual {err:e}");
    }

    #[test]
    fn tiny_problem_computes_every_pair() {
        let (p, h) = laplacian_1d(5);
        let mass = random_mass(5, 6);
        let pairs = solve_and_check(&p, &h, &mass, &EigenSettings::with_count(5));
        assert!(pairs.sturm.is_none());
        solve_and_check(&p, &h, &mass, &EigenSettings::with_count(4));
    }

    /// Timing on a 60,025-unknown 2D Laplacian (245 x 245), printed, not asserted:
    /// `cargo test --lib eigen -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn timing_60k_laplacian() {
        let m = 245;
        let (p, h) = laplacian_2d(m, m);
        let mass = random_mass(m * m, 7);
        for (name, mass) in [("random mass", mass), ("uniform mass", vec![1.0; m * m])] {
            let start = std::time::Instant::now();
            let pairs = smallest_eigenpairs(&p, &h, &mass, &EigenSettings::default()).unwrap();
            let total = start.elapsed();
            let mut ldlt = SparseLdlt::new(p.clone()).unwrap();
            let t0 = std::time::Instant::now();
            ldlt.factorize(&h).unwrap();
            let t_fact = t0.elapsed();
            let mut b = vec![1.0; m * m];
            let t1 = std::time::Instant::now();
            ldlt.solve_vec(&mut b).unwrap();
            let t_solve = t1.elapsed();
            println!(
                "{name}: n = {}, k = 6: {:.3} s total, {} operator applications, {} \
                 factorizations, {} restarts, sturm {:?}; one factorization {:.1} ms, one solve \
                 {:.1} ms",
                m * m,
                total.as_secs_f64(),
                pairs.operator_applications,
                pairs.factorizations,
                pairs.restarts,
                pairs.sturm,
                t_fact.as_secs_f64() * 1e3,
                t_solve.as_secs_f64() * 1e3
            );
            println!("  values {:?}", pairs.values);
            println!("  residuals {:?}", pairs.residuals);
        }
    }
}
