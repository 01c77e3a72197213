//! The square-twist grid shared by [`super::curved_squares`] and [`super::spiral_4`]: nodes on
//! a checkerboard (A at (s/2, 0), B at (3s/2, 0), lattice a = (s, -s), b = (s, s)), a square of
//! side `square` x s around each node, and straight pleat lines extending the square sides to
//! the neighbouring nodes' squares (the "#" pattern of a square-twist tessellation).
//!
//! M/V (the flat-foldable square-twist assignment with alternating handedness): square sides
//! M; at each corner of an A square the ray that continues the side arriving counter-clockwise
//! is M and the other one V. Seen from the B square at the other end, the same lines swap
//! roles, so the B twists turn the other way. Every corner is then a degree-4 vertex with three
//! M and one V (Maekawa), with right-angle sectors for straight creases (Kawasaki).
//!
//! Curvature: square sides (`side`) or pleat segments (`pleat`) become S-curves
//! ([`super::ops::s_curve`], in the same sense everywhere). Either keeps the four-fold rotation
//! about every node, and the chirality of the assignment leaves no mirror: tetragonal. At a
//! corner the two square sides are S-curves and the two rays straight, or the other way
//! round; the S turns both tangents of a pair by the same angle, so the sectors become
//! 90, 90 - phi, 90, 90 + phi and Kawasaki still holds for the tangents.

use std::f64::consts::FRAC_PI_2;

use glam::DVec2;

use super::ops::{Affine, crease, map_crease, s_curve};
use super::{Built, LibraryError, Params, Symmetry};
use crate::pattern::Assignment::{Mountain as M, Valley as V};
use crate::pattern::lattice::Lattice;

/// Builds the grid for node spacing `s`, square side ratio `r`, side and pleat sagittas (over
/// length).
pub(crate) fn build(
    p: &Params,
    s: f64,
    r: f64,
    side: f64,
    pleat: f64,
) -> Result<Built, LibraryError> {
    let e = 0.5 * r * s;
    let a = DVec2::new(0.5 * s, 0.0);
    let b = DVec2::new(1.5 * s, 0.0);
    // An S-curve strays up to about 0.29 s_param of its chord from it.
    if 0.29 * side * 2.0 * e > 0.4 * (s - 2.0 * e) || side > 0.2 || pleat > 0.2 {
        return Err(LibraryError::Incompatible {
            family: p.family().into(),
            message: format!(
                "curvature {side} / {pleat} too large for square = {r}: curved square sides would reach the neighbouring pleats (at most 0.2, and the sides' excursion below 0.4 of the gap)"
            ),
        });
    }
    let c = |node: DVec2, x: f64, y: f64| node + DVec2::new(x * e, y * e);
    let mut motif = Vec::new();
    for (node, name) in [(a, "a"), (b, "b")] {
        // Right side, upwards; outwards (+x) is to the right of travel.
        let side_crease = crease(
            format!("square-{name}"),
            M,
            s_curve(c(node, 1.0, -1.0), c(node, 1.0, 1.0), side),
        );
        for k in 0..4 {
            let f = Affine::rotation(node, k as f64 * FRAC_PI_2);
            let mut m = map_crease(&side_crease, &f);
            m.id = Some(format!("square-{name}-{k}"));
            motif.push(m);
        }
    }
    // The two rays at the A corner (e, e): up (continues the right side: M) to the B square
    // above, right (continues the top side backwards: V) to the B square on the right.
    let corner = c(a, 1.0, 1.0);
    let up_end = a + DVec2::new(e, s - e);
    let right_end = a + DVec2::new(s - e, e);
    let rays = [
        ("pleat-up", M, corner, up_end),
        ("pleat-right", V, corner, right_end),
    ];
    for k in 0..4 {
        let f = Affine::rotation(a, k as f64 * FRAC_PI_2);
        for (name, asg, p0, p1) in rays {
            let cr = crease(format!("{name}-{k}"), asg, s_curve(p0, p1, pleat));
            motif.push(map_crease(&cr, &f));
        }
    }
    Ok(Built {
        lattice: Lattice {
            a: DVec2::new(s, -s),
            b: DVec2::new(s, s),
        },
        creases: motif,
        symmetry: Symmetry::none().rotation(a, 4),
    })
}
