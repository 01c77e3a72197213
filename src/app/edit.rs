//! Pure pattern edits, hit testing and snapping of the crease editor (pattern coordinates \[m\]).
//!
//! Edits return a new pattern; whether it is accepted is decided by [`super::Session`] with the
//! loader's validation ([`crate::pattern::Pattern::validate`]).

use glam::DVec2;

use super::state::{LatticeVector, PointRef};
use crate::pattern::Assignment;
use crate::pattern::geometry::{point_segment_distance, sample_curve};
use crate::pattern::lattice::Lattice;
use crate::pattern::{Crease, CreaseCurve, Pattern};

/// The control points of a curve (segment: 2, Bezier: 4, polyline: its points).
pub fn control_points(c: &CreaseCurve) -> Vec<DVec2> {
    match c {
        CreaseCurve::Segment { from, to } => vec![*from, *to],
        CreaseCurve::CubicBezier { points } => points.to_vec(),
        CreaseCurve::Polyline { points } => points.clone(),
    }
}

/// Index of the last control point.
pub fn last_index(c: &CreaseCurve) -> usize {
    control_points(c).len() - 1
}

/// Whether control point `i` is an end point of the curve.
pub fn is_end(c: &CreaseCurve, i: usize) -> bool {
    i == 0 || i == last_index(c)
}

fn set_control_point(c: &mut CreaseCurve, i: usize, p: DVec2) {
    match c {
        CreaseCurve::Segment { from, to } => {
            if i == 0 {
                *from = p
            } else {
                *to = p
            }
        }
        CreaseCurve::CubicBezier { points } => points[i] = p,
        CreaseCurve::Polyline { points } => points[i] = p,
    }
}

/// The curve as a polyline for drawing and hit testing \[m\].
pub fn polyline(c: &CreaseCurve, cell_scale: f64) -> Vec<DVec2> {
    sample_curve(c, cell_scale / 64.0, 24).0
}

/// Integer lattice offsets (i, j) with |i|, |j| <= 1.
pub fn neighbour_offsets() -> impl Iterator<Item = [i32; 2]> {
    (-1..=1).flat_map(|i| (-1..=1).map(move |j| [i, j]))
}

/// Why an edit could not even be formed (an index out of range).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EditError {
    /// No crease with this index.
    #[error("there is no crease {0}")]
    NoCrease(usize),
    /// No control point with this index.
    #[error("crease {crease} has no control point {index}")]
    NoPoint {
        /// Crease index.
        crease: usize,
        /// Point index.
        index: usize,
    },
}

/// Adds a crease.
pub fn add_crease(p: &Pattern, crease: Crease) -> Pattern {
    let mut out = p.clone();
    out.creases.push(crease);
    out
}

/// Deletes crease `index`.
pub fn delete_crease(p: &Pattern, index: usize) -> Result<Pattern, EditError> {
    if index >= p.creases.len() {
        return Err(EditError::NoCrease(index));
    }
    let mut out = p.clone();
    out.creases.remove(index);
    Ok(out)
}

/// Flips crease `index` between mountain and valley.
pub fn toggle_assignment(p: &Pattern, index: usize) -> Result<Pattern, EditError> {
    let mut out = p.clone();
    let c = out
        .creases
        .get_mut(index)
        .ok_or(EditError::NoCrease(index))?;
    c.assignment = match c.assignment {
        Assignment::Mountain => Assignment::Valley,
        Assignment::Valley => Assignment::Mountain,
    };
    Ok(out)
}

/// The crease end points that coincide with end point `at` (within `tol`), periodic copies
/// included, with the lattice offset from `at` to them: moving the vertex moves all of them.
pub fn coincident_ends(p: &Pattern, at: DVec2, tol: f64) -> Vec<(PointRef, [i32; 2])> {
    let mut out = Vec::new();
    for (ci, c) in p.creases.iter().enumerate() {
        let last = last_index(&c.curve);
        for (k, q) in [(0, c.curve.start()), (last, c.curve.end())] {
            for off in neighbour_offsets() {
                if (q - (at + p.lattice.offset(off))).length() <= tol {
                    out.push((
                        PointRef {
                            crease: ci,
                            index: k,
                        },
                        off,
                    ));
                }
            }
        }
    }
    out.dedup();
    out
}

