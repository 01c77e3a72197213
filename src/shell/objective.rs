//! The shell energy as a Newton objective, and the cell's force and energy scales that
//! solver tolerances are relative to.

use super::Order;
use super::assembly::ElementError;
use super::config::CellConfig;
use super::energy::ShellSystem;
use crate::mesh::PeriodicMesh;
use crate::pattern::Material;
use crate::solve::{Objective, SymmetricPattern};

/// The shell energy as a Newton objective over the folding gauge's unknowns.
pub struct ShellObjective<'a> {
    /// The bound system.
    pub system: &'a mut ShellSystem,
}

impl Objective for ShellObjective<'_> {
    type State = CellConfig;
    type Error = ElementError;

    fn pattern(&self) -> &SymmetricPattern {
        self.system.pattern()
    }

    fn value(&mut self, state: &CellConfig) -> Result<f64, ElementError> {
        let mut g = [];
        self.system
            .evaluate(state, Order::Energy, &mut g, None)
            .map(|e| e.total())
    }

    fn derivatives(
        &mut self,
        state: &CellConfig,
        grad: &mut [f64],
        hessian: &mut [f64],
    ) -> Result<f64, ElementError> {
        self.system
            .evaluate(state, Order::Hessian, grad, Some(hessian))
            .map(|e| e.total())
    }

    fn value_gradient(
        &mut self,
        state: &CellConfig,
        grad: &mut [f64],
    ) -> Option<Result<f64, ElementError>> {
        Some(
            self.system
                .evaluate(state, Order::Gradient, grad, None)
                .map(|e| e.total()),
        )
    }

    fn advance(&self, state: &CellConfig, dq: &[f64], step: f64) -> CellConfig {
        let mut s = state.clone();
        self.system.dofs().apply(&mut s, dq, step);
        s
    }
}

/// Force scale E h L \[N\] of a cell (L = sqrt |a x b|): Newton gradient tolerances of folding
/// and relaxation are relative to it.
pub fn force_scale(mesh: &PeriodicMesh, material: &Material) -> f64 {
    let l = mesh.lattice.signed_area().abs().sqrt();
    material.youngs_modulus * material.thickness * l
}

/// Energy scale E h |a x b| \[J\] of a cell: residual-stress tests are relative to it.
pub fn energy_scale(mesh: &PeriodicMesh, material: &Material) -> f64 {
    material.youngs_modulus * material.thickness * mesh.lattice.signed_area().abs()
}
