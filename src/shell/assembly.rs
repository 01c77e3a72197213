//! Global energy, gradient and Hessian over the reduced (gauge-fixed) unknowns.
//!
//! One scatter for every element kind (STYLE item 3): an element's corners map to reduced
//! DOFs through [`DofMap::corner_terms`] (lattice offsets included), its local Hessian is
//! condensed to its unique DOFs (an element whose local DOFs are its unknowns in order, the
//! common case, copies its Hessian; the others accumulate T^T H T in place), and written into a
//! per-element block of a triplet buffer.
//! The sparsity pattern and the triplet -> matrix-entry gather lists are built once; each
//! assembly is a parallel element loop plus a parallel gather into the fixed pattern.

use glam::DVec3;
use rayon::prelude::*;

use super::dofs::{DofMap, DofTerm};
use super::{LocalEval, Order};
use crate::mesh::Corner;
use crate::solve::cliques::GatherRange;
use crate::solve::{CliqueList, SymmetricPattern};

/// Most unique reduced DOFs one element can touch: 6 corners x 3 + 3 tiling DOFs + 3 edge
/// unknowns.
const MAX_ELEMENT_DOFS: usize = 27;

/// The scatter plan of one element kind with `C` corners and `S` scalar unknowns (mid-edge
/// normal tilts, by edge slot): local DOFs `3C` point coordinates, then the `S` scalars.
pub struct ScatterPlan<const C: usize, const S: usize = 0> {
    corners: Vec<[Corner; C]>,
    /// Unique reduced DOFs of element e: `dofs[dof_start\[e\]..dof_start\[e + 1\]]`.
    dof_start: Vec<usize>,
    dofs: Vec<u32>,
    /// Terms of local DOF l of element e: `terms\[term_at\[e\] + l\]`, as (unique index,
    /// coef), or `term_at\[e\] == IDENTITY` where local DOF l is unique DOF l with coefficient 1
    /// for every l (no lattice-offset term, no repeated or missing unknown: the block is the
    /// local Hessian). Few elements need terms (those across the cell's boundary or on the
    /// pinned vertex), and stored for every element they were the plan's largest array (56
    /// bytes per local DOF).
    terms: Vec<LocalTerms>,
    term_at: Vec<u32>,
    /// First triplet of element e (its lower-triangle block, row-major over unique DOFs).
    trip_start: Vec<usize>,
}

/// `term_at` of an element whose local DOFs are its unique DOFs in order.
const IDENTITY: u32 = u32::MAX;

impl<const C: usize> ScatterPlan<C, 0> {
    /// Plans the scatter of elements with the given corners, triplets numbered from
    /// `first_triplet`.
    pub fn new(corners: Vec<[Corner; C]>, map: &DofMap, first_triplet: usize) -> Self {
        let none = vec![[]; corners.len()];
        Self::with_scalars(corners, &none, map, first_triplet)
    }
}

impl<const C: usize, const S: usize> ScatterPlan<C, S> {
    /// What decides the plan's Hessian entries: its elements' unknowns and triplet numbering.
    pub fn shape(&self) -> PlanShape {
        PlanShape {
            dof_start: self.dof_start.clone(),
            dofs: self.dofs.clone(),
            trip_start: self.trip_start.clone(),
        }
    }

