//! Unit-cell detection on a finite crease set, and cutting one periodic cell out of it.
//!
//! 1. The mountain and valley lines of a [`Drawing`] become straight and cubic pieces; end
//!    points closer than the tolerance are welded, ends on the middle of another straight
//!    crease split it there (T-junctions).
//! 2. The region the drawing covers: the convex hull of the creases (sheets often have plain
//!    margins inside their outline, so the outline is used only for its sides, below).
//! 3. Candidate translations are the differences between a crease vertex near the middle and
//!    every other vertex, shortest first. A candidate `t` is a symmetry when every crease
//!    point `p` (vertices, and points sampled along the creases) with `p` and `p + t` inside
//!    the region (away from its edge) has a crease of the same assignment within the
//!    tolerance of `p + t` (at most [`MISS_FRACTION`] may miss; when that finds fewer than two
//!    translations, a lenient pass allows [`LENIENT_MISS_FRACTION`] near the drawing's edge,
//!    for drawings whose edges leave creases out, and the report counts the misses). The first accepted `t` is the shortest translation, the next one
//!    not parallel to it the shortest independent one; in 2D they form a reduced basis.
//!    A drawing that holds a single period in a direction (a cell drawn once, or a strip)
//!    gets that direction from its outline: a side of a parallelogram outline whose crease
//!    ends match those on the opposite side.
//! 4. The lattice is refined by least squares over the matched vertex pairs.
//! 5. The cell's origin is put where no crease vertex is near its sides (the middle of the
//!    largest gap between the vertices' fractional lattice coordinates), inside the region.
//! 6. Every piece is clipped to the cell; each boundary crossing is paired with the one at
//!    the translated point on the opposite side, and both are snapped to their mean so that
//!    the periodic matching holds exactly; straight pieces that the cut split (or that the
//!    file drew as several collinear edges) are joined again into one crease. A crease that
//!    passes within the tolerance of a corner is put through it first.
//! 7. A detected cell is tested for shorter translations where its creases are periodic
//!    (`super::finer`), and cut again with them when they generate its lattice.

// FxHash: iteration order, and with it every tie broken in that order, is the same on every
// run (std's RandomState reseeds per process: the same drawing imported to different cells).
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};

use glam::DVec2;
use kurbo::{ParamCurve, ParamCurveNearest, Point};

use super::{Drawing, ExchangeError, LineKind};
use crate::pattern::geometry;
use crate::pattern::{Assignment, Crease, CreaseCurve, Lattice, MeshSettings, Pattern};

/// Default matching tolerance, relative to the size of the drawing.
pub const DEFAULT_TOLERANCE: f64 = 1e-4;

/// Smallest sine of a crease's angle with the cell side it crosses that the matching of
/// crossings divides by (the cut avoids sides along creases; this bounds what is left).
const MIN_CROSSING_SINE: f64 = 0.1;

/// Fraction of the compared points that may miss in the strict pass.
pub const MISS_FRACTION: f64 = 0.02;

/// Fraction of the compared points that may miss near the drawing's edge (within half the
/// translation of it) in the lenient pass, tried only when the strict one finds fewer than two
/// translations (a strip whose outer creases the drawing left out). Misses deeper inside still
/// count against [`MISS_FRACTION`].
pub const LENIENT_MISS_FRACTION: f64 = 0.1;

/// Candidate translations tried at most.
const MAX_CANDIDATES: usize = 4000;

/// Vertices a mesh of the imported cell aims at (as the pattern library does).
const TARGET_VERTICES: f64 = 1500.0;

/// A straight or cubic piece of a line (file or pattern coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Prim {
    Line(DVec2, DVec2),
    Cubic([DVec2; 4]),
}

impl Prim {
    pub(crate) fn start(&self) -> DVec2 {
        match self {
            Prim::Line(a, _) => *a,
            Prim::Cubic(p) => p[0],
        }
    }
    pub(crate) fn end(&self) -> DVec2 {
        match self {
            Prim::Line(_, b) => *b,
            Prim::Cubic(p) => p[3],
        }
    }
    /// The direction of the curve at its start (`end` 0, pointing into the curve) or its end
    /// (`end` 1, pointing out of it); for a Bezier with a retracted handle, the next control
    /// point that differs.
    pub(crate) fn end_direction(&self, end: usize) -> DVec2 {
        match (self, end) {
            (Prim::Line(a, b), _) => *b - *a,
            (Prim::Cubic(p), 0) => [p[1], p[2], p[3]]
                .iter()
                .map(|q| *q - p[0])
                .find(|d| *d != DVec2::ZERO)
                .unwrap_or(DVec2::ZERO),
            (Prim::Cubic(p), _) => [p[2], p[1], p[0]]
                .iter()
                .map(|q| p[3] - *q)
                .find(|d| *d != DVec2::ZERO)
                .unwrap_or(DVec2::ZERO),
        }
    }

    pub(crate) fn set_start(&mut self, x: DVec2) {
        match self {
            Prim::Line(a, _) => *a = x,
            Prim::Cubic(p) => {
                p[1] += x - p[0];
                p[0] = x;
            }
        }
    }
    pub(crate) fn set_end(&mut self, x: DVec2) {
        match self {
            Prim::Line(_, b) => *b = x,
            Prim::Cubic(p) => {
                p[2] += x - p[3];
                p[3] = x;
            }
        }
    }
    pub(crate) fn map(&self, f: impl Fn(DVec2) -> DVec2) -> Prim {
        match self {
            Prim::Line(a, b) => Prim::Line(f(*a), f(*b)),
            Prim::Cubic(p) => Prim::Cubic(p.map(f)),
        }
    }
    pub(crate) fn points(&self) -> Vec<DVec2> {
        match self {
            Prim::Line(a, b) => vec![*a, *b],
            Prim::Cubic(p) => p.to_vec(),
        }
    }
    pub(crate) fn bbox(&self) -> (DVec2, DVec2) {
        let p = self.points();
        let lo = p.iter().fold(DVec2::splat(f64::INFINITY), |m, x| m.min(*x));
        let hi = p
            .iter()
            .fold(DVec2::splat(f64::NEG_INFINITY), |m, x| m.max(*x));
        (lo, hi)
    }
    /// A polyline within `dev` of the piece.
    pub(crate) fn flatten(&self, dev: f64) -> Vec<DVec2> {
        match self {
            Prim::Line(a, b) => vec![*a, *b],
            Prim::Cubic(p) => {
                let c = CreaseCurve::CubicBezier { points: *p };
                let len = c.length();
                geometry::sample_curve_within(&c, len / 8.0, dev.max(1e-15 * len)).0
            }
        }
    }
}

#[derive(Clone, Debug)]
struct Elem {
    prim: Prim,
    asg: Assignment,
    /// Index of the drawing line it came from.
    line: usize,
}

/// A uniform grid over segments (or points) for "is there a crease within r of p".
struct Grid {
    h: f64,
    cells: HashMap<(i64, i64), Vec<usize>>,
    segs: Vec<(DVec2, DVec2, Assignment)>,
}

impl Grid {
    fn new(h: f64) -> Self {
        Grid {
            h,
            cells: HashMap::default(),
            segs: Vec::new(),
        }
    }
    fn key(&self, p: DVec2) -> (i64, i64) {
        ((p.x / self.h).floor() as i64, (p.y / self.h).floor() as i64)
    }
    fn add(&mut self, a: DVec2, b: DVec2, asg: Assignment) {
        let k = self.segs.len();
        self.segs.push((a, b, asg));
        let (lo, hi) = (self.key(a.min(b)), self.key(a.max(b)));
        for i in lo.0..=hi.0 {
            for j in lo.1..=hi.1 {
                self.cells.entry((i, j)).or_default().push(k);
            }
        }
    }
    /// Smallest distance from `p` to a segment of assignment `asg` (any when `None`), when one
    /// lies within `r` (r at most the grid spacing).
    fn near(&self, p: DVec2, asg: Option<Assignment>, r: f64) -> Option<f64> {
        let (lo, hi) = (self.key(p - r), self.key(p + r));
        let mut best: Option<f64> = None;
        for i in lo.0..=hi.0 {
            for j in lo.1..=hi.1 {
                let Some(list) = self.cells.get(&(i, j)) else {
                    continue;
                };
                for &k in list {
                    let (a, b, s) = self.segs[k];
                    if asg.is_some_and(|x| x != s) {
                        continue;
                    }
                    let d = geometry::point_segment_distance(p, a, b).0;
                    if d <= r && best.is_none_or(|x| d < x) {
                        best = Some(d);
                    }
                }
            }
        }
        best
    }
}

/// The area the drawing covers.
struct Region {
    polygon: Vec<DVec2>,
}

impl Region {
    fn contains(&self, p: DVec2, margin: f64) -> bool {
        let n = self.polygon.len();
        let mut inside = false;
        let mut dmin = f64::INFINITY;
        for i in 0..n {
            let (a, b) = (self.polygon[i], self.polygon[(i + 1) % n]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                inside = !inside;
            }
            dmin = dmin.min(geometry::point_segment_distance(p, a, b).0);
        }
        if margin >= 0.0 {
            inside && dmin > margin
        } else {
            inside || dmin <= -margin
        }
    }
    fn centroid(&self) -> DVec2 {
        let n = self.polygon.len();
        let (mut a, mut c) = (0.0, DVec2::ZERO);
        for i in 0..n {
            let (p, q) = (self.polygon[i], self.polygon[(i + 1) % n]);
            let w = p.perp_dot(q);
            a += w;
            c += w * (p + q);
        }
        if a.abs() < 1e-300 {
            self.polygon.iter().copied().sum::<DVec2>() / n as f64
        } else {
            c / (3.0 * a)
        }
    }
    /// The polygon without collinear vertices.
    fn simplified(&self, tol: f64) -> Vec<DVec2> {
        let mut p = self.polygon.clone();
        loop {
            let n = p.len();
            if n <= 3 {
                return p;
            }
            let mut removed = false;
            for i in 0..n {
                let (a, b, c) = (p[(i + n - 1) % n], p[i], p[(i + 1) % n]);
                if geometry::point_segment_distance(b, a, c).0 <= tol {
                    p.remove(i);
                    removed = true;
                    break;
                }
            }
            if !removed {
                return p;
            }
        }
    }
}

