//! The fluctuation solve in symmetry-adapted subspaces (DESIGN §6.4 with the pattern's group).
//!
//! # Formula
//!
//! On a mesh invariant under the group `G / L` ([`crate::fold::symmetric::StateSymmetry`]) an
//! element `g` maps vertex `v` onto `pi_g(v)` and a symmetric state onto itself by an isometry
//! with linear part `Q_g` (M/V kept, so `Q_g = diag(q_g, 1)`). A periodic fluctuation field `u`
//! transforms as `(g u)_{pi_g(v)} = Q_g u_v`, a mid-edge tilt as `(g phi)_{g(s)} = sigma_g(s)
//! phi_s` (`sigma = -1` where `g` maps a smooth edge's first side onto its image's second side,
//! whose unknown enters with the opposite sign; a crease side's own unknown keeps its sign). The
//! fluctuation Hessian commutes with this action, so for a subgroup `H` whose linear parts keep
//! every macro load `(eps, kappa)` an eigenvector, `q eps q^T = chi_k(g) eps` (`q = +-I` or a
//! reflection in the x or y axis: `chi = +1` on the normal loads and bendings, `det q` on the
//! shear and the twist), the right-hand side of load `k` lies in the subspace
//!
//! ```text
//! V_chi = { u : g u = chi(g) u for every g in H },    chi = chi_k,
//! ```
//!
//! and so does its fluctuation (Hamermesh, *Group Theory*, ch. 4; the same block
//! diagonalization as in symmetric structural analysis, Zingoni 2009). With a basis `C` of
//! `V_chi` (per orbit of the master vertices, the directions its stabilizer keeps:
//! `range(mean over stab(v) of chi(g) Q_g)`, carried to the orbit by `chi(g) Q_g`), the solve
//! is `(C^T H C) y = C^T f`, `u = C y`: a Galerkin solve that is exact, because the solution
//! lies in `span C`. The reduced matrix holds about `1/|H|` of the unknowns and its factor
//! `|H|^{-3/2}` of the work (nested dissection of a planar mesh), once per character the loads
//! span (one or two).
//!
//! The gauge: the system pins vertex 0. A basis vector `b` on the orbit of vertex 0 is used as
//! `b - 1 b_0` (a translation subtracted, which the Hessian does not see), and the directions
//! of the periodic translations in `V_chi` (`range(mean over H of chi(g) Q_g)`) are left out
//! of that orbit's basis, so `C^T H C` is definite where `H` is. Those few columns are dense;
//! they are applied by products with `H`.
//!
//! The state must be symmetric: one within [`ASYMMETRY_TOL`] of the cell size of the
//! symmetric states is projected onto them first (`project`, before the plastic reset),
//! because the element Hessians magnify a fold's round-off asymmetry by the cell / element
//! size ratio. What remains outside `V_chi` is the part of `-H u_bar` that the relaxation's
//! gradient tolerance leaves (the bending fields' rigid-rotation part acts on the residual
//! forces). The six fields are checked in the full system: where `|H u - f| >
//! RESIDUAL_TOL |f|` in any column the caller solves the full system instead.

use std::sync::Arc;
use std::time::Instant;

use glam::{DMat3, DVec3};
use rayon::prelude::*;
use serde::Serialize;

use crate::fold::symmetric::{MeshKey, StateSymmetry};
use crate::kept::Kept;
use crate::mesh::PeriodicMesh;
use crate::mesh::torus::EdgeKey;
use crate::pattern::symmetry::SymmetryGroup;
use crate::shell::config::CellConfig;
use crate::shell::dofs::DofMap;
use crate::solve::ordering::NESTED_DISSECTION_MIN_DIM;
use crate::solve::{Inertia, SolveError, SparseLdlt, SymmetricPattern};

mod orbit_order;
mod reduction;
#[cfg(test)]
mod tests;

