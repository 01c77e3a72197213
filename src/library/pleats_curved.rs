//! Parallel curved pleats: the straight pleats of [`super::pleats_straight`] with each crease a
//! smooth wave of circular arcs (two tangent-continuous arcs per wavelength, alternately bowing
//! to +x and -x), M and V waves in phase, `width` apart. `turn` is the angle between the
//! crease tangent and the y axis at the inflection points (0 = straight pleats).
//!
//! Follows the paper's curved-crease counterpart of parallel pleats (Fig. 11 row 2). Every
//! crease is a translate of one smooth curve, there are no vertices, and each pleat is the
//! curved-crease fold of a strip; the facets bend into cylinders along the arcs.
//!
//! Symmetry: 2-fold rotation about an inflection point of the M crease, a mirror through the
//! arc apexes (0 deg) and a glide reflection along the crease axis (90 deg, glide half a
//! wavelength): orthotropic.

use glam::DVec2;

use super::ops::{arc, crease, segment};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry};
use crate::pattern::Assignment::{Mountain as M, Valley as V};
use crate::pattern::lattice::Lattice;

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "width",
        default: 0.01,
        min: 0.004,
        max: 0.05,
        unit: "m",
        description: "distance between neighbouring M and V creases",
    },
    ParamSpec {
        name: "wavelength",
        default: 0.02,
        min: 0.005,
        max: 0.05,
        unit: "m",
        description: "period of the waves along y",
    },
    ParamSpec {
        name: "turn",
        default: 30.0,
        min: 0.0,
        max: 60.0,
        unit: "deg",
        description: "tangent angle to the y axis at the inflection points (0 = straight)",
    },
];

pub const FAMILY: Family = Family {
    name: "pleats-curved",
    description: "Parallel curved pleats: M and V waves of circular arcs along y, in phase.",
    follows: "the paper's curved parallel pleats (Fig. 11 row 2): translates of one smooth arc wave, no vertices.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    let (w, lam, turn) = (
        p.get("width"),
        p.get("wavelength"),
        p.get("turn").to_radians(),
    );
    // Arc over a chord of lam / 2 with half-angle `turn`: sagitta (lam / 4) tan(turn / 2).
    let sag = 0.25 * lam * (0.5 * turn).tan();
    if 2.0 * sag > 0.8 * w || lam < 0.25 * w || lam > 10.0 * w {
        return Err(LibraryError::Incompatible {
            family: p.family().into(),
            message: format!(
                "wave amplitude 2 x {sag:.3e} m must stay below 0.8 width = {:.3e} m and wavelength = {lam} m within [width / 4, 10 width]; lower turn or wavelength, or raise width",
                0.8 * w
            ),
        });
    }
    let mut creases = Vec::new();
    for (k, asg, name) in [(0.5, M, "mountain"), (1.5, V, "valley")] {
        let x = k * w;
        let pts = [0.0, 0.5, 1.0].map(|t| DVec2::new(x, t * lam));
        if sag == 0.0 {
            creases.push(crease(name, asg, segment(pts[0], pts[2])));
            continue;
        }
        // Upwards: bow to +x (right of travel, negative sagitta), then to -x.
        creases.push(crease(format!("{name}-0"), asg, arc(pts[0], pts[1], -sag)));
        creases.push(crease(format!("{name}-1"), asg, arc(pts[1], pts[2], sag)));
    }
    Ok(Built {
        lattice: Lattice {
            a: DVec2::new(2.0 * w, 0.0),
            b: DVec2::new(0.0, lam),
        },
        creases,
        symmetry: Symmetry::none()
            .rotation(DVec2::new(0.5 * w, 0.5 * lam), 2)
            .mirror(DVec2::new(0.0, 0.25 * lam), 0.0, 0.0)
            .mirror(DVec2::new(0.5 * w, 0.0), 90.0, 0.5 * lam),
    })
}
