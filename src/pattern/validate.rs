//! Validation of a [`Pattern`]: finite numbers, a right-handed lattice, material and mesh
//! settings in range, non-degenerate creases that do not cross themselves, and crease ends
//! that meet another crease (directly or across the periodic boundary).

use glam::DVec2;

use super::geometry::{self, WrappedPiece};
use super::{CreaseCurve, CreaseEnd, CreaseRef, Pattern, PatternError};

/// Relative tolerance (of the cell size) for "the same point" and "on a crease".
pub const REL_TOL: f64 = 1e-9;

/// Bezier curves are checked on a polyline of at least this many pieces.
const BEZIER_CHECK_PIECES: usize = 128;

/// Most creases in one pattern.
pub const MAX_CREASES: usize = 10_000;
/// Most points of one polyline crease.
pub const MAX_POLYLINE_POINTS: usize = 100_000;
/// Most curve points (segment ends, control points, polyline points) of all creases.
pub const MAX_TOTAL_POINTS: usize = 200_000;
/// Range of the cell size (the longer lattice vector) \[m\]: micro-origami to architecture.
pub const CELL_SIZE_RANGE: (f64, f64) = (1e-6, 1e3);
/// Most the longer lattice vector may exceed the cell's narrowest width.
pub const MAX_CELL_ASPECT: f64 = 1e3;
/// Crease points lie within this many cells of the unit cell (lattice coordinates in
/// `[-MAX_CELLS_AWAY, 1 + MAX_CELLS_AWAY]`).
pub const MAX_CELLS_AWAY: f64 = 100.0;
/// Most straight pieces the creases make once wrapped into the cell.
pub const MAX_WRAPPED_PIECES: usize = 500_000;
/// Range of the thickness relative to the cell size, h / L.
pub const THICKNESS_TO_CELL_RANGE: (f64, f64) = (1e-6, 0.25);
/// Smallest target edge length relative to the cell size (the vertex budget of the mesher
/// usually refuses long before).
pub const MIN_EDGE_TO_CELL: f64 = 1e-5;
/// A crease off the cell boundary must keep at least this fraction of the target edge length
/// from it (closer, the mesh gets sliver triangles it cannot refine away).
pub const MIN_BOUNDARY_GAP_TO_EDGE: f64 = 1e-3;

/// Distance between two segments and a point where it is attained.
fn segment_distance(p0: DVec2, p1: DVec2, q0: DVec2, q1: DVec2) -> (f64, DVec2) {
    if let Some((t, s)) = geometry::line_intersection(p0, p1, q0, q1)
        && (0.0..=1.0).contains(&t)
        && (0.0..=1.0).contains(&s)
    {
        return (0.0, p0 + t * (p1 - p0));
    }
    let cands = [
        (geometry::point_segment_distance(p0, q0, q1).0, p0),
        (geometry::point_segment_distance(p1, q0, q1).0, p1),
        (geometry::point_segment_distance(q0, p0, p1).0, q0),
        (geometry::point_segment_distance(q1, p0, p1).0, q1),
    ];
    cands
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
}

/// A point of the common part of two segments that run along the same line over more than
/// `tol`, or `None`.
pub(crate) fn collinear_overlap(
    p0: DVec2,
    p1: DVec2,
    q0: DVec2,
    q1: DVec2,
    tol: f64,
) -> Option<DVec2> {
    let d = p1 - p0;
    let len = d.length();
    if len == 0.0 {
        return None;
    }
    let dir = d / len;
    let off = |x: DVec2| dir.perp_dot(x - p0).abs();
    if off(q0) > tol || off(q1) > tol {
        return None;
    }
    let (s0, s1) = ((q0 - p0).dot(dir), (q1 - p0).dot(dir));
    let lo = s0.min(s1).max(0.0);
    let hi = s0.max(s1).min(len);
    (hi - lo > tol).then(|| p0 + 0.5 * (lo + hi) * dir)
}

