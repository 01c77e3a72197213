//! Relaxation of a (reset) cell state to equilibrium with the tiling vectors free (DESIGN §6.2).

use crate::mesh::PeriodicMesh;
use crate::shell::Order;
use crate::shell::config::CellConfig;
use crate::shell::dofs::Gauge;
use crate::shell::energy::{ShellEnergy, ShellSystem};
use crate::shell::objective::{ShellObjective, force_scale};
use crate::solve::{NewtonError, NewtonReport, NewtonSettings, SparseLdlt, newton};

/// Minimizes the energy from `config` over vertex positions and tiling vectors; the settings'
/// gradient tolerance is relative to [`force_scale`]. Returns the equilibrium, the Newton
/// report and the energy back.
pub fn relax(
    mesh: &PeriodicMesh,
    energy: ShellEnergy,
    config: CellConfig,
    settings: &NewtonSettings,
) -> Result<(CellConfig, NewtonReport, ShellEnergy), NewtonError> {
    let scale = force_scale(mesh, &energy.material);
    let mut system = ShellSystem::new(energy, mesh, Gauge::Folding);
    // Already in equilibrium (e.g. a flat sheet): skip the symbolic factorization.
    let mut grad = vec![0.0; system.dofs().len()];
    let e = system
        .evaluate(&config, Order::Gradient, &mut grad, None)
        .map_err(|e| NewtonError::Objective {
            iteration: 0,
            source: Box::new(e),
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
