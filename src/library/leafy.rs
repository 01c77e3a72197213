//! The leaf geometry shared by [`super::leafy_straight`] and [`super::leafy_curved`] (after
//! Ekaterina Lukasheva's Leafy designs, paper Fig. 10 rows 3-4, Fig. 4 row 3). Leaves lie in
//! chains along the tilted lattice vector a = period (cos tilt, sin tilt); chains are stacked
//! by b = (0, row). Each leaf has an outline (M) through its two tips and two shoulders, a
//! midrib (V) from tip to tip through its centre, a cross vein (M) from shoulder to shoulder
//! through the centre, and is joined by a stem (M) to the next leaf of its chain and by an
//! outer vein (V) from its upper shoulder to the lower shoulder of the leaf above.
//!
//! Tips and shoulders are degree-4 vertices with three M and one V. The centre has two M and
//! two V (the 2-fold rotation about it forces this): not flat-foldable there.
//!
//! Symmetry: 2-fold rotation about a leaf centre; the vertical stacking of tilted chains
//! leaves no mirror. The paper's Leafy materials are orthotropic with membrane and bending
//! axes that differ, which a pattern with only this rotation allows.

use glam::DVec2;

use super::ops::{arc, crease, polyline, segment};
use super::{Built, LibraryError, ParamSpec, Params, Symmetry, at};
use crate::pattern::Assignment::{Mountain as M, Valley as V};
use crate::pattern::lattice::Lattice;

pub(crate) const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "period",
        default: 0.02,
        min: 0.008,
        max: 0.08,
        unit: "m",
        description: "distance between leaf centres along a chain",
    },
    ParamSpec {
        name: "row",
        default: 0.012,
        min: 0.004,
        max: 0.02,
        unit: "m",
        description: "vertical distance between chains",
    },
    ParamSpec {
        name: "tilt",
        default: 20.0,
        min: 0.0,
        max: 35.0,
        unit: "deg",
        description: "angle of the chains to the x axis",
    },
    ParamSpec {
        name: "leaf",
        default: 0.7,
        min: 0.3,
        max: 0.9,
        unit: "-",
        description: "leaf length over the period",
    },
    ParamSpec {
        name: "width",
        default: 0.5,
        min: 0.1,
        max: 0.75,
        unit: "-",
        description: "leaf half-width over half the row distance",
    },
];

/// Builds the leaves; `curved` draws the outline as circular arcs through tips and shoulders,
/// otherwise as straight segments.
pub(crate) fn build(p: &Params, curved: bool) -> Result<Built, LibraryError> {
    let (lam, h, tilt, f, w) = (
        p.get("period"),
        p.get("row"),
        p.get("tilt").to_radians(),
        p.get("leaf"),
        p.get("width"),
    );
    let hw = 0.5 * w * h;
    let half = 0.5 * f * lam;
    if 2.0 * hw > 0.8 * h * tilt.cos() || lam < 0.5 * h || lam > 8.0 * h || hw > 1.2 * half {
        return Err(LibraryError::Incompatible {
            family: p.family().into(),
            message: format!(
                "leaves would touch the next chain or be too round: need width x row <= 0.8 row cos(tilt), half-width <= 1.2 x half leaf length, period within [row / 2, 8 row] (period = {lam} m, row = {h} m)"
            ),
        });
    }
    let lattice = Lattice {
        a: lam * DVec2::new(tilt.cos(), tilt.sin()),
        b: DVec2::new(0.0, h),
    };
    let t = DVec2::new(tilt.cos(), tilt.sin());
    let n = t.perp();
    let c = at(&lattice, 0.45, 0.5);
    let (tl, tr) = (c - half * t, c + half * t);
    let (st, sb) = (c + hw * n, c - hw * n);
    let mut creases = Vec::new();
    if curved {
        // Circle through tl, st, tr: radius R = (half^2 + hw^2) / (2 hw); the sagitta of a
        // sub-arc of chord l is R - sqrt(R^2 - l^2 / 4).
        let r = (half * half + hw * hw) / (2.0 * hw);
        let sag = |a: DVec2, b: DVec2| {
            let l = (b - a).length();
            r - (r * r - 0.25 * l * l).sqrt()
        };
        creases.push(crease("outline-upper-0", M, arc(tl, st, sag(tl, st))));
        creases.push(crease("outline-upper-1", M, arc(st, tr, sag(st, tr))));
        creases.push(crease("outline-lower-0", M, arc(tl, sb, -sag(tl, sb))));
        creases.push(crease("outline-lower-1", M, arc(sb, tr, -sag(sb, tr))));
    } else {
        creases.push(crease("outline-upper", M, polyline(&[tl, st, tr])));
        creases.push(crease("outline-lower", M, polyline(&[tl, sb, tr])));
    }
    creases.push(crease("midrib-0", V, segment(tl, c)));
    creases.push(crease("midrib-1", V, segment(c, tr)));
    creases.push(crease("vein-0", M, segment(st, c)));
    creases.push(crease("vein-1", M, segment(c, sb)));
    creases.push(crease("stem", M, segment(tr, tl + lattice.a)));
    creases.push(crease("outer-vein", V, segment(st, sb + lattice.b)));
    Ok(Built {
        lattice,
        creases,
        symmetry: Symmetry::none().rotation(c, 2),
    })
}
