//! Symmetric periodic meshing: mesh one fundamental domain of the pattern's symmetry group and
//! replicate it by the group, so that every symmetry maps vertices to vertices and triangles
//! to triangles (positions to round-off, connectivity exactly).
//!
//! The group is `G / L` ([`SymmetryGroup`]): n coset representatives `g(x) = m x + t`. Steps:
//!
//! 1. **Fundamental domain.** The Dirichlet (Voronoi) cell of a generic point `p` in its orbit
//!    `{g(p) + l}`: `F = {x : |x - p| <= |x - q|}` for every orbit point `q != p`. It is a
//!    convex polygon, `n` images of it tile the torus, and its faces come in pairs: the face on
//!    the bisector of `p` and `q = gamma(p)` is mapped by `gamma^-1` onto the face on the
//!    bisector of `p` and `gamma^-1(p)` (a face on a mirror line is its own partner, fixed
//!    pointwise; a face through a 2-fold centre is its own partner, reversed). Several `p` are
//!    tried; the domain whose mesh has the largest minimum angle is kept.
//! 2. **Creases in F.** Every crease is sampled as the Delaunay mesher samples it (at the
//!    target spacing, curves within 1 % of it), translated by the lattice vectors that reach
//!    F, clipped to F; pieces along a face are boundary creases. Pieces are split at their
//!    crossings and T-junctions.
//! 3. **Boundary points in matched pairs.** On each face pair the feature parameters (crease
//!    crossings, ends of boundary creases) of both faces are merged (within 5 % of the target
//!    length: the crossing of a curve's chord with a face and the image of its partner's
//!    crossing agree to the chord error), subdivided at the target spacing, and the points of
//!    the partner face are the *images* of the points of the face. Crease ends on the partner
//!    face move onto those images.
//! 4. **Mesh F** with spade (constrained Delaunay in a box a little larger than F, refined to
//!    the target area and minimum angle with every constraint edge kept, triangles with their
//!    centroid in F kept), as [`super::cdt`] does for the cell.
//! 5. **Replicate.** Every vertex of F's mesh is mapped by every element and reduced into the
//!    cell; coincident points (within 1e-9 of the cell size, on the torus) are one master
//!    vertex. Triangles of mirrored images are turned to stay counter-clockwise. Crease edges
//!    are tagged with the crease their midpoint lies on.
//!
//! The mesh is checked with [`vertex_maps`] before it is returned.
//!
//! **Graded meshes** (`crease_refinement > 1`): F is meshed to the same size field as the
//! Delaunay mesher's ([`SizeField`]: `h / crease_refinement` at the creases, growing by
//! `grading` per distance, finer still at crease vertices by `vertex_refinement`): creases are
//! sampled at `h_c`, boundary points and crease chains are spaced by the field (on a face, the
//! smaller of the field at a point and at its image on the partner face, so that a face
//! through a 2-fold centre stays its own image), and rounds of centroid insertion refine the
//! triangles of F that are larger than the field. Whatever the field, the mesh is symmetric by
//! construction: F is meshed once and replicated. The field is built from the pattern's own
//! crease samples and crease vertices (ends met by one or by three or more crease ends, or
//! by an end on another crease's interior), which for a symmetric pattern is symmetric to the
//! sampling's chord error.
//!
//! Limitation: no constraint splitting rounds are run: the minimum angle asked is what spade
//! reaches with the domain's boundary as constraints (reported in [`MeshQuality`]).

// FxHash: the keys are small integers and lattice cells, no adversarial input (the uniform
// 21k-vertex Miura meshed in 2.95 s with SipHash, 1.78 s with FxHash).
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

use glam::DVec2;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::cdt::{BEZIER_MAX_DEVIATION, MeshQuality, MeshingError, estimate_vertices};
use super::sizing::{self, SizeField};
use super::torus::EdgeKey;
use super::{Corner, CreaseTag, MeshError, PeriodicMesh};
use crate::pattern::geometry::{self, SegmentGrid};
use crate::pattern::lattice::Lattice;
use crate::pattern::symmetry::{Affine, SymmetryGroup};
use crate::pattern::{CreaseCurve, Pattern};

/// Problems of the symmetric mesher (the caller may fall back to the Delaunay mesher).
#[derive(Debug, thiserror::Error)]
pub enum SymmetricMeshError {
    /// The pattern or the triangulation failed as in the Delaunay mesher.
    #[error(transparent)]
    Meshing(#[from] MeshingError),
    /// The group is trivial: there is nothing to replicate.
    #[error("the pattern has no symmetry beyond the lattice translations")]
    Trivial,
    /// No fundamental domain could be built (degenerate orbit, a face pairing not found).
    #[error("no fundamental domain: {0}")]
    Domain(String),
    /// The replicated mesh is not invariant under an element (a bug; the message says where).
    #[error("the replicated mesh is not symmetric: {0}")]
    NotInvariant(String),
}

/// What the symmetric mesher did.
#[derive(Clone, Debug, PartialEq)]
pub struct SymmetricMeshInfo {
    /// Order of the group modulo the lattice (number of images of the domain).
    pub order: usize,
    /// Vertices of the fundamental domain polygon \[m\].
    pub domain: Vec<DVec2>,
    /// Vertices of the domain's own mesh.
    pub domain_vertices: usize,
}

/// One face of the fundamental domain.
#[derive(Clone, Copy, Debug)]
struct Face {
    a: DVec2,
    b: DVec2,
    /// `gamma`: the face lies on the bisector of `p` and `gamma(p)`.
    gamma: Affine,
    /// Index of the partner face (the image of this one under `gamma^-1`).
    partner: usize,
}

/// The fundamental domain: a convex counter-clockwise polygon with paired faces.
#[derive(Clone, Debug)]
struct Domain {
    faces: Vec<Face>,
}

impl Domain {
    fn vertices(&self) -> Vec<DVec2> {
        self.faces.iter().map(|f| f.a).collect()
    }

    fn contains(&self, x: DVec2, tol: f64) -> bool {
        self.faces.iter().all(|f| {
            let d = f.b - f.a;
            d.perp_dot(x - f.a) / d.length() >= -tol
        })
    }

