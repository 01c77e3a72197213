//! The symmetry a generator claims for its crease pattern, and a check that a claimed
//! operation maps the crease set onto itself modulo the lattice with M/V preserved.
//!
//! Only in-plane operations that keep M and V count (a mountain seen from +z stays a
//! mountain): rotations about a centre and (glide) reflections. By the paper's Sec. 6.1,
//! three- and six-fold rotation give isotropic, four-fold tetragonal, mirrors orthotropic
//! membrane and bending stiffness.

use std::fmt;

use glam::DVec2;

use super::ops::Affine;
use crate::pattern::geometry::{self, WrappedPiece};
use crate::pattern::{Assignment, Pattern};

/// One symmetry operation of a pattern, in pattern coordinates \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SymmetryOp {
    /// Rotation by 360/order degrees about `center`.
    Rotation {
        /// A rotation centre \[m\].
        center: DVec2,
        /// Rotation order n (2, 3, 4 or 6).
        order: u32,
    },
    /// Reflection in the line through `point` at `angle_deg` to the x axis, followed by a
    /// translation `glide` \[m\] along the line (zero for a plain mirror).
    Mirror {
        /// A point of the mirror line \[m\].
        point: DVec2,
        /// Direction of the line \[deg\], in [0, 180).
        angle_deg: f64,
        /// Glide along the line \[m\].
        glide: f64,
    },
}

impl SymmetryOp {
    /// The operation as an affine map.
    pub fn to_affine(&self) -> Affine {
        match *self {
            SymmetryOp::Rotation { center, order } => {
                Affine::rotation(center, std::f64::consts::TAU / order as f64)
            }
            SymmetryOp::Mirror {
                point,
                angle_deg,
                glide,
            } => Affine::mirror(point, angle_deg, glide),
        }
    }
}

/// The symmetry of a crease pattern: generators of its (M/V-preserving) symmetry group modulo
/// the lattice. At most one rotation (the highest order); mirror directions as recorded.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Symmetry {
    /// The generating operations.
    pub ops: Vec<SymmetryOp>,
}

impl Symmetry {
    /// No symmetry beyond the lattice translations.
    pub fn none() -> Self {
        Self::default()
    }

    /// Adds an n-fold rotation about `center`.
    pub fn rotation(mut self, center: DVec2, order: u32) -> Self {
        self.ops.push(SymmetryOp::Rotation { center, order });
        self
    }

    /// Adds a mirror (or, with `glide` != 0, a glide reflection).
    pub fn mirror(mut self, point: DVec2, angle_deg: f64, glide: f64) -> Self {
        self.ops.push(SymmetryOp::Mirror {
            point,
            angle_deg,
            glide,
        });
        self
    }

    /// Rotation order of the point group (1 when there is no rotation).
    pub fn rotation_order(&self) -> u32 {
        self.ops
            .iter()
            .filter_map(|o| match o {
                SymmetryOp::Rotation { order, .. } => Some(*order),
                _ => None,
            })
            .max()
            .unwrap_or(1)
    }

    /// Directions of the mirror (and glide) lines \[deg\].
    pub fn mirror_axes_deg(&self) -> Vec<f64> {
        self.ops
            .iter()
            .filter_map(|o| match o {
                SymmetryOp::Mirror { angle_deg, .. } => Some(*angle_deg),
                _ => None,
            })
            .collect()
    }

    /// The expected material symmetry of A and D (paper Sec. 6.1).
    pub fn material_class(&self) -> &'static str {
        match (self.rotation_order(), self.mirror_axes_deg().is_empty()) {
            (3 | 6, _) => "isotropic",
            (4, _) => "tetragonal",
            (_, false) => "orthotropic",
            _ => "anisotropic",
        }
    }
}

impl fmt::Display for Symmetry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.rotation_order() {
            1 => write!(f, "no rotation")?,
            n => write!(f, "{n}-fold rotation")?,
        }
        let m = self.mirror_axes_deg();
        if m.is_empty() {
            write!(f, ", no mirror")?;
        } else {
            let list: Vec<String> = m.iter().map(|a| format!("{a} deg")).collect();
            write!(f, ", mirrors at {}", list.join(", "))?;
        }
        write!(f, " ({})", self.material_class())
    }
}

/// The creases of a pattern as straight pieces wrapped into the cell (pattern coordinates),
/// with their assignment, for point-on-crease queries modulo the lattice.
struct WrappedCreases {
    pieces: Vec<(DVec2, DVec2, Assignment)>,
    /// Largest chord deviation of the sampled curves \[m\].
    dev: f64,
}

impl WrappedCreases {
    fn new(p: &Pattern, pieces_per_curve: usize) -> Self {
        let lat = &p.lattice;
        let mut pieces = Vec::new();
        let mut dev = 0.0f64;
        for c in &p.creases {
            let len = c.curve.length();
            let (pts, d) =
                geometry::sample_curve(&c.curve, len / pieces_per_curve as f64, pieces_per_curve);
            dev = dev.max(d);
            for WrappedPiece { p: a, q: b, .. } in geometry::wrap_polyline(lat, &pts) {
                pieces.push((lat.from_lattice(a), lat.from_lattice(b), c.assignment));
            }
        }
        Self { pieces, dev }
    }

    /// Distance from `x` (any point of the plane) to the nearest crease with `assignment`,
    /// modulo the lattice.
    fn distance(&self, p: &Pattern, x: DVec2, assignment: Assignment) -> f64 {
        let lat = &p.lattice;
        let uv = geometry::reduce_uv(lat.to_lattice(x));
        let mut best = f64::INFINITY;
        for i in -1..=1 {
            for j in -1..=1 {
                let y = lat.from_lattice(uv + DVec2::new(i as f64, j as f64));
                for &(a, b, asg) in &self.pieces {
                    if asg == assignment {
                        best = best.min(geometry::point_segment_distance(y, a, b).0);
                    }
                }
            }
        }
        best
    }
}

/// Checks that `op` maps every crease of `p` onto a crease of the same assignment modulo the
/// lattice: points sampled along each crease (64 per crease) are mapped and must lie within
/// `rel_tol` times the cell size (plus the sampling deviation of curves) of such a crease.
/// On failure returns the first offending crease and point.
pub fn check_op(p: &Pattern, op: &Affine, rel_tol: f64) -> Result<(), String> {
    let target = WrappedCreases::new(p, 512);
    let tol = rel_tol * p.cell_scale() + 2.0 * target.dev;
    for (i, c) in p.creases.iter().enumerate() {
        let len = c.curve.length();
        let (pts, _) = geometry::sample_curve(&c.curve, len / 64.0, 64);
        for x in pts {
            let y = op.apply(x);
            let d = target.distance(p, y, c.assignment);
            if d > tol {
                return Err(format!(
                    "{}: point ({:.6}, {:.6}) maps to ({:.6}, {:.6}), {:.3e} m from any {:?} crease (tolerance {:.1e} m)",
                    p.crease_ref(i),
                    x.x,
                    x.y,
                    y.x,
                    y.y,
                    d,
                    c.assignment,
                    tol
                ));
            }
        }
    }
    Ok(())
}

/// Checks every operation of `sym` on `p` (see [`check_op`]).
pub fn check_symmetry(p: &Pattern, sym: &Symmetry, rel_tol: f64) -> Result<(), String> {
    for op in &sym.ops {
        check_op(p, &op.to_affine(), rel_tol).map_err(|e| format!("{op:?}: {e}"))?;
    }
    Ok(())
}
