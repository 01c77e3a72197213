//! Target triangle size of a crease-graded periodic mesh.
//!
//! A folded cell's strain and curvature vary fastest next to its creases: a crease between two
//! facets carries a bending moment that the facets take up over a boundary layer of width about
//! `sqrt(t L)` (thickness `t`, facet size `L`; about 1.2 mm for the shipped Miura's 0.15 mm
//! sheet and 1 cm facets), and the folded-sheet fields are least smooth at crease vertices.
//! A uniform mesh spends its vertices where the fields are smooth. The graded mesh asks for
//!
//! ```text
//! s(x) = min(h, h_c + g d(x)),   h_c = h / r,
//! ```
//!
//! with `h` the pattern's `target_edge_length`, `r` its `crease_refinement`, `g` its `grading`
//! and `d(x)` the distance from `x` to the nearest crease, measured on the torus (the nearest
//! periodic image), so that the field is periodic and the matched boundary points of opposite
//! sides get the same spacing. A size field of bounded slope `g` (a Lipschitz size function)
//! is what quality Delaunay refinement can follow with bounded angles (Ruppert 1995; Shewchuk,
//! "Delaunay refinement algorithms for triangular mesh generation", 2002); `g` about 0.2 to 0.5
//! grades smoothly at a 25 degree minimum angle.
//!
//! "Size" of a triangle here means the edge of the equilateral triangle of the same area,
//! `sqrt(4 A / sqrt 3)`: the uniform mesher's area limit `sqrt 3 / 4 h^2` is the statement
//! `size <= h`, so the graded mesh keeps the uniform one's meaning far from the creases.

use glam::DVec2;

use crate::pattern::lattice::Lattice;

pub use crate::pattern::{DEFAULT_GRADING, GRADING_RANGE, MAX_CREASE_REFINEMENT};

/// The edge of the equilateral triangle of area `area`: `sqrt(4 area / sqrt 3)`.
pub fn equilateral_size(area: f64) -> f64 {
    (4.0 * area.abs() / 3f64.sqrt()).sqrt()
}

/// The target size `s(x)` of a crease-graded mesh (module docs), or a constant one.
#[derive(Clone, Debug)]
pub struct SizeField {
    lattice: Lattice,
    /// Far-field size `h` \[m\].
    far: f64,
    /// Size at a crease `h_c` \[m\].
    near: f64,
    grading: f64,
    /// Crease pieces inside the cell, physical coordinates.
    segments: Vec<[DVec2; 2]>,
    grid: SegmentGrid,
    /// Crease vertices (junctions, crease ends) inside the cell, physical coordinates.
    vertices: Vec<DVec2>,
    /// Size at a crease vertex `h_v = h_c / vertex_refinement` \[m\].
    vertex_size: f64,
}

/// Buckets of a square grid over the cell's bounding box, each listing the (segment, lattice
/// translate) pairs that come within the grading band of it.
#[derive(Clone, Debug, Default)]
struct SegmentGrid {
    origin: DVec2,
    cell: f64,
    nx: usize,
    ny: usize,
    buckets: Vec<Vec<(u32, DVec2)>>,
}

impl SizeField {
    /// A uniform field `s = h`.
    pub fn uniform(lattice: Lattice, h: f64) -> Self {
        Self {
            lattice,
            far: h,
            near: h,
            grading: DEFAULT_GRADING,
            segments: Vec::new(),
            grid: SegmentGrid::default(),
            vertices: Vec::new(),
            vertex_size: h,
        }
    }

    /// The graded field of far size `h`, crease size `h / refinement` and slope `grading`
    /// around the crease pieces `segments` (physical coordinates, each inside the cell).
    pub fn graded(
        lattice: Lattice,
        h: f64,
        refinement: f64,
        grading: f64,
        segments: Vec<[DVec2; 2]>,
    ) -> Self {
        if refinement <= 1.0 || segments.is_empty() {
            return Self::uniform(lattice, h);
        }
        let near = h / refinement;
        let band = (h - near) / grading;
        let corners = [DVec2::ZERO, lattice.a, lattice.b, lattice.a + lattice.b];
        let lo = corners.iter().fold(DVec2::INFINITY, |m, c| m.min(*c));
        let hi = corners.iter().fold(DVec2::NEG_INFINITY, |m, c| m.max(*c));
        let extent = (hi - lo).max_element();
        let cell = band.clamp(extent / 128.0, extent);
        let nx = ((hi.x - lo.x) / cell).ceil().max(1.0) as usize;
        let ny = ((hi.y - lo.y) / cell).ceil().max(1.0) as usize;
        let mut grid = SegmentGrid {
            origin: lo,
            cell,
            nx,
            ny,
            buckets: vec![Vec::new(); nx * ny],
        };
        for (k, s) in segments.iter().enumerate() {
            for i in -1..=1 {
                for j in -1..=1 {
                    let t = lattice.a * i as f64 + lattice.b * j as f64;
                    let (a, b) = (s[0] + t, s[1] + t);
                    let (smin, smax) = (a.min(b) - band, a.max(b) + band);
                    if smax.x < lo.x || smax.y < lo.y || smin.x > hi.x || smin.y > hi.y {
                        continue;
                    }
                    let (i0, j0) = grid.bucket(smin);
                    let (i1, j1) = grid.bucket(smax);
                    for bi in i0..=i1 {
                        for bj in j0..=j1 {
                            grid.buckets[bj * nx + bi].push((k as u32, t));
                        }
                    }
                }
            }
        }
        Self {
            lattice,
            far: h,
            near,
            grading,
            segments,
            grid,
            vertices: Vec::new(),
            vertex_size: near,
        }
    }

