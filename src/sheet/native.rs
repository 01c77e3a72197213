//! The native-scale finite sheet (DESIGN §8, paper Sec. 6.4): the folded, reset cell tiled
//! n x m into a plain mesh with free boundaries and the cell's own energy.
//!
//! Every element of the sheet is a copy of a cell element with the cell's rest data (membrane
//! rest metric, bending rest state, the physical crease hinges with the reset rest angles;
//! DESIGN §6.1), so an interior tile is exactly the periodic cell. Only the boundary differs:
//! a triangle whose edge has no neighbour gets that edge as a free edge of its shape operator
//! ([`MidedgeRest::with_free_edge`], [`BendingRest::without_edge`]), and a crease hinge with one
//! triangle is dropped. The mid-edge unknowns of the cell (slot `2e + side`) become one pair of
//! slots per sheet edge (`2 e_sheet + side`, the side taken from the cell edge the sheet edge
//! copies, so both triangles of a sheet edge agree).

use std::collections::HashMap;

use glam::DVec3;

use super::SheetError;
use super::model::SheetModel;
use super::topology::Topology;
use crate::homogenize::Homogenized;
use crate::mesh::{Corner, PeriodicMesh, obj};
use crate::pattern::material::Material;
use crate::shell::assembly::{ElementError, PlanCliques, ScatterPlan, assemble_kind};
use crate::shell::bending::{self, BendingRest};
use crate::shell::config::CellConfig;
use crate::shell::dofs::DofMap;
use crate::shell::energy::BendingModel;
use crate::shell::hinge::{self, HingeRest};
use crate::shell::membrane::{self, MembraneRest};
use crate::shell::midedge::{self, MidedgeRest};
use crate::shell::{Order, Projection, midedge_hinge};
use crate::solve::CliqueList;

/// A tiled native sheet: rest data per element, its scatter plans and its reference state.
pub struct NativeSheet {
    material: Material,
    tiles: [usize; 2],
    /// Vertex reference positions (the tiled relaxed cell) \[m\].
    reference: CellConfig,
    triangles: Vec<[u32; 3]>,
    /// Tile of each triangle (for the per-cell centroids).
    triangle_tile: Vec<[i32; 2]>,
    /// Flat rest area of each triangle \[m^2\].
    triangle_area: Vec<f64>,
    vertex_weight: Vec<f64>,
    membrane: Vec<MembraneRest>,
    bending: Vec<BendingRest>,
    midedge: Vec<MidedgeRest>,
    midedge_slots: Vec<[u32; 3]>,
    hinges: Vec<HingeRest>,
    hinge_slots: Vec<[u32; 2]>,
    dofs: DofMap,
    membrane_plan: ScatterPlan<3>,
    bending_plan: ScatterPlan<6>,
    midedge_plan: ScatterPlan<6, 3>,
    hinge_plan: ScatterPlan<4>,
    midedge_hinge_plan: ScatterPlan<4, 2>,
}

