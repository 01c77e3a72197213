//! Symmetry of a crease pattern: plane isometries that map the crease set onto itself modulo
//! the lattice with M/V kept, the finite group they form modulo the lattice translations, and
//! their detection on any pattern (a file, an import).
//!
//! Only in-plane operations that keep M and V count (a mountain seen from +z stays a
//! mountain): rotations about a centre and (glide) reflections. By the paper's Sec. 6.1,
//! three- and six-fold rotation give isotropic, four-fold tetragonal, mirrors orthotropic
//! membrane and bending stiffness.
//!
//! A wallpaper group `G` holds the lattice translations `L`; what the mesher and the analysis
//! need is the finite quotient `G / L` (the point group with its glides), stored as one
//! representative `x -> m x + t` per coset with `t` reduced into the cell ([`SymmetryGroup`]).
//! Its order is at most 12 (p6m).
//!
//! Detection ([`detect`]): for every linear part `m` that maps the lattice onto itself
//! (rotations by 60, 90, 120, 180 degrees; reflections in lattice directions), a candidate
//! translation is `t = w - m v` for one crease end point `v` and every end point `w` of the
//! same valence (number of crease ends there); a candidate passes when it maps every end point
//! onto an end point of equal valence and then every crease onto a crease of the same
//! assignment: 64 points per crease within `rel_tol` times the cell size (plus the chord error
//! of the curve polylines, below 1e-9 of the cell) of such a crease. Patterns whose creases
//! have no end points in the cell interior other than their own continuations (straight
//! pleats wrapping the cell) are still found when their end points sit symmetrically, as the
//! generators write them; otherwise only what the end points show is found.

use std::collections::HashMap;
use std::fmt;

use glam::{DMat2, DVec2};

use super::geometry::{self, SegmentGrid};
use super::lattice::Lattice;
use super::{Assignment, Pattern};

/// Default relative tolerance of [`detect`] (of the cell size).
pub const DETECT_REL_TOL: f64 = 1e-6;

/// Tolerance on linear parts and lattice coordinates when comparing group elements.
const ELEMENT_TOL: f64 = 1e-9;

/// An affine map of the plane, p -> m p + t (an isometry when m is orthogonal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Affine {
    /// Linear part.
    pub m: DMat2,
    /// Translation \[m\].
    pub t: DVec2,
}

impl Affine {
    /// The identity.
    pub const IDENTITY: Affine = Affine {
        m: DMat2::IDENTITY,
        t: DVec2::ZERO,
    };

    /// Rotation by `angle` \[rad\] (counter-clockwise) about `center`.
    pub fn rotation(center: DVec2, angle: f64) -> Self {
        let m = DMat2::from_angle(angle);
        Affine {
            m,
            t: center - m * center,
        }
    }

    /// Reflection in the line through `point` at `angle_deg` to the x axis, followed by a
    /// translation of `glide` \[m\] along that line (a glide reflection when non-zero).
    pub fn mirror(point: DVec2, angle_deg: f64, glide: f64) -> Self {
        let th = angle_deg.to_radians();
        let (s, c) = (2.0 * th).sin_cos();
        let m = DMat2::from_cols(DVec2::new(c, s), DVec2::new(s, -c));
        let dir = DVec2::new(th.cos(), th.sin());
        Affine {
            m,
            t: point - m * point + glide * dir,
        }
    }

    /// Translation by `v`.
    pub fn translation(v: DVec2) -> Self {
        Affine {
            m: DMat2::IDENTITY,
            t: v,
        }
    }

    /// Shear x' = x + k (y - y0), y' = y.
    pub fn shear_x(k: f64, y0: f64) -> Self {
        Affine {
            m: DMat2::from_cols(DVec2::X, DVec2::new(k, 1.0)),
            t: DVec2::new(-k * y0, 0.0),
        }
    }

    /// The image of a point.
    pub fn apply(&self, p: DVec2) -> DVec2 {
        self.m * p + self.t
    }

