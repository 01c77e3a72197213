//! Relaxation of a (reset) cell state to equilibrium with the tiling vectors free (DESIGN §6.2).

use crate::mesh::PeriodicMesh;
use crate::shell::Order;
use crate::shell::config::CellConfig;
use crate::shell::dofs::Gauge;
use crate::shell::energy::{ShellEnergy, ShellSystem};
use crate::shell::objective::{ShellObjective, force_scale};
use crate::solve::{
    NewtonError, NewtonReport, NewtonSettings, SolveError, SparseLdlt, SymmetricPattern, newton,
};

/// Minimizes the energy from `config` over vertex positions and tiling vectors; the settings'
/// gradient tolerance is relative to [`force_scale`]. Returns the equilibrium, the Newton
/// report and the energy back.
pub fn relax(
    mesh: &PeriodicMesh,
    energy: ShellEnergy,
    config: CellConfig,
    settings: &NewtonSettings,
) -> Result<(CellConfig, NewtonReport, ShellEnergy), NewtonError> {
    relax_with(mesh, energy, config, settings, &mut None)
}

/// As [`relax`], with a symbolic factorization of the relaxation system kept in `ldlt` across
/// calls on the same mesh (built here on first need; reused when its pattern matches).
pub fn relax_with(
    mesh: &PeriodicMesh,
    energy: ShellEnergy,
    config: CellConfig,
    settings: &NewtonSettings,
    ldlt: &mut Option<SparseLdlt>,
) -> Result<(CellConfig, NewtonReport, ShellEnergy), NewtonError> {
    let scale = force_scale(mesh, &energy.material);
    let mut system = ShellSystem::new(energy, mesh, Gauge::Folding);
    // Already in equilibrium (e.g. a flat sheet): skip the Hessian pattern and the symbolic
    // factorization (a gradient evaluation builds neither).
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
    let ldlt = reusable(ldlt, system.pattern()).map_err(|source| NewtonError::Factorization {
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
    let (state, report) = newton(&mut objective, config, ldlt, &settings)?;
    Ok((state, report, system.into_energy()))
}

/// The factorization in `slot` when it was built for `pattern`, else a new one put there.
pub fn reusable<'a>(
    slot: &'a mut Option<SparseLdlt>,
    pattern: &SymmetricPattern,
) -> Result<&'a mut SparseLdlt, SolveError> {
    if slot
        .as_ref()
        .is_some_and(|l| l.pattern().raw() == pattern.raw())
    {
        return Ok(slot.as_mut().expect("checked above"));
    }
    Ok(slot.insert(SparseLdlt::new(pattern.clone())?))
}
