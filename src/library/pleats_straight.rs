//! Parallel straight pleats: M and V creases along y, `width` apart (the corrugation of
//! `patterns/pleat.toml`, which this generator reproduces at its defaults). Flat-foldable.
//!
//! Symmetry: 2-fold rotation about a point of the M crease, mirrors along the M crease and
//! across it: orthotropic (the paper's extreme directional contrast, Fig. 10 row 6).

use glam::DVec2;

use super::ops::{crease, segment};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry};
use crate::pattern::Assignment::{Mountain as M, Valley as V};
use crate::pattern::lattice::Lattice;

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "width",
        default: 0.01,
        min: 0.002,
        max: 0.05,
        unit: "m",
        description: "distance between neighbouring M and V creases",
    },
    ParamSpec {
        name: "length",
        default: 0.02,
        min: 0.0025,
        max: 0.1,
        unit: "m",
        description: "cell length along the creases",
    },
];

pub const FAMILY: Family = Family {
    name: "pleats-straight",
    description: "Parallel straight pleats: M and V creases along y.",
    follows: "the classic corrugation; flat-foldable.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    let (w, l) = (p.get("width"), p.get("length"));
    if l < 0.25 * w || l > 10.0 * w {
        return Err(LibraryError::Incompatible {
            family: p.family().into(),
            message: format!(
                "length = {l} m must lie between width / 4 and 10 width (width = {w} m) for a meshable cell"
            ),
        });
    }
    let x = |k: f64| DVec2::new(k * w, 0.0);
    let up = DVec2::new(0.0, l);
    Ok(Built {
        lattice: Lattice {
            a: DVec2::new(2.0 * w, 0.0),
            b: up,
        },
        creases: vec![
            crease("mountain", M, segment(x(0.5), x(0.5) + up)),
            crease("valley", V, segment(x(1.5), x(1.5) + up)),
        ],
        symmetry: Symmetry::none()
            .rotation(DVec2::new(0.5 * w, 0.5 * l), 2)
            .mirror(DVec2::new(0.0, 0.5 * l), 0.0, 0.0)
            .mirror(x(0.5), 90.0, 0.0),
    })
}