/// The points that define a curve: segment ends, Bezier control points, polyline points.
fn curve_points(c: &CreaseCurve) -> std::borrow::Cow<'_, [DVec2]> {
    match c {
        CreaseCurve::Segment { from, to } => vec![*from, *to].into(),
        CreaseCurve::CubicBezier { points } => points[..].into(),
        CreaseCurve::Polyline { points } => points[..].into(),
    }
}

impl Pattern {
    /// A length scale of the cell \[m\] (the longer lattice vector).
    pub fn cell_scale(&self) -> f64 {
        self.lattice.a.length().max(self.lattice.b.length())
    }

    /// The coarsest admissible target edge length \[m\]: a third of the cell's narrowest
    /// width (its area over its longer side).
    pub fn coarsest_edge_length(&self) -> f64 {
        self.lattice.signed_area().abs() / self.cell_scale() / 3.0
    }

    /// Checks the pattern; `file` names it in the error.
    ///
    /// A valid pattern has finite numbers; a x b > 0; material and mesh settings in range;
    /// creases with distinct consecutive points (segments of non-zero length, Beziers with
    /// distinct consecutive control points, polylines of two or more points); no crease crossing
    /// or touching itself; and every crease end, once wrapped into the cell, lying on a crease
    /// (another crease, another end, or another part of itself), which for an end on the cell
    /// boundary means that a crease continues at the lattice-translated point.
    pub fn validate(&self, file: &str) -> Result<(), PatternError> {
        let file_s = || file.to_owned();
        let range = |field: &str, message: String| PatternError::OutOfRange {
            file: file_s(),
            field: field.to_owned(),
            message,
        };
        self.check_sizes(file)?;
        self.check_finite(file)?;
        let area = self.lattice.signed_area();
        if area <= 0.0 {
            let hint = if area < 0.0 {
                "; the lattice is left-handed: swap a and b".to_owned()
            } else {
                "; a and b are parallel or zero".to_owned()
            };
            return Err(PatternError::LatticeArea {
                file: file_s(),
                area,
                hint,
            });
        }
        let scale = self.cell_scale();
        let (lo, hi) = CELL_SIZE_RANGE;
        if !(lo..=hi).contains(&scale) {
            return Err(range(
                "lattice",
                format!(
                    "the longer lattice vector is {scale:e} m; it must lie in [{lo:e}, {hi:e}] m"
                ),
            ));
        }
        // Narrowest width of the cell: its height over the longer side.
        let min_side = area / scale;
        if scale > MAX_CELL_ASPECT * min_side {
            return Err(range(
                "lattice",
                format!(
                    "the cell is {:.3e} times longer than it is wide (at most {MAX_CELL_ASPECT:e})",
                    scale / min_side
                ),
            ));
        }
        self.material
            .validate()
            .map_err(|message| PatternError::Material {
                file: file_s(),
                message,
            })?;
        let rel = self.material.thickness / scale;
        let (lo, hi) = THICKNESS_TO_CELL_RANGE;
        if !(lo..=hi).contains(&rel) {
            return Err(PatternError::Material {
                file: file_s(),
                message: format!(
                    "thickness {:e} m is {rel:.3e} of the cell size {scale:e} m; h / L must lie in [{lo:e}, {hi}]",
                    self.material.thickness
                ),
            });
        }
        let h = self.mesh.target_edge_length;
        if h <= 0.0 {
            return Err(PatternError::MeshSettings {
                file: file_s(),
                message: format!("target_edge_length must be a positive length [m], got {h}"),
            });
        }
        if h < MIN_EDGE_TO_CELL * scale {
            return Err(PatternError::MeshSettings {
                file: file_s(),
                message: format!(
                    "target_edge_length {h:e} m is below {MIN_EDGE_TO_CELL:e} of the cell size ({:e} m)",
                    MIN_EDGE_TO_CELL * scale
                ),
            });
        }
        if h > self.coarsest_edge_length() {
            return Err(PatternError::MeshSettings {
                file: file_s(),
                message: format!(
                    "target_edge_length {h} m is too coarse for the cell (at most a third of its narrowest width, {:.6e} m)",
                    self.coarsest_edge_length()
                ),
            });
        }
        let ang = self.mesh.min_angle_deg;
        if !(0.0..=34.0).contains(&ang) {
            return Err(PatternError::MeshSettings {
                file: file_s(),
                message: format!("min_angle_deg must lie in [0, 34] degrees, got {ang}"),
            });
        }
        let (r, g) = (self.mesh.crease_refinement, self.mesh.grading);
        if !(1.0..=super::MAX_CREASE_REFINEMENT).contains(&r) {
            return Err(PatternError::MeshSettings {
                file: file_s(),
                message: format!(
                    "crease_refinement must lie in [1, {}] (1 = uniform mesh), got {r}",
                    super::MAX_CREASE_REFINEMENT
                ),
            });
        }
        let rv = self.mesh.vertex_refinement;
        if !(1.0..=super::MAX_CREASE_REFINEMENT).contains(&rv) {
            return Err(PatternError::MeshSettings {
                file: file_s(),
                message: format!(
                    "vertex_refinement must lie in [1, {}] (1 = none), got {rv}",
                    super::MAX_CREASE_REFINEMENT
                ),
            });
        }
        let (glo, ghi) = super::GRADING_RANGE;
        if !(glo..=ghi).contains(&g) {
            return Err(PatternError::MeshSettings {
                file: file_s(),
                message: format!("grading must lie in [{glo}, {ghi}], got {g}"),
            });
        }
        if h / r < MIN_EDGE_TO_CELL * scale {
            return Err(PatternError::MeshSettings {
                file: file_s(),
                message: format!(
                    "the crease edge length target_edge_length / crease_refinement = {:e} m is below {MIN_EDGE_TO_CELL:e} of the cell size ({:e} m)",
                    h / r,
                    MIN_EDGE_TO_CELL * scale
                ),
            });
        }
        self.check_extent(file)?;
        let tol = REL_TOL * scale;
        let mut polylines = Vec::with_capacity(self.creases.len());
        for (i, c) in self.creases.iter().enumerate() {
            if let Some(k) = c.stiffness
                && !(k.is_finite() && k > 0.0)
            {
                return Err(PatternError::CreaseStiffness {
                    file: file_s(),
                    crease: self.crease_ref(i),
                    value: k,
                });
            }
            self.check_degenerate(i, tol, file)?;
            let len = c.curve.length();
            let (pts, dev) = geometry::sample_curve(
                &c.curve,
                len / BEZIER_CHECK_PIECES as f64,
                BEZIER_CHECK_PIECES,
            );
            self.check_self_crossing(i, &pts, tol.max(0.5 * dev), file)?;
            polylines.push((pts, dev));
        }
        self.check_ends(&polylines, tol, file)
    }

