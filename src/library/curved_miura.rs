//! Curved Miura-ori: the Miura cell of [`super::miura_ori`] with every zigzag segment replaced
//! by a circular arc (a cubic Bezier) bowing towards +x, its sagitta `curvature` times the
//! segment length; the straight row lines stay straight and keep Miura's M/V. At zero
//! curvature it is the Miura-ori.
//!
//! Follows the curved-crease Miura variants (arcs in place of the zigzag, as in Gattas and
//! You's curved-crease Miura-base designs). The vertices keep Miura's assignment but their
//! crease tangents no longer satisfy Kawasaki exactly (the arc tangents turn by the arc
//! half-angle), so the facets must bend: foldability is expected, not proven.
//!
//! Symmetry: the mirror along the row line y = b sin(gamma)/2 only (all arcs bow the same
//! way, which removes the 2-fold rotation): orthotropic. The paper's Fig. 11 shears this
//! pattern ([`super::sheared_curved_miura`]) to remove the mirror.

use super::miura_ori::{MiuraGeometry, PARAMS as MIURA};
use super::ops::{arc, crease, segment};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry};
use crate::pattern::Assignment::{Mountain as M, Valley as V};
use crate::pattern::Crease;

pub(crate) const PARAMS: &[ParamSpec] = &[
    MIURA[0],
    MIURA[1],
    MIURA[2],
    ParamSpec {
        name: "curvature",
        default: 0.1,
        min: 0.0,
        max: 0.15,
        unit: "-",
        description: "arc sagitta over zigzag segment length (0 = straight Miura-ori)",
    },
];

pub const FAMILY: Family = Family {
    name: "curved-miura",
    description: "Curved Miura-ori: zigzag segments replaced by arcs bowing the same way.",
    follows: "Miura-ori with arc zigzags (curved-crease Miura); M/V as Miura, tangents not Kawasaki-exact.",
    params: PARAMS,
    build,
};

/// The creases of the curved Miura cell.
pub(crate) fn creases(g: &MiuraGeometry, k: f64) -> Vec<Crease> {
    let mut out = Vec::new();
    for (z, asg, name) in [(0, M, "zigzag-0"), (1, V, "zigzag-1")] {
        let pts = g.zigzag[z];
        for (s, half) in [(0, "lower"), (1, "upper")] {
            let (p, q) = (pts[s], pts[s + 1]);
            // Bow towards +x: the lower segment runs up-right (+x is on its right), the
            // upper one up-left (+x on its right too).
            let sag = -k * (q - p).length();
            out.push(crease(format!("{name}-{half}"), asg, arc(p, q, sag)));
        }
    }
    for ((id, a, b), s) in g.row_segments().into_iter().zip([V, M, M, V]) {
        out.push(crease(id, s, segment(a, b)));
    }
    out
}

/// Checks that the arcs keep rising (each a graph over y, so neighbouring zigzags, which are
/// horizontal translates, cannot cross).
pub(crate) fn check_rising(p: &Params) -> Result<(), LibraryError> {
    let half = (2.0 * (2.0 * p.get("curvature")).atan()).to_degrees();
    if p.get("gamma") - half < 2.0 {
        return Err(LibraryError::Incompatible {
            family: p.family().into(),
            message: format!(
                "gamma = {} deg is too small for curvature = {}: the arcs (half-angle {half:.1} deg) would turn back; raise gamma or lower curvature",
                p.get("gamma"),
                p.get("curvature")
            ),
        });
    }
    Ok(())
}

fn build(p: &Params) -> Result<Built, LibraryError> {
    check_rising(p)?;
    let g = MiuraGeometry::new(p)?;
    let symmetry = if p.get("curvature") == 0.0 {
        g.symmetry()
    } else {
        Symmetry::none().mirror(glam::DVec2::new(0.0, 0.5 * g.bs), 0.0, 0.0)
    };
    Ok(Built {
        lattice: g.lattice,
        creases: creases(&g, p.get("curvature")),
        symmetry,
    })
}
