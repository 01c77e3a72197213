//! Huffman-style lens tessellation (after Huffman's lens designs, paper Fig. 10 row 5 and
//! Fig. 6). Rows of lenses along x, each lens two circular arcs (M) between two tips, with a
//! straight V crease along its axis from tip to tip and a straight M crease from each tip to
//! the next lens; alternate rows shifted by half a period (brick layout).
//!
//! Each tip is a degree-4 vertex symmetric about the axis, like a Miura vertex: Kawasaki holds
//! for the crease tangents and the odd crease (Maekawa 3-1) is the axis inside the lens,
//! between the two smaller sectors. Stretching along x straightens the lenses (the lever the
//! paper gives for its Poisson ratio near -12). The sheet between rows bends as curved-crease
//! facets.
//!
//! Symmetry: 2-fold rotation about a lens centre, mirrors along the lens axis (0 deg) and
//! across it (90 deg): orthotropic.

use glam::DVec2;

use super::ops::{arc, crease, segment};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry};
use crate::pattern::Assignment::{Mountain as M, Valley as V};
use crate::pattern::lattice::Lattice;

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "period",
        default: 0.02,
        min: 0.008,
        max: 0.035,
        unit: "m",
        description: "distance between lens centres along a row",
    },
    ParamSpec {
        name: "row",
        default: 0.01,
        min: 0.006,
        max: 0.04,
        unit: "m",
        description: "distance between neighbouring rows",
    },
    ParamSpec {
        name: "lens",
        default: 0.6,
        min: 0.2,
        max: 0.9,
        unit: "-",
        description: "lens length over the period",
    },
    ParamSpec {
        name: "bulge",
        default: 0.2,
        min: 0.05,
        max: 0.28,
        unit: "-",
        description: "lens half-width (arc sagitta) over the lens length",
    },
];

pub const FAMILY: Family = Family {
    name: "huffman-lens",
    description: "Huffman-style lens tessellation: rows of arc lenses (M) with V axes, joined tip to tip by M creases, brick layout.",
    follows: "Huffman's lens tessellation (paper Fig. 10 row 5), own geometry; Miura-like tips, Kawasaki and Maekawa hold.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    let (lam, h, f, bulge) = (p.get("period"), p.get("row"), p.get("lens"), p.get("bulge"));
    if lam < 0.5 * h || lam > 10.0 * h {
        return Err(LibraryError::Incompatible {
            family: p.family().into(),
            message: format!("period = {lam} m must lie within [row / 2, 10 row] (row = {h} m)"),
        });
    }
    let sag = bulge * f * lam;
    if sag > 0.45 * h {
        return Err(LibraryError::Incompatible {
            family: p.family().into(),
            message: format!(
                "lenses reach the next row: half-width bulge x lens x period = {sag:.3e} m must stay below 0.45 row = {:.3e} m; lower bulge, lens or period, or raise row",
                0.45 * h
            ),
        });
    }
    let mut creases = Vec::new();
    for r in 0..2 {
        let y = (r as f64 + 0.5) * h;
        let xc = (0.25 + 0.5 * r as f64) * lam;
        let tl = DVec2::new(xc - 0.5 * f * lam, y);
        let tr = DVec2::new(xc + 0.5 * f * lam, y);
        creases.push(crease(format!("lens-{r}-upper"), M, arc(tl, tr, sag)));
        creases.push(crease(format!("lens-{r}-lower"), M, arc(tl, tr, -sag)));
        creases.push(crease(format!("axis-{r}"), V, segment(tl, tr)));
        creases.push(crease(
            format!("link-{r}"),
            M,
            segment(tr, tl + DVec2::new(lam, 0.0)),
        ));
    }
    Ok(Built {
        lattice: Lattice {
            a: DVec2::new(lam, 0.0),
            b: DVec2::new(0.0, 2.0 * h),
        },
        creases,
        symmetry: Symmetry::none()
            .rotation(DVec2::new(0.25 * lam, 0.5 * h), 2)
            .mirror(DVec2::new(0.0, 0.5 * h), 0.0, 0.0)
            .mirror(DVec2::new(0.25 * lam, 0.0), 90.0, 0.0),
    })
}
