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
        self.material
            .validate()
            .map_err(|message| PatternError::Material {
                file: file_s(),
                message,
            })?;
        let h = self.mesh.target_edge_length;
        if h <= 0.0 {
            return Err(PatternError::MeshSettings {
                file: file_s(),
                message: format!("target_edge_length must be a positive length [m], got {h}"),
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
        let tol = REL_TOL * self.cell_scale();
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

    fn check_finite(&self, file: &str) -> Result<(), PatternError> {
        let bad = |field: String, value: f64| PatternError::NonFinite {
            file: file.to_owned(),
            field,
            value,
        };
        let mut scalars = vec![
            ("lattice.a[0]".to_owned(), self.lattice.a.x),
            ("lattice.a[1]".to_owned(), self.lattice.a.y),
            ("lattice.b[0]".to_owned(), self.lattice.b.x),
            ("lattice.b[1]".to_owned(), self.lattice.b.y),
            (
                "material.youngs_modulus".to_owned(),
                self.material.youngs_modulus,
            ),
            (
                "material.poisson_ratio".to_owned(),
                self.material.poisson_ratio,
            ),
            ("material.thickness".to_owned(), self.material.thickness),
            (
                "mesh.target_edge_length".to_owned(),
                self.mesh.target_edge_length,
            ),
            ("mesh.min_angle_deg".to_owned(), self.mesh.min_angle_deg),
        ];
        for (i, c) in self.creases.iter().enumerate() {
            let pts: Vec<DVec2> = match &c.curve {
                CreaseCurve::Segment { from, to } => vec![*from, *to],
                CreaseCurve::CubicBezier { points } => points.to_vec(),
                CreaseCurve::Polyline { points } => points.clone(),
            };
            for (k, p) in pts.iter().enumerate() {
                let r = self.crease_ref(i);
                scalars.push((format!("{r} point {k} x"), p.x));
                scalars.push((format!("{r} point {k} y"), p.y));
            }
        }
        match scalars.into_iter().find(|(_, x)| !x.is_finite()) {
            Some((f, x)) => Err(bad(f, x)),
            None => Ok(()),
        }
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
                for k in 0..3 {
                    if (points[k + 1] - points[k]).length() <= tol {
                        return Err(err(format!(
                            "bezier control points {k} and {} coincide at ({}, {}) m",
                            k + 1,
                            points[k].x,
                            points[k].y
                        )));
                    }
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
        for s in 0..n {
            for t in s + 1..n {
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
                    if da.perp_dot(db).abs() <= 1e-12 * da.length() * db.length()
                        && da.dot(db) > 0.0
                    {
                        return Err(err(shared));
                    }
                    continue;
                }
                let (d, x) = segment_distance(p0, p1, q0, q1);
                if d <= tol {
                    return Err(err(x));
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
        let bbox = |p: &Piece| (p.p.min(p.q) - p.tol, p.p.max(p.q) + p.tol);
        for (k, a) in pieces.iter().enumerate() {
            let (alo, ahi) = bbox(a);
            for b in &pieces[k + 1..] {
                let (blo, bhi) = bbox(b);
                if blo.x > ahi.x || blo.y > ahi.y || bhi.x < alo.x || bhi.y < alo.y {
                    continue;
                }
                if let Some(x) = collinear_overlap(a.p, a.q, b.p, b.q, a.tol.max(b.tol)) {
                    return Err(PatternError::Overlap {
                        file: file.to_owned(),
                        crease: self.crease_ref(a.crease),
                        other: self.crease_ref(b.crease),
                        x: x.x,
                        y: x.y,
                    });
                }
            }
        }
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
                        for (k, pc) in pieces.iter().enumerate() {
                            let (d, _) = geometry::point_segment_distance(y, pc.p, pc.q);
                            if d > pc.tol {
                                continue;
                            }
                            if k == own_piece && (y - own_point).length() <= pc.tol {
                                continue; // the end itself
                            }
                            met = true;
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
