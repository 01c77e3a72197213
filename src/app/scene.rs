//! What the 3D view uploads: the folded cell tiled `n x m` ([`crate::mesh::obj::tile`]) as a
//! flat-shaded triangle list with front and back colours, plus crease and wireframe lines,
//! centred at the origin, in f32.

use std::collections::HashSet;

use glam::DVec3;

use super::state::{ColorMode, ViewSettings};
use crate::mesh::PeriodicMesh;
use crate::mesh::obj::tile;
use crate::pattern::Assignment;
use crate::shell::config::CellConfig;

/// Paper colour of the front (+z, the side the designer draws on).
pub const FRONT: [f32; 3] = [0.93, 0.88, 0.76];
/// Paper colour of the back.
pub const BACK: [f32; 3] = [0.55, 0.66, 0.78];
/// Wireframe colour.
pub const WIRE: [f32; 3] = [0.25, 0.25, 0.25];

/// sRGB byte colour to linear-ish float (the view works in sRGB output, so no conversion).
pub fn rgb(c: [u8; 3]) -> [f32; 3] {
    c.map(|x| x as f32 / 255.0)
}

/// One triangle-list vertex: position, normal, front colour, back colour (12 floats).
pub type SceneVertex = [f32; 12];
/// One line-list vertex: position, colour (6 floats).
pub type LineVertex = [f32; 6];

/// The scene.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Triangle list (three vertices per triangle), flat normals.
    pub triangles: Vec<SceneVertex>,
    /// Line list: crease lines (and the wireframe when asked for).
    pub lines: Vec<LineVertex>,
    /// Radius of the bounding sphere about the origin.
    pub radius: f32,
    /// Range of the colour field (`None` in M/V mode).
    pub field_range: Option<(f64, f64)>,
}

/// A colour-blind-safe sequential map (viridis, 5 stops) of t in \[0, 1\].
pub fn colormap(t: f64) -> [f32; 3] {
    const STOPS: [[f32; 3]; 5] = [
        [0.267, 0.005, 0.329],
        [0.230, 0.322, 0.546],
        [0.128, 0.567, 0.551],
        [0.369, 0.789, 0.383],
        [0.993, 0.906, 0.144],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    } as f32
        * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f32;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [
        a[0] + f * (b[0] - a[0]),
        a[1] + f * (b[1] - a[1]),
        a[2] + f * (b[2] - a[2]),
    ]
}

/// Builds the scene of `config` tiled by `view.tiles`; `field` holds one value per cell
/// triangle for the field colour modes.
pub fn build_scene(
    mesh: &PeriodicMesh,
    config: &CellConfig,
    view: &ViewSettings,
    field: Option<&[f64]>,
) -> Scene {
    let n = [view.tiles[0].max(1), view.tiles[1].max(1)];
    let t = tile(mesh, &config.positions, config.ta, config.tb, n);
    let (lo, hi) = t.positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let centre = 0.5 * (lo + hi);
    let radius = (0.5 * (hi - lo).length()) as f32;
    let p32 = |p: DVec3| {
        let q = p - centre;
        [q.x as f32, q.y as f32, q.z as f32]
    };
    let field = field.filter(|f| f.len() == mesh.triangles.len());
    let field_range = match (view.color_mode, field) {
        (ColorMode::MountainValley, _) | (_, None) => None,
        (_, Some(f)) => {
            let max = f
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .fold(0.0, f64::max);
            Some((0.0, max))
        }
    };
    let mut triangles = Vec::with_capacity(t.triangles.len() * 3);
    for (tri, &(src, _)) in t.triangles.iter().zip(&t.triangle_source) {
        let [a, b, c] = tri.map(|v| t.positions[v as usize]);
        let nrm = (b - a).cross(c - a).normalize_or_zero();
        let nrm = [nrm.x as f32, nrm.y as f32, nrm.z as f32];
        let (front, back) = match (field, field_range) {
            (Some(f), Some((_, max))) => {
                let col = colormap(if max > 0.0 {
                    f[src as usize] / max
                } else {
                    0.0
                });
                (col, col.map(|x| 0.55 * x))
            }
            _ => (FRONT, BACK),
        };
        for p in [a, b, c] {
            let q = p32(p);
            triangles.push([
                q[0], q[1], q[2], nrm[0], nrm[1], nrm[2], front[0], front[1], front[2], back[0],
                back[1], back[2],
            ]);
        }
    }
    let mut lines = Vec::new();
    let line = |lines: &mut Vec<LineVertex>, i: u32, j: u32, c: [f32; 3]| {
        for v in [i, j] {
            let q = p32(t.positions[v as usize]);
            lines.push([q[0], q[1], q[2], c[0], c[1], c[2]]);
        }
    };
    if view.wireframe {
        let mut seen = HashSet::new();
        for tri in &t.triangles {
            for k in 0..3 {
                let (i, j) = (tri[k], tri[(k + 1) % 3]);
                if seen.insert((i.min(j), i.max(j))) {
                    line(&mut lines, i, j, WIRE);
                }
            }
        }
    }
    if view.show_creases {
        for &([i, j], tag) in &t.crease_edges {
            let c = match tag.assignment {
                Assignment::Mountain => rgb(super::MOUNTAIN_RGB),
                Assignment::Valley => rgb(super::VALLEY_RGB),
            };
            line(&mut lines, i, j, c);
        }
    }
    Scene {
        triangles,
        lines,
        radius,
        field_range,
    }
}

/// Colour of the homogenized plate in the sheet scene (the light blue of the paper's Fig. 8).
pub const PLATE: [f32; 3] = [0.55, 0.76, 0.95];

/// One layer of the sheet scene: positions \[m\], triangles, front colour.
pub type SheetLayer<'a> = (&'a [DVec3], &'a [[u32; 3]], [f32; 3]);

/// The sheet scene: each layer (positions \[m\], triangles, front colour) flat shaded, the back
/// darker; the loaded regions' outline is not drawn. Centred at the layers' common box centre.
pub fn sheet_scene(layers: &[SheetLayer], wireframe: bool) -> Scene {
    let (lo, hi) = layers.iter().flat_map(|l| l.0.iter()).fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    if !(lo.is_finite() && hi.is_finite()) {
        return Scene::default();
    }
    let centre = 0.5 * (lo + hi);
    let p32 = |p: DVec3| {
        let q = p - centre;
        [q.x as f32, q.y as f32, q.z as f32]
    };
    let mut triangles = Vec::new();
    let mut lines = Vec::new();
    for (positions, tris, front) in layers {
        let back = front.map(|x| 0.6 * x);
        for t in tris.iter() {
            let [a, b, c] = t.map(|v| positions[v as usize]);
            let n = (b - a).cross(c - a).normalize_or_zero();
            let n = [n.x as f32, n.y as f32, n.z as f32];
            for p in [a, b, c] {
                let q = p32(p);
                triangles.push([
                    q[0], q[1], q[2], n[0], n[1], n[2], front[0], front[1], front[2], back[0],
                    back[1], back[2],
                ]);
            }
            if wireframe {
                for k in 0..3 {
                    for p in [t[k], t[(k + 1) % 3]] {
                        let q = p32(positions[p as usize]);
                        lines.push([q[0], q[1], q[2], WIRE[0], WIRE[1], WIRE[2]]);
                    }
                }
            }
        }
    }
    Scene {
        triangles,
        lines,
        radius: (0.5 * (hi - lo).length()) as f32,
        field_range: None,
    }
}