impl NativeSheet {
    /// Tiles the homogenized cell `h` (its relaxed state and reset energy) of `mesh`
    /// `tiles[0] x tiles[1]` times.
    ///
    /// Fails with [`SheetError::Tiles`] for zero tiles and [`SheetError::NonManifold`] if the
    /// tiled mesh is not a manifold (a broken cell mesh).
    pub fn new(
        mesh: &PeriodicMesh,
        h: &Homogenized,
        material: Material,
        tiles: [usize; 2],
    ) -> Result<Self, SheetError> {
        if tiles[0] == 0 || tiles[1] == 0 {
            return Err(SheetError::Tiles { tiles });
        }
        let r = &h.relaxed;
        let tiled = obj::tile(mesh, &r.positions, r.ta, r.tb, tiles);
        let topo = Topology::new(&tiled.triangles)?;
        let index: HashMap<(u32, [i32; 2]), u32> = tiled
            .source
            .iter()
            .enumerate()
            .map(|(i, &s)| (s, i as u32))
            .collect();
        let energy = &h.energy;
        let bending_model = energy.bending_model();
        let cell_membrane = energy.membrane_rest();
        let (cell_bending, _) = energy.bending_elements();
        let (cell_midedge, cell_slots) = energy.midedge_elements();
        let (cell_hinges, cell_hinge_corners, cell_hinge_edges) = energy.hinge_elements();

        let ne = topo.edge_count();
        let mut edges = vec![0.0; 2 * ne];
        let mut used = vec![false; 2 * ne];
        let tris = &tiled.triangles;
        let mut membrane = Vec::with_capacity(tris.len());
        let mut bending = Vec::new();
        let mut midedge = Vec::new();
        let mut midedge_slots = Vec::new();
        let mut stencils = Vec::with_capacity(tris.len());
        let mut triangle_area = Vec::with_capacity(tris.len());
        let mut vertex_weight = vec![0.0; tiled.positions.len()];
        // Sheet edge of a cell edge copied in a tile: found through the tiled triangle.
        let mut cell_edge_to_sheet: HashMap<(u32, [i32; 2]), u32> = HashMap::new();
        for (t, (tri, &(ct, tile))) in tris.iter().zip(&tiled.triangle_source).enumerate() {
            let ct = ct as usize;
            let m = cell_membrane[ct];
            membrane.push(m);
            triangle_area.push(m.area());
            for &v in tri {
                vertex_weight[v as usize] += m.area() / 3.0;
            }
            let mut corners = [Corner::new(0, [0, 0]); 6];
            for k in 0..3 {
                corners[k] = Corner::new(tri[k], [0, 0]);
                let flap = topo.flap(tris, t as u32, k).unwrap_or(tri[k]);
                corners[3 + k] = Corner::new(flap, [0, 0]);
            }
            stencils.push(corners);
            let cell_edges = mesh.triangle_edges[ct];
            let sheet_edges = topo.triangle_edges[t];
            for k in 0..3 {
                // Hinge stencils are in the frame of their edge's first triangle.
                let first = mesh.edges[cell_edges[k] as usize].sides[0];
                if first.triangle as usize == ct && first.local as usize == k {
                    cell_edge_to_sheet.insert((cell_edges[k], tile), sheet_edges[k]);
                }
            }
            let boundary = sheet_edges.map(|e| topo.is_boundary(e));
            match bending_model {
                BendingModel::Midedge => {
                    let mut rest = cell_midedge[ct];
                    let mut slots = [0u32; 3];
                    for k in 0..3 {
                        let (ce, se) = (cell_edges[k], sheet_edges[k]);
                        let cs = cell_slots[ct][k];
                        let side = (cs - 2 * ce) as usize;
                        slots[k] = 2 * se + side as u32;
                        used[slots[k] as usize] = true;
                        edges[slots[k] as usize] = r.edge(cs);
                        if boundary[k] {
                            rest = rest.with_free_edge(k);
                        }
                    }
                    midedge.push(rest);
                    midedge_slots.push(slots);
                }
                BendingModel::Paper => {
                    let mut rest = cell_bending[ct];
                    for (k, &b) in boundary.iter().enumerate() {
                        if b {
                            rest = rest.without_edge(k);
                        }
                    }
                    bending.push(rest);
                }
            }
        }
        // Crease hinges whose edge has two triangles in the sheet.
        let mut hinges = Vec::new();
        let mut hinge_corners = Vec::new();
        let mut hinge_slots = Vec::new();
        for tj in 0..tiles[1] as i32 {
            for ti in 0..tiles[0] as i32 {
                for ((rest, cs), &ce) in cell_hinges
                    .iter()
                    .zip(cell_hinge_corners)
                    .zip(cell_hinge_edges)
                {
                    let ids: Option<Vec<u32>> = cs
                        .iter()
                        .map(|c| {
                            index
                                .get(&(c.vertex, [ti + c.offset[0], tj + c.offset[1]]))
                                .copied()
                        })
                        .collect();
                    let Some(ids) = ids else { continue };
                    // The sheet edge the hinge copies: that of the copy, in this tile, of the
                    // cell edge's first triangle.
                    let Some(&se) = cell_edge_to_sheet.get(&(ce, [ti, tj])) else {
                        continue;
                    };
                    if topo.is_boundary(se) {
                        continue;
                    }
                    let [a, b] = topo.ends[se as usize];
                    if !((a == ids[0] && b == ids[1]) || (a == ids[1] && b == ids[0])) {
                        continue;
                    }
                    hinges.push(*rest);
                    hinge_corners.push([0, 1, 2, 3].map(|k| Corner::new(ids[k], [0, 0])));
                    if bending_model == BendingModel::Midedge {
                        let s = [2 * se, 2 * se + 1];
                        for (side, &slot) in s.iter().enumerate() {
                            used[slot as usize] = true;
                            edges[slot as usize] = r.edge(2 * ce + side as u32);
                        }
                        hinge_slots.push(s);
                    }
                }
            }
        }
        let dofs = DofMap::plain(tiled.positions.len(), &used);
        let midedge_on = bending_model == BendingModel::Midedge;
        let pick = |on: bool| if on { stencils.clone() } else { Vec::new() };
        let membrane_plan = ScatterPlan::new(
            tris.iter()
                .map(|t| t.map(|v| Corner::new(v, [0, 0])))
                .collect(),
            &dofs,
            0,
        );
        let t0 = membrane_plan.triplet_count();
        let bending_plan = ScatterPlan::new(pick(!midedge_on), &dofs, t0);
        let t0 = t0 + bending_plan.triplet_count();
        let midedge_plan = ScatterPlan::with_scalars(pick(midedge_on), &midedge_slots, &dofs, t0);
        let t0 = t0 + midedge_plan.triplet_count();
        let (plain, slotted) = if midedge_on {
            (Vec::new(), hinge_corners)
        } else {
            (hinge_corners, Vec::new())
        };
        let hinge_plan = ScatterPlan::new(plain, &dofs, t0);
        let t0 = t0 + hinge_plan.triplet_count();
        let midedge_hinge_plan = ScatterPlan::with_scalars(slotted, &hinge_slots, &dofs, t0);
        Ok(Self {
            material,
            tiles,
            reference: CellConfig {
                positions: tiled.positions,
                ta: DVec3::ZERO,
                tb: DVec3::ZERO,
                edges: if midedge_on { edges } else { Vec::new() },
            },
            triangles: tiled.triangles,
            triangle_tile: tiled.triangle_source.iter().map(|s| s.1).collect(),
            triangle_area,
            vertex_weight,
            membrane,
            bending,
            midedge,
            midedge_slots,
            hinges,
            hinge_slots,
            dofs,
            membrane_plan,
            bending_plan,
            midedge_plan,
            hinge_plan,
            midedge_hinge_plan,
        })
    }