    fn area(&self) -> f64 {
        0.5 * self.faces.iter().map(|f| f.a.perp_dot(f.b)).sum::<f64>()
    }
}

/// Every element of the group combined with the lattice offsets in `-r..=r`: the maps whose
/// images of `p` are the orbit points near it.
fn nearby_maps(group: &SymmetryGroup, r: i32) -> Vec<Affine> {
    let mut out = Vec::new();
    for e in &group.elements {
        for i in -r..=r {
            for j in -r..=r {
                out.push(Affine::translation(group.lattice.offset([i, j])).after(e));
            }
        }
    }
    out
}

/// The Dirichlet cell of `p` in its orbit (step 1 of the module docs).
fn dirichlet_domain(group: &SymmetryGroup, p: DVec2) -> Result<Domain, SymmetricMeshError> {
    let lat = &group.lattice;
    let scale = lat.a.length().max(lat.b.length());
    let tol = 1e-12 * scale;
    // Start from a box around p, each edge labelled None.
    let r = 3.0 * scale;
    let mut poly: Vec<(DVec2, Option<Affine>)> = [
        DVec2::new(-r, -r),
        DVec2::new(r, -r),
        DVec2::new(r, r),
        DVec2::new(-r, r),
    ]
    .iter()
    .map(|&d| (p + d, None))
    .collect();
    for g in nearby_maps(group, 2) {
        let q = g.apply(p);
        if (q - p).length() < 1e-9 * scale {
            continue;
        }
        // Keep x with (q - p) . x <= (|q|^2 - |p|^2) / 2.
        let n = q - p;
        let c = 0.5 * (q.length_squared() - p.length_squared());
        let side = |x: DVec2| n.dot(x) - c;
        let mut out: Vec<(DVec2, Option<Affine>)> = Vec::with_capacity(poly.len() + 1);
        for k in 0..poly.len() {
            let (x0, lab) = poly[k];
            let (x1, _) = poly[(k + 1) % poly.len()];
            let (s0, s1) = (side(x0), side(x1));
            let in0 = s0 <= tol * n.length();
            let in1 = s1 <= tol * n.length();
            if in0 {
                out.push((x0, lab));
            }
            if in0 != in1 {
                let t = s0 / (s0 - s1);
                let x = x0 + t * (x1 - x0);
                // Entering the half-plane: the new edge from x runs along the old edge's line;
                // leaving it: the edge from x runs along the bisector.
                out.push((x, if in0 { Some(g) } else { lab }));
            }
        }
        poly = out;
        if poly.len() < 3 {
            return Err(SymmetricMeshError::Domain("the cell collapsed".into()));
        }
    }
    // Drop vertices that repeat (zero-length faces).
    let mut clean: Vec<(DVec2, Option<Affine>)> = Vec::new();
    for v in poly {
        if let Some(last) = clean.last()
            && (last.0 - v.0).length() < 1e-9 * scale
        {
            let last = clean.len() - 1;
            clean[last].1 = v.1;
            continue;
        }
        clean.push(v);
    }
    if clean.len() > 1 && (clean[0].0 - clean[clean.len() - 1].0).length() < 1e-9 * scale {
        clean.pop();
    }
    let mut faces = Vec::with_capacity(clean.len());
    for k in 0..clean.len() {
        let (a, lab) = clean[k];
        let b = clean[(k + 1) % clean.len()].0;
        let Some(gamma) = lab else {
            return Err(SymmetricMeshError::Domain(
                "a face of the starting box survived (orbit too sparse)".into(),
            ));
        };
        faces.push(Face {
            a,
            b,
            gamma,
            partner: usize::MAX,
        });
    }
    // Partner: the face labelled gamma^-1; gamma^-1 maps this face onto it.
    for k in 0..faces.len() {
        let inv = faces[k].gamma.inverse();
        let (a, b) = (inv.apply(faces[k].a), inv.apply(faces[k].b));
        let found = (0..faces.len()).find(|&j| {
            let f = &faces[j];
            let d1 = (f.a - a).length().max((f.b - b).length());
            let d2 = (f.a - b).length().max((f.b - a).length());
            d1.min(d2) < 1e-7 * scale
        });
        match found {
            Some(j) => faces[k].partner = j,
            None => {
                return Err(SymmetricMeshError::Domain(format!(
                    "face {k} has no partner under the inverse of its element"
                )));
            }
        }
    }
    Ok(Domain { faces })
}

/// Shortest face over the square root of the area: small values mean a face that forces
/// small triangles.
fn domain_score(d: &Domain) -> f64 {
    let shortest = d
        .faces
        .iter()
        .map(|f| (f.b - f.a).length())
        .fold(f64::INFINITY, f64::min);
    shortest / d.area().abs().sqrt()
}

/// Generic starting points in lattice coordinates (irrational-looking, away from the usual
/// special positions 0, 1/2, 1/3, 1/4).
const SEEDS: [[f64; 2]; 16] = [
    [0.1379, 0.2213],
    [0.3131, 0.0917],
    [0.0773, 0.4109],
    [0.2617, 0.3371],
    [0.4241, 0.1559],
    [0.1867, 0.0631],
    [0.3683, 0.2879],
    [0.0521, 0.1747],
    [0.6173, 0.1291],
    [0.7411, 0.3557],
    [0.5387, 0.4423],
    [0.8293, 0.0743],
    [0.2089, 0.6637],
    [0.4517, 0.7219],
    [0.1123, 0.8461],
    [0.6779, 0.5903],
];

/// How many of the best-scored domains are meshed (the best mesh is kept).
const DOMAINS_TRIED: usize = 16;

/// Meshes `pattern` symmetrically under `group` within `max_vertices` vertices (see the module
/// docs). The group must hold only symmetries of the pattern (see
/// [`crate::pattern::symmetry::detect`]).
pub fn mesh_pattern_symmetric(
    pattern: &Pattern,
    group: &SymmetryGroup,
    max_vertices: usize,
) -> Result<(PeriodicMesh, MeshQuality, SymmetricMeshInfo), SymmetricMeshError> {
    pattern
        .validate(&format!("pattern \"{}\"", pattern.name))
        .map_err(MeshingError::from)?;
    if group.order() <= 1 {
        return Err(SymmetricMeshError::Trivial);
    }
    let estimate = estimate_vertices(pattern);
    if estimate > max_vertices {
        return Err(MeshingError::VertexBudget {
            how: "about",
            vertices: estimate,
            limit: max_vertices,
            edge_length: pattern.mesh.target_edge_length,
        }
        .into());
    }
    let lat = pattern.lattice;
    let mut domains: Vec<(f64, Domain)> = SEEDS
        .iter()
        .filter_map(|s| {
            let p = lat.from_lattice(DVec2::new(s[0], s[1]));
            dirichlet_domain(group, p).ok()
        })
        .map(|d| (domain_score(&d), d))
        .collect();
    if domains.is_empty() {
        return Err(SymmetricMeshError::Domain(
            "no seed point gave a domain".into(),
        ));
    }
    domains.sort_by(|x, y| y.0.total_cmp(&x.0));
    let mut best: Option<(PeriodicMesh, MeshQuality, SymmetricMeshInfo)> = None;
    let mut last_err = None;
    for (_, d) in domains.iter().take(DOMAINS_TRIED) {
        match mesh_with_domain(pattern, group, d, max_vertices) {
            Ok(r) => {
                if best
                    .as_ref()
                    .is_none_or(|b| r.1.min_angle_deg > b.1.min_angle_deg)
                {
                    best = Some(r);
                }
            }
            Err(e) => last_err = Some(e),
        }
    }
    match (best, last_err) {
        (Some(b), _) => Ok(b),
        (None, Some(e)) => Err(e),
        (None, None) => Err(SymmetricMeshError::Domain("nothing meshed".into())),
    }
}

/// A crease piece inside F between two nodes.
#[derive(Clone, Copy, Debug)]
struct Piece {
    a: usize,
    b: usize,
    crease: u32,
}

/// Points of F's mesh, merged within `tol`, each possibly on a face (with its parameter).
struct Nodes {
    pos: Vec<DVec2>,
    face: Vec<Option<(usize, f64)>>,
    /// An interior sample of a curve (not a kink, an end or a crossing): may be moved.
    smooth: Vec<bool>,
    tol: f64,
}

impl Nodes {
    fn add(&mut self, x: DVec2, dom: &Domain) -> usize {
        self.add_with(x, dom, false)
    }