/// Moves control point `point` to `to`. An end point moves as a vertex: every crease end at
/// the same place (or at a periodic copy of it) moves with it by the same displacement, so
/// creases stay joined; with `alone` only this point moves.
pub fn move_point(
    p: &Pattern,
    point: PointRef,
    to: DVec2,
    alone: bool,
) -> Result<Pattern, EditError> {
    let c = p
        .creases
        .get(point.crease)
        .ok_or(EditError::NoCrease(point.crease))?;
    let pts = control_points(&c.curve);
    let from = *pts.get(point.index).ok_or(EditError::NoPoint {
        crease: point.crease,
        index: point.index,
    })?;
    let mut out = p.clone();
    if alone || !is_end(&c.curve, point.index) {
        set_control_point(&mut out.creases[point.crease].curve, point.index, to);
        return Ok(out);
    }
    let tol = 1e-9 * p.cell_scale();
    for (r, off) in coincident_ends(p, from, tol) {
        // The exact lattice translate of `to` for the copies, so periodic ends match bit for
        // bit.
        set_control_point(
            &mut out.creases[r.crease].curve,
            r.index,
            to + p.lattice.offset(off),
        );
    }
    Ok(out)
}

/// Replaces the lattice, mapping every crease point affinely (same lattice coordinates), so
/// the periodic matching of crease ends is kept.
pub fn set_lattice(p: &Pattern, lattice: Lattice) -> Pattern {
    let old = p.lattice;
    let map = |q: DVec2| lattice.from_lattice(old.to_lattice(q));
    let mut out = p.clone();
    out.lattice = lattice;
    for c in &mut out.creases {
        match &mut c.curve {
            CreaseCurve::Segment { from, to } => {
                *from = map(*from);
                *to = map(*to);
            }
            CreaseCurve::CubicBezier { points } => {
                for q in points.iter_mut() {
                    *q = map(*q);
                }
            }
            CreaseCurve::Polyline { points } => {
                for q in points.iter_mut() {
                    *q = map(*q);
                }
            }
        }
    }
    out
}

/// The lattice with vector `which` replaced by `to`.
pub fn lattice_with(l: &Lattice, which: LatticeVector, to: DVec2) -> Lattice {
    match which {
        LatticeVector::A => Lattice { a: to, b: l.b },
        LatticeVector::B => Lattice { a: l.a, b: to },
    }
}

/// A new crease from `from` to `to`: a segment, or a Bezier whose inner control points bow the
/// curve sideways by a fifth of its length.
pub fn new_crease(from: DVec2, to: DVec2, curved: bool, assignment: Assignment) -> Crease {
    let curve = if curved {
        let d = to - from;
        let side = d.perp() * 0.2;
        CreaseCurve::CubicBezier {
            points: [from, from + d / 3.0 + side, from + 2.0 * d / 3.0 + side, to],
        }
    } else {
        CreaseCurve::Segment { from, to }
    };
    Crease {
        id: None,
        stiffness: None,
        assignment,
        curve,
    }
}

/// The crease nearest `at` (periodic copies included) if within `radius` \[m\].
pub fn hit_crease(p: &Pattern, at: DVec2, radius: f64) -> Option<usize> {
    let mut best: Option<(f64, usize)> = None;
    for (i, c) in p.creases.iter().enumerate() {
        let pl = polyline(&c.curve, p.cell_scale());
        for off in neighbour_offsets() {
            let q = at - p.lattice.offset(off);
            for w in pl.windows(2) {
                let d = point_segment_distance(q, w[0], w[1]).0;
                if d <= radius && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, i));
                }
            }
        }
    }
    best.map(|(_, i)| i)
}

/// The control point nearest `at` within `radius` \[m\]: any point of the `selected` crease, or
/// an end point of any crease (the original, not a periodic copy).
pub fn hit_point(p: &Pattern, at: DVec2, radius: f64, selected: Option<usize>) -> Option<PointRef> {
    let mut best: Option<(f64, PointRef)> = None;
    for (ci, c) in p.creases.iter().enumerate() {
        for (k, q) in control_points(&c.curve).into_iter().enumerate() {
            if !(is_end(&c.curve, k) || selected == Some(ci)) {
                continue;
            }
            // Inner control points of the selected crease win ties over end points.
            let d = (q - at).length() - if is_end(&c.curve, k) { 0.0 } else { 1e-12 };
            if d <= radius && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((
                    d,
                    PointRef {
                        crease: ci,
                        index: k,
                    },
                ));
            }
        }
    }
    best.map(|(_, r)| r)
}

/// What a point snapped to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SnapKind {
    /// Not snapped.
    None,
    /// A crease end point (or its periodic copy).
    Vertex,
    /// A point on a straight crease piece.
    Crease,
    /// A point on the cell boundary; `matching` is the lattice-translated point on the opposite
    /// side, where a crease must continue.
    Boundary {
        /// The matching point on the opposite side \[m\].
        matching: DVec2,
    },
    /// A corner of the cell.
    Corner,
}

