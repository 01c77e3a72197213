//! foldmat: fold a periodic origami crease pattern with a discrete-shell simulation and
//! homogenize the folded cell into a Kirchhoff-plate stiffness K = [\[A, B\], \[B^T, D\]].
//!
//! See `DESIGN.md` (shared) and the README for the conventions; the method is that of the
//! origami-homogenization paper, whose equation numbers the rustdoc cites.

// Index loops over small fixed-size matrices read like the formulas they implement.
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is the deliberate NaN-rejecting form of a positivity check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod analysis;
pub mod app;
pub mod exchange;
pub mod fold;
pub mod homogenize;
pub mod kept;
pub mod library;
pub mod log;
pub mod mesh;
pub mod pattern;
pub mod pipeline;
pub mod sheet;
pub mod shell;
pub mod solve;
pub mod state;
pub mod stiffness;
pub mod worker;

pub use pattern::{Lattice, Material};
pub use stiffness::PlateStiffness;
