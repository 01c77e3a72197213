//! Discrete shell energy (DESIGN §4, paper Sec. 4.1): element kernels, assembly, and the shared
//! finite-difference checker.
//!
//! Every kernel is rest data plus a function of the current corner positions that returns a
//! [`LocalEval`] in the kernel's own local DOF order (written in its doc comment): corner `k`
//! occupies entries `3k..3k+3` (x, y, z).

/// What a kernel evaluation should compute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Order {
    /// Energy only.
    Energy,
    /// Energy and gradient.
    Gradient,
    /// Energy, gradient and Hessian.
    Hessian,
}

/// Element Hessian projection for Newton steps (never on in derivative tests or for K).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Projection {
    /// Exact Hessian.
    #[default]
    None,
    /// Negative eigenvalues clamped to zero.
    Clamp,
    /// Negative eigenvalues replaced by their absolute value.
    Abs,
}

/// Energy \[J\], gradient \[J/m\] and Hessian \[J/m^2\] of one element in its local DOF order.
/// Entries not asked for (see [`Order`]) are zero.
#[derive(Clone, Copy, Debug)]
pub struct LocalEval<const N: usize> {
    /// Element energy.
    pub energy: f64,
    /// Gradient with respect to the local DOFs.
    pub gradient: [f64; N],
    /// Hessian with respect to the local DOFs (symmetric).
    pub hessian: [[f64; N]; N],
}

impl<const N: usize> LocalEval<N> {
    /// All zeros.
    pub fn zero() -> Self {
        Self {
            energy: 0.0,
            gradient: [0.0; N],
            hessian: [[0.0; N]; N],
        }
    }
}

pub mod assembly;
pub mod bending;
pub mod config;
pub mod dihedral;
pub mod dofs;
pub mod energy;
pub mod error;
pub mod fd_check;
pub mod hinge;
pub mod membrane;
pub mod midedge;
pub mod midedge_hinge;
pub mod objective;
pub mod projection;
#[cfg(test)]
mod tests;

pub use error::ShellError;
#[cfg(test)]
mod system_tests;
