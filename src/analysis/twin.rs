//! Mirror twins: the second folded state of a pattern whose M/V assignment some in-plane
//! isometry swaps, and how its plate stiffness follows from the first's.
//!
//! Let `g(X) = Q X + t` map every mountain crease of the pattern onto a valley crease and back
//! ([`crate::pattern::symmetry::twin_operations`]), and let `Z` be the mirror `z -> -z`. If
//! `x(X)` is a folded state, so is
//!
//! ```text
//! x'(X) = Z Q x(g^-1 X)        (Q acting on the in-plane components)
//! ```
//!
//! with the same energy: `Z` turns every fold angle over (mountains become valleys) and `g`
//! puts each turned-over crease where a crease of the opposite assignment was, so x' keeps
//! every crease's assignment, and the energy is invariant under isometries and relabelling.
//! The facets still face up (Z Q maps an upward normal to an upward one up to the in-plane
//! turn), so x' is not the same sheet seen from below: it is a second fold of the same sheet.
//!
//! Its stiffness: strains map as tensors under Q, `E' = Q E Q^T` for the membrane strain and
//! the curvature alike (w' = w o Q^T), and Z turns the curvature over: with U the Voigt map of
//! `Q^T` (engineering shear), the energy `W = s^T K s / 2` is kept by
//!
//! ```text
//! A' = U^T A U,   B' = -U^T B U,   D' = U^T D U
//! ```
//!
//! (A twin of a cell whose K is invariant under Q differs only by the sign of B.) A fold picks
//! one of the two: both start along the same crease mode (its crease angles are invariant), and
//! on the path invariant under the twin map B = -B = 0, so a B that does not vanish says the
//! path left it, to whichever side round-off or the mesh pushed it. Comparing K between meshes
//! (the convergence study, the error estimate, the quality ladder) therefore compares each K
//! with the nearer of the other's two twins: the sign of B between two meshes is a branch, not
//! a discretization error.

use glam::{DMat2, DVec2};
use serde::Serialize;

use super::linalg::{M3, mul3, transpose3};
use crate::PlateStiffness;
use crate::pattern::Pattern;
use crate::pattern::symmetry::{Affine, DETECT_REL_TOL, twin_operations};

/// The M/V-swapping operations of a pattern (one per linear part) and what they do to K.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MirrorTwins {
    /// The operations (empty: the pattern's folds have no mirror twin).
    pub ops: Vec<Affine>,
}

/// A K compared with a reference through the nearer of its twins.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Aligned {
    /// K itself, or its twin when that is nearer to the reference.
    pub stiffness: PlateStiffness,
    /// Whether `stiffness` is the twin's.
    pub twin: bool,
}

/// Voigt map (engineering shear) of the tensor map `E -> Q E Q^T` on symmetric 2x2 tensors:
/// columns are the images of (1, 0, 0), (0, 1, 0), (0, 0, 1) = unit E11, E22, gamma12.
fn voigt_of(q: DMat2) -> M3 {
    let tensor = |m: usize| -> [[f64; 2]; 2] {
        match m {
            0 => [[1.0, 0.0], [0.0, 0.0]],
            1 => [[0.0, 0.0], [0.0, 1.0]],
            _ => [[0.0, 0.5], [0.5, 0.0]],
        }
    };
    let qm = [[q.x_axis.x, q.y_axis.x], [q.x_axis.y, q.y_axis.y]];
    let mut t = [[0.0; 3]; 3];
    for m in 0..3 {
        let e = tensor(m);
        let mut r = [[0.0; 2]; 2];
        for (i, ri) in r.iter_mut().enumerate() {
            for (j, rij) in ri.iter_mut().enumerate() {
                for (k, ek) in e.iter().enumerate() {
                    for (l, ekl) in ek.iter().enumerate() {
                        *rij += qm[i][k] * ekl * qm[j][l];
                    }
                }
            }
        }
        t[0][m] = r[0][0];
        t[1][m] = r[1][1];
        t[2][m] = 2.0 * r[0][1];
    }
    t
}

