//! The folded-geometry panel of a Fig. 9 row: a shaded orthographic view of a tiled patch of
//! the folded sheet (paper Figs. 9-11 start each row with such a snapshot).
//!
//! View: the camera looks down at `ELEVATION_DEG` from the direction `AZIMUTH_DEG` (measured
//! like the polar plots, counter-clockwise from x). Triangles are drawn far to near (painter's
//! algorithm: exact for a height-field-like sheet seen from above, which a plate-like folded
//! sheet is up to overhangs at steep folds). Two-sided shading: the side whose normal faces the
//! camera gets the front colour, the other the back colour, each lit by a Lambert term
//! `0.35 + 0.65 |n . l|` with a light over the viewer's left shoulder, so both sides of a steep
//! fold stay readable and distinct.

use glam::DVec3;
use plotters::prelude::*;

use super::{PANEL_H, PANEL_W, Painter, PlotError, Pt};
use crate::mesh::obj::TiledMesh;

const AZIMUTH_DEG: f64 = -60.0;
const ELEVATION_DEG: f64 = 35.0;
const FRONT: (f64, f64, f64) = (120.0, 170.0, 215.0);
const BACK: (f64, f64, f64) = (235.0, 180.0, 120.0);

/// Orthonormal view frame: screen right, screen up, and the direction toward the camera.
fn view_frame() -> (DVec3, DVec3, DVec3) {
    let (az, el) = (AZIMUTH_DEG.to_radians(), ELEVATION_DEG.to_radians());
    let toward = DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
    let right = DVec3::Z.cross(toward).normalize();
    let up = toward.cross(right);
    (right, up, toward)
}

fn shade(base: (f64, f64, f64), lambert: f64) -> RGBColor {
    let f = 0.35 + 0.65 * lambert.clamp(0.0, 1.0);
    let c = |v: f64| (v * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(c(base.0), c(base.1), c(base.2))
}

/// Draws the panel at `origin` (scale-1 units); `subtitle` says what is shown (e.g. "2 x 2
/// cells").
pub(super) fn draw_folded<DB: DrawingBackend>(
    p: &Painter<DB>,
    origin: Pt,
    mesh: &TiledMesh,
    subtitle: &str,
) -> Result<(), PlotError> {
    let (ox, oy) = origin;
    p.panel_header(origin, "Folded geometry", subtitle)?;
    let (right, up, toward) = view_frame();
    let light = (toward + 0.6 * up - 0.5 * right).normalize();
    let screen: Vec<(f64, f64)> = mesh
        .positions
        .iter()
        .map(|x| (x.dot(right), x.dot(up)))
        .collect();
    let finite = |v: &(f64, f64)| v.0.is_finite() && v.1.is_finite();
    if screen.is_empty() || !screen.iter().all(finite) {
        return Ok(());
    }
    let (mut lo, mut hi) = (screen[0], screen[0]);
    for &(x, y) in &screen {
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    let (box_w, box_h) = (PANEL_W - 30.0, PANEL_H - 58.0 - 30.0);
    let ext = (hi.0 - lo.0, hi.1 - lo.1);
    if !(ext.0 > 0.0 && ext.1 > 0.0) {
        return Ok(());
    }
    let s = (box_w / ext.0).min(box_h / ext.1);
    let (cx, cy) = (ox + PANEL_W / 2.0, oy + 58.0 + box_h / 2.0);
    let mid = ((lo.0 + hi.0) / 2.0, (lo.1 + hi.1) / 2.0);
    let map = |v: (f64, f64)| (cx + (v.0 - mid.0) * s, cy - (v.1 - mid.1) * s);

    // Far to near.
    let mut order: Vec<(f64, usize)> = mesh
        .triangles
        .iter()
        .enumerate()
        .map(|(t, tri)| {
            let depth: f64 = tri
                .iter()
                .map(|&v| mesh.positions[v as usize].dot(toward))
                .sum();
            (depth, t)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, t) in order {
        let [a, b, c] = mesh.triangles[t].map(|v| mesh.positions[v as usize]);
        let n = (b - a).cross(c - a);
        let len = n.length();
        if !(len > 0.0) {
            continue;
        }
        let n = n / len;
        let facing = n.dot(toward);
        let base = if facing >= 0.0 { FRONT } else { BACK };
        let lit = n.dot(light).abs();
        let pts: Vec<Pt> = mesh.triangles[t]
            .iter()
            .map(|&v| map(screen[v as usize]))
            .collect();
        p.polygon(&pts, shade(base, lit))?;
    }
    Ok(())
}