    /// Adds point sources at the crease vertices: `s = min(.., h_v + g |x - v|)` with
    /// `h_v = h_c / refinement` (no change for `refinement <= 1` or a uniform field). A
    /// point source costs few vertices (the rings around it grow geometrically: about
    /// `2 pi / g^2 ln(h_c / h_v)` per vertex), and it resolves the corner fields of the facets
    /// meeting there.
    pub fn with_vertices(mut self, vertices: Vec<DVec2>, refinement: f64) -> Self {
        if self.is_graded() && refinement > 1.0 {
            self.vertices = vertices;
            self.vertex_size = self.near / refinement;
        }
        self
    }

    /// The smallest size the field asks anywhere (`h_v`, `h_c` or `h`).
    pub fn smallest(&self) -> f64 {
        self.vertex_size.min(self.near).min(self.far)
    }

    /// Whether the field varies (a graded mesh).
    pub fn is_graded(&self) -> bool {
        self.near < self.far
    }

    /// Far-field size `h` \[m\].
    pub fn far(&self) -> f64 {
        self.far
    }

    /// Size at the creases `h_c` \[m\].
    pub fn near(&self) -> f64 {
        self.near
    }

    /// The target size at `x` (physical coordinates, any periodic image).
    pub fn at(&self, x: DVec2) -> f64 {
        let s = (self.near + self.grading * self.crease_distance(x)).min(self.far);
        if self.vertices.is_empty() {
            return s;
        }
        s.min(self.vertex_size + self.grading * self.vertex_distance(x))
    }

    /// Distance from `x` to the nearest crease vertex on the torus (infinite without any).
    fn vertex_distance(&self, x: DVec2) -> f64 {
        let uv = self.lattice.to_lattice(x);
        let x = self.lattice.from_lattice(uv - uv.floor());
        let mut d2 = f64::INFINITY;
        for v in &self.vertices {
            for i in -1..=1 {
                for j in -1..=1 {
                    let t = self.lattice.a * i as f64 + self.lattice.b * j as f64;
                    d2 = d2.min((*v + t - x).length_squared());
                }
            }
        }
        d2.sqrt()
    }

