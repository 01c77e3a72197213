//! The symmetry of folded states on a symmetric mesh: the projection of a state onto the
//! symmetric subspace, its distance from it, and the action on crease-edge vectors.
//!
//! On a mesh invariant under the group `G / L` ([`crate::mesh::symmetric::vertex_maps`]) an
//! element `g` maps vertex `v` to `pi(v)` with `g(X_v) = X_pi(v) + o_v . (a, b)` (a lattice
//! offset `o_v`). A folded state `(x, t_a, t_b)` is symmetric under `g` when a 3D isometry
//! `S(y) = Q y + d` with `Q = diag(q, 1)` (an in-plane rotation or a reflection in a vertical
//! plane: M/V kept, so +z stays +z) maps it onto itself:
//!
//! ```text
//! x_pi(v) + o_v . T = Q x_v + d   for every v,      Q T = T N,
//! ```
//!
//! with `T = [t_a t_b]` and `N` the integer lattice matrix of `g`'s linear part
//! (`m [a b] = [a b] N`). The folded lattice need not be the flat one, so `q` is the nearest
//! orthogonal matrix (of `m`'s handedness) to `T N T^-1`, and `d` the mean of
//! `x_pi(v) + o_v . T - Q x_v`. The projection averages the images
//! `Q^-1 (x_pi(v) + o_v . T - d)` and `Q^-1 T N` over the group, then restores the folding
//! gauge (vertex 0 at its flat position, `t_a` along `a`).

use std::sync::Arc;

use glam::{DMat2, DMat3, DVec2, DVec3};

use crate::kept::Kept;
use crate::mesh::PeriodicMesh;
use crate::mesh::symmetric::vertex_maps;
use crate::mesh::torus::EdgeKey;
use crate::pattern::symmetry::SymmetryGroup;
use crate::shell::config::CellConfig;

/// One group element acting on a mesh.
#[derive(Clone, Debug)]
struct ElementAction {
    perm: Vec<u32>,
    offsets: Vec<[i32; 2]>,
    /// Lattice matrix N (columns: images of a and b in lattice coordinates).
    n: DMat2,
    reverses: bool,
    /// Image of each crease edge (position in the crease-edge list).
    crease_perm: Vec<usize>,
}

/// The group acting on the states of one symmetric mesh.
#[derive(Clone, Debug)]
pub struct StateSymmetry {
    actions: Vec<ElementAction>,
    flat_x0: DVec3,
    a_dir: DVec2,
}

/// The nearest orthogonal 2x2 matrix to `m` with determinant +1 (`reflect` false) or -1.
fn nearest_orthogonal(m: DMat2, reflect: bool) -> DMat2 {
    let (a, b, c, d) = (m.x_axis.x, m.y_axis.x, m.x_axis.y, m.y_axis.y);
    if reflect {
        // [[cos, sin], [sin, -cos]] maximizing the trace of R^T M.
        let t = (b + c).atan2(a - d);
        let (s, co) = t.sin_cos();
        DMat2::from_cols(DVec2::new(co, s), DVec2::new(s, -co))
    } else {
        DMat2::from_angle((c - b).atan2(a + d))
    }
}

fn lift(q: DMat2) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(q.x_axis.x, q.x_axis.y, 0.0),
        DVec3::new(q.y_axis.x, q.y_axis.y, 0.0),
        DVec3::Z,
    )
}

/// What a mesh's group action depends on, compared whole: the mesh's lattice, rest positions,
/// triangles and crease edges (with their assignments) and the group.
#[derive(PartialEq)]
pub(crate) struct MeshKey {
    lattice: crate::pattern::lattice::Lattice,
    rest_positions: Vec<DVec2>,
    triangles: Vec<[crate::mesh::Corner; 3]>,
    creases: Vec<(usize, crate::mesh::torus::CreaseTag)>,
    group: SymmetryGroup,
}

impl MeshKey {
    /// The key of `mesh` under `group`.
    pub(crate) fn of(mesh: &PeriodicMesh, group: &SymmetryGroup) -> Self {
        Self {
            lattice: mesh.lattice,
            rest_positions: mesh.rest_positions.clone(),
            triangles: mesh.triangles.clone(),
            creases: (mesh.edges.iter().enumerate())
                .filter_map(|(e, edge)| edge.crease.map(|tag| (e, tag)))
                .collect(),
            group: group.clone(),
        }
    }
}

/// The kept actions (two meshes'), by mesh and crease-edge list.
static ACTIONS: Kept<(MeshKey, Vec<u32>), StateSymmetry> = Kept::new(2);