fn convex_hull(mut pts: Vec<DVec2>) -> Vec<DVec2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut lower: Vec<DVec2> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2
            && (lower[lower.len() - 1] - lower[lower.len() - 2])
                .perp_dot(p - lower[lower.len() - 2])
                <= 0.0
        {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<DVec2> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2
            && (upper[upper.len() - 1] - upper[upper.len() - 2])
                .perp_dot(p - upper[upper.len() - 2])
                <= 0.0
        {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// Chains boundary segments into closed polygons (by shared ends within `tol`); the one of
/// largest area.
fn outline(segs: &[(DVec2, DVec2)], tol: f64) -> Option<Vec<DVec2>> {
    let mut used = vec![false; segs.len()];
    let mut best: Option<(f64, Vec<DVec2>)> = None;
    for s0 in 0..segs.len() {
        if used[s0] {
            continue;
        }
        used[s0] = true;
        let mut poly = vec![segs[s0].0, segs[s0].1];
        let mut closed = false;
        loop {
            let last = *poly.last().unwrap();
            if poly.len() > 2 && (last - poly[0]).length() <= tol {
                poly.pop();
                closed = true;
                break;
            }
            let next = (0..segs.len()).find(|&k| {
                !used[k]
                    && ((segs[k].0 - last).length() <= tol || (segs[k].1 - last).length() <= tol)
            });
            let Some(k) = next else { break };
            used[k] = true;
            let (a, b) = segs[k];
            poly.push(if (a - last).length() <= tol { b } else { a });
        }
        if closed && poly.len() >= 3 {
            let n = poly.len();
            let a: f64 = (0..n)
                .map(|i| poly[i].perp_dot(poly[(i + 1) % n]))
                .sum::<f64>()
                .abs();
            if best.as_ref().is_none_or(|(b, _)| a > *b) {
                best = Some((a, poly));
            }
        }
    }
    best.map(|(_, p)| p)
}

/// A unit cell found in a drawing, in file units, with the cell at the origin.
#[derive(Clone, Debug)]
pub struct FoundCell {
    /// Lattice vectors (file units).
    pub lattice: Lattice,
    /// Where the cell's corner was in the drawing (file units).
    pub origin: DVec2,
    /// Largest distance between a crease point and the translated crease set, and of the
    /// snap at the cell boundary (file units).
    pub residual: f64,
    /// Crease points compared.
    pub points_compared: usize,
    /// Crease points whose translate met no crease (drawing edges that leave creases out).
    pub points_missed: usize,
    /// The cell's creases, cell corner at the origin (file units).
    pub creases: Vec<Crease>,
    /// Fold angles of the source lines of the cell's creases: (assignment, degrees, count).
    pub fold_angles: Vec<(Assignment, f64, usize)>,
    /// Which lattice vectors came from the outline (a single period drawn).
    pub from_outline: [bool; 2],
    /// The matching tolerance used (file units: the relative tolerance times the drawing's
    /// size).
    pub tolerance: f64,
}

/// The result of testing one translation.
#[derive(Clone, Copy, Debug, Default)]
struct Test {
    residual: f64,
    compared: usize,
    misses: usize,
}

struct Finder<'a> {
    d: &'a Drawing,
    tol: f64,
    margin: f64,
    elems: Vec<Elem>,
    region: Region,
    outline: Option<Vec<DVec2>>,
    grid: Grid,
    vgrid: Grid,
    /// Crease vertices with the assignment of one element ending there.
    vertices: Vec<(DVec2, Assignment)>,
    samples: Vec<(DVec2, Assignment)>,
    /// The element of each segment of `grid`.
    owner: Vec<usize>,
}

fn mean(v: &[DVec2]) -> DVec2 {
    v.iter().copied().sum::<DVec2>() / v.len() as f64
}

impl<'a> Finder<'a> {
    fn new(d: &'a Drawing, tol_rel: f64) -> Result<Self, ExchangeError> {
        let mut elems = Vec::new();
        let mut bsegs = Vec::new();
        let mut all_pts = Vec::new();
        for (i, l) in d.lines.iter().enumerate() {
            let pieces: Vec<Prim> = match &l.curve {
                CreaseCurve::Segment { from, to } => vec![Prim::Line(*from, *to)],
                CreaseCurve::CubicBezier { points } => vec![Prim::Cubic(*points)],
                CreaseCurve::Polyline { points } => points
                    .windows(2)
                    .filter(|w| w[0] != w[1])
                    .map(|w| Prim::Line(w[0], w[1]))
                    .collect(),
            };
            for p in pieces {
                all_pts.extend(p.points());
                match l.kind {
                    LineKind::Mountain | LineKind::Valley => elems.push(Elem {
                        prim: p,
                        asg: l.kind.assignment().unwrap(),
                        line: i,
                    }),
                    LineKind::Boundary => {
                        let f = p.flatten(1e-9 * (p.bbox().1 - p.bbox().0).length());
                        for w in f.windows(2) {
                            bsegs.push((w[0], w[1]));
                        }
                    }
                    _ => {}
                }
            }
        }
        let lo = all_pts
            .iter()
            .fold(DVec2::splat(f64::INFINITY), |m, p| m.min(*p));
        let hi = all_pts
            .iter()
            .fold(DVec2::splat(f64::NEG_INFINITY), |m, p| m.max(*p));
        // hypot: the squared length of a drawing scaled far down underflows to zero.
        let size = (hi - lo).x.hypot((hi - lo).y);
        // Products of lengths (areas, cross products) stay normal floats only within this.
        if !(1e-100..=1e100).contains(&size) {
            return Err(ExchangeError::Syntax {
                file: d.source.clone(),
                message: format!(
                    "the drawing's lines span {size:e} file units after its transforms and \
                     viewBox; foldmat computes with drawings of 1e-100 to 1e100 units: check \
                     the viewBox, the transforms and the coordinates"
                ),
            });
        }
        let tol = tol_rel * size;
        let mut f = Finder {
            d,
            tol,
            margin: 2.0 * tol,
            elems,
            region: Region { polygon: vec![] },
            outline: None,
            grid: Grid::new(1.0),
            vgrid: Grid::new(1.0),
            vertices: Vec::new(),
            samples: Vec::new(),
            owner: Vec::new(),
        };
        f.weld();
        f.drop_collapsed();
        f.split_t_junctions();
        f.split_crossings();
        f.dedup();
        f.outline = outline(&bsegs, tol);
        // The region compared is the creases' convex hull, not the outline: sheets often have
        // plain margins inside their outline.
        let polygon = {
            let mut pts = Vec::new();
            for e in &f.elems {
                pts.extend(e.prim.flatten(tol));
            }
            convex_hull(pts)
        };
        f.region = Region { polygon };
        f.index(size);
        Ok(f)
    }

    /// Welds crease ends closer than the tolerance to their mean.
    fn weld(&mut self) {
        let h = self.tol.max(f64::MIN_POSITIVE);
        let key = |p: DVec2| ((p.x / h).floor() as i64, (p.y / h).floor() as i64);
        let mut reps: Vec<(DVec2, Vec<(usize, bool)>)> = Vec::new();
        let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::default();
        for (k, e) in self.elems.iter().enumerate() {
            for (end, p) in [(false, e.prim.start()), (true, e.prim.end())] {
                let (ki, kj) = key(p);
                let mut found = None;
                'search: for i in ki.saturating_sub(1)..=ki.saturating_add(1) {
                    for j in kj.saturating_sub(1)..=kj.saturating_add(1) {
                        for &r in grid.get(&(i, j)).into_iter().flatten() {
                            if (reps[r].0 - p).length() <= self.tol {
                                found = Some(r);
                                break 'search;
                            }
                        }
                    }
                }
                match found {
                    Some(r) => reps[r].1.push((k, end)),
                    None => {
                        grid.entry((ki, kj)).or_default().push(reps.len());
                        reps.push((p, vec![(k, end)]));
                    }
                }
            }
        }
        // A piece no longer than the tolerance (a drawing tool's tiny join) joins the ends at
        // both of its ends into one point, whichever representative each end found.
        let mut parent: Vec<usize> = (0..reps.len()).collect();
        fn root(parent: &mut [usize], mut r: usize) -> usize {
            while parent[r] != r {
                parent[r] = parent[parent[r]];
                r = parent[r];
            }
            r
        }
        let mut rep_of = vec![[0usize; 2]; self.elems.len()];
        for (r, (_, members)) in reps.iter().enumerate() {
            for &(k, end) in members {
                rep_of[k][end as usize] = r;
            }
        }
        for (k, e) in self.elems.iter().enumerate() {
            let (lo, hi) = e.prim.bbox();
            if (hi - lo).length() <= self.tol {
                let (a, b) = (
                    root(&mut parent, rep_of[k][0]),
                    root(&mut parent, rep_of[k][1]),
                );
                parent[a] = b;
            }
        }
        let mut groups: Vec<Vec<(usize, bool)>> = vec![Vec::new(); reps.len()];
        for (r, (_, members)) in reps.into_iter().enumerate() {
            groups[root(&mut parent, r)].extend(members);
        }
        for members in groups.into_iter().filter(|g| !g.is_empty()) {
            let pts: Vec<DVec2> = members
                .iter()
                .map(|&(k, end)| {
                    if end {
                        self.elems[k].prim.end()
                    } else {
                        self.elems[k].prim.start()
                    }
                })
                .collect();
            let m = if pts.iter().all(|p| *p == pts[0]) {
                pts[0]
            } else {
                mean(&pts)
            };
            for (k, end) in members {
                if end {
                    self.elems[k].prim.set_end(m);
                } else {
                    self.elems[k].prim.set_start(m);
                }
            }
        }
    }

    /// Drops the pieces the weld collapsed to a point: drawing tools write tiny joins between
    /// curves (Illustrator's `v0.002` or `l0.002,0.002`, a thousandth of a pixel), whose two
    /// ends weld into one; the curves either side then meet at that point.
    ///
    /// Only a join is dropped: a collapsed piece where at least two other pieces end. A sliver
    /// at the drawing's edge (an export's clipped curve) stays what it was.
    fn drop_collapsed(&mut self) {
        let tol = self.tol;
        let collapsed = |e: &Elem| {
            let a = e.prim.start();
            e.prim.end() == a
                && e.prim
                    .points()
                    .iter()
                    .all(|p| (*p - a).length() <= 2.0 * tol)
        };
        let key = |p: DVec2| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits());
        let mut ends: HashMap<(u64, u64), usize> = HashMap::default();
        for e in self.elems.iter().filter(|e| !collapsed(e)) {
            for p in [e.prim.start(), e.prim.end()] {
                *ends.entry(key(p)).or_default() += 1;
            }
        }
        self.elems
            .retain(|e| !(collapsed(e) && ends.get(&key(e.prim.start())).is_some_and(|&n| n >= 2)));
    }

    /// Splits straight creases where another crease ends on their middle.
    fn split_t_junctions(&mut self) {
        let ends: Vec<DVec2> = self
            .elems
            .iter()
            .flat_map(|e| [e.prim.start(), e.prim.end()])
            .collect();
        let mut grid = Grid::new((self.tol * 1000.0).max(f64::MIN_POSITIVE));
        for p in &ends {
            grid.add(*p, *p, Assignment::Mountain);
        }
        let mut out = Vec::with_capacity(self.elems.len());
        for e in &self.elems {
            let Prim::Line(a, b) = e.prim else {
                out.push(e.clone());
                continue;
            };
            // Ends near the segment (the grid cells its box covers).
            let (lo, hi) = (grid.key(a.min(b) - self.tol), grid.key(a.max(b) + self.tol));
            let mut cuts: Vec<(f64, DVec2)> = Vec::new();
            if (hi.0 - lo.0 + 1) * (hi.1 - lo.1 + 1) <= 1_000_000 {
                for i in lo.0..=hi.0 {
                    for j in lo.1..=hi.1 {
                        for &k in grid.cells.get(&(i, j)).into_iter().flatten() {
                            let p = grid.segs[k].0;
                            let (d, t) = geometry::point_segment_distance(p, a, b);
                            let l = (b - a).length();
                            if d <= self.tol && t * l > self.tol && (1.0 - t) * l > self.tol {
                                cuts.push((t, p));
                            }
                        }
                    }
                }
            }
            cuts.sort_by(|x, y| x.0.total_cmp(&y.0));
            cuts.dedup_by(|x, y| x.1 == y.1);
            let mut prev = a;
            for (_, p) in cuts {
                out.push(Elem {
                    prim: Prim::Line(prev, p),
                    ..e.clone()
                });
                prev = p;
            }
            out.push(Elem {
                prim: Prim::Line(prev, b),
                ..e.clone()
            });
        }
        self.elems = out;
    }

    /// Splits straight creases where they cross each other, at one point per crossing: crossings
    /// closer than the tolerance (lines the file draws through a vertex, not quite at one
    /// point) and crossings near a crease end are merged into that point, so the mesher sees
    /// one vertex there, not a sliver.
    fn split_crossings(&mut self) {
        let lines: Vec<(usize, DVec2, DVec2)> = self
            .elems
            .iter()
            .enumerate()
            .filter_map(|(k, e)| match e.prim {
                Prim::Line(a, b) => Some((k, a, b)),
                _ => None,
            })
            .collect();
        if lines.len() < 2 {
            return;
        }
        let lo = lines
            .iter()
            .fold(DVec2::splat(f64::INFINITY), |m, l| m.min(l.1).min(l.2));
        let hi = lines
            .iter()
            .fold(DVec2::splat(f64::NEG_INFINITY), |m, l| m.max(l.1).max(l.2));
        let h = ((hi - lo).max_element() / 64.0)
            .max(4.0 * self.tol)
            .max(f64::MIN_POSITIVE);
        let key = |p: DVec2| ((p.x / h).floor() as i64, (p.y / h).floor() as i64);
        let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::default();
        for (i, l) in lines.iter().enumerate() {
            let (a, b) = (key(l.1.min(l.2)), key(l.1.max(l.2)));
            for x in a.0..=b.0 {
                for y in a.1..=b.1 {
                    cells.entry((x, y)).or_default().push(i);
                }
            }
        }
        // Points where lines cross, merged within the tolerance (and onto crease ends).
        let mut points: Vec<DVec2> = self
            .elems
            .iter()
            .flat_map(|e| [e.prim.start(), e.prim.end()])
            .collect();
        let mut pgrid: HashMap<(i64, i64), Vec<usize>> = HashMap::default();
        let pk = |p: DVec2| {
            (
                (p.x / self.tol.max(f64::MIN_POSITIVE)).floor() as i64,
                (p.y / self.tol.max(f64::MIN_POSITIVE)).floor() as i64,
            )
        };
        for (i, p) in points.iter().enumerate() {
            pgrid.entry(pk(*p)).or_default().push(i);
        }
        let mut cuts: Vec<Vec<usize>> = vec![Vec::new(); lines.len()];
        let mut seen = HashSet::default();
        for list in cells.values() {
            for (x, &i) in list.iter().enumerate() {
                for &j in &list[x + 1..] {
                    if !seen.insert((i.min(j), i.max(j))) {
                        continue;
                    }
                    let ((_, p0, p1), (_, q0, q1)) = (lines[i], lines[j]);
                    let Some((t, u)) = geometry::line_intersection(p0, p1, q0, q1) else {
                        continue;
                    };
                    if !(0.0..=1.0).contains(&t) || !(0.0..=1.0).contains(&u) {
                        continue;
                    }
                    let c = p0 + t * (p1 - p0);
                    // The merged point: an existing one within the tolerance, or a new one.
                    let (ki, kj) = pk(c);
                    let mut found = None;
                    'near: for a in ki.saturating_sub(1)..=ki.saturating_add(1) {
                        for b in kj.saturating_sub(1)..=kj.saturating_add(1) {
                            for &m in pgrid.get(&(a, b)).into_iter().flatten() {
                                if (points[m] - c).length() <= self.tol {
                                    found = Some(m);
                                    break 'near;
                                }
                            }
                        }
                    }
                    let m = found.unwrap_or_else(|| {
                        points.push(c);
                        pgrid.entry((ki, kj)).or_default().push(points.len() - 1);
                        points.len() - 1
                    });
                    cuts[i].push(m);
                    cuts[j].push(m);
                }
            }
        }
        let mut out: Vec<Elem> = Vec::with_capacity(self.elems.len());
        let mut is_line = vec![None; self.elems.len()];
        for (i, l) in lines.iter().enumerate() {
            is_line[l.0] = Some(i);
        }
        for (k, e) in self.elems.iter().enumerate() {
            let Some(i) = is_line[k] else {
                out.push(e.clone());
                continue;
            };
            let (_, a, b) = lines[i];
            let len = (b - a).length();
            let mut ts: Vec<(f64, DVec2)> = cuts[i]
                .iter()
                .map(|&m| points[m])
                .filter(|p| (*p - a).length() > self.tol && (*p - b).length() > self.tol)
                .map(|p| ((p - a).dot(b - a) / (len * len), p))
                .collect();
            ts.sort_by(|x, y| x.0.total_cmp(&y.0));
            ts.dedup_by(|x, y| x.1 == y.1);
            let mut prev = a;
            for (_, p) in ts {
                out.push(Elem {
                    prim: Prim::Line(prev, p),
                    ..e.clone()
                });
                prev = p;
            }
            out.push(Elem {
                prim: Prim::Line(prev, b),
                ..e.clone()
            });
        }
        self.elems = out;
    }

    /// Drops straight pieces drawn twice (same ends), keeping the first.
    fn dedup(&mut self) {
        let mut seen = HashSet::default();
        let key = |p: DVec2| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits());
        self.elems.retain(|e| match e.prim {
            Prim::Line(a, b) => {
                let (ka, kb) = (key(a), key(b));
                seen.insert(if ka < kb { (ka, kb) } else { (kb, ka) })
            }
            Prim::Cubic(_) => true,
        });
    }

    fn index(&mut self, size: f64) {
        let h = (size / 200.0).max(4.0 * self.tol).max(f64::MIN_POSITIVE);
        self.grid = Grid::new(h);
        self.vgrid = Grid::new(h);
        let spacing = size / 300.0;
        let mut vkeys = HashSet::default();
        for (k, e) in self.elems.iter().enumerate() {
            let f = e.prim.flatten(0.1 * self.tol);
            for w in f.windows(2) {
                self.grid.add(w[0], w[1], e.asg);
                self.owner.push(k);
                // Samples on the curve itself: the flattened points of a cubic lie on it.
                self.samples.push((w[0], e.asg));
                if let Prim::Line(..) = e.prim {
                    let n = ((w[1] - w[0]).length() / spacing).ceil().max(1.0) as usize;
                    for i in 1..n {
                        self.samples
                            .push((w[0] + (w[1] - w[0]) * (i as f64 / n as f64), e.asg));
                    }
                }
            }
            for p in [e.prim.start(), e.prim.end()] {
                self.samples.push((p, e.asg));
                if vkeys.insert(((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits())) {
                    self.vertices.push((p, e.asg));
                    self.vgrid.add(p, p, e.asg);
                }
            }
        }
        // A deterministic shuffle, so that a failing candidate fails early.
        let mix = |v: &mut Vec<(DVec2, Assignment)>| {
            let n = v.len();
            let mut s: u64 = 0x9E3779B97F4A7C15;
            for i in (1..n).rev() {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                v.swap(i, (s % (i as u64 + 1)) as usize);
            }
        };
        mix(&mut self.vertices);
        mix(&mut self.samples);
    }

    /// Does `t` map the creases onto themselves? `None` when it clearly does not.
    fn test(&self, t: DVec2, need_overlap: bool) -> Option<Test> {
        self.test_with(t, need_overlap, false)
    }

    fn test_with(&self, t: DVec2, need_overlap: bool, lenient: bool) -> Option<Test> {
        let miss = MISS_FRACTION;
        let mut soft = 0usize;
        let deep = t.length();
        let mut r = Test::default();
        // Vertices onto vertices first: cheap, and most wrong candidates fail at once.
        for &(p, _) in &self.vertices {
            let q = p + t;
            if !self.region.contains(q, self.margin) || !self.region.contains(p, self.margin) {
                continue;
            }
            r.compared += 1;
            match self.vgrid.near(q, None, self.tol) {
                Some(d) => r.residual = r.residual.max(d),
                None => {
                    if lenient && !self.region.contains(q, deep) {
                        soft += 1;
                        if soft as f64 > LENIENT_MISS_FRACTION * r.compared as f64 + 2.0 {
                            return None;
                        }
                        continue;
                    }
                    r.misses += 1;
                    if r.misses as f64 > miss * r.compared as f64 + 2.0 {
                        return None;
                    }
                }
            }
        }
        let vertex_compared = r.compared;
        // Crease points on the edge of the region count (a crease along it, as the outer
        // pleat of a strip); vertices there do not (a clipped crease ends there).
        for &(p, asg) in &self.samples {
            let q = p + t;
            if !self.region.contains(q, -self.tol) || !self.region.contains(p, -self.tol) {
                continue;
            }
            r.compared += 1;
            match self.grid.near(q, Some(asg), self.tol) {
                Some(d) => r.residual = r.residual.max(d),
                None => {
                    if lenient && !self.region.contains(q, deep) {
                        soft += 1;
                        if soft as f64 > LENIENT_MISS_FRACTION * r.compared as f64 + 2.0 {
                            return None;
                        }
                        continue;
                    }
                    r.misses += 1;
                    if r.misses as f64 > miss * r.compared as f64 + 2.0 {
                        return None;
                    }
                }
            }
        }
        if r.misses as f64 > miss * r.compared as f64 + 2.0 {
            return None;
        }
        r.misses += soft;
        // A translation that moves most of the drawing off itself proves little.
        if need_overlap && ((r.compared - vertex_compared) as f64) < 0.2 * self.samples.len() as f64
        {
            return None;
        }
        Some(r)
    }

    /// The largest distance from a crease point `p` (with `p` and `p + t` inside, 5 % of `t`
    /// from the edge) to the exact crease of its assignment nearest `p + t` (the test measures
    /// to flattened curves), and the number of points with none within twice the tolerance.
    fn exact_residual(&self, t: DVec2) -> (f64, usize) {
        let mut worst: f64 = 0.0;
        let mut misses = 0;
        // Away from the drawing's edge, where a crease the drawing left out would be taken for
        // a mismatch with a neighbour.
        let inset = 0.05 * t.length();
        for &(p, asg) in self.samples.iter() {
            let q = p + t;
            if !self.region.contains(q, inset) || !self.region.contains(p, inset) {
                continue;
            }
            let (lo, hi) = (self.grid.key(q - self.tol), self.grid.key(q + self.tol));
            let mut best = f64::INFINITY;
            for i in lo.0..=hi.0 {
                for j in lo.1..=hi.1 {
                    for &k in self.grid.cells.get(&(i, j)).into_iter().flatten() {
                        if self.grid.segs[k].2 != asg {
                            continue;
                        }
                        let d = match self.elems[self.owner[k]].prim {
                            Prim::Line(a, b) => geometry::point_segment_distance(q, a, b).0,
                            Prim::Cubic(c) => (nearest_on_cubic(&c, q) - q).length(),
                        };
                        best = best.min(d);
                    }
                }
            }
            if best <= 2.0 * self.tol {
                worst = worst.max(best);
            } else {
                misses += 1;
            }
        }
        (worst, misses)
    }

    /// The mean displacement between vertices matched by `t` (a least-squares refinement).
    fn refine(&self, t: DVec2) -> DVec2 {
        let mut acc = DVec2::ZERO;
        let mut n = 0usize;
        for &(p, _) in &self.vertices {
            let q = p + t;
            if !self.region.contains(q, self.margin) || !self.region.contains(p, self.margin) {
                continue;
            }
            // The nearest vertex to q.
            let (lo, hi) = (self.vgrid.key(q - self.tol), self.vgrid.key(q + self.tol));
            let mut best: Option<(f64, DVec2)> = None;
            for i in lo.0..=hi.0 {
                for j in lo.1..=hi.1 {
                    for &k in self.vgrid.cells.get(&(i, j)).into_iter().flatten() {
                        let w = self.vgrid.segs[k].0;
                        let dd = (w - q).length();
                        if dd <= self.tol && best.is_none_or(|b| dd < b.0) {
                            best = Some((dd, w));
                        }
                    }
                }
            }
            if let Some((_, w)) = best {
                acc += w - p;
                n += 1;
            }
        }
        if n == 0 { t } else { acc / n as f64 }
    }

    /// The shortest translations, shortest first (at most two, not parallel).
    fn detect(&self) -> (Vec<(DVec2, Test)>, String) {
        let c = self.region.centroid();
        // The reference vertex: the one nearest the middle (inside, if any is).
        let mut inner: Vec<&(DVec2, Assignment)> = self
            .vertices
            .iter()
            .filter(|(p, _)| self.region.contains(*p, self.margin))
            .collect();
        if inner.is_empty() {
            inner = self.vertices.iter().collect();
        }
        let Some(&&(v0, _)) = inner
            .iter()
            .min_by(|a, b| (a.0 - c).length().total_cmp(&(b.0 - c).length()))
        else {
            return (
                vec![],
                "no crease vertex lies inside the area the creases span (too few creases to repeat)".into(),
            );
        };
        let mut cands: Vec<DVec2> = self
            .vertices
            .iter()
            .map(|(p, _)| *p - v0)
            .filter(|t| t.length() > 20.0 * self.tol)
            .collect();
        cands.sort_by(|a, b| a.length().total_cmp(&b.length()));
        cands.truncate(MAX_CANDIDATES);
        let mut found: Vec<(DVec2, Test)> = Vec::new();
        let mut tried = 0;
        for lenient in [false, true] {
            if found.len() >= 2 {
                break;
            }
            found.clear();
            tried += self.scan(&cands, lenient, &mut found);
        }
        let detail = format!(
            "{} translation(s) found among {tried} candidates (vertex differences from the vertex nearest the middle)",
            found.len()
        );
        (found, detail)
    }

    /// Tests candidates in order; returns how many were tried.
    fn scan(&self, cands: &[DVec2], lenient: bool, found: &mut Vec<(DVec2, Test)>) -> usize {
        let mut tried = 0;
        for &t in cands {
            if let Some((t1, _)) = found.first() {
                let par = t1.perp_dot(t).abs() <= 4.0 * self.tol * t.length();
                if par {
                    continue;
                }
            }
            tried += 1;
            if let Some(r) = self.test_with(t, true, lenient) {
                found.push((t, r));
                if found.len() == 2 {
                    break;
                }
            }
        }
        tried
    }

    /// A side of a parallelogram outline whose crease ends match those on the opposite side.
    fn outline_sides(&self) -> Vec<(DVec2, DVec2, Test)> {
        let Some(outline) = &self.outline else {
            return vec![];
        };
        let poly = Region {
            polygon: outline.clone(),
        }
        .simplified(self.tol);
        if poly.len() != 4 {
            return vec![];
        }
        let mut out = Vec::new();
        for k in 0..2 {
            // Sides k -> k+1 and k+3 -> k+2 are opposite; the translation is their offset.
            let (c0, c1, c3) = (poly[k], poly[k + 1], poly[(k + 3) % 4]);
            let t = c3 - c0;
            let on = |p: DVec2, a: DVec2, b: DVec2| {
                geometry::point_segment_distance(p, a, b).0 <= self.tol
            };
            let mut r = Test::default();
            let mut ok = true;
            let mut pairs = Vec::new();
            let corners = [c0, c1, c1 + t, c3];
            let near = |w: DVec2, q: DVec2| (w - q).length() <= self.tol;
            for &(p, asg) in &self.vertices {
                // The four corners are one point of the tiling: a crease end at one continues
                // at any other.
                if corners.iter().any(|&c| near(p, c)) {
                    r.compared += 1;
                    let hit = self.vertices.iter().any(|&(w, a)| {
                        a == asg && !near(w, p) && corners.iter().any(|&c| near(w, c))
                    });
                    ok &= hit;
                    continue;
                }
                for (from, s) in [(on(p, c0, c1), 1.0), (on(p, c3, c3 + (c1 - c0)), -1.0)] {
                    if !from {
                        continue;
                    }
                    let q = p + s * t;
                    r.compared += 1;
                    let hit = self
                        .vertices
                        .iter()
                        .filter(|(w, a)| *a == asg && near(*w, q))
                        .map(|(w, _)| *w)
                        .next();
                    match hit {
                        Some(w) => {
                            r.residual = r.residual.max((w - q).length());
                            pairs.push(s * (w - p));
                        }
                        None => ok = false,
                    }
                }
            }
            if ok && r.compared > 0 {
                let t = if pairs.is_empty() { t } else { mean(&pairs) };
                out.push((c0, t, r));
            }
        }
        out
    }
}

