//! Plane geometry shared by pattern validation and the mesher: segment tests, curve sampling,
//! and wrapping crease polylines into the unit cell.

use glam::DVec2;
use kurbo::{CubicBez, ParamCurve, ParamCurveArclen, Point};

use super::CreaseCurve;
use crate::pattern::lattice::Lattice;

/// Lattice coordinates closer than this to 0 or 1 are snapped onto the cell boundary.
pub const UV_SNAP: f64 = 1e-12;

/// Most pieces [`sample_curve`] cuts one curve into (a bound on memory and time whatever the
/// spacing asked for; validation keeps real requests far below it).
pub const MAX_CURVE_PIECES: usize = 1 << 20;

/// Most lattice lines one polyline segment is cut at by [`wrap_polyline`] (validation keeps
/// crease points within [`crate::pattern::MAX_CELLS_AWAY`] cells of the cell, far below it).
pub const MAX_WRAP_CROSSINGS: usize = 1 << 20;

/// Distance from `p` to segment `a`-`b` and the parameter of the closest point.
pub fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> (f64, f64) {
    let d = b - a;
    let len2 = d.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a + t * d - p).length(), t)
}

/// Parameters `(t, s)` where the lines through `p0`-`p1` and `q0`-`q1` cross
/// (`p0 + t (p1 - p0) = q0 + s (q1 - q0)`), or `None` when they are (nearly) parallel.
pub fn line_intersection(p0: DVec2, p1: DVec2, q0: DVec2, q1: DVec2) -> Option<(f64, f64)> {
    let r = p1 - p0;
    let s = q1 - q0;
    let den = r.perp_dot(s);
    let scale = r.length() * s.length();
    if den.abs() <= 1e-14 * scale || scale == 0.0 {
        return None;
    }
    let w = q0 - p0;
    Some((w.perp_dot(s) / den, w.perp_dot(r) / den))
}

fn pt(p: DVec2) -> Point {
    Point::new(p.x, p.y)
}

/// The cubic Bezier of four control points as a kurbo curve.
pub fn cubic(points: &[DVec2; 4]) -> CubicBez {
    CubicBez::new(pt(points[0]), pt(points[1]), pt(points[2]), pt(points[3]))
}

/// Arc length of a crease curve \[m\].
pub fn curve_length(curve: &CreaseCurve) -> f64 {
    match curve {
        CreaseCurve::Segment { from, to } => (*to - *from).length(),
        CreaseCurve::Polyline { points } => points.windows(2).map(|w| (w[1] - w[0]).length()).sum(),
        CreaseCurve::CubicBezier { points } => cubic(points).arclen(1e-12 * scale_of(points)),
    }
}

fn scale_of(points: &[DVec2]) -> f64 {
    points
        .iter()
        .fold(0.0f64, |m, p| m.max(p.abs().max_element()))
        .max(f64::MIN_POSITIVE)
}

/// The crease as a polyline in pattern coordinates \[m\], with the largest distance between the
/// curve and the polyline (0 for straight pieces, which are kept exact). A Bezier is sampled at
/// equal arc length with pieces no longer than `spacing` (and at least `min_pieces` of them);
/// the deviation is measured at the arc-length midpoints of the pieces.
pub fn sample_curve(curve: &CreaseCurve, spacing: f64, min_pieces: usize) -> (Vec<DVec2>, f64) {
    match curve {
        CreaseCurve::Segment { from, to } => (vec![*from, *to], 0.0),
        CreaseCurve::Polyline { points } => (points.clone(), 0.0),
        CreaseCurve::CubicBezier { points } => {
            let c = cubic(points);
            let acc = 1e-12 * scale_of(points);
            let len = c.arclen(acc);
            // `as` saturates (and maps NaN to 0); the cap bounds the allocation.
            let n = ((len / spacing).ceil() as usize)
                .max(min_pieces)
                .clamp(1, MAX_CURVE_PIECES);
            let at = |s: f64| {
                let p = c.eval(c.inv_arclen(s, acc));
                DVec2::new(p.x, p.y)
            };
            let mut out = Vec::with_capacity(n + 1);
            out.push(points[0]);
            for i in 1..n {
                out.push(at(len * i as f64 / n as f64));
            }
            out.push(points[3]);
            let mut dev = 0.0f64;
            for i in 0..n {
                let m = at(len * (i as f64 + 0.5) / n as f64);
                dev = dev.max(point_segment_distance(m, out[i], out[i + 1]).0);
            }
            (out, dev)
        }
    }
}