    fn add_with(&mut self, x: DVec2, dom: &Domain, smooth: bool) -> usize {
        if let Some(i) = self.pos.iter().position(|p| (*p - x).length() <= self.tol) {
            self.smooth[i] &= smooth;
            return i;
        }
        self.smooth.push(smooth);
        // Snap onto a face it lies on.
        let mut face = None;
        let mut x = x;
        for (k, f) in dom.faces.iter().enumerate() {
            let (d, t) = geometry::point_segment_distance(x, f.a, f.b);
            if d <= self.tol {
                x = f.a + t * (f.b - f.a);
                face = Some((k, t));
                break;
            }
        }
        if face.is_some() {
            let last = self.smooth.len() - 1;
            self.smooth[last] = false;
        }
        self.pos.push(x);
        self.face.push(face);
        self.pos.len() - 1
    }
}

/// Clips segment x0-x1 to the convex domain (Cyrus-Beck); parameters of the inside part.
fn clip(dom: &Domain, x0: DVec2, x1: DVec2) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let d = x1 - x0;
    for f in &dom.faces {
        let e = f.b - f.a;
        // Inside: e x (x - a) >= 0.
        let num = e.perp_dot(x0 - f.a);
        let den = e.perp_dot(d);
        // Parallel to the face (to round-off): inside or outside as a whole.
        if den.abs() <= 1e-12 * e.length() * d.length() {
            if num < -1e-12 * e.length() * d.length().max(e.length()) {
                return None;
            }
            continue;
        }
        let t = -num / den;
        if den > 0.0 {
            t0 = t0.max(t);
        } else {
            t1 = t1.min(t);
        }
        if t0 >= t1 {
            return None;
        }
    }
    Some((t0, t1))
}

