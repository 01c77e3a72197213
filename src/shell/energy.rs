//! The total discrete-shell energy of a periodic cell (DESIGN §4): membrane + bending + crease,
//! its rest data, and its evaluation over the reduced unknowns of a gauge.

use serde::{Deserialize, Serialize};

use super::assembly::{
    ElementError, GlobalPattern, PlanEntries, ScatterPlan, assemble_kind, plan_entries,
};
use super::bending::{self, BendingRest};
use super::config::CellConfig;
use super::dofs::{DofMap, Gauge};
use super::hinge::{self, HingeRest};
use super::membrane::{self, MembraneRest};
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

impl ShellEnergy {
    /// The energy of a mesh with flat, unstrained facets. `crease_rest_angles`, one per mesh
    /// edge, gives the rest angle of crease edges (all zero when `None`: the flat pattern);
    /// non-crease edges always rest at zero (facets keep zero rest curvature).
    pub fn new(
        mesh: &PeriodicMesh,
        material: Material,
        crease_model: CreaseModel,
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
        let mut bending = Vec::with_capacity(stencils.len());
        for s in &stencils {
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
        })
    }

    /// The energy folding runs on and crease modes are computed with (paper Sec. 4.2): the
    /// flat pattern with free creases (no crease springs). The one place that builds it.
    pub fn free_creases(mesh: &PeriodicMesh, material: Material) -> Result<Self, EnergyBuildError> {
        Self::new(mesh, material, CreaseModel::Hinge { stiffness: 0.0 }, None)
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
            self.hinges[i].rest_angle =
                dihedral::angle(&x).map_err(|source| EnergyBuildError::Rest {
                    kind: "crease",
                    element: i,
                    source,
                })?;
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
    pub fn for_each_hessian(
        &self,
        config: &CellConfig,
        mut visit: impl FnMut(&[Corner], &[f64], usize),
    ) -> Result<(), ElementError> {
        let p = Projection::None;
        let m = &self.material;
        for (e, (rest, cs)) in self.membrane.iter().zip(&self.membrane_corners).enumerate() {
            let l = membrane::evaluate(rest, m, &config.corners(cs), Order::Hessian, p).map_err(
                |source| ElementError {
                    kind: "membrane",
                    element: e,
                    source,
                },
            )?;
            visit(cs, l.hessian.as_flattened(), 9);
        }
        for (e, (rest, cs)) in self.bending.iter().zip(&self.bending_corners).enumerate() {
            let l = bending::evaluate(rest, m, &config.corners(cs), Order::Hessian, p).map_err(
                |source| ElementError {
                    kind: "bending",
                    element: e,
                    source,
                },
            )?;
            visit(cs, l.hessian.as_flattened(), 18);
        }
        for (e, (rest, cs)) in self.hinges.iter().zip(&self.hinge_corners).enumerate() {
            let l = hinge::evaluate(rest, &config.corners(cs), Order::Hessian, p).map_err(
                |source| ElementError {
                    kind: "crease",
                    element: e,
                    source,
                },
            )?;
            visit(cs, l.hessian.as_flattened(), 12);
        }
        Ok(())
    }
}

/// A shell energy bound to the reduced unknowns of a gauge, with its fixed Hessian pattern.
pub struct ShellSystem {
    energy: ShellEnergy,
    dofs: DofMap,
    membrane_plan: ScatterPlan<3>,
    bending_plan: ScatterPlan<6>,
    hinge_plan: ScatterPlan<4>,
    /// The crease-angle functional Phi = sum_e w_e theta_e over crease edges (folding).
    crease_plan: ScatterPlan<4>,
    crease_edges: Vec<u32>,
    pattern: GlobalPattern,
    triplets: Vec<f64>,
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
        let dofs = DofMap::new(mesh, gauge);
        let membrane_plan = ScatterPlan::new(energy.membrane_corners.clone(), &dofs, 0);
        let t1 = membrane_plan.triplet_count();
        let bending_plan = ScatterPlan::new(energy.bending_corners.clone(), &dofs, t1);
        let t2 = t1 + bending_plan.triplet_count();
        let hinge_plan = ScatterPlan::new(energy.hinge_corners.clone(), &dofs, t2);
        let t3 = t2 + hinge_plan.triplet_count();
        let stencils = mesh.hinge_stencils(|e| e.crease.is_some());
        let crease_edges = stencils.iter().map(|h| h.edge).collect();
        let crease_plan = ScatterPlan::new(stencils.iter().map(|h| h.corners).collect(), &dofs, t3);
        let mut entries = plan_entries(&[&membrane_plan, &bending_plan, &hinge_plan, &crease_plan]);
        // Every unknown gets a diagonal entry, so the pattern is square even where an unknown
        // is untouched (its zero pivot is then reported, not hidden).
        entries.extend((0..dofs.len() as u32).map(|d| (d, d)));
        let pattern = GlobalPattern::new(dofs.len(), &entries);
        let triplets = vec![0.0; pattern.triplets()];
        Self {
            energy,
            dofs,
            membrane_plan,
            bending_plan,
            hinge_plan,
            crease_plan,
            crease_edges,
            pattern,
            triplets,
        }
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

    /// Mutable rest data (e.g. to switch the Hessian projection).
    pub fn energy_mut(&mut self) -> &mut ShellEnergy {
        &mut self.energy
    }

    /// The DOF map.
    pub fn dofs(&self) -> &DofMap {
        &self.dofs
    }

    /// The fixed lower-triangle Hessian pattern.
    pub fn pattern(&self) -> &crate::solve::SymmetricPattern {
        &self.pattern.pattern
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
        let crease = assemble_kind(
            "crease",
            &self.hinge_plan,
            |cs| config.corners(cs),
            |i, x, o| hinge::evaluate(&e.hinges[i], x, o, p),
            order,
            grad,
            trip,
        )?;
        let phi = match functional {
            Some(f) => {
                let (w, hs) = (f.weights, f.hessian_scale);
                f.gradient.fill(0.0);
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
                        for v in l.hessian.as_flattened_mut() {
                            *v *= w[i] * hs;
                        }
                        Ok(l)
                    },
                    order,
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
            self.pattern.gather(trip, h);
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