    /// Distance from `x` to the nearest crease on the torus, up to the grading band
    /// `(h - h_c) / g` (infinite beyond it, and everywhere on a uniform field).
    pub fn crease_distance(&self, x: DVec2) -> f64 {
        if !self.is_graded() {
            return f64::INFINITY;
        }
        let uv = self.lattice.to_lattice(x);
        let x = self.lattice.from_lattice(uv - uv.floor());
        let (i, j) = self.grid.bucket(x);
        let mut d2 = f64::INFINITY;
        for &(k, t) in &self.grid.buckets[j * self.grid.nx + i] {
            let s = self.segments[k as usize];
            let (a, b) = (s[0] + t, s[1] + t);
            let ab = b - a;
            let l2 = ab.length_squared();
            let tt = if l2 > 0.0 {
                ((x - a).dot(ab) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            d2 = d2.min((a + ab * tt - x).length_squared());
        }
        d2.sqrt()
    }

    /// Sizes along the segment `a -> b` (physical): parameters in \[0, 1\], 0 and 1 included,
    /// of points spaced by the field (equidistributed: each piece holds the same integral of
    /// `1 / s`, the count the integral rounded up), `size` being the field to follow (for a
    /// pair of matched sides, the smaller of the two sides' values).
    pub fn subdivide(len: f64, size: impl Fn(f64) -> f64, resolution: f64) -> Vec<f64> {
        let samples = ((len / resolution).ceil() as usize).clamp(1, 1 << 20);
        let dt = 1.0 / samples as f64;
        // Cumulative integral of 1 / s by the midpoint rule.
        let mut cum = vec![0.0; samples + 1];
        for k in 0..samples {
            let s = size((k as f64 + 0.5) * dt);
            cum[k + 1] = cum[k] + len * dt / s;
        }
        let total = cum[samples];
        let n = (total - 1e-9).ceil().max(1.0) as usize;
        let mut out = vec![0.0];
        let mut k = 0;
        for m in 1..n {
            let target = total * m as f64 / n as f64;
            while cum[k + 1] < target {
                k += 1;
            }
            let f = (target - cum[k]) / (cum[k + 1] - cum[k]);
            out.push((k as f64 + f) * dt);
        }
        out.push(1.0);
        out
    }
}

impl SegmentGrid {
    fn bucket(&self, x: DVec2) -> (usize, usize) {
        let f = (x - self.origin) / self.cell;
        let c = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n - 1);
        (c(f.x, self.nx), c(f.y, self.ny))
    }
}

/// About how many more vertices a graded mesh has than a uniform one of the same `h`: the
/// band on both sides of creases of total length `crease_length` at the uniform mesher's
/// density of 1.75 vertices per `s^2`,
/// `2 L int_0^{(h - h_c)/g} 1.75 (1/(h_c + g d)^2 - 1/h^2) dd = 3.5 L (h - h_c)^2 / (g h^2 h_c)`,
/// plus the finer crease sampling `L (1/h_c - 1/h)`. An upper estimate: bands overlap at
/// crease junctions.
pub fn extra_vertices(crease_length: f64, h: f64, refinement: f64, grading: f64) -> f64 {
    if refinement <= 1.0 {
        return 0.0;
    }
    let hc = h / refinement;
    3.5 * crease_length * (h - hc).powi(2) / (grading * h * h * hc)
        + crease_length * (1.0 / hc - 1.0 / h)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Lattice {
        Lattice {
            a: DVec2::new(1.0, 0.0),
            b: DVec2::new(0.0, 1.0),
        }
    }

    #[test]
    fn graded_field_grows_linearly_away_from_a_crease_and_is_periodic() {
        // A vertical crease at u = 0.5; h = 0.1, h_c = 0.025, g = 0.5: the band is 0.15 wide.
        let seg = vec![[DVec2::new(0.5, 0.0), DVec2::new(0.5, 1.0)]];
        let f = SizeField::graded(square(), 0.1, 4.0, 0.5, seg);
        assert!((f.at(DVec2::new(0.5, 0.3)) - 0.025).abs() < 1e-15);
        assert!((f.at(DVec2::new(0.56, 0.3)) - (0.025 + 0.5 * 0.06)).abs() < 1e-12);
        assert_eq!(f.at(DVec2::new(0.0, 0.3)), 0.1);
        // Periodic images: a crease at u = 0.02 is 0.04 from u = 0.98 across the boundary.
        let seg = vec![[DVec2::new(0.02, 0.0), DVec2::new(0.02, 1.0)]];
        let f = SizeField::graded(square(), 0.1, 4.0, 0.5, seg);
        let (l, r) = (f.at(DVec2::new(0.98, 0.7)), f.at(DVec2::new(-0.02, 0.7)));
        assert!((l - (0.025 + 0.5 * 0.04)).abs() < 1e-12, "{l}");
        assert_eq!(l, r);
    }

    #[test]
    fn vertex_sources_refine_around_crease_vertices_only() {
        let seg = vec![[DVec2::new(0.5, 0.0), DVec2::new(0.5, 1.0)]];
        let v = vec![DVec2::new(0.5, 0.5)];
        let f = SizeField::graded(square(), 0.1, 4.0, 0.5, seg).with_vertices(v, 5.0);
        assert!((f.smallest() - 0.005).abs() < 1e-15);
        assert!((f.at(DVec2::new(0.5, 0.5)) - 0.005).abs() < 1e-15);
        // 0.01 from the vertex along the crease: min(0.025, 0.005 + 0.5 * 0.01).
        assert!((f.at(DVec2::new(0.5, 0.51)) - 0.01).abs() < 1e-12);
        // Far along the crease the crease size rules; across the boundary the image counts.
        assert!((f.at(DVec2::new(0.5, 0.1)) - 0.025).abs() < 1e-12);
        assert!((f.at(DVec2::new(0.5, -0.49)) - 0.01).abs() < 1e-12);
        // No vertex sources on a uniform field.
        let u = SizeField::uniform(square(), 0.1).with_vertices(vec![DVec2::ZERO], 5.0);
        assert_eq!(u.at(DVec2::ZERO), 0.1);
    }

    #[test]
    fn uniform_subdivision_matches_equal_pieces_and_graded_follows_the_field() {
        let t = SizeField::subdivide(1.0, |_| 0.3, 0.01);
        assert_eq!(t.len(), 5);
        for (k, x) in t.iter().enumerate() {
            assert!((x - k as f64 / 4.0).abs() < 1e-12, "{t:?}");
        }
        // s(t) = 0.01 + 0.5 t: pieces grow along the segment, each at most the field at its
        // start times (1 + slope * piece) (one piece of integral <= 1 of 1 / s).
        let s = |t: f64| 0.01 + 0.5 * t;
        let t = SizeField::subdivide(1.0, s, 1e-4);
        for w in t.windows(2) {
            let piece = w[1] - w[0];
            assert!(piece <= s(w[1]) * 1.0001, "{piece} at {}", w[0]);
            assert!(piece >= 0.5 * s(w[0]), "{piece} at {}", w[0]);
        }
        assert!(t.windows(2).all(|w| w[1] > w[0]));
    }
}