    /// `self` after `first`: p -> self(first(p)).
    pub fn after(&self, first: &Affine) -> Affine {
        Affine {
            m: self.m * first.m,
            t: self.m * first.t + self.t,
        }
    }

    /// The inverse map.
    pub fn inverse(&self) -> Affine {
        let mi = self.m.inverse();
        Affine {
            m: mi,
            t: -(mi * self.t),
        }
    }

    /// Whether the map reverses orientation (a reflection or glide).
    pub fn reverses(&self) -> bool {
        self.m.determinant() < 0.0
    }
}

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

impl fmt::Display for SymmetryOp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SymmetryOp::Rotation { center, order } => write!(
                f,
                "{order}-fold rotation about ({:.6}, {:.6}) m",
                center.x, center.y
            ),
            SymmetryOp::Mirror {
                point,
                angle_deg,
                glide: 0.0,
            } => write!(
                f,
                "mirror at {angle_deg:.4} deg through ({:.6}, {:.6}) m",
                point.x, point.y
            ),
            SymmetryOp::Mirror {
                point,
                angle_deg,
                glide,
            } => write!(
                f,
                "glide mirror at {angle_deg:.4} deg through ({:.6}, {:.6}) m, glide {glide:.6} m",
                point.x, point.y
            ),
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

    /// Whether there is any operation beyond the lattice translations.
    pub fn is_trivial(&self) -> bool {
        self.ops.is_empty()
    }

    /// The group these operations generate modulo `lattice`.
    pub fn group(&self, lattice: &Lattice) -> Result<SymmetryGroup, SymmetryError> {
        let gens: Vec<Affine> = self.ops.iter().map(SymmetryOp::to_affine).collect();
        SymmetryGroup::generate(lattice, &gens)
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

/// Problems with a pattern's symmetry.
#[derive(Debug, thiserror::Error)]
pub enum SymmetryError {
    /// An operation's linear part does not map the lattice onto itself.
    #[error("the operation {op:?} does not map the lattice onto itself")]
    NotLatticeCompatible {
        /// The offending map.
        op: Affine,
    },
    /// The generated group has more than the 12 elements a wallpaper group can have modulo
    /// its lattice (operations that do not form a discrete group, or tolerance trouble).
    #[error("the operations generate more than {limit} elements modulo the lattice")]
    TooLarge {
        /// The largest order allowed.
        limit: usize,
    },
    /// An operation does not map a crease onto a crease of the same assignment.
    #[error(
        "{op}: {crease}: point ({:.6}, {:.6}) maps to ({:.6}, {:.6}), {distance:.3e} m from any {assignment:?} crease (tolerance {tolerance:.1e} m)",
        from.x, from.y, to.x, to.y
    )]
    CreaseNotMapped {
        /// The operation, described.
        op: String,
        /// The crease.
        crease: super::CreaseRef,
        /// A point of it \[m\].
        from: DVec2,
        /// Its image \[m\].
        to: DVec2,
        /// Distance from the image to the nearest crease of the same assignment \[m\].
        distance: f64,
        /// Its assignment.
        assignment: Assignment,
        /// The tolerance \[m\].
        tolerance: f64,
    },
}

/// The lattice coordinates of the linear part: `B^-1 m B` with `B = [a b]`; integer when `m`
/// maps the lattice onto itself.
fn lattice_matrix(lat: &Lattice, m: &DMat2) -> DMat2 {
    let b = DMat2::from_cols(lat.a, lat.b);
    b.inverse() * *m * b
}

/// Whether `m` maps the lattice onto itself (its lattice matrix is integer, determinant +-1).
pub fn preserves_lattice(lat: &Lattice, m: &DMat2) -> bool {
    let n = lattice_matrix(lat, m);
    let cols = [n.x_axis, n.y_axis];
    let integer = cols
        .iter()
        .all(|c| (c.x - c.x.round()).abs() < 1e-7 && (c.y - c.y.round()).abs() < 1e-7);
    integer && (n.determinant().abs() - 1.0).abs() < 1e-7
}

