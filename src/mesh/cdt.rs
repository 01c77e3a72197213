//! Periodic conforming meshing of a pattern: constrained Delaunay triangulation (spade) of the
//! parallelogram cell with the creases and the cell boundary as constraints (DESIGN §3).
//!
//! Steps:
//! 1. Sample each crease (Beziers at equal arc length, spacing = target edge length), split it
//!    where it crosses a lattice line and translate the pieces into the cell (lattice
//!    coordinates, split points exactly on the boundary).
//! 2. Merge coincident points, and split pieces at crease-crease crossings and T-junctions
//!    computed here, so that vertices where creases meet are exact shared vertices.
//! 3. Put boundary points in matched pairs: every parameter used on the left side is used on
//!    the right side (v), and likewise bottom/top (u); the four corners are one point. Sides
//!    and creases are subdivided at the target spacing between these feature points.
//! 4. Triangulate in a box slightly larger than the cell (spade's refinement can fail on a
//!    slanted convex hull), refine to the target size and minimum angle while keeping every
//!    constraint edge (so the boundary stays matched), and keep the triangles whose centroid
//!    lies inside the cell.
//! 5. Identify each right/top boundary vertex with its left/bottom partner as one master
//!    vertex and give each triangle corner its lattice offset.

// FxHash: the keys are small integers and lattice cells, no adversarial input (the uniform
// 21k-vertex Miura meshed in 2.95 s with SipHash, 1.78 s with FxHash).
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::panic::{AssertUnwindSafe, catch_unwind};

use glam::DVec2;
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};

use super::sizing::{self, SizeField};
use super::torus::EdgeKey;
use super::{Corner, CreaseTag, MeshError, PeriodicMesh};
use crate::pattern::geometry::{self, UV_SNAP};
use crate::pattern::lattice::Lattice;
use crate::pattern::{CreaseCurve, Pattern, PatternError};

/// Curved creases are sampled so that the polyline stays within this fraction of the target
/// edge length of the curve (finer than the target spacing where the curve bends sharply).
pub const BEZIER_MAX_DEVIATION: f64 = 0.01;

/// Summary numbers of a generated mesh.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeshQuality {
    /// Number of master vertices.
    pub vertices: usize,
    /// Number of triangles.
    pub triangles: usize,
    /// Number of mesh edges tagged as crease edges.
    pub crease_edges: usize,
    /// Smallest triangle angle \[deg\].
    pub min_angle_deg: f64,
    /// Longest edge \[m\].
    pub max_edge_length: f64,
}

impl MeshQuality {
    /// Measures a periodic mesh.
    pub fn of(mesh: &PeriodicMesh) -> Self {
        let mut min_angle = f64::INFINITY;
        for t in 0..mesh.triangles.len() {
            let p = mesh.triangles[t].map(|c| mesh.rest_corner(c));
            for k in 0..3 {
                let e1 = p[(k + 1) % 3] - p[k];
                let e2 = p[(k + 2) % 3] - p[k];
                let ang = e1.perp_dot(e2).atan2(e1.dot(e2)).abs();
                min_angle = min_angle.min(ang);
            }
        }
        let max_edge = mesh
            .edges
            .iter()
            .map(|e| (mesh.rest_corner(e.ends[1]) - mesh.rest_corner(e.ends[0])).length())
            .fold(0.0, f64::max);
        Self {
            vertices: mesh.vertex_count(),
            triangles: mesh.triangles.len(),
            crease_edges: mesh.crease_edges().len(),
            min_angle_deg: min_angle.to_degrees(),
            max_edge_length: max_edge,
        }
    }
}

/// Problems meshing a pattern.
#[derive(Debug, thiserror::Error)]
pub enum MeshingError {
    /// The pattern itself is invalid.
    #[error(transparent)]
    Pattern(#[from] PatternError),
    /// Two creases overlap along a line (they must cross or meet at points).
    #[error("creases {a} and {b} overlap along a common line near ({x:.6}, {y:.6}) m")]
    CreasesOverlap { a: usize, b: usize, x: f64, y: f64 },
    /// Spade rejected a point or a constraint (coordinates out of range, conflicting edges).
    #[error("triangulation failed: {0}")]
    Triangulation(String),
    /// Spade's refinement panicked; the panic was caught.
    #[error(
        "mesh refinement failed inside spade ({0}); try another target_edge_length or min_angle_deg"
    )]
    RefinementPanic(String),
    /// Refinement ran out of its vertex budget (usually a min_angle_deg above ~30).
    #[error(
        "mesh refinement did not finish within {limit} vertices; lower min_angle_deg or raise target_edge_length"
    )]
    RefinementIncomplete { limit: usize },
    /// The mesh would have more vertices than the budget allows (estimated before meshing
    /// from the cell area and the target edge length, or counted during refinement).
    #[error(
        "the mesh would have {how} {vertices} vertices, over the budget of {limit}; raise target_edge_length (now {edge_length:.3e} m; the count goes as 1 / edge_length^2), or raise the budget with --max-vertices (memory and time grow about linearly with it)"
    )]
    VertexBudget {
        /// "about" (estimated) or "at least" (counted during refinement).
        how: &'static str,
        vertices: usize,
        limit: usize,
        edge_length: f64,
    },
    /// Refinement left a sliver that no input angle explains: two features (creases, the cell
    /// boundary) come closer than the mesh can resolve without meeting.
    #[error(
        "the mesh keeps a {angle_deg:.2} degree triangle near ({x:.6}, {y:.6}) m (min_angle_deg asks {asked_deg}): {features} come within {gap:.3e} m of each other there without meeting; move them together (onto each other) or apart, or lower target_edge_length"
    )]
    Sliver {
        angle_deg: f64,
        asked_deg: f64,
        x: f64,
        y: f64,
        gap: f64,
        /// The features at the triangle, e.g. `crease[0] (id "m") and the cell boundary`.
        features: String,
    },
    /// The triangles do not form a valid torus mesh (a bug, or a mesh too coarse for the cell).
    #[error("the generated mesh is not a valid periodic mesh: {0}")]
    Topology(#[from] MeshError),
}

/// One straight crease piece between two nodes.
#[derive(Clone, Copy, Debug)]
struct Seg {
    a: usize,
    b: usize,
    crease: u32,
    /// Distance within which a point counts as lying on this piece \[m\].
    tol: f64,
}

