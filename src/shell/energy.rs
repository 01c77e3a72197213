//! The total discrete-shell energy of a periodic cell (DESIGN §4): membrane + bending + crease,
//! its rest data, and its evaluation over the reduced unknowns of a gauge.

use crate::kept::Kept;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::assembly::{
    ElementError, GlobalPattern, PlanCliques, PlanShape, ScatterPlan, assemble_kind, plan_cliques,
};
use super::bending::{self, BendingRest};
use super::config::CellConfig;
use super::dofs::{DofMap, Gauge};
use super::hinge::{self, HingeRest};
use super::membrane::{self, MembraneRest};
use super::midedge::{self, MidedgeRest, MidedgeSide};
use super::midedge_hinge;
use super::{Order, Projection, ShellError, dihedral};
use crate::mesh::{Corner, PeriodicMesh};
use crate::pattern::material::Material;

/// How crease edges resist folding.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum CreaseModel {
    /// Crease edges are left out of the shape operator and carry a rotational spring
    /// W = (kappa/2) l (theta - theta0)^2 with `stiffness` = kappa \[N m/(m rad)\]; zero makes
    /// them free hinges (perforated creases, the folding default).
    Hinge {
        /// Rotational stiffness per unit length kappa \[N m / (m rad)\].
        stiffness: f64,
    },
    /// The physical hinge (DESIGN §4 item 3): as `Hinge`, with each crease's kappa its
    /// pattern override ([`PeriodicMesh::crease_stiffness`]) or else the material's
    /// [`Material::crease_hinge_stiffness`]. Mesh independent once the crease is resolved along
    /// its length (the default after the plastic reset).
    Physical,
    /// Crease edges rejoin the shape operator with their rest angle: bending across them costs
    /// what bending the plain sheet costs (the paper's choice, Sec. 5; `crease_model = "paper"`).
    /// That hinge costs about D / (triangle height) per metre of crease, so it stiffens as the
    /// mesh is refined and K does not converge; kept to reproduce the paper.
    MaterialDefault,
}

/// Which discrete shape operator bends the facets (`bending`, `--bending`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BendingModel {
    /// Mid-edge normals (Grinspun et al. 2006, shell::midedge): one extra unknown per edge
    /// (two at a crease edge), solved for with the positions; D exact on any mesh of a flat
    /// sheet, converging under refinement.
    #[default]
    Midedge,
    /// The paper's operator (eq. 2, shell::bending): the dihedral angle split evenly between
    /// the two triangles of an edge; D exact only on one-diagonal meshes (on Delaunay meshes
    /// about 13 % too stiff in bending and 27 % in twist, not shrinking with refinement).
    Paper,
}

impl BendingModel {
    /// Name as written on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            BendingModel::Midedge => "midedge",
            BendingModel::Paper => "paper",
        }
    }
}

/// Edge-unknown slot of side `side` (0, 1) of mesh edge `e` (see [`CellConfig::edges`]).
#[inline]
pub fn edge_slot(e: u32, side: usize) -> u32 {
    2 * e + side as u32
}

/// Energy split by element kind \[J\].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergySplit {
    /// Membrane (stretching) energy.
    pub membrane: f64,
    /// Facet bending energy.
    pub bending: f64,
    /// Crease spring energy.
    pub crease: f64,
}

impl EnergySplit {
    /// Total energy.
    pub fn total(&self) -> f64 {
        self.membrane + self.bending + self.crease
    }
}

/// Problems building the energy of a mesh.
#[derive(Debug, thiserror::Error)]
pub enum EnergyBuildError {
    /// Rest data of an element is invalid (degenerate rest triangle, bad rest angle).
    #[error("{kind} element {element} (triangle/edge index): {source}")]
    Rest {
        /// Element kind.
        kind: &'static str,
        /// Element index.
        element: usize,
        /// The problem.
        source: ShellError,
    },
    /// The material is not physical.
    #[error("material: {0}")]
    Material(String),
    /// The rest-angle list does not match the mesh.
    #[error("{given} rest angles given for {edges} mesh edges")]
    RestAngleCount {
        /// Angles given.
        given: usize,
        /// Mesh edges.
        edges: usize,
    },
}

/// Rest data of every element of a periodic cell.
#[derive(Clone, Debug)]
pub struct ShellEnergy {
    /// The sheet material.
    pub material: Material,
    /// Element Hessian projection for Newton steps; `None` for derivative tests and K.
    pub projection: Projection,
    membrane: Vec<MembraneRest>,
    membrane_corners: Vec<[Corner; 3]>,
    bending: Vec<BendingRest>,
    bending_corners: Vec<[Corner; 6]>,
    hinges: Vec<HingeRest>,
    hinge_corners: Vec<[Corner; 4]>,
    hinge_edges: Vec<u32>,
    /// The facets' shape operator.
    bending_model: BendingModel,
    /// Mid-edge rest data, one per triangle (mid-edge only; `bending` is empty then).
    midedge: Vec<MidedgeRest>,
    /// Edge-unknown slots of each triangle's edges 0, 1, 2 (mid-edge only).
    midedge_slots: Vec<[u32; 3]>,
    /// Slots of the two sides at each crease hinge (mid-edge only).
    hinge_slots: Vec<[u32; 2]>,
    /// Which edge-unknown slots the energy uses (2 x edges; empty for the paper operator).
    slots_used: Vec<bool>,
}