fn reduce01(x: f64) -> f64 {
    let f = x - x.floor();
    if !(ELEMENT_TOL..=1.0 - ELEMENT_TOL).contains(&f) {
        0.0
    } else {
        f
    }
}

fn near_integer(x: f64) -> bool {
    (x - x.round()).abs() < ELEMENT_TOL
}

/// The finite group `G / L` of a pattern's symmetries modulo the lattice translations: one
/// representative `x -> m x + t` per coset, `t` in the cell (lattice coordinates in [0, 1)),
/// the identity first. It may hold pure translations when the cell is not the pattern's
/// smallest period (a centred cell, as in the Huffman lens): they act on the torus like any
/// other element and say nothing about the material class.
#[derive(Clone, Debug, PartialEq)]
pub struct SymmetryGroup {
    /// The lattice.
    pub lattice: Lattice,
    /// The coset representatives; `elements[0]` is the identity.
    pub elements: Vec<Affine>,
}

impl SymmetryGroup {
    /// Most elements a wallpaper group has modulo its lattice (p6m).
    pub const MAX_ORDER: usize = 12;

    /// The trivial group (translations only).
    pub fn trivial(lattice: &Lattice) -> Self {
        Self {
            lattice: *lattice,
            elements: vec![Affine::IDENTITY],
        }
    }

    /// The group generated by `gens` modulo the lattice (closure under composition).
    pub fn generate(lattice: &Lattice, gens: &[Affine]) -> Result<Self, SymmetryError> {
        let mut g = Self::trivial(lattice);
        for op in gens {
            if !preserves_lattice(lattice, &op.m) {
                return Err(SymmetryError::NotLatticeCompatible { op: *op });
            }
        }
        let gens: Vec<Affine> = gens.iter().map(|o| g.reduce(o)).collect();
        let mut k = 0;
        while k < g.elements.len() {
            let e = g.elements[k];
            for s in &gens {
                let c = g.reduce(&s.after(&e));
                if g.index_of(&c).is_none() {
                    if g.elements.len() >= Self::MAX_ORDER {
                        return Err(SymmetryError::TooLarge {
                            limit: Self::MAX_ORDER,
                        });
                    }
                    g.elements.push(c);
                }
            }
            k += 1;
        }
        Ok(g)
    }

    /// Number of elements modulo the lattice.
    pub fn order(&self) -> usize {
        self.elements.len()
    }

    /// The representative of `op`'s coset: the translation reduced into the cell.
    pub fn reduce(&self, op: &Affine) -> Affine {
        let uv = self.lattice.to_lattice(op.t);
        Affine {
            m: op.m,
            t: self
                .lattice
                .from_lattice(DVec2::new(reduce01(uv.x), reduce01(uv.y))),
        }
    }

    /// Index of the element equal to `op` modulo the lattice.
    pub fn index_of(&self, op: &Affine) -> Option<usize> {
        self.elements.iter().position(|e| self.same(e, op))
    }

    /// Whether two maps are equal modulo a lattice translation.
    pub fn same(&self, x: &Affine, y: &Affine) -> bool {
        let dm = x.m - y.m;
        let close = [dm.x_axis, dm.y_axis]
            .iter()
            .all(|c| c.x.abs() < ELEMENT_TOL && c.y.abs() < ELEMENT_TOL);
        let d = self.lattice.to_lattice(x.t - y.t);
        close && near_integer(d.x) && near_integer(d.y)
    }

    /// The lattice offset `(i, j)` with `x = y + i a + j b` for two maps equal modulo the
    /// lattice (`x.t - y.t` rounded in lattice coordinates).
    pub fn offset_between(&self, x: &Affine, y: &Affine) -> [i32; 2] {
        let d = self.lattice.to_lattice(x.t - y.t);
        [d.x.round() as i32, d.y.round() as i32]
    }

