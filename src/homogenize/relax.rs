//! Relaxation of a (reset) cell state to equilibrium with the tiling vectors free (DESIGN §6.2).

use crate::mesh::PeriodicMesh;
use crate::shell::Order;
use crate::shell::assembly::ElementError;
use crate::shell::config::CellConfig;
use crate::shell::dofs::Gauge;
use crate::shell::energy::{ShellEnergy, ShellSystem};
use crate::shell::objective::{ShellObjective, force_scale};
use crate::solve::{
    NewtonError, NewtonReport, NewtonSettings, Objective, SolveError, SparseLdlt, SymmetricPattern,
    newton,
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
    let (state, report, _) = relax_system(&mut system, scale, config, settings, ldlt)?;
    Ok((state, report, system.into_energy()))
}

/// Value and Hessian values (in the system's pattern order) that Newton assembled at the state
/// it returned.
#[derive(Clone, Debug)]
pub struct Assembled {
    /// Energy there \[J\].
    pub value: f64,
    /// Hessian values of the folding-gauge system there.
    pub hessian: Vec<f64>,
}

/// Minimizes the energy of a folding-gauge `system` from `config` with a symbolic factorization
/// `ldlt` of its pattern; the settings' gradient tolerance is relative to the force scale
/// `scale`. Returns the equilibrium, the Newton report and what Newton assembled there (the
/// Hessian a caller that needs it at the equilibrium need not assemble again): Newton's last
/// assembly is at the state it returns, so nothing is assembled here that is not used.
pub fn relax_system(
    system: &mut ShellSystem,
    scale: f64,
    config: CellConfig,
    settings: &NewtonSettings,
    ldlt: &mut SparseLdlt,
) -> Result<(CellConfig, NewtonReport, Option<Assembled>), NewtonError> {
    let settings = NewtonSettings {
        gradient_tolerance: settings.gradient_tolerance * scale,
        ..*settings
    };
    let mut objective = Recording {
        inner: ShellObjective { system },
        last: None,
    };
    let (state, report) = newton(&mut objective, config, ldlt, &settings)?;
    let last = objective
        .last
        .filter(|(at, _)| *at == state)
        .map(|(_, assembled)| assembled);
    Ok((state, report, last))
}

/// What [`relax_system`] returns for a flat `config` (every vertex at one height) that is
/// already in equilibrium, from one assembly and without a factorization: `None` for any
/// other state. A flat, stress-free cell is such a state, and its homogenization factors only
/// its Hessian's non-zero part (see [`SparseLdlt::sparser_of`]), so the full pattern's
/// symbolic analysis, which [`relax_system`] needs first, is never built for it.
pub fn flat_equilibrium(
    system: &mut ShellSystem,
    scale: f64,
    config: &CellConfig,
    settings: &NewtonSettings,
) -> Result<Option<(NewtonReport, Assembled)>, ElementError> {
    let z0 = config.positions.first().map_or(0.0, |p| p.z);
    if config.positions.iter().any(|p| p.z != z0) {
        return Ok(None);
    }
    equilibrium(system, scale, config, settings)
}

/// What [`relax_system`] returns for a `config` that is already in equilibrium (the gradient
/// within the tolerance), from one assembly and without a factorization: `None` otherwise,
/// at the cost of that assembly. A symmetric cell's fluctuations are solved in its symmetry
/// blocks ([`super::symmetric`]), so the full pattern's analysis is not needed for it either.
pub fn equilibrium(
    system: &mut ShellSystem,
    scale: f64,
    config: &CellConfig,
    settings: &NewtonSettings,
) -> Result<Option<(NewtonReport, Assembled)>, ElementError> {
    let mut grad = vec![0.0; system.dofs().len()];
    let mut hessian = vec![0.0; system.pattern().nnz()];
    let t = std::time::Instant::now();
    let value = system
        .evaluate(config, Order::Hessian, &mut grad, Some(&mut hessian))?
        .total();
    let gradient = grad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    if !(gradient <= settings.gradient_tolerance * scale) {
        return Ok(None);
    }
    let report = NewtonReport {
        value,
        gradient,
        assembly_s: t.elapsed().as_secs_f64(),
        ..NewtonReport::default()
    };
    Ok(Some((report, Assembled { value, hessian })))
}

/// A shell objective that keeps its last assembled derivatives and the state they are at.
struct Recording<'a> {
    inner: ShellObjective<'a>,
    last: Option<(CellConfig, Assembled)>,
}

impl Objective for Recording<'_> {
    type State = CellConfig;
    type Error = ElementError;

    fn pattern(&self) -> &SymmetricPattern {
        self.inner.pattern()
    }

    fn value(&mut self, state: &CellConfig) -> Result<f64, ElementError> {
        self.inner.value(state)
    }

    fn derivatives(
        &mut self,
        state: &CellConfig,
        grad: &mut [f64],
        hessian: &mut [f64],
    ) -> Result<f64, ElementError> {
        let value = self.inner.derivatives(state, grad, hessian)?;
        match &mut self.last {
            Some((at, a)) => {
                at.clone_from(state);
                a.value = value;
                a.hessian.copy_from_slice(hessian);
            }
            None => {
                let a = Assembled {
                    value,
                    hessian: hessian.to_vec(),
                };
                self.last = Some((state.clone(), a));
            }
        }
        Ok(value)
    }

    fn advance(&self, state: &CellConfig, dq: &[f64], step: f64) -> CellConfig {
        self.inner.advance(state, dq, step)
    }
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