/// Largest distance of a state from the symmetric states, per cell size (`sqrt(|cell|)`), at
/// which it is projected onto them and solved by symmetry: a symmetric fold's Newton leaves
/// 1.6e-9 (5k-vertex Miura, mid-edge, 1.7 deg); a fold that broke its symmetry is far
/// beyond.
pub const ASYMMETRY_TOL: f64 = 1e-7;

/// Largest relative residual `|H u - f| / |f|` of a field from the symmetric solve in the full
/// system: above it the full system is solved instead. The solve is a Galerkin projection,
/// so K's error is quadratic in the dropped part of `f` (`r^T H^-1 r`): measured residuals of
/// 3e-13 to 6.4e-7 (the 24k-vertex Miura at 10 deg) left K within 3.5e-11 of the full solve
/// of the same projected state.
pub const RESIDUAL_TOL: f64 = 1e-4;

/// The residual may also be this fraction of the size of the terms summed into `f`
/// (`force_size`): where `f` is round-off (a uniform strain of a flat cell), its relative
/// residual means nothing. A direct solve leaves about 1e-16 of them.
pub const FORCE_RESIDUAL_TOL: f64 = 1e-10;

/// The largest estimated share of the whole factorization's work, `blocks * |H|^{-3/2}`, at
/// which the blocks are used: a subgroup of order 4 (0.25, two blocks) or more. A subgroup
/// of order 2 (a half turn: one block, 0.35; a mirror: two, 0.71) saved nothing on the shipped
/// patterns at their default meshes (8 of them: 0.25-0.44 s homogenizations, 6-49 % slower
/// for the symmetry's set-up and the blocks' analyses); the Miura-ori (order 4) gained
/// 1.4-2.7x from 1k to 21k vertices.
pub const MAX_BLOCK_WORK: f64 = 0.3;

/// How the symmetric solve went (the homogenization report's `symmetry`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SymmetricSolveReport {
    /// Order of the subgroup used: the pattern's elements whose linear part keeps every macro
    /// load an eigenvector.
    pub order: usize,
    /// One block per character the six loads span.
    pub blocks: Vec<SymmetryBlock>,
    /// Largest relative residual `|H u - f| / |f|` of the six fields in the full system.
    pub residual: f64,
}

/// One symmetry-adapted block of the fluctuation solve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SymmetryBlock {
    /// The loads (indices into `s = (eps_xx, eps_yy, gamma_xy, k_xx, k_yy, k_xy)`) solved here.
    pub loads: Vec<usize>,
    /// Unknowns of the block.
    pub unknowns: usize,
    /// Non-zeros of its factor.
    pub factor_nnz: usize,
}

/// The six fields from the symmetric solve and what it cost.
pub(crate) struct SymmetricSolution {
    /// The fluctuation fields, one column per load, on the system's unknowns.
    pub fields: faer::Mat<f64>,
    /// The summed inertia of the blocks (the subspaces the loads excite).
    pub inertia: Inertia,
    /// Summed factor non-zeros.
    pub factor_nnz: usize,
    /// The report.
    pub report: SymmetricSolveReport,
    /// Reduced matrices and their symbolic analyses \[s\].
    pub symbolic_s: f64,
    /// Numeric factorizations \[s\].
    pub factorize_s: f64,
    /// Reduced right-hand sides, solves and the residual check \[s\].
    pub solve_s: f64,
}

/// Why the symmetric solve was not used (the full system is solved instead).
#[derive(Debug, thiserror::Error)]
pub(crate) enum NotUsed {
    /// No symmetry, or none that keeps the loads apart, or an asymmetric state.
    #[error(
        "no element of the symmetry keeps the loads apart, or the relaxed state is not symmetric"
    )]
    NotApplicable,
    /// A block is not positive definite (the full solve reports the inertia).
    #[error("a symmetry block is not positive definite")]
    Indefinite,
    /// The fields did not solve the full system to [`RESIDUAL_TOL`].
    #[error(
        "the symmetric fields left a relative residual of {0:.3e} in the full system (limit {RESIDUAL_TOL:e})"
    )]
    Residual(f64),
}