    /// Rotation order of the point group (largest n with a rotation by 360/n degrees).
    pub fn rotation_order(&self) -> u32 {
        self.elements
            .iter()
            .filter(|e| !e.reverses())
            .map(|e| rotation_order_of(&e.m))
            .max()
            .unwrap_or(1)
    }

    /// The pure translations of the group other than the identity (non-empty when the cell
    /// is not the smallest period of the pattern) \[m\].
    pub fn translations(&self) -> Vec<DVec2> {
        self.elements[1..]
            .iter()
            .filter(|e| {
                let d = e.m - DMat2::IDENTITY;
                d.x_axis.length() < ELEMENT_TOL && d.y_axis.length() < ELEMENT_TOL
            })
            .map(|e| e.t)
            .collect()
    }

    /// Whether the group holds a reflection or glide reflection.
    pub fn has_mirror(&self) -> bool {
        self.elements.iter().any(Affine::reverses)
    }

    /// A non-identity element as an operation: a rotation by +360 / n as itself (`None` for
    /// rotations by negative angles, the inverses of those listed), a reflection with the
    /// smallest glide its coset allows; `None` for translations.
    pub fn describe(&self, e: &Affine) -> Option<SymmetryOp> {
        let lat = &self.lattice;
        if e.reverses() {
            // m = [[cos 2th, sin 2th], [sin 2th, -cos 2th]].
            let two_th = e.m.x_axis.y.atan2(e.m.x_axis.x);
            let mut th = 0.5 * two_th;
            if th < 0.0 {
                th += std::f64::consts::PI;
            }
            let d = DVec2::new(th.cos(), th.sin());
            let n = d.perp();
            // The representative with the smallest glide.
            let mut best: Option<(f64, DVec2)> = None;
            for i in -2..=2 {
                for j in -2..=2 {
                    let t = e.t + lat.offset([i, j]);
                    let g = t.dot(d);
                    let better = match best {
                        None => true,
                        Some((bg, _)) => g.abs() < bg.abs() - 1e-12 * lat.perimeter(),
                    };
                    if better {
                        best = Some((g, t));
                    }
                }
            }
            let (g, t) = best?;
            let point = 0.5 * t.dot(n) * n;
            let glide = if g.abs() < ELEMENT_TOL * lat.perimeter() {
                0.0
            } else {
                g
            };
            let mut angle_deg = th.to_degrees();
            if angle_deg >= 180.0 - 1e-9 {
                angle_deg -= 180.0;
            }
            // Tidy angles that are whole to round-off (0, 90, 60 ...).
            if (angle_deg - angle_deg.round()).abs() < 1e-9 {
                angle_deg = angle_deg.round();
            }
            Some(SymmetryOp::Mirror {
                point: self.wrap_point(point),
                angle_deg,
                glide,
            })
        } else {
            let order = rotation_order_of(&e.m);
            let angle = rotation_angle(&e.m);
            if order <= 1 || (angle - std::f64::consts::TAU / order as f64).abs() > 1e-6 {
                return None;
            }
            // (I - m) c = t.
            let c = (DMat2::IDENTITY - e.m).inverse() * e.t;
            Some(SymmetryOp::Rotation {
                center: self.wrap_point(c),
                order,
            })
        }
    }

    fn wrap_point(&self, p: DVec2) -> DVec2 {
        let uv = self.lattice.to_lattice(p);
        self.lattice
            .from_lattice(DVec2::new(reduce01(uv.x), reduce01(uv.y)))
    }

