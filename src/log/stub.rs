//! The logger without the `rerun` feature: the same API, logging nothing.

use std::path::Path;

use super::LogError;
use crate::analysis::Profiles;
use crate::fold::FoldStep;
use crate::mesh::PeriodicMesh;
use crate::pattern::Pattern;
use crate::shell::config::CellConfig;
use crate::shell::membrane::MembraneRest;
use crate::stiffness::PlateStiffness;

/// Logs nothing: foldmat was built without the `rerun` feature. The constructors fail with
/// [`LogError::NotBuilt`]; [`RunLogger::disabled`] gives a logger whose calls do nothing.
#[derive(Debug, Default)]
pub struct RunLogger {
    _private: (),
}

impl RunLogger {
    /// A logger that logs nothing.
    pub fn disabled() -> Self {
        Self::default()
    }

    /// Fails: built without the `rerun` feature.
    pub fn to_file(_path: &Path) -> Result<Self, LogError> {
        Err(LogError::NotBuilt)
    }

    /// Fails: built without the `rerun` feature.
    pub fn connect(_addr: Option<&str>) -> Result<Self, LogError> {
        Err(LogError::NotBuilt)
    }

    /// Always false.
    pub fn is_enabled(&self) -> bool {
        false
    }

    /// Always `None` (nothing was tried).
    pub fn error(&self) -> Option<&str> {
        None
    }

    /// Does nothing.
    pub fn set_recording_name(&mut self, _name: &str) {}

    /// Does nothing.
    pub fn log_pattern(&mut self, _pattern: &Pattern) {}

    /// Does nothing.
    pub fn log_step(
        &mut self,
        _step: &FoldStep,
        _mesh: &PeriodicMesh,
        _config: &CellConfig,
        _membrane_rest: &[MembraneRest],
    ) {
    }

    /// Does nothing.
    pub fn log_analysis(&mut self, _step: usize, _profiles: &Profiles, _k: &PlateStiffness) {}

    /// Does nothing.
    pub fn log_sweep_point(
        &mut self,
        _param: &str,
        _value: f64,
        _profiles: &Profiles,
        _k: &PlateStiffness,
    ) {
    }

    /// Does nothing.
    pub fn log_sweep_failure(&mut self, _param: &str, _value: f64, _error: &str) {}

    /// Does nothing.
    pub fn finish(self) {}

    /// Does nothing; `Ok`.
    pub fn finish_status(self) -> Result<(), String> {
        Ok(())
    }
}