/// Node set in lattice coordinates, merging points closer than `tol` (pattern metric).
struct Nodes<'l> {
    lattice: &'l Lattice,
    uv: Vec<DVec2>,
    grid: HashMap<(i64, i64), Vec<usize>>,
    cell: f64,
    tol: f64,
}

impl<'l> Nodes<'l> {
    fn new(lattice: &'l Lattice, tol: f64) -> Self {
        Self {
            lattice,
            uv: Vec::new(),
            grid: HashMap::default(),
            cell: 4.0 * tol,
            tol,
        }
    }

    fn xy(&self, i: usize) -> DVec2 {
        self.lattice.from_lattice(self.uv[i])
    }

    fn key(&self, x: DVec2) -> (i64, i64) {
        (
            (x.x / self.cell).floor() as i64,
            (x.y / self.cell).floor() as i64,
        )
    }

    fn find(&self, uv: DVec2) -> Option<usize> {
        let x = self.lattice.from_lattice(uv);
        let (i, j) = self.key(x);
        for di in -1..=1 {
            for dj in -1..=1 {
                if let Some(list) = self.grid.get(&(i + di, j + dj)) {
                    for &n in list {
                        if (self.xy(n) - x).length() <= self.tol {
                            return Some(n);
                        }
                    }
                }
            }
        }
        None
    }

    fn add(&mut self, uv: DVec2) -> usize {
        let uv = DVec2::new(snap01(uv.x), snap01(uv.y));
        if let Some(n) = self.find(uv) {
            return n;
        }
        let k = self.key(self.lattice.from_lattice(uv));
        self.uv.push(uv);
        self.grid.entry(k).or_default().push(self.uv.len() - 1);
        self.uv.len() - 1
    }
}

fn snap01(x: f64) -> f64 {
    if x.abs() <= UV_SNAP {
        0.0
    } else if (x - 1.0).abs() <= UV_SNAP {
        1.0
    } else {
        x
    }
}

/// Splits crease pieces at their crossings and T-junctions; returns the final pieces.
fn split_at_intersections(nodes: &mut Nodes, segs: &[Seg]) -> Result<Vec<Seg>, MeshingError> {
    let m = segs.len();
    let ends: Vec<[DVec2; 2]> = segs
        .iter()
        .map(|s| [nodes.xy(s.a), nodes.xy(s.b)])
        .collect();
    let bbox: Vec<(DVec2, DVec2)> = ends
        .iter()
        .zip(segs)
        .map(|(e, s)| (e[0].min(e[1]) - s.tol, e[0].max(e[1]) + s.tol))
        .collect();
    // Sweep over x to prune pairs.
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&i, &j| bbox[i].0.x.total_cmp(&bbox[j].0.x));
    let mut splits: Vec<Vec<(f64, usize)>> = vec![Vec::new(); m];
    for (oi, &i) in order.iter().enumerate() {
        for &j in &order[oi + 1..] {
            if bbox[j].0.x > bbox[i].1.x {
                break;
            }
            if bbox[j].0.y > bbox[i].1.y || bbox[j].1.y < bbox[i].0.y {
                continue;
            }
            let (si, sj) = (segs[i], segs[j]);
            let shared = [si.a, si.b].iter().any(|n| *n == sj.a || *n == sj.b);
            let [p0, p1] = ends[i];
            let [q0, q1] = ends[j];
            let tol = si.tol.max(sj.tol);
            if let Some(x) = crate::pattern::validate_overlap(p0, p1, q0, q1, tol) {
                return Err(MeshingError::CreasesOverlap {
                    a: si.crease as usize,
                    b: sj.crease as usize,
                    x: x.x,
                    y: x.y,
                });
            }
            if shared {
                continue;
            }
            // T-junctions: an end of one piece on the other piece.
            let mut touched = false;
            for (node, x, other, o) in [
                (si.a, p0, j, &sj),
                (si.b, p1, j, &sj),
                (sj.a, q0, i, &si),
                (sj.b, q1, i, &si),
            ] {
                let [r0, r1] = ends[other];
                let (d, t) = geometry::point_segment_distance(x, r0, r1);
                if d <= o.tol.max(tol) {
                    if t > 0.0 && t < 1.0 {
                        splits[other].push((t, node));
                    }
                    touched = true;
                }
            }
            if touched {
                continue;
            }
            if let Some((t, s)) = geometry::line_intersection(p0, p1, q0, q1)
                && t > 0.0
                && t < 1.0
                && s > 0.0
                && s < 1.0
            {
                let x = p0 + t * (p1 - p0);
                let uv = nodes.lattice.to_lattice(x);
                let n = nodes.add(uv);
                splits[i].push((t, n));
                splits[j].push((s, n));
            }
        }
    }
    let mut out = Vec::with_capacity(m);
    for (k, s) in segs.iter().enumerate() {
        let sp = &mut splits[k];
        sp.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut chain = vec![s.a];
        chain.extend(sp.iter().map(|&(_, n)| n));
        chain.push(s.b);
        chain.dedup();
        for w in chain.windows(2) {
            out.push(Seg {
                a: w[0],
                b: w[1],
                ..*s
            });
        }
    }
    Ok(out)
}