/// The lattice with components below 1e-12 of their vector's length set to 0: a drawing's
/// square cell comes out as (1, 0), (0, 1), not (1, -3.7e-19), and no component is a negated
/// zero (written as -0.0 otherwise). The change is far below any matching tolerance.
fn tidy_lattice(l: Lattice) -> Lattice {
    let tidy = |v: DVec2| {
        let small = 1e-12 * v.length();
        let c = |x: f64| if x.abs() <= small { 0.0 } else { x };
        DVec2::new(c(v.x), c(v.y))
    };
    Lattice {
        a: tidy(l.a),
        b: tidy(l.b),
    }
}

/// Fractional part in [0, 1).
fn frac(x: f64) -> f64 {
    let f = x - x.floor();
    if f >= 1.0 { 0.0 } else { f }
}

/// Midpoints of the largest gaps between fractional values (circular), largest first, with
/// the gap widths.
fn gaps(values: &[f64], count: usize) -> Vec<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().map(|x| frac(*x)).collect();
    v.sort_by(|a, b| a.total_cmp(b));
    v.dedup();
    if v.is_empty() {
        return vec![(0.5, 1.0)];
    }
    let n = v.len();
    let mut g: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let (a, b) = (v[i], if i + 1 < n { v[i + 1] } else { v[0] + 1.0 });
            (frac(0.5 * (a + b)), b - a)
        })
        .collect();
    g.sort_by(|a, b| b.1.total_cmp(&a.1));
    g.truncate(count);
    g
}

