//! Relaxation of a (reset) cell state to equilibrium with the tiling vectors free (DESIGN §6.2).

use crate::mesh::PeriodicMesh;
use crate::shell::Order;
use crate::shell::config::CellConfig;
use crate::shell::dofs::Gauge;
use crate::shell::energy::{ShellEnergy, ShellSystem};
use crate::solve::{
    NewtonError, NewtonReport, NewtonSettings, Objective, SparseLdlt, SymmetricPattern, newton,
};

/// The shell energy as a Newton objective over the folding gauge's unknowns.
pub struct ShellObjective<'a> {
    /// The bound system.
    pub system: &'a mut ShellSystem,
}

impl Objective for ShellObjective<'_> {
    type State = CellConfig;

    fn pattern(&self) -> &SymmetricPattern {
        self.system.pattern()
    }

    fn value(&mut self, state: &CellConfig) -> Result<f64, String> {
        let mut g = [];
        self.system
            .evaluate(state, Order::Energy, &mut g, None)
            .map(|e| e.total())
            .map_err(|e| e.to_string())
    }

    fn derivatives(
        &mut self,
        state: &CellConfig,
        grad: &mut [f64],
        hessian: &mut [f64],
    ) -> Result<f64, String> {
        self.system
            .evaluate(state, Order::Hessian, grad, Some(hessian))
            .map(|e| e.total())
            .map_err(|e| e.to_string())
    }

    fn advance(&self, state: &CellConfig, dq: &[f64], step: f64) -> CellConfig {
        let mut s = state.clone();
        self.system.dofs().apply(&mut s, dq, step);
        s
    }
}

/// Force scale E h L \[N\] of a cell: the gradient tolerance of a relaxation is relative to it.
pub fn force_scale(mesh: &PeriodicMesh, energy: &ShellEnergy) -> f64 {
    let l = mesh.lattice.signed_area().abs().sqrt();
    energy.material.youngs_modulus * energy.material.thickness * l
}

/// Minimizes the energy from `config` over vertex positions and tiling vectors; the settings'
/// gradient tolerance is relative to [`force_scale`]. Returns the equilibrium, the Newton
/// report and the energy back.
pub fn relax(
    mesh: &PeriodicMesh,
    energy: ShellEnergy,
    config: CellConfig,
    settings: &NewtonSettings,
) -> Result<(CellConfig, NewtonReport, ShellEnergy), NewtonError> {
    let scale = force_scale(mesh, &energy);
    let mut system = ShellSystem::new(energy, mesh, Gauge::Folding);
    // Already in equilibrium (e.g. a flat sheet): skip the symbolic factorization.
    let mut grad = vec![0.0; system.dofs().len()];
    let e = system
        .evaluate(&config, Order::Gradient, &mut grad, None)
        .map_err(|e| NewtonError::Objective {
            iteration: 0,
            message: e.to_string(),
        })?;
    let gmax = grad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    if gmax <= settings.gradient_tolerance * scale {
        let report = NewtonReport {
            value: e.total(),
            gradient: gmax,
            ..Default::default()
        };
        return Ok((config, report, system.into_energy()));
    }
    let mut ldlt =
        SparseLdlt::new(system.pattern().clone()).map_err(|source| NewtonError::Factorization {
            iteration: 0,
            source,
        })?;
    let mut objective = ShellObjective {
        system: &mut system,
    };
    let settings = NewtonSettings {
        gradient_tolerance: settings.gradient_tolerance * scale,
        ..*settings
    };
    let (state, report) = newton(&mut objective, config, &mut ldlt, &settings)?;
    Ok((state, report, system.into_energy()))
}