    /// Generators as a [`Symmetry`]: the rotation of the highest order (by +360/n degrees)
    /// and every reflection and glide reflection of the group.
    pub fn symmetry(&self) -> Symmetry {
        let mut s = Symmetry::none();
        let order = self.rotation_order();
        if order > 1 {
            let step = std::f64::consts::TAU / order as f64;
            let rot = self
                .elements
                .iter()
                .find(|e| !e.reverses() && (rotation_angle(&e.m) - step).abs() < 1e-6);
            if let Some(SymmetryOp::Rotation { center, order }) = rot.and_then(|e| self.describe(e))
            {
                s = s.rotation(center, order);
            }
        }
        for e in self.elements.iter().filter(|e| e.reverses()) {
            if let Some(SymmetryOp::Mirror {
                point,
                angle_deg,
                glide,
            }) = self.describe(e)
            {
                s = s.mirror(point, angle_deg, glide);
            }
        }
        s
    }
}

/// Counter-clockwise rotation angle of an orthogonal matrix with determinant +1, in (-pi, pi].
fn rotation_angle(m: &DMat2) -> f64 {
    m.x_axis.y.atan2(m.x_axis.x)
}

/// n for a rotation by 360 k / n degrees in lowest terms (1 for the identity).
fn rotation_order_of(m: &DMat2) -> u32 {
    let a = rotation_angle(m).abs();
    if a < 1e-9 {
        return 1;
    }
    for n in [2u32, 3, 4, 6] {
        let step = std::f64::consts::TAU / n as f64;
        let k = (a / step).round();
        if (a - k * step).abs() < 1e-7 && k >= 1.0 {
            let k = k as u32;
            return n / gcd(k, n);
        }
    }
    0
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// The creases of a pattern as straight pieces wrapped into the cell (pattern coordinates),
/// with their assignment, in a grid, for point-on-crease queries modulo the lattice.
struct CreaseIndex {
    pieces: Vec<(DVec2, DVec2, Assignment)>,
    grid: SegmentGrid,
    /// Largest chord deviation of the sampled curves \[m\].
    dev: f64,
}

impl CreaseIndex {
    fn new(p: &Pattern, pieces_per_curve: usize, tol: f64) -> Self {
        let lat = &p.lattice;
        let mut pieces = Vec::new();
        let mut dev = 0.0f64;
        for c in &p.creases {
            let len = c.curve.length();
            let (pts, d) =
                geometry::sample_curve(&c.curve, len / pieces_per_curve as f64, pieces_per_curve);
            dev = dev.max(d);
            for w in geometry::wrap_polyline(lat, &pts) {
                pieces.push((lat.from_lattice(w.p), lat.from_lattice(w.q), c.assignment));
            }
        }
        let segs: Vec<(DVec2, DVec2)> = pieces.iter().map(|&(a, b, _)| (a, b)).collect();
        let tols = vec![tol + 2.0 * dev; segs.len()];
        let grid = SegmentGrid::new(&segs, &tols);
        Self { pieces, grid, dev }
    }

    /// Distance from `x` (any point of the plane) to the nearest crease with `assignment`,
    /// modulo the lattice, when it is below the grid tolerance (else infinity or a larger
    /// value).
    fn distance(&self, lat: &Lattice, x: DVec2, assignment: Assignment) -> f64 {
        let uv = geometry::reduce_uv(lat.to_lattice(x));
        let mut best = f64::INFINITY;
        for i in -1..=1 {
            for j in -1..=1 {
                let y = lat.from_lattice(uv + DVec2::new(i as f64, j as f64));
                self.grid.near(y, |k| {
                    let (a, b, asg) = self.pieces[k];
                    if asg == assignment {
                        best = best.min(geometry::point_segment_distance(y, a, b).0);
                    }
                    true
                });
            }
        }
        best
    }
}

/// About `n` points along a curve: on the curve for a Bezier, spread over the pieces of a
/// segment or polyline in proportion to their length (their midpoints and ends included, so a
/// wrong assignment is seen away from the junctions, where creases of both kinds meet).
fn check_points(curve: &super::CreaseCurve, n: usize) -> Vec<DVec2> {
    let len = curve.length().max(f64::MIN_POSITIVE);
    let (pts, _) = geometry::sample_curve(curve, len / n as f64, n);
    if matches!(curve, super::CreaseCurve::CubicBezier { .. }) {
        return pts;
    }
    let mut out = vec![pts[0]];
    for w in pts.windows(2) {
        let k = ((n as f64 * (w[1] - w[0]).length() / len).ceil() as usize).clamp(2, 4 * n);
        for i in 1..=k {
            out.push(w[0] + (w[1] - w[0]) * (i as f64 / k as f64));
        }
    }
    out
}

/// A reusable checker of operations on one pattern.
pub struct SymmetryChecker<'p> {
    pattern: &'p Pattern,
    index: CreaseIndex,
    tol: f64,
    samples: Vec<Vec<DVec2>>,
}

