//! Centrosymmetry of a folded periodic cell (paper Sec. 6.2, eq. 34).
//!
//! A periodic surface is centrosymmetric when some point `x0` maps it onto itself by point
//! inversion `x -> 2 x0 - x`. Non-centrosymmetry is necessary for stretch-bend coupling
//! (B != 0), so this test explains (or questions) the B a homogenization produced.
//!
//! # Method
//!
//! The surface is the cell mesh (master vertices `x_v`, triangles of corners whose positions
//! are `x_v + i t_a + j t_b`) repeated over the whole lattice `m t_a + n t_b`. Starting from the
//! area-weighted centroid of the cell mesh, every master vertex is reflected,
//! `y_i = 2 x0 - x_i`, and its closest point `c_i` on the *periodic* surface is found
//! (the reflected cell reaches into neighbouring cells). With `u_i = y_i - c_i` and
//! `d_i = |u_i|`:
//!
//! - Each query point is first reduced into the cell's frame by an integer lattice
//!   translation (lattice coordinates from the orthogonal projection onto span(t_a, t_b)), and
//!   the cell's triangles are searched in a bounding-volume hierarchy, translated over every
//!   lattice offset that can lie within half a cell of the query (5 x 5 offsets for a cell
//!   mesh that spans about one cell); the root box test prunes the far offsets at once.
//! - The centre update. The paper writes `x0 <- x0 + u_avg`. Moving `x0` by `delta` moves
//!   every `y_i` by `2 delta`, and a reflected point that lies a distance `d` above the
//!   surface needs to come *down* by `d`, so that update has the wrong sign and twice the size
//!   (it diverges on a symmetric cell started off-centre). The fixed point it aims at,
//!   `u_avg = 0`, is the stationarity condition of `sum_i d_i^2` (since `u_i = d_i grad d_i`),
//!   and we reach it by Gauss-Newton steps on that sum:
//!   `delta = -1/2 G^+ u_avg`, `G = mean(g_i g_i^T)`, `g_i = u_i / d_i` (the triangle normal
//!   where `d_i = 0`), with a pseudo-inverse for directions the surface does not constrain
//!   (a straight pleat slides along its creases) and step halving when `sum d_i^2` would rise.
//! - Stopping: `|u_avg| < convergence_tolerance * L` (default `1e-5 L`; the paper's
//!   `eps_cs = 1e-5` made relative to the boundary length), or `max_iterations`, or no step
//!   that decreases `sum d_i^2` (reported as not converged).
//!
//! # Verdict
//!
//! `d_avg = mean d_i` is reported as `d_avg / L`, with `L` the cell boundary length given by
//! the caller (the paper's `L`; [`crate::Lattice::perimeter`] of the flat cell).
//! The paper calls a cell centrosymmetric when `d_avg < 0.1 L`. For a square cell of side `a`
//! that allows an average mismatch of 0.4 a, i.e. it accepts almost anything, so the verdict
//! here ([`CentrosymmetryReport::centrosymmetric`]) uses the strict threshold
//! `d_avg / L < 1e-3` (default of [`CentrosymmetrySettings::strict_threshold`]); the paper's
//! verdict is reported beside it as `centrosymmetric_paper`. A fold computed to a Newton
//! tolerance and a curved surface sampled by a mesh that is not itself symmetric give
//! `d_avg / L` far below 1e-3 when the folded shape is centrosymmetric.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::linalg;
use crate::mesh::Corner;

/// Settings of [`check`]; every field has a default (serde `default`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CentrosymmetrySettings {
    /// Stop when `|u_avg| < convergence_tolerance * L`. Default 1e-5.
    pub convergence_tolerance: f64,
    /// Maximal number of centre updates. Default 100.
    pub max_iterations: usize,
    /// Verdict: centrosymmetric when `d_avg / L < strict_threshold`. Default 1e-3.
    pub strict_threshold: f64,
    /// The paper's threshold on `d_avg / L` (reported as `centrosymmetric_paper`). Default 0.1.
    pub paper_threshold: f64,
}

impl Default for CentrosymmetrySettings {
    fn default() -> Self {
        Self {
            convergence_tolerance: 1e-5,
            max_iterations: 100,
            strict_threshold: 1e-3,
            paper_threshold: 0.1,
        }
    }
}