/// Parameters in (0, 1) where the cubic with control values `p` equals `c`.
fn cubic_roots(p: [f64; 4], c: f64) -> Vec<f64> {
    let c0 = p[0] - c;
    let c1 = 3.0 * (p[1] - p[0]);
    let c2 = 3.0 * (p[0] - 2.0 * p[1] + p[2]);
    let c3 = p[3] - p[0] + 3.0 * (p[1] - p[2]);
    kurbo::common::solve_cubic(c0, c1, c2, c3)
        .into_iter()
        .filter(|t| *t > 1e-12 && *t < 1.0 - 1e-12)
        .collect()
}

/// The parts of `prim` inside the parallelogram `[0, hi.x] x [0, hi.y]` of lattice coordinates
/// of `lat` (pieces along its sides are dropped), ends on the sides exact.
pub(crate) fn clip_prim(prim: &Prim, lat: &Lattice, hi: DVec2) -> Vec<Prim> {
    let ctrl: Vec<DVec2> = prim.points().iter().map(|p| lat.to_lattice(*p)).collect();
    let mut ts: Vec<f64> = vec![0.0, 1.0];
    for axis in 0..2 {
        for c in [0.0, hi[axis]] {
            match prim {
                Prim::Line(..) => {
                    let (a, b) = (ctrl[0][axis], ctrl[1][axis]);
                    if a != b {
                        let t = (c - a) / (b - a);
                        if t > 1e-12 && t < 1.0 - 1e-12 {
                            ts.push(t);
                        }
                    }
                }
                Prim::Cubic(_) => ts.extend(cubic_roots(
                    [ctrl[0][axis], ctrl[1][axis], ctrl[2][axis], ctrl[3][axis]],
                    c,
                )),
            }
        }
    }
    ts.sort_by(|a, b| a.total_cmp(b));
    ts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let eps = 1e-12 * hi.max_element();
    let snap = |x: DVec2| -> DVec2 {
        let mut u = lat.to_lattice(x);
        for axis in 0..2 {
            for c in [0.0, hi[axis]] {
                if (u[axis] - c).abs() <= 1e-9 {
                    u[axis] = c;
                }
            }
        }
        lat.from_lattice(u)
    };
    let mut out = Vec::new();
    for w in ts.windows(2) {
        let mut piece = match prim {
            Prim::Line(a, b) => Prim::Line(*a + w[0] * (*b - *a), *a + w[1] * (*b - *a)),
            Prim::Cubic(p) => {
                let s = geometry::cubic(p).subsegment(w[0]..w[1]);
                let v = |q: Point| DVec2::new(q.x, q.y);
                Prim::Cubic([v(s.p0), v(s.p1), v(s.p2), v(s.p3)])
            }
        };
        let mid = match piece {
            Prim::Line(a, b) => lat.to_lattice(0.5 * (a + b)),
            Prim::Cubic(p) => {
                let q = geometry::cubic(&p).eval(0.5);
                lat.to_lattice(DVec2::new(q.x, q.y))
            }
        };
        if !(mid.x > eps && mid.x < hi.x - eps && mid.y > eps && mid.y < hi.y - eps) {
            continue;
        }
        if w[0] == 0.0 {
            piece.set_start(prim.start());
        }
        if w[1] == 1.0 {
            piece.set_end(prim.end());
        }
        let (a, b) = (snap(piece.start()), snap(piece.end()));
        piece.set_start(a);
        piece.set_end(b);
        out.push(piece);
    }
    out
}