/// Like [`sample_curve`], with more pieces where needed so that the polyline stays within
/// `max_dev` \[m\] of a curved crease (at most 64 times as many pieces as `spacing` asks for).
pub fn sample_curve_within(curve: &CreaseCurve, spacing: f64, max_dev: f64) -> (Vec<DVec2>, f64) {
    let (mut pts, mut dev) = sample_curve(curve, spacing, 1);
    let base = pts.len() - 1;
    while dev > max_dev && pts.len() - 1 < (64 * base).min(MAX_CURVE_PIECES) {
        // Chord deviation falls with the square of the piece length.
        let factor = (dev / max_dev).sqrt().ceil().clamp(2.0, 8.0) as usize;
        let n = (pts.len() - 1) * factor;
        (pts, dev) = sample_curve(curve, spacing, n);
    }
    (pts, dev)
}

/// A straight piece of a crease after wrapping into the cell: lattice coordinates of its ends,
/// both in \[0, 1\]^2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrappedPiece {
    /// Start, lattice coordinates (u, v).
    pub p: DVec2,
    /// End, lattice coordinates (u, v).
    pub q: DVec2,
    /// Index of the polyline segment this piece came from.
    pub segment: usize,
    /// Lattice cell (i, j) the piece was translated from.
    pub cell: [i32; 2],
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

/// Splits each segment of a polyline (pattern coordinates) where it crosses a lattice line
/// (integer u or v) and translates each piece into the cell. Split points are exact on the
/// boundary (u or v exactly 0 or 1). A piece that lies on a lattice line goes to the left or
/// bottom side of the cell (u = 0 or v = 0).
pub fn wrap_polyline(lattice: &Lattice, points: &[DVec2]) -> Vec<WrappedPiece> {
    let mut out = Vec::new();
    for (si, w) in points.windows(2).enumerate() {
        let p = lattice.to_lattice(w[0]);
        let q = lattice.to_lattice(w[1]);
        // Parameters of crossings with integer lines, each with the exact coordinate(s) it sets.
        let mut cuts: Vec<(f64, Option<f64>, Option<f64>)> = Vec::new();
        for axis in 0..2 {
            let (a, b) = if axis == 0 { (p.x, q.x) } else { (p.y, q.y) };
            if a == b {
                continue;
            }
            let (lo, hi) = (a.min(b), a.max(b));
            // Integer lines lo < k < hi, counted first: at huge coordinates k + 1 == k.
            let first = lo.floor() + 1.0;
            let count = ((hi - first).ceil().max(0.0) as usize).min(MAX_WRAP_CROSSINGS);
            for m in 0..=count {
                let k = first + m as f64;
                if k >= hi {
                    break;
                }
                let t = (k - a) / (b - a);
                if t > 1e-13 && t < 1.0 - 1e-13 {
                    if axis == 0 {
                        cuts.push((t, Some(k), None));
                    } else {
                        cuts.push((t, None, Some(k)));
                    }
                }
            }
        }
        cuts.sort_by(|x, y| x.0.total_cmp(&y.0));
        // Merge cuts at (nearly) the same parameter: a crossing through a lattice corner.
        let mut merged: Vec<(f64, Option<f64>, Option<f64>)> = Vec::new();
        for c in cuts {
            if let Some(last) = merged.last_mut()
                && (c.0 - last.0).abs() < 1e-12
            {
                last.1 = last.1.or(c.1);
                last.2 = last.2.or(c.2);
                continue;
            }
            merged.push(c);
        }
        let mut chain = vec![p];
        for (t, u, v) in merged {
            let mut x = p + t * (q - p);
            if let Some(u) = u {
                x.x = u;
            }
            if let Some(v) = v {
                x.y = v;
            }
            chain.push(x);
        }
        chain.push(q);
        for c in chain.windows(2) {
            let mid = 0.5 * (c[0] + c[1]);
            let cell = [mid.x.floor() as i32, mid.y.floor() as i32];
            let shift = DVec2::new(cell[0] as f64, cell[1] as f64);
            let a = c[0] - shift;
            let b = c[1] - shift;
            out.push(WrappedPiece {
                p: DVec2::new(snap01(a.x), snap01(a.y)),
                q: DVec2::new(snap01(b.x), snap01(b.y)),
                segment: si,
                cell,
            });
        }
    }
    out
}

