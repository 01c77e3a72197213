//! Gauge-fixed degrees of freedom and the corner -> DOF map (DESIGN §3).
//!
//! The full unknowns are `q = (x_1..x_n, t_a, t_b)`; a corner position is
//! `x_v + i t_a + j t_b`, linear in `q`. Two gauges remove what the energy cannot see:
//! - [`Gauge::Folding`]: vertex 0 fixed, `t_a = alpha (a_hat, 0)` (level and parallel to the
//!   flat lattice vector `a`), `t_b = (b_x, b_y, 0)`: 3(n-1) + 3 unknowns.
//! - [`Gauge::Fluctuation`]: tiling vectors fixed (set by the macro field), one vertex pinned
//!   against periodic translation: 3(n-1) unknowns (DESIGN §6.4).
//!
//! With the mid-edge bending operator the edge unknowns (tilts of the mid-edge normals, one per
//! edge and a second one at a crease edge, [`CellConfig::edges`] slot `2e + side`) follow, one
//! reduced DOF per slot the energy uses, after the vertex and tiling unknowns. Rigid motions do
//! not move them, so neither gauge pins one; in homogenization they are periodic fluctuation
//! unknowns with no macro part.

use glam::DVec3;

use super::config::CellConfig;
use crate::mesh::{Corner, PeriodicMesh};

/// Which unknowns are free.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gauge {
    /// Vertex 0 fixed, tiling vectors level, `t_a` parallel to the lattice vector `a`.
    Folding,
    /// Tiling vectors fixed, vertex `pinned` fixed.
    Fluctuation {
        /// The pinned vertex.
        pinned: u32,
    },
    /// Every vertex free, no tiling unknowns: a finite (non-periodic) sheet whose rigid
    /// motions are held by its loads (see [`DofMap::plain`]).
    Free,
}

/// One contribution to a corner coordinate: `x_corner\[axis\] += coef * q\[dof\]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DofTerm {
    /// Reduced DOF index.
    pub dof: u32,
    /// Coefficient.
    pub coef: f64,
}

/// The map between the cell state and the reduced unknowns of a gauge.
#[derive(Clone, Debug)]
pub struct DofMap {
    gauge: Gauge,
    /// First reduced DOF of each vertex, or `None` when pinned.
    vertex_base: Vec<Option<u32>>,
    /// Reduced DOF of `alpha` (t_a = alpha * a_dir), Folding gauge only.
    ta_dof: Option<u32>,
    /// First reduced DOF of (t_b.x, t_b.y), Folding gauge only.
    tb_base: Option<u32>,
    /// Unit direction of the flat lattice vector a (z = 0).
    a_dir: DVec3,
    /// Reduced DOF of each edge-unknown slot, `None` when the energy does not use it (empty
    /// without edge unknowns).
    edge_slots: Vec<Option<u32>>,
    /// The first edge unknown: edge unknowns follow every vertex and tiling unknown.
    first_edge_dof: usize,
    len: usize,
}

impl DofMap {
    /// The DOF map of `gauge` for a mesh, without edge unknowns.
    pub fn new(mesh: &PeriodicMesh, gauge: Gauge) -> Self {
        Self::with_edges(mesh, gauge, &[])
    }

    /// The DOF map of `gauge` with a reduced DOF for every edge-unknown slot marked in `used`
    /// (length 2 x edges, or empty for none).
    pub fn with_edges(mesh: &PeriodicMesh, gauge: Gauge, used: &[bool]) -> Self {
        let a = mesh.lattice.a.normalize();
        Self::build(mesh.vertex_count(), DVec3::new(a.x, a.y, 0.0), gauge, used)
    }

    /// The DOF map of a plain (non-periodic) mesh of `vertices` vertices, all free
    /// ([`Gauge::Free`]), with a reduced DOF for every edge-unknown slot marked in `used`. Its
    /// corners are `(vertex, offset (0, 0))`; no vertex is pinned, so the energy's rigid
    /// motions must be held by something else (the loads of a finite sheet).
    pub fn plain(vertices: usize, used: &[bool]) -> Self {
        Self::build(vertices, DVec3::X, Gauge::Free, used)
    }