/// Snaps `at` to (in order of preference) a crease end point or its periodic copy, a corner of
/// the cell, a point where the boundary crosses a crease copy, a point of a straight crease, or
/// the boundary, within `radius` \[m\]. `exclude` is left out of the vertex candidates (the point
/// being dragged).
pub fn snap(p: &Pattern, at: DVec2, radius: f64, exclude: Option<PointRef>) -> (DVec2, SnapKind) {
    let l = p.lattice;
    // Vertices.
    let mut best: Option<(f64, DVec2)> = None;
    let moving: Vec<PointRef> = exclude
        .and_then(|e| {
            let c = p.creases.get(e.crease)?;
            let q = *control_points(&c.curve).get(e.index)?;
            Some(if is_end(&c.curve, e.index) {
                coincident_ends(p, q, 1e-9 * p.cell_scale())
                    .into_iter()
                    .map(|(r, _)| r)
                    .collect()
            } else {
                vec![e]
            })
        })
        .unwrap_or_default();
    for (ci, c) in p.creases.iter().enumerate() {
        let last = last_index(&c.curve);
        for (k, q) in [(0, c.curve.start()), (last, c.curve.end())] {
            if moving.contains(&PointRef {
                crease: ci,
                index: k,
            }) {
                continue;
            }
            for off in neighbour_offsets() {
                let v = q + l.offset(off);
                let d = (v - at).length();
                if d <= radius && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, v));
                }
            }
        }
    }
    if let Some((_, v)) = best {
        return (v, SnapKind::Vertex);
    }
    // Corners.
    for off in [[0, 0], [1, 0], [0, 1], [1, 1]] {
        let v = l.offset(off);
        if (v - at).length() <= radius {
            return (v, SnapKind::Corner);
        }
    }
    // Boundary sides: (start, direction, translate to the opposite side).
    let sides = [
        (DVec2::ZERO, l.a, l.b),
        (l.b, l.a, -l.b),
        (DVec2::ZERO, l.b, l.a),
        (l.a, l.b, -l.a),
    ];
    let on_side = |q: DVec2| -> Option<(f64, DVec2, DVec2)> {
        sides
            .iter()
            .filter_map(|&(o, d, opp)| {
                let (dist, t) = point_segment_distance(q, o, o + d);
                (dist <= radius && t > 0.0 && t < 1.0).then(|| (dist, o + t * d, opp))
            })
            .min_by(|x, y| x.0.total_cmp(&y.0))
    };
    // Boundary points on a straight crease (copy): exact intersections.
    let mut best_x: Option<(f64, DVec2)> = None;
    for (ci, c) in p.creases.iter().enumerate() {
        if exclude.is_some_and(|e| e.crease == ci) {
            continue;
        }
        if let CreaseCurve::Segment { .. } | CreaseCurve::Polyline { .. } = c.curve {
            let pts = control_points(&c.curve);
            for off in neighbour_offsets() {
                for w in pts.windows(2) {
                    let (q0, q1) = (w[0] + l.offset(off), w[1] + l.offset(off));
                    for &(o, d, _) in &sides {
                        if let Some((t, s)) =
                            crate::pattern::geometry::line_intersection(q0, q1, o, o + d)
                            && (0.0..=1.0).contains(&t)
                            && (0.0..=1.0).contains(&s)
                        {
                            let x = q0 + t * (q1 - q0);
                            let dist = (x - at).length();
                            if dist <= radius && best_x.is_none_or(|(bd, _)| dist < bd) {
                                best_x = Some((dist, x));
                            }
                        }
                    }
                }
            }
        }
    }
    if let Some((_, x)) = best_x {
        let matching = on_side(x).map_or(x, |(_, _, opp)| x + opp);
        return (x, SnapKind::Boundary { matching });
    }
    // Points of straight creases.
    let mut best_c: Option<(f64, DVec2)> = None;
    for (ci, c) in p.creases.iter().enumerate() {
        if exclude.is_some_and(|e| e.crease == ci) {
            continue;
        }
        if let CreaseCurve::Segment { .. } | CreaseCurve::Polyline { .. } = c.curve {
            let pts = control_points(&c.curve);
            for off in neighbour_offsets() {
                for w in pts.windows(2) {
                    let (q0, q1) = (w[0] + l.offset(off), w[1] + l.offset(off));
                    let (d, t) = point_segment_distance(at, q0, q1);
                    if d <= radius && best_c.is_none_or(|(bd, _)| d < bd) {
                        best_c = Some((d, q0 + t * (q1 - q0)));
                    }
                }
            }
        }
    }
    if let Some((_, q)) = best_c {
        return (q, SnapKind::Crease);
    }
    if let Some((_, q, opp)) = on_side(at) {
        return (q, SnapKind::Boundary { matching: q + opp });
    }
    (at, SnapKind::None)
}