/// Removes interior sample points of curved creases that sit much closer to a feature point
/// (a crossing, a boundary point, an end) than to their other neighbour, joining their two
/// pieces: the short piece would force a sliver triangle next to the kept constraint edges.
fn drop_crowded_samples(nodes: &Nodes, mut segs: Vec<Seg>, samples: &HashSet<usize>) -> Vec<Seg> {
    let mut incident: Vec<Vec<usize>> = vec![Vec::new(); nodes.uv.len()];
    for (k, s) in segs.iter().enumerate() {
        incident[s.a].push(k);
        incident[s.b].push(k);
    }
    let mut dead = vec![false; segs.len()];
    let other = |s: &Seg, n: usize| if s.a == n { s.b } else { s.a };
    let removable = |n: usize, incident: &[Vec<usize>], segs: &[Seg]| {
        samples.contains(&n)
            && incident[n].len() == 2
            && segs[incident[n][0]].crease == segs[incident[n][1]].crease
    };
    let mut order: Vec<usize> = samples.iter().copied().collect();
    order.sort_unstable();
    for n in order {
        if !removable(n, &incident, &segs) {
            continue;
        }
        let (k1, k2) = (incident[n][0], incident[n][1]);
        let (x, y) = (other(&segs[k1], n), other(&segs[k2], n));
        if x == y {
            continue;
        }
        let (l1, l2) = (
            (nodes.xy(x) - nodes.xy(n)).length(),
            (nodes.xy(y) - nodes.xy(n)).length(),
        );
        let crowded = (l1 < 0.5 * l2 && !removable(x, &incident, &segs))
            || (l2 < 0.5 * l1 && !removable(y, &incident, &segs));
        if !crowded {
            continue;
        }
        dead[k1] = true;
        dead[k2] = true;
        let joined = Seg {
            a: x,
            b: y,
            crease: segs[k1].crease,
            tol: segs[k1].tol.max(segs[k2].tol),
        };
        segs.push(joined);
        dead.push(false);
        let k = segs.len() - 1;
        incident[n].clear();
        for (m, old) in [(x, k1), (y, k2)] {
            incident[m].retain(|&j| j != old);
            incident[m].push(k);
        }
    }
    segs.into_iter()
        .zip(dead)
        .filter(|(_, d)| !d)
        .map(|(s, _)| s)
        .collect()
}

/// Sorted, merged parameters in (0, 1) along one pair of sides, with subdivision points
/// spaced by the size field between them (`size(t)` at parameter `t`; side length `len`);
/// includes 0 and 1.
fn side_params(
    mut feats: Vec<f64>,
    len: f64,
    tol: f64,
    field: &SizeField,
    size: impl Fn(f64) -> f64,
) -> Vec<f64> {
    feats.retain(|&t| t > 0.0 && t < 1.0);
    feats.sort_by(f64::total_cmp);
    let mut merged: Vec<f64> = vec![0.0];
    for t in feats {
        if (t - merged.last().unwrap()) * len > tol {
            merged.push(t);
        }
    }
    if (1.0 - merged.last().unwrap()) * len <= tol && merged.len() > 1 {
        merged.pop();
    }
    merged.push(1.0);
    let mut out = vec![0.0];
    for w in merged.windows(2) {
        let piece = (w[1] - w[0]) * len;
        if field.is_graded() {
            let ts = SizeField::subdivide(
                piece,
                |t| size(w[0] + (w[1] - w[0]) * t),
                field.smallest() / 4.0,
            );
            out.extend(ts[1..].iter().map(|t| w[0] + (w[1] - w[0]) * t));
            *out.last_mut().unwrap() = w[1];
        } else {
            let n = ((piece / field.far()).ceil() as usize).max(1);
            for k in 1..n {
                out.push(w[0] + (w[1] - w[0]) * k as f64 / n as f64);
            }
            out.push(w[1]);
        }
    }
    out
}

fn nearest(params: &[f64], t: f64) -> usize {
    let k = params.partition_point(|&p| p < t);
    let mut best = k.min(params.len() - 1);
    if k > 0 && (params[k - 1] - t).abs() < (params[best] - t).abs() {
        best = k - 1;
    }
    best
}

/// A point handed to spade, with the torus corner it becomes.
#[derive(Clone, Copy, Debug)]
struct MeshPoint {
    pos: DVec2,
    corner: Corner,
}

/// The default vertex budget of the mesher (and of every factorization), sized for a 24 GiB
/// machine: a flat homogenization of 198k vertices peaked at 7.2 GB resident (227 s on two
/// loaded cores). Raise it with `--max-vertices`.
pub const DEFAULT_MAX_VERTICES: usize = 200_000;

/// Vertices the mesher makes per (cell area / target_edge_length^2): measured 1.70 to 1.91 on
/// every shipped pattern at a 25 degree minimum angle (1.76 for the flat cell).
const VERTICES_PER_AREA: f64 = 1.75;

/// About how many vertices [`mesh_pattern`] makes for a (valid) pattern: 1.75 cell area /
/// target_edge_length^2 (within 10 % on every shipped pattern), plus the crease length over
/// the edge length (creases wrapped many times around the cell). Cheap: used to refuse
/// oversized requests before any meshing.
pub fn estimate_vertices(pattern: &Pattern) -> usize {
    let h = pattern.mesh.target_edge_length;
    let m = &pattern.mesh;
    let n = VERTICES_PER_AREA * pattern.lattice.signed_area().abs() / (h * h)
        + pattern.total_crease_length() / h
        + sizing::extra_vertices(
            pattern.total_crease_length(),
            h,
            m.crease_refinement,
            m.grading,
        );
    // `as` saturates for huge (and maps NaN to 0).
    n.ceil() as usize
}

/// Meshes a pattern into a periodic (torus) mesh within the default vertex budget
/// [`DEFAULT_MAX_VERTICES`]; see [`mesh_pattern_within`].
pub fn mesh_pattern(pattern: &Pattern) -> Result<(PeriodicMesh, MeshQuality), MeshingError> {
    mesh_pattern_within(pattern, DEFAULT_MAX_VERTICES)
}