fn mesh_with_domain(
    pattern: &Pattern,
    group: &SymmetryGroup,
    dom: &Domain,
    max_vertices: usize,
) -> Result<(PeriodicMesh, MeshQuality, SymmetricMeshInfo), SymmetricMeshError> {
    let lat = pattern.lattice;
    let h = pattern.mesh.target_edge_length;
    // Spacing along the creases: h, or h / crease_refinement on a graded mesh.
    let hc = h / pattern.mesh.crease_refinement.max(1.0);
    let field = size_field(pattern, hc);
    let scale = pattern.cell_scale();
    let tol = crate::pattern::REL_TOL * scale;
    let match_tol = 0.05 * hc;
    let mut nodes = Nodes {
        pos: Vec::new(),
        face: Vec::new(),
        smooth: Vec::new(),
        tol: tol.max(1e-12 * scale),
    };
    for f in &dom.faces {
        nodes.add(f.a, dom);
    }
    // Lattice offsets that reach F from the cell.
    let (lo, hi) = dom.faces.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(l, hh), f| {
            let uv = lat.to_lattice(f.a);
            (l.min(uv), hh.max(uv))
        },
    );
    let range = |l: f64, hh: f64| ((l.floor() as i32) - 2)..=((hh.ceil() as i32) + 2);
    // 2. Crease pieces in F.
    let mut pieces: Vec<Piece> = Vec::new();
    let mut boundary_creases: Vec<(usize, f64, f64)> = Vec::new();
    let mut sampled: Vec<(DVec2, DVec2, u32)> = Vec::new();
    for (ci, c) in pattern.creases.iter().enumerate() {
        let (pts, _) = geometry::sample_curve_within(&c.curve, hc, BEZIER_MAX_DEVIATION * hc);
        let curved = matches!(c.curve, CreaseCurve::CubicBezier { .. });
        let last = pts.len() - 1;
        let uvs: Vec<DVec2> = pts.iter().map(|x| lat.to_lattice(*x)).collect();
        let (clo, chi) = uvs.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(l, hh), u| (l.min(*u), hh.max(*u)),
        );
        for i in range(lo.x - chi.x, hi.x - clo.x) {
            for j in range(lo.y - chi.y, hi.y - clo.y) {
                let shift = lat.offset([i, j]);
                for (wi, w) in pts.windows(2).enumerate() {
                    let (x0, x1) = (w[0] + shift, w[1] + shift);
                    sampled.push((x0, x1, ci as u32));
                    let Some((t0, t1)) = clip(dom, x0, x1) else {
                        continue;
                    };
                    let (p, q) = (x0 + t0 * (x1 - x0), x0 + t1 * (x1 - x0));
                    if (q - p).length() <= nodes.tol {
                        continue;
                    }
                    // Along a face?
                    let along = dom.faces.iter().position(|f| {
                        geometry::point_segment_distance(p, f.a, f.b).0 <= nodes.tol
                            && geometry::point_segment_distance(q, f.a, f.b).0 <= nodes.tol
                    });
                    if let Some(k) = along {
                        let f = &dom.faces[k];
                        let par =
                            |x: DVec2| (x - f.a).dot(f.b - f.a) / (f.b - f.a).length_squared();
                        boundary_creases.push((k, par(p), par(q)));
                        nodes.add(p, dom);
                        nodes.add(q, dom);
                        continue;
                    }
                    // Clipped ends are crossings with a face; unclipped interior samples of a
                    // curve may move.
                    let sa = curved && t0 == 0.0 && wi > 0;
                    let sb = curved && t1 == 1.0 && wi + 1 < last;
                    let (a, b) = (nodes.add_with(p, dom, sa), nodes.add_with(q, dom, sb));
                    if a != b {
                        pieces.push(Piece {
                            a,
                            b,
                            crease: ci as u32,
                        });
                    }
                }
            }
        }
    }
    let pieces = split_pieces(&mut nodes, dom, pieces);

    // 3. Boundary points in matched pairs.
    let nf = dom.faces.len();
    let mut face_feats: Vec<Vec<f64>> = vec![Vec::new(); nf];
    for f in nodes.face.iter().flatten() {
        face_feats[f.0].push(f.1);
    }
    for &(k, s0, s1) in &boundary_creases {
        face_feats[k].push(s0);
        face_feats[k].push(s1);
    }
    // Parameter on face j of the image under face k's map gamma^-1 of parameter s on face k.
    let map_param = |k: usize, s: f64| -> (usize, f64) {
        let f = &dom.faces[k];
        let j = f.partner;
        let g = &dom.faces[j];
        let x = f.gamma.inverse().apply(f.a + s * (f.b - f.a));
        let t = (x - g.a).dot(g.b - g.a) / (g.b - g.a).length_squared();
        (j, t.clamp(0.0, 1.0))
    };
    // face_points[k]: positions along face k, from a to b (a and b included).
    let mut face_points: Vec<Vec<DVec2>> = vec![Vec::new(); nf];
    let mut done = vec![false; nf];
    for k in 0..nf {
        if done[k] {
            continue;
        }
        let j = dom.faces[k].partner;
        let f = dom.faces[k];
        let len = (f.b - f.a).length();
        let mut feats: Vec<f64> = face_feats[k].clone();
        // Features of the partner, brought onto this face (the partner's map is the inverse).
        for &t in &face_feats[j] {
            let (kk, s) = map_param(j, t);
            debug_assert_eq!(kk, k);
            feats.push(s);
        }
        if j == k {
            let more: Vec<f64> = feats.iter().map(|&s| map_param(k, s).1).collect();
            feats.extend(more);
        }
        // The smaller of the field here and at the image on the partner face.
        let inv = f.gamma.inverse();
        let at = |t: f64| {
            let x = f.a + t * (f.b - f.a);
            field.at(x).min(field.at(inv.apply(x)))
        };
        let params = side_params(feats, len, match_tol, &field, at);
        let pts: Vec<DVec2> = params.iter().map(|&s| f.a + s * (f.b - f.a)).collect();
        let inv = f.gamma.inverse();
        let mut own = pts.clone();
        own[0] = f.a;
        *own.last_mut().unwrap() = f.b;
        face_points[k] = own;
        if j != k {
            let g = dom.faces[j];
            let mut img: Vec<DVec2> = pts.iter().map(|&x| inv.apply(x)).collect();
            // Images run from one end of g to the other; order them from g.a.
            if (img[0] - g.a).length() > (img[img.len() - 1] - g.a).length() {
                img.reverse();
            }
            img[0] = g.a;
            *img.last_mut().unwrap() = g.b;
            face_points[j] = img;
            done[j] = true;
        }
        // A self-paired face needs nothing more: its features were made symmetric, so the
        // uniform subdivision between them is its own image (to round-off, which the
        // replication merges).
        done[k] = true;
    }

    // 4. Points and constraints for spade.
    let mut pts: Vec<DVec2> = Vec::new();
    let mut face_ids: Vec<Vec<usize>> = vec![Vec::new(); nf];
    let mut corner_id: Vec<usize> = Vec::with_capacity(nf);
    for f in &dom.faces {
        pts.push(f.a);
        corner_id.push(pts.len() - 1);
    }
    for k in 0..nf {
        let fp = &face_points[k];
        let mut ids = vec![corner_id[k]];
        for &x in &fp[1..fp.len() - 1] {
            pts.push(x);
            ids.push(pts.len() - 1);
        }
        ids.push(corner_id[(k + 1) % nf]);
        face_ids[k] = ids;
    }
    // Nodes to points: on a face, the nearest boundary point (within match_tol).
    let mut node_point = vec![usize::MAX; nodes.pos.len()];
    for (n, x) in nodes.pos.iter().enumerate() {
        if let Some((k, _)) = nodes.face[n] {
            let best = face_ids[k]
                .iter()
                .copied()
                .min_by(|&a, &b| (pts[a] - *x).length().total_cmp(&(pts[b] - *x).length()))
                .unwrap();
            if (pts[best] - *x).length() > match_tol {
                return Err(SymmetricMeshError::Domain(format!(
                    "a crease point on face {k} has no matched boundary point within {match_tol:e} m"
                )));
            }
            node_point[n] = best;
        }
    }
    let keep = kept_nodes(&nodes, &pieces);
    for n in 0..nodes.pos.len() {
        if node_point[n] == usize::MAX && keep[n] {
            pts.push(nodes.pos[n]);
            node_point[n] = pts.len() - 1;
        }
    }
    let mut crease_edges: Vec<(usize, usize)> = Vec::new();
    for chain in chains(&nodes, &pieces) {
        // Resample the chain by arc length: about h apart, or spaced by the graded field.
        let len: f64 = chain
            .windows(2)
            .map(|w| (nodes.pos[w[1]] - nodes.pos[w[0]]).length())
            .sum();
        let targets: Vec<f64> = if field.is_graded() {
            let at_arc = |s: f64| {
                let mut walked = 0.0;
                for w in chain.windows(2) {
                    let (x0, x1) = (nodes.pos[w[0]], nodes.pos[w[1]]);
                    let l = (x1 - x0).length();
                    if walked + l >= s {
                        return x0
                            + ((s - walked) / l.max(f64::MIN_POSITIVE)).clamp(0.0, 1.0)
                                * (x1 - x0);
                    }
                    walked += l;
                }
                nodes.pos[chain[chain.len() - 1]]
            };
            let ts =
                SizeField::subdivide(len, |t| field.at(at_arc(t * len)), field.smallest() / 4.0);
            ts[1..].iter().map(|t| t * len).collect()
        } else {
            let n = ((len / h).round() as usize).max(1);
            (1..=n).map(|k| len * k as f64 / n as f64).collect()
        };
        let n = targets.len();
        let (first, last) = (node_point[chain[0]], node_point[chain[chain.len() - 1]]);
        let mut prev = first;
        let (mut seg, mut walked) = (0usize, 0.0f64);
        for k in 1..=n {
            let next = if k == n {
                last
            } else {
                let target = targets[k - 1];
                loop {
                    let l = (nodes.pos[chain[seg + 1]] - nodes.pos[chain[seg]]).length();
                    if walked + l >= target || seg + 2 >= chain.len() {
                        break;
                    }
                    walked += l;
                    seg += 1;
                }
                let (x0, x1) = (nodes.pos[chain[seg]], nodes.pos[chain[seg + 1]]);
                let l = (x1 - x0).length().max(f64::MIN_POSITIVE);
                let t = ((target - walked) / l).clamp(0.0, 1.0);
                pts.push(x0 + t * (x1 - x0));
                pts.len() - 1
            };
            if next != prev {
                crease_edges.push((prev, next));
            }
            prev = next;
        }
    }
    // Boundary creases: boundary edges whose midpoint lies on a crease along the face.
    let mut boundary_edges: Vec<(usize, usize)> = Vec::new();
    for (k, ids) in face_ids.iter().enumerate() {
        let f = &dom.faces[k];
        let len2 = (f.b - f.a).length_squared();
        for w in ids.windows(2) {
            boundary_edges.push((w[0], w[1]));
            let mid = 0.5 * (pts[w[0]] + pts[w[1]]);
            let s = (mid - f.a).dot(f.b - f.a) / len2;
            let on = boundary_creases
                .iter()
                .any(|&(kk, s0, s1)| kk == k && s > s0.min(s1) && s < s0.max(s1));
            // The partner face's creases map here too.
            let on_partner = boundary_creases.iter().any(|&(kk, s0, s1)| {
                kk == f.partner && {
                    let (_, a) = map_param(kk, s0);
                    let (_, b) = map_param(kk, s1);
                    s > a.min(b) && s < a.max(b)
                }
            });
            if on || on_partner {
                crease_edges.push((w[0], w[1]));
            }
        }
    }

    // spade; on a graded mesh, rounds of centroids where F's triangles are larger than the
    // field.
    let verts = dom.vertices();
    let mut extra: Vec<DVec2> = Vec::new();
    let mut rounds = 0;
    let (fpos, ftris) = loop {
        let (fpos, ftris) = triangulate_domain(
            pattern,
            dom,
            &pts,
            &extra,
            &boundary_edges,
            &crease_edges,
            max_vertices,
        )?;
        let oversized = if field.is_graded() && rounds < MAX_SIZE_ROUNDS {
            oversized_centroids(dom, &fpos, &ftris, &field)
        } else {
            Vec::new()
        };
        if oversized.is_empty() {
            break (fpos, ftris);
        }
        extra.extend(oversized);
        rounds += 1;
    };
    // Crease edges of F's mesh, as position pairs.
    let fcrease: Vec<(DVec2, DVec2)> = crease_edges
        .iter()
        .map(|&(i, j)| (pts[i], pts[j]))
        .collect();
    let domain_vertices = fpos.len();

    // 5. Replicate.
    let mut torus = TorusPoints::new(&lat, 1e-9 * scale);
    let mut rest: Vec<DVec2> = Vec::new();
    let mut triangles: Vec<[Corner; 3]> = Vec::with_capacity(ftris.len() * group.order());
    let corner_of = |y: DVec2, rest: &mut Vec<DVec2>, torus: &mut TorusPoints| -> Corner {
        let v = torus.find_or_add(y, rest);
        let d = lat.to_lattice(y - rest[v as usize]);
        Corner::new(v, [d.x.round() as i32, d.y.round() as i32])
    };
    for g in &group.elements {
        for t in &ftris {
            let mut c = t.map(|i| corner_of(g.apply(fpos[i]), &mut rest, &mut torus));
            if g.reverses() {
                c.swap(1, 2);
            }
            // The same triangle shifted by a lattice vector, so that its smallest offset per
            // axis is 0 as on the Delaunay mesher's meshes: tilings (the finite sheet, tiled
            // OBJs) place a triangle in the tile of its corners' offsets, and an image with
            // all corners at offset (-1, 0) fell off the sheet's first column of tiles.
            let lowest = [0, 1].map(|a| c.iter().map(|k| k.offset[a]).min().unwrap_or(0));
            let c = c
                .map(|k| Corner::new(k.vertex, [k.offset[0] - lowest[0], k.offset[1] - lowest[1]]));
            triangles.push(c);
        }
    }
    if rest.len() > max_vertices {
        return Err(MeshingError::VertexBudget {
            how: "at least",
            vertices: rest.len(),
            limit: max_vertices,
            edge_length: h,
        }
        .into());
    }
    let mut mesh = PeriodicMesh::new(lat, rest, triangles, &[]).map_err(MeshingError::from)?;
    // Crease tags: the crease each image edge's midpoint lies on.
    let index = CreaseLookup::new(pattern, &sampled, 0.1 * h);
    let map: HashMap<EdgeKey, usize> = mesh
        .edges
        .iter()
        .enumerate()
        .map(|(i, e)| (EdgeKey::new(e.ends[0], e.ends[1]), i))
        .collect();
    for g in &group.elements {
        for &(x, y) in &fcrease {
            let (gx, gy) = (g.apply(x), g.apply(y));
            let lookup = |y: DVec2| -> Result<Corner, SymmetricMeshError> {
                let v = torus.find(y, &mesh.rest_positions).ok_or_else(|| {
                    SymmetricMeshError::NotInvariant(format!(
                        "the image ({:.6}, {:.6}) m of a crease point is no mesh vertex",
                        y.x, y.y
                    ))
                })?;
                let d = lat.to_lattice(y - mesh.rest_positions[v as usize]);
                Ok(Corner::new(v, [d.x.round() as i32, d.y.round() as i32]))
            };
            let (p, q) = (lookup(gx)?, lookup(gy)?);
            let Some(&e) = map.get(&EdgeKey::new(p, q)) else {
                return Err(MeshingError::from(MeshError::CreaseEdgeMissing {
                    vertices: [p.vertex, q.vertex],
                })
                .into());
            };
            let Some(ci) = index.crease_at(0.5 * (gx + gy)) else {
                return Err(SymmetricMeshError::NotInvariant(format!(
                    "the image ({:.6}, {:.6}) m of a crease edge lies on no crease",
                    0.5 * (gx.x + gy.x),
                    0.5 * (gx.y + gy.y)
                )));
            };
            mesh.edges[e].crease = Some(CreaseTag {
                crease: ci,
                assignment: pattern.creases[ci as usize].assignment,
            });
        }
    }
    mesh.crease_stiffness = pattern.creases.iter().map(|c| c.stiffness).collect();
    vertex_maps(&mesh, group).map_err(SymmetricMeshError::NotInvariant)?;
    mesh.symmetry = Some(group.clone());
    let q = MeshQuality::of(&mesh);
    Ok((
        mesh,
        q,
        SymmetricMeshInfo {
            order: group.order(),
            domain: verts,
            domain_vertices,
        },
    ))
}