/// Lattice coordinates reduced into [0, 1)^2 (values within [`UV_SNAP`] of 1 become 0).
pub fn reduce_uv(uv: DVec2) -> DVec2 {
    let r = |x: f64| {
        let f = x - x.floor();
        let f = snap01(f);
        if f >= 1.0 { 0.0 } else { f }
    };
    DVec2::new(r(uv.x), r(uv.y))
}

/// A uniform grid over straight segments, for near-linear proximity queries (self-crossing,
/// overlap and end-point checks of validation).
///
/// The cell size is the mean segment length, but at most 4 times the median (a few long
/// creases among many short pieces must not put thousands of short pieces in one cell), at
/// least `2 tol`, and coarse enough that the grid has at most about four cells per segment.
/// Each segment is registered in the cells along it: samples every quarter cell, each with
/// the cells within a quarter cell plus its tolerance. So a point within a segment's
/// tolerance of it, and two segments within the larger of their tolerances, always share a
/// cell; the registrations are O(n) plus O(sqrt n) per long segment (a bounding-box
/// registration would be quadratic for long diagonals among short pieces).
pub struct SegmentGrid {
    lo: DVec2,
    cell: f64,
    tol: Vec<f64>,
    segs: Vec<(DVec2, DVec2)>,
    cells: std::collections::HashMap<(i64, i64), Vec<u32>>,
}