/// Result of [`check`]; lengths in metres, field names are the JSON keys.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CentrosymmetryReport {
    /// The centre of inversion found, x0 \[m\].
    pub center: DVec3,
    /// Mean distance of the reflected vertices from the periodic surface, d_avg \[m\].
    pub d_avg: f64,
    /// Largest distance, d_max \[m\].
    pub d_max: f64,
    /// d_avg / L \[-\].
    pub d_avg_over_l: f64,
    /// d_max / L \[-\].
    pub d_max_over_l: f64,
    /// The boundary length L used \[m\].
    pub boundary_length: f64,
    /// Centre updates taken.
    pub iterations: usize,
    /// Whether `|u_avg| < convergence_tolerance * L` was reached.
    pub converged: bool,
    /// Final |u_avg| / L \[-\].
    pub u_avg_over_l: f64,
    /// Verdict with the strict threshold: `d_avg / L < strict_threshold`.
    pub centrosymmetric: bool,
    /// Verdict with the paper's threshold: `d_avg / L < paper_threshold` (very lax).
    pub centrosymmetric_paper: bool,
    /// Strict threshold on d_avg / L used.
    pub strict_threshold: f64,
    /// Paper threshold on d_avg / L used.
    pub paper_threshold: f64,
}

/// Problems with the input of [`check`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CentrosymmetryError {
    /// No vertices or no triangles.
    #[error("the cell mesh is empty")]
    EmptyMesh,
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} refers to a vertex index out of range")]
    BadVertexIndex {
        /// Triangle index.
        triangle: usize,
    },
    /// A position or tiling vector is NaN or infinite.
    #[error("non-finite vertex position or tiling vector")]
    NonFinite,
    /// The tiling vectors are (nearly) parallel or zero.
    #[error("the tiling vectors t_a, t_b are degenerate (|t_a x t_b| = {area:.3e} m^2)")]
    DegenerateTiling {
        /// |t_a x t_b| \[m^2\].
        area: f64,
    },
    /// The boundary length is not positive and finite.
    #[error("boundary length L must be positive, got {0}")]
    BadBoundaryLength(f64),
}

