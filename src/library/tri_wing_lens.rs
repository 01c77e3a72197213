//! Variant of the Mitani-style tri-wing ([`super::tri_wing`]): each wing is a lens instead of
//! a crescent, its M arc bowing to one side of the honeycomb edge and its V arc to the other.
//! The wings are then wider at the middle and meet the vertices at a larger angle.
//!
//! Symmetry: three-fold rotation about the vertices; reflecting a wing in its edge would swap
//! M and V, so no mirror: isotropic. Same M/V caveat as the tri-wing (3 M + 3 V per vertex).

use super::ops::hexagonal;
use super::tri_wing::wings;
use super::{Built, Family, LibraryError, ParamSpec, Params};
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
        name: "bulge",
        default: 0.1,
        min: 0.02,
        max: 0.2,
        unit: "-",
        description: "sagitta of each lens arc over the wing length",
    },
];

pub const FAMILY: Family = Family {
    name: "mitani-tri-wing-lens",
    description: "Mitani-style tri-wing variant: lens-shaped wings (M arc one side, V arc the other) on the honeycomb edges.",
    follows: "variant of Mitani's tri-wing boomerang (own geometry), exact three-fold rotation; 3 M + 3 V per vertex.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    let k = p.get("bulge");
    let lat = hexagonal(p.get("side"));
    Ok(wings(&lat, &[("wing-m", M, k), ("wing-v", V, -k)]))
}
