//! The periodic cell as a closed (torus) triangle mesh with per-corner lattice offsets
//! (DESIGN §3).
//!
//! A corner is `(vertex, offset)`; its rest position is `X_v + i a + j b` and its deformed
//! position `x_v + i t_a + j t_b`. Every edge has exactly two triangles, so every triangle has
//! its three bending flaps and periodicity needs no special cases.

// FxHash: the keys are small integers and lattice cells, no adversarial input (the uniform
// 21k-vertex Miura meshed in 2.95 s with SipHash, 1.78 s with FxHash).
use rustc_hash::FxHashMap as HashMap;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::MeshError;
use crate::pattern::{Assignment, Lattice};

/// One corner of a triangle: a master vertex and the lattice offset (i, j) of the copy used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Corner {
    /// Master vertex index.
    pub vertex: u32,
    /// Lattice offset (i, j): the corner sits at `X_v + i a + j b`.
    pub offset: [i32; 2],
}

impl Corner {
    /// Corner of vertex `vertex` at lattice offset `offset`.
    pub fn new(vertex: u32, offset: [i32; 2]) -> Self {
        Self { vertex, offset }
    }

    /// The same corner translated by a lattice offset.
    pub fn shifted(self, by: [i32; 2]) -> Self {
        Self {
            vertex: self.vertex,
            offset: [self.offset[0] + by[0], self.offset[1] + by[1]],
        }
    }
}

/// Crease tag of a mesh edge: which crease of the pattern it belongs to and its assignment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct CreaseTag {
    /// Index of the crease in the pattern's crease list.
    pub crease: u32,
    /// Mountain or valley.
    pub assignment: Assignment,
}

/// A triangle's side of an edge: triangle index and local edge index `k` (the edge opposite
/// corner `k`, running from corner `k+1` to corner `k+2`, counter-clockwise).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct EdgeSide {
    /// Triangle index.
    pub triangle: u32,
    /// Local edge index in that triangle.
    pub local: u8,
}

/// An undirected edge of the torus mesh with its two triangles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeshEdge {
    /// End corners, in the lattice frame of `sides\[0\]`'s triangle, ordered counter-clockwise
    /// in that triangle.
    pub ends: [Corner; 2],
    /// The two triangles that share the edge; in `sides\[1\]` the edge runs the other way.
    pub sides: [EdgeSide; 2],
    /// Crease tag, if the edge lies on a crease.
    pub crease: Option<CreaseTag>,
}

/// Six corners of a bending stencil in the frame of its centre triangle.
///
/// Local order: corners 0, 1, 2 of the centre triangle (counter-clockwise at rest), then the
/// flap vertex opposite edge 0, 1, 2, where edge `i` runs from corner `i+1` to corner `i+2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BendingStencil {
    /// Centre triangle index.
    pub triangle: u32,
    /// The six corners, in the local order above.
    pub corners: [Corner; 6],
    /// Mesh edge index of edge 0, 1, 2 (to look up crease tags and rest angles).
    pub edges: [u32; 3],
}

/// Four corners of a hinge (dihedral) stencil in the frame of the edge's first triangle.
///
/// Local order: edge end 0, edge end 1, the opposite vertex of `sides\[0\]` (so 0, 1, 2 is
/// counter-clockwise at rest), the opposite vertex of `sides\[1\]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HingeStencil {
    /// Mesh edge index.
    pub edge: u32,
    /// The four corners, in the local order above.
    pub corners: [Corner; 4],
}

/// A periodic triangle mesh of a unit cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeriodicMesh {
    /// The lattice of the cell.
    pub lattice: Lattice,
    /// Rest (flat pattern) positions of the master vertices \[m\].
    pub rest_positions: Vec<DVec2>,
    /// Triangles as three corners, counter-clockwise at rest.
    pub triangles: Vec<[Corner; 3]>,
    /// Edges with adjacency and crease tags (derived from the triangles).
    #[serde(skip)]
    pub edges: Vec<MeshEdge>,
    /// For each triangle, its three mesh edges (edge `k` opposite corner `k`).
    #[serde(skip)]
    pub triangle_edges: Vec<[u32; 3]>,
    /// Per-crease hinge stiffness overrides kappa \[N m / (m rad)\], indexed by
    /// [`CreaseTag::crease`] (the pattern's `[[crease]] stiffness`); a missing or `None` entry
    /// means the material's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub crease_stiffness: Vec<Option<f64>>,
    /// The symmetry group (modulo the lattice) the mesh is invariant under, set by the
    /// symmetric mesher ([`crate::mesh::symmetric`]); not written to files.
    #[serde(skip)]
    pub symmetry: Option<crate::pattern::symmetry::SymmetryGroup>,
}