/// The projection of a cell state onto the symmetric states of the mesh's group, with that
/// group's action, where the state is within [`ASYMMETRY_TOL`] of them (a symmetric fold
/// leaves the round-off of its Newton tolerance, about 1e-9 of the cell, and the element
/// Hessians magnify it by the cell / element size: 2e-7 of the right-hand sides on a 5k-vertex
/// Miura). `two_sided(e)`: edge `e` has an unknown per side (a crease with its own hinge);
/// the others have one, in slot `2e`. `None` where there is no group, the mesh is not
/// invariant under it, the state is farther away, or the blocks would not pay
/// ([`MAX_BLOCK_WORK`]). Flat states too: each block's in-plane and out-of-plane unknowns
/// decouple, and its non-zero part is factored (on the flat 21k-vertex Miura, mid-edge, the
/// two blocks factor in 0.03 s against 0.14-0.17 s for the whole Hessian's non-zero part,
/// back to back).
pub(crate) fn project(
    mesh: &PeriodicMesh,
    state: &CellConfig,
    two_sided: impl Fn(usize) -> bool,
) -> Option<(Arc<CellSymmetry>, CellConfig)> {
    let group = mesh.symmetry.as_ref().filter(|g| g.order() > 1)?;
    let sym = CellSymmetry::of(mesh, group)?;
    let action = &sym.action;
    let size = state.projected_area().sqrt();
    if !(action.asymmetry(state) <= ASYMMETRY_TOL * size) {
        return None;
    }
    // Only where the blocks pay: their factorizations' share of the whole one, about
    // blocks * |H|^{-3/2}.
    let elements = load_subgroup(action, state);
    let blocks = if elements.iter().all(|e| e.shear > 0.0) {
        1.0
    } else {
        2.0
    };
    if blocks * (elements.len() as f64).powf(-1.5) > MAX_BLOCK_WORK {
        return None;
    }
    let mut projected = sym.action.symmetrize(state);
    if !state.edges.is_empty() {
        // phi_s := mean over g of sigma_g(s) phi_{g(s)}.
        let mut edges = state.edges.clone();
        let w = 1.0 / sym.action.order() as f64;
        for e in 0..mesh.edges.len() {
            let sides = if two_sided(e) { 2 } else { 1 };
            for side in 0..sides {
                let mut sum = 0.0;
                for im in &sym.edges {
                    let (f, same) = im[e];
                    let f = f as usize;
                    sum += if sides == 2 {
                        state.edges[2 * f + if same { side } else { 1 - side }]
                    } else if same {
                        state.edges[2 * f]
                    } else {
                        -state.edges[2 * f]
                    };
                }
                edges[2 * e + side] = w * sum;
            }
        }
        projected.edges = edges;
    }
    Some((sym, projected))
}

/// The group acting on a mesh's states ([`StateSymmetry`]) and on its edges: per group
/// element, per edge, the image edge and whether the edge's first side maps onto the image's
/// first side (which fixes how the mid-edge unknowns map).
pub(crate) struct CellSymmetry {
    action: Arc<StateSymmetry>,
    edges: Vec<Vec<(u32, bool)>>,
}

/// The kept actions (two meshes').
static SYMMETRIES: Kept<MeshKey, CellSymmetry> = Kept::new(2);

impl CellSymmetry {
    /// The action of `group` on `mesh`: kept for the mesh's later homogenizations. Its action
    /// on states is the one the mesh's fold kept ([`StateSymmetry::kept`]); its edge images
    /// took 0.02 s at 21k vertices (a slow phase of the 2-core machine), each time.
    fn of(mesh: &PeriodicMesh, group: &SymmetryGroup) -> Option<Arc<Self>> {
        SYMMETRIES
            .get_or_try_insert(MeshKey::of(mesh, group), || {
                let action =
                    StateSymmetry::kept(mesh, group, &mesh.crease_edges()).map_err(|_| ())?;
                let edges = edge_images(mesh, &action)?;
                Ok::<_, ()>(Self { action, edges })
            })
            .ok()
    }
}