/// Signed dihedral angle of every mesh edge at a configuration \[rad\] (FOLD sign: valley > 0).
pub fn edge_angles(mesh: &PeriodicMesh, config: &CellConfig) -> Result<Vec<f64>, ElementError> {
    mesh.hinge_stencils(|_| true)
        .iter()
        .map(|h| {
            dihedral::angle(&config.corners(&h.corners)).map_err(|source| ElementError {
                kind: "hinge",
                element: h.edge as usize,
                source,
            })
        })
        .collect()
}

/// The angle each crease hinge sees at a configuration \[rad\], one per mesh edge: the
/// dihedral angle of the faces for the paper operator, that of the two sides' mid-edge normals
/// (`theta - phi_side0 - phi_side1`, [`super::midedge_hinge`]) for the mid-edge one. The
/// plastic reset takes these as the crease rest angles.
pub fn crease_angles(
    mesh: &PeriodicMesh,
    config: &CellConfig,
    bending: BendingModel,
) -> Result<Vec<f64>, ElementError> {
    let mut a = edge_angles(mesh, config)?;
    if bending == BendingModel::Midedge {
        for (e, (t, edge)) in a.iter_mut().zip(&mesh.edges).enumerate() {
            if edge.crease.is_some() {
                let e = e as u32;
                *t = dihedral::wrap_angle(
                    *t - config.edge(edge_slot(e, 0)) - config.edge(edge_slot(e, 1)),
                );
            }
        }
    }
    Ok(a)
}

impl ShellEnergy {
    /// The energy of a mesh with flat, unstrained facets and the paper's bending operator
    /// (see [`Self::with_bending`]).
    pub fn new(
        mesh: &PeriodicMesh,
        material: Material,
        crease_model: CreaseModel,
        crease_rest_angles: Option<&[f64]>,
    ) -> Result<Self, EnergyBuildError> {
        Self::with_bending(
            mesh,
            material,
            crease_model,
            BendingModel::Paper,
            crease_rest_angles,
        )
    }