/// A piece of crease clipped into the cell (lattice coordinates relative to the cell corner
/// in `uv`, pattern coordinates in `prim`), with the side each end lies on.
#[derive(Clone, Debug)]
struct Piece {
    prim: Prim,
    asg: Assignment,
    line: usize,
    /// Side of each end: 0 u = 0, 1 u = 1, 2 v = 0, 3 v = 1, or none (inside).
    side: [Option<u8>; 2],
}

/// Finds the unit cell of a drawing (file units) and cuts it. `given`: a lattice to use instead
/// of detecting one (checked against the creases); `tol_rel`: the matching tolerance relative
/// to the drawing's size.
pub fn find_cell(
    d: &Drawing,
    given: Option<Lattice>,
    tol_rel: f64,
) -> Result<FoundCell, ExchangeError> {
    if !(tol_rel.is_finite() && tol_rel > 0.0 && tol_rel < 0.1) {
        return Err(ExchangeError::Option {
            option: "--tolerance".into(),
            message: format!("must lie in (0, 0.1), got {tol_rel}"),
        });
    }
    let f = Finder::new(d, tol_rel)?;
    let file = d.source.clone();
    let mut residual: f64 = 0.0;
    let mut compared = 0usize;
    let mut missed = 0usize;
    let mut from_outline = [false; 2];
    let mut fixed_origin: [Option<f64>; 2] = [None, None];
    let lattice = match given {
        Some(l) => {
            if !(l.signed_area().abs() > 0.0) {
                return Err(ExchangeError::Option {
                    option: "--lattice".into(),
                    message: "a and b are parallel or zero".into(),
                });
            }
            for t in [l.a, l.b] {
                match f.test(t, false) {
                    Some(r) => {
                        let (res, m) = f.exact_residual(t);
                        residual = residual.max(res);
                        missed += m;
                        compared += r.compared;
                    }
                    None => {
                        return Err(ExchangeError::LatticeMismatch {
                            file,
                            lattice: format!("{},{},{},{}", l.a.x, l.a.y, l.b.x, l.b.y),
                            detail: format!(
                                "translating by ({}, {}) moves crease points more than the tolerance {:.3e} off the creases of the same assignment",
                                t.x, t.y, f.tol
                            ),
                        });
                    }
                }
            }
            let l = if l.signed_area() < 0.0 {
                Lattice { a: l.b, b: l.a }
            } else {
                l
            };
            // A cell drawn once: its outline fixes where the cell is.
            for (c0, t, _) in f.outline_sides() {
                for (k, v) in [l.a, l.b].iter().enumerate() {
                    if (*v - t).length() <= 4.0 * f.tol {
                        fixed_origin[k] = Some(l.to_lattice(c0)[k]);
                        from_outline[k] = true;
                    } else if (*v + t).length() <= 4.0 * f.tol {
                        fixed_origin[k] = Some(l.to_lattice(c0)[k] - 1.0);
                        from_outline[k] = true;
                    }
                }
            }
            l
        }
        None => {
            let (found, detail) = f.detect();
            let mut ts: Vec<(DVec2, bool, Option<DVec2>)> = Vec::new();
            for (t, r) in &found {
                let t = f.refine(*t);
                let (res, m) = f.exact_residual(t);
                residual = residual.max(res);
                missed += m;
                compared += r.compared;
                ts.push((t, false, None));
            }
            if ts.len() < 2 {
                for (c0, t, r) in f.outline_sides() {
                    if ts.len() >= 2 {
                        break;
                    }
                    if ts
                        .iter()
                        .any(|(u, _, _)| u.perp_dot(t).abs() <= 4.0 * f.tol * t.length())
                    {
                        // A side along a translation found: keep the found one, which is
                        // shorter, unless the side is the found one itself.
                        continue;
                    }
                    residual = residual.max(r.residual);
                    compared += r.compared;
                    ts.push((t, true, Some(c0)));
                }
            }
            if ts.len() < 2 {
                return Err(ExchangeError::NoSymmetry {
                    file,
                    detail: if found.is_empty() {
                        format!(
                            "{detail}, and the outline is no parallelogram whose opposite sides match"
                        )
                    } else {
                        format!(
                            "only one translation, ({:.6}, {:.6}) (file units); the outline gives no second one",
                            ts[0].0.x, ts[0].0.y
                        )
                    },
                });
            }
            // a: the more horizontal one, pointing right (or up); b with a x b > 0.
            let horiz = |v: DVec2| v.x.abs() / v.length();
            if horiz(ts[1].0) > horiz(ts[0].0) + 1e-9 {
                ts.swap(0, 1);
            }
            let (mut a, mut b) = (ts[0].0, ts[1].0);
            if a.x < 0.0 || (a.x.abs() <= 1e-12 * a.length() && a.y < 0.0) {
                a = -a;
            }
            if a.perp_dot(b) < 0.0 {
                b = -b;
            }
            let l = tidy_lattice(Lattice { a, b });
            for (k, (t, side, c0)) in ts.iter().enumerate() {
                if *side {
                    from_outline[k] = true;
                    // The side the translation starts from is the cell's lower side when the
                    // lattice vector points the same way, its upper side otherwise.
                    let v = if k == 0 { l.a } else { l.b };
                    let lower = if v.dot(*t) > 0.0 { 0.0 } else { 1.0 };
                    fixed_origin[k] = c0.map(|c| l.to_lattice(c)[k] - lower);
                }
            }
            l
        }
    };
    let mut c = cut(&f, lattice, fixed_origin, residual, compared, from_outline)?;
    // A detected cell may be a supercell of the drawing's (see `finer`): look for a finer
    // lattice on the cut cell, where the creases are periodic, and cut again with it.
    if given.is_none() && from_outline == [false, false] {
        let periodic = super::finer::PeriodicCreases::new(c.lattice, &c.creases, f.tol);
        if let Some((fine, r)) = periodic.finer_lattice()
            && let Ok(mut again) = cut(
                &f,
                tidy_lattice(fine),
                fixed_origin,
                residual.max(r),
                compared,
                from_outline,
            )
        {
            again.points_missed = missed;
            return Ok(again);
        }
    }
    c.points_missed = missed;
    Ok(c)
}

