//! Edge adjacency of a plain (non-periodic) triangle mesh: which edges are shared, which lie on
//! the free boundary, and the flap vertex of every interior edge (the bending stencils of
//! [`crate::shell::bending`] and [`crate::shell::midedge`] on a finite sheet).

use std::collections::HashMap;

use super::SheetError;

/// One side of an edge: the triangle and its local edge `k` (opposite corner `k`, running from
/// corner `k+1` to corner `k+2`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Side {
    /// Triangle index.
    pub triangle: u32,
    /// Local edge index in that triangle.
    pub local: u8,
}

/// Edges of a plain mesh with their one or two triangles.
#[derive(Clone, Debug)]
pub struct Topology {
    /// End vertices of each edge, as ordered in its first side's triangle.
    pub ends: Vec<[u32; 2]>,
    /// The first side of each edge, and the second one unless the edge is on the boundary.
    pub sides: Vec<(Side, Option<Side>)>,
    /// For each triangle, the edge opposite each corner.
    pub triangle_edges: Vec<[u32; 3]>,
}

impl Topology {
    /// Builds the edge adjacency of `triangles` (vertex indices, counter-clockwise at rest).
    ///
    /// Fails with [`SheetError::NonManifold`] when an edge has more than two triangles or two
    /// triangles that run it the same way (inconsistent orientation).
    pub fn new(triangles: &[[u32; 3]]) -> Result<Self, SheetError> {
        let mut index: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * triangles.len() / 2);
        let mut ends = Vec::new();
        let mut sides: Vec<(Side, Option<Side>)> = Vec::new();
        let mut triangle_edges = Vec::with_capacity(triangles.len());
        for (t, tri) in triangles.iter().enumerate() {
            let mut te = [0u32; 3];
            for k in 0..3 {
                let (p, q) = (tri[(k + 1) % 3], tri[(k + 2) % 3]);
                let key = (p.min(q), p.max(q));
                let side = Side {
                    triangle: t as u32,
                    local: k as u8,
                };
                let e = match index.get(&key) {
                    Some(&e) => {
                        let (first, second) = &mut sides[e as usize];
                        let [a, _] = ends[e as usize];
                        if second.is_some() || a == p || first.triangle == t as u32 {
                            return Err(SheetError::NonManifold { vertices: [p, q] });
                        }
                        *second = Some(side);
                        e
                    }
                    None => {
                        let e = ends.len() as u32;
                        index.insert(key, e);
                        ends.push([p, q]);
                        sides.push((side, None));
                        e
                    }
                };
                te[k] = e;
            }
            triangle_edges.push(te);
        }
        Ok(Self {
            ends,
            sides,
            triangle_edges,
        })
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.ends.len()
    }

    /// True when edge `e` has one triangle only (free boundary).
    pub fn is_boundary(&self, e: u32) -> bool {
        self.sides[e as usize].1.is_none()
    }

    /// The vertex across local edge `k` of triangle `t` (the flap of its bending stencil), or
    /// `None` on the boundary.
    pub fn flap(&self, triangles: &[[u32; 3]], t: u32, k: usize) -> Option<u32> {
        let e = self.triangle_edges[t as usize][k] as usize;
        let (a, b) = self.sides[e];
        let other = if a.triangle == t { b? } else { a };
        Some(triangles[other.triangle as usize][other.local as usize])
    }

    /// Which side (0 first, 1 second) of its edge local edge `k` of triangle `t` is.
    pub fn side_index(&self, t: u32, k: usize) -> usize {
        let e = self.triangle_edges[t as usize][k] as usize;
        let (a, _) = self.sides[e];
        if a.triangle == t && a.local as usize == k {
            0
        } else {
            1
        }
    }
}
