//! Lukasheva-style Leafy design, discrete (straight creases): the leaves of [`super::leafy`]
//! with straight outlines (each side two segments, tip to shoulder to tip).

use super::leafy::{PARAMS, build as leaves};
use super::{Built, Family, LibraryError, Params};

pub const FAMILY: Family = Family {
    name: "leafy-straight",
    description: "Lukasheva-style Leafy, discrete: tilted chains of straight-outlined leaves with midribs, veins and stems.",
    follows: "Lukasheva's Leafy designs (own geometry), 2-fold rotation only; 3 M + 1 V at tips and shoulders, 2 + 2 at leaf centres.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    leaves(p, false)
}