/// Closest point to `p` on the triangle `(a, b, c)` (Voronoi-region walk; degenerate triangles
/// fall back to their edges).
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a; // vertex region a
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b; // vertex region b
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 && d1 - d3 > 0.0 {
        return a + ab * (d1 / (d1 - d3)); // edge ab
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c; // vertex region c
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 && d2 - d6 > 0.0 {
        return a + ac * (d2 / (d2 - d6)); // edge ac
    }
    let va = d3 * d6 - d5 * d4;
    let e1 = d4 - d3;
    let e2 = d5 - d6;
    if va <= 0.0 && e1 >= 0.0 && e2 >= 0.0 && e1 + e2 > 0.0 {
        return b + (c - b) * (e1 / (e1 + e2)); // edge bc
    }
    let denom = va + vb + vc;
    if denom > 0.0 {
        let v = vb / denom;
        let w = vc / denom;
        return a + ab * v + ac * w; // face interior
    }
    // Degenerate (zero-area) triangle: best of the three segments.
    let seg = |s: DVec3, e: DVec3| {
        let d = e - s;
        let l2 = d.length_squared();
        let t = if l2 > 0.0 {
            ((p - s).dot(d) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        s + d * t
    };
    [seg(a, b), seg(b, c), seg(c, a)]
        .into_iter()
        .min_by(|x, y| x.distance_squared(p).total_cmp(&y.distance_squared(p)))
        .unwrap_or(a)
}

#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: DVec3,
    hi: DVec3,
}

impl Aabb {
    fn empty() -> Self {
        Self {
            lo: DVec3::splat(f64::INFINITY),
            hi: DVec3::splat(f64::NEG_INFINITY),
        }
    }

    fn grow(&mut self, p: DVec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    fn dist2(&self, p: DVec3) -> f64 {
        let d = (self.lo - p).max(p - self.hi).max(DVec3::ZERO);
        d.length_squared()
    }
}

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// Leaf: first triangle (into `order`) and count; inner: `count == 0`, children at
    /// `first` and `first + 1`.
    first: u32,
    count: u32,
}

/// A bounding-volume hierarchy over a triangle soup, for closest-point queries.
struct Bvh {
    tris: Vec<[DVec3; 3]>,
    /// Unit normal and offset `n . x = c` of each triangle's plane (zero for degenerate ones),
    /// for a cheap lower bound on the distance before the exact closest point.
    planes: Vec<(DVec3, f64)>,
    order: Vec<u32>,
    nodes: Vec<Node>,
}

const LEAF_SIZE: usize = 4;

impl Bvh {
    fn new(tris: Vec<[DVec3; 3]>) -> Self {
        let centroids: Vec<DVec3> = tris.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let mut nodes = vec![Node {
            bounds: Aabb::empty(),
            first: 0,
            count: 0,
        }];
        // Iterative build: (node index, range start, range end).
        let mut stack = vec![(0usize, 0usize, tris.len())];
        while let Some((ni, s, e)) = stack.pop() {
            let mut bounds = Aabb::empty();
            let mut cbounds = Aabb::empty();
            for &t in &order[s..e] {
                for p in tris[t as usize] {
                    bounds.grow(p);
                }
                cbounds.grow(centroids[t as usize]);
            }
            nodes[ni].bounds = bounds;
            if e - s <= LEAF_SIZE {
                nodes[ni].first = s as u32;
                nodes[ni].count = (e - s) as u32;
                continue;
            }
            let ext = cbounds.hi - cbounds.lo;
            let axis = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let mid = s + (e - s) / 2;
            order[s..e].select_nth_unstable_by(mid - s, |&i, &j| {
                centroids[i as usize][axis].total_cmp(&centroids[j as usize][axis])
            });
            let left = nodes.len();
            nodes.push(Node {
                bounds: Aabb::empty(),
                first: 0,
                count: 0,
            });
            nodes.push(Node {
                bounds: Aabb::empty(),
                first: 0,
                count: 0,
            });
            nodes[ni].first = left as u32;
            nodes[ni].count = 0;
            stack.push((left, s, mid));
            stack.push((left + 1, mid, e));
        }
        let planes = tris
            .iter()
            .map(|t| {
                let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
                (n, n.dot(t[0]))
            })
            .collect();
        Self {
            tris,
            planes,
            order,
            nodes,
        }
    }

    fn root_bounds(&self) -> Aabb {
        self.nodes[0].bounds
    }

    /// Improves `best = (distance^2, point, triangle)` with the closest point to `p` if it is
    /// nearer than `best.0`.
    fn closest(&self, p: DVec3, best: &mut (f64, DVec3, u32)) {
        let mut stack: [u32; 64] = [0; 64];
        let mut top = 1usize;
        stack[0] = 0;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if node.bounds.dist2(p) >= best.0 {
                continue;
            }
            if node.count > 0 {
                let s = node.first as usize;
                for &t in &self.order[s..s + node.count as usize] {
                    let (n, off) = self.planes[t as usize];
                    let h = n.dot(p) - off;
                    if h * h >= best.0 {
                        continue;
                    }
                    let [a, b, c] = self.tris[t as usize];
                    let q = closest_point_on_triangle(p, a, b, c);
                    let d2 = q.distance_squared(p);
                    if d2 < best.0 {
                        *best = (d2, q, t);
                    }
                }
            } else {
                let l = node.first;
                let dl = self.nodes[l as usize].bounds.dist2(p);
                let dr = self.nodes[l as usize + 1].bounds.dist2(p);
                // Push the farther child first so the nearer is visited first.
                let (near, far) = if dl <= dr { (l, l + 1) } else { (l + 1, l) };
                if top + 2 <= stack.len() {
                    stack[top] = far;
                    stack[top + 1] = near;
                    top += 2;
                }
            }
        }
    }
}

/// The cell mesh repeated over the lattice, for closest-point queries.
struct PeriodicSurface {
    bvh: Bvh,
    normals: Vec<DVec3>,
    t_a: DVec3,
    t_b: DVec3,
    /// Inverse Gram matrix of (t_a, t_b), for lattice coordinates.
    gram_inv: [[f64; 2]; 2],
    /// Lattice coordinates of the centre of the mesh's extent.
    center_uv: [f64; 2],
    /// Lattice offsets to search, nearest first.
    offsets: Vec<(i32, i32)>,
}