impl<'p> SymmetryChecker<'p> {
    /// A checker with tolerance `rel_tol` times the cell size (plus the chord error of the
    /// crease polylines, 512 pieces per curve).
    pub fn new(pattern: &'p Pattern, rel_tol: f64) -> Self {
        let tol0 = rel_tol * pattern.cell_scale();
        let index = CreaseIndex::new(pattern, 512, tol0);
        let tol = tol0 + 2.0 * index.dev;
        let samples = pattern
            .creases
            .iter()
            .map(|c| check_points(&c.curve, 64))
            .collect();
        Self {
            pattern,
            index,
            tol,
            samples,
        }
    }

    /// The tolerance \[m\].
    pub fn tolerance(&self) -> f64 {
        self.tol
    }

    /// Quick rejection of a candidate: whether `op` maps every feature point onto some crease
    /// (of either assignment).
    fn maps_features(&self, feats: &[(DVec2, usize)], op: &Affine) -> bool {
        let lat = &self.pattern.lattice;
        feats.iter().all(|&(x, _)| {
            let y = op.apply(x);
            [Assignment::Mountain, Assignment::Valley]
                .iter()
                .any(|&a| self.index.distance(lat, y, a) <= self.tol)
        })
    }

    /// Checks that `op` maps every crease onto a crease of the same assignment modulo the
    /// lattice (64 points per crease).
    pub fn check(&self, op: &Affine) -> Result<(), SymmetryError> {
        self.check_onto(op, |a| a)
    }

    /// Checks that `op` maps every crease onto a crease of the opposite assignment modulo
    /// the lattice (an M/V-swapping operation, [`twin_operations`]).
    pub fn check_swapping(&self, op: &Affine) -> Result<(), SymmetryError> {
        self.check_onto(op, Assignment::opposite)
    }

    /// Checks that `op` maps every crease with assignment `a` onto one with `image(a)`.
    fn check_onto(
        &self,
        op: &Affine,
        image: impl Fn(Assignment) -> Assignment,
    ) -> Result<(), SymmetryError> {
        let p = self.pattern;
        for (i, c) in p.creases.iter().enumerate() {
            let assignment = image(c.assignment);
            for &x in &self.samples[i] {
                let y = op.apply(x);
                let d = self.index.distance(&p.lattice, y, assignment);
                if d > self.tol {
                    return Err(SymmetryError::CreaseNotMapped {
                        op: format!("{op:?}"),
                        crease: p.crease_ref(i),
                        from: x,
                        to: y,
                        distance: d,
                        assignment,
                        tolerance: self.tol,
                    });
                }
            }
        }
        Ok(())
    }
}

/// Checks that `op` maps every crease of `p` onto a crease of the same assignment modulo the
/// lattice: points sampled along each crease (64 per crease) are mapped and must lie within
/// `rel_tol` times the cell size (plus the sampling deviation of curves) of such a crease.
/// On failure returns the first offending crease and point.
pub fn check_op(p: &Pattern, op: &Affine, rel_tol: f64) -> Result<(), SymmetryError> {
    SymmetryChecker::new(p, rel_tol).check(op)
}