/// Key of an undirected torus edge: lower vertex first, the other end's offset relative to it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EdgeKey {
    lo: u32,
    hi: u32,
    rel: [i32; 2],
}

impl EdgeKey {
    /// Key of the edge between two corners, independent of order and of a common shift.
    pub fn new(p: Corner, q: Corner) -> Self {
        let (p, q) = if (p.vertex, p.offset) <= (q.vertex, q.offset) {
            (p, q)
        } else {
            (q, p)
        };
        Self {
            lo: p.vertex,
            hi: q.vertex,
            rel: [q.offset[0] - p.offset[0], q.offset[1] - p.offset[1]],
        }
    }
}

impl PeriodicMesh {
    /// Builds the torus mesh from rest positions and triangles, derives edges and adjacency,
    /// and tags crease edges (`creases`: pairs of corners along a crease, in any frame).
    ///
    /// Fails when a triangle is degenerate or clockwise, or an edge does not have exactly two
    /// triangles (the cell is not a closed torus).
    pub fn new(
        lattice: Lattice,
        rest_positions: Vec<DVec2>,
        triangles: Vec<[Corner; 3]>,
        creases: &[(Corner, Corner, CreaseTag)],
    ) -> Result<Self, MeshError> {
        let mut mesh = Self {
            lattice,
            rest_positions,
            triangles,
            edges: vec![],
            triangle_edges: vec![],
            crease_stiffness: vec![],
            symmetry: None,
        };
        mesh.rebuild_topology()?;
        let index = mesh.edge_index_map();
        for &(p, q, tag) in creases {
            let key = EdgeKey::new(p, q);
            let Some(&e) = index.get(&key) else {
                return Err(MeshError::CreaseEdgeMissing {
                    vertices: [p.vertex, q.vertex],
                });
            };
            mesh.edges[e as usize].crease = Some(tag);
        }
        Ok(mesh)
    }

    fn edge_index_map(&self) -> HashMap<EdgeKey, u32> {
        self.edges
            .iter()
            .enumerate()
            .map(|(i, e)| (EdgeKey::new(e.ends[0], e.ends[1]), i as u32))
            .collect()
    }

    /// Rest position of a corner: `X_v + i a + j b`.
    pub fn rest_corner(&self, c: Corner) -> DVec2 {
        self.rest_positions[c.vertex as usize] + self.lattice.offset(c.offset)
    }

    /// The hinge stiffness override of a crease \[N m / (m rad)\], if its pattern gave one.
    pub fn crease_stiffness_override(&self, crease: u32) -> Option<f64> {
        self.crease_stiffness
            .get(crease as usize)
            .copied()
            .flatten()
    }

    /// Number of master vertices.
    pub fn vertex_count(&self) -> usize {
        self.rest_positions.len()
    }

    /// Rest area of triangle `t` (positive for counter-clockwise).
    pub fn rest_area(&self, t: usize) -> f64 {
        let [p, q, r] = self.triangles[t].map(|c| self.rest_corner(c));
        0.5 * (q - p).perp_dot(r - p)
    }

    /// Recomputes edges and adjacency from the triangles (crease tags are kept where the edge
    /// survives). Called after deserialization.
    pub fn rebuild_topology(&mut self) -> Result<(), MeshError> {
        let old_tags: HashMap<EdgeKey, CreaseTag> = self
            .edges
            .iter()
            .filter_map(|e| e.crease.map(|t| (EdgeKey::new(e.ends[0], e.ends[1]), t)))
            .collect();
        let n = self.rest_positions.len() as u32;
        let mut map: HashMap<EdgeKey, u32> = HashMap::default();
        let mut edges: Vec<MeshEdge> = Vec::new();
        let mut half: Vec<Vec<EdgeSide>> = Vec::new();
        let mut triangle_edges = Vec::with_capacity(self.triangles.len());
        for (t, tri) in self.triangles.iter().enumerate() {
            if tri.iter().any(|c| c.vertex >= n) {
                return Err(MeshError::BadVertexIndex { triangle: t });
            }
            let area = self.rest_area(t);
            if !(area > 0.0) {
                return Err(MeshError::DegenerateTriangle { triangle: t, area });
            }
            let mut te = [0u32; 3];
            for k in 0..3 {
                let p = tri[(k + 1) % 3];
                let q = tri[(k + 2) % 3];
                if p.vertex == q.vertex {
                    return Err(MeshError::SelfPeriodicEdge {
                        triangle: t,
                        vertex: p.vertex,
                    });
                }
                let key = EdgeKey::new(p, q);
                let side = EdgeSide {
                    triangle: t as u32,
                    local: k as u8,
                };
                let e = *map.entry(key).or_insert_with(|| {
                    edges.push(MeshEdge {
                        ends: [p, q],
                        sides: [side, side],
                        crease: old_tags.get(&key).copied(),
                    });
                    half.push(Vec::new());
                    (edges.len() - 1) as u32
                });
                half[e as usize].push(side);
                te[k] = e;
            }
            triangle_edges.push(te);
        }
        for (e, sides) in half.iter().enumerate() {
            if sides.len() != 2 {
                let ends = edges[e].ends;
                return Err(MeshError::NonManifoldEdge {
                    vertices: [ends[0].vertex, ends[1].vertex],
                    triangles: sides.len(),
                });
            }
            edges[e].sides = [sides[0], sides[1]];
        }
        self.edges = edges;
        self.triangle_edges = triangle_edges;
        Ok(())
    }