/// Meshes a pattern into a periodic (torus) mesh of at most `max_vertices` vertices; see the
/// module docs for the method.
///
/// The budget is checked twice: on the [`estimate_vertices`] before any work (so a
/// million-vertex request is refused at once), and as a hard limit on refinement.
///
/// Guarantees: every crease is covered by crease edges (tagged with the crease index and
/// assignment); the boundary points of opposite sides are identified exactly; master vertices
/// lie in the cell, lattice coordinates in [0, 1)^2; triangles are counter-clockwise.
pub fn mesh_pattern_within(
    pattern: &Pattern,
    max_vertices: usize,
) -> Result<(PeriodicMesh, MeshQuality), MeshingError> {
    pattern.validate(&format!("pattern \"{}\"", pattern.name))?;
    let estimate = estimate_vertices(pattern);
    let budget_error = |how, vertices| MeshingError::VertexBudget {
        how,
        vertices,
        limit: max_vertices,
        edge_length: pattern.mesh.target_edge_length,
    };
    if estimate > max_vertices {
        return Err(budget_error("about", estimate));
    }
    let lat = pattern.lattice;
    let h = pattern.mesh.target_edge_length;
    // Spacing along the creases: h, or h / crease_refinement on a graded mesh.
    let hc = h / pattern.mesh.crease_refinement.max(1.0);
    let tol = crate::pattern::REL_TOL * pattern.cell_scale();

    // 1. Wrapped crease pieces.
    let mut nodes = Nodes::new(&lat, tol);
    let mut segs = Vec::new();
    let mut sample_uv = Vec::new();
    for (ci, c) in pattern.creases.iter().enumerate() {
        let (pts, dev) = geometry::sample_curve_within(&c.curve, hc, BEZIER_MAX_DEVIATION * hc);
        if matches!(c.curve, CreaseCurve::CubicBezier { .. }) {
            for x in &pts[1..pts.len() - 1] {
                let uv = geometry::reduce_uv(lat.to_lattice(*x));
                if uv.x != 0.0 && uv.y != 0.0 {
                    sample_uv.push(uv);
                }
            }
        }
        for piece in geometry::wrap_polyline(&lat, &pts) {
            let a = nodes.add(piece.p);
            let b = nodes.add(piece.q);
            if a != b {
                segs.push(Seg {
                    a,
                    b,
                    crease: ci as u32,
                    tol: tol.max(1.5 * dev),
                });
            }
        }
    }
    let samples: HashSet<usize> = sample_uv.iter().filter_map(|&uv| nodes.find(uv)).collect();
    // 2. Crossings and T-junctions, then drop curve samples crowding a feature point.
    let segs = split_at_intersections(&mut nodes, &segs)?;
    let segs = drop_crowded_samples(&nodes, segs, &samples);
    // Crease vertices for the size field: junctions of three or more pieces, and crease ends
    // inside the cell (a boundary crossing is two nodes of one piece each).
    let mut degree = vec![0usize; nodes.uv.len()];
    for s in &segs {
        degree[s.a] += 1;
        degree[s.b] += 1;
    }
    let inside = |uv: DVec2| uv.x > 0.0 && uv.x < 1.0 && uv.y > 0.0 && uv.y < 1.0;
    let crease_vertices = (0..nodes.uv.len())
        .filter(|&n| degree[n] >= 3 || (degree[n] == 1 && inside(nodes.uv[n])))
        .map(|n| nodes.xy(n))
        .collect();
    let field = SizeField::graded(
        lat,
        h,
        pattern.mesh.crease_refinement,
        pattern.mesh.grading,
        segs.iter()
            .map(|s| [nodes.xy(s.a), nodes.xy(s.b)])
            .collect(),
    )
    .with_vertices(crease_vertices, pattern.mesh.vertex_refinement);

    // 3. Matched boundary parameters, crease chains between nodes.
    let on = |x: f64| x == 0.0 || x == 1.0;
    let mut feat_u_sides = Vec::new(); // v of points on the left/right sides
    let mut feat_v_sides = Vec::new(); // u of points on the bottom/top sides
    // Nodes still used by a crease piece (dropped curve samples are not).
    let mut used = vec![false; nodes.uv.len()];
    for s in &segs {
        used[s.a] = true;
        used[s.b] = true;
    }
    for (uv, _) in nodes.uv.iter().zip(&used).filter(|(_, u)| **u) {
        if on(uv.x) {
            feat_u_sides.push(uv.y);
        }
        if on(uv.y) {
            feat_v_sides.push(uv.x);
        }
    }
    // Matched sides follow the field; it is periodic, so a point and its partner on the
    // opposite side ask for the same spacing.
    let fref = &field;
    let side_size = |at: fn(f64) -> DVec2| move |t: f64| fref.at(lat.from_lattice(at(t)));
    let mut geo = Geometry {
        pv: side_params(
            feat_u_sides,
            lat.b.length(),
            tol,
            &field,
            side_size(|t| DVec2::new(0.0, t)),
        ),
        pu: side_params(
            feat_v_sides,
            lat.a.length(),
            tol,
            &field,
            side_size(|t| DVec2::new(t, 0.0)),
        ),
        chains: Vec::new(),
        boundary_creases: Vec::new(),
    };
    // Local spacing at crease junctions (nodes with 3 or more pieces): the shortest piece
    // there. Straight pieces are graded down to it, so that all constraint edges meeting at a
    // junction have similar lengths.
    let piece_len = |s: &Seg| {
        let len = (nodes.xy(s.b) - nodes.xy(s.a)).length();
        len / (len / hc).ceil().max(1.0)
    };
    let mut junction: Vec<(usize, f64)> = vec![(0, f64::INFINITY); nodes.uv.len()];
    for s in &segs {
        let l = piece_len(s);
        for n in [s.a, s.b] {
            junction[n].0 += 1;
            junction[n].1 = junction[n].1.min(l);
        }
    }
    let local = |n: usize| (junction[n].0 >= 3).then_some(junction[n].1);
    for s in &segs {
        let tag = CreaseTag {
            crease: s.crease,
            assignment: pattern.creases[s.crease as usize].assignment,
        };
        let (ua, ub) = (nodes.uv[s.a], nodes.uv[s.b]);
        if on(ua.x) && ua.x == ub.x {
            geo.boundary_creases
                .push((if ua.x == 0.0 { 0 } else { 1 }, ua.y, ub.y, tag));
        } else if on(ua.y) && ua.y == ub.y {
            geo.boundary_creases
                .push((if ua.y == 0.0 { 2 } else { 3 }, ua.x, ub.x, tag));
        } else {
            let len = (lat.from_lattice(ub) - lat.from_lattice(ua)).length();
            let ts = if field.is_graded() {
                let at = |t: f64| field.at(lat.from_lattice(ua + (ub - ua) * t));
                SizeField::subdivide(len, at, field.smallest() / 4.0)
            } else {
                graded(len, hc, local(s.a), local(s.b))
            };
            let uv = ts.into_iter().map(|t| ua + (ub - ua) * t).collect();
            geo.chains.push(Chain {
                ends: [s.a, s.b],
                uv,
                tag,
            });
        }
    }

    // 4-5. Triangulate and refine; split constraint edges next to bad triangles and repeat.
    let threshold = pattern.mesh.min_angle_deg - SPLIT_SLACK_DEG;
    let mut round = 0;
    // Interior points of a graded mesh: centroids of triangles larger than the field asks.
    let mut extra: Vec<DVec2> = Vec::new();
    let mut size_rounds = 0;
    loop {
        let built = build(pattern, &nodes.uv, &used, &geo, &extra, max_vertices)?;
        let oversized = if field.is_graded() && size_rounds < MAX_SIZE_ROUNDS {
            oversized_centroids(&built.result.0, &field)
        } else {
            Vec::new()
        };
        if std::env::var_os("FOLDMAT_MESH_DEBUG").is_some() {
            eprintln!(
                "round {round}/{size_rounds}: {} vertices, min angle {:.2} deg, {} splits, {} oversized",
                built.result.1.vertices,
                built.min_angle,
                built.splits.len(),
                oversized.len()
            );
            if let Some(w) = &built.worst {
                eprintln!(
                    "  worst {:.2} deg at {:?} ({:?})",
                    w.angle_deg, w.at, w.features
                );
            }
        }
        if !oversized.is_empty() {
            extra.extend(oversized);
            size_rounds += 1;
            continue;
        }
        if built.splits.is_empty() || round >= MAX_SPLIT_ROUNDS || built.min_angle >= threshold {
            let asked = pattern.mesh.min_angle_deg;
            if let Some(w) = built.worst
                && w.angle_deg < asked / SLIVER_FACTOR
            {
                let mut f = w.features;
                f.dedup();
                let features = match f.len() {
                    0 => "two creases".to_string(),
                    1 => format!("{} and a nearby feature", f[0]),
                    _ => f.join(" and "),
                };
                return Err(MeshingError::Sliver {
                    angle_deg: w.angle_deg,
                    asked_deg: asked,
                    x: w.at.x,
                    y: w.at.y,
                    gap: w.gap,
                    features,
                });
            }
            return Ok(built.result);
        }
        round += 1;
        let mut chain_splits: Vec<(usize, usize)> = Vec::new();
        let mut side_splits: [Vec<usize>; 2] = Default::default();
        for s in built.splits {
            match s {
                Origin::Chain(k, m) => chain_splits.push((k, m)),
                Origin::Side(pair, k) => side_splits[pair].push(k),
            }
        }
        chain_splits.sort_unstable();
        chain_splits.dedup();
        for &(k, m) in chain_splits.iter().rev() {
            let c = &mut geo.chains[k];
            let mid = 0.5 * (c.uv[m] + c.uv[m + 1]);
            c.uv.insert(m + 1, mid);
        }
        for (pair, mut ks) in side_splits.into_iter().enumerate() {
            ks.sort_unstable();
            ks.dedup();
            let params = if pair == 0 { &mut geo.pv } else { &mut geo.pu };
            for &k in ks.iter().rev() {
                let mid = 0.5 * (params[k] + params[k + 1]);
                params.insert(k + 1, mid);
            }
        }
    }
}

