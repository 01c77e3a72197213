//! A finer lattice of a cut cell: the drawing's test of translations counts points that leave
//! the drawing, and a drawing whose edges leave creases out can fail it at its shortest
//! translations and pass it at longer ones, so the cell found is a supercell (of index 5 for
//! Huffman's waterbomb in Origami Simulator's examples). On the cut cell the creases are
//! periodic and there is no edge: a translation `t` is a symmetry when every crease point `p`
//! has a crease of its assignment within the tolerance of `p + t` (modulo the cell's lattice).
//! Such translations form a lattice that holds the cell's; its two shortest independent ones
//! span it.

use glam::DVec2;
use rustc_hash::FxHashMap;

use super::compare::is_sublattice;
use crate::pattern::geometry;
use crate::pattern::{Assignment, Crease, Lattice};

/// Crease points sampled at most this many per cell size (and at every curve's flattening
/// point).
const SAMPLES_PER_CELL: f64 = 300.0;

/// A crease segment: its ends and its assignment.
type Segment = (DVec2, DVec2, Assignment);

/// The creases of a periodic cell, for "is there a crease of this assignment within `tol` of
/// this point, modulo the lattice".
pub(crate) struct PeriodicCreases {
    lattice: Lattice,
    tol: f64,
    h: f64,
    /// Grid cells -> segments (ends, assignment), the cell's creases and their eight
    /// neighbouring translates.
    grid: FxHashMap<(i64, i64), Vec<Segment>>,
    /// Sample points on the cell's creases, with their assignments.
    samples: Vec<(DVec2, Assignment)>,
    /// Crease ends.
    vertices: Vec<DVec2>,
}

impl PeriodicCreases {
    /// The creases of a cell of `lattice` (cell-local coordinates), matched to `tol`.
    pub(crate) fn new(lattice: Lattice, creases: &[Crease], tol: f64) -> Self {
        let size = lattice.a.length().max(lattice.b.length());
        let h = (size / 100.0).max(4.0 * tol);
        let spacing = size / SAMPLES_PER_CELL;
        let mut grid: FxHashMap<(i64, i64), Vec<Segment>> = FxHashMap::default();
        let mut samples = Vec::new();
        let mut vertices = Vec::new();
        for c in creases {
            let (pts, _) = geometry::sample_curve_within(&c.curve, spacing, 0.1 * tol);
            vertices.push(pts[0]);
            vertices.push(*pts.last().unwrap_or(&pts[0]));
            for w in pts.windows(2) {
                let n = ((w[1] - w[0]).length() / spacing).ceil().max(1.0) as usize;
                for i in 0..n {
                    samples.push((w[0] + (w[1] - w[0]) * (i as f64 / n as f64), c.assignment));
                }
                for i in -1..=1 {
                    for j in -1..=1 {
                        let s = lattice.a * i as f64 + lattice.b * j as f64;
                        let (p, q) = (w[0] + s, w[1] + s);
                        let lo = ((p.min(q) - tol) / h).floor();
                        let hi = ((p.max(q) + tol) / h).floor();
                        for x in lo.x as i64..=hi.x as i64 {
                            for y in lo.y as i64..=hi.y as i64 {
                                grid.entry((x, y)).or_default().push((p, q, c.assignment));
                            }
                        }
                    }
                }
            }
            if let Some(&last) = pts.last() {
                samples.push((last, c.assignment));
            }
        }
        Self {
            lattice,
            tol,
            h,
            grid,
            samples,
            vertices,
        }
    }

    /// `p` moved into the cell (lattice coordinates in [0, 1)).
    fn wrap(&self, p: DVec2) -> DVec2 {
        self.lattice
            .from_lattice(geometry::reduce_uv(self.lattice.to_lattice(p)))
    }