    /// Counts: creases, points per polyline, points in all.
    fn check_sizes(&self, file: &str) -> Result<(), PatternError> {
        let err = |field: String, message: String| PatternError::OutOfRange {
            file: file.to_owned(),
            field,
            message,
        };
        if self.creases.len() > MAX_CREASES {
            return Err(err(
                "crease".into(),
                format!("{} creases; at most {MAX_CREASES}", self.creases.len()),
            ));
        }
        let mut total = 0;
        for (i, c) in self.creases.iter().enumerate() {
            let n = match &c.curve {
                CreaseCurve::Segment { .. } => 2,
                CreaseCurve::CubicBezier { .. } => 4,
                CreaseCurve::Polyline { points } => points.len(),
            };
            if n > MAX_POLYLINE_POINTS {
                return Err(err(
                    self.crease_ref(i).to_string(),
                    format!("polyline of {n} points; at most {MAX_POLYLINE_POINTS}"),
                ));
            }
            total += n;
        }
        if total > MAX_TOTAL_POINTS {
            return Err(err(
                "crease".into(),
                format!("{total} curve points in all; at most {MAX_TOTAL_POINTS}"),
            ));
        }
        Ok(())
    }

    /// Every crease point within [`MAX_CELLS_AWAY`] cells, and at most
    /// [`MAX_WRAPPED_PIECES`] pieces once wrapped (checked before any wrapping).
    fn check_extent(&self, file: &str) -> Result<(), PatternError> {
        let lat = &self.lattice;
        let mut pieces = 0usize;
        for (i, c) in self.creases.iter().enumerate() {
            let pts = curve_points(&c.curve);
            for (k, p) in pts.iter().enumerate() {
                let uv = lat.to_lattice(*p);
                if uv.min_element() < -MAX_CELLS_AWAY || uv.max_element() > 1.0 + MAX_CELLS_AWAY {
                    return Err(PatternError::OutOfRange {
                        file: file.to_owned(),
                        field: format!("{} point {k}", self.crease_ref(i)),
                        message: format!(
                            "({:e}, {:e}) m lies {:.3e} cells from the unit cell; crease points must lie within {MAX_CELLS_AWAY} cells of it",
                            p.x,
                            p.y,
                            (uv.abs().max_element() - 1.0).max(0.0)
                        ),
                    });
                }
            }
            // Bezier pieces are checked on 128 samples within the control polygon's hull.
            let factor = if matches!(c.curve, CreaseCurve::CubicBezier { .. }) {
                BEZIER_CHECK_PIECES / 3 + 1
            } else {
                1
            };
            for w in pts.windows(2) {
                let (a, b) = (lat.to_lattice(w[0]), lat.to_lattice(w[1]));
                let cross = (b.x.floor() - a.x.floor()).abs() + (b.y.floor() - a.y.floor()).abs();
                pieces += factor * (cross as usize + 1);
            }
            if pieces > MAX_WRAPPED_PIECES {
                return Err(PatternError::OutOfRange {
                    file: file.to_owned(),
                    field: "crease".into(),
                    message: format!(
                        "the creases (up to {}) cross the cell boundary so often that they make more than {MAX_WRAPPED_PIECES} pieces in the cell",
                        self.crease_ref(i)
                    ),
                });
            }
        }
        Ok(())
    }