impl StateSymmetry {
    /// [`StateSymmetry::new`], kept for the mesh's later folds and homogenizations (a fold
    /// and the homogenization of its states act with one group on one mesh: mapping every
    /// vertex and checking every triangle's image took 0.08 s at 21k vertices, each time, in
    /// a slow phase of the 2-core machine).
    pub fn kept(
        mesh: &PeriodicMesh,
        group: &SymmetryGroup,
        crease_edges: &[u32],
    ) -> Result<Arc<Self>, String> {
        let key = (MeshKey::of(mesh, group), crease_edges.to_vec());
        ACTIONS.get_or_try_insert(key, || Self::new(mesh, group, crease_edges))
    }

    /// The action of `group` on `mesh`; `crease_edges` is the fold system's crease-edge list
    /// (mesh edge indices). Fails when the mesh is not invariant under the group.
    pub fn new(
        mesh: &PeriodicMesh,
        group: &SymmetryGroup,
        crease_edges: &[u32],
    ) -> Result<Self, String> {
        let maps = vertex_maps(mesh, group)?;
        let lat = mesh.lattice;
        let basis = DMat2::from_cols(lat.a, lat.b);
        let binv = basis.inverse();
        let pos_of: std::collections::HashMap<u32, usize> = crease_edges
            .iter()
            .enumerate()
            .map(|(i, &e)| (e, i))
            .collect();
        let edge_of: std::collections::HashMap<EdgeKey, u32> = mesh
            .edges
            .iter()
            .enumerate()
            .map(|(i, e)| (EdgeKey::new(e.ends[0], e.ends[1]), i as u32))
            .collect();
        let mut actions = Vec::with_capacity(group.order());
        for (g, perm) in group.elements.iter().zip(maps) {
            let offsets: Vec<[i32; 2]> = mesh
                .rest_positions
                .iter()
                .zip(&perm)
                .map(|(x, &w)| {
                    let d = lat.to_lattice(g.apply(*x) - mesh.rest_positions[w as usize]);
                    [d.x.round() as i32, d.y.round() as i32]
                })
                .collect();
            let n = binv * g.m * basis;
            let n = DMat2::from_cols(n.x_axis.round(), n.y_axis.round());
            let image = |c: crate::mesh::Corner| {
                let y = g.apply(mesh.rest_corner(c));
                let w = perm[c.vertex as usize];
                let d = lat.to_lattice(y - mesh.rest_positions[w as usize]);
                crate::mesh::Corner::new(w, [d.x.round() as i32, d.y.round() as i32])
            };
            let mut crease_perm = Vec::with_capacity(crease_edges.len());
            for &e in crease_edges {
                let ed = mesh.edges[e as usize];
                let key = EdgeKey::new(image(ed.ends[0]), image(ed.ends[1]));
                let j = edge_of
                    .get(&key)
                    .and_then(|f| pos_of.get(f))
                    .ok_or_else(|| format!("crease edge {e} maps onto no crease edge"))?;
                crease_perm.push(*j);
            }
            actions.push(ElementAction {
                perm,
                offsets,
                n,
                reverses: g.reverses(),
                crease_perm,
            });
        }
        let a_dir = lat.a.normalize();
        Ok(Self {
            actions,
            flat_x0: DVec3::new(mesh.rest_positions[0].x, mesh.rest_positions[0].y, 0.0),
            a_dir,
        })
    }

    /// Order of the group.
    pub fn order(&self) -> usize {
        self.actions.len()
    }

    /// The 3D isometry (Q, d) of element `k` that best maps `x` onto itself.
    fn isometry(&self, k: usize, x: &CellConfig) -> (DMat3, DVec3, DMat2) {
        let act = &self.actions[k];
        let t2 = DMat2::from_cols(x.ta.truncate(), x.tb.truncate());
        let q = nearest_orthogonal(t2 * act.n * t2.inverse(), act.reverses);
        let q3 = lift(q);
        let nv = x.positions.len();
        let mut d = DVec3::ZERO;
        for v in 0..nv {
            let o = act.offsets[v];
            let img = x.positions[act.perm[v] as usize] + o[0] as f64 * x.ta + o[1] as f64 * x.tb;
            d += img - q3 * x.positions[v];
        }
        (q3, d / nv as f64, q)
    }

    /// Vertex permutation of element `k`: it maps vertex `v` onto `perm[v]` (plus a lattice
    /// offset).
    pub(crate) fn vertex_perm(&self, k: usize) -> &[u32] {
        &self.actions[k].perm
    }

    /// Whether element `k` reverses orientation (a reflection or glide).
    pub(crate) fn reverses(&self, k: usize) -> bool {
        self.actions[k].reverses
    }

