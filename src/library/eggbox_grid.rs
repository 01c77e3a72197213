//! The classic egg-box (Schenk and Guest 2013, "Geometry of Miura-folded metamaterials"): a
//! square grid of straight crease lines, `side` apart, alternately M and V in both directions.
//! Every square facet stays planar in the egg-box shape: lifted by the height field
//! `z = (depth / 2) (T(x) + T(y))`, with `T` the triangle wave that is +1 on the M lines and -1 on
//! the V lines, each facet's corner heights are `depth (1, 0, -1, 0)` and linear across it.
//!
//! The egg-box is *not developable*: its vertices have a sector-angle sum below 2 pi (peaks and
//! pits), so from the flat grid a fold can only bend along one family of lines at a time (the
//! crease-mode fold gives a pleat). It is made by pressing (thermoforming) a sheet, which
//! [`pressed_state`] models: the flat mesh lifted onto the egg-box surface, the in-plane
//! positions kept, the facets stretched. Homogenize that state with the full plastic reset (the
//! formed shape is stress free); its in-plane Poisson ratio is positive, unlike every folded
//! pattern (paper Sec. 6.3).
//!
//! Symmetry: 4-fold rotation about a crossing of two M lines, mirrors along the lines:
//! tetragonal.

use glam::{DVec2, DVec3};

use super::ops::{crease, segment};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry};
use crate::mesh::PeriodicMesh;
use crate::pattern::Assignment::{Mountain as M, Valley as V};
use crate::pattern::lattice::Lattice;
use crate::shell::config::CellConfig;

const PARAMS: &[ParamSpec] = &[ParamSpec {
    name: "side",
    default: 0.01,
    min: 0.002,
    max: 0.05,
    unit: "m",
    description: "distance between neighbouring crease lines (square facets)",
}];

pub const FAMILY: Family = Family {
    name: "eggbox-grid",
    description: "Classic egg-box: square grid of straight lines, alternately M and V; not developable (folds as a pleat), pressed into shape by `foldmat pattern eggbox-grid --pressed-state`.",
    follows: "the egg-box of Schenk and Guest (2013): planar square facets on z = d/2 (T(x) + T(y)); positive in-plane Poisson ratio when pressed.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    let s = p.get("side");
    let x = |k: f64| DVec2::new(k * s, 0.0);
    let y = |k: f64| DVec2::new(0.0, k * s);
    let (across, up) = (x(2.0), y(2.0));
    Ok(Built {
        lattice: Lattice { a: across, b: up },
        creases: vec![
            crease("x-mountain", M, segment(x(0.5), x(0.5) + up)),
            crease("x-valley", V, segment(x(1.5), x(1.5) + up)),
            crease("y-mountain", M, segment(y(0.5), y(0.5) + across)),
            crease("y-valley", V, segment(y(1.5), y(1.5) + across)),
        ],
        symmetry: Symmetry::none()
            .rotation(DVec2::new(0.5 * s, 0.5 * s), 4)
            .mirror(x(0.5), 90.0, 0.0)
            .mirror(y(0.5), 0.0, 0.0),
    })
}

/// Depth of the pressed egg-box per crease spacing used by `foldmat pattern eggbox-grid
/// --pressed-state` (peaks at +depth, pits at -depth: facet slopes of about 17 degrees).
pub const PRESS_DEPTH_PER_SIDE: f64 = 0.3;

/// The triangle wave of period `2 side`: +1 at `side / 2` (the M lines), -1 at `3 side / 2`.
fn triangle_wave(u: f64, side: f64) -> f64 {
    let t = (u - 0.5 * side).rem_euclid(2.0 * side) / side;
    1.0 - 2.0 * t.min(2.0 - t)
}

/// The flat mesh of an `eggbox-grid` pattern with crease spacing `side` lifted onto the egg-box
/// surface `z = (depth / 2) (T(x) + T(y))` (module docs): in-plane positions and tiling vectors
/// kept, so each facet is planar and stretched. Peaks (crossings of two M lines) rise to
/// `+depth`, pits (two V lines) sink to `-depth`, the other crossings stay at 0.
pub fn pressed_state(mesh: &PeriodicMesh, side: f64, depth: f64) -> CellConfig {
    let mut config = CellConfig::flat(mesh);
    for (x, p) in config.positions.iter_mut().zip(&mesh.rest_positions) {
        let z = 0.5 * depth * (triangle_wave(p.x, side) + triangle_wave(p.y, side));
        *x = DVec3::new(p.x, p.y, z);
    }
    config
}