fn cut(
    f: &Finder,
    lat: Lattice,
    fixed: [Option<f64>; 2],
    mut residual: f64,
    compared: usize,
    from_outline: [bool; 2],
) -> Result<FoundCell, ExchangeError> {
    let file = f.d.source.clone();
    // Origin: the middle of the largest gap between the vertices' fractional lattice
    // coordinates, in each direction (unless the outline fixes it).
    let mut uv: Vec<DVec2> = f
        .vertices
        .iter()
        .filter(|(p, _)| f.region.contains(*p, f.margin))
        .map(|(p, _)| lat.to_lattice(*p))
        .collect();
    if uv.is_empty() {
        uv = f.vertices.iter().map(|(p, _)| lat.to_lattice(*p)).collect();
    }
    let outline_uv: Vec<DVec2> = f
        .outline
        .iter()
        .flatten()
        .map(|p| lat.to_lattice(*p))
        .collect();
    // Where curves turn parallel to a side (extremes of u or v along a cubic): a side there
    // would touch the curve, so those count as vertices too.
    let mut turns: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for e in &f.elems {
        if let Prim::Cubic(c) = e.prim {
            if !f.region.contains(c[0], -f.tol) && !f.region.contains(c[3], -f.tol) {
                continue;
            }
            let w = c.map(|p| lat.to_lattice(p));
            for (k, list) in turns.iter_mut().enumerate() {
                let (p0, p1, p2, p3) = (w[0][k], w[1][k], w[2][k], w[3][k]);
                // d/dt of the cubic: 3 [(p1-p0)(1-t)^2 + 2(p2-p1)(1-t)t + (p3-p2)t^2].
                let (a, b, c2) = (p1 - p0, p2 - p1, p3 - p2);
                for t in kurbo::common::solve_quadratic(a, 2.0 * (b - a), a - 2.0 * b + c2) {
                    if t > 0.0 && t < 1.0 {
                        let mt = 1.0 - t;
                        list.push(
                            mt * mt * mt * p0
                                + 3.0 * mt * mt * t * p1
                                + 3.0 * mt * t * t * p2
                                + t * t * t * p3,
                        );
                    }
                }
            }
        }
    }
    let cand = |k: usize| -> Vec<(f64, f64)> {
        match fixed[k] {
            Some(x) => vec![(x, 1.0)],
            None => {
                let mut vals: Vec<f64> = uv.iter().map(|p| p[k]).collect();
                vals.extend(&turns[k]);
                let mut g = gaps(&vals, 3);
                // The outline's lowest corner too (a drawing of one cell): a last resort, its gap
                // marked negative so that any real gap wins.
                if let Some(lo) = outline_uv
                    .iter()
                    .map(|p| p[k])
                    .min_by(|a, b| a.total_cmp(b))
                {
                    g.push((lo, -1.0));
                }
                g
            }
        }
    };
    let (cu, cv) = (cand(0), cand(1));
    let cell_scale = lat.a.length().max(lat.b.length());
    let centre = lat.to_lattice(f.region.centroid());
    let mut best: Option<(f64, DVec2)> = None;
    for &(ou, gu) in &cu {
        for &(ov, gv) in &cv {
            // The whole-cell placements inside the region, nearest the middle first.
            let base = DVec2::new(ou, ov);
            let k0 = (centre - base - DVec2::splat(0.5)).round();
            let mut placements = Vec::new();
            for i in -3..=3 {
                for j in -3..=3 {
                    let o = base + k0 + DVec2::new(i as f64, j as f64);
                    if fixed[0].is_some() && i != 0 {
                        continue;
                    }
                    if fixed[1].is_some() && j != 0 {
                        continue;
                    }
                    let o = DVec2::new(
                        if fixed[0].is_some() { base.x } else { o.x },
                        if fixed[1].is_some() { base.y } else { o.y },
                    );
                    let corners = [o, o + DVec2::X, o + DVec2::Y, o + DVec2::ONE];
                    let margin = if fixed[0].is_some() || fixed[1].is_some() {
                        -2.0 * f.tol
                    } else {
                        f.margin
                    };
                    let inside = |c: &DVec2| {
                        let x = lat.from_lattice(*c);
                        f.region.contains(x, margin)
                            || f.outline.as_ref().is_some_and(|o| {
                                Region { polygon: o.clone() }.contains(x, -2.0 * f.tol)
                            })
                    };
                    if corners.iter().all(inside) {
                        placements.push(o);
                    }
                }
            }
            placements.sort_by(|a, b| {
                (*a + 0.5 - centre)
                    .length()
                    .total_cmp(&(*b + 0.5 - centre).length())
            });
            let Some(&o) = placements.first() else {
                continue;
            };
            // Creases near a corner make slivers: score the corners' clearance too.
            let mut clear = f64::INFINITY;
            for c in [o, o + DVec2::X, o + DVec2::Y, o + DVec2::ONE] {
                let r = 0.05 * cell_scale;
                let dist = f
                    .grid
                    .near(lat.from_lattice(c), None, r.min(f.grid.h))
                    .unwrap_or(r);
                clear = clear.min(dist / cell_scale);
            }
            let score = gu.min(gv).min(clear * 4.0);
            if best.is_none_or(|(s, _)| score > s) {
                best = Some((score, o));
            }
        }
    }
    let Some((_, o_uv)) = best else {
        return Err(ExchangeError::NoSymmetry {
            file,
            detail: format!(
                "the lattice a = ({:.6}, {:.6}), b = ({:.6}, {:.6}) fits, but no whole cell lies inside the drawing's outline",
                lat.a.x, lat.a.y, lat.b.x, lat.b.y
            ),
        });
    };
    let origin = lat.from_lattice(o_uv);
    // Clip every piece into the cell; pieces in cell-local pattern coordinates (corner at 0).
    let local = |p: DVec2| lat.to_lattice(p) - o_uv;
    let (clo, chi) = {
        let cs = [DVec2::ZERO, DVec2::X, DVec2::Y, DVec2::ONE].map(|c| lat.from_lattice(c + o_uv));
        (
            cs.iter()
                .fold(DVec2::splat(f64::INFINITY), |m, p| m.min(*p))
                - f.tol,
            cs.iter()
                .fold(DVec2::splat(f64::NEG_INFINITY), |m, p| m.max(*p))
                + f.tol,
        )
    };
    let mut pieces: Vec<Piece> = Vec::new();
    let eps = 1e-12;
    let side_of = |x: DVec2| -> Option<u8> {
        if x.x.abs() <= eps {
            Some(0)
        } else if (x.x - 1.0).abs() <= eps {
            Some(1)
        } else if x.y.abs() <= eps {
            Some(2)
        } else if (x.y - 1.0).abs() <= eps {
            Some(3)
        } else {
            None
        }
    };
    let elems = split_at_lattice_points(&f.elems, lat, o_uv, f.tol);
    for e in &elems {
        let (lo, hi) = e.prim.bbox();
        if lo.x > chi.x || lo.y > chi.y || hi.x < clo.x || hi.y < clo.y {
            continue;
        }
        let ctrl: Vec<DVec2> = e.prim.points().iter().map(|p| local(*p)).collect();
        let mut ts: Vec<f64> = vec![0.0, 1.0];
        for axis in 0..2 {
            for c in [0.0, 1.0] {
                match e.prim {
                    Prim::Line(..) => {
                        let (a, b) = (ctrl[0][axis], ctrl[1][axis]);
                        if a != b {
                            let t = (c - a) / (b - a);
                            if t > 1e-12 && t < 1.0 - 1e-12 {
                                ts.push(t);
                            }
                        }
                    }
                    Prim::Cubic(_) => ts.extend(cubic_roots(
                        [ctrl[0][axis], ctrl[1][axis], ctrl[2][axis], ctrl[3][axis]],
                        c,
                    )),
                }
            }
        }
        ts.sort_by(|a, b| a.total_cmp(b));
        ts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        let eval_uv = |t: f64| -> DVec2 {
            match e.prim {
                Prim::Line(..) => ctrl[0] + t * (ctrl[1] - ctrl[0]),
                Prim::Cubic(p) => {
                    let q = geometry::cubic(&p).eval(t);
                    local(DVec2::new(q.x, q.y))
                }
            }
        };
        for w in ts.windows(2) {
            let m = eval_uv(0.5 * (w[0] + w[1]));
            if !(m.x > eps && m.x < 1.0 - eps && m.y > eps && m.y < 1.0 - eps) {
                continue;
            }
            let mut prim = match e.prim {
                Prim::Line(a, b) => Prim::Line(a + w[0] * (b - a), a + w[1] * (b - a)),
                Prim::Cubic(p) => {
                    let s = geometry::cubic(&p).subsegment(w[0]..w[1]);
                    let v = |q: Point| DVec2::new(q.x, q.y);
                    Prim::Cubic([v(s.p0), v(s.p1), v(s.p2), v(s.p3)])
                }
            };
            if w[0] == 0.0 {
                prim.set_start(e.prim.start());
            }
            if w[1] == 1.0 {
                prim.set_end(e.prim.end());
            }
            // To cell-local pattern coordinates, with crossings exactly on the sides.
            let mut sides = [None, None];
            let mut ends = [local(prim.start()), local(prim.end())];
            for (k, x) in ends.iter_mut().enumerate() {
                for axis in 0..2 {
                    for c in [0.0, 1.0] {
                        if (x[axis] - c).abs() <= 1e-9 {
                            x[axis] = c;
                        }
                    }
                }
                sides[k] = side_of(*x);
            }
            let prim = prim.map(|p| p - origin);
            let mut prim = prim;
            prim.set_start(lat.from_lattice(ends[0]));
            prim.set_end(lat.from_lattice(ends[1]));
            pieces.push(Piece {
                prim,
                asg: e.asg,
                line: e.line,
                side: sides,
            });
        }
    }
    // Pair the crossings of opposite sides and snap both to their mean. Ends at a corner of
    // the cell are apart: the four corners are one point of the tiling, so a crease through
    // a lattice point leaves the cell at one corner and comes back at another.
    // Each crossing: (piece, end, position along the side, sine of the angle between the crease
    // and the side there).
    let mut crossings: [Vec<(usize, usize, f64, f64)>; 4] = Default::default();
    let mut corner_ends: Vec<(usize, usize, [i32; 2])> = Vec::new();
    for (k, p) in pieces.iter().enumerate() {
        for end in 0..2 {
            if let Some(s) = p.side[end] {
                let x = lat.to_lattice(if end == 0 {
                    p.prim.start()
                } else {
                    p.prim.end()
                });
                let corner = x.round();
                if (x - corner).abs().max_element() <= 1e-9 {
                    corner_ends.push((k, end, [corner.x as i32, corner.y as i32]));
                    continue;
                }
                let along = if s < 2 { x.y } else { x.x };
                let side = if s < 2 { lat.b } else { lat.a };
                let dir = p.prim.end_direction(end);
                let sine = (dir.perp_dot(side).abs() / (dir.length() * side.length()))
                    .max(MIN_CROSSING_SINE);
                crossings[s as usize].push((k, end, along, sine));
            }
        }
    }
    // links[(piece, end)] = (other piece, other end, lattice offset of the other piece).
    let mut links: HashMap<(usize, usize), (usize, usize, [i32; 2])> = HashMap::default();
    match corner_ends[..] {
        // One end at the lattice point: nothing continues it there.
        [(k, _, c)] => {
            let g = lat.from_lattice(DVec2::new(c[0] as f64, c[1] as f64)) + origin;
            return Err(ExchangeError::DanglingEnd {
                file,
                element: f.d.lines[pieces[k].line].element.clone(),
                x: g.x,
                y: g.y,
            });
        }
        // A crease through the lattice point: the two ends continue each other (the other
        // piece shifted by the difference of their corners).
        [(k0, e0, c0), (k1, e1, c1)] if pieces[k0].asg == pieces[k1].asg => {
            links.insert((k0, e0), (k1, e1, [c0[0] - c1[0], c0[1] - c1[1]]));
            links.insert((k1, e1), (k0, e0, [c1[0] - c0[0], c1[1] - c0[1]]));
        }
        // Three or more (or a mountain meeting a valley): a vertex at the lattice point.
        _ => {}
    }
    for (s0, s1) in [(0usize, 1usize), (2, 3)] {
        let side_len = if s0 == 0 {
            lat.b.length()
        } else {
            lat.a.length()
        };
        let mut other: Vec<(usize, usize, f64, f64)> = crossings[s1].clone();
        for &(k, end, t, sine) in &crossings[s0].clone() {
            let best = other
                .iter()
                .enumerate()
                .filter(|(_, (k2, _, _, _))| pieces[*k2].asg == pieces[k].asg)
                .min_by(|a, b| (a.1.2 - t).abs().total_cmp(&(b.1.2 - t).abs()));
            // The tolerance bounds the distance between the two creases, across them: a crease
            // crossing the side at an angle theta with an offset d across it crosses d / sin
            // theta further along the side.
            let Some((i, &(k2, end2, t2, _))) = best
                .filter(|(_, c)| (c.2 - t).abs() * side_len * 0.5 * (sine + c.3) <= 4.0 * f.tol)
            else {
                let x = lat.from_lattice(if s0 == 0 {
                    DVec2::new(0.0, t)
                } else {
                    DVec2::new(t, 0.0)
                }) + origin;
                return Err(ExchangeError::BoundaryMismatch {
                    file,
                    detail: format!(
                        "{} crosses the cell side {} at ({:.6}, {:.6}) (file units) and no {} crease continues at the translated point on the opposite side",
                        f.d.lines[pieces[k].line].element,
                        ["u = 0", "u = 1", "v = 0", "v = 1"][s0],
                        x.x,
                        x.y,
                        if pieces[k].asg == Assignment::Mountain {
                            "mountain"
                        } else {
                            "valley"
                        }
                    ),
                });
            };
            other.remove(i);
            residual = residual.max(0.5 * (t2 - t).abs() * side_len);
            let m = 0.5 * (t + t2);
            let (p0, p1) = if s0 == 0 {
                (DVec2::new(0.0, m), DVec2::new(1.0, m))
            } else {
                (DVec2::new(m, 0.0), DVec2::new(m, 1.0))
            };
            let set = |pc: &mut Piece, end: usize, x: DVec2| {
                if end == 0 {
                    pc.prim.set_start(lat.from_lattice(x));
                } else {
                    pc.prim.set_end(lat.from_lattice(x));
                }
            };
            set(&mut pieces[k], end, p0);
            set(&mut pieces[k2], end2, p1);
            let off = if s0 == 0 { [1, 0] } else { [0, 1] };
            // From the piece on side s0 the partner sits at +off; back, at -off.
            links.insert((k, end), (k2, end2, [-off[0], -off[1]]));
            links.insert((k2, end2), (k, end, off));
        }
        if let Some(&(k, _, t, _)) = other.first() {
            let x = lat.from_lattice(if s1 == 1 {
                DVec2::new(1.0, t)
            } else {
                DVec2::new(t, 1.0)
            }) + origin;
            return Err(ExchangeError::BoundaryMismatch {
                file,
                detail: format!(
                    "{} crosses the cell side {} at ({:.6}, {:.6}) (file units) and no crease of its assignment continues at the translated point on the opposite side",
                    f.d.lines[pieces[k].line].element,
                    ["u = 0", "u = 1", "v = 0", "v = 1"][s1],
                    x.x,
                    x.y
                ),
            });
        }
    }
    // Interior ends: count the pieces meeting there; degree-2 straight joints are joined.
    let key = |p: DVec2| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits());
    let mut at: HashMap<(u64, u64), Vec<(usize, usize)>> = HashMap::default();
    for (k, p) in pieces.iter().enumerate() {
        for end in 0..2 {
            if p.side[end].is_none() {
                let x = if end == 0 {
                    p.prim.start()
                } else {
                    p.prim.end()
                };
                at.entry(key(x)).or_default().push((k, end));
            }
        }
    }
    // An end that meets nothing: on another piece's middle (a T-junction with a curve, or a
    // point the weld did not reach) it is moved exactly onto it, otherwise it ends nowhere.
    let mut moves: Vec<(usize, usize, DVec2)> = Vec::new();
    for (x, members) in &at {
        if members.len() == 1 {
            let (k, end) = members[0];
            let p = DVec2::new(f64::from_bits(x.0), f64::from_bits(x.1));
            // The nearest point of another piece, exactly on it.
            let mut best: Option<(f64, DVec2)> = None;
            for (j, q) in pieces.iter().enumerate() {
                if j == k {
                    continue;
                }
                let (lo, hi) = q.prim.bbox();
                if p.x < lo.x - f.tol
                    || p.y < lo.y - f.tol
                    || p.x > hi.x + f.tol
                    || p.y > hi.y + f.tol
                {
                    continue;
                }
                let y = match q.prim {
                    Prim::Line(a, b) => {
                        let (_, t) = geometry::point_segment_distance(p, a, b);
                        a + t * (b - a)
                    }
                    Prim::Cubic(c) => nearest_on_cubic(&c, p),
                };
                let d = (y - p).length();
                if d <= 2.0 * f.tol && best.is_none_or(|b| d < b.0) {
                    best = Some((d, y));
                }
            }
            match best {
                Some((_, y)) => moves.push((k, end, y)),
                None => {
                    let g = p + origin;
                    return Err(ExchangeError::DanglingEnd {
                        file,
                        element: f.d.lines[pieces[k].line].element.clone(),
                        x: g.x,
                        y: g.y,
                    });
                }
            }
        }
    }
    for (k, end, y) in moves {
        if end == 0 {
            pieces[k].prim.set_start(y);
        } else {
            pieces[k].prim.set_end(y);
        }
    }
    for members in at.values() {
        if members.len() == 2 {
            let [(k0, e0), (k1, e1)] = [members[0], members[1]];
            if k0 != k1 && pieces[k0].asg == pieces[k1].asg {
                links.insert((k0, e0), (k1, e1, [0, 0]));
                links.insert((k1, e1), (k0, e0, [0, 0]));
            }
        }
    }
    // Only straight pieces join.
    let straight = |k: usize| matches!(pieces[k].prim, Prim::Line(..));
    links.retain(|(k, _), (k2, _, _)| straight(*k) && straight(*k2));
    let creases = join(&pieces, &links, lat, f.d, 0.01 * f.tol);
    let mut angles: HashMap<(Assignment, u64), usize> = HashMap::default();
    for p in &pieces {
        if let Some(a) = f.d.lines[p.line].fold_angle_deg {
            *angles.entry((p.asg, a.to_bits())).or_default() += 1;
        }
    }
    let mut fold_angles: Vec<(Assignment, f64, usize)> = angles
        .into_iter()
        .map(|((a, b), n)| (a, f64::from_bits(b), n))
        .collect();
    fold_angles.sort_by(|a, b| (a.0 as u8).cmp(&(b.0 as u8)).then(a.1.total_cmp(&b.1)));
    Ok(FoundCell {
        lattice: lat,
        origin,
        residual,
        points_compared: compared,
        points_missed: 0,
        creases,
        fold_angles,
        from_outline,
        tolerance: f.tol,
    })
}

