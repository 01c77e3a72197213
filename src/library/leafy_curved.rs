//! Lukasheva-style Leafy design, continuous (curved creases): the leaves of [`super::leafy`]
//! with outlines of circular arcs through the tips and shoulders.

use super::leafy::{PARAMS, build as leaves};
use super::{Built, Family, LibraryError, Params};

pub const FAMILY: Family = Family {
    name: "leafy-curved",
    description: "Lukasheva-style Leafy, continuous: tilted chains of arc-outlined leaves with midribs, veins and stems.",
    follows: "Lukasheva's Leafy designs (own geometry), 2-fold rotation only; 3 M + 1 V at tips and shoulders, 2 + 2 at leaf centres.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    leaves(p, true)
}