/// Parameters in \[0, 1\] (0 and 1 included) subdividing a straight piece of length `len` at
/// spacing about `h`, graded (factor 1.6 per piece) from `la` / `lb` at the ends when given.
fn graded(len: f64, h: f64, la: Option<f64>, lb: Option<f64>) -> Vec<f64> {
    let n = (len / h).ceil().max(1.0);
    let hu = len / n;
    let ramp = |l: Option<f64>| {
        let mut out = Vec::new();
        if let Some(mut l) = l {
            while l < 0.7 * hu {
                out.push(l);
                l *= 1.6;
            }
        }
        out
    };
    let (mut ra, mut rb) = (ramp(la), ramp(lb));
    let sum = |r: &Vec<f64>| r.iter().sum::<f64>();
    while sum(&ra) + sum(&rb) > len - 0.5 * hu && !(ra.is_empty() && rb.is_empty()) {
        if sum(&ra) >= sum(&rb) {
            ra.pop();
        } else {
            rb.pop();
        }
    }
    let mid = len - sum(&ra) - sum(&rb);
    let nm = (mid / hu).round().max(1.0) as usize;
    let mut pieces = ra;
    pieces.extend(std::iter::repeat_n(mid / nm as f64, nm));
    pieces.extend(rb.into_iter().rev());
    let mut t = vec![0.0];
    let mut acc = 0.0;
    for p in &pieces[..pieces.len() - 1] {
        acc += p;
        t.push(acc / len);
    }
    t.push(1.0);
    t
}

/// At most this many rounds of inserting points where a graded mesh is coarser than its field
/// (each re-triangulates the cell; each round splits every oversized triangle in three, and
/// about `2 log_3 (crease_refinement)` + 2 rounds suffice).
const MAX_SIZE_ROUNDS: usize = 24;

/// Centroids (lattice coordinates in the cell) of the triangles whose size (the edge of the
/// equilateral triangle of the same area) exceeds the field at their centroid.
///
/// Centroids closer than [`CONSTRAINT_CLEARANCE`] times the local size to a crease or to the
/// cell boundary are left out: those triangles are sized by the constraint's own spacing, and
/// a point that close would encroach the constraint edge, which refinement may not split
/// (the boundary must stay matched), leaving a sliver.
fn oversized_centroids(mesh: &PeriodicMesh, field: &SizeField) -> Vec<DVec2> {
    let lat = mesh.lattice;
    let area = lat.signed_area().abs();
    // Distances between opposite sides: the cell's two heights.
    let (height_u, height_v) = (area / lat.b.length(), area / lat.a.length());
    (0..mesh.triangles.len())
        .filter_map(|t| {
            let p = mesh.triangles[t].map(|c| mesh.rest_corner(c));
            let tri_area = 0.5 * (p[1] - p[0]).perp_dot(p[2] - p[0]);
            let c = (p[0] + p[1] + p[2]) / 3.0;
            let s = field.at(c);
            if sizing::equilateral_size(tri_area) <= s {
                return None;
            }
            let uv = lat.to_lattice(c);
            let uv = uv - uv.floor();
            let to_boundary =
                (uv.x.min(1.0 - uv.x) * height_u).min(uv.y.min(1.0 - uv.y) * height_v);
            let clear = CONSTRAINT_CLEARANCE * s;
            (to_boundary > clear && field.crease_distance(c) > clear).then_some(uv)
        })
        .collect()
}