    /// The distance from `q` to the nearest crease of assignment `asg` (modulo the lattice),
    /// if one is within the tolerance. A segment is in every grid cell its box grown by the
    /// tolerance touches, so `q`'s own cell holds every segment within the tolerance of it.
    fn near(&self, q: DVec2, asg: Assignment) -> Option<f64> {
        let q = self.wrap(q);
        let k = (q / self.h).floor();
        let mut best: Option<f64> = None;
        for &(a, b, s) in self
            .grid
            .get(&(k.x as i64, k.y as i64))
            .into_iter()
            .flatten()
        {
            if s != asg {
                continue;
            }
            let d = geometry::point_segment_distance(q, a, b).0;
            if d <= self.tol && best.is_none_or(|e| d < e) {
                best = Some(d);
            }
        }
        best
    }

    /// Whether `t` maps every crease point onto a crease of its assignment; the largest
    /// distance if so.
    pub(crate) fn test(&self, t: DVec2) -> Option<f64> {
        let mut worst: f64 = 0.0;
        for &(p, asg) in &self.samples {
            worst = worst.max(self.near(p + t, asg)?);
        }
        Some(worst)
    }

    /// The shortest of `t + i a + j b` (|i|, |j| <= 1).
    fn shortest_image(&self, t: DVec2) -> DVec2 {
        let mut best = t;
        for i in -1..=1 {
            for j in -1..=1 {
                let s = t + self.lattice.a * i as f64 + self.lattice.b * j as f64;
                if s.length() < best.length() {
                    best = s;
                }
            }
        }
        best
    }