    /// Plans the scatter of elements with the given corners and edge-unknown slots (see
    /// [`DofMap::edge_dof`]), triplets numbered from `first_triplet`.
    pub fn with_scalars(
        corners: Vec<[Corner; C]>,
        slots: &[[u32; S]],
        map: &DofMap,
        first_triplet: usize,
    ) -> Self {
        assert_eq!(corners.len(), slots.len());
        // Each element's unique unknowns and terms, in parallel chunks (independent), then
        // numbered in element order.
        let chunks: Vec<PlannedChunk> = corners
            .par_chunks(PLAN_CHUNK)
            .zip(slots.par_chunks(PLAN_CHUNK))
            .map(|(corners, slots)| {
                let mut chunk = PlannedChunk {
                    dof_count: Vec::with_capacity(corners.len()),
                    dofs: Vec::new(),
                    terms: Vec::new(),
                    term_at: Vec::with_capacity(corners.len()),
                };
                for (cs, ss) in corners.iter().zip(slots) {
                    chunk.plan_element(cs, ss, map);
                }
                chunk
            })
            .collect();
        let mut dof_start = Vec::with_capacity(corners.len() + 1);
        dof_start.push(0);
        let mut trip_start = Vec::with_capacity(corners.len() + 1);
        let mut next_trip = first_triplet;
        let total = |f: fn(&PlannedChunk) -> usize| chunks.iter().map(f).sum::<usize>();
        let mut dofs = Vec::with_capacity(total(|c| c.dofs.len()));
        let mut terms = Vec::with_capacity(total(|c| c.terms.len()));
        let mut term_at = Vec::with_capacity(corners.len());
        for chunk in chunks {
            let base = terms.len() as u32;
            let shifted = |at: u32| if at == IDENTITY { at } else { at + base };
            term_at.extend(chunk.term_at.iter().map(|&at| shifted(at)));
            for &nd in &chunk.dof_count {
                let nd = nd as usize;
                dof_start.push(dof_start.last().expect("starts with 0") + nd);
                trip_start.push(next_trip);
                next_trip += nd * (nd + 1) / 2;
            }
            dofs.extend_from_slice(&chunk.dofs);
            terms.extend_from_slice(&chunk.terms);
        }
        trip_start.push(next_trip);
        Self {
            corners,
            dof_start,
            dofs,
            terms,
            term_at,
            trip_start,
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.corners.len()
    }

    /// True when there are no elements.
    pub fn is_empty(&self) -> bool {
        self.corners.is_empty()
    }

    /// The range of triplets this plan writes.
    pub fn triplet_range(&self) -> (usize, usize) {
        (self.trip_start[0], *self.trip_start.last().unwrap())
    }

    /// The triplets of element e's block where that block is the element's local Hessian (the
    /// symmetric part of it, lower triangle row-major: local unknown l is its unique unknown
    /// l, with no lattice-offset term and no repeated or held unknown).
    pub fn local_block(&self, e: usize) -> Option<std::ops::Range<usize>> {
        self.is_identity(e)
            .then(|| self.trip_start[e]..self.trip_start[e + 1])
    }

    /// Whether element e's local DOFs are its unique DOFs in order (see `term_at`).
    fn is_identity(&self, e: usize) -> bool {
        self.term_at[e] == IDENTITY
    }

    /// Corners of element e.
    pub fn corners(&self, e: usize) -> &[Corner; C] {
        &self.corners[e]
    }

    fn element_dofs(&self, e: usize) -> &[u32] {
        &self.dofs[self.dof_start[e]..self.dof_start[e + 1]]
    }

    /// Appends each element's unique unknowns, the cliques its triplets are the pairs of.
    fn cliques(&self, out: &mut CliqueList) {
        for e in 0..self.len() {
            out.push(self.element_dofs(e).iter().copied());
        }
    }

    fn triplets(&self) -> usize {
        self.trip_start.last().copied().unwrap_or(0) - self.trip_start.first().copied().unwrap_or(0)
    }

    /// Condenses a local gradient and (when asked) Hessian of element e onto its unique DOFs;
    /// adds the gradient into `grad` and writes the Hessian block into `trip`.
    fn condense<const N: usize>(
        &self,
        e: usize,
        local: &LocalEval<N>,
        order: Order,
        grad: &mut [f64],
        trip: Option<&mut [f64]>,
    ) {
        debug_assert_eq!(N, 3 * C + S);
        let dofs = self.element_dofs(e);
        let nd = dofs.len();
        if self.is_identity(e) {
            // Local DOF l is unique DOF l: the gradient adds as it is and the block is H
            // itself (its symmetric part, lower triangle row-major).
            if order >= Order::Gradient {
                for (&d, g) in dofs.iter().zip(&local.gradient) {
                    grad[d as usize] += g;
                }
            }
            let Some(trip) = trip else { return };
            let mut t = 0;
            for a in 0..N {
                for b in 0..=a {
                    trip[t] = 0.5 * (local.hessian[a][b] + local.hessian[b][a]);
                    t += 1;
                }
            }
            return;
        }
        let at = self.term_at[e] as usize;
        let terms = &self.terms[at..at + N];
        if order >= Order::Gradient {
            for (l, (ts, k)) in terms.iter().enumerate() {
                for &(u, c) in &ts[..*k as usize] {
                    grad[dofs[u as usize] as usize] += c * local.gradient[l];
                }
            }
        }
        let Some(trip) = trip else { return };
        // block = T^T H T on the unique DOFs, lower triangle row-major (entry (a, b), a >= b,
        // at a (a + 1) / 2 + b), accumulated straight into the element's own triplets: each
        // unordered local pair {l1, l2} once, from the symmetric part of H, its term products
        // landing on (max(u1, u2), min(u1, u2)) (twice when both terms land on one unique DOF).
        trip.fill(0.0);
        let at = |a: usize, b: usize| a * (a + 1) / 2 + b;
        for (l1, (ts1, k1)) in terms.iter().enumerate() {
            let ts1 = &ts1[..*k1 as usize];
            let row = &local.hessian[l1];
            for (l2, (ts2, k2)) in terms[..l1].iter().enumerate() {
                let h = 0.5 * (row[l2] + local.hessian[l2][l1]);
                for &(u1, c1) in ts1 {
                    for &(u2, c2) in &ts2[..*k2 as usize] {
                        let v = c1 * c2 * h;
                        let (u1, u2) = (u1 as usize, u2 as usize);
                        match u1.cmp(&u2) {
                            std::cmp::Ordering::Greater => trip[at(u1, u2)] += v,
                            std::cmp::Ordering::Less => trip[at(u2, u1)] += v,
                            std::cmp::Ordering::Equal => trip[at(u1, u1)] += 2.0 * v,
                        }
                    }
                }
            }
            let h = row[l1];
            for &(u1, c1) in ts1 {
                for &(u2, c2) in ts1 {
                    if u1 >= u2 {
                        trip[at(u1 as usize, u2 as usize)] += c1 * c2 * h;
                    }
                }
            }
        }
        debug_assert_eq!(trip.len(), nd * (nd + 1) / 2);
    }
}

/// Elements planned per parallel task.
const PLAN_CHUNK: usize = 2048;

/// A local DOF's terms: (unique index, coefficient) pairs and their count.
type LocalTerms = ([(u8, f64); 3], u8);

/// The plan of a run of elements: each one's unique unknowns and local DOFs' terms.
struct PlannedChunk {
    dof_count: Vec<u8>,
    dofs: Vec<u32>,
    /// Non-identity elements' terms, from `term_at` of each element ([`IDENTITY`] for the
    /// others).
    terms: Vec<LocalTerms>,
    term_at: Vec<u32>,
}

impl PlannedChunk {
    /// Plans one element with these corners and edge-unknown slots.
    fn plan_element<const C: usize, const S: usize>(
        &mut self,
        cs: &[Corner; C],
        ss: &[u32; S],
        map: &DofMap,
    ) {
        let (dofs, terms) = (&mut self.dofs, &mut self.terms);
        let start = dofs.len();
        let first_term = terms.len();
        let unique =
            |dof: u32, dofs: &mut Vec<u32>| match dofs[start..].iter().position(|&d| d == dof) {
                Some(u) => u,
                None => {
                    dofs.push(dof);
                    dofs.len() - 1 - start
                }
            };
        for c in cs {
            for axis in 0..3 {
                let (ts, k) = map.corner_terms(*c, axis);
                let mut local = [(0u8, 0.0); 3];
                for (slot, t) in local.iter_mut().zip(&ts[..k]) {
                    let DofTerm { dof, coef } = *t;
                    *slot = (unique(dof, dofs) as u8, coef);
                }
                terms.push((local, k as u8));
            }
        }
        for &slot in ss {
            let mut local = [(0u8, 0.0); 3];
            let k = match map.edge_dof(slot) {
                Some(dof) => {
                    local[0] = (unique(dof, dofs) as u8, 1.0);
                    1
                }
                None => 0,
            };
            terms.push((local, k));
        }
        let nd = dofs.len() - start;
        assert!(nd <= MAX_ELEMENT_DOFS);
        let identity = terms[first_term..]
            .iter()
            .enumerate()
            .all(|(l, (ts, k))| *k == 1 && ts[0] == (l as u8, 1.0));
        if identity {
            terms.truncate(first_term);
        }
        self.term_at.push(if identity {
            IDENTITY
        } else {
            first_term as u32
        });
        self.dof_count.push(nd as u8);
    }
}

/// A raw pointer that element loops share to write disjoint triplet blocks.
#[derive(Clone, Copy)]
struct SharedSlice(*mut f64, usize);
unsafe impl Send for SharedSlice {}
unsafe impl Sync for SharedSlice {}

impl SharedSlice {
    /// # Safety
    /// Callers must take disjoint ranges.
    unsafe fn range<'a>(self, start: usize, end: usize) -> &'a mut [f64] {
        assert!(start <= end && end <= self.1);
        unsafe { std::slice::from_raw_parts_mut(self.0.add(start), end - start) }
    }
}

/// The unknowns and triplet numbering of a scatter plan: two plans of equal shape produce the
/// same Hessian entries in the same order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlanShape {
    dof_start: Vec<usize>,
    dofs: Vec<u32>,
    trip_start: Vec<usize>,
}

