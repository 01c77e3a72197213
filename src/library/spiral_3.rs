//! Lukasheva-style three-fold spiral (after Ekaterina Lukasheva's spirals, paper Fig. 9 and
//! Fig. 4 row 2): the kagome (trihexagonal) line pattern of a hexagonal lattice, every segment
//! bent into the same S-curve ([`super::ops::s_curve`]), so the lines wind around the
//! hexagons like pinwheels. The S-curves turn all crease tangents at a vertex by the same
//! angle, so the tangent sectors stay 60/120/60/120 degrees (Kawasaki holds). Triangles of one
//! orientation are M, of the other V.
//!
//! Symmetry: three-fold rotation about the triangle centres (creases mapped by 120 degrees
//! onto each other, M/V kept); the S-curves are chiral, so no mirror once curved: isotropic
//! (paper Sec. 6.1).
//!
//! Not flat-foldable: each vertex has two M and two V creases (a three-fold rotation forces
//! this on the kagome), so folding needs facet bending; the fold simulation decides how well
//! it goes.

use std::f64::consts::TAU;

use super::ops::{Affine, crease, hexagonal, map_crease, s_curve};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry, at};
use crate::pattern::Assignment::{Mountain as M, Valley as V};

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "side",
        default: 0.02,
        min: 0.006,
        max: 0.08,
        unit: "m",
        description: "hexagonal lattice constant",
    },
    ParamSpec {
        name: "curvature",
        default: 0.1,
        min: 0.0,
        max: 0.2,
        unit: "-",
        description: "S-curve handle offset over segment length; tangents turn by atan(3 x) (0 = straight kagome)",
    },
];

pub const FAMILY: Family = Family {
    name: "spiral-3",
    description: "Lukasheva-style three-fold spiral: curved kagome lines winding around hexagons, hexagonal lattice.",
    follows: "Lukasheva's spirals (own geometry), exact three-fold rotation; 2 M + 2 V per vertex, not flat-foldable.",
    params: PARAMS,
    build,
};

/// Lattice-coordinate shift of the whole pattern so that no vertex lies on the cell boundary.
const SHIFT: (f64, f64) = (0.083, 0.15);

fn build(p: &Params) -> Result<Built, LibraryError> {
    let lat = hexagonal(p.get("side"));
    let k = p.get("curvature");
    let pt = |u: f64, v: f64| at(&lat, u + SHIFT.0, v + SHIFT.1);
    let mut creases = Vec::new();
    // Small triangle of the up lattice triangle: a/2 -> (a+b)/2 -> b/2 (counter-clockwise),
    // centre (a+b)/3; of the down one: (a+b)/2 -> (2a+b)/2 -> (a+2b)/2, centre 2(a+b)/3.
    let tris = [
        (
            "up",
            M,
            pt(0.5, 0.0),
            pt(0.5, 0.5),
            pt(1.0 / 3.0, 1.0 / 3.0),
        ),
        (
            "down",
            V,
            pt(0.5, 0.5),
            pt(1.0, 0.5),
            pt(2.0 / 3.0, 2.0 / 3.0),
        ),
    ];
    for (name, asg, p0, p1, centre) in tris {
        let c = crease(name, asg, s_curve(p0, p1, k));
        for r in 0..3 {
            let mut m = map_crease(&c, &Affine::rotation(centre, TAU * r as f64 / 3.0));
            m.id = Some(format!("{name}-{r}"));
            creases.push(m);
        }
    }
    Ok(Built {
        lattice: lat,
        creases,
        symmetry: Symmetry::none().rotation(pt(1.0 / 3.0, 1.0 / 3.0), 3),
    })
}