/// Triangulates F with spade: the points `pts` and `extra`, the boundary and crease
/// constraints, refined to the far size `h` and the minimum angle with the constraints kept.
/// Returns F's vertices and its counter-clockwise triangles (those with their centroid in F).
#[allow(clippy::type_complexity)]
fn triangulate_domain(
    pattern: &Pattern,
    dom: &Domain,
    pts: &[DVec2],
    extra: &[DVec2],
    boundary_edges: &[(usize, usize)],
    crease_edges: &[(usize, usize)],
    max_vertices: usize,
) -> Result<(Vec<DVec2>, Vec<[usize; 3]>), SymmetricMeshError> {
    let h = pattern.mesh.target_edge_length;
    let all: Vec<DVec2> = pts.iter().chain(extra).copied().collect();
    let pts = &all;
    let verts = dom.vertices();
    let (blo, bhi) = verts.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(l, hh), v| (l.min(*v), hh.max(*v)),
    );
    let margin = (2.0 * h).max(0.05 * (bhi - blo).max_element());
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let tri_err = |e: spade::InsertionError| {
        SymmetricMeshError::Meshing(MeshingError::Triangulation(format!("{e:?}")))
    };
    for c in [
        DVec2::new(blo.x - margin, blo.y - margin),
        DVec2::new(bhi.x + margin, blo.y - margin),
        DVec2::new(bhi.x + margin, bhi.y + margin),
        DVec2::new(blo.x - margin, bhi.y + margin),
    ] {
        cdt.insert(Point2::new(c.x, c.y)).map_err(tri_err)?;
    }
    let mut handles = Vec::with_capacity(pts.len());
    let mut seen: HashMap<usize, usize> = HashMap::default();
    for (i, p) in pts.iter().enumerate() {
        let hd = cdt.insert(Point2::new(p.x, p.y)).map_err(tri_err)?;
        if let Some(&j) = seen.get(&hd.index()) {
            return Err(SymmetricMeshError::Domain(format!(
                "mesh points {j} and {i} coincide at ({}, {}) m",
                p.x, p.y
            )));
        }
        seen.insert(hd.index(), i);
        handles.push(hd);
    }
    for &(i, j) in boundary_edges.iter().chain(crease_edges) {
        let (a, b) = (handles[i], handles[j]);
        if cdt.exists_constraint(a, b) {
            continue;
        }
        if !cdt.can_add_constraint(a, b) {
            return Err(SymmetricMeshError::Domain(format!(
                "constraint ({}, {}) - ({}, {}) m crosses another",
                pts[i].x, pts[i].y, pts[j].x, pts[j].y
            )));
        }
        cdt.add_constraint(a, b);
    }
    let box_area = (bhi - blo + 2.0 * margin).element_product();
    let tri_area = 3f64.sqrt() / 4.0 * h * h;
    let limit = ((8.0 * box_area / tri_area) as usize + 10 * (pts.len() + extra.len()) + 1000)
        .min(max_vertices.saturating_mul(4));
    let result = super::cdt::refine_guarded(&mut cdt, pattern.mesh.min_angle_deg, tri_area, limit)?;
    if !result.refinement_complete {
        return Err(MeshingError::RefinementIncomplete { limit }.into());
    }
    // Triangles of F.
    let mut fverts: HashMap<usize, usize> = HashMap::default();
    let mut fpos: Vec<DVec2> = Vec::new();
    let mut ftris: Vec<[usize; 3]> = Vec::new();
    for face in cdt.inner_faces() {
        let vs = face.vertices();
        let xs = vs.map(|v| DVec2::new(v.position().x, v.position().y));
        let centroid = (xs[0] + xs[1] + xs[2]) / 3.0;
        if !dom.contains(centroid, 0.0) {
            continue;
        }
        let mut t = [0usize; 3];
        for k in 0..3 {
            let idx = vs[k].fix().index();
            t[k] = *fverts.entry(idx).or_insert_with(|| {
                fpos.push(xs[k]);
                fpos.len() - 1
            });
        }
        if (xs[1] - xs[0]).perp_dot(xs[2] - xs[0]) < 0.0 {
            t.swap(1, 2);
        }
        ftris.push(t);
    }
    Ok((fpos, ftris))
}