/// One element of the subgroup: its index in the group, `Q_g`, and the character of the shear
/// and twist loads (`det q`).
struct Element {
    index: usize,
    q: DMat3,
    shear: f64,
}

/// The subgroup of the mesh's group whose linear parts (at `x`) are `+-I` or a reflection in
/// the x or y axis.
fn load_subgroup(sym: &StateSymmetry, x: &CellConfig) -> Vec<Element> {
    let near = |q: DMat3, d: [f64; 2]| {
        (q.x_axis.x - d[0]).abs() < 1e-6
            && (q.y_axis.y - d[1]).abs() < 1e-6
            && q.x_axis.y.abs() < 1e-6
            && q.y_axis.x.abs() < 1e-6
    };
    (0..sym.order())
        .filter_map(|k| {
            let q = sym.linear_part(k, x);
            let shear = if near(q, [1.0, 1.0]) || near(q, [-1.0, -1.0]) {
                1.0
            } else if near(q, [1.0, -1.0]) || near(q, [-1.0, 1.0]) {
                -1.0
            } else {
                return None;
            };
            Some(Element { index: k, q, shear })
        })
        .collect()
}

/// An orthonormal basis of the range of a symmetric projector (Gram-Schmidt on its columns).
fn range_basis(p: DMat3) -> Vec<DVec3> {
    let mut basis: Vec<DVec3> = Vec::new();
    for c in [p.x_axis, p.y_axis, p.z_axis] {
        let mut v = c;
        for b in &basis {
            v -= b * b.dot(v);
        }
        if v.length() > 1e-6 {
            basis.push(v.normalize());
        }
    }
    basis
}

/// Where a reduced unknown's basis vector puts each system unknown: the system unknowns of a
/// sparse column group ("node": an orbit's directions) and their coefficients.
struct Basis {
    /// Per system unknown: its node (`u32::MAX`: none) and its coefficients on the node's
    /// columns.
    node: Vec<u32>,
    coef: Vec<[f64; 3]>,
    /// First reduced column and column count of each node.
    first: Vec<u32>,
    count: Vec<u8>,
    /// The orbit of each node, numbered alike in every block of a state (a vertex orbit by
    /// its first vertex, an edge-unknown orbit by the vertex count plus its first slot).
    orbit: Vec<u32>,
    /// Per system unknown: whether it and the next two are one vertex's coordinates on one
    /// node (the reduction then takes their entries as 3 x 3 blocks).
    triple: Vec<bool>,
    /// Sparse reduced columns.
    sparse: usize,
    /// The dense columns (orbit of the pinned vertex), on every system unknown.
    dense: Vec<Vec<f64>>,
}

impl Basis {
    fn dim(&self) -> usize {
        self.sparse + self.dense.len()
    }

    /// `C^T f` for a vector on the system unknowns.
    fn restrict(&self, f: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; self.dim()];
        for (a, &v) in f.iter().enumerate() {
            let nd = self.node[a];
            if nd != u32::MAX {
                let base = self.first[nd as usize] as usize;
                for i in 0..self.count[nd as usize] as usize {
                    g[base + i] += self.coef[a][i] * v;
                }
            }
        }
        for (d, c) in self.dense.iter().enumerate() {
            g[self.sparse + d] = c.iter().zip(f).map(|(a, b)| a * b).sum();
        }
        g
    }

    /// `C y` on the system unknowns.
    fn expand(&self, y: &[f64], out: &mut [f64]) {
        for (a, o) in out.iter_mut().enumerate() {
            let nd = self.node[a];
            let mut v = 0.0;
            if nd != u32::MAX {
                let base = self.first[nd as usize] as usize;
                for i in 0..self.count[nd as usize] as usize {
                    v += self.coef[a][i] * y[base + i];
                }
            }
            *o = v;
        }
        for (d, c) in self.dense.iter().enumerate() {
            let yd = y[self.sparse + d];
            for (o, &ca) in out.iter_mut().zip(c) {
                *o += ca * yd;
            }
        }
    }
}