    fn check_finite(&self, file: &str) -> Result<(), PatternError> {
        let bad = |field: String, value: f64| PatternError::NonFinite {
            file: file.to_owned(),
            field,
            value,
        };
        let scalars = [
            ("lattice.a[0]", self.lattice.a.x),
            ("lattice.a[1]", self.lattice.a.y),
            ("lattice.b[0]", self.lattice.b.x),
            ("lattice.b[1]", self.lattice.b.y),
            ("material.youngs_modulus", self.material.youngs_modulus),
            ("material.poisson_ratio", self.material.poisson_ratio),
            ("material.thickness", self.material.thickness),
            ("mesh.target_edge_length", self.mesh.target_edge_length),
            ("mesh.min_angle_deg", self.mesh.min_angle_deg),
        ];
        if let Some((f, x)) = scalars.into_iter().find(|(_, x)| !x.is_finite()) {
            return Err(bad(f.to_owned(), x));
        }
        for (i, c) in self.creases.iter().enumerate() {
            for (k, p) in curve_points(&c.curve).iter().enumerate() {
                for (axis, x) in [("x", p.x), ("y", p.y)] {
                    if !x.is_finite() {
                        let r = self.crease_ref(i);
                        return Err(bad(format!("{r} point {k} {axis}"), x));
                    }
                }
            }
        }
        Ok(())
    }

