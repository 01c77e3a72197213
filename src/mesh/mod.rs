//! Periodic conforming meshes of a unit cell (DESIGN §3).
//!
//! - [`torus`]: the torus mesh with lattice offsets, edges, bending and hinge stencils.
//! - [`cdt`]: constrained Delaunay meshing of a pattern (creases as constraints, matched boundary).
//! - [`obj`]: tiling into plain meshes and OBJ export.

pub mod cdt;
pub mod obj;
pub mod record;
pub mod sizing;
pub mod symmetric;
pub mod torus;

pub use cdt::{
    DEFAULT_MAX_VERTICES, MeshQuality, MeshingError, estimate_vertices, mesh_pattern,
    mesh_pattern_within,
};

pub use torus::{
    BendingStencil, Corner, CreaseTag, EdgeSide, HingeStencil, MeshEdge, PeriodicMesh,
};

/// Problems building or checking a periodic mesh.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} refers to a vertex index out of range")]
    BadVertexIndex { triangle: usize },
    /// A triangle has zero or negative rest area (degenerate or clockwise).
    #[error("triangle {triangle} is degenerate or clockwise (rest area {area:.3e} m^2)")]
    DegenerateTriangle { triangle: usize, area: f64 },
    /// An edge joins a vertex to its own periodic copy: the mesh is too coarse for the cell.
    #[error(
        "triangle {triangle} has an edge from vertex {vertex} to its own periodic copy; refine the mesh"
    )]
    SelfPeriodicEdge { triangle: usize, vertex: u32 },
    /// An edge is not shared by exactly two triangles, so the cell is not a closed torus.
    #[error(
        "edge between vertices {vertices:?} has {triangles} triangle(s), expected 2 (the periodic boundary does not match)"
    )]
    NonManifoldEdge {
        vertices: [u32; 2],
        triangles: usize,
    },
    /// A crease segment does not coincide with a mesh edge.
    #[error("crease segment between vertices {vertices:?} is not an edge of the mesh")]
    CreaseEdgeMissing { vertices: [u32; 2] },
    /// The mesh has no vertices or no triangles.
    #[error("the mesh is empty ({vertices} vertices, {triangles} triangles)")]
    Empty { vertices: usize, triangles: usize },
    /// A stored mesh is out of range: a non-finite or far-away rest position, a lattice offset
    /// beyond the neighbouring cells, a bad lattice, or more vertices than a file may hold.
    #[error("{0}")]
    OutOfRange(String),
    /// A regular mesh needs at least 2 x 2 cells.
    #[error("a regular mesh needs at least 2 x 2 quads, got {nu} x {nv}")]
    TooCoarse { nu: usize, nv: usize },
}