/// K of the mirror twin through an operation with linear part `q` (module doc):
/// A' = U^T A U, B' = -U^T B U, D' = U^T D U with U the Voigt map of `q^T`.
pub fn twin_stiffness(k: &PlateStiffness, q: DMat2) -> PlateStiffness {
    let u = voigt_of(q.transpose());
    let ut = transpose3(&u);
    let map = |c: &M3| mul3(&mul3(&ut, c), &u);
    let mut b = map(&k.b());
    for row in b.iter_mut() {
        for v in row.iter_mut() {
            *v = -*v;
        }
    }
    PlateStiffness::from_blocks(map(&k.a()), b, map(&k.d()))
}

impl MirrorTwins {
    /// The twins of `pattern` (detected at [`DETECT_REL_TOL`]).
    pub fn of(pattern: &Pattern) -> Self {
        Self {
            ops: twin_operations(pattern, DETECT_REL_TOL),
        }
    }

    /// Whether the pattern's folds come in twins.
    pub fn exist(&self) -> bool {
        !self.ops.is_empty()
    }

    /// `k` or one of its twins, whichever is nearest to `reference` in the block-scaled norm of
    /// the convergence study: |dA|^2 / |A|^2 + |dB|^2 / (|A| |D|) + |dD|^2 / |D|^2 (Frobenius,
    /// the reference's blocks).
    pub fn align(&self, k: &PlateStiffness, reference: &PlateStiffness) -> Aligned {
        let frobenius2 = |m: &M3| m.iter().flatten().map(|v| v * v).sum::<f64>();
        let diff = |x: &M3, y: &M3| {
            let mut d = *x;
            for (row, yr) in d.iter_mut().zip(y) {
                for (v, w) in row.iter_mut().zip(yr) {
                    *v -= w;
                }
            }
            d
        };
        let (na, nd) = (frobenius2(&reference.a()), frobenius2(&reference.d()));
        let distance = |c: &PlateStiffness| {
            frobenius2(&diff(&c.a(), &reference.a())) / na
                + frobenius2(&diff(&c.b(), &reference.b())) / (na * nd).sqrt()
                + frobenius2(&diff(&c.d(), &reference.d())) / nd
        };
        let mut best = Aligned {
            stiffness: *k,
            twin: false,
        };
        let mut best_d = distance(k);
        for op in &self.ops {
            let t = twin_stiffness(k, op.m);
            let d = distance(&t);
            if d < best_d {
                best = Aligned {
                    stiffness: t,
                    twin: true,
                };
                best_d = d;
            }
        }
        best
    }

    /// One line for reports; `None` without twins.
    pub fn summary(&self) -> Option<String> {
        let op = self.ops.first()?;
        Some(format!(
            "M/V-swapping {}: every fold has a mirror twin (z -> -z after it) of equal energy \
             whose B has the other sign; the sign of B is the branch's, meshes are compared \
             through the nearer twin",
            describe(op)
        ))
    }
}