    fn build(n: usize, a_dir: DVec3, gauge: Gauge, used: &[bool]) -> Self {
        let pinned = match gauge {
            Gauge::Folding => 0,
            Gauge::Fluctuation { pinned } => pinned as usize,
            Gauge::Free => usize::MAX,
        };
        let mut next = 0u32;
        let vertex_base = (0..n)
            .map(|v| {
                if v == pinned {
                    None
                } else {
                    next += 3;
                    Some(next - 3)
                }
            })
            .collect();
        let (ta_dof, tb_base) = match gauge {
            Gauge::Folding => {
                let ta = next;
                next += 3;
                (Some(ta), Some(ta + 1))
            }
            Gauge::Fluctuation { .. } | Gauge::Free => (None, None),
        };
        let first_edge_dof = next as usize;
        let edge_slots = used
            .iter()
            .map(|&u| {
                u.then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect();
        Self {
            gauge,
            vertex_base,
            ta_dof,
            tb_base,
            a_dir,
            edge_slots,
            first_edge_dof,
            len: next as usize,
        }
    }

    /// Reduced DOF of an edge-unknown slot, `None` when it is not an unknown.
    pub fn edge_dof(&self, slot: u32) -> Option<u32> {
        self.edge_slots.get(slot as usize).copied().flatten()
    }

    /// Number of edge-unknown slots (2 x edges with edge unknowns, else 0).
    pub fn edge_slot_count(&self) -> usize {
        self.edge_slots.len()
    }

    /// Whether reduced DOF `d` is an edge unknown (massless in the crease-mode eigenproblem).
    pub fn is_edge_dof(&self, d: usize) -> bool {
        d >= self.first_edge_dof && d < self.len
    }

    /// The gauge.
    pub fn gauge(&self) -> Gauge {
        self.gauge
    }

    /// Number of reduced unknowns.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when there are no unknowns.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// First reduced DOF of a vertex, `None` when pinned.
    pub fn vertex_dof(&self, v: u32) -> Option<u32> {
        self.vertex_base[v as usize]
    }

    /// Reduced DOFs of the tiling vectors, `(alpha, t_b.x, t_b.y)`, in the folding gauge.
    pub fn tiling_dofs(&self) -> Option<[u32; 3]> {
        Some([self.ta_dof?, self.tb_base?, self.tb_base? + 1])
    }

    /// The terms of coordinate `axis` (0, 1, 2) of a corner: at most three.
    pub fn corner_terms(&self, c: Corner, axis: usize) -> ([DofTerm; 3], usize) {
        let mut terms = [DofTerm { dof: 0, coef: 0.0 }; 3];
        let mut k = 0;
        if let Some(base) = self.vertex_base[c.vertex as usize] {
            terms[k] = DofTerm {
                dof: base + axis as u32,
                coef: 1.0,
            };
            k += 1;
        }
        let [i, j] = c.offset;
        if let Some(ta) = self.ta_dof
            && i != 0
            && self.a_dir[axis] != 0.0
        {
            terms[k] = DofTerm {
                dof: ta,
                coef: i as f64 * self.a_dir[axis],
            };
            k += 1;
        }
        if let Some(tb) = self.tb_base
            && j != 0
            && axis < 2
        {
            terms[k] = DofTerm {
                dof: tb + axis as u32,
                coef: j as f64,
            };
            k += 1;
        }
        (terms, k)
    }

    /// Applies `config += step * dq` in the reduced unknowns.
    pub fn apply(&self, config: &mut CellConfig, dq: &[f64], step: f64) {
        for (v, base) in self.vertex_base.iter().enumerate() {
            if let Some(b) = *base {
                let b = b as usize;
                config.positions[v] += step * DVec3::new(dq[b], dq[b + 1], dq[b + 2]);
            }
        }
        if let (Some(ta), Some(tb)) = (self.ta_dof, self.tb_base) {
            config.ta += step * dq[ta as usize] * self.a_dir;
            config.tb += step * DVec3::new(dq[tb as usize], dq[tb as usize + 1], 0.0);
        }
        if !self.edge_slots.is_empty() {
            config.edges.resize(self.edge_slots.len(), 0.0);
            for (slot, d) in self.edge_slots.iter().enumerate() {
                if let Some(d) = d {
                    config.edges[slot] += step * dq[*d as usize];
                }
            }
        }
    }

    /// Reduced gradient from a per-vertex gradient and the gradients with respect to t_a, t_b
    /// (chain rule through the gauge).
    pub fn reduce_gradient(&self, vertex_grad: &[DVec3], ga: DVec3, gb: DVec3, out: &mut [f64]) {
        out.fill(0.0);
        for (v, base) in self.vertex_base.iter().enumerate() {
            if let Some(b) = *base {
                let b = b as usize;
                out[b..b + 3].copy_from_slice(&vertex_grad[v].to_array());
            }
        }
        if let (Some(ta), Some(tb)) = (self.ta_dof, self.tb_base) {
            out[ta as usize] = ga.dot(self.a_dir);
            out[tb as usize] = gb.x;
            out[tb as usize + 1] = gb.y;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The edge unknowns are exactly the DOFs `edge_dof` hands out, whichever slots are used,
    /// in every gauge; nothing past the last unknown is one.
    #[test]
    fn the_edge_unknowns_are_the_ones_the_slots_map_to() {
        let used = [true, false, true, true, false, false, true];
        for (map, vertices) in [
            (DofMap::plain(5, &used), 5),
            (DofMap::build(5, DVec3::X, Gauge::Folding, &used), 5),
            (
                DofMap::build(5, DVec3::X, Gauge::Fluctuation { pinned: 2 }, &used),
                5,
            ),
            (DofMap::plain(4, &[]), 4),
        ] {
            let from_slots: Vec<usize> = (0..map.edge_slot_count() as u32)
                .filter_map(|s| map.edge_dof(s))
                .map(|d| d as usize)
                .collect();
            let flagged: Vec<usize> = (0..map.len() + 3).filter(|&d| map.is_edge_dof(d)).collect();
            assert_eq!(flagged, from_slots);
            let vertex_unknowns = (0..vertices as u32)
                .filter_map(|v| map.vertex_dof(v))
                .count()
                * 3;
            let tiling = map.tiling_dofs().map_or(0, |t| t.len());
            assert_eq!(map.len(), vertex_unknowns + tiling + from_slots.len());
        }
    }
}