/// At most this many rounds of centroid insertion on a graded mesh (as the Delaunay mesher).
const MAX_SIZE_ROUNDS: usize = 24;

/// Centroids of F's triangles whose size (the edge of the equilateral triangle of the same
/// area) exceeds the field at the centroid, leaving out those closer than half the local size
/// to a face of F or to a crease (the constraint spacing sizes those; a point so close would
/// encroach a constraint edge that refinement may not split).
fn oversized_centroids(
    dom: &Domain,
    fpos: &[DVec2],
    ftris: &[[usize; 3]],
    field: &SizeField,
) -> Vec<DVec2> {
    ftris
        .iter()
        .filter_map(|t| {
            let p = t.map(|i| fpos[i]);
            let area = 0.5 * (p[1] - p[0]).perp_dot(p[2] - p[0]);
            let c = (p[0] + p[1] + p[2]) / 3.0;
            let s = field.at(c);
            if sizing::equilateral_size(area) <= s {
                return None;
            }
            let to_face = dom
                .faces
                .iter()
                .map(|f| geometry::point_segment_distance(c, f.a, f.b).0)
                .fold(f64::INFINITY, f64::min);
            let clear = 0.5 * s;
            (to_face > clear && field.crease_distance(c) > clear).then_some(c)
        })
        .collect()
}

/// The mesh size field of `pattern` (uniform `h` unless `crease_refinement > 1`): the
/// Delaunay mesher's field, built from the creases sampled at `hc` and clipped into the cell,
/// and from the crease vertices (see the module docs).
fn size_field(pattern: &Pattern, hc: f64) -> SizeField {
    let lat = pattern.lattice;
    let m = &pattern.mesh;
    let h = m.target_edge_length;
    if !m.is_graded() {
        return SizeField::uniform(lat, h);
    }
    let tol = crate::pattern::REL_TOL * pattern.cell_scale();
    let mut segments: Vec<[DVec2; 2]> = Vec::new();
    let mut samples: Vec<Vec<DVec2>> = Vec::new();
    for c in &pattern.creases {
        let (pts, _) = geometry::sample_curve_within(&c.curve, hc, BEZIER_MAX_DEVIATION * hc);
        for w in pts.windows(2) {
            let (u0, u1) = (lat.to_lattice(w[0]), lat.to_lattice(w[1]));
            let (lo, hi) = (u0.min(u1), u0.max(u1));
            for i in (lo.x.floor() as i32 - 1)..=(hi.x.ceil() as i32) {
                for j in (lo.y.floor() as i32 - 1)..=(hi.y.ceil() as i32) {
                    let shift = DVec2::new(i as f64, j as f64);
                    if let Some((t0, t1)) = clip_unit(u0 - shift, u1 - shift) {
                        let a = lat.from_lattice(u0 - shift + t0 * (u1 - u0));
                        let b = lat.from_lattice(u0 - shift + t1 * (u1 - u0));
                        if (b - a).length() > tol {
                            segments.push([a, b]);
                        }
                    }
                }
            }
        }
        samples.push(pts);
    }
    // Crease ends on the torus, counted; an end on another crease's interior counts two more.
    let reduce = |x: DVec2| lat.from_lattice(geometry::reduce_uv(lat.to_lattice(x)));
    let torus_dist = |x: DVec2, y: DVec2| {
        let d = lat.to_lattice(x - y);
        lat.from_lattice(d - d.round()).length()
    };
    // The image of `x` nearest to `y`, and the 3 x 3 lattice images around it.
    let near_images = |x: DVec2, y: DVec2| {
        let x = x - lat.from_lattice(lat.to_lattice(x - y).round());
        (-1..=1).flat_map(move |i| (-1..=1).map(move |j| x + lat.offset([i, j])))
    };
    let on_interior = |x: DVec2, ci: usize| {
        samples.iter().enumerate().any(|(cj, q)| {
            cj != ci
                && torus_dist(x, q[0]) > tol
                && torus_dist(x, q[q.len() - 1]) > tol
                && q.windows(2).any(|w| {
                    near_images(x, w[0])
                        .any(|z| geometry::point_segment_distance(z, w[0], w[1]).0 <= tol)
                })
        })
    };
    let mut ends: Vec<(DVec2, usize)> = Vec::new();
    for (ci, pts) in samples.iter().enumerate() {
        for x in [pts[0], pts[pts.len() - 1]] {
            let add = if on_interior(x, ci) { 3 } else { 1 };
            let x = reduce(x);
            match ends.iter_mut().find(|(y, _)| torus_dist(*y, x) <= tol) {
                Some(e) => e.1 += add,
                None => ends.push((x, add)),
            }
        }
    }
    let vertices = ends
        .into_iter()
        .filter(|&(_, n)| n == 1 || n >= 3)
        .map(|(x, _)| x)
        .collect();
    SizeField::graded(lat, h, m.crease_refinement, m.grading, segments)
        .with_vertices(vertices, m.vertex_refinement)
}

/// The parameter range `[t0, t1]` of `u0 -> u1` (lattice coordinates) inside the unit square,
/// if longer than a point.
fn clip_unit(u0: DVec2, u1: DVec2) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let d = u1 - u0;
    for (p, q) in [(u0.x, d.x), (u0.y, d.y)] {
        if q == 0.0 {
            if !(0.0..=1.0).contains(&p) {
                return None;
            }
            continue;
        }
        let (a, b) = ((0.0 - p) / q, (1.0 - p) / q);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t1 > t0).then_some((t0, t1))
}

