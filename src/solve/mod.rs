//! Linear and nonlinear solvers: sparse LDL^T with a reused symbolic factorization, Newton with
//! a backtracking line search, shift-invert Lanczos for the smallest generalized eigenpairs.

pub mod analysis_cache;
#[cfg(test)]
pub(crate) mod bowl;
pub mod cliques;
pub mod eigen;
pub mod ldlt;
pub mod newton;
pub mod ordering;
pub mod tree_ldlt;
pub mod tree_solve;

pub use cliques::CliqueList;
pub use eigen::{
    EigenError, EigenPairs, EigenSettings, SturmCheck, smallest_eigenpairs,
    smallest_eigenpairs_with,
};
pub use ldlt::{Inertia, SparseLdlt, SparserLdlt, SymmetricPattern};
pub use newton::{NewtonError, NewtonReport, NewtonSettings, Objective, newton, newton_counted};
pub use ordering::{OrderingError, OrderingMethod};

/// Failures of the linear solvers.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// The symbolic analysis of the sparsity pattern failed.
    #[error("symbolic factorization failed: {0}")]
    Symbolic(String),
    /// The matrix has a zero pivot (it is singular, or needs pivoting).
    #[error("the matrix is singular (zero pivot: {0})")]
    ZeroPivot(String),
    /// The matrix holds NaN or infinite entries.
    #[error("the matrix holds NaN or infinite entries")]
    NonFinite,
    /// A solve was asked for before a successful factorization.
    #[error("solve called without a successful factorization")]
    NotFactored,
    /// The fill-reducing ordering could not be computed.
    #[error("fill-reducing ordering: {0}")]
    Ordering(#[from] OrderingError),
}