    /// The image of a corner under element `k`: `g(X_v + o . (a, b)) = X_pi(v) + (o_v + N o) . (a, b)`.
    pub(crate) fn image_corner(&self, k: usize, c: crate::mesh::Corner) -> crate::mesh::Corner {
        let act = &self.actions[k];
        let o = act.offsets[c.vertex as usize];
        let (n1, n2) = (act.n.x_axis, act.n.y_axis);
        let (i, j) = (c.offset[0] as f64, c.offset[1] as f64);
        let shift = n1 * i + n2 * j;
        crate::mesh::Corner::new(
            act.perm[c.vertex as usize],
            [o[0] + shift.x.round() as i32, o[1] + shift.y.round() as i32],
        )
    }

    /// The linear part `Q` of the 3D isometry by which element `k` maps the state `x` onto
    /// itself (an in-plane rotation or a reflection in a vertical plane).
    pub(crate) fn linear_part(&self, k: usize, x: &CellConfig) -> DMat3 {
        self.isometry(k, x).0
    }

    /// The projection of `x` onto the symmetric states, in the folding gauge. Edge unknowns
    /// (mid-edge operator) are dropped: the fold's paper operator has none.
    pub fn symmetrize(&self, x: &CellConfig) -> CellConfig {
        let nv = x.positions.len();
        let mut pos = vec![DVec3::ZERO; nv];
        let (mut ta, mut tb) = (DVec3::ZERO, DVec3::ZERO);
        for (k, act) in self.actions.iter().enumerate() {
            let (q3, d, _) = self.isometry(k, x);
            let qi = q3.transpose();
            for (v, p) in pos.iter_mut().enumerate() {
                let o = act.offsets[v];
                let img =
                    x.positions[act.perm[v] as usize] + o[0] as f64 * x.ta + o[1] as f64 * x.tb;
                *p += qi * (img - d);
            }
            // Q^-1 T N.
            let (n1, n2) = (act.n.x_axis, act.n.y_axis);
            ta += qi * (n1.x * x.ta + n1.y * x.tb);
            tb += qi * (n2.x * x.ta + n2.y * x.tb);
        }
        let w = 1.0 / self.actions.len() as f64;
        let mut out = CellConfig {
            positions: pos.into_iter().map(|p| p * w).collect(),
            ta: ta * w,
            tb: tb * w,
            edges: Vec::new(),
        };
        // Gauge: t_a along a (a rotation about z), vertex 0 at its flat position.
        let ang = self
            .a_dir
            .perp_dot(out.ta.truncate())
            .atan2(self.a_dir.dot(out.ta.truncate()));
        let r = lift(DMat2::from_angle(-ang));
        for p in &mut out.positions {
            *p = r * *p;
        }
        out.ta = r * out.ta;
        out.tb = r * out.tb;
        out.ta.z = 0.0;
        out.tb.z = 0.0;
        let shift = self.flat_x0 - out.positions[0];
        for p in &mut out.positions {
            *p += shift;
        }
        out
    }

    /// Distance of `x` from the symmetric states: the largest vertex displacement between an
    /// image of `x` under a group element and `x` itself, over the group \[m\]
    /// (zero for a symmetric state, to round-off).
    pub fn asymmetry(&self, x: &CellConfig) -> f64 {
        let mut worst = 0.0f64;
        for (k, act) in self.actions.iter().enumerate() {
            let (q3, d, _) = self.isometry(k, x);
            for v in 0..x.positions.len() {
                let o = act.offsets[v];
                let img =
                    x.positions[act.perm[v] as usize] + o[0] as f64 * x.ta + o[1] as f64 * x.tb;
                worst = worst.max((img - (q3 * x.positions[v] + d)).length());
            }
            let (n1, n2) = (act.n.x_axis, act.n.y_axis);
            let ta = n1.x * x.ta + n1.y * x.tb;
            let tb = n2.x * x.ta + n2.y * x.tb;
            worst = worst
                .max((ta - q3 * x.ta).length())
                .max((tb - q3 * x.tb).length());
        }
        worst
    }

    /// The group average of a crease-edge vector (crease angles, a crease mode):
    /// `c_sym[e] = mean_g c[g(e)]`.
    pub fn symmetrize_crease(&self, c: &[f64]) -> Vec<f64> {
        let w = 1.0 / self.actions.len() as f64;
        (0..c.len())
            .map(|e| {
                w * self
                    .actions
                    .iter()
                    .map(|a| c[a.crease_perm[e]])
                    .sum::<f64>()
            })
            .collect()
    }

    /// The fraction of a crease-edge vector in the symmetric subspace, `|P c| / |c|` (1 for a
    /// symmetric vector, 0 for one that averages out).
    pub fn symmetric_fraction(&self, c: &[f64]) -> f64 {
        let p = self.symmetrize_crease(c);
        let n = c.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n == 0.0 {
            return 1.0;
        }
        p.iter().map(|x| x * x).sum::<f64>().sqrt() / n
    }
}

#[cfg(test)]
mod tests;