/// Checks every operation of `sym` on `p` (see [`check_op`]).
pub fn check_symmetry(p: &Pattern, sym: &Symmetry, rel_tol: f64) -> Result<(), SymmetryError> {
    let checker = SymmetryChecker::new(p, rel_tol);
    for op in &sym.ops {
        checker.check(&op.to_affine()).map_err(|e| match e {
            SymmetryError::CreaseNotMapped {
                crease,
                from,
                to,
                distance,
                assignment,
                tolerance,
                ..
            } => SymmetryError::CreaseNotMapped {
                op: op.to_string(),
                crease,
                from,
                to,
                distance,
                assignment,
                tolerance,
            },
            other => other,
        })?;
    }
    Ok(())
}

/// What [`detect`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Detected {
    /// The group modulo the lattice.
    pub group: SymmetryGroup,
    /// Its generators (highest rotation, every mirror and glide).
    pub symmetry: Symmetry,
    /// The absolute tolerance the creases were matched to \[m\].
    pub tolerance: f64,
    /// The relative tolerance asked for (of the cell size).
    pub rel_tol: f64,
}

/// Crease feature points reduced into the cell, merged within `tol`, with their degree in the
/// crease graph as far as the curves show it (1 per curve end, 2 per interior polyline
/// vertex; a crease passing through a point without a vertex there is not counted).
fn feature_points(p: &Pattern, tol: f64) -> Vec<(DVec2, usize)> {
    let lat = &p.lattice;
    let mut pts: Vec<(DVec2, usize)> = Vec::new();
    let add = |x: DVec2, deg: usize, pts: &mut Vec<(DVec2, usize)>| {
        let y = lat.from_lattice(geometry::reduce_uv(lat.to_lattice(x)));
        match pts
            .iter_mut()
            .find(|(q, _)| torus_distance(lat, *q, y) <= tol)
        {
            Some(e) => e.1 += deg,
            None => pts.push((y, deg)),
        }
    };
    for c in &p.creases {
        add(c.curve.start(), 1, &mut pts);
        add(c.curve.end(), 1, &mut pts);
        if let super::CreaseCurve::Polyline { points } = &c.curve {
            for &x in &points[1..points.len() - 1] {
                add(x, 2, &mut pts);
            }
        }
    }
    pts
}

/// Distance between two points modulo the lattice (over the nearest 3 x 3 copies).
pub fn torus_distance(lat: &Lattice, x: DVec2, y: DVec2) -> f64 {
    let d = lat.to_lattice(y - x);
    let r = DVec2::new(d.x - d.x.round(), d.y - d.y.round());
    let mut best = f64::INFINITY;
    for i in -1..=1 {
        for j in -1..=1 {
            let v = lat.from_lattice(r + DVec2::new(i as f64, j as f64));
            best = best.min(v.length());
        }
    }
    best
}

/// The feature to pin a candidate operation on: the one of the rarest degree other than 2 (a
/// junction, not a continuation).
fn pin_feature(feats: &[(DVec2, usize)]) -> Option<(DVec2, usize)> {
    feats
        .iter()
        .copied()
        .min_by_key(|&(_, d)| (d == 2, feats.iter().filter(|f| f.1 == d).count()))
}

/// Candidate linear parts that map the lattice onto itself: rotations by 60, 90, 120 and 180
/// degrees and reflections in the directions of short lattice vectors.
fn candidate_linear_parts(lat: &Lattice) -> Vec<DMat2> {
    let mut out: Vec<DMat2> = Vec::new();
    let push = |m: DMat2, out: &mut Vec<DMat2>| {
        if preserves_lattice(lat, &m)
            && !out.iter().any(|o| {
                let d = *o - m;
                d.x_axis.length() < 1e-9 && d.y_axis.length() < 1e-9
            })
        {
            out.push(m);
        }
    };
    for deg in [60.0f64, 90.0, 120.0, 180.0] {
        push(DMat2::from_angle(deg.to_radians()), &mut out);
    }
    for i in -3i32..=3 {
        for j in -3i32..=3 {
            if (i, j) == (0, 0) || gcd(i.unsigned_abs(), j.unsigned_abs()) != 1 {
                continue;
            }
            let v = lat.offset([i, j]);
            let th = v.y.atan2(v.x).to_degrees();
            push(Affine::mirror(DVec2::ZERO, th, 0.0).m, &mut out);
        }
    }
    out
}

