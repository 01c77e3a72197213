//! Curved squares (paper Fig. 9 rows 5-6, Fig. 7): the square-twist grid of
//! [`super::twist_grid`] with the square sides drawn as S-curves (`curvature`: handle offset
//! over side length) and straight pleat lines. The paper reports growing stiffness contrast
//! and stretch-bending coupling with the curvature.
//!
//! Own design honouring the four-fold rotation (tetragonal, chiral); the assignment is the
//! square twist's (3 M, 1 V at every corner) and the S-curves keep Kawasaki for the tangents.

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
        default: 0.4,
        min: 0.2,
        max: 0.45,
        unit: "-",
        description: "square side over the spacing",
    },
    ParamSpec {
        name: "curvature",
        default: 0.1,
        min: 0.0,
        max: 0.2,
        unit: "-",
        description: "S-curve handle offset of the square sides over their length (0 = straight)",
    },
];

pub const FAMILY: Family = Family {
    name: "curved-squares",
    description: "Curved squares: square-twist grid with S-curved square sides, four-fold rotation.",
    follows: "own four-fold design after the paper's curved-squares pattern; square-twist M/V (3 M, 1 V at each corner).",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    twist_grid::build(
        p,
        p.get("spacing"),
        p.get("square"),
        p.get("curvature"),
        0.0,
    )
}
