//! The homogenized plate (DESIGN §8): a flat, coarse, structured triangle mesh of the tiled
//! sheet's outline, each triangle carrying the homogenized energy of [`super::plate`].
//!
//! The outline is the parallelogram `origin + u n t_a + v m t_b`, u, v in \[0, 1\], of the
//! folded cell's tiling vectors (K is per unit area of that plane), at the height of K's
//! reference plane. The grid's quads are all split along the same diagonal: the paper's part of
//! the shape operator is then exact for a flat plate (DESIGN §4 item 2), and the mid-edge tilts
//! give the free edges their natural boundary condition. The diagonal is the quads' shorter one
//! (on a rectangle grid the (i, j)-(i+1, j+1) one): on the tri-wing's 60 deg rhombus the longer
//! one would make every triangle 30-30-120 deg, the shorter one makes them equilateral.

use glam::DVec3;

use super::SheetError;
use super::model::SheetModel;
use super::plate::{self, PlateRest, PlateSide};
use super::topology::Topology;
use crate::mesh::Corner;
use crate::shell::Order;
use crate::shell::assembly::{ElementError, PlanCliques, ScatterPlan, assemble_kind};
use crate::shell::config::CellConfig;
use crate::shell::dofs::DofMap;
use crate::solve::CliqueList;
use crate::stiffness::PlateStiffness;

/// The homogenized plate of an n x m sheet.
pub struct PlateSheet {
    k: [[f64; 6]; 6],
    tiles: [usize; 2],
    triangle_tile: Vec<[i32; 2]>,
    triangle_area: Vec<f64>,
    /// Grid divisions along t_a and t_b.
    divisions: [usize; 2],
    /// The quads are split along (i+1, j)-(i, j+1) instead of (i, j)-(i+1, j+1).
    anti_diagonal: bool,
    origin: DVec3,
    /// The sheet's sides `n t_a`, `m t_b` \[m\].
    sides: [DVec3; 2],
    reference: CellConfig,
    triangles: Vec<[u32; 3]>,
    rest: Vec<PlateRest>,
    slots: Vec<[u32; 3]>,
    vertex_weight: Vec<f64>,
    dofs: DofMap,
    plan: ScatterPlan<6, 3>,
}

impl PlateSheet {
    /// A plate of stiffness `k` on the parallelogram `origin + [0, 1] sides[0] + [0, 1]
    /// sides[1]` (level, z = origin.z) of `tiles[0] x tiles[1]` cells, meshed with about
    /// `target_triangles` triangles on a grid that follows the tile boundaries (so each plate
    /// triangle belongs to one tile).
    ///
    /// Fails with [`SheetError::Outline`] when the sides are parallel, not level or not finite,
    /// and with [`SheetError::NonFiniteStiffness`] for a K with NaN or infinite entries.
    pub fn new(
        k: &PlateStiffness,
        origin: DVec3,
        sides: [DVec3; 2],
        tiles: [usize; 2],
        target_triangles: usize,
    ) -> Result<Self, SheetError> {
        if tiles[0] == 0 || tiles[1] == 0 {
            return Err(SheetError::Tiles { tiles });
        }
        if k.k.iter().flatten().any(|v| !v.is_finite()) {
            return Err(SheetError::NonFiniteStiffness);
        }
        let cross = sides[0].cross(sides[1]);
        let area = cross.z.abs();
        let scale = sides[0].length() * sides[1].length();
        if !(origin.is_finite()
            && sides
                .iter()
                .all(|s| s.is_finite() && s.z.abs() <= 1e-9 * s.length())
            && area > 1e-9 * scale)
        {
            return Err(SheetError::Outline);
        }
        // Counter-clockwise corners need sides[0] x sides[1] along +z.
        let (s0, s1, t0, t1, swapped) = if cross.z > 0.0 {
            (sides[0], sides[1], tiles[0], tiles[1], false)
        } else {
            (sides[1], sides[0], tiles[1], tiles[0], true)
        };
        let ratio = s0.length() / s1.length();
        let cells = (target_triangles.max(8) as f64 / 2.0).max(4.0);
        let per = |n: f64, t: usize| ((n / t as f64).round() as usize).clamp(1, 2000);
        let (ku, kv) = (
            per((cells * ratio).sqrt(), t0),
            per((cells / ratio).sqrt(), t1),
        );
        let (nu, nv) = ((ku * t0).max(2), (kv * t1).max(2));
        let (ku, kv) = (nu / t0, nv / t1);
        let id = |i: usize, j: usize| (j * (nu + 1) + i) as u32;
        let mut positions = Vec::with_capacity((nu + 1) * (nv + 1));
        for j in 0..=nv {
            for i in 0..=nu {
                positions.push(origin + (i as f64 / nu as f64) * s0 + (j as f64 / nv as f64) * s1);
            }
        }
        // The shorter diagonal of a grid quad (the other on a tie: a rectangle keeps its grid).
        let (du, dv) = (s0 / nu as f64, s1 / nv as f64);
        let anti_diagonal = (du - dv).length() < (1.0 - 1e-9) * (du + dv).length();
        let mut triangles = Vec::with_capacity(2 * nu * nv);
        let mut triangle_tile = Vec::with_capacity(2 * nu * nv);
        for j in 0..nv {
            for i in 0..nu {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                if anti_diagonal {
                    triangles.push([a, b, d]);
                    triangles.push([b, c, d]);
                } else {
                    triangles.push([a, b, c]);
                    triangles.push([a, c, d]);
                }
                let (ti, tj) = ((i / ku) as i32, (j / kv) as i32);
                let tile = if swapped { [tj, ti] } else { [ti, tj] };
                triangle_tile.push(tile);
                triangle_tile.push(tile);
            }
        }
        let topo = Topology::new(&triangles)?;
        let mut rest = Vec::with_capacity(triangles.len());
        let mut slots = Vec::with_capacity(triangles.len());
        let mut stencils = Vec::with_capacity(triangles.len());
        let mut vertex_weight = vec![0.0; positions.len()];
        for (t, tri) in triangles.iter().enumerate() {
            let mut psides = [PlateSide::Free; 3];
            let mut corners = [Corner::new(0, [0, 0]); 6];
            for k in 0..3 {
                corners[k] = Corner::new(tri[k], [0, 0]);
                let flap = topo.flap(&triangles, t as u32, k);
                corners[3 + k] = Corner::new(flap.unwrap_or(tri[k]), [0, 0]);
                if flap.is_some() {
                    let sign = if topo.side_index(t as u32, k) == 0 {
                        1.0
                    } else {
                        -1.0
                    };
                    psides[k] = PlateSide::Interior { sign };
                }
            }
            let xy = tri.map(|v| positions[v as usize].truncate());
            let r = PlateRest::new(xy, psides).map_err(|source| SheetError::Element {
                kind: "plate",
                element: t,
                source,
            })?;
            for &v in tri {
                vertex_weight[v as usize] += r.area() / 3.0;
            }
            rest.push(r);
            slots.push(topo.triangle_edges[t]);
            stencils.push(corners);
        }
        let used = vec![true; topo.edge_count()];
        let dofs = DofMap::plain(positions.len(), &used);
        let plan = ScatterPlan::with_scalars(stencils, &slots, &dofs, 0);
        let triangle_area = rest.iter().map(|r| r.area()).collect();
        Ok(Self {
            k: k.k,
            tiles,
            triangle_tile,
            triangle_area,
            divisions: [nu, nv],
            anti_diagonal,
            origin,
            sides: [s0, s1],
            reference: CellConfig {
                positions,
                ta: DVec3::ZERO,
                tb: DVec3::ZERO,
                edges: vec![0.0; topo.edge_count()],
            },
            triangles,
            rest,
            slots,
            vertex_weight,
            dofs,
            plan,
        })
    }