/// See [`oversized_centroids`].
const CONSTRAINT_CLEARANCE: f64 = 0.5;

/// Slack \[deg\] below the requested minimum angle that is accepted without splitting
/// constraint edges further.
const SPLIT_SLACK_DEG: f64 = 1.0;
/// At most this many rounds of constraint splitting (each re-triangulates the cell).
const MAX_SPLIT_ROUNDS: usize = 6;

/// A crease piece between two nodes, subdivided: lattice coordinates from node `ends\[0\]` to
/// node `ends\[1\]`.
struct Chain {
    ends: [usize; 2],
    uv: Vec<DVec2>,
    tag: CreaseTag,
}

/// Everything the triangulation is built from.
struct Geometry {
    /// Parameters v of the matched points on the left/right sides, 0 and 1 included.
    pv: Vec<f64>,
    /// Parameters u of the matched points on the bottom/top sides, 0 and 1 included.
    pu: Vec<f64>,
    chains: Vec<Chain>,
    /// Crease pieces along the boundary: side (0 left, 1 right, 2 bottom, 3 top), parameter
    /// range, tag.
    boundary_creases: Vec<(usize, f64, f64, CreaseTag)>,
}

/// Where a constraint edge came from: piece `m` of chain `k`, or interval `k` of side pair 0
/// (left/right) or 1 (bottom/top).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Origin {
    Chain(usize, usize),
    Side(usize, usize),
}

/// The worst triangle of a mesh whose smallest angle is not an input angle (not between two
/// constraint edges).
#[derive(Clone, Debug)]
struct Sliver {
    angle_deg: f64,
    at: DVec2,
    /// Its smallest altitude \[m\]: how close the features that pinch it come.
    gap: f64,
    /// What its constraint edges lie on: creases, the cell boundary.
    features: Vec<String>,
}

/// A mesh whose worst non-input angle is below the asked minimum over this factor is refused
/// ([`MeshingError::Sliver`]): refinement could not resolve a near-miss of two features.
/// Measured at 25 degrees asked: a crease 1e-6 L from the boundary left 0.06 deg, 1e-3 L
/// 1.15 deg; legitimate tight spots stay above it (a 1-degree crease wedge 7.6 deg, every
/// library family at its range ends at a doubled edge length 4.5 deg or more).
const SLIVER_FACTOR: f64 = 10.0;

struct Built {
    result: (PeriodicMesh, MeshQuality),
    min_angle: f64,
    /// The worst triangle that is not an input angle.
    worst: Option<Sliver>,
    /// Constraint edges encroached by the opposite vertex of a triangle below the threshold.
    splits: Vec<Origin>,
}