/// The group's action on the edges: per element, per edge, the image edge and whether the
/// first side maps onto the image's first side.
fn edge_images(mesh: &PeriodicMesh, sym: &StateSymmetry) -> Result<Vec<Vec<(u32, bool)>>, ()> {
    let edge_of: rustc_hash::FxHashMap<EdgeKey, u32> = mesh
        .edges
        .iter()
        .enumerate()
        .map(|(i, e)| (EdgeKey::new(e.ends[0], e.ends[1]), i as u32))
        .collect();
    (0..sym.order())
        .map(|index| {
            mesh.edges
                .iter()
                .map(|e| {
                    let i0 = sym.image_corner(index, e.ends[0]);
                    let i1 = sym.image_corner(index, e.ends[1]);
                    let f = *edge_of.get(&EdgeKey::new(i0, i1)).ok_or(())?;
                    let ends = mesh.edges[f as usize].ends;
                    let rel = |a: crate::mesh::Corner, b: crate::mesh::Corner| {
                        [b.offset[0] - a.offset[0], b.offset[1] - a.offset[1]]
                    };
                    let forward = ends[0].vertex == i0.vertex
                        && ends[1].vertex == i1.vertex
                        && rel(ends[0], ends[1]) == rel(i0, i1);
                    Ok((f, forward != sym.reverses(index)))
                })
                .collect()
        })
        .collect()
}