/// The fixed sparsity pattern and gather lists of a set of element kinds.
pub struct GlobalPattern {
    /// Lower-triangle pattern of the reduced Hessian.
    pub pattern: SymmetricPattern,
    gather: Vec<GatherRange>,
    triplets: usize,
}

impl GlobalPattern {
    /// Builds the pattern from the cliques of all plans (in triplet order).
    pub fn new(ndofs: usize, cliques: &CliqueList) -> Self {
        let (pattern, gather) = SymmetricPattern::from_cliques_gathered(ndofs, cliques);
        Self {
            pattern,
            gather,
            triplets: cliques.triplets(),
        }
    }

    /// Number of triplets.
    pub fn triplets(&self) -> usize {
        self.triplets
    }

    /// Sums triplet values into the matrix values (pattern order), in parallel over the
    /// gather ranges.
    pub fn gather(&self, trip: &[f64], values: &mut [f64]) {
        assert_eq!(values.len(), self.pattern.nnz());
        let mut parts = Vec::with_capacity(self.gather.len());
        let mut rest = values;
        for range in &self.gather {
            let (part, tail) = rest.split_at_mut(range.slots());
            parts.push((range, part));
            rest = tail;
        }
        parts.into_par_iter().for_each(|(range, part)| {
            for (s, v) in part.iter_mut().enumerate() {
                *v = range.list(s).iter().map(|&t| trip[t as usize]).sum();
            }
        });
    }
}

