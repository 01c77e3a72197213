//! Stacked sine waves (paper Fig. 5): creases y = y_k + amplitude sin(2 pi x / wavelength),
//! rows `spacing` apart, alternately M and V, all in phase. Each wave is four cubic Hermite
//! pieces (Beziers through the quarter-period points with the sine's tangents; within 0.6 % of
//! the amplitude of the sine). At zero amplitude the rows are straight segments: the
//! straight-pleat pattern the paper's Fig. 5 starts from.
//!
//! Symmetry: 2-fold rotation about a zero crossing of the M wave, a mirror through the crests
//! (90 deg) and a glide reflection along the M wave's axis (0 deg, glide half a wavelength):
//! orthotropic.

use glam::DVec2;

use super::ops::{crease, hermite, segment};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry};
use crate::pattern::Assignment::{Mountain as M, Valley as V};
use crate::pattern::lattice::Lattice;

const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "amplitude",
        default: 0.003,
        min: 0.0,
        max: 0.0075,
        unit: "m",
        description: "wave amplitude (0 = straight pleats)",
    },
    ParamSpec {
        name: "wavelength",
        default: 0.02,
        min: 0.008,
        max: 0.1,
        unit: "m",
        description: "wave period along x",
    },
    ParamSpec {
        name: "spacing",
        default: 0.005,
        min: 0.002,
        max: 0.04,
        unit: "m",
        description: "distance between neighbouring M and V rows along y",
    },
];

pub const FAMILY: Family = Family {
    name: "sine-waves",
    description: "Stacked sine waves: in-phase sine creases along x, rows alternately M and V.",
    follows: "the paper's curved-crease sine-wave pattern (Fig. 5); amplitude 0 gives straight pleats.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    let (amp, lam, w) = (p.get("amplitude"), p.get("wavelength"), p.get("spacing"));
    if lam < 0.5 * w || lam > 20.0 * w {
        return Err(LibraryError::Incompatible {
            family: p.family().into(),
            message: format!(
                "wavelength = {lam} m must lie within [spacing / 2, 20 spacing] (spacing = {w} m) for a meshable cell"
            ),
        });
    }
    let k = std::f64::consts::TAU / lam;
    if amp * k > 2.5 {
        return Err(LibraryError::Incompatible {
            family: p.family().into(),
            message: format!(
                "amplitude = {amp} m is too large for wavelength = {lam} m: the steepest slope 2 pi amplitude / wavelength = {:.2} must stay below 2.5",
                amp * k
            ),
        });
    }
    // Exact sine and cosine at the quarter-period points.
    let sin = [0.0, 1.0, 0.0, -1.0, 0.0];
    let cos = [1.0, 0.0, -1.0, 0.0, 1.0];
    let dx = 0.25 * lam;
    let mut creases = Vec::new();
    for (row, asg, name) in [(0.5, M, "mountain"), (1.5, V, "valley")] {
        let y0 = row * w;
        if amp == 0.0 {
            creases.push(crease(
                name,
                asg,
                segment(DVec2::new(0.0, y0), DVec2::new(lam, y0)),
            ));
            continue;
        }
        for i in 0..4 {
            let pt = |j: usize| DVec2::new(j as f64 * dx, y0 + amp * sin[j]);
            let tan = |j: usize| DVec2::new(dx, dx * amp * k * cos[j]);
            creases.push(crease(
                format!("{name}-{i}"),
                asg,
                hermite(pt(i), tan(i), pt(i + 1), tan(i + 1)),
            ));
        }
    }
    Ok(Built {
        lattice: Lattice {
            a: DVec2::new(lam, 0.0),
            b: DVec2::new(0.0, 2.0 * w),
        },
        creases,
        symmetry: Symmetry::none()
            .rotation(DVec2::new(0.0, 0.5 * w), 2)
            .mirror(DVec2::new(0.25 * lam, 0.0), 90.0, 0.0)
            .mirror(DVec2::new(0.0, 0.5 * w), 0.0, 0.5 * lam),
    })
}