fn build(
    pattern: &Pattern,
    node_uv: &[DVec2],
    used: &[bool],
    geo: &Geometry,
    extra: &[DVec2],
    max_vertices: usize,
) -> Result<Built, MeshingError> {
    let lat = pattern.lattice;
    let h = pattern.mesh.target_edge_length;
    let on = |x: f64| x == 0.0 || x == 1.0;
    let (pv, pu) = (&geo.pv, &geo.pu);
    let mut pts: Vec<MeshPoint> = Vec::new();
    let mut masters = 0u32;
    let point = |pts: &mut Vec<MeshPoint>, uv: DVec2, corner: Corner| {
        pts.push(MeshPoint {
            pos: lat.from_lattice(uv),
            corner,
        });
        pts.len() - 1
    };
    // Corners: one master vertex, four points.
    let m0 = masters;
    masters += 1;
    let corner_ids = [[0, 0], [1, 0], [0, 1], [1, 1]].map(|o| {
        point(
            &mut pts,
            DVec2::new(o[0] as f64, o[1] as f64),
            Corner::new(m0, o),
        )
    });
    // side_ids[s][k]: point of parameter k on side s (0 left, 1 right, 2 bottom, 3 top).
    let mut side_ids: [Vec<usize>; 4] = Default::default();
    side_ids[0].push(corner_ids[0]);
    side_ids[1].push(corner_ids[1]);
    for &v in &pv[1..pv.len() - 1] {
        let m = masters;
        masters += 1;
        side_ids[0].push(point(&mut pts, DVec2::new(0.0, v), Corner::new(m, [0, 0])));
        side_ids[1].push(point(&mut pts, DVec2::new(1.0, v), Corner::new(m, [1, 0])));
    }
    side_ids[0].push(corner_ids[2]);
    side_ids[1].push(corner_ids[3]);
    side_ids[2].push(corner_ids[0]);
    side_ids[3].push(corner_ids[2]);
    for &u in &pu[1..pu.len() - 1] {
        let m = masters;
        masters += 1;
        side_ids[2].push(point(&mut pts, DVec2::new(u, 0.0), Corner::new(m, [0, 0])));
        side_ids[3].push(point(&mut pts, DVec2::new(u, 1.0), Corner::new(m, [0, 1])));
    }
    side_ids[2].push(corner_ids[1]);
    side_ids[3].push(corner_ids[3]);

    // Nodes to points.
    let node_point: Vec<usize> = node_uv
        .iter()
        .zip(used)
        .map(|(&uv, &used)| {
            if !used {
                usize::MAX
            } else if on(uv.x) {
                let k = nearest(pv, uv.y);
                side_ids[if uv.x == 0.0 { 0 } else { 1 }][k]
            } else if on(uv.y) {
                let k = nearest(pu, uv.x);
                side_ids[if uv.y == 0.0 { 2 } else { 3 }][k]
            } else {
                let m = masters;
                masters += 1;
                point(&mut pts, uv, Corner::new(m, [0, 0]))
            }
        })
        .collect();

    // Crease constraint edges (point, point, tag, origin).
    let mut crease_edges: Vec<(usize, usize, CreaseTag)> = Vec::new();
    let mut origins: HashMap<(usize, usize), Origin> = HashMap::default();
    for &(side, t0, t1, tag) in &geo.boundary_creases {
        let params = if side < 2 { pv } else { pu };
        let (k0, k1) = (nearest(params, t0), nearest(params, t1));
        for k in k0.min(k1)..k0.max(k1) {
            crease_edges.push((side_ids[side][k], side_ids[side][k + 1], tag));
        }
    }
    for (ci, c) in geo.chains.iter().enumerate() {
        let n = c.uv.len() - 1;
        let mut prev = node_point[c.ends[0]];
        for k in 1..=n {
            let next = if k == n {
                node_point[c.ends[1]]
            } else {
                let m = masters;
                masters += 1;
                point(&mut pts, c.uv[k], Corner::new(m, [0, 0]))
            };
            crease_edges.push((prev, next, c.tag));
            origins.insert((prev.min(next), prev.max(next)), Origin::Chain(ci, k - 1));
            prev = next;
        }
    }
    for &uv in extra {
        let m = masters;
        masters += 1;
        point(&mut pts, uv, Corner::new(m, [0, 0]));
    }
    for (side, ids) in side_ids.iter().enumerate() {
        for (k, w) in ids.windows(2).enumerate() {
            origins.insert((w[0].min(w[1]), w[0].max(w[1])), Origin::Side(side / 2, k));
        }
    }

    // Constraint edges at each point (for the graded mesh's splits).
    let graded = pattern.mesh.is_graded();
    let mut incident: HashMap<usize, Vec<Origin>> = HashMap::default();
    if graded {
        for (&(a, b), &o) in &origins {
            incident.entry(a).or_default().push(o);
            incident.entry(b).or_default().push(o);
        }
    }

    // Triangulate in a slightly larger box, refine, keep the cell.
    let corners = [DVec2::ZERO, lat.a, lat.b, lat.a + lat.b];
    let lo = corners
        .iter()
        .fold(DVec2::splat(f64::INFINITY), |m, c| m.min(*c));
    let hi = corners
        .iter()
        .fold(DVec2::splat(f64::NEG_INFINITY), |m, c| m.max(*c));
    let margin = (2.0 * h).max(0.02 * (hi - lo).max_element());
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let tri_err = |e: spade::InsertionError| MeshingError::Triangulation(format!("{e:?}"));
    for c in [
        DVec2::new(lo.x - margin, lo.y - margin),
        DVec2::new(hi.x + margin, lo.y - margin),
        DVec2::new(hi.x + margin, hi.y + margin),
        DVec2::new(lo.x - margin, hi.y + margin),
    ] {
        cdt.insert(Point2::new(c.x, c.y)).map_err(tri_err)?;
    }
    let mut handle_point: HashMap<usize, usize> = HashMap::default();
    let mut handles = Vec::with_capacity(pts.len());
    for (i, p) in pts.iter().enumerate() {
        let hd = cdt.insert(Point2::new(p.pos.x, p.pos.y)).map_err(tri_err)?;
        if let Some(&j) = handle_point.get(&hd.index()) {
            return Err(MeshingError::Triangulation(format!(
                "mesh points {j} and {i} coincide at ({}, {}) m",
                p.pos.x, p.pos.y
            )));
        }
        handle_point.insert(hd.index(), i);
        handles.push(hd);
    }
    let constrain = |cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
                     i: usize,
                     j: usize|
     -> Result<(), MeshingError> {
        let (a, b) = (handles[i], handles[j]);
        if cdt.exists_constraint(a, b) {
            return Ok(());
        }
        if !cdt.can_add_constraint(a, b) {
            return Err(MeshingError::Triangulation(format!(
                "constraint from ({}, {}) to ({}, {}) m crosses another constraint",
                pts[i].pos.x, pts[i].pos.y, pts[j].pos.x, pts[j].pos.y
            )));
        }
        cdt.add_constraint(a, b);
        if !cdt.exists_constraint(a, b) {
            return Err(MeshingError::Triangulation(format!(
                "constraint from ({}, {}) to ({}, {}) m passes through another mesh point",
                pts[i].pos.x, pts[i].pos.y, pts[j].pos.x, pts[j].pos.y
            )));
        }
        Ok(())
    };
    for ids in &side_ids {
        for w in ids.windows(2) {
            constrain(&mut cdt, w[0], w[1])?;
        }
    }
    for &(i, j, _) in &crease_edges {
        constrain(&mut cdt, i, j)?;
    }
    let box_area = (hi - lo + 2.0 * margin).element_product();
    let tri_area = 3f64.sqrt() / 4.0 * h * h;
    let limit = (8.0 * box_area / tri_area) as usize + 10 * pts.len() + 1000;
    // Refinement adds points in the margin box too: allow the budget over the box's area.
    let budget = ((max_vertices as f64) * box_area / lat.signed_area()) as usize;
    let over_budget = |n: usize| MeshingError::VertexBudget {
        how: "at least",
        vertices: n,
        limit: max_vertices,
        edge_length: h,
    };
    if pts.len() > max_vertices {
        return Err(over_budget(pts.len()));
    }
    let (limit, budget_bound) = if budget.saturating_sub(pts.len()) < limit {
        (budget.saturating_sub(pts.len()), true)
    } else {
        (limit, false)
    };
    let result = refine_guarded(&mut cdt, pattern.mesh.min_angle_deg, tri_area, limit)?;
    if !result.refinement_complete {
        if budget_bound {
            return Err(over_budget(max_vertices));
        }
        return Err(MeshingError::RefinementIncomplete { limit });
    }

    // Torus mesh.
    let threshold = (pattern.mesh.min_angle_deg - SPLIT_SLACK_DEG).to_radians();
    let mut splits = Vec::new();
    let mut rest = vec![DVec2::ZERO; masters as usize];
    for p in &pts {
        if p.corner.offset == [0, 0] {
            rest[p.corner.vertex as usize] = p.pos;
        }
    }
    let mut steiner: HashMap<usize, u32> = HashMap::default();
    let mut triangles = Vec::new();
    let mut worst: Option<Sliver> = None;
    for f in cdt.inner_faces() {
        let vs = f.vertices();
        let xs = vs.map(|v| DVec2::new(v.position().x, v.position().y));
        let centroid = lat.to_lattice((xs[0] + xs[1] + xs[2]) / 3.0);
        if !(centroid.x > 0.0 && centroid.x < 1.0 && centroid.y > 0.0 && centroid.y < 1.0) {
            continue;
        }
        let mut tri = [Corner::new(0, [0, 0]); 3];
        for k in 0..3 {
            let idx = vs[k].fix().index();
            tri[k] = if let Some(&pi) = handle_point.get(&idx) {
                pts[pi].corner
            } else {
                let m = *steiner.entry(idx).or_insert_with(|| {
                    rest.push(xs[k]);
                    (rest.len() - 1) as u32
                });
                Corner::new(m, [0, 0])
            };
        }
        // Constraint edges encroached by the opposite corner of a bad triangle.
        let angle = |k: usize| {
            let (e1, e2) = (xs[(k + 1) % 3] - xs[k], xs[(k + 2) % 3] - xs[k]);
            e1.perp_dot(e2).atan2(e1.dot(e2)).abs()
        };
        let is_constraint = |i: usize, j: usize| {
            let ids = [i, j].map(|v| handle_point.get(&vs[v].fix().index()));
            match ids {
                [Some(&a), Some(&b)] => origins.get(&(a.min(b), a.max(b))).copied(),
                _ => None,
            }
        };
        let kmin = (0..3)
            .min_by(|&i, &j| angle(i).total_cmp(&angle(j)))
            .unwrap();
        // A small angle between two constraint edges is an input angle: splitting cannot help.
        let input_angle = is_constraint(kmin, (kmin + 1) % 3).is_some()
            && is_constraint(kmin, (kmin + 2) % 3).is_some();
        if !input_angle {
            let a = angle(kmin).to_degrees();
            if worst.as_ref().is_none_or(|w: &Sliver| a < w.angle_deg) {
                let mut features: Vec<String> = (0..3)
                    .filter_map(|k| is_constraint((k + 1) % 3, (k + 2) % 3))
                    .map(|o| match o {
                        Origin::Chain(c, _) => pattern
                            .crease_ref(geo.chains[c].tag.crease as usize)
                            .to_string(),
                        Origin::Side(..) => "the cell boundary".to_string(),
                    })
                    .collect();
                // A corner on the cell boundary (the side a crease runs next to).
                let on_side = (0..3).any(|k| {
                    handle_point.contains_key(&vs[k].fix().index()) && {
                        let uv = lat.to_lattice(xs[k]);
                        [uv.x, uv.y]
                            .iter()
                            .any(|t| t.abs() < 1e-9 || (t - 1.0).abs() < 1e-9)
                    }
                });
                if on_side {
                    features.push("the cell boundary".to_string());
                }
                features.sort();
                features.dedup();
                let area2 = (xs[1] - xs[0]).perp_dot(xs[2] - xs[0]).abs();
                let longest = (0..3)
                    .map(|k| (xs[(k + 1) % 3] - xs[k]).length())
                    .fold(0.0, f64::max);
                worst = Some(Sliver {
                    angle_deg: a,
                    at: (xs[0] + xs[1] + xs[2]) / 3.0,
                    gap: area2 / longest,
                    features,
                });
            }
        }
        if angle(kmin) < threshold && !input_angle {
            let before = splits.len();
            for k in 0..3 {
                if angle(k) <= std::f64::consts::FRAC_PI_2 {
                    continue;
                }
                if let Some(o) = is_constraint((k + 1) % 3, (k + 2) % 3) {
                    splits.push(o);
                }
            }
            // On a graded mesh a bad triangle can sit next to a constraint whose edges are
            // too long for the sizes around it (its circumcentre encroaches an edge that is
            // not its own, and refinement may not split constraints): split the constraint
            // edges at its constrained corners.
            if graded && splits.len() == before {
                for v in vs {
                    if let Some(&pi) = handle_point.get(&v.fix().index())
                        && let Some(os) = incident.get(&pi)
                    {
                        splits.extend(os.iter().copied());
                    }
                }
            }
        }
        if (xs[1] - xs[0]).perp_dot(xs[2] - xs[0]) < 0.0 {
            tri.swap(1, 2);
        }
        triangles.push(tri);
    }
    for (&idx, &m) in &steiner {
        let uv = lat.to_lattice(rest[m as usize]);
        if !(uv.x > 0.0 && uv.x < 1.0 && uv.y > 0.0 && uv.y < 1.0) {
            return Err(MeshingError::Triangulation(format!(
                "refinement put vertex {idx} on or outside the cell boundary at ({}, {}) m",
                rest[m as usize].x, rest[m as usize].y
            )));
        }
    }
    let mut mesh = PeriodicMesh::new(lat, rest, triangles, &[])?;
    // Tag crease edges through one edge map (PeriodicMesh::new would rebuild it per crease).
    let map: HashMap<EdgeKey, usize> = mesh
        .edges
        .iter()
        .enumerate()
        .map(|(i, e)| (EdgeKey::new(e.ends[0], e.ends[1]), i))
        .collect();
    for &(i, j, tag) in &crease_edges {
        let (p, q) = (pts[i].corner, pts[j].corner);
        let Some(&e) = map.get(&EdgeKey::new(p, q)) else {
            return Err(MeshError::CreaseEdgeMissing {
                vertices: [p.vertex, q.vertex],
            }
            .into());
        };
        mesh.edges[e].crease = Some(tag);
    }
    mesh.crease_stiffness = pattern.creases.iter().map(|c| c.stiffness).collect();
    if mesh.vertex_count() > max_vertices {
        return Err(over_budget(mesh.vertex_count()));
    }
    let q = MeshQuality::of(&mesh);
    Ok(Built {
        worst,
        min_angle: q.min_angle_deg,
        result: (mesh, q),
        splits,
    })
}

/// spade's Ruppert refinement of `cdt` to a minimum angle and a largest triangle area, with at
/// most `limit` new vertices, constraint edges kept; a panic inside spade (degenerate input)
/// becomes [`MeshingError::RefinementPanic`]. Shared by the Delaunay and the symmetric mesher.
pub(crate) fn refine_guarded(
    cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
    min_angle_deg: f64,
    max_area: f64,
    limit: usize,
) -> Result<spade::RefinementResult, MeshingError> {
    let params = RefinementParameters::<f64>::new()
        .with_angle_limit(AngleLimit::from_deg(min_angle_deg))
        .with_max_allowed_area(max_area)
        .with_max_additional_vertices(limit)
        .keep_constraint_edges();
    catch_unwind(AssertUnwindSafe(|| cdt.refine(params))).map_err(|e| {
        let msg = e
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| e.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "panic".into());
        MeshingError::RefinementPanic(msg)
    })
}

#[cfg(test)]
mod tests;