/// The basis of `V_chi` (`chi(g) = 1` or `el.shear`) on the unknowns of `dofs`.
fn basis(
    mesh: &PeriodicMesh,
    dofs: &DofMap,
    sym: &CellSymmetry,
    elements: &[Element],
    shear: bool,
) -> Basis {
    let action = &sym.action;
    let chi = |el: &Element| if shear { el.shear } else { 1.0 };
    let n = dofs.len();
    let nv = mesh.vertex_count();
    let mut b = Basis {
        node: vec![u32::MAX; n],
        coef: vec![[0.0; 3]; n],
        first: Vec::new(),
        count: Vec::new(),
        orbit: Vec::new(),
        triple: vec![false; n],
        sparse: 0,
        dense: Vec::new(),
    };
    // Vertex orbits.
    let pinned = (0..nv).find(|&v| dofs.vertex_dof(v as u32).is_none());
    let mut seen = vec![false; nv];
    for v in 0..nv {
        if seen[v] {
            continue;
        }
        let mut stab = DMat3::ZERO;
        let mut stab_n = 0.0;
        for el in elements {
            if action.vertex_perm(el.index)[v] as usize == v {
                stab += el.q * chi(el);
                stab_n += 1.0;
            }
        }
        let mut projector = stab * (1.0 / stab_n);
        let pinned_orbit = elements
            .iter()
            .any(|el| Some(action.vertex_perm(el.index)[v] as usize) == pinned);
        if pinned_orbit {
            // Leave out the periodic translations of V_chi.
            let mut t = DMat3::ZERO;
            for el in elements {
                t += el.q * chi(el);
            }
            projector -= t * (1.0 / elements.len() as f64);
        }
        let directions = range_basis(projector);
        let mut images: Vec<(usize, &Element)> = Vec::new();
        for el in elements {
            let w = action.vertex_perm(el.index)[v] as usize;
            if !seen[w] {
                seen[w] = true;
                images.push((w, el));
            }
        }
        if directions.is_empty() {
            continue;
        }
        if pinned_orbit {
            for d in &directions {
                let mut col = vec![0.0; n];
                // b - 1 b_0: every vertex loses the pinned vertex's value d.
                for u in 0..nv {
                    if let Some(base) = dofs.vertex_dof(u as u32) {
                        for a in 0..3 {
                            col[base as usize + a] = -d[a];
                        }
                    }
                }
                for &(w, el) in &images {
                    if let Some(base) = dofs.vertex_dof(w as u32) {
                        let img = el.q * *d * chi(el);
                        for a in 0..3 {
                            col[base as usize + a] += img[a];
                        }
                    }
                }
                b.dense.push(col);
            }
            continue;
        }
        let node = b.first.len() as u32;
        b.first.push(b.sparse as u32);
        b.count.push(directions.len() as u8);
        b.orbit.push(v as u32);
        b.sparse += directions.len();
        for &(w, el) in &images {
            let Some(base) = dofs.vertex_dof(w as u32) else {
                continue;
            };
            for (i, d) in directions.iter().enumerate() {
                let img = el.q * *d * chi(el);
                for a in 0..3 {
                    let dof = base as usize + a;
                    b.node[dof] = node;
                    b.coef[dof][i] = img[a];
                }
            }
        }
    }
    // Edge-unknown orbits: slot 2e + side; a smooth edge has slot 2e only and changes sign
    // when its first side maps onto the image's second.
    let slots = 2 * mesh.edges.len();
    let mut seen = vec![false; slots];
    for s in 0..slots {
        if seen[s] || dofs.edge_dof(s as u32).is_none() {
            continue;
        }
        let (e, side) = (s / 2, s % 2);
        let crease = dofs.edge_dof((2 * e + 1) as u32).is_some();
        let image = |el: &Element| {
            let (f, same) = sym.edges[el.index][e];
            if crease {
                let side = if same { side } else { 1 - side };
                (2 * f as usize + side, 1.0)
            } else {
                (2 * f as usize, if same { 1.0 } else { -1.0 })
            }
        };
        let mut allowed = true;
        for el in elements {
            let (t, sign) = image(el);
            if t == s && sign * chi(el) < 0.0 {
                allowed = false;
            }
        }
        let node = b.first.len() as u32;
        for el in elements {
            let (t, sign) = image(el);
            if seen[t] {
                continue;
            }
            seen[t] = true;
            if let (true, Some(d)) = (allowed, dofs.edge_dof(t as u32)) {
                b.node[d as usize] = node;
                b.coef[d as usize][0] = sign * chi(el);
            }
        }
        if allowed {
            b.first.push(b.sparse as u32);
            b.count.push(1);
            b.orbit.push((nv + s) as u32);
            b.sparse += 1;
        }
    }
    for v in 0..nv {
        if let Some(base) = dofs.vertex_dof(v as u32) {
            let d = base as usize;
            b.triple[d] = b.node[d] == b.node[d + 1] && b.node[d] == b.node[d + 2];
        }
    }
    b
}

/// One block's solve: its report, the positive pivots of its factor, its loads' fields (on
/// the system unknowns) and its stages' wall seconds (symbolic, factorize, solve).
struct BlockSolve {
    report: SymmetryBlock,
    positive: usize,
    fields: Vec<Vec<f64>>,
    seconds: [f64; 3],
}

/// A block's basis and reduced matrix `C^T H C` (see [`solve`]).
struct ReducedBlock {
    basis: Basis,
    plan: Arc<reduction::ReductionPlan>,
    values: Vec<f64>,
}

