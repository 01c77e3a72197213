//! Comparing two patterns as periodic crease sets (for round-trip tests and import reports).

use glam::DVec2;
use kurbo::{ParamCurveNearest, Point};

use crate::pattern::geometry;
use crate::pattern::{Assignment, CreaseCurve, Lattice, Pattern};

/// Whether two lattices generate the same point lattice: each vector of one is an integer
/// combination of the other's, to `rel_tol` of the cell size.
pub fn same_lattice(p: &Lattice, q: &Lattice, rel_tol: f64) -> bool {
    let scale = p.a.length().max(p.b.length());
    let integral = |from: &Lattice, v: DVec2| {
        let uv = from.to_lattice(v);
        let r = uv.round();
        (from.from_lattice(r) - v).length() <= rel_tol * scale && r != DVec2::ZERO
    };
    integral(p, q.a)
        && integral(p, q.b)
        && integral(q, p.a)
        && integral(q, p.b)
        && (p.signed_area().abs() - q.signed_area().abs()).abs()
            <= 4.0 * rel_tol * p.signed_area().abs()
}

/// Distance from `x` to a crease curve.
fn distance(c: &CreaseCurve, x: DVec2) -> f64 {
    match c {
        CreaseCurve::Segment { from, to } => geometry::point_segment_distance(x, *from, *to).0,
        CreaseCurve::Polyline { points } => points
            .windows(2)
            .map(|w| geometry::point_segment_distance(x, w[0], w[1]).0)
            .fold(f64::INFINITY, f64::min),
        CreaseCurve::CubicBezier { points } => {
            let k = geometry::cubic(points);
            k.nearest(Point::new(x.x, x.y), 1e-14).distance_sq.sqrt()
        }
    }
}

/// Points along a crease: its ends and `n` per piece.
fn samples(c: &CreaseCurve, n: usize) -> Vec<DVec2> {
    let (pts, _) = geometry::sample_curve(c, f64::INFINITY, n);
    let mut out = Vec::new();
    for w in pts.windows(2) {
        for i in 0..n {
            out.push(w[0] + (w[1] - w[0]) * (i as f64 / n as f64));
        }
    }
    out.push(*pts.last().unwrap());
    // Polyline pieces of a Bezier lie off the curve: use the curve's own points there.
    if let CreaseCurve::CubicBezier { points } = c {
        let k = geometry::cubic(points);
        use kurbo::ParamCurve;
        out = (0..=4 * n)
            .map(|i| {
                let q = k.eval(i as f64 / (4 * n) as f64);
                DVec2::new(q.x, q.y)
            })
            .collect();
    }
    out
}

/// The largest distance from a point of a crease of `from` to the nearest periodic copy (in
/// `onto`'s lattice) of a crease of `onto` with the same assignment.
fn one_way(from: &Pattern, onto: &Pattern) -> f64 {
    let lat = &onto.lattice;
    // Candidates per assignment: (crease, bounding box in lattice coordinates).
    let boxes: Vec<(Assignment, &CreaseCurve, DVec2, DVec2)> = onto
        .creases
        .iter()
        .map(|c| {
            let (pts, _) = geometry::sample_curve(&c.curve, f64::INFINITY, 32);
            let uv: Vec<DVec2> = pts.iter().map(|p| lat.to_lattice(*p)).collect();
            let lo = uv
                .iter()
                .fold(DVec2::splat(f64::INFINITY), |m, x| m.min(*x));
            let hi = uv
                .iter()
                .fold(DVec2::splat(f64::NEG_INFINITY), |m, x| m.max(*x));
            (c.assignment, &c.curve, lo - 0.01, hi + 0.01)
        })
        .collect();
    let mut worst: f64 = 0.0;
    for c in &from.creases {
        for x in samples(&c.curve, 8) {
            let uv = lat.to_lattice(x);
            let mut best = f64::INFINITY;
            for (a, curve, lo, hi) in &boxes {
                if *a != c.assignment {
                    continue;
                }
                // Shifts that bring uv into the crease's box.
                let (i0, i1) = ((uv.x - hi.x).ceil() as i32, (uv.x - lo.x).floor() as i32);
                let (j0, j1) = ((uv.y - hi.y).ceil() as i32, (uv.y - lo.y).floor() as i32);
                for i in i0..=i1 {
                    for j in j0..=j1 {
                        let y = x - lat.offset([i, j]);
                        best = best.min(distance(curve, y));
                    }
                }
            }
            worst = worst.max(best);
        }
    }
    worst
}

/// The Hausdorff distance \[m\] between two patterns as periodic crease sets of the same
/// assignment (each sampled point of one against the other's creases and their periodic copies,
/// both ways). Zero for the same creases cut differently into cells.
pub fn periodic_distance(p: &Pattern, q: &Pattern) -> f64 {
    one_way(p, q).max(one_way(q, p))
}

/// The pattern with every crease moved by `d` \[m\].
pub fn translated(p: &Pattern, d: DVec2) -> Pattern {
    let mut q = p.clone();
    for c in &mut q.creases {
        c.curve = match &c.curve {
            CreaseCurve::Segment { from, to } => CreaseCurve::Segment {
                from: *from + d,
                to: *to + d,
            },
            CreaseCurve::CubicBezier { points } => CreaseCurve::CubicBezier {
                points: points.map(|x| x + d),
            },
            CreaseCurve::Polyline { points } => CreaseCurve::Polyline {
                points: points.iter().map(|x| *x + d).collect(),
            },
        };
    }
    q
}

/// Whether `coarse` is a sublattice of `fine` (each of its vectors
/// an integer combination of `fine`'s, to `rel_tol`).
pub fn is_sublattice(coarse: &Lattice, fine: &Lattice, rel_tol: f64) -> bool {
    let scale = coarse.a.length().max(coarse.b.length());
    [coarse.a, coarse.b].iter().all(|v| {
        let r = fine.to_lattice(*v).round();
        (fine.from_lattice(r) - *v).length() <= rel_tol * scale
    })
}
