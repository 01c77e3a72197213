//! Test objectives on a diagonal pattern, for Newton's and the fold's solver-setting tests: the
//! bowl f(x) = offset + sum_i a_i (x_i - 1)^2 / 2 (minimum at x = 1) and a quartic that takes
//! Newton several iterations.

use super::{Objective, SymmetricPattern};

/// The diagonal quadratic bowl.
pub struct Bowl {
    /// Its diagonal pattern.
    pub pattern: SymmetricPattern,
    /// The curvatures a_i.
    pub a: Vec<f64>,
    /// The value at the minimum.
    pub offset: f64,
}

impl Bowl {
    /// The bowl with curvatures `a` and minimum value `offset`.
    pub fn new(a: Vec<f64>, offset: f64) -> Self {
        Self {
            pattern: diagonal(a.len()),
            a,
            offset,
        }
    }
}

/// The diagonal pattern of `n` unknowns.
fn diagonal(n: usize) -> SymmetricPattern {
    let entries: Vec<(u32, u32)> = (0..n as u32).map(|i| (i, i)).collect();
    SymmetricPattern::from_entries(n, &entries).0
}

/// `x + step * dq`.
fn advanced(x: &[f64], dq: &[f64], step: f64) -> Vec<f64> {
    x.iter().zip(dq).map(|(x, d)| x + step * d).collect()
}

impl Objective for Bowl {
    type State = Vec<f64>;
    type Error = std::convert::Infallible;
    fn pattern(&self) -> &SymmetricPattern {
        &self.pattern
    }
    fn value(&mut self, x: &Vec<f64>) -> Result<f64, Self::Error> {
        Ok(self.offset
            + x.iter()
                .zip(&self.a)
                .map(|(x, a)| 0.5 * a * (x - 1.0).powi(2))
                .sum::<f64>())
    }
    fn derivatives(
        &mut self,
        x: &Vec<f64>,
        grad: &mut [f64],
        hessian: &mut [f64],
    ) -> Result<f64, Self::Error> {
        for i in 0..x.len() {
            grad[i] = self.a[i] * (x[i] - 1.0);
            hessian[i] = self.a[i];
        }
        self.value(x)
    }
    fn advance(&self, x: &Vec<f64>, dq: &[f64], step: f64) -> Vec<f64> {
        advanced(x, dq, step)
    }
}

/// f(x) = sum_i x_i^4 / 4 + x_i^2 / 2 - b_i x_i (convex; Newton converges quadratically in a
/// few iterations), counting its Hessian assemblies and gradient-only evaluations; it offers
/// [`Objective::value_gradient`] only when `offers_gradient`.
pub struct Quartic {
    pattern: SymmetricPattern,
    b: Vec<f64>,
    offers_gradient: bool,
    /// [`Objective::derivatives`] calls so far.
    pub hessians: usize,
    /// [`Objective::value_gradient`] calls answered so far.
    pub gradients: usize,
}

impl Quartic {
    /// The quartic with linear terms `b`.
    pub fn new(b: Vec<f64>, offers_gradient: bool) -> Self {
        Self {
            pattern: diagonal(b.len()),
            b,
            offers_gradient,
            hessians: 0,
            gradients: 0,
        }
    }

    /// The gradient x^3 + x - b at `x`.
    pub fn gradient(&self, x: &[f64], grad: &mut [f64]) {
        for ((g, x), b) in grad.iter_mut().zip(x).zip(&self.b) {
            *g = x * x * x + x - b;
        }
    }
}

impl Objective for Quartic {
    type State = Vec<f64>;
    type Error = std::convert::Infallible;
    fn pattern(&self) -> &SymmetricPattern {
        &self.pattern
    }
    fn value(&mut self, x: &Vec<f64>) -> Result<f64, Self::Error> {
        Ok(x.iter()
            .zip(&self.b)
            .map(|(x, b)| x.powi(4) / 4.0 + x * x / 2.0 - b * x)
            .sum())
    }
    fn derivatives(
        &mut self,
        x: &Vec<f64>,
        grad: &mut [f64],
        hessian: &mut [f64],
    ) -> Result<f64, Self::Error> {
        self.hessians += 1;
        self.gradient(x, grad);
        for (h, x) in hessian.iter_mut().zip(x) {
            *h = 3.0 * x * x + 1.0;
        }
        self.value(x)
    }
    fn value_gradient(
        &mut self,
        x: &Vec<f64>,
        grad: &mut [f64],
    ) -> Option<Result<f64, Self::Error>> {
        if !self.offers_gradient {
            return None;
        }
        self.gradients += 1;
        self.gradient(x, grad);
        Some(self.value(x))
    }
    fn advance(&self, x: &Vec<f64>, dq: &[f64], step: f64) -> Vec<f64> {
        advanced(x, dq, step)
    }
}
