//! Eggbox mode of the Miura geometry: the crease lines of [`super::miura_ori`] with the other
//! flat-foldable assignment of its degree-4 vertices (the "eggbox" mode of Pratapa, Liu and
//! Paulino, PRL 2019, "Poisson's ratio switch by breaking mountain-valley assignment"): each
//! straight row line is all M or all V (rows alternate), and along each zigzag the segments
//! alternate M, V, so at every vertex the two collinear row segments agree and the two zigzag
//! segments differ (Maekawa 3-1; the odd crease bounds the two gamma sectors, so
//! Big-Little-Big holds). Adjacent zigzags are opposite, so each row of facets corrugates.
//!
//! What the fold simulation shows: from the flat sheet this branch starts tangent to folding
//! the straight row lines alone (at a vertex whose row creases are collinear and fold alike,
//! the zigzag creases stay at zero to first order), so the crease-mode fold gives a pleat
//! (nu_mem from -9.4 across the rows to +0.30 along them), not the egg-box; the classic,
//! non-developable egg-box with its positive in-plane Poisson ratio is [`super::eggbox_grid`],
//! pressed into shape.
//!
//! Symmetry: a glide reflection along the row line y = b sin(gamma)/2 (glide a); no rotation
//! keeps M/V. Orthotropic.

use glam::DVec2;

use super::miura_ori::{MiuraGeometry, PARAMS};
use super::ops::{crease, segment};
use super::{Built, Family, LibraryError, Params, Symmetry};
use crate::pattern::Assignment::{Mountain as M, Valley as V};

pub const FAMILY: Family = Family {
    name: "eggbox",
    description: "Eggbox mode of the Miura geometry: rows all-M / all-V, zigzags alternating per segment; from flat it folds as a pleat along its rows (the true egg-box is eggbox-grid).",
    follows: "the eggbox mode of the Morph pattern (Pratapa, Liu, Paulino 2019); Maekawa and Big-Little-Big hold.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    let g = MiuraGeometry::new(p)?;
    let mut creases = Vec::new();
    for (z, lower, upper) in [(0, M, V), (1, V, M)] {
        let pts = g.zigzag[z];
        creases.push(crease(
            format!("zigzag-{z}-lower"),
            lower,
            segment(pts[0], pts[1]),
        ));
        creases.push(crease(
            format!("zigzag-{z}-upper"),
            upper,
            segment(pts[1], pts[2]),
        ));
    }
    for ((id, a, b), s) in g.row_segments().into_iter().zip([M, M, V, V]) {
        creases.push(crease(id, s, segment(a, b)));
    }
    Ok(Built {
        lattice: g.lattice,
        creases,
        symmetry: Symmetry::none().mirror(DVec2::new(0.0, 0.5 * g.bs), 0.0, g.a),
    })
}