/// Factors a block of basis `b` with `ldlt` (an analysis of `values`' pattern) and solves its
/// loads; `analysis_s`: the seconds its analysis took here.
fn factor_and_solve(
    b: &Basis,
    (mut ldlt, values): (SparseLdlt, Vec<f64>),
    analysis_s: f64,
    rhs: &faer::Mat<f64>,
    loads: &[usize],
) -> Result<Result<BlockSolve, NotUsed>, SolveError> {
    let t = Instant::now();
    let inertia = match ldlt.factorize(&values) {
        Ok(i) => i,
        Err(SolveError::ZeroPivot(_)) => return Ok(Err(NotUsed::Indefinite)),
        Err(e) => return Err(e),
    };
    if !inertia.is_positive_definite() {
        return Ok(Err(NotUsed::Indefinite));
    }
    let factorize_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let n = b.node.len();
    let mut g = faer::Mat::<f64>::zeros(b.dim(), loads.len());
    for (c, &k) in loads.iter().enumerate() {
        let col: Vec<f64> = (0..n).map(|a| rhs[(a, k)]).collect();
        for (i, v) in b.restrict(&col).into_iter().enumerate() {
            g[(i, c)] = v;
        }
    }
    ldlt.solve_in_place(g.as_mut())?;
    let fields = (0..loads.len())
        .map(|c| {
            let y: Vec<f64> = (0..b.dim()).map(|i| g[(i, c)]).collect();
            let mut out = vec![0.0; n];
            b.expand(&y, &mut out);
            out
        })
        .collect();
    Ok(Ok(BlockSolve {
        report: SymmetryBlock {
            loads: loads.to_vec(),
            unknowns: b.dim(),
            factor_nnz: ldlt.factor_nnz(),
        },
        positive: inertia.positive,
        fields,
        seconds: [analysis_s, factorize_s, t.elapsed().as_secs_f64()],
    }))
}

