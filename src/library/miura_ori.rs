//! Miura-ori: rows of identical parallelogram facets (horizontal side `a`, slanted side `b`,
//! sector angle `gamma`), the zigzag lines running up the sheet alternately M and V, the
//! straight row lines alternating M and V along each line (Miura's flat-foldable assignment:
//! at every degree-4 vertex the odd crease is the straight segment between the two gamma
//! sectors; Kawasaki and Maekawa hold). The layout is that of `patterns/miura.toml`, which
//! this generator reproduces at its defaults.
//!
//! Cell: lattice a = (2 a, 0), b = (0, 2 b sin gamma), 2 x 2 facets. Zigzag k (k = 0 M,
//! k = 1 V) has its vertices at x = (k + 1/2) a -+ b cos(gamma)/2 on the row lines
//! y = b sin(gamma)/2 and 3 b sin(gamma)/2.
//!
//! Symmetry: 2-fold rotation about a facet centre, a mirror along the row line
//! y = b sin(gamma)/2 and a glide reflection along the zigzag axis x = a/2 (glide
//! b sin gamma): orthotropic.

use glam::DVec2;

use super::ops::{crease, polyline, segment};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry};
use crate::pattern::Assignment::{Mountain as M, Valley as V};
use crate::pattern::lattice::Lattice;

pub(crate) const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "a",
        default: 0.01,
        min: 0.003,
        max: 0.05,
        unit: "m",
        description: "facet side along the straight row lines",
    },
    ParamSpec {
        name: "b",
        default: 0.01,
        min: 0.003,
        max: 0.05,
        unit: "m",
        description: "facet side along the zigzag",
    },
    ParamSpec {
        name: "gamma",
        default: 60.0,
        min: 35.0,
        max: 85.0,
        unit: "deg",
        description: "sector angle between the two facet sides",
    },
];

pub const FAMILY: Family = Family {
    name: "miura-ori",
    description: "Miura-ori: parallelogram facets, zigzags alternately M and V.",
    follows: "Miura's flat-foldable assignment (Kawasaki and Maekawa hold at every vertex).",
    params: PARAMS,
    build,
};

/// The Miura cell geometry shared by the Miura-based families.
pub(crate) struct MiuraGeometry {
    pub lattice: Lattice,
    /// Zigzag k's three vertices: lower row line, upper row line, lower line one period up.
    pub zigzag: [[DVec2; 3]; 2],
    /// b sin(gamma), b cos(gamma) \[m\].
    pub bs: f64,
    pub a: f64,
}

impl MiuraGeometry {
    pub fn new(p: &Params) -> Result<Self, LibraryError> {
        let (a, b, g) = (p.get("a"), p.get("b"), p.get("gamma").to_radians());
        let (bs, bc) = (b * g.sin(), b * g.cos());
        if ((0.5 * bc / a).fract() - 0.5).abs() < 0.02 {
            return Err(LibraryError::Incompatible {
                family: p.family().into(),
                message: format!(
                    "b cos(gamma) = {bc:.4e} m is (nearly) an odd multiple of a = {a} m: zigzag vertices would lie on the cell boundary; change a, b or gamma"
                ),
            });
        }
        let lattice = Lattice {
            a: DVec2::new(2.0 * a, 0.0),
            b: DVec2::new(0.0, 2.0 * bs),
        };
        let zig = |k: f64| {
            let xc = (k + 0.5) * a;
            [
                DVec2::new(xc - 0.5 * bc, 0.5 * bs),
                DVec2::new(xc + 0.5 * bc, 1.5 * bs),
                DVec2::new(xc - 0.5 * bc, 2.5 * bs),
            ]
        };
        Ok(Self {
            lattice,
            zigzag: [zig(0.0), zig(1.0)],
            bs,
            a,
        })
    }

    /// The straight row lines, split at the zigzag vertices: (id, from, to) for the lower
    /// line (between zigzag 0 and 1, then from 1 across the boundary) and the upper line.
    pub fn row_segments(&self) -> [(&'static str, DVec2, DVec2); 4] {
        let z = &self.zigzag;
        let la = self.lattice.a;
        [
            ("lower-0", z[0][0], z[1][0]),
            ("lower-1", z[1][0], z[0][0] + la),
            ("upper-0", z[0][1], z[1][1]),
            ("upper-1", z[1][1], z[0][1] + la),
        ]
    }

    /// The symmetry of the straight Miura cell.
    pub fn symmetry(&self) -> Symmetry {
        Symmetry::none()
            .rotation(DVec2::new(0.5 * self.a, self.bs), 2)
            .mirror(DVec2::new(0.0, 0.5 * self.bs), 0.0, 0.0)
            .mirror(DVec2::new(0.5 * self.a, 0.0), 90.0, self.bs)
    }
}

fn build(p: &Params) -> Result<Built, LibraryError> {
    let g = MiuraGeometry::new(p)?;
    let mut creases = vec![
        crease("zigzag-0", M, polyline(&g.zigzag[0])),
        crease("zigzag-1", V, polyline(&g.zigzag[1])),
    ];
    let asg = [V, M, M, V];
    for ((id, a, b), s) in g.row_segments().into_iter().zip(asg) {
        creases.push(crease(id, s, segment(a, b)));
    }
    Ok(Built {
        lattice: g.lattice,
        symmetry: g.symmetry(),
        creases,
    })
}