/// "rotation by 60 deg about (x, y) m", "mirror at 30 deg through (x, y) m", "translation by
/// (x, y) m".
pub fn describe(op: &Affine) -> String {
    let m = op.m;
    if (m - DMat2::IDENTITY).abs_diff_eq(DMat2::ZERO, 1e-9) {
        return format!("translation by ({:.6}, {:.6}) m", op.t.x, op.t.y);
    }
    if m.determinant() > 0.0 {
        let angle = m.x_axis.y.atan2(m.x_axis.x);
        // The centre c solves c = m c + t.
        let c = (DMat2::IDENTITY - m).inverse() * op.t;
        format!(
            "rotation by {:.1} deg about ({:.6}, {:.6}) m",
            angle.to_degrees().rem_euclid(360.0),
            c.x,
            c.y
        )
    } else {
        let axis = 0.5 * m.x_axis.y.atan2(m.x_axis.x);
        let dir = DVec2::new(axis.cos(), axis.sin());
        format!(
            "{}mirror at {:.1} deg",
            if op.t.dot(dir).abs() > 1e-12 {
                "glide "
            } else {
                ""
            },
            axis.to_degrees().rem_euclid(180.0)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::symmetry::rotate_plate;

    /// An anisotropic K with every entry non-zero and a non-symmetric B.
    fn general_k() -> PlateStiffness {
        let a = [[9.0, 2.0, 0.7], [2.0, 5.0, -0.4], [0.7, -0.4, 3.0]];
        let b = [[0.3, -0.2, 0.11], [0.05, 0.4, -0.07], [0.13, 0.02, -0.25]];
        let d = [[0.9, 0.3, 0.05], [0.3, 0.6, -0.08], [0.05, -0.08, 0.2]];
        PlateStiffness::from_blocks(a, b, d)
    }

    fn max_diff(x: &PlateStiffness, y: &PlateStiffness) -> f64 {
        x.k.iter()
            .flatten()
            .zip(y.k.iter().flatten())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }

    fn negate_b(k: &PlateStiffness) -> PlateStiffness {
        let mut b = k.b();
        b.iter_mut().flatten().for_each(|v| *v = -*v);
        PlateStiffness::from_blocks(k.a(), b, k.d())
    }

    #[test]
    fn a_rotation_twin_is_the_turned_material_with_b_negated() {
        // Independent of this module's Voigt construction: the analysis's material rotation.
        let k = general_k();
        for deg in [60.0f64, 90.0, 180.0, 300.0] {
            let q = DMat2::from_angle(deg.to_radians());
            let want = negate_b(&rotate_plate(&k, deg));
            let got = twin_stiffness(&k, q);
            assert!(
                max_diff(&got, &want) < 1e-12,
                "{deg} deg: {}",
                max_diff(&got, &want)
            );
        }
    }

    #[test]
    fn the_twin_keeps_the_energy_of_the_mapped_strain() {
        // W(K, s) = W(K', s') with s' = (T eps, -T kappa), T the Voigt map of Q: for a
        // reflection as well as a rotation.
        let k = general_k();
        let s = [0.3, -0.7, 0.2, 1.1, 0.4, -0.9];
        let energy = |k: &PlateStiffness, s: &[f64; 6]| -> f64 {
            (0..6)
                .map(|i| (0..6).map(|j| s[i] * k.k[i][j] * s[j]).sum::<f64>())
                .sum::<f64>()
        };
        let mirror = Affine::mirror(DVec2::ZERO, 30.0, 0.0).m;
        for q in [DMat2::from_angle(1.0), mirror] {
            let t = voigt_of(q);
            let map = |v: &[f64]| -> [f64; 3] {
                let mut r = [0.0; 3];
                for (i, ri) in r.iter_mut().enumerate() {
                    *ri = (0..3).map(|j| t[i][j] * v[j]).sum();
                }
                r
            };
            let (e, c) = (map(&s[..3]), map(&s[3..]));
            let s2 = [e[0], e[1], e[2], -c[0], -c[1], -c[2]];
            let (w, w2) = (energy(&k, &s), energy(&twin_stiffness(&k, q), &s2));
            assert!((w - w2).abs() < 1e-12 * w.abs(), "{w} vs {w2}");
        }
    }

    #[test]
    fn align_picks_the_twin_only_when_it_is_nearer() {
        let k = general_k();
        let twins = MirrorTwins {
            ops: vec![Affine::rotation(DVec2::ZERO, std::f64::consts::PI)],
        };
        // 180 deg leaves every block of a plate alone: the twin is K with B negated.
        let twin = negate_b(&k);
        let a = twins.align(&twin, &k);
        assert!(a.twin && max_diff(&a.stiffness, &k) < 1e-12);
        let b = twins.align(&k, &k);
        assert!(!b.twin && max_diff(&b.stiffness, &k) == 0.0);
        // Without twins nothing changes.
        let none = MirrorTwins::default().align(&twin, &k);
        assert!(!none.twin && max_diff(&none.stiffness, &twin) == 0.0);
    }

    #[test]
    fn spiral_3_has_twins_and_the_tri_wing_has_none() {
        let load = |name: &str| {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("patterns")
                .join(format!("{name}.toml"));
            crate::pattern::Pattern::load(&path).expect("shipped pattern")
        };
        let spiral = MirrorTwins::of(&load("spiral-3"));
        let mut angles: Vec<i64> = spiral
            .ops
            .iter()
            .map(|op| op.m.x_axis.y.atan2(op.m.x_axis.x).to_degrees().round() as i64)
            .map(|d| d.rem_euclid(360))
            .collect();
        angles.sort();
        assert_eq!(angles, vec![60, 180, 300], "{:?}", spiral.ops);
        assert!(
            spiral
                .summary()
                .expect("a line")
                .contains("rotation by 60.0 deg")
        );
        assert!(!MirrorTwins::of(&load("mitani-tri-wing")).exist());
    }
}