/// Solves the six fluctuation fields `H u_k = f_k` (`rhs`, one column per load) in the
/// symmetry-adapted subspaces (module docs). `hess` holds the system's Hessian on
/// `pattern` with the tiling unknowns held (decoupled, zero right-hand side); `force_size`
/// the size of the terms summed into each `f_k` (the scale of its round-off).
pub(crate) fn solve(
    mesh: &PeriodicMesh,
    sym: &CellSymmetry,
    dofs: &DofMap,
    pattern: &SymmetricPattern,
    relaxed: &CellConfig,
    hess: &[f64],
    (rhs, force_size): (&faer::Mat<f64>, &[f64; 6]),
) -> Result<Result<SymmetricSolution, NotUsed>, SolveError> {
    let t = Instant::now();
    let size = relaxed.projected_area().sqrt();
    if !(sym.action.asymmetry(relaxed) <= ASYMMETRY_TOL * size) {
        return Ok(Err(NotUsed::NotApplicable));
    }
    let elements = load_subgroup(&sym.action, relaxed);
    if elements.len() <= 1 {
        return Ok(Err(NotUsed::NotApplicable));
    }
    let classes: Vec<(bool, Vec<usize>)> = if elements.iter().all(|e| e.shear > 0.0) {
        vec![(false, (0..6).collect())]
    } else {
        vec![(false, vec![0, 1, 3, 4]), (true, vec![2, 5])]
    };
    let n = dofs.len();
    let mut fields = faer::Mat::<f64>::zeros(n, 6);
    let mut inertia = Inertia {
        positive: 0,
        negative: 0,
        zero: 0,
    };
    let mut blocks = Vec::new();
    let mut factor_nnz = 0;
    let (mut symbolic_s, mut factorize_s, mut solve_s) = (t.elapsed().as_secs_f64(), 0.0, 0.0);
    let t = Instant::now();
    // The blocks are independent and run at once (two cores), but for their fill-reducing
    // order: a flat cell's blocks decouple further (in-plane and out-of-plane) and factor
    // their non-zero part, ordered by minimum degree; the others, where nested dissection
    // pays ([`NESTED_DISSECTION_MIN_DIM`]), take one dissection of their common orbit graph
    // ([`orbit_order`]) unless their analyses are kept.
    let reduced: Vec<ReducedBlock> = classes
        .par_iter()
        .map(|(shear, _)| {
            let basis = basis(mesh, dofs, sym, &elements, *shear);
            let (plan, values) = reduction::reduce(pattern, hess, &basis);
            ReducedBlock {
                basis,
                plan,
                values,
            }
        })
        .collect();
    let sparser = reduced
        .par_iter()
        .map(|r| SparseLdlt::sparser_of(r.plan.pattern(), &r.values))
        .collect::<Result<Vec<_>, _>>()?;
    let unordered: Vec<usize> = (0..reduced.len())
        .filter(|&k| {
            let r = &reduced[k];
            sparser[k].is_none()
                && r.basis.dim() >= NESTED_DISSECTION_MIN_DIM
                && !SparseLdlt::is_analysed(r.plan.pattern())
        })
        .collect();
    let mut orders = if unordered.is_empty() {
        Vec::new()
    } else {
        let blocks: Vec<_> = (unordered.iter())
            .map(|&k| (&reduced[k].basis, &*reduced[k].plan))
            .collect();
        orbit_order::block_orders(&blocks)?
    };
    let mut order = vec![None; reduced.len()];
    for &k in unordered.iter().rev() {
        order[k] = orders.pop();
    }
    symbolic_s += t.elapsed().as_secs_f64();
    let t = Instant::now();
    let solved: Vec<_> = (reduced
        .into_par_iter()
        .zip(sparser)
        .zip(order)
        .zip(&classes))
    .map(|(((block, sparser), order), (_, loads))| {
        let t = Instant::now();
        let ldlt = match sparser {
            Some(s) => {
                let values = s.gather(&block.values);
                (s.ldlt, values)
            }
            None => {
                let pattern = block.plan.pattern().clone();
                let ldlt = match &order {
                    Some(perm) => SparseLdlt::with_permutation(pattern, perm)?,
                    None => SparseLdlt::new(pattern)?,
                };
                (ldlt, block.values)
            }
        };
        factor_and_solve(&block.basis, ldlt, t.elapsed().as_secs_f64(), rhs, loads)
    })
    .collect();
    let wall = t.elapsed().as_secs_f64();
    let mut seconds = [0.0f64; 3];
    for block in solved {
        let block = match block? {
            Ok(b) => b,
            Err(why) => return Ok(Err(why)),
        };
        for (k, column) in block.report.loads.iter().zip(&block.fields) {
            for (a, &v) in column.iter().enumerate() {
                fields[(a, *k)] = v;
            }
        }
        for (s, b) in seconds.iter_mut().zip(block.seconds) {
            *s += b;
        }
        inertia.positive += block.positive;
        factor_nnz += block.report.factor_nnz;
        blocks.push(block.report);
    }
    // The stages overlap: the wall time is shared out in proportion to the blocks' own.
    let busy: f64 = seconds.iter().sum();
    let share = |s: f64| if busy > 0.0 { wall * s / busy } else { 0.0 };
    symbolic_s += share(seconds[0]);
    factorize_s += share(seconds[1]);
    solve_s += share(seconds[2]);
    // The fields must solve the full system (the six products in one pass over H).
    let t = Instant::now();
    let x: Vec<[f64; 6]> = (0..n)
        .map(|a| std::array::from_fn(|k| fields[(a, k)]))
        .collect();
    let (hx, _) = pattern.mul_rows(hess, &x, false);
    let (mut r2, mut f2) = ([0.0f64; 6], [0.0f64; 6]);
    for (a, hx) in hx.iter().enumerate() {
        for k in 0..6 {
            let f = rhs[(a, k)];
            r2[k] += (hx[k] - f) * (hx[k] - f);
            f2[k] += f * f;
        }
    }
    let mut residual = 0.0f64;
    for k in 0..6 {
        // Relative to |f|, or to the terms summed into f where f is only their round-off.
        let scale = f2[k]
            .sqrt()
            .max(force_size[k] * FORCE_RESIDUAL_TOL / RESIDUAL_TOL);
        if r2[k] > 0.0 {
            residual = residual.max(r2[k].sqrt() / scale);
        }
    }
    solve_s += t.elapsed().as_secs_f64();
    if !(residual <= RESIDUAL_TOL) {
        return Ok(Err(NotUsed::Residual(residual)));
    }
    Ok(Ok(SymmetricSolution {
        fields,
        inertia,
        factor_nnz,
        report: SymmetricSolveReport {
            order: elements.len(),
            blocks,
            residual,
        },
        symbolic_s,
        factorize_s,
        solve_s,
    }))
}
