//! What the load solver needs of a finite-sheet model (native tiles or homogenized plate): its
//! unknowns, reference state, lumped vertex weights and an element assembly into a fixed
//! triplet list.

use crate::shell::Order;
use crate::shell::assembly::ElementError;
use crate::shell::config::CellConfig;
use crate::shell::dofs::DofMap;
use crate::solve::CliqueList;

/// A finite sheet's elastic energy over plain (non-periodic) unknowns.
pub trait SheetModel {
    /// The unknowns: every vertex, and the mid-edge tilts the energy uses ([`DofMap::plain`]).
    fn dofs(&self) -> &DofMap;
    /// The unloaded reference state (vertex positions, zero tiling vectors, edge tilts).
    fn reference(&self) -> &CellConfig;
    /// Triangles (vertex indices), for output and rendering.
    fn triangles(&self) -> &[[u32; 3]];
    /// Lumped rest area of each vertex \[m^2\]: the weights of region averages.
    fn vertex_weights(&self) -> &[f64];
    /// The cliques of the model's triplets (each element's unique unknowns), in triplet
    /// order.
    fn cliques(&self) -> CliqueList;
    /// Number of triplets the model writes (`0..triplet_count()`).
    fn triplet_count(&self) -> usize;
    /// Elastic energy \[J\]; per `order` adds the reduced gradient into `grad` and writes the
    /// Hessian triplets into `trip`.
    fn evaluate(
        &self,
        config: &CellConfig,
        order: Order,
        grad: &mut [f64],
        trip: &mut [f64],
    ) -> Result<f64, ElementError>;
}
