//! The crease-mode folding step (paper eq. 8) as a Newton objective:
//! E(x) + (w/2) (c^T (theta(x) - theta(x_n)) - d_beta)^2, with the penalty's rank-one Hessian
//! term w (J^T c)(J^T c)^T left to Sherman-Morrison and its curvature term
//! w r sum_e c_e Hess(theta_e) assembled into the fixed sparse pattern.

use crate::shell::Order;
use crate::shell::assembly::ElementError;
use crate::shell::config::CellConfig;
use crate::shell::dihedral;
use crate::shell::energy::{CreaseFunctional, EnergySplit, ShellSystem};
use crate::solve::{Objective, SymmetricPattern};

/// Phi(x) = sum_e c_e theta_e(x) over the system's crease edges.
pub fn crease_functional(
    system: &ShellSystem,
    config: &CellConfig,
    c: &[f64],
) -> Result<f64, ElementError> {
    let mut phi = 0.0;
    for (i, ci) in c.iter().enumerate() {
        let th = dihedral::angle(&config.corners(system.crease_stencil(i))).map_err(|source| {
            ElementError {
                kind: "crease angle",
                element: system.crease_edges()[i] as usize,
                source,
            }
        })?;
        phi += ci * th;
    }
    Ok(phi)
}

/// One folding step's objective.
pub struct StepObjective<'a> {
    /// The shell (free or sprung creases).
    pub system: &'a mut ShellSystem,
    /// The crease mode c (per crease edge).
    pub c: &'a [f64],
    /// Penalty weight w \[J per (rad^2)\] on (Phi - target).
    pub weight: f64,
    /// Target value of Phi: Phi(x_n) + d_beta.
    pub target: f64,
    phi_gradient: Vec<f64>,
    /// Include the penalty's curvature term w r Hess(Phi) in the Newton Hessian.
    pub exact_penalty_hessian: bool,
    /// Energy split at the last derivative evaluation.
    pub last_split: EnergySplit,
}

impl<'a> StepObjective<'a> {
    /// The objective of a step towards `target`.
    pub fn new(system: &'a mut ShellSystem, c: &'a [f64], weight: f64, target: f64) -> Self {
        let n = system.dofs().len();
        Self {
            system,
            c,
            weight,
            target,
            phi_gradient: vec![0.0; n],
            exact_penalty_hessian: false,
            last_split: EnergySplit::default(),
        }
    }
}

impl StepObjective<'_> {
    /// Value and gradient, and the Hessian when `hessian` is given (values in the pattern's
    /// order), of the step objective: the shell energy plus the penalty w r^2 / 2.
    fn evaluate(
        &mut self,
        state: &CellConfig,
        grad: &mut [f64],
        hessian: Option<&mut [f64]>,
    ) -> Result<f64, ElementError> {
        let r = crease_functional(self.system, state, self.c)? - self.target;
        // Gauss-Newton on the penalty: its curvature term w r Hess(Phi) is left out unless asked
        // for (it is indefinite far from the target and r is small near it); the rank-one
        // term w grad(Phi) grad(Phi)^T is kept exactly.
        let scale = if self.exact_penalty_hessian && hessian.is_some() {
            self.weight * r
        } else {
            0.0
        };
        let request = CreaseFunctional {
            weights: self.c,
            hessian_scale: scale,
            gradient: &mut self.phi_gradient,
        };
        let (split, _) =
            self.system
                .evaluate_with(state, Order::Hessian, grad, hessian, Some(request))?;
        for (g, p) in grad.iter_mut().zip(&self.phi_gradient) {
            *g += self.weight * r * p;
        }
        self.last_split = split;
        Ok(split.total() + 0.5 * self.weight * r * r)
    }
}

impl Objective for StepObjective<'_> {
    type State = CellConfig;
    type Error = ElementError;

    fn pattern(&self) -> &SymmetricPattern {
        self.system.pattern()
    }

    fn value(&mut self, state: &CellConfig) -> Result<f64, ElementError> {
        let e = self.system.evaluate(state, Order::Energy, &mut [], None)?;
        let r = crease_functional(self.system, state, self.c)? - self.target;
        Ok(e.total() + 0.5 * self.weight * r * r)
    }

    fn derivatives(
        &mut self,
        state: &CellConfig,
        grad: &mut [f64],
        hessian: &mut [f64],
    ) -> Result<f64, ElementError> {
        self.evaluate(state, grad, Some(hessian))
    }

    fn value_gradient(
        &mut self,
        state: &CellConfig,
        grad: &mut [f64],
    ) -> Option<Result<f64, ElementError>> {
        Some(self.evaluate(state, grad, None))
    }

    fn rank_one(&self) -> Option<(&[f64], f64)> {
        Some((&self.phi_gradient, self.weight))
    }

    fn advance(&self, state: &CellConfig, dq: &[f64], step: f64) -> CellConfig {
        let mut s = state.clone();
        self.system.dofs().apply(&mut s, dq, step);
        s
    }
}