/// Walks chains of linked straight pieces into creases (translating each piece by the lattice
/// offset its link says); unlinked pieces stay as they are.
fn join(
    pieces: &[Piece],
    links: &HashMap<(usize, usize), (usize, usize, [i32; 2])>,
    lat: Lattice,
    d: &Drawing,
    tol: f64,
) -> Vec<Crease> {
    let n = pieces.len();
    let mut used = vec![false; n];
    let mut out = Vec::new();
    let walk = |start: usize, entry_end: usize, used: &mut Vec<bool>| -> Vec<DVec2> {
        // Enter `start` at `entry_end`, leave at the other end, follow the link there.
        let mut pts = Vec::new();
        let (mut k, mut e_in, mut off) = (start, entry_end, [0i32, 0i32]);
        loop {
            used[k] = true;
            let p = &pieces[k].prim;
            let shift = lat.offset(off);
            let (a, b) = if e_in == 0 {
                (p.start(), p.end())
            } else {
                (p.end(), p.start())
            };
            if pts.is_empty() {
                pts.push(a + shift);
            }
            pts.push(b + shift);
            let e_out = 1 - e_in;
            match links.get(&(k, e_out)) {
                Some(&(k2, e2, o)) if !used[k2] => {
                    off = [off[0] + o[0], off[1] + o[1]];
                    k = k2;
                    e_in = e2;
                }
                _ => break,
            }
        }
        pts
    };
    let mut chains: Vec<(usize, Vec<DVec2>)> = Vec::new();
    // Open chains first: from a piece end with no link.
    for k in 0..n {
        if used[k] {
            continue;
        }
        for e in 0..2 {
            if !links.contains_key(&(k, e)) && !used[k] {
                chains.push((k, walk(k, e, &mut used)));
            }
        }
    }
    // Cycles: break at a boundary link, if there is one.
    for k in 0..n {
        if used[k] {
            continue;
        }
        let mut start = (k, 0);
        let mut cur = (k, 0usize);
        for _ in 0..n {
            match links.get(&(cur.0, 1 - cur.1)) {
                Some(&(k2, e2, o)) => {
                    if o != [0, 0] {
                        start = (k2, e2);
                        break;
                    }
                    cur = (k2, e2);
                    if cur.0 == k {
                        break;
                    }
                }
                None => break,
            }
        }
        chains.push((start.0, walk(start.0, start.1, &mut used)));
    }
    for (k, pts) in chains {
        let p = &pieces[k];
        let curve = match p.prim {
            Prim::Cubic(c) => CreaseCurve::CubicBezier { points: c },
            Prim::Line(..) => {
                // Drop interior points within 1 % of the tolerance of the straight line on (the file's
                // round-off between collinear edges); only degree-2 joints are interior, so no
                // other crease ends there, and the chain's ends stay exact. A point on a
                // corner of the tiling stays ([`split_at_lattice_points`] put it there).
                let on_corner = |x: DVec2| {
                    let uv = lat.to_lattice(x);
                    (uv - uv.round()).abs().max_element() <= 1e-9
                };
                let mut q: Vec<DVec2> = vec![pts[0]];
                for i in 1..pts.len() - 1 {
                    let (a, b, c) = (*q.last().unwrap(), pts[i], pts[i + 1]);
                    let (u, v) = (b - a, c - b);
                    let off = geometry::point_segment_distance(b, a, c).0;
                    if off > tol || u.dot(v) < 0.0 || (off > 0.0 && on_corner(b)) {
                        q.push(b);
                    }
                }
                q.push(*pts.last().unwrap());
                if q.len() == 2 {
                    CreaseCurve::Segment {
                        from: q[0],
                        to: q[1],
                    }
                } else {
                    CreaseCurve::Polyline { points: q }
                }
            }
        };
        out.push(Crease {
            id: Some(d.lines[p.line].element.clone()),
            assignment: p.asg,
            stiffness: None,
            curve,
        });
    }
    out
}