    /// A lattice finer than the cell's whose translations are all symmetries of the creases:
    /// its two shortest independent translations among the differences of crease vertices
    /// (modulo the cell's lattice), if both are shorter than the cell's longer vector and the
    /// cell's vectors are integer combinations of them. The pair is Lagrange-Gauss reduced
    /// (every vector of the finer lattice is a symmetry when its generators are).
    pub(crate) fn finer_lattice(&self) -> Option<(Lattice, f64)> {
        let (a, b) = (self.lattice.a, self.lattice.b);
        let longest = a.length().max(b.length());
        let v0 = *self.vertices.first()?;
        let mut cands: Vec<DVec2> = self
            .vertices
            .iter()
            .map(|&p| self.shortest_image(self.wrap(p - v0)))
            .filter(|t| t.length() > 20.0 * self.tol && t.length() < longest - 4.0 * self.tol)
            .collect();
        cands.sort_by(|x, y| x.length().total_cmp(&y.length()));
        cands.dedup_by(|x, y| (*x - *y).length() <= self.tol || (*x + *y).length() <= self.tol);
        let mut found: Vec<(DVec2, f64)> = Vec::new();
        for t in cands {
            if let Some((t1, _)) = found.first()
                && t1.perp_dot(t).abs() <= 4.0 * self.tol * t.length()
            {
                continue;
            }
            if let Some(r) = self.test(t) {
                found.push((t, r));
                if found.len() == 2 {
                    break;
                }
            }
        }
        // With one finer direction, the cell's vector most nearly across it is the other.
        if found.len() == 1 {
            let t1 = found[0].0;
            let other = if t1.perp_dot(a).abs() >= t1.perp_dot(b).abs() {
                a
            } else {
                b
            };
            found.push((other, 0.0));
        }
        if found.len() < 2 {
            return None;
        }
        let (mut u, mut v) = (found[0].0, found[1].0);
        let mut residual = found[0].1.max(found[1].1);
        for _ in 0..16 {
            if u.length_squared() > v.length_squared() {
                std::mem::swap(&mut u, &mut v);
            }
            // Only a strict shortening (a 60 degree pair is already reduced).
            if u.dot(v).abs() <= 0.5 * u.length_squared() * (1.0 + 1e-9) {
                break;
            }
            v -= (u.dot(v) / u.length_squared()).round() * u;
            residual = residual.max(self.test(v)?);
        }
        if u.perp_dot(v) < 0.0 {
            v = -v;
        }
        let fine = Lattice { a: u, b: v };
        if fine.signed_area().abs() >= self.lattice.signed_area().abs() * (1.0 - 1e-6) {
            return None;
        }
        // The cell's vectors must be integer combinations of the finer ones.
        is_sublattice(&self.lattice, &fine, 4.0 * self.tol / longest).then_some((fine, residual))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pattern::CreaseCurve;

    fn crease(a: Assignment, from: [f64; 2], to: [f64; 2]) -> Crease {
        Crease {
            id: None,
            assignment: a,
            stiffness: None,
            curve: CreaseCurve::Segment {
                from: DVec2::from(from),
                to: DVec2::from(to),
            },
        }
    }

    fn square(l: f64) -> Lattice {
        Lattice {
            a: DVec2::new(l, 0.0),
            b: DVec2::new(0.0, l),
        }
    }

    /// Pleats x = 1, 3 (mountain) and x = 2, 4 (valley) in a 4 x 4 cell: the pattern repeats
    /// every 2 along x, so the finer lattice is (2, 0) with the cell's (0, 4) (the pleats
    /// repeat at every y too, but have no vertex along y to offer a shorter candidate).
    #[test]
    fn a_supercell_of_pleats_refines_to_the_pleat_period() {
        let (m, v) = (Assignment::Mountain, Assignment::Valley);
        let creases = [
            crease(m, [1.0, 0.0], [1.0, 4.0]),
            crease(v, [2.0, 0.0], [2.0, 4.0]),
            crease(m, [3.0, 0.0], [3.0, 4.0]),
            crease(v, [4.0, 0.0], [4.0, 4.0]),
        ];
        let p = PeriodicCreases::new(square(4.0), &creases, 1e-4);
        let (fine, residual) = p.finer_lattice().expect("a finer lattice");
        assert!(residual < 1e-12, "{residual:e}");
        assert!((fine.signed_area() - 8.0).abs() < 1e-9, "{fine:?}");
        assert!(
            fine.a.length().min(fine.b.length()) > 2.0 - 1e-9,
            "{fine:?}"
        );
        // Every vector of the finer lattice is a symmetry; one that mixes M and V is not.
        assert!(p.test(DVec2::new(2.0, 0.0)).is_some());
        assert!(p.test(DVec2::new(1.0, 0.0)).is_none());
        assert!(p.test(DVec2::new(2.0, 1.3)).is_some());
    }

    /// The same pleats alternating M, V, V, M: no translation shorter than the cell maps
    /// the assignments onto themselves.
    #[test]
    fn a_primitive_cell_has_no_finer_lattice() {
        let (m, v) = (Assignment::Mountain, Assignment::Valley);
        let creases = [
            crease(m, [1.0, 0.0], [1.0, 4.0]),
            crease(v, [2.0, 0.0], [2.0, 4.0]),
            crease(v, [3.0, 0.0], [3.0, 4.0]),
            crease(m, [4.0, 0.0], [4.0, 4.0]),
            // A zigzag so that y has vertices and its own period 4.
            crease(m, [0.2, 0.0], [0.5, 2.0]),
            crease(m, [0.5, 2.0], [0.2, 4.0]),
        ];
        let p = PeriodicCreases::new(square(4.0), &creases, 1e-4);
        assert!(p.finer_lattice().is_none());
    }

    /// A translation off by more than the tolerance is refused; within it, accepted with its
    /// distance.
    #[test]
    fn a_translation_is_a_symmetry_to_the_tolerance() {
        let m = Assignment::Mountain;
        let creases = [
            crease(m, [1.0, 0.0], [1.0, 4.0]),
            crease(m, [3.0, 0.0], [3.0, 4.0]),
        ];
        let p = PeriodicCreases::new(square(4.0), &creases, 1e-3);
        let r = p.test(DVec2::new(2.0 + 5e-4, 0.0)).unwrap();
        assert!((r - 5e-4).abs() < 1e-12, "{r:e}");
        assert!(p.test(DVec2::new(2.0 + 2e-3, 0.0)).is_none());
    }
}