    /// The corner of triangle `side.triangle` opposite edge `side.local`, shifted into the
    /// lattice frame in which that edge's first end (corner `local+2` of `side`'s triangle, the
    /// edge seen the other way) equals `anchor`.
    fn opposite_in_frame(&self, side: EdgeSide, anchor: Corner) -> Corner {
        let tri = self.triangles[side.triangle as usize];
        let k = side.local as usize;
        // In the other triangle the shared edge runs from corner k+1 to k+2; corner k+2 there is
        // the same vertex as `anchor`.
        let there = tri[(k + 2) % 3];
        debug_assert_eq!(there.vertex, anchor.vertex);
        let shift = [
            anchor.offset[0] - there.offset[0],
            anchor.offset[1] - there.offset[1],
        ];
        tri[k].shifted(shift)
    }

    /// Bending stencils, one per triangle (paper eq. 2).
    pub fn bending_stencils(&self) -> Vec<BendingStencil> {
        (0..self.triangles.len())
            .map(|t| {
                let tri = self.triangles[t];
                let edges = self.triangle_edges[t];
                let mut corners = [tri[0], tri[1], tri[2], tri[0], tri[0], tri[0]];
                for k in 0..3 {
                    let e = &self.edges[edges[k] as usize];
                    let other =
                        if e.sides[0].triangle as usize == t && e.sides[0].local as usize == k {
                            e.sides[1]
                        } else {
                            e.sides[0]
                        };
                    // Edge k of this triangle runs corner k+1 -> k+2; the flap sees it as
                    // k+2 -> k+1, so the flap's "second end" is our corner k+1.
                    corners[3 + k] = self.opposite_in_frame(other, tri[(k + 1) % 3]);
                }
                BendingStencil {
                    triangle: t as u32,
                    corners,
                    edges,
                }
            })
            .collect()
    }

    /// Hinge stencils of the edges selected by `filter` (e.g. crease edges).
    pub fn hinge_stencils(&self, filter: impl Fn(&MeshEdge) -> bool) -> Vec<HingeStencil> {
        self.edges
            .iter()
            .enumerate()
            .filter(|(_, e)| filter(e))
            .map(|(i, e)| {
                let s0 = e.sides[0];
                let tri = self.triangles[s0.triangle as usize];
                let k = s0.local as usize;
                let (p, q, r) = (tri[(k + 1) % 3], tri[(k + 2) % 3], tri[k]);
                let opp = self.opposite_in_frame(e.sides[1], p);
                HingeStencil {
                    edge: i as u32,
                    corners: [p, q, r, opp],
                }
            })
            .collect()
    }

    /// Crease edges (those with a crease tag), as indices.
    pub fn crease_edges(&self) -> Vec<u32> {
        (0..self.edges.len() as u32)
            .filter(|&e| self.edges[e as usize].crease.is_some())
            .collect()
    }

    /// A regular `nu x nv` lattice mesh of the cell, every quad split along the same diagonal
    /// (u+v direction): the mesh on which the paper's bending operator is exact.
    pub fn regular(lattice: Lattice, nu: usize, nv: usize) -> Result<Self, MeshError> {
        if nu < 2 || nv < 2 {
            return Err(MeshError::TooCoarse { nu, nv });
        }
        let mut rest = Vec::with_capacity(nu * nv);
        for j in 0..nv {
            for i in 0..nu {
                rest.push(
                    lattice.from_lattice(DVec2::new(i as f64 / nu as f64, j as f64 / nv as f64)),
                );
            }
        }
        let corner = |i: usize, j: usize| {
            Corner::new(
                (i % nu + (j % nv) * nu) as u32,
                [(i / nu) as i32, (j / nv) as i32],
            )
        };
        let mut tris = Vec::with_capacity(2 * nu * nv);
        for j in 0..nv {
            for i in 0..nu {
                let (c00, c10, c01, c11) = (
                    corner(i, j),
                    corner(i + 1, j),
                    corner(i, j + 1),
                    corner(i + 1, j + 1),
                );
                tris.push([c00, c10, c11]);
                tris.push([c00, c11, c01]);
            }
        }
        Self::new(lattice, rest, tris, &[])
    }
}