/// Sorted, merged parameters in \[0, 1\] along a face of length `len`, subdivided between the
/// features (features closer than `tol` merged to their mean) at the size `size(t)` of the
/// field at parameter `t` (uniformly at the field's `h` on a uniform field).
fn side_params(
    mut feats: Vec<f64>,
    len: f64,
    tol: f64,
    field: &SizeField,
    size: impl Fn(f64) -> f64,
) -> Vec<f64> {
    feats.retain(|&t| t > tol / len && t < 1.0 - tol / len);
    feats.sort_by(f64::total_cmp);
    let mut merged: Vec<f64> = vec![0.0];
    let mut group: Vec<f64> = Vec::new();
    for t in feats {
        if let Some(&last) = group.last()
            && (t - last) * len > tol
        {
            merged.push(group.iter().sum::<f64>() / group.len() as f64);
            group.clear();
        }
        group.push(t);
    }
    if !group.is_empty() {
        merged.push(group.iter().sum::<f64>() / group.len() as f64);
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
            out.extend(ts[1..ts.len() - 1].iter().map(|t| w[0] + (w[1] - w[0]) * t));
        } else {
            let n = ((piece / field.far()).ceil() as usize).max(1);
            for k in 1..n {
                out.push(w[0] + (w[1] - w[0]) * k as f64 / n as f64);
            }
        }
        out.push(w[1]);
    }
    out
}

/// Nodes that stay mesh points: every node of a piece except the smooth interior samples of
/// a curve with exactly two pieces of the same crease.
fn kept_nodes(nodes: &Nodes, pieces: &[Piece]) -> Vec<bool> {
    let mut inc: Vec<Vec<usize>> = vec![Vec::new(); nodes.pos.len()];
    for (k, p) in pieces.iter().enumerate() {
        inc[p.a].push(k);
        inc[p.b].push(k);
    }
    (0..nodes.pos.len())
        .map(|n| {
            let i = &inc[n];
            let movable = nodes.smooth[n]
                && nodes.face[n].is_none()
                && i.len() == 2
                && pieces[i[0]].crease == pieces[i[1]].crease;
            !i.is_empty() && !movable
        })
        .collect()
}

/// The crease pieces joined into chains between kept nodes (see [`kept_nodes`]); each chain
/// lists its nodes in order. Closed loops of movable nodes keep their first node.
fn chains(nodes: &Nodes, pieces: &[Piece]) -> Vec<Vec<usize>> {
    let keep = kept_nodes(nodes, pieces);
    let mut inc: Vec<Vec<usize>> = vec![Vec::new(); nodes.pos.len()];
    for (k, p) in pieces.iter().enumerate() {
        inc[p.a].push(k);
        inc[p.b].push(k);
    }
    let mut used = vec![false; pieces.len()];
    let mut out = Vec::new();
    let walk = |start: usize, first: usize, used: &mut Vec<bool>| -> Vec<usize> {
        let mut chain = vec![start];
        let (mut at, mut piece) = (start, first);
        loop {
            used[piece] = true;
            let p = pieces[piece];
            let next = if p.a == at { p.b } else { p.a };
            chain.push(next);
            if keep[next] || next == start {
                break;
            }
            let Some(&k) = inc[next].iter().find(|&&k| !used[k]) else {
                break;
            };
            at = next;
            piece = k;
        }
        chain
    };
    for n in 0..nodes.pos.len() {
        if !keep[n] {
            continue;
        }
        for &k in &inc[n] {
            if !used[k] {
                out.push(walk(n, k, &mut used));
            }
        }
    }
    out
}

/// Splits pieces at crossings and T-junctions (new nodes at the crossings).
fn split_pieces(nodes: &mut Nodes, dom: &Domain, pieces: Vec<Piece>) -> Vec<Piece> {
    let m = pieces.len();
    let mut splits: Vec<Vec<(f64, usize)>> = vec![Vec::new(); m];
    let ends: Vec<[DVec2; 2]> = pieces
        .iter()
        .map(|p| [nodes.pos[p.a], nodes.pos[p.b]])
        .collect();
    let tol = nodes.tol;
    for i in 0..m {
        for j in i + 1..m {
            let (pi, pj) = (pieces[i], pieces[j]);
            let [p0, p1] = ends[i];
            let [q0, q1] = ends[j];
            if p0.max(p1).x + tol < q0.min(q1).x
                || q0.max(q1).x + tol < p0.min(p1).x
                || p0.max(p1).y + tol < q0.min(q1).y
                || q0.max(q1).y + tol < p0.min(p1).y
            {
                continue;
            }
            if [pi.a, pi.b].iter().any(|n| *n == pj.a || *n == pj.b) {
                continue;
            }
            let mut touched = false;
            for (node, x, other) in [(pi.a, p0, j), (pi.b, p1, j), (pj.a, q0, i), (pj.b, q1, i)] {
                let [r0, r1] = ends[other];
                let (d, t) = geometry::point_segment_distance(x, r0, r1);
                if d <= tol {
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
                let n = nodes.add(p0 + t * (p1 - p0), dom);
                splits[i].push((t, n));
                splits[j].push((s, n));
            }
        }
    }
    let mut out = Vec::with_capacity(m);
    for (k, p) in pieces.iter().enumerate() {
        let sp = &mut splits[k];
        sp.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut chain = vec![p.a];
        chain.extend(sp.iter().map(|&(_, n)| n));
        chain.push(p.b);
        chain.dedup();
        for w in chain.windows(2) {
            if w[0] != w[1] {
                out.push(Piece {
                    a: w[0],
                    b: w[1],
                    crease: p.crease,
                });
            }
        }
    }
    out
}

/// Points on the torus (reduced into the cell), merged within `tol`, for the replication and
/// for [`vertex_maps`].
struct TorusPoints {
    lattice: Lattice,
    tol: f64,
    /// The tolerance in lattice coordinates, per axis: |du| <= tol |b| / |a x b|,
    /// |dv| <= tol |a| / |a x b|.
    tol_uv: DVec2,
    cells: usize,
    grid: HashMap<(usize, usize), Vec<u32>>,
}

impl TorusPoints {
    fn new(lattice: &Lattice, tol: f64) -> Self {
        Self {
            lattice: *lattice,
            tol,
            // Fine buckets (a sparse map): the tolerance is ~1e-9 of the cell, so a bucket of
            // 1/4096 of it still holds every match in its 3 x 3 neighbourhood, and a graded
            // mesh's clusters at the creases stay a few points per bucket (64 buckets put
            // hundreds in each near a crease: 67 % of a 16k-vertex symmetric mesh's time).
            cells: 4096,
            tol_uv: {
                let area = lattice.signed_area().abs();
                DVec2::new(tol * lattice.b.length(), tol * lattice.a.length()) / area
            },
            grid: HashMap::default(),
        }
    }

    fn key(&self, uv: DVec2) -> (usize, usize) {
        let n = self.cells as f64;
        let k = |x: f64| ((x * n).floor() as i64).rem_euclid(self.cells as i64) as usize;
        (k(uv.x), k(uv.y))
    }

    /// The point within the tolerance of `y` modulo the lattice. Only the buckets the
    /// tolerance reaches are searched (the point's own, and a neighbour when `y` lies within
    /// the tolerance of that side: about one lookup in 10^5 at 4096 buckets per axis), and
    /// a point is within the tolerance when its nearest image by rounding the lattice
    /// coordinates is: the tolerance is far below half the shortest lattice vector, so no
    /// other image can be that close.
    fn find(&self, y: DVec2, rest: &[DVec2]) -> Option<u32> {
        let uv = geometry::reduce_uv(self.lattice.to_lattice(y));
        let (i, j) = self.key(uv);
        let n = self.cells;
        let nf = n as f64;
        // The bucket offsets to search along one axis: 0, and n - 1 (the previous bucket, on
        // the torus) or 1 when x lies within t of that side of its bucket.
        let reach = |x: f64, t: f64| {
            let f = x * nf - (x * nf).floor();
            let mut r = [0; 3];
            let mut len = 1;
            if f < t * nf {
                r[len] = n - 1;
                len += 1;
            }
            if f > 1.0 - t * nf {
                r[len] = 1;
                len += 1;
            }
            (r, len)
        };
        let near = |x: DVec2| {
            let d = self.lattice.to_lattice(y - x);
            let r = DVec2::new(d.x - d.x.round(), d.y - d.y.round());
            self.lattice.from_lattice(r).length() <= self.tol
        };
        let ((ri, ni), (rj, nj)) = (reach(uv.x, self.tol_uv.x), reach(uv.y, self.tol_uv.y));
        for &di in &ri[..ni] {
            for &dj in &rj[..nj] {
                if let Some(list) = self.grid.get(&((i + di) % n, (j + dj) % n)) {
                    for &v in list {
                        if near(rest[v as usize]) {
                            return Some(v);
                        }
                    }
                }
            }
        }
        None
    }

    fn insert(&mut self, v: u32, x: DVec2) {
        let uv = geometry::reduce_uv(self.lattice.to_lattice(x));
        let k = self.key(uv);
        self.grid.entry(k).or_default().push(v);
    }

    fn find_or_add(&mut self, y: DVec2, rest: &mut Vec<DVec2>) -> u32 {
        if let Some(v) = self.find(y, rest) {
            return v;
        }
        let x = self
            .lattice
            .from_lattice(geometry::reduce_uv(self.lattice.to_lattice(y)));
        rest.push(x);
        let v = (rest.len() - 1) as u32;
        self.insert(v, x);
        v
    }
}

/// The crease under a point: the sampled crease pieces (pattern coordinates, translated near
/// the domain) in a grid.
struct CreaseLookup<'a> {
    lattice: Lattice,
    pieces: &'a [(DVec2, DVec2, u32)],
    grid: SegmentGrid,
    tol: f64,
}

