//! Mitani-style tri-wing boomerang (after Jun Mitani's tri-wing boomerang designs, paper
//! Fig. 9-10): on a hexagonal lattice, every honeycomb edge (from a lattice point A to the
//! centre B of an adjacent lattice triangle) becomes a crescent, a "wing": two arcs from A to
//! B bowing the same way, the inner one M, the outer one V. Three wings leave every A and
//! arrive at every B, like a three-bladed boomerang.
//!
//! Symmetry: three-fold rotation about A (and B), creases mapped by 120 degrees onto each
//! other with M/V kept; the crescents all turn one way, so no mirror: isotropic.
//!
//! Own geometry: each vertex has six creases alternating M and V (3 + 3: the rotation forces
//! equal numbers), which is foldable to first order (the fold vectors cancel) but not
//! flat-foldable (Maekawa): folding bends the wings.

use super::ops::{arc, crease, hexagonal, orbit};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry, at};
use crate::pattern::Assignment::{self, Mountain as M, Valley as V};
use crate::pattern::lattice::Lattice;

pub(crate) const SHIFT: (f64, f64) = (0.1, 0.13);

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
        name: "bow",
        default: 0.04,
        min: 0.0,
        max: 0.09,
        unit: "-",
        description: "sagitta of the inner (M) arc over the wing length",
    },
    ParamSpec {
        name: "width",
        default: 0.16,
        min: 0.1,
        max: 0.2,
        unit: "-",
        description: "extra sagitta of the outer (V) arc over the wing length",
    },
];

pub const FAMILY: Family = Family {
    name: "mitani-tri-wing",
    description: "Mitani-style tri-wing boomerang: crescent wings (M inner arc, V outer arc) on the honeycomb edges of a hexagonal lattice.",
    follows: "Mitani's tri-wing boomerang (own geometry), exact three-fold rotation; 3 M + 3 V per vertex, not flat-foldable.",
    params: PARAMS,
    build,
};

/// Wings from A (lattice point, shifted) to B = A + (a + b)/3, with (id, assignment, sagitta
/// over length) per arc, rotated three times about A.
pub(crate) fn wings(lat: &Lattice, arcs: &[(&str, Assignment, f64)]) -> Built {
    let a = at(lat, SHIFT.0, SHIFT.1);
    let b = at(lat, SHIFT.0 + 1.0 / 3.0, SHIFT.1 + 1.0 / 3.0);
    let len = (b - a).length();
    let motif: Vec<_> = arcs
        .iter()
        .map(|&(id, asg, k)| crease(id, asg, arc(a, b, k * len)))
        .collect();
    Built {
        lattice: *lat,
        creases: orbit(&motif, a, 3),
        symmetry: Symmetry::none().rotation(a, 3),
    }
}

fn build(p: &Params) -> Result<Built, LibraryError> {
    let (bow, width) = (p.get("bow"), p.get("width"));
    let lat = hexagonal(p.get("side"));
    Ok(wings(
        &lat,
        &[("wing-m", M, bow), ("wing-v", V, bow + width)],
    ))
}