/// The cliques of several plans, in triplet order.
pub fn plan_cliques(plans: &[&dyn PlanCliques]) -> CliqueList {
    let mut out = CliqueList::new();
    for p in plans {
        p.push_cliques(&mut out);
    }
    out
}

/// Object-safe access to a plan's cliques and triplet count.
pub trait PlanCliques {
    /// Appends the plan's cliques (each element's unique unknowns) in triplet order.
    fn push_cliques(&self, out: &mut CliqueList);
    /// Number of triplets of the plan.
    fn triplet_count(&self) -> usize;
}

impl<const C: usize, const S: usize> PlanCliques for ScatterPlan<C, S> {
    fn push_cliques(&self, out: &mut CliqueList) {
        self.cliques(out)
    }
    fn triplet_count(&self) -> usize {
        self.triplets()
    }
}

/// A kernel failure, with the element kind and index where it happened.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{kind} element {element}: {source}")]
pub struct ElementError {
    /// Element kind ("membrane", "bending", "crease").
    pub kind: &'static str,
    /// Element index within its kind.
    pub element: usize,
    /// What the kernel reported.
    pub source: super::ShellError,
}

/// Evaluates one element kind over a configuration of corner positions: returns its energy,
/// adds its reduced gradient into `grad` (when `order >= Gradient`) and writes its Hessian
/// triplets into `trip` (when `order == Hessian`; `trip` is the full triplet buffer).
pub fn assemble_kind<const C: usize, const S: usize, const N: usize, F>(
    kind: &'static str,
    plan: &ScatterPlan<C, S>,
    positions: impl Fn(&[Corner; C]) -> [DVec3; C] + Sync,
    kernel: F,
    order: Order,
    grad: &mut [f64],
    trip: &mut [f64],
) -> Result<f64, ElementError>
where
    F: Fn(usize, &[DVec3; C], Order) -> Result<LocalEval<N>, super::ShellError> + Sync,
{
    if plan.is_empty() {
        return Ok(0.0);
    }
    let ndofs = grad.len();
    let shared = SharedSlice(trip.as_mut_ptr(), trip.len());
    let with_grad = order >= Order::Gradient;
    // A fixed split into chunks, each summed in element order and the chunks' sums added in
    // chunk order: the same bits on every run whatever the threads' timing (rayon's
    // try_fold/try_reduce split by work stealing, and the round-off of that reduction order
    // reached K at 5e-8 between a run and the app's worker on the Miura, a mechanism).
    let chunks = (rayon::current_num_threads() * 4)
        .min(plan.len().div_ceil(256))
        .max(1);
    let chunk_len = plan.len().div_ceil(chunks);
    let partials = (0..chunks)
        .into_par_iter()
        .map(|c| -> Result<(f64, Vec<f64>), ElementError> {
            let mut energy = 0.0f64;
            let mut g = if with_grad {
                vec![0.0; ndofs]
            } else {
                Vec::new()
            };
            for e in c * chunk_len..((c + 1) * chunk_len).min(plan.len()) {
                let x = positions(plan.corners(e));
                // Borrowed from the result, not moved out of it (a 21-DOF element's local
                // evaluation is 3.5 kB).
                let result = kernel(e, &x, order);
                let local = match &result {
                    Ok(local) => local,
                    Err(source) => {
                        return Err(ElementError {
                            kind,
                            element: e,
                            source: *source,
                        });
                    }
                };
                energy += local.energy;
                let block = if order == Order::Hessian {
                    // SAFETY: element e alone owns triplets trip_start[e]..trip_start[e + 1].
                    Some(unsafe { shared.range(plan.trip_start[e], plan.trip_start[e + 1]) })
                } else {
                    None
                };
                plan.condense(e, local, order, &mut g, block);
            }
            Ok((energy, g))
        })
        .collect::<Result<Vec<_>, ElementError>>()?;
    let mut energy = 0.0;
    for (e, g) in partials {
        energy += e;
        if with_grad {
            for (a, b) in grad.iter_mut().zip(&g) {
                *a += b;
            }
        }
    }
    Ok(energy)
}