impl PeriodicSurface {
    fn new(tris: Vec<[DVec3; 3]>, t_a: DVec3, t_b: DVec3) -> Self {
        let g = [[t_a.dot(t_a), t_a.dot(t_b)], [t_a.dot(t_b), t_b.dot(t_b)]];
        let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
        let gram_inv = [
            [g[1][1] / det, -g[0][1] / det],
            [-g[1][0] / det, g[0][0] / det],
        ];
        let normals = tris
            .iter()
            .map(|t| (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero())
            .collect();
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        let uv_of = |p: DVec3| {
            let r = [t_a.dot(p), t_b.dot(p)];
            [
                gram_inv[0][0] * r[0] + gram_inv[0][1] * r[1],
                gram_inv[1][0] * r[0] + gram_inv[1][1] * r[1],
            ]
        };
        for t in &tris {
            for &p in t {
                let uv = uv_of(p);
                for k in 0..2 {
                    lo[k] = lo[k].min(uv[k]);
                    hi[k] = hi[k].max(uv[k]);
                }
            }
        }
        let center_uv = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        // A reduced query lies within half a cell of the extent's centre; a tile (m, n) can hold
        // a point within `margin` cells of it only if |m| <= extent/2 + 1/2 + margin.
        let margin = 0.5;
        let reach = |k: usize| ((hi[k] - lo[k]) / 2.0 + 0.5 + margin).ceil().max(1.0) as i32;
        let (ru, rv) = (reach(0), reach(1));
        let mut offsets = Vec::new();
        for m in -ru..=ru {
            for n in -rv..=rv {
                offsets.push((m, n));
            }
        }
        offsets.sort_by_key(|&(m, n)| (m.abs() + n.abs(), m.abs().max(n.abs())));
        Self {
            bvh: Bvh::new(tris),
            normals,
            t_a,
            t_b,
            gram_inv,
            center_uv,
            offsets,
        }
    }

    fn lattice_coords(&self, p: DVec3) -> [f64; 2] {
        let r = [self.t_a.dot(p), self.t_b.dot(p)];
        [
            self.gram_inv[0][0] * r[0] + self.gram_inv[0][1] * r[1],
            self.gram_inv[1][0] * r[0] + self.gram_inv[1][1] * r[1],
        ]
    }

    /// Closest point on the periodic surface to `y`, and the normal of its triangle.
    fn closest(&self, y: DVec3) -> (DVec3, DVec3) {
        let uv = self.lattice_coords(y);
        let m0 = (uv[0] - self.center_uv[0]).round();
        let n0 = (uv[1] - self.center_uv[1]).round();
        let shift = self.t_a * m0 + self.t_b * n0;
        let yr = y - shift;
        let root = self.bvh.root_bounds();
        let mut best = (f64::INFINITY, yr, 0u32);
        let mut best_tile = DVec3::ZERO;
        for &(m, n) in &self.offsets {
            let tile = self.t_a * m as f64 + self.t_b * n as f64;
            let q = yr - tile;
            if root.dist2(q) >= best.0 {
                continue;
            }
            let before = best.0;
            self.bvh.closest(q, &mut best);
            if best.0 < before {
                best_tile = tile;
            }
        }
        (best.1 + best_tile + shift, self.normals[best.2 as usize])
    }
}

/// Validated input, unwrapped into a triangle soup.
fn soup(
    positions: &[DVec3],
    triangles: &[[Corner; 3]],
    t_a: DVec3,
    t_b: DVec3,
) -> Result<Vec<[DVec3; 3]>, CentrosymmetryError> {
    if positions.is_empty() || triangles.is_empty() {
        return Err(CentrosymmetryError::EmptyMesh);
    }
    if !(positions.iter().all(|p| p.is_finite()) && t_a.is_finite() && t_b.is_finite()) {
        return Err(CentrosymmetryError::NonFinite);
    }
    let area = t_a.cross(t_b).length();
    let scale = t_a.length_squared().max(t_b.length_squared());
    if area.is_nan() || area <= 1e-12 * scale {
        return Err(CentrosymmetryError::DegenerateTiling { area });
    }
    triangles
        .iter()
        .enumerate()
        .map(|(ti, tri)| {
            let mut out = [DVec3::ZERO; 3];
            for (k, c) in tri.iter().enumerate() {
                let x = positions
                    .get(c.vertex as usize)
                    .ok_or(CentrosymmetryError::BadVertexIndex { triangle: ti })?;
                out[k] = *x + t_a * c.offset[0] as f64 + t_b * c.offset[1] as f64;
            }
            Ok(out)
        })
        .collect()
}

/// Mismatch of the reflected vertices at a centre `x0`.
struct Eval {
    /// Mean squared distance \[m^2\].
    f: f64,
    u_avg: DVec3,
    d_avg: f64,
    d_max: f64,
    /// mean(g g^T).
    g: [[f64; 3]; 3],
}

fn evaluate(surface: &PeriodicSurface, positions: &[DVec3], x0: DVec3) -> Eval {
    let n = positions.len() as f64;
    let parts: Vec<(DVec3, f64, DVec3)> = positions
        .par_iter()
        .map(|&x| {
            let y = 2.0 * x0 - x;
            let (c, normal) = surface.closest(y);
            let u = y - c;
            let d = u.length();
            let g = if d > 0.0 { u / d } else { normal };
            (u, d, g)
        })
        .collect();
    let mut e = Eval {
        f: 0.0,
        u_avg: DVec3::ZERO,
        d_avg: 0.0,
        d_max: 0.0,
        g: [[0.0; 3]; 3],
    };
    for (u, d, g) in parts {
        e.f += d * d;
        e.u_avg += u;
        e.d_avg += d;
        e.d_max = e.d_max.max(d);
        let ga = g.to_array();
        for i in 0..3 {
            for j in 0..3 {
                e.g[i][j] += ga[i] * ga[j];
            }
        }
    }
    e.f /= n;
    e.u_avg /= n;
    e.d_avg /= n;
    for row in e.g.iter_mut() {
        for v in row.iter_mut() {
            *v /= n;
        }
    }
    e
}

/// Gauss-Newton step `-1/2 G^+ u_avg` (pseudo-inverse: eigenvalues below 1e-9 of the largest
/// are treated as zero).
fn gauss_newton_step(e: &Eval) -> DVec3 {
    let (vals, vecs) = linalg::sym_eigen3(&e.g);
    let lmax = vals[2].max(0.0);
    let u = e.u_avg.to_array();
    let mut step = [0.0; 3];
    for k in 0..3 {
        if vals[k] > 1e-9 * lmax && vals[k] > 0.0 {
            let proj: f64 = (0..3).map(|r| vecs[r][k] * u[r]).sum();
            for r in 0..3 {
                step[r] -= 0.5 * proj / vals[k] * vecs[r][k];
            }
        }
    }
    DVec3::from_array(step)
}

/// [`check`] for a [`crate::mesh::PeriodicMesh`] with deformed positions, using the flat cell's
/// perimeter 2 (|a| + |b|) as the boundary length L.
pub fn check_mesh(
    mesh: &crate::mesh::PeriodicMesh,
    positions: &[DVec3],
    t_a: DVec3,
    t_b: DVec3,
    settings: &CentrosymmetrySettings,
) -> Result<CentrosymmetryReport, CentrosymmetryError> {
    check(
        positions,
        &mesh.triangles,
        t_a,
        t_b,
        mesh.lattice.perimeter(),
        settings,
    )
}

/// Tests a folded periodic cell for centrosymmetry (see the module documentation).
///
/// - `positions`: deformed master vertex positions x_v \[m\];
/// - `triangles`: the periodic mesh's triangles (corner = vertex + lattice offset; a corner's
///   position is `x_v + i t_a + j t_b`), e.g. [`crate::mesh::PeriodicMesh::triangles`];
/// - `t_a`, `t_b`: deformed tiling vectors \[m\];
/// - `boundary_length`: the cell boundary length L \[m\] that d_avg is compared with.
pub fn check(
    positions: &[DVec3],
    triangles: &[[Corner; 3]],
    t_a: DVec3,
    t_b: DVec3,
    boundary_length: f64,
    settings: &CentrosymmetrySettings,
) -> Result<CentrosymmetryReport, CentrosymmetryError> {
    if !(boundary_length.is_finite() && boundary_length > 0.0) {
        return Err(CentrosymmetryError::BadBoundaryLength(boundary_length));
    }
    let tris = soup(positions, triangles, t_a, t_b)?;
    let l = boundary_length;

    // Area-weighted centroid of the cell mesh.
    let mut area_sum = 0.0;
    let mut moment = DVec3::ZERO;
    for t in &tris {
        let a = 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length();
        area_sum += a;
        moment += a * (t[0] + t[1] + t[2]) / 3.0;
    }
    let centroid = if area_sum > 0.0 {
        moment / area_sum
    } else {
        positions.iter().copied().sum::<DVec3>() / positions.len() as f64
    };

    let surface = PeriodicSurface::new(tris, t_a, t_b);
    let tol = settings.convergence_tolerance * l;
    let max_step = 0.25 * t_a.length().min(t_b.length());
    let search = |start: DVec3| {
        let mut x0 = start;
        let mut e = evaluate(&surface, positions, x0);
        let mut iterations = 0;
        let mut converged = e.u_avg.length() < tol;
        while !converged && iterations < settings.max_iterations {
            let mut step = gauss_newton_step(&e);
            if step.length() > max_step {
                step *= max_step / step.length();
            }
            let mut accepted = None;
            for _ in 0..30 {
                let x_new = x0 + step;
                let e_new = evaluate(&surface, positions, x_new);
                if e_new.f <= e.f * (1.0 + 1e-12) {
                    accepted = Some((x_new, e_new));
                    break;
                }
                step *= 0.5;
            }
            iterations += 1;
            match accepted {
                Some((x_new, e_new)) => {
                    x0 = x_new;
                    e = e_new;
                    converged = e.u_avg.length() < tol;
                }
                None => break,
            }
        }
        (x0, e, iterations, converged)
    };
    let (mut x0, mut e, mut iterations, mut converged) = search(centroid);
    // On a mesh with the pattern's symmetry the centroid can be a stationary point of
    // sum d_i^2 that is no inversion centre (the mirrors cancel u_avg there exactly): when
    // the first search does not find a centre, start again from points a quarter of the
    // lattice away (inversion centres repeat with half the lattice), nudged off any symmetric
    // point, and keep the best.
    if e.d_avg / l >= settings.strict_threshold {
        let nudge = 1e-3 * l * DVec3::new(0.37, 0.577, 0.241);
        for (i, j) in [(0.0, 0.0), (0.25, 0.0), (0.0, 0.25), (0.25, 0.25)] {
            let (x, ei, it, c) = search(centroid + i * t_a + j * t_b + nudge);
            iterations += it;
            if ei.d_avg < e.d_avg {
                (x0, e, converged) = (x, ei, c);
            }
        }
    }

    let d_avg_over_l = e.d_avg / l;
    Ok(CentrosymmetryReport {
        center: x0,
        d_avg: e.d_avg,
        d_max: e.d_max,
        d_avg_over_l,
        d_max_over_l: e.d_max / l,
        boundary_length: l,
        iterations,
        converged,
        u_avg_over_l: e.u_avg.length() / l,
        centrosymmetric: d_avg_over_l < settings.strict_threshold,
        centrosymmetric_paper: d_avg_over_l < settings.paper_threshold,
        strict_threshold: settings.strict_threshold,
        paper_threshold: settings.paper_threshold,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::PeriodicMesh;
    use crate::pattern::lattice::Lattice;
    use glam::DVec2;

    /// Rest cell length across the pleats and along them \[m\].
    const LX: f64 = 0.04;
    const LY: f64 = 0.02;

    struct Cell {
        positions: Vec<DVec3>,
        triangles: Vec<[Corner; 3]>,
        t_a: DVec3,
        t_b: DVec3,
        perimeter: f64,
    }

    /// Zigzag pleat folded isometrically by `phi`: creases at X = L/4 and 3L/4, the facet
    /// slopes +-tan(phi), t_a shortened to L cos(phi). `bump` adds c sin^2 on the facet
    /// L/4 < X < 3L/4 only (breaking the point symmetry).
    fn pleat(nu: usize, nv: usize, phi: f64, bump: f64) -> Cell {
        let lattice = Lattice {
            a: DVec2::new(LX, 0.0),
            b: DVec2::new(0.0, LY),
        };
        let mesh = PeriodicMesh::regular(lattice, nu, nv).unwrap();
        let (s, c) = phi.sin_cos();
        let tri = |x: f64| {
            if x <= LX / 4.0 {
                x
            } else if x <= 3.0 * LX / 4.0 {
                LX / 2.0 - x
            } else {
                x - LX
            }
        };
        let positions = mesh
            .rest_positions
            .iter()
            .map(|p| {
                let mut z = s * tri(p.x);
                if p.x > LX / 4.0 && p.x < 3.0 * LX / 4.0 {
                    let t = std::f64::consts::PI * (p.x - LX / 4.0) / (LX / 2.0);
                    z += bump * t.sin().powi(2);
                }
                DVec3::new(c * p.x, p.y, z)
            })
            .collect();
        Cell {
            positions,
            triangles: mesh.triangles.clone(),
            t_a: DVec3::new(LX * c, 0.0, 0.0),
            t_b: DVec3::new(0.0, LY, 0.0),
            perimeter: lattice.perimeter(),
        }
    }

    fn run(cell: &Cell) -> CentrosymmetryReport {
        let r = check(
            &cell.positions,
            &cell.triangles,
            cell.t_a,
            cell.t_b,
            cell.perimeter,
            &CentrosymmetrySettings::default(),
        )
        .unwrap();
        eprintln!(
            "d_avg/L = {:.3e}, d_max/L = {:.3e}, iterations {}, converged {}, centre {}",
            r.d_avg_over_l, r.d_max_over_l, r.iterations, r.converged, r.center
        );
        r
    }

    /// The same periodic surface described by another cell: vertices with x below `cut` are
    /// moved one tiling vector on (their corners' offsets compensate), and so are triangles
    /// whose centroid lies below `cut` (all three corners' offsets), so both the master
    /// vertices and the cell mesh change while the periodic surface does not.
    fn recut(cell: &Cell, cut: f64) -> Cell {
        let corner_x =
            |c: &Corner| cell.positions[c.vertex as usize].x + c.offset[0] as f64 * cell.t_a.x;
        let moved: Vec<bool> = cell.positions.iter().map(|p| p.x < cut).collect();
        let positions = cell
            .positions
            .iter()
            .zip(&moved)
            .map(|(p, &m)| if m { *p + cell.t_a } else { *p })
            .collect();
        let triangles = cell
            .triangles
            .iter()
            .map(|t| {
                let cx = t.iter().map(corner_x).sum::<f64>() / 3.0;
                let by = if cx < cut { 1 } else { 0 };
                t.map(|c| {
                    let c = c.shifted([by, 0]);
                    if moved[c.vertex as usize] {
                        c.shifted([-1, 0])
                    } else {
                        c
                    }
                })
            })
            .collect();
        Cell {
            positions,
            triangles,
            ..*cell
        }
    }

    fn translated(cell: &Cell, by: DVec3) -> Cell {
        Cell {
            positions: cell.positions.iter().map(|p| *p + by).collect(),
            triangles: cell.triangles.clone(),
            ..*cell
        }
    }

    #[test]
    fn closest_point_regions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let near = |p: DVec3, want: DVec3| {
            let got = closest_point_on_triangle(p, a, b, c);
            assert!((got - want).length() < 1e-15, "{p}: {got} != {want}");
        };
        near(DVec3::new(0.2, 0.3, 1.0), DVec3::new(0.2, 0.3, 0.0));
        near(DVec3::new(-1.0, -1.0, 0.5), a);
        near(DVec3::new(2.0, -0.1, 0.0), b);
        near(DVec3::new(-0.1, 3.0, 0.0), c);
        near(DVec3::new(0.5, -2.0, 0.0), DVec3::new(0.5, 0.0, 0.0));
        near(DVec3::new(-2.0, 0.5, 0.0), DVec3::new(0.0, 0.5, 0.0));
        near(DVec3::new(1.0, 1.0, -0.3), DVec3::new(0.5, 0.5, 0.0));
        // Degenerate triangle.
        let d = closest_point_on_triangle(DVec3::new(0.5, 1.0, 0.0), a, b, 2.0 * b);
        assert!((d - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-15);
    }

    #[test]
    fn bvh_matches_brute_force() {
        let cell = pleat(12, 6, 0.5, 0.002);
        let tris = soup(&cell.positions, &cell.triangles, cell.t_a, cell.t_b).unwrap();
        let bvh = Bvh::new(tris.clone());
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let p = DVec3::new(
                rnd() * 0.05 - 0.005,
                rnd() * 0.03 - 0.005,
                rnd() * 0.02 - 0.01,
            );
            let mut best = (f64::INFINITY, DVec3::ZERO, 0);
            bvh.closest(p, &mut best);
            let brute = tris
                .iter()
                .map(|t| closest_point_on_triangle(p, t[0], t[1], t[2]).distance_squared(p))
                .fold(f64::INFINITY, f64::min);
            assert!(
                (best.0 - brute).abs() <= 1e-15 * brute.max(1e-30),
                "{} {}",
                best.0,
                brute
            );
        }
    }

    #[test]
    fn zigzag_pleat_is_centrosymmetric() {
        let cell = pleat(16, 8, 0.6, 0.0);
        let r = run(&cell);
        assert!(r.converged, "{r:?}");
        assert!(r.d_avg_over_l < 1e-9, "{r:?}");
        assert!(r.centrosymmetric && r.centrosymmetric_paper);
    }

    #[test]
    fn bumped_facet_is_not_centrosymmetric() {
        let cell = pleat(16, 8, 0.6, 0.1 * LX);
        let r = run(&cell);
        assert!(r.d_avg_over_l > 5e-3, "{r:?}");
        assert!(!r.centrosymmetric, "{r:?}");
        // The paper's 0.1 L threshold still calls it centrosymmetric: that is why the
        // verdict uses the strict threshold.
        assert!(r.centrosymmetric_paper);
    }

    #[test]
    fn verdict_does_not_depend_on_the_cell_cut_or_position() {
        for bump in [0.0, 0.1 * LX] {
            let cell = pleat(16, 8, 0.6, bump);
            let base = run(&cell);
            let shifted = translated(&cell, 0.37 * cell.t_a + 0.21 * cell.t_b + 0.003 * DVec3::Z);
            let cut = recut(&cell, 0.3 * cell.t_a.x);
            for (name, other) in [("translated", shifted), ("recut", cut)] {
                let r = run(&other);
                assert_eq!(
                    r.centrosymmetric, base.centrosymmetric,
                    "{name} {bump}: {r:?}"
                );
                if bump == 0.0 {
                    assert!(r.d_avg_over_l < 1e-9, "{name}: {r:?}");
                } else {
                    assert!(
                        (r.d_avg_over_l - base.d_avg_over_l).abs() < 0.2 * base.d_avg_over_l,
                        "{name}: {} vs {}",
                        r.d_avg_over_l,
                        base.d_avg_over_l
                    );
                }
            }
        }
    }

    #[test]
    fn off_centre_start_converges() {
        // Recut by 0.3 cell: the mesh centroid is 0.3 cell away from every inversion centre.
        let cell = recut(&pleat(16, 8, 0.6, 0.0), 0.3 * LX * 0.6f64.cos());
        let r = run(&cell);
        assert!(r.converged && r.iterations >= 1, "{r:?}");
        assert!(r.d_avg_over_l < 1e-9, "{r:?}");
    }

    #[test]
    #[ignore = "timing study; run with --ignored --nocapture"]
    fn twenty_thousand_triangles_timing() {
        // Off-centre start (recut cell) and a bumped facet, so the iteration has work to do.
        for bump in [0.0, 0.1 * LX] {
            let cell = recut(&pleat(100, 100, 0.6, bump), 0.3 * LX * 0.6f64.cos());
            assert_eq!(cell.triangles.len(), 20_000);
            let start = std::time::Instant::now();
            let r = run(&cell);
            let secs = start.elapsed().as_secs_f64();
            eprintln!(
                "centrosymmetry of 20k triangles: {secs:.3} s, {} iterations",
                r.iterations
            );
            assert_eq!(r.centrosymmetric, bump == 0.0);
            assert!(r.iterations >= 1);
            // Timing is reported, never asserted (about 0.3-0.7 s here in the test build).
        }
    }

    #[test]
    fn bad_input_is_rejected() {
        let cell = pleat(4, 4, 0.3, 0.0);
        let s = CentrosymmetrySettings::default();
        assert_eq!(
            check(&[], &cell.triangles, cell.t_a, cell.t_b, 1.0, &s),
            Err(CentrosymmetryError::EmptyMesh)
        );
        assert!(matches!(
            check(
                &cell.positions,
                &cell.triangles,
                cell.t_a,
                cell.t_a,
                1.0,
                &s
            ),
            Err(CentrosymmetryError::DegenerateTiling { .. })
        ));
        assert_eq!(
            check(
                &cell.positions,
                &cell.triangles,
                cell.t_a,
                cell.t_b,
                0.0,
                &s
            ),
            Err(CentrosymmetryError::BadBoundaryLength(0.0))
        );
        assert!(matches!(
            check(
                &cell.positions[..3],
                &cell.triangles,
                cell.t_a,
                cell.t_b,
                1.0,
                &s
            ),
            Err(CentrosymmetryError::BadVertexIndex { .. })
        ));
    }
}