    /// The energy of a mesh with flat, unstrained facets. `crease_rest_angles`, one per mesh
    /// edge, gives the rest angle of crease edges (all zero when `None`: the flat pattern);
    /// non-crease edges always rest at zero (facets keep zero rest curvature). With
    /// [`BendingModel::Midedge`] a crease hinge's rest angle is that of its sides' mid-edge
    /// normals (see [`crease_angles`]).
    pub fn with_bending(
        mesh: &PeriodicMesh,
        material: Material,
        crease_model: CreaseModel,
        bending_model: BendingModel,
        crease_rest_angles: Option<&[f64]>,
    ) -> Result<Self, EnergyBuildError> {
        material.validate().map_err(EnergyBuildError::Material)?;
        if let Some(a) = crease_rest_angles
            && a.len() != mesh.edges.len()
        {
            return Err(EnergyBuildError::RestAngleCount {
                given: a.len(),
                edges: mesh.edges.len(),
            });
        }
        let rest_angle = |e: u32| crease_rest_angles.map_or(0.0, |a| a[e as usize]);
        let is_crease = |e: u32| mesh.edges[e as usize].crease.is_some();
        let hinge_active = !matches!(crease_model, CreaseModel::MaterialDefault);
        // Hinge stiffness of a crease edge [N m/(m rad)].
        let kappa = |e: u32| match crease_model {
            CreaseModel::Hinge { stiffness } => stiffness,
            CreaseModel::Physical => mesh.edges[e as usize]
                .crease
                .and_then(|t| mesh.crease_stiffness_override(t.crease))
                .unwrap_or_else(|| material.crease_hinge_stiffness()),
            CreaseModel::MaterialDefault => 0.0,
        };

        let mut membrane = Vec::with_capacity(mesh.triangles.len());
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let rest = tri.map(|c| mesh.rest_corner(c));
            membrane.push(
                MembraneRest::new(rest).map_err(|source| EnergyBuildError::Rest {
                    kind: "membrane",
                    element: t,
                    source,
                })?,
            );
        }
        let stencils = mesh.bending_stencils();
        let midedge_on = bending_model == BendingModel::Midedge;
        let mut bending = Vec::with_capacity(if midedge_on { 0 } else { stencils.len() });
        let mut midedge = Vec::new();
        let mut midedge_slots = Vec::new();
        let mut slots_used = if midedge_on {
            vec![false; 2 * mesh.edges.len()]
        } else {
            Vec::new()
        };
        for s in stencils.iter().filter(|_| midedge_on) {
            let rest = [0, 1, 2].map(|k| mesh.rest_corner(s.corners[k]));
            let mut sides = [MidedgeSide::Crease; 3];
            let mut slots = [0u32; 3];
            for k in 0..3 {
                let e = s.edges[k];
                let edge = &mesh.edges[e as usize];
                let side = edge
                    .sides
                    .iter()
                    .position(|d| d.triangle == s.triangle && d.local as usize == k)
                    .expect("a triangle is a side of each of its edges");
                if is_crease(e) && hinge_active {
                    sides[k] = MidedgeSide::Crease;
                    slots[k] = edge_slot(e, side);
                } else {
                    sides[k] = MidedgeSide::Smooth {
                        sign: if side == 0 { 1.0 } else { -1.0 },
                        rest_angle: if is_crease(e) { rest_angle(e) } else { 0.0 },
                    };
                    slots[k] = edge_slot(e, 0);
                }
                slots_used[slots[k] as usize] = true;
            }
            midedge.push(MidedgeRest::new(rest, sides).map_err(|source| {
                EnergyBuildError::Rest {
                    kind: "bending",
                    element: s.triangle as usize,
                    source,
                }
            })?);
            midedge_slots.push(slots);
        }
        for s in stencils.iter().filter(|_| !midedge_on) {
            let rest = [0, 1, 2].map(|k| mesh.rest_corner(s.corners[k]));
            let active = s.edges.map(|e| !(is_crease(e) && hinge_active));
            let angles = s
                .edges
                .map(|e| if is_crease(e) { rest_angle(e) } else { 0.0 });
            bending.push(BendingRest::new(rest, active, angles).map_err(|source| {
                EnergyBuildError::Rest {
                    kind: "bending",
                    element: s.triangle as usize,
                    source,
                }
            })?);
        }
        let mut hinges = Vec::new();
        let mut hinge_corners = Vec::new();
        let mut hinge_edges = Vec::new();
        let mut hinge_slots = Vec::new();
        if hinge_active {
            for h in mesh.hinge_stencils(|e| e.crease.is_some()) {
                let stiffness = kappa(h.edge);
                if stiffness == 0.0 {
                    continue;
                }
                let l = (mesh.rest_corner(h.corners[1]) - mesh.rest_corner(h.corners[0])).length();
                hinges.push(HingeRest::new(l, stiffness, rest_angle(h.edge)).map_err(
                    |source| EnergyBuildError::Rest {
                        kind: "crease",
                        element: h.edge as usize,
                        source,
                    },
                )?);
                hinge_corners.push(h.corners);
                hinge_edges.push(h.edge);
                if midedge_on {
                    hinge_slots.push([edge_slot(h.edge, 0), edge_slot(h.edge, 1)]);
                }
            }
        }
        Ok(Self {
            material,
            projection: Projection::None,
            membrane,
            membrane_corners: mesh.triangles.clone(),
            bending,
            bending_corners: stencils.iter().map(|s| s.corners).collect(),
            hinges,
            hinge_corners,
            hinge_edges,
            bending_model,
            midedge,
            midedge_slots,
            hinge_slots,
            slots_used,
        })
    }

    /// The energy folding runs on and crease modes are computed with (paper Sec. 4.2): the
    /// flat pattern with free creases (no crease springs). The one place that builds it.
    pub fn free_creases(mesh: &PeriodicMesh, material: Material) -> Result<Self, EnergyBuildError> {
        Self::free_creases_with(mesh, material, BendingModel::Paper)
    }

    /// [`Self::free_creases`] with a chosen bending operator.
    pub fn free_creases_with(
        mesh: &PeriodicMesh,
        material: Material,
        bending: BendingModel,
    ) -> Result<Self, EnergyBuildError> {
        Self::with_bending(
            mesh,
            material,
            CreaseModel::Hinge { stiffness: 0.0 },
            bending,
            None,
        )
    }

    /// The facets' bending operator.
    pub fn bending_model(&self) -> BendingModel {
        self.bending_model
    }

    /// Which edge-unknown slots the energy uses (2 x edges; empty for the paper operator).
    pub fn edge_slots_used(&self) -> &[bool] {
        &self.slots_used
    }

    /// Mid-edge rest data and edge-unknown slots, one per triangle (empty for the paper
    /// operator).
    pub fn midedge_elements(&self) -> (&[MidedgeRest], &[[u32; 3]]) {
        (&self.midedge, &self.midedge_slots)
    }

    /// Membrane rest data, one per triangle.
    pub fn membrane_rest(&self) -> &[MembraneRest] {
        &self.membrane
    }

    /// Bending rest data and stencil corners, one per triangle.
    pub fn bending_elements(&self) -> (&[BendingRest], &[[Corner; 6]]) {
        (&self.bending, &self.bending_corners)
    }

    /// Crease hinge rest data, stencil corners and mesh edges.
    pub fn hinge_elements(&self) -> (&[HingeRest], &[[Corner; 4]], &[u32]) {
        (&self.hinges, &self.hinge_corners, &self.hinge_edges)
    }

    /// Makes `config` the stress-free rest state of every element: membrane rest metric and
    /// bending rest (metric and every dihedral angle) taken from the deformed triangles. This is
    /// a full plastic reset (facets keep their folded shape), an alternative to the creases-only
    /// reset of DESIGN §6.1 for states whose residual stress would otherwise enter K.
    pub fn make_stress_free_at(&mut self, config: &CellConfig) -> Result<(), EnergyBuildError> {
        let flat = |x: [glam::DVec3; 3]| {
            let (e1, e2) = (x[1] - x[0], x[2] - x[0]);
            let l1 = e1.length();
            let u = e1 / l1;
            [
                glam::DVec2::ZERO,
                glam::DVec2::new(l1, 0.0),
                glam::DVec2::new(e2.dot(u), e2.cross(u).length()),
            ]
        };
        for (t, cs) in self.membrane_corners.iter().enumerate() {
            self.membrane[t] = MembraneRest::new(flat(config.corners(cs))).map_err(|source| {
                EnergyBuildError::Rest {
                    kind: "membrane",
                    element: t,
                    source,
                }
            })?;
        }
        for (t, cs) in self.bending_corners.iter().enumerate() {
            let x = config.corners(cs);
            let rest_err = |source| EnergyBuildError::Rest {
                kind: "bending",
                element: t,
                source,
            };
            if self.bending_model == BendingModel::Midedge {
                let old = self.midedge[t];
                let slots = self.midedge_slots[t];
                let mut sides = old.sides();
                for (k, side) in sides.iter_mut().enumerate() {
                    if let MidedgeSide::Smooth { rest_angle, .. } = side {
                        *rest_angle =
                            dihedral::angle(&[x[(k + 1) % 3], x[(k + 2) % 3], x[k], x[3 + k]])
                                .map_err(rest_err)?;
                    }
                }
                self.midedge[t] = MidedgeRest::new(flat([x[0], x[1], x[2]]), sides)
                    .map_err(rest_err)?
                    .with_rest_phi(slots.map(|s| config.edge(s)));
                continue;
            }
            let old = &self.bending[t];
            let active = old.active();
            let mut angles = [0.0; 3];
            for k in 0..3 {
                angles[k] = dihedral::angle(&[x[(k + 1) % 3], x[(k + 2) % 3], x[k], x[3 + k]])
                    .map_err(|source| EnergyBuildError::Rest {
                        kind: "bending",
                        element: t,
                        source,
                    })?;
            }
            self.bending[t] =
                BendingRest::new(flat([x[0], x[1], x[2]]), active, angles).map_err(|source| {
                    EnergyBuildError::Rest {
                        kind: "bending",
                        element: t,
                        source,
                    }
                })?;
        }
        for (i, cs) in self.hinge_corners.iter().enumerate() {
            let x = config.corners(cs);
            let theta = dihedral::angle(&x).map_err(|source| EnergyBuildError::Rest {
                kind: "crease",
                element: i,
                source,
            })?;
            self.hinges[i].rest_angle = match self.hinge_slots.get(i) {
                Some(&[a, b]) => dihedral::wrap_angle(theta - config.edge(a) - config.edge(b)),
                None => theta,
            };
            self.hinges[i].length = (x[1] - x[0]).length();
        }
        Ok(())
    }

    /// Sets the rest angle of every crease hinge from its mesh edge (baseline folding methods
    /// move the hinge targets step by step).
    pub fn set_hinge_rest_angles(&mut self, rest_angle: impl Fn(u32) -> f64) {
        for (h, &e) in self.hinges.iter_mut().zip(&self.hinge_edges) {
            h.rest_angle = rest_angle(e);
        }
    }

    /// Membrane element corners (the mesh triangles).
    pub fn membrane_corners(&self) -> &[[Corner; 3]] {
        &self.membrane_corners
    }

    /// Evaluates every element with `visit(kind, corners, local)` at a configuration; used by
    /// homogenization, which needs local Hessians against macro fields.
    ///
    /// `visit(corners, slots, hessian, n)`: the element's corners, its edge-unknown slots, and
    /// its n x n Hessian (row-major) in the local order points then slots.
    pub fn for_each_hessian(
        &self,
        config: &CellConfig,
        mut visit: impl FnMut(&[Corner], &[u32], &[f64], usize),
    ) -> Result<(), ElementError> {
        for kind in HessianKind::ALL {
            self.visit_hessians(
                config,
                kind,
                0..self.kind_len(kind),
                &|_, _| true,
                &mut visit,
            )?;
        }
        Ok(())
    }

    /// [`ShellEnergy::for_each_hessian`] in parallel: each kind's elements in at most
    /// `chunks_per_kind` consecutive chunks, each folded in element order into its own
    /// accumulator from `init`. The accumulators come back in chunk order (kinds in
    /// `for_each_hessian`'s order), so combining them in order gives the same bits on every run
    /// whatever the threads' timing.
    pub fn fold_hessians_in_chunks<A: Send>(
        &self,
        config: &CellConfig,
        chunks_per_kind: usize,
        init: impl Fn() -> A + Sync,
        visit: impl Fn(&mut A, &[Corner], &[u32], &[f64], usize) + Sync,
    ) -> Result<Vec<A>, ElementError> {
        self.fold_hessians_in_chunks_where(config, chunks_per_kind, |_| true, init, visit)
    }

    /// [`ShellEnergy::fold_hessians_in_chunks`] over the elements whose corners `keep` accepts;
    /// the others' Hessians are not evaluated.
    pub fn fold_hessians_in_chunks_where<A: Send>(
        &self,
        config: &CellConfig,
        chunks_per_kind: usize,
        keep: impl Fn(&[Corner]) -> bool + Sync,
        init: impl Fn() -> A + Sync,
        visit: impl Fn(&mut A, &[Corner], &[u32], &[f64], usize) + Sync,
    ) -> Result<Vec<A>, ElementError> {
        self.hessian_jobs(chunks_per_kind)
            .into_par_iter()
            .map(|(kind, range)| {
                let mut acc = init();
                self.visit_hessians(config, kind, range, &|_, c| keep(c), &mut |c, s, h, n| {
                    visit(&mut acc, c, s, h, n)
                })?;
                Ok(acc)
            })
            .collect()
    }

    /// Each kind's elements in at most `chunks_per_kind` consecutive ranges, kinds in
    /// [`HessianKind::ALL`] order: the fixed split of the chunked element loops.
    fn hessian_jobs(&self, chunks_per_kind: usize) -> Vec<(HessianKind, std::ops::Range<usize>)> {
        let mut jobs = Vec::new();
        for kind in HessianKind::ALL {
            let len = self.kind_len(kind);
            let size = len.div_ceil(chunks_per_kind.max(1)).max(1);
            for start in (0..len).step_by(size) {
                jobs.push((kind, start..(start + size).min(len)));
            }
        }
        jobs
    }

    fn kind_len(&self, kind: HessianKind) -> usize {
        match kind {
            HessianKind::Membrane => self.membrane.len(),
            HessianKind::Midedge => self.midedge.len(),
            HessianKind::Bending => self.bending.len(),
            HessianKind::Hinge => self.hinges.len(),
        }
    }

    /// Visits the elements `range` of one kind that `keep(element, corners)` accepts (see
    /// [`ShellEnergy::for_each_hessian`]).
    fn visit_hessians(
        &self,
        config: &CellConfig,
        kind: HessianKind,
        range: std::ops::Range<usize>,
        keep: &impl Fn(usize, &[Corner]) -> bool,
        visit: &mut impl FnMut(&[Corner], &[u32], &[f64], usize),
    ) -> Result<(), ElementError> {
        let p = Projection::None;
        let m = &self.material;
        let failed = |kind: &'static str, element: usize| {
            move |source| ElementError {
                kind,
                element,
                source,
            }
        };
        for e in range {
            match kind {
                HessianKind::Membrane => {
                    let cs = &self.membrane_corners[e];
                    if !keep(e, cs) {
                        continue;
                    }
                    let x = config.corners(cs);
                    let l = membrane::evaluate(&self.membrane[e], m, &x, Order::Hessian, p)
                        .map_err(failed("membrane", e))?;
                    visit(cs, &[], l.hessian.as_flattened(), 9);
                }
                HessianKind::Midedge => {
                    let (cs, slots) = (&self.bending_corners[e], &self.midedge_slots[e]);
                    if !keep(e, cs) {
                        continue;
                    }
                    let phi = slots.map(|s| config.edge(s));
                    let x = config.corners(cs);
                    let l = midedge::evaluate(&self.midedge[e], m, &x, &phi, Order::Hessian, p)
                        .map_err(failed("bending", e))?;
                    visit(cs, slots, l.hessian.as_flattened(), 21);
                }
                HessianKind::Bending => {
                    let cs = &self.bending_corners[e];
                    if !keep(e, cs) {
                        continue;
                    }
                    let x = config.corners(cs);
                    let l = bending::evaluate(&self.bending[e], m, &x, Order::Hessian, p)
                        .map_err(failed("bending", e))?;
                    visit(cs, &[], l.hessian.as_flattened(), 18);
                }
                HessianKind::Hinge => {
                    let (rest, cs) = (&self.hinges[e], &self.hinge_corners[e]);
                    if !keep(e, cs) {
                        continue;
                    }
                    let x = config.corners(cs);
                    match self.hinge_slots.get(e) {
                        Some(slots) => {
                            let phi = slots.map(|s| config.edge(s));
                            let l = midedge_hinge::evaluate(rest, &x, phi, Order::Hessian, p)
                                .map_err(failed("crease", e))?;
                            visit(cs, slots, l.hessian.as_flattened(), 14);
                        }
                        None => {
                            let l = hinge::evaluate(rest, &x, Order::Hessian, p)
                                .map_err(failed("crease", e))?;
                            visit(cs, &[], l.hessian.as_flattened(), 12);
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// Copies `config` into `kept`, reusing its buffers (a fold assembles a Hessian every Newton
/// iteration).
fn remember(kept: &mut Option<CellConfig>, config: &CellConfig) {
    match kept {
        Some(k) => {
            k.positions.clone_from(&config.positions);
            k.edges.clone_from(&config.edges);
            (k.ta, k.tb) = (config.ta, config.tb);
        }
        None => *kept = Some(config.clone()),
    }
}

/// The element kinds of [`ShellEnergy::for_each_hessian`], in its order.
#[derive(Clone, Copy, Debug)]
enum HessianKind {
    Membrane,
    Midedge,
    Bending,
    Hinge,
}

impl HessianKind {
    const ALL: [HessianKind; 4] = [
        HessianKind::Membrane,
        HessianKind::Midedge,
        HessianKind::Bending,
        HessianKind::Hinge,
    ];
}

/// What decides a system's Hessian pattern: its unknown count and its plans' shapes.
type PatternKey = (usize, [PlanShape; 6]);

/// The two most recent Hessian patterns, kept for later systems on the same mesh, operator and
/// gauge (homogenizing a mesh again, sweeps, the app): at 21k vertices a pattern took 0.3 s
/// (paper operator) to 0.5 s (mid-edge) to build, and keeping one holds at most 91 MB (paper)
/// or 167 MB (mid-edge) of resident memory (the growth measured once its system was dropped).
static KEPT_PATTERNS: Kept<PatternKey, GlobalPattern> = Kept::new(2);

/// A shell energy bound to the reduced unknowns of a gauge, with its fixed Hessian pattern.
pub struct ShellSystem {
    energy: ShellEnergy,
    dofs: DofMap,
    membrane_plan: ScatterPlan<3>,
    bending_plan: ScatterPlan<6>,
    midedge_plan: ScatterPlan<6, 3>,
    hinge_plan: ScatterPlan<4>,
    midedge_hinge_plan: ScatterPlan<4, 2>,
    /// The crease-angle functional Phi = sum_e w_e theta_e over crease edges (folding).
    crease_plan: ScatterPlan<4>,
    crease_edges: Vec<u32>,
    /// The Hessian pattern and gather lists, built on first use (a gradient-only use, such as
    /// checking that a state is already in equilibrium, never builds them).
    pattern: std::sync::OnceLock<std::sync::Arc<GlobalPattern>>,
    /// Triplet buffer of the Hessian (allocated on the first Hessian evaluation).
    triplets: Vec<f64>,
    /// The state of the last Hessian evaluation, its buffers reused from one evaluation to
    /// the next, and whether `triplets` are that state's whole (not after a failed
    /// evaluation or a change of the energy).
    hessian_at: Option<CellConfig>,
    triplets_current: bool,
    /// Number of triplets of all plans.
    triplet_count: usize,
}

/// A request to evaluate the crease-angle functional Phi(x) = sum_e w_e theta_e(x) over the crease
/// edges (in [`ShellSystem::crease_edges`] order) beside the energy: its value is returned, its
/// reduced gradient written to `gradient`, and `hessian_scale * Hess(Phi)` added to the Hessian.
pub struct CreaseFunctional<'a> {
    /// Weight w_e of each crease edge.
    pub weights: &'a [f64],
    /// Factor of Hess(Phi) added to the assembled Hessian.
    pub hessian_scale: f64,
    /// Output: reduced gradient of Phi.
    pub gradient: &'a mut [f64],
}

impl ShellSystem {
    /// Plans the scatter of every element and builds the fixed sparsity pattern (once).
    pub fn new(energy: ShellEnergy, mesh: &PeriodicMesh, gauge: Gauge) -> Self {
        let dofs = DofMap::with_edges(mesh, gauge, &energy.slots_used);
        let midedge_on = energy.bending_model == BendingModel::Midedge;
        let pick = |on: bool, c: &Vec<[Corner; 6]>| if on { c.clone() } else { Vec::new() };
        let membrane_plan = ScatterPlan::new(energy.membrane_corners.clone(), &dofs, 0);
        let t = membrane_plan.triplet_count();
        let bending_plan = ScatterPlan::new(pick(!midedge_on, &energy.bending_corners), &dofs, t);
        let t = t + bending_plan.triplet_count();
        let midedge_plan = ScatterPlan::with_scalars(
            pick(midedge_on, &energy.bending_corners),
            &energy.midedge_slots,
            &dofs,
            t,
        );
        let t = t + midedge_plan.triplet_count();
        let (plain_hinges, slotted_hinges) = if midedge_on {
            (Vec::new(), energy.hinge_corners.clone())
        } else {
            (energy.hinge_corners.clone(), Vec::new())
        };
        let hinge_plan = ScatterPlan::new(plain_hinges, &dofs, t);
        let t = t + hinge_plan.triplet_count();
        let midedge_hinge_plan =
            ScatterPlan::with_scalars(slotted_hinges, &energy.hinge_slots, &dofs, t);
        let t3 = t + midedge_hinge_plan.triplet_count();
        let stencils = mesh.hinge_stencils(|e| e.crease.is_some());
        let crease_edges = stencils.iter().map(|h| h.edge).collect();
        let crease_plan = ScatterPlan::new(stencils.iter().map(|h| h.corners).collect(), &dofs, t3);
        let triplet_count = t3 + crease_plan.triplet_count();
        Self {
            energy,
            dofs,
            membrane_plan,
            bending_plan,
            midedge_plan,
            hinge_plan,
            midedge_hinge_plan,
            crease_plan,
            crease_edges,
            pattern: std::sync::OnceLock::new(),
            triplets: Vec::new(),
            hessian_at: None,
            triplets_current: false,
            triplet_count,
        }
    }

    /// The fixed pattern and gather lists, built on first use, or taken from a recent system
    /// with the same plans (see [`KEPT_PATTERNS`]).
    fn global_pattern(&self) -> &GlobalPattern {
        self.pattern.get_or_init(|| {
            let key = (
                self.dofs.len(),
                [
                    self.membrane_plan.shape(),
                    self.bending_plan.shape(),
                    self.midedge_plan.shape(),
                    self.hinge_plan.shape(),
                    self.midedge_hinge_plan.shape(),
                    self.crease_plan.shape(),
                ],
            );
            KEPT_PATTERNS.get_or_insert(key, || self.build_pattern())
        })
    }

    /// Builds the pattern and gather lists from the plans' cliques.
    pub(super) fn build_pattern(&self) -> GlobalPattern {
        let mut cliques = plan_cliques(&[
            &self.membrane_plan,
            &self.bending_plan,
            &self.midedge_plan,
            &self.hinge_plan,
            &self.midedge_hinge_plan,
            &self.crease_plan,
        ]);
        // Every unknown gets a diagonal entry, so the pattern is square even where an unknown
        // is untouched (its zero pivot is then reported, not hidden).
        cliques.push_diagonal(self.dofs.len());
        let pattern = GlobalPattern::new(self.dofs.len(), &cliques);
        debug_assert_eq!(pattern.triplets(), self.triplet_count + self.dofs.len());
        pattern
    }

    /// Mesh edges of the crease functional, in weight order.
    pub fn crease_edges(&self) -> &[u32] {
        &self.crease_edges
    }

    /// Corners of the crease hinge stencils, in [`Self::crease_edges`] order.
    pub fn crease_stencil(&self, i: usize) -> &[Corner; 4] {
        self.crease_plan.corners(i)
    }

    /// The energy's rest data.
    pub fn energy(&self) -> &ShellEnergy {
        &self.energy
    }

    /// Gives the rest data back.
    pub fn into_energy(self) -> ShellEnergy {
        self.energy
    }

    /// Mutable rest data (e.g. to switch the Hessian projection; the last Hessian's blocks
    /// are no longer its elements').
    pub fn energy_mut(&mut self) -> &mut ShellEnergy {
        self.triplets_current = false;
        &mut self.energy
    }

    /// [`ShellEnergy::fold_hessians_in_chunks`] at `config`, with each element's local
    /// Hessian taken from the last Hessian evaluation where that was at `config`, without
    /// projection, and the element's block is its local Hessian ([`ScatterPlan::local_block`]:
    /// no lattice-offset term, no repeated or held unknown; there the symmetric part); the
    /// other elements are evaluated. In a chunk the taken elements come first, then the
    /// evaluated ones, each in element order. Returns the accumulators and how many elements
    /// were taken.
    pub fn fold_local_hessians_in_chunks<A: Send>(
        &self,
        config: &CellConfig,
        chunks_per_kind: usize,
        init: impl Fn() -> A + Sync,
        visit: impl Fn(&mut A, &[Corner], &[u32], &[f64], usize) + Sync,
    ) -> Result<(Vec<A>, usize), ElementError> {
        let e = &self.energy;
        let kept = e.projection == Projection::None
            && self.triplets_current
            && self.hessian_at.as_ref() == Some(config);
        let slotted_hinges = !e.hinge_slots.is_empty();
        // The plan of each kind's elements, where it holds them all in the same order.
        let block = |kind: HessianKind, i: usize| -> Option<std::ops::Range<usize>> {
            if !kept {
                return None;
            }
            let (len, range) = match kind {
                HessianKind::Membrane => {
                    (self.membrane_plan.len(), self.membrane_plan.local_block(i))
                }
                HessianKind::Midedge => (self.midedge_plan.len(), self.midedge_plan.local_block(i)),
                HessianKind::Bending => (self.bending_plan.len(), self.bending_plan.local_block(i)),
                HessianKind::Hinge if slotted_hinges => (
                    self.midedge_hinge_plan.len(),
                    self.midedge_hinge_plan.local_block(i),
                ),
                HessianKind::Hinge => (self.hinge_plan.len(), self.hinge_plan.local_block(i)),
            };
            (len == e.kind_len(kind)).then_some(range).flatten()
        };
        e.hessian_jobs(chunks_per_kind)
            .into_par_iter()
            .map(|(kind, range)| {
                let mut acc = init();
                let mut taken = 0usize;
                let mut full = [0.0f64; 21 * 21];
                for i in range.clone() {
                    let Some(r) = block(kind, i) else { continue };
                    taken += 1;
                    let (corners, slots, n): (&[Corner], &[u32], usize) = match kind {
                        HessianKind::Membrane => (&e.membrane_corners[i], &[], 9),
                        HessianKind::Midedge => (&e.bending_corners[i], &e.midedge_slots[i], 21),
                        HessianKind::Bending => (&e.bending_corners[i], &[], 18),
                        HessianKind::Hinge if slotted_hinges => {
                            (&e.hinge_corners[i], &e.hinge_slots[i], 14)
                        }
                        HessianKind::Hinge => (&e.hinge_corners[i], &[], 12),
                    };
                    let packed = &self.triplets[r];
                    debug_assert_eq!(packed.len(), n * (n + 1) / 2);
                    let mut t = 0;
                    for a in 0..n {
                        for b in 0..=a {
                            full[a * n + b] = packed[t];
                            full[b * n + a] = packed[t];
                            t += 1;
                        }
                    }
                    visit(&mut acc, corners, slots, &full[..n * n], n);
                }
                e.visit_hessians(
                    config,
                    kind,
                    range,
                    &|i, _| block(kind, i).is_none(),
                    &mut |c, s, h, n| visit(&mut acc, c, s, h, n),
                )?;
                Ok((acc, taken))
            })
            .collect::<Result<Vec<_>, ElementError>>()
            .map(|parts| {
                let taken = parts.iter().map(|p| p.1).sum();
                (parts.into_iter().map(|p| p.0).collect(), taken)
            })
    }

    /// The DOF map.
    pub fn dofs(&self) -> &DofMap {
        &self.dofs
    }

    /// The fixed lower-triangle Hessian pattern (built on the first call).
    pub fn pattern(&self) -> &crate::solve::SymmetricPattern {
        &self.global_pattern().pattern
    }

    /// Energy, and on request the reduced gradient (`grad`, length = number of unknowns) and
    /// Hessian (`hessian`, values in [`Self::pattern`] order).
    pub fn evaluate(
        &mut self,
        config: &CellConfig,
        order: Order,
        grad: &mut [f64],
        hessian: Option<&mut [f64]>,
    ) -> Result<EnergySplit, ElementError> {
        self.evaluate_with(config, order, grad, hessian, None)
            .map(|(e, _)| e)
    }

    /// As [`Self::evaluate`], with the crease-angle functional evaluated beside it; returns the
    /// energy split and Phi (zero without a request).
    pub fn evaluate_with(
        &mut self,
        config: &CellConfig,
        order: Order,
        grad: &mut [f64],
        hessian: Option<&mut [f64]>,
        functional: Option<CreaseFunctional<'_>>,
    ) -> Result<(EnergySplit, f64), ElementError> {
        grad.fill(0.0);
        let order = if hessian.is_none() && order == Order::Hessian {
            Order::Gradient
        } else {
            order
        };
        if order == Order::Hessian {
            let total = self.global_pattern().triplets();
            if self.triplets.len() != total {
                self.triplets = vec![0.0; total];
            }
            self.triplets_current = false;
        }
        let e = &self.energy;
        let (m, p) = (&e.material, e.projection);
        let trip = &mut self.triplets;
        let membrane = assemble_kind(
            "membrane",
            &self.membrane_plan,
            |cs| config.corners(cs),
            |i, x, o| membrane::evaluate(&e.membrane[i], m, x, o, p),
            order,
            grad,
            trip,
        )?;
        let bending = assemble_kind(
            "bending",
            &self.bending_plan,
            |cs| config.corners(cs),
            |i, x, o| bending::evaluate(&e.bending[i], m, x, o, p),
            order,
            grad,
            trip,
        )?;
        let bending = bending
            + assemble_kind(
                "bending",
                &self.midedge_plan,
                |cs| config.corners(cs),
                |i, x, o| {
                    let phi = e.midedge_slots[i].map(|s| config.edge(s));
                    midedge::evaluate(&e.midedge[i], m, x, &phi, o, p)
                },
                order,
                grad,
                trip,
            )?;
        let crease = assemble_kind(
            "crease",
            &self.hinge_plan,
            |cs| config.corners(cs),
            |i, x, o| hinge::evaluate(&e.hinges[i], x, o, p),
            order,
            grad,
            trip,
        )? + assemble_kind(
            "crease",
            &self.midedge_hinge_plan,
            |cs| config.corners(cs),
            |i, x, o| {
                let phi = e.hinge_slots[i].map(|s| config.edge(s));
                midedge_hinge::evaluate(&e.hinges[i], x, phi, o, p)
            },
            order,
            grad,
            trip,
        )?;
        let phi = match functional {
            Some(f) => {
                let (w, hs) = (f.weights, f.hessian_scale);
                f.gradient.fill(0.0);
                // Without its curvature term (the fold's Gauss-Newton default) Phi's Hessian
                // is not computed: its triplets are zeros.
                let phi_order = if hs == 0.0 && order == Order::Hessian {
                    let (a, b) = self.crease_plan.triplet_range();
                    trip[a..b].fill(0.0);
                    Order::Gradient
                } else {
                    order
                };
                assemble_kind(
                    "crease angle",
                    &self.crease_plan,
                    |cs| config.corners(cs),
                    |i, x, o| {
                        let mut l = dihedral::evaluate(x, o)?;
                        l.energy *= w[i];
                        for g in l.gradient.iter_mut() {
                            *g *= w[i];
                        }
                        if o == Order::Hessian {
                            for v in l.hessian.as_flattened_mut() {
                                *v *= w[i] * hs;
                            }
                        }
                        Ok(l)
                    },
                    phi_order,
                    f.gradient,
                    trip,
                )?
            }
            None => {
                if order == Order::Hessian && !self.crease_plan.is_empty() {
                    let (a, b) = self.crease_plan.triplet_range();
                    trip[a..b].fill(0.0);
                }
                0.0
            }
        };
        if let Some(h) = hessian {
            let pattern = self.pattern.get().expect("built for the Hessian above");
            pattern.gather(trip, h);
            remember(&mut self.hessian_at, config);
            self.triplets_current = true;
        }
        Ok((
            EnergySplit {
                membrane,
                bending,
                crease,
            },
            phi,
        ))
    }
}
