//! Lukasheva-style four-fold spiral (after Ekaterina Lukasheva's twist spirals, paper Fig. 9
//! rows 4 and 7, Fig. 7a-b): the square-twist grid of [`super::twist_grid`] with straight
//! square sides and the pleat lines drawn as S-curves, so the pleats spiral out of each
//! square. Square lattice, four-fold rotation about
//! every twist centre, no mirror: tetragonal. The 2D pattern is centrosymmetric (it has the
//! 2-fold rotation), the folded one need not be (paper Sec. 6.2 iii).
//!
//! Own geometry; square-twist M/V (3 M, 1 V at each corner), Kawasaki kept for the tangents
//! (see [`super::twist_grid`]). The paper reports up to 4 % membrane strain at its spiral
//! centres.

use super::{Built, Family, LibraryError, ParamSpec, Params, twist_grid};

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "spacing",
        default: 0.012,
        min: 0.004,
        max: 0.05,
        unit: "m",
        description: "distance between neighbouring twist centres",
    },
    ParamSpec {
        name: "square",
        default: 0.3,
        min: 0.2,
        max: 0.45,
        unit: "-",
        description: "central square side over the spacing",
    },
    ParamSpec {
        name: "twist",
        default: 0.12,
        min: 0.0,
        max: 0.2,
        unit: "-",
        description: "S-curve handle offset of the pleats over their length (0 = straight square twists)",
    },
];

pub const FAMILY: Family = Family {
    name: "spiral-4",
    description: "Lukasheva-style four-fold spiral: square twists whose pleats bow into spiral arms, square lattice.",
    follows: "Lukasheva's twist spirals (own geometry), four-fold; square-twist M/V at the corners.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    twist_grid::build(p, p.get("spacing"), p.get("square"), 0.0, p.get("twist"))
}
