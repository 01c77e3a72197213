//! A test objective: f(x) = offset + sum_i a_i (x_i - 1)^2 / 2 on a diagonal pattern (minimum
//! at x = 1), for Newton's and the fold's solver-setting tests.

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
        let n = a.len();
        let entries: Vec<(u32, u32)> = (0..n as u32).map(|i| (i, i)).collect();
        Self {
            pattern: SymmetricPattern::from_entries(n, &entries).0,
            a,
            offset,
        }
    }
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
        x.iter().zip(dq).map(|(x, d)| x + step * d).collect()
    }
}
