//! The symmetry a generator claims for its crease pattern, and the check that a claimed
//! operation maps the crease set onto itself modulo the lattice with M/V preserved. The types
//! live in [`crate::pattern::symmetry`] (the mesher needs them); they are re-exported here.

pub use crate::pattern::symmetry::{
    Affine, Symmetry, SymmetryChecker, SymmetryError, SymmetryGroup, SymmetryOp, check_op,
    check_symmetry,
};
