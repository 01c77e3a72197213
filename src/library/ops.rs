//! Geometric helpers shared by the generators: plane isometries and affine maps applied to
//! creases (exact for segments, polylines and Bezier control points), rotation orbits, lattice
//! wrapping, and curve builders (circular arcs as cubic Beziers, parabolas, Hermite pieces).

use glam::{DMat2, DVec2};

use crate::pattern::lattice::Lattice;
use crate::pattern::{Assignment, Crease, CreaseCurve};

pub use crate::pattern::symmetry::Affine;

/// The image of a curve under an affine map (control points mapped: exact for Beziers).
pub fn map_curve(c: &CreaseCurve, f: &Affine) -> CreaseCurve {
    match c {
        CreaseCurve::Segment { from, to } => CreaseCurve::Segment {
            from: f.apply(*from),
            to: f.apply(*to),
        },
        CreaseCurve::CubicBezier { points } => CreaseCurve::CubicBezier {
            points: points.map(|p| f.apply(p)),
        },
        CreaseCurve::Polyline { points } => CreaseCurve::Polyline {
            points: points.iter().map(|&p| f.apply(p)).collect(),
        },
    }
}

/// The image of a crease (assignment and id kept).
pub fn map_crease(c: &Crease, f: &Affine) -> Crease {
    Crease {
        id: c.id.clone(),
        stiffness: c.stiffness,
        assignment: c.assignment,
        curve: map_curve(&c.curve, f),
    }
}

/// The creases and their images under rotation by 360/n degrees about `center`, k = 1..n-1;
/// rotated copies get ids suffixed "-r{k}".
pub fn orbit(creases: &[Crease], center: DVec2, n: u32) -> Vec<Crease> {
    let mut out = Vec::with_capacity(creases.len() * n as usize);
    for k in 0..n {
        let f = Affine::rotation(center, std::f64::consts::TAU * k as f64 / n as f64);
        for c in creases {
            let mut m = map_crease(c, &f);
            if k > 0 {
                m.id = c.id.as_ref().map(|id| format!("{id}-r{k}"));
            }
            out.push(m);
        }
    }
    out
}

/// Translates a crease by the lattice offset that brings its start point into the cell
/// [0, 1)^2 (lattice coordinates), so generated files have tidy coordinates.
pub fn wrap_start(c: &Crease, lattice: &Lattice) -> Crease {
    let uv = lattice.to_lattice(c.curve.start());
    let shift = lattice.offset([-(uv.x.floor() as i32), -(uv.y.floor() as i32)]);
    map_crease(c, &Affine::translation(shift))
}

/// A crease with an id.
pub fn crease(id: impl Into<String>, assignment: Assignment, curve: CreaseCurve) -> Crease {
    Crease {
        id: Some(id.into()),
        stiffness: None,
        assignment,
        curve,
    }
}

/// A straight segment.
pub fn segment(from: DVec2, to: DVec2) -> CreaseCurve {
    CreaseCurve::Segment { from, to }
}

/// A polyline.
pub fn polyline(points: &[DVec2]) -> CreaseCurve {
    CreaseCurve::Polyline {
        points: points.to_vec(),
    }
}

/// The cubic Bezier of the quadratic Bezier q0, q1, q2 (degree elevation: the same curve).
pub fn quadratic(q0: DVec2, q1: DVec2, q2: DVec2) -> CreaseCurve {
    CreaseCurve::CubicBezier {
        points: [
            q0,
            q0 + (2.0 / 3.0) * (q1 - q0),
            q2 + (2.0 / 3.0) * (q1 - q2),
            q2,
        ],
    }
}

/// The cubic Hermite piece from `p` (tangent `dp`, per unit parameter) to `q` (tangent `dq`)
/// as a Bezier.
pub fn hermite(p: DVec2, dp: DVec2, q: DVec2, dq: DVec2) -> CreaseCurve {
    CreaseCurve::CubicBezier {
        points: [p, p + dp / 3.0, q - dq / 3.0, q],
    }
}

/// The circular arc from `p` to `q` whose midpoint lies `sagitta` \[m\] to the left of the
/// chord p -> q (negative: to the right), as a cubic Bezier (standard tangent-handle
/// approximation, within 3e-4 of the chord length of the circle for half-angles up to 60 deg).
/// A zero sagitta gives a straight segment.
pub fn arc(p: DVec2, q: DVec2, sagitta: f64) -> CreaseCurve {
    if sagitta == 0.0 {
        return segment(p, q);
    }
    let chord = q - p;
    let c = chord.length();
    let u = chord / c;
    let h = sagitta.abs();
    let side = sagitta.signum();
    // Half-angle of the arc: tan(theta / 2) = 2 h / c.
    let theta = 2.0 * (2.0 * h / c).atan();
    let radius = (c * c / 4.0 + h * h) / (2.0 * h);
    let k = 4.0 / 3.0 * (theta / 2.0).tan() * radius;
    let t0 = DMat2::from_angle(side * theta) * u;
    let t1 = DMat2::from_angle(-side * theta) * u;
    CreaseCurve::CubicBezier {
        points: [p, p + k * t0, q - k * t1, q],
    }
}

/// An S-shaped cubic from `p` to `q`, point-symmetric about the chord midpoint: control points
/// p + d/3 + s |d| n and q - d/3 - s |d| n (d = q - p, n its left normal). Both end tangents turn
/// by atan(3 s) to the left of the chord, so at a vertex where every crease is such an S (in
/// the same sense) or straight and through, the sector angles shift in pairs and Kawasaki is
/// kept where the straight pattern had it.
pub fn s_curve(p: DVec2, q: DVec2, s: f64) -> CreaseCurve {
    if s == 0.0 {
        return segment(p, q);
    }
    let d = q - p;
    let n = d.perp();
    CreaseCurve::CubicBezier {
        points: [p, p + d / 3.0 + s * n, q - d / 3.0 - s * n, q],
    }
}

/// Rounds `x` to `digits` significant digits (for tidy mesh settings in files).
pub fn round_sig(x: f64, digits: usize) -> f64 {
    // Through the decimal text, so the result is the shortest float of that decimal.
    format!("{:.*e}", digits.saturating_sub(1), x)
        .parse()
        .unwrap_or(x)
}

/// Hexagonal lattice of side `l`: a = (l, 0), b = (l/2, l sqrt(3)/2).
pub fn hexagonal(l: f64) -> Lattice {
    Lattice {
        a: DVec2::new(l, 0.0),
        b: DVec2::new(0.5 * l, 0.5 * 3f64.sqrt() * l),
    }
}