    /// Tiles along a and b.
    pub fn tiles(&self) -> [usize; 2] {
        self.tiles
    }

    /// Number of crease hinges in the sheet.
    pub fn hinge_count(&self) -> usize {
        self.hinges.len()
    }

    /// The area-weighted centroid of each tile at a state, row-major over tiles (`j * n + i`)
    /// \[m\]: the native sheet's mid-surface samples (DESIGN §8).
    pub fn tile_centroids(&self, state: &CellConfig) -> Vec<DVec3> {
        super::metrics::tile_centroids(
            &self.triangles,
            &self.triangle_tile,
            &self.triangle_area,
            self.tiles,
            &state.positions,
        )
    }
}

impl SheetModel for NativeSheet {
    fn dofs(&self) -> &DofMap {
        &self.dofs
    }

    fn reference(&self) -> &CellConfig {
        &self.reference
    }

    fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    fn vertex_weights(&self) -> &[f64] {
        &self.vertex_weight
    }

    fn cliques(&self) -> CliqueList {
        crate::shell::assembly::plan_cliques(&[
            &self.membrane_plan,
            &self.bending_plan,
            &self.midedge_plan,
            &self.hinge_plan,
            &self.midedge_hinge_plan,
        ])
    }

    fn evaluate(
        &self,
        config: &CellConfig,
        order: Order,
        grad: &mut [f64],
        trip: &mut [f64],
    ) -> Result<f64, ElementError> {
        let m = &self.material;
        let p = Projection::None;
        let pos = |cs: &[Corner; 3]| config.corners(cs);
        let mut e = assemble_kind(
            "membrane",
            &self.membrane_plan,
            pos,
            |i, x, o| membrane::evaluate(&self.membrane[i], m, x, o, p),
            order,
            grad,
            trip,
        )?;
        e += assemble_kind(
            "bending",
            &self.bending_plan,
            |cs| config.corners(cs),
            |i, x, o| bending::evaluate(&self.bending[i], m, x, o, p),
            order,
            grad,
            trip,
        )?;
        e += assemble_kind(
            "bending",
            &self.midedge_plan,
            |cs| config.corners(cs),
            |i, x, o| {
                let phi = self.midedge_slots[i].map(|s| config.edge(s));
                midedge::evaluate(&self.midedge[i], m, x, &phi, o, p)
            },
            order,
            grad,
            trip,
        )?;
        e += assemble_kind(
            "crease",
            &self.hinge_plan,
            |cs| config.corners(cs),
            |i, x, o| hinge::evaluate(&self.hinges[i], x, o, p),
            order,
            grad,
            trip,
        )?;
        e += assemble_kind(
            "crease",
            &self.midedge_hinge_plan,
            |cs| config.corners(cs),
            |i, x, o| {
                let phi = self.hinge_slots[i].map(|s| config.edge(s));
                midedge_hinge::evaluate(&self.hinges[i], x, phi, o, p)
            },
            order,
            grad,
            trip,
        )?;
        Ok(e)
    }

    fn triplet_count(&self) -> usize {
        self.midedge_hinge_plan.triplet_range().1
    }
}