impl SegmentGrid {
    /// Registers segments `segs[i] = (p, q)` with tolerances `tol[i]`.
    pub fn new(segs: &[(DVec2, DVec2)], tol: &[f64]) -> Self {
        let (lo, hi) = segs.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(l, h), (p, q)| (l.min(p.min(*q)), h.max(p.max(*q))),
        );
        let n = segs.len().max(1) as f64;
        let mut lengths: Vec<f64> = segs.iter().map(|(p, q)| (*q - *p).length()).collect();
        let mean = lengths.iter().sum::<f64>() / n;
        let median = if lengths.is_empty() {
            0.0
        } else {
            let m = lengths.len() / 2;
            *lengths.select_nth_unstable_by(m, f64::total_cmp).1
        };
        let tmax = tol.iter().copied().fold(0.0f64, f64::max);
        let extent = (hi - lo).max_element().max(0.0);
        // At most ~4n cells in all: extent^2 / cell^2 <= 4 n.
        let cell = mean
            .min(4.0 * median)
            .max(2.0 * tmax)
            .max(extent / (2.0 * n.sqrt()))
            .max(f64::MIN_POSITIVE);
        let lo = if lo.is_finite() {
            lo - cell
        } else {
            DVec2::ZERO
        };
        let mut grid = Self {
            lo,
            cell,
            tol: tol.to_vec(),
            segs: segs.to_vec(),
            cells: Default::default(),
        };
        let mut keys = Vec::new();
        for (i, &(p, q)) in segs.iter().enumerate() {
            keys.clear();
            let steps = (((q - p).length() / (0.25 * cell)).ceil() as usize).clamp(1, 1 << 24);
            // Each sample covers the segment within half a step of it, grown by the tolerance.
            let reach = 0.5 * (q - p).length() / steps as f64 + tol[i];
            for k in 0..=steps {
                let c = p + (q - p) * (k as f64 / steps as f64);
                let (a, b) = (grid.key(c - reach), grid.key(c + reach));
                for x in a.0..=b.0 {
                    for y in a.1..=b.1 {
                        keys.push((x, y));
                    }
                }
            }
            keys.sort_unstable();
            keys.dedup();
            for &k in &keys {
                grid.cells.entry(k).or_default().push(i as u32);
            }
        }
        grid
    }

    fn key(&self, p: DVec2) -> (i64, i64) {
        let k = ((p - self.lo) / self.cell).floor();
        (k.x as i64, k.y as i64)
    }

    /// Calls `f(i, j)` (i < j) once for every pair of segments that share a cell (every pair
    /// within the larger of their tolerances of each other among them), until `f` returns
    /// `false`.
    pub fn pairs(&self, mut f: impl FnMut(usize, usize) -> bool) {
        let mut keys: Vec<_> = self.cells.keys().copied().collect();
        keys.sort_unstable();
        let mut seen = std::collections::HashSet::new();
        for key in keys {
            let ids = &self.cells[&key];
            for (n, &i) in ids.iter().enumerate() {
                for &j in &ids[n + 1..] {
                    let (a, b) = (i.min(j), i.max(j));
                    if a == b || !seen.insert((a, b)) {
                        continue;
                    }
                    // Cheap rejection: boxes grown by the tolerances do not meet.
                    let (sa, sb) = (self.segs[a as usize], self.segs[b as usize]);
                    let t = self.tol[a as usize] + self.tol[b as usize];
                    let (alo, ahi) = (sa.0.min(sa.1) - t, sa.0.max(sa.1) + t);
                    let (blo, bhi) = (sb.0.min(sb.1), sb.0.max(sb.1));
                    if blo.x > ahi.x || blo.y > ahi.y || bhi.x < alo.x || bhi.y < alo.y {
                        continue;
                    }
                    if !f(a as usize, b as usize) {
                        return;
                    }
                }
            }
        }
    }

    /// Calls `f(i)` once for every segment registered in the cell of `p` (every segment
    /// within its tolerance of `p` among them), until `f` returns `false`.
    pub fn near(&self, p: DVec2, mut f: impl FnMut(usize) -> bool) {
        let Some(ids) = self.cells.get(&self.key(p)) else {
            return;
        };
        for &i in ids {
            if !f(i as usize) {
                return;
            }
        }
    }
}

#[cfg(test)]
mod grid_tests {
    use super::*;

    #[test]
    fn grid_registrations_stay_linear_and_near_pairs_are_found() {
        // 10 000 short pieces on a line plus 100 long diagonals across the whole extent:
        // registering bounding boxes would put each diagonal in ~n cells.
        let mut segs: Vec<(DVec2, DVec2)> = (0..10_000)
            .map(|i| {
                let x = i as f64 * 1e-4;
                (DVec2::new(x, 0.5), DVec2::new(x + 1e-4, 0.5))
            })
            .collect();
        for k in 0..100 {
            let y = k as f64 * 1e-3;
            segs.push((DVec2::new(0.0, y), DVec2::new(1.0, 1.0 - y)));
        }
        let tol = vec![1e-9; segs.len()];
        let grid = SegmentGrid::new(&segs, &tol);
        let registrations: usize = grid.cells.values().map(Vec::len).sum();
        assert!(registrations < 40 * segs.len(), "{registrations}");
        // Every diagonal crosses the line of short pieces: each such pair is visited once.
        let mut crossings = 0;
        let mut seen = std::collections::HashSet::new();
        grid.pairs(|i, j| {
            assert!(seen.insert((i, j)), "pair ({i}, {j}) visited twice");
            if j >= 10_000 && i < 10_000 {
                let (p, q) = segs[i];
                let (a, b) = segs[j];
                if let Some((t, s)) = line_intersection(p, q, a, b)
                    && (0.0..=1.0).contains(&t)
                    && (0.0..=1.0).contains(&s)
                {
                    crossings += 1;
                }
            }
            true
        });
        assert!(crossings >= 100, "{crossings}");
        // A point on a diagonal finds it.
        let mut found = false;
        grid.near(DVec2::new(0.25, 0.25), |i| {
            found |= i == 10_000;
            true
        });
        assert!(found);
    }
}
