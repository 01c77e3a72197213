//! Sheared curved Miura-ori (paper Fig. 11, row 1): the curved Miura cell of
//! [`super::curved_miura`] under the shear x' = x + shear (y - b sin gamma), which keeps the
//! row lines horizontal and leans the zigzags. The shear removes the mirror, leaving no
//! symmetry but the lattice translations: anisotropic membrane and bending stiffness, and the
//! stretch-bending coupling of the paper's Fig. 7d.
//!
//! As for the paper's version, shearing breaks Kawasaki at the vertices; the facets bend.

use super::curved_miura::{PARAMS as CURVED, check_rising, creases};
use super::miura_ori::MiuraGeometry;
use super::ops::{Affine, map_crease};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry};
use crate::pattern::lattice::Lattice;

const PARAMS: &[ParamSpec] = &[
    CURVED[0],
    CURVED[1],
    CURVED[2],
    CURVED[3],
    ParamSpec {
        name: "shear",
        default: 0.25,
        min: -0.6,
        max: 0.6,
        unit: "-",
        description: "shear factor dx/dy applied to the whole cell (0 = curved Miura-ori)",
    },
];

pub const FAMILY: Family = Family {
    name: "sheared-curved-miura",
    description: "Sheared curved Miura-ori: the curved Miura cell sheared along the row lines, no mirror left.",
    follows: "the paper's skewed curved Miura-ori (Fig. 11 row 1); shear breaks Kawasaki, facets bend.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    check_rising(p)?;
    let g = MiuraGeometry::new(p)?;
    let f = Affine::shear_x(p.get("shear"), g.bs);
    let lattice = Lattice {
        a: f.m * g.lattice.a,
        b: f.m * g.lattice.b,
    };
    let creases = creases(&g, p.get("curvature"))
        .iter()
        .map(|c| map_crease(c, &f))
        .collect();
    let symmetry = if p.get("shear") == 0.0 {
        Symmetry::none().mirror(glam::DVec2::new(0.0, 0.5 * g.bs), 0.0, 0.0)
    } else {
        Symmetry::none()
    };
    Ok(Built {
        lattice,
        creases,
        symmetry,
    })
}