impl<'a> CreaseLookup<'a> {
    fn new(pattern: &Pattern, pieces: &'a [(DVec2, DVec2, u32)], tol: f64) -> Self {
        let segs: Vec<(DVec2, DVec2)> = pieces.iter().map(|&(a, b, _)| (a, b)).collect();
        let grid = SegmentGrid::new(&segs, &vec![tol; segs.len()]);
        Self {
            lattice: pattern.lattice,
            pieces,
            grid,
            tol,
        }
    }

    /// The crease nearest to `x` modulo the lattice, if within the tolerance.
    fn crease_at(&self, x: DVec2) -> Option<u32> {
        let mut best: Option<(f64, u32)> = None;
        for i in -3..=3 {
            for j in -3..=3 {
                let y = x + self.lattice.offset([i, j]);
                self.grid.near(y, |k| {
                    let (a, b, c) = self.pieces[k];
                    let d = geometry::point_segment_distance(y, a, b).0;
                    if d <= self.tol && best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, c));
                    }
                    true
                });
            }
        }
        best.map(|b| b.1)
    }
}

/// Restores the symmetry of a mesh read back from a file (files do not record it): the
/// group detected on `pattern` (the pattern the mesh was made from), kept only when the mesh
/// is invariant under it ([`vertex_maps`]). Returns whether the mesh is now marked symmetric.
pub fn restore_symmetry(mesh: &mut PeriodicMesh, pattern: &Pattern) -> bool {
    use crate::pattern::symmetry::{DETECT_REL_TOL, detect};
    let group = detect(pattern, DETECT_REL_TOL).group;
    let invariant = group.order() > 1 && vertex_maps(mesh, &group).is_ok();
    mesh.symmetry = invariant.then_some(group);
    invariant
}

/// For every element of `group`, the vertex permutation it induces on `mesh`
/// (`maps[e][v]` = the vertex at the image of vertex `v`), after checking that it maps every
/// triangle onto a triangle (corners and lattice offsets) and every crease edge onto a crease
/// edge of the same assignment. Positions must agree within 1e-9 of the cell size.
pub fn vertex_maps(mesh: &PeriodicMesh, group: &SymmetryGroup) -> Result<Vec<Vec<u32>>, String> {
    let lat = mesh.lattice;
    let scale = lat.a.length().max(lat.b.length());
    let mut torus = TorusPoints::new(&lat, 1e-9 * scale);
    for (v, x) in mesh.rest_positions.iter().enumerate() {
        torus.insert(v as u32, *x);
    }
    let key = |c: [Corner; 3]| -> [(u32, [i32; 2]); 3] {
        let mut best: Option<[(u32, [i32; 2]); 3]> = None;
        for anchor in 0..3 {
            let o = c[anchor].offset;
            let mut k = c.map(|x| (x.vertex, [x.offset[0] - o[0], x.offset[1] - o[1]]));
            k.sort();
            if best.is_none_or(|b| k < b) {
                best = Some(k);
            }
        }
        best.unwrap()
    };
    let tris: HashSet<[(u32, [i32; 2]); 3]> = mesh.triangles.iter().map(|t| key(*t)).collect();
    let edges: HashMap<EdgeKey, usize> = mesh
        .edges
        .iter()
        .enumerate()
        .map(|(i, e)| (EdgeKey::new(e.ends[0], e.ends[1]), i))
        .collect();
    let mut maps = Vec::with_capacity(group.order());
    for (ei, g) in group.elements.iter().enumerate() {
        let mut perm = vec![0u32; mesh.vertex_count()];
        for (v, x) in mesh.rest_positions.iter().enumerate() {
            let y = g.apply(*x);
            perm[v] = torus.find(y, &mesh.rest_positions).ok_or_else(|| {
                format!(
                    "element {ei}: vertex {v} at ({:.6}, {:.6}) m maps to ({:.6}, {:.6}) m, which is no vertex",
                    x.x, x.y, y.x, y.y
                )
            })?;
        }
        let image = |c: Corner| -> Corner {
            let y = g.apply(mesh.rest_corner(c));
            let w = perm[c.vertex as usize];
            let d = lat.to_lattice(y - mesh.rest_positions[w as usize]);
            Corner::new(w, [d.x.round() as i32, d.y.round() as i32])
        };
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if !tris.contains(&key(tri.map(image))) {
                return Err(format!("element {ei}: triangle {t} maps onto no triangle"));
            }
        }
        for (i, e) in mesh.edges.iter().enumerate() {
            let Some(tag) = e.crease else { continue };
            let img = EdgeKey::new(image(e.ends[0]), image(e.ends[1]));
            let ok = edges
                .get(&img)
                .and_then(|&j| mesh.edges[j].crease)
                .is_some_and(|t| t.assignment == tag.assignment);
            if !ok {
                return Err(format!(
                    "element {ei}: crease edge {i} maps onto no crease edge of its assignment"
                ));
            }
        }
        maps.push(perm);
    }
    Ok(maps)
}

#[cfg(test)]
mod tests;