/// Detects the pattern's symmetry group modulo the lattice (see the module docs for the
/// method). `rel_tol` is of the cell size ([`DETECT_REL_TOL`] is the default).
pub fn detect(p: &Pattern, rel_tol: f64) -> Detected {
    let lat = p.lattice;
    let checker = SymmetryChecker::new(p, rel_tol);
    let tol = checker.tolerance();
    let feats = feature_points(p, tol);
    let mut group = SymmetryGroup::trivial(&lat);
    let maps_features = |op: &Affine| checker.maps_features(&feats, op);
    let pin = pin_feature(&feats);
    let mut found: Vec<Affine> = Vec::new();
    if let Some((v, _)) = pin {
        let mut tried: HashMap<(i64, i64, i64, i64, i64, i64), ()> = HashMap::new();
        for m in candidate_linear_parts(&lat) {
            for &(w, _) in &feats {
                let op = group.reduce(&Affine { m, t: w - m * v });
                let key = {
                    let uv = lat.to_lattice(op.t);
                    let q = |x: f64| (x * 1e6).round() as i64;
                    (
                        q(m.x_axis.x),
                        q(m.x_axis.y),
                        q(m.y_axis.x),
                        q(m.y_axis.y),
                        q(uv.x),
                        q(uv.y),
                    )
                };
                if tried.insert(key, ()).is_some() {
                    continue;
                }
                if maps_features(&op) && checker.check(&op).is_ok() {
                    found.push(op);
                }
            }
        }
    }
    if let Ok(g) = SymmetryGroup::generate(&lat, &found) {
        // Keep the closure only where every element holds (it does for a true group).
        if g.elements.iter().all(|e| checker.check(e).is_ok()) {
            group = g;
        } else {
            group = SymmetryGroup::generate(&lat, &[]).unwrap_or(group);
        }
    }
    Detected {
        symmetry: group.symmetry(),
        group,
        tolerance: tol,
        rel_tol,
    }
}

/// The M/V-swapping operations of a pattern: plane isometries that map every crease onto a
/// crease of the opposite assignment modulo the lattice, one per linear part (what the twin's
/// K depends on: the analysis's mirror twins). Found as [`detect`] finds symmetries (a pinned
/// junction mapped onto every junction, for every lattice-preserving linear part and the
/// identity), checked with [`SymmetryChecker::check_swapping`]. Empty for most patterns; a
/// spiral whose creases alternate M and V around a six-fold geometry has the rotations by 60,
/// 180 and 300 degrees.
pub fn twin_operations(p: &Pattern, rel_tol: f64) -> Vec<Affine> {
    let lat = p.lattice;
    let checker = SymmetryChecker::new(p, rel_tol);
    let tol = checker.tolerance();
    let feats = feature_points(p, tol);
    let Some((v, _)) = pin_feature(&feats) else {
        return vec![];
    };
    // The identity (a translation may swap M and V), the detection's linear parts, and the
    // inverse rotations (the detection generates those from the group).
    let mut linear_parts = vec![DMat2::IDENTITY];
    for m in candidate_linear_parts(&lat) {
        linear_parts.push(m);
        let inverse = m.transpose();
        if m.determinant() > 0.0 && !(inverse - m).abs_diff_eq(DMat2::ZERO, ELEMENT_TOL) {
            linear_parts.push(inverse);
        }
    }
    let mut found: Vec<Affine> = Vec::new();
    for m in linear_parts {
        for &(w, _) in &feats {
            let op = Affine { m, t: w - m * v };
            if checker.maps_features(&feats, &op) && checker.check_swapping(&op).is_ok() {
                found.push(op);
                break;
            }
        }
    }
    found
}

#[cfg(test)]
mod tests;