    /// Grid divisions along the outline's two sides (taken counter-clockwise).
    pub fn divisions(&self) -> [usize; 2] {
        self.divisions
    }

    /// The deformed position of the plate point whose reference position is `p` (projected on
    /// the reference plane; clamped to the outline) \[m\].
    pub fn sample(&self, state: &CellConfig, p: DVec3) -> DVec3 {
        let [s0, s1] = self.sides;
        let d = (p - self.origin).truncate();
        let (a, b) = (s0.truncate(), s1.truncate());
        let det = a.perp_dot(b);
        let u = (d.perp_dot(b) / det).clamp(0.0, 1.0);
        let v = (a.perp_dot(d) / det).clamp(0.0, 1.0);
        let [nu, nv] = self.divisions;
        let (fu, fv) = (u * nu as f64, v * nv as f64);
        let i = (fu.floor() as usize).min(nu - 1);
        let j = (fv.floor() as usize).min(nv - 1);
        let (x, y) = (fu - i as f64, fv - j as f64);
        let id = |i: usize, j: usize| state.positions[j * (nu + 1) + i];
        let (p00, p10, p11, p01) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
        if self.anti_diagonal {
            // Triangles (00, 10, 01) below the anti-diagonal (x + y <= 1), (10, 11, 01) above.
            return if x + y <= 1.0 {
                p00 + x * (p10 - p00) + y * (p01 - p00)
            } else {
                p11 + (1.0 - x) * (p01 - p11) + (1.0 - y) * (p10 - p11)
            };
        }
        // Triangles (00, 10, 11) below the diagonal (x >= y), (00, 11, 01) above it.
        if x >= y {
            p00 + x * (p10 - p00) + y * (p11 - p10)
        } else {
            p00 + y * (p01 - p00) + x * (p11 - p01)
        }
    }

    /// The area-weighted centroid of each tile's part of the plate at a state, row-major over
    /// tiles (`j * n + i`) \[m\]: the homogenized counterpart of the native cells' centroids.
    pub fn tile_centroids(&self, state: &CellConfig) -> Vec<DVec3> {
        super::metrics::tile_centroids(
            &self.triangles,
            &self.triangle_tile,
            &self.triangle_area,
            self.tiles,
            &state.positions,
        )
    }

    /// The generalized strains `s` of every triangle at a state (for reports).
    pub fn strains(&self, state: &CellConfig) -> Result<Vec<[f64; 6]>, SheetError> {
        (0..self.rest.len())
            .map(|t| {
                let x = state.corners(self.plan.corners(t));
                let phi = self.slots[t].map(|s| state.edge(s));
                plate::strains(&self.rest[t], &x, &phi).map_err(|source| SheetError::Element {
                    kind: "plate",
                    element: t,
                    source,
                })
            })
            .collect()
    }
}

impl SheetModel for PlateSheet {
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
        let mut out = CliqueList::new();
        self.plan.push_cliques(&mut out);
        out
    }

    fn triplet_count(&self) -> usize {
        self.plan.triplet_count()
    }

    fn evaluate(
        &self,
        config: &CellConfig,
        order: Order,
        grad: &mut [f64],
        trip: &mut [f64],
    ) -> Result<f64, ElementError> {
        assemble_kind(
            "plate",
            &self.plan,
            |cs| config.corners(cs),
            |i, x, o| {
                let phi = self.slots[i].map(|s| config.edge(s));
                plate::evaluate(&self.rest[i], &self.k, x, &phi, o)
            },
            order,
            grad,
            trip,
        )
    }
}