    fn check_degenerate(&self, i: usize, tol: f64, file: &str) -> Result<(), PatternError> {
        let err = |message: String| PatternError::DegenerateCurve {
            file: file.to_owned(),
            crease: self.crease_ref(i),
            message,
        };
        match &self.creases[i].curve {
            CreaseCurve::Segment { from, to } => {
                if (*to - *from).length() <= tol {
                    return Err(err(format!(
                        "segment has zero length (both ends at ({}, {}) m)",
                        from.x, from.y
                    )));
                }
            }
            CreaseCurve::CubicBezier { points } => {
                // Coincident neighbours are a regular curve (a retracted handle, as drawing
                // tools write a corner, or P1 = P2): the curve is sampled by arc length, and no
                // step uses the control polygon's legs as tangents. Only a curve that is one
                // point is degenerate.
                if points.iter().all(|p| (*p - points[0]).length() <= tol) {
                    return Err(err(format!(
                        "bezier has zero length (all control points at ({}, {}) m)",
                        points[0].x, points[0].y
                    )));
                }
                if (points[3] - points[0]).length() <= tol {
                    return Err(err("bezier starts and ends at the same point".into()));
                }
            }
            CreaseCurve::Polyline { points } => {
                if points.len() < 2 {
                    return Err(err(format!(
                        "polyline needs at least 2 points, got {}",
                        points.len()
                    )));
                }
                for k in 0..points.len() - 1 {
                    if (points[k + 1] - points[k]).length() <= tol {
                        return Err(err(format!(
                            "polyline points {k} and {} coincide at ({}, {}) m",
                            k + 1,
                            points[k].x,
                            points[k].y
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    fn check_self_crossing(
        &self,
        i: usize,
        pts: &[DVec2],
        tol: f64,
        file: &str,
    ) -> Result<(), PatternError> {
        let n = pts.len() - 1;
        let closed = n >= 3 && (pts[n] - pts[0]).length() <= tol;
        let err = |x: DVec2| PatternError::SelfCrossing {
            file: file.to_owned(),
            crease: self.crease_ref(i),
            x: x.x,
            y: x.y,
        };
        let segs: Vec<(DVec2, DVec2)> = pts.windows(2).map(|w| (w[0], w[1])).collect();
        let grid = geometry::SegmentGrid::new(&segs, &vec![tol; segs.len()]);
        let mut found = None;
        grid.pairs(|s, t| {
            let (p0, p1, q0, q1) = (pts[s], pts[s + 1], pts[t], pts[t + 1]);
            let adjacent = t == s + 1 || (closed && s == 0 && t == n - 1);
            if adjacent {
                // Consecutive pieces share a point; they cross only if they fold back.
                let (shared, a, b) = if t == s + 1 {
                    (p1, p0, q1)
                } else {
                    (p0, p1, q0)
                };
                let (da, db) = (a - shared, b - shared);
                if da.perp_dot(db).abs() <= 1e-12 * da.length() * db.length() && da.dot(db) > 0.0 {
                    found = Some(shared);
                }
            } else {
                let (d, x) = segment_distance(p0, p1, q0, q1);
                if d <= tol {
                    found = Some(x);
                }
            }
            found.is_none()
        });
        match found {
            Some(x) => Err(err(x)),
            None => Ok(()),
        }
    }

    /// Crease corners (segment ends, polyline points, Bezier end points, wrapped into the
    /// cell) that lie off a side of the cell but closer to it than
    /// [`MIN_BOUNDARY_GAP_TO_EDGE`] target edge lengths. (Points sampled along a curve are
    /// not features: the mesher drops samples that crowd one.)
    fn check_boundary_gaps(&self, file: &str) -> Result<(), PatternError> {
        let lat = &self.lattice;
        let area = lat.signed_area();
        // Widths across the sides u = const and v = const.
        let (wu, wv) = (area / lat.b.length(), area / lat.a.length());
        let min_gap = MIN_BOUNDARY_GAP_TO_EDGE * self.mesh.target_edge_length;
        for (c, crease) in self.creases.iter().enumerate() {
            let pts = curve_points(&crease.curve);
            let corners: &[DVec2] = match crease.curve {
                CreaseCurve::CubicBezier { .. } => &[pts[0], pts[3]],
                _ => &pts,
            };
            for &x in corners {
                let uv = geometry::reduce_uv(lat.to_lattice(x));
                for (t, w) in [(uv.x, wu), (uv.y, wv)] {
                    if t == 0.0 || t == 1.0 {
                        continue;
                    }
                    let gap = t.min(1.0 - t).max(0.0) * w;
                    if gap < min_gap {
                        return Err(PatternError::NearBoundary {
                            file: file.to_owned(),
                            crease: self.crease_ref(c),
                            gap,
                            min_gap,
                            x: x.x,
                            y: x.y,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    fn check_ends(
        &self,
        polylines: &[(Vec<DVec2>, f64)],
        tol: f64,
        file: &str,
    ) -> Result<(), PatternError> {
        let lat = &self.lattice;
        // All crease pieces wrapped into the cell, in cell-local pattern coordinates.
        struct Piece {
            crease: usize,
            p: DVec2,
            q: DVec2,
            tol: f64,
        }
        let mut pieces = Vec::new();
        // (first piece index, last piece index) per crease.
        let mut ends = Vec::with_capacity(polylines.len());
        for (c, (pts, dev)) in polylines.iter().enumerate() {
            let first = pieces.len();
            for WrappedPiece { p, q, .. } in geometry::wrap_polyline(lat, pts) {
                pieces.push(Piece {
                    crease: c,
                    p: lat.from_lattice(p),
                    q: lat.from_lattice(q),
                    tol: tol.max(1.5 * dev),
                });
            }
            ends.push((first, pieces.len() - 1));
        }
        let segs: Vec<(DVec2, DVec2)> = pieces.iter().map(|p| (p.p, p.q)).collect();
        let tols: Vec<f64> = pieces.iter().map(|p| p.tol).collect();
        let grid = geometry::SegmentGrid::new(&segs, &tols);
        let mut overlap = None;
        grid.pairs(|i, j| {
            let (a, b) = (&pieces[i], &pieces[j]);
            if let Some(x) = collinear_overlap(a.p, a.q, b.p, b.q, a.tol.max(b.tol)) {
                overlap = Some((a.crease, b.crease, x));
                return false;
            }
            true
        });
        if let Some((a, b, x)) = overlap {
            return Err(PatternError::Overlap {
                file: file.to_owned(),
                crease: self.crease_ref(a),
                other: self.crease_ref(b),
                x: x.x,
                y: x.y,
            });
        }
        self.check_boundary_gaps(file)?;
        for (c, crease) in self.creases.iter().enumerate() {
            for end in [CreaseEnd::Start, CreaseEnd::End] {
                let (x, own_piece) = match end {
                    CreaseEnd::Start => (crease.curve.start(), ends[c].0),
                    CreaseEnd::End => (crease.curve.end(), ends[c].1),
                };
                let own_point = match end {
                    CreaseEnd::Start => pieces[own_piece].p,
                    CreaseEnd::End => pieces[own_piece].q,
                };
                let uv = geometry::reduce_uv(lat.to_lattice(x));
                let mut met = false;
                'shifts: for i in -1..=1 {
                    for j in -1..=1 {
                        let s = uv + DVec2::new(i as f64, j as f64);
                        if s.min_element() < -1e-9 || s.max_element() > 1.0 + 1e-9 {
                            continue;
                        }
                        let y = lat.from_lattice(s);
                        grid.near(y, |k| {
                            let pc = &pieces[k];
                            let (d, _) = geometry::point_segment_distance(y, pc.p, pc.q);
                            if d > pc.tol || (k == own_piece && (y - own_point).length() <= pc.tol)
                            {
                                return true; // too far, or the end itself
                            }
                            met = true;
                            false
                        });
                        if met {
                            break 'shifts;
                        }
                    }
                }
                if met {
                    continue;
                }
                let on_u = uv.x == 0.0;
                let on_v = uv.y == 0.0;
                let detail = if !on_u && !on_v {
                    "lies inside the cell and meets no other crease (a crease must end on another crease or continue across the cell boundary)".to_owned()
                } else {
                    // The partner point across the boundary, in the frame the user wrote.
                    let full = lat.to_lattice(x);
                    let partner = |k: f64| {
                        if k == 0.0 {
                            1.0
                        } else if k == 1.0 {
                            0.0
                        } else {
                            k + 1.0
                        }
                    };
                    let mut q = full;
                    if on_u {
                        q.x = partner(full.x.round());
                    }
                    if on_v {
                        q.y = partner(full.y.round());
                    }
                    let qp = lat.from_lattice(q);
                    format!(
                        "lies on the cell boundary, but no crease continues from the lattice-translated point ({:.6}, {:.6}) m on the opposite side",
                        qp.x, qp.y
                    )
                };
                return Err(PatternError::DanglingEnd {
                    file: file.to_owned(),
                    crease: CreaseRef {
                        index: c,
                        id: crease.id.clone(),
                    },
                    end,
                    x: x.x,
                    y: x.y,
                    detail,
                });
            }
        }
        Ok(())
    }
}