/// Mesh settings for a cell of this lattice: about `TARGET_VERTICES` vertices, at most a
/// quarter of the narrowest width, two significant digits.
pub fn mesh_settings(lattice: &Lattice) -> MeshSettings {
    let area = lattice.signed_area();
    let h = (1.76 * area / TARGET_VERTICES).sqrt();
    let narrow = area / lattice.a.length().max(lattice.b.length());
    let h = h.min(narrow / 4.0);
    let e = 10f64.powf(h.log10().floor() - 1.0);
    MeshSettings {
        target_edge_length: (h / e).floor() * e,
        ..MeshSettings::default()
    }
}

impl FoundCell {
    /// The cell as a validated pattern in metres (`metres_per_unit` scales the file units),
    /// named after the drawing's file.
    pub fn to_pattern(&self, d: &Drawing, metres_per_unit: f64) -> Result<Pattern, ExchangeError> {
        let s = metres_per_unit;
        let scale = |c: &CreaseCurve| match c {
            CreaseCurve::Segment { from, to } => CreaseCurve::Segment {
                from: *from * s,
                to: *to * s,
            },
            CreaseCurve::CubicBezier { points } => CreaseCurve::CubicBezier {
                points: points.map(|p| p * s),
            },
            CreaseCurve::Polyline { points } => CreaseCurve::Polyline {
                points: points.iter().map(|p| *p * s).collect(),
            },
        };
        let lattice = Lattice {
            a: self.lattice.a * s,
            b: self.lattice.b * s,
        };
        let name = std::path::Path::new(&d.source)
            .file_stem()
            .map(|x| x.to_string_lossy().into_owned())
            .unwrap_or_else(|| "imported".into());
        let p = Pattern {
            name,
            description: format!(
                "imported from {}: cell corner at ({}, {}) file units, match residual {:.3e} of the cell size",
                d.source,
                self.origin.x,
                self.origin.y,
                self.residual / self.lattice.a.length().max(self.lattice.b.length())
            ),
            lattice,
            material: Default::default(),
            mesh: mesh_settings(&lattice),
            creases: self
                .creases
                .iter()
                .map(|c| Crease {
                    id: c.id.clone(),
                    assignment: c.assignment,
                    stiffness: c.stiffness,
                    curve: scale(&c.curve),
                })
                .collect(),
        };
        p.validate(&d.source)
            .map_err(|e| ExchangeError::InvalidCell {
                file: d.source.clone(),
                source: Box::new(e),
            })?;
        Ok(p)
    }
}

/// Splits every piece that passes within `tol` of a corner of the tiling (a lattice point
/// `lat.from_lattice(o_uv + (i, j))`) at its point nearest that corner, and moves that point
/// onto the corner: a Bezier's two handles at the joint move with it (so its tangent there is
/// kept), a line becomes two lines with a kink of at most `tol`.
///
/// Why: a crease that runs through a corner of the cell in the design but misses it by a
/// drawing's imprecision (0.9 um of a 67 mm cell in Origami Simulator's
/// `huffmanStarsTriangles.svg`) is clipped into a piece that cuts the corner, a fraction of
/// the tolerance long, and the mesh keeps a 0.02 degree triangle there. On the corner exactly,
/// it leaves the cell at one corner and comes back at the opposite one. An end within `tol`
/// of a corner is moved onto it (every piece of that vertex ends there too, so they stay
/// joined): the drawing may draw such a crease as two collinear lines that meet near it.
fn split_at_lattice_points(elems: &[Elem], lat: Lattice, o_uv: DVec2, tol: f64) -> Vec<Elem> {
    let mut out = Vec::with_capacity(elems.len());
    let mut todo: Vec<Elem> = elems.iter().rev().cloned().collect();
    'next: while let Some(mut e) = todo.pop() {
        let (lo, hi) = e.prim.bbox();
        let box_uv = [lo, hi, DVec2::new(lo.x, hi.y), DVec2::new(hi.x, lo.y)]
            .map(|p| lat.to_lattice(p) - o_uv);
        let (ulo, uhi) = box_uv.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(a, b), x| (a.min(*x), b.max(*x)),
        );
        let (i0, i1) = (ulo.x.floor() as i64, uhi.x.ceil() as i64);
        let (j0, j1) = (ulo.y.floor() as i64, uhi.y.ceil() as i64);
        if (i1 - i0 + 1) * (j1 - j0 + 1) > 64 {
            // A piece spanning many cells (not a tiling's crease): nothing to snap.
            out.push(e);
            continue;
        }
        for i in i0..=i1 {
            for j in j0..=j1 {
                let c = lat.from_lattice(o_uv + DVec2::new(i as f64, j as f64));
                if (c - e.prim.start()).length() <= tol {
                    e.prim.set_start(c);
                    continue;
                }
                if (c - e.prim.end()).length() <= tol {
                    e.prim.set_end(c);
                    continue;
                }
                let halves = match e.prim {
                    Prim::Line(a, b) => {
                        let d = b - a;
                        let t = ((c - a).dot(d) / d.length_squared()).clamp(0.0, 1.0);
                        let q = a + t * d;
                        if (q - c).length() > tol
                            || (q - a).length() <= tol
                            || (q - b).length() <= tol
                        {
                            continue;
                        }
                        [Prim::Line(a, c), Prim::Line(c, b)]
                    }
                    Prim::Cubic(p) => {
                        let k = geometry::cubic(&p);
                        let n = k.nearest(Point::new(c.x, c.y), 1e-12);
                        let q = k.eval(n.t);
                        let q = DVec2::new(q.x, q.y);
                        if (q - c).length() > tol
                            || (q - p[0]).length() <= tol
                            || (q - p[3]).length() <= tol
                        {
                            continue;
                        }
                        let v = |x: Point| DVec2::new(x.x, x.y);
                        let (s0, s1) = (k.subsegment(0.0..n.t), k.subsegment(n.t..1.0));
                        let delta = c - q;
                        [
                            Prim::Cubic([p[0], v(s0.p1), v(s0.p2) + delta, c]),
                            Prim::Cubic([c, v(s1.p1) + delta, v(s1.p2), p[3]]),
                        ]
                    }
                };
                // Each half may pass another corner: split them again, first half first.
                for prim in halves.into_iter().rev() {
                    todo.push(Elem { prim, ..e.clone() });
                }
                continue 'next;
            }
        }
        out.push(e);
    }
    out
}

/// The point of a cubic nearest `p` (for snapping ends onto curves).
fn nearest_on_cubic(c: &[DVec2; 4], p: DVec2) -> DVec2 {
    let k = geometry::cubic(c);
    let n = k.nearest(Point::new(p.x, p.y), 1e-12);
    let q = k.eval(n.t);
    DVec2::new(q.x, q.y)
}
