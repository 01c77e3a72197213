//! What the rerun logger draws, as plain data (no rerun types): crease strips with M/V colours,
//! the lattice outline, strain colours, tiled meshes in `f32`, polar strips and K as Markdown.
//!
//! Kept apart from the SDK so that it builds and is tested without the `rerun` feature.

use glam::{DVec2, DVec3};

use crate::analysis::Profiles;
use crate::mesh::PeriodicMesh;
use crate::mesh::obj::tile;
use crate::pattern::geometry::sample_curve_within;
use crate::pattern::{Assignment, Pattern};
use crate::shell::config::CellConfig;
use crate::stiffness::PlateStiffness;

/// Mountain creases: #D55E00 (Okabe–Ito vermillion).
pub const MOUNTAIN_RGB: [u8; 3] = [0xD5, 0x5E, 0x00];
/// Valley creases: #0072B2 (Okabe–Ito blue).
pub const VALLEY_RGB: [u8; 3] = [0x00, 0x72, 0xB2];
/// The lattice parallelogram: mid grey.
pub const LATTICE_RGB: [u8; 3] = [0x80, 0x80, 0x80];

/// Strain colour scale: log10 of the per-vertex max Green strain, from this value (darkest)...
pub const STRAIN_COLOR_MIN: f64 = 1e-7;
/// ...to this value (brightest); values outside are clamped.
pub const STRAIN_COLOR_MAX: f64 = 1e-2;

/// Tiles per side of the logged sheet patch.
pub const SHEET_TILES: usize = 3;

/// 2D points as rerun draws them: rerun's 2D views put +y down, so y is negated to show
/// pattern coordinates and polar plots with +y up, as on paper.
pub fn view_2d(p: DVec2) -> [f32; 2] {
    [p.x as f32, -p.y as f32]
}

/// The colour of a crease assignment.
pub fn assignment_rgb(a: Assignment) -> [u8; 3] {
    match a {
        Assignment::Mountain => MOUNTAIN_RGB,
        Assignment::Valley => VALLEY_RGB,
    }
}

/// One crease of the pattern as a 2D strip.
#[derive(Clone, Debug, PartialEq)]
pub struct CreaseStrip {
    /// Points in view coordinates ([`view_2d`]) \[m\].
    pub points: Vec<[f32; 2]>,
    /// Its M/V colour.
    pub rgb: [u8; 3],
    /// `"<id> (M)"`, or the crease index when it has no id.
    pub label: String,
}

/// The pattern's creases as strips (curves sampled to within 1e-3 of the mesh spacing).
pub fn crease_strips(pattern: &Pattern) -> Vec<CreaseStrip> {
    let spacing = pattern.mesh.target_edge_length;
    pattern
        .creases
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let (pts, _) = sample_curve_within(&c.curve, spacing, 1e-3 * spacing);
            let letter = match c.assignment {
                Assignment::Mountain => 'M',
                Assignment::Valley => 'V',
            };
            let name = c.id.clone().unwrap_or_else(|| format!("#{i}"));
            CreaseStrip {
                points: pts.into_iter().map(view_2d).collect(),
                rgb: assignment_rgb(c.assignment),
                label: format!("{name} ({letter})"),
            }
        })
        .collect()
}

/// The closed lattice parallelogram 0, a, a + b, b, 0 in view coordinates.
pub fn lattice_strip(a: DVec2, b: DVec2) -> Vec<[f32; 2]> {
    [DVec2::ZERO, a, a + b, b, DVec2::ZERO]
        .into_iter()
        .map(view_2d)
        .collect()
}

/// A viridis-like ramp: `t` in \[0, 1\] (clamped; NaN gives the darkest colour).
pub fn viridis(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - k as f64;
    let c = |j: usize| (STOPS[k][j] + f * (STOPS[k + 1][j] - STOPS[k][j])).round() as u8;
    [c(0), c(1), c(2)]
}

/// The colour of a strain on the fixed log scale [`STRAIN_COLOR_MIN`]..[`STRAIN_COLOR_MAX`]
/// (fixed, so colours compare across steps and patterns).
pub fn strain_rgb(strain: f64) -> [u8; 3] {
    let lo = STRAIN_COLOR_MIN.log10();
    let hi = STRAIN_COLOR_MAX.log10();
    let e = strain.abs().max(STRAIN_COLOR_MIN * 1e-3);
    viridis((e.log10() - lo) / (hi - lo))
}

/// The topology of the cell tiled `n x n` times (`n = 1`: the cell alone, with copies of
/// boundary vertices), built once per mesh; [`TiledTopology::frame`] places it for a state.
#[derive(Clone, Debug, PartialEq)]
pub struct TiledTopology {
    /// Triangles (vertex indices).
    pub triangles: Vec<[u32; 3]>,
    /// Per tiled vertex: its master vertex and lattice cell.
    pub source: Vec<(u32, [i32; 2])>,
}

/// A tiled mesh's per-vertex data for one state, in `f32`, ready for rerun's Mesh3D.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshFrame {
    /// Vertex positions \[m\].
    pub positions: Vec<[f32; 3]>,
    /// Area-weighted vertex normals (unit length, or zero where undefined).
    pub normals: Vec<[f32; 3]>,
    /// Vertex colours (from the strain of the master vertex each copy came from).
    pub colors: Vec<[u8; 3]>,
}

impl TiledTopology {
    /// Tiles `mesh` `n x n` times (see [`crate::mesh::obj::tile`]).
    pub fn new(mesh: &PeriodicMesh, n: usize) -> Self {
        let (x, ta, tb) = crate::mesh::obj::rest_state(mesh);
        let t = tile(mesh, &x, ta, tb, [n, n]);
        Self {
            triangles: t.triangles,
            source: t.source,
        }
    }

    /// Positions, normals and strain colours at `config`, with `vertex_strain` one value per
    /// master vertex.
    pub fn frame(&self, config: &CellConfig, vertex_strain: &[f64]) -> MeshFrame {
        let x = &config.positions;
        let pos: Vec<DVec3> = self
            .source
            .iter()
            .map(|&(v, c)| x[v as usize] + c[0] as f64 * config.ta + c[1] as f64 * config.tb)
            .collect();
        let mut normals = vec![DVec3::ZERO; pos.len()];
        for tri in &self.triangles {
            let [p0, p1, p2] = tri.map(|v| pos[v as usize]);
            let n = (p1 - p0).cross(p2 - p0);
            for &v in tri {
                normals[v as usize] += n;
            }
        }
        MeshFrame {
            positions: pos.iter().map(|p| p.as_vec3().to_array()).collect(),
            normals: normals
                .iter()
                .map(|n| n.normalize_or_zero().as_vec3().to_array())
                .collect(),
            colors: self
                .source
                .iter()
                .map(|&(v, _)| strain_rgb(vertex_strain.get(v as usize).copied().unwrap_or(0.0)))
                .collect(),
        }
    }
}

/// A cheap fingerprint of a mesh's topology (counts and corners), to notice a new mesh.
pub fn topology_key(mesh: &PeriodicMesh) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    mesh.vertex_count().hash(&mut h);
    for tri in &mesh.triangles {
        for c in tri {
            (c.vertex, c.offset).hash(&mut h);
        }
    }
    h.finish()
}

/// A polar profile as a closed strip: x = r cos(alpha), y = r sin(alpha) with r the value
/// (a negative value lands on the opposite side of the origin), in view coordinates.
pub fn polar_strip(alpha_deg: &[f64], values: &[f64]) -> Vec<[f32; 2]> {
    let mut out: Vec<[f32; 2]> = alpha_deg
        .iter()
        .zip(values)
        .filter(|(_, r)| r.is_finite())
        .map(|(a, r)| {
            let a = a.to_radians();
            view_2d(DVec2::new(r * a.cos(), r * a.sin()))
        })
        .collect();
    if let Some(&first) = out.first() {
        out.push(first);
    }
    out
}

/// The five profiles, by entity name under `polar/`: (name, values, unit).
pub fn profile_columns(p: &Profiles) -> [(&'static str, &[f64], &'static str); 5] {
    [
        ("k_mem", &p.k_mem, "N/m"),
        ("k_bend", &p.k_bend, "N m"),
        ("nu_mem", &p.nu_mem, "-"),
        ("nu_bend", &p.nu_bend, "-"),
        ("eta", &p.eta, "1/m"),
    ]
}

/// K as a Markdown document: the three blocks with units and the strain convention.
pub fn stiffness_markdown(k: &PlateStiffness, title: &str) -> String {
    let mut s = format!("# {title}\n\n");
    s.push_str(
        "K = [[A, B], [B^T, D]] per unit projected area; strains \
         s = (eps_xx, eps_yy, gamma_xy, k_xx, k_yy, k_xy), engineering shear and twist.\n\n",
    );
    for (name, unit, m) in [("A", "N/m", k.a()), ("B", "N", k.b()), ("D", "N m", k.d())] {
        s.push_str(&format!(
            "**{name}** [{unit}]\n\n| | 1 | 2 | 3 |\n|---|---|---|---|\n"
        ));
        for (i, row) in m.iter().enumerate() {
            s.push_str(&format!(
                "| {} | {:.4e} | {:.4e} | {:.4e} |\n",
                i + 1,
                row[0],
                row[1],
                row[2]
            ));
        }
        s.push('\n');
    }
    s
}

/// Summary numbers of a profile set logged per sweep point: (name, value).
pub fn profile_extrema(p: &Profiles) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for (name, values, _) in profile_columns(p) {
        let finite = values.iter().copied().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if lo <= hi {
            out.push((format!("{name}_min"), lo));
            out.push((format!("{name}_max"), hi));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_clamps() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(7.0), viridis(1.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        assert_eq!(viridis(0.5), [33, 145, 140]);
    }

    #[test]
    fn strain_colours_grow_with_strain() {
        assert_eq!(strain_rgb(0.0), viridis(0.0));
        assert_eq!(strain_rgb(1.0), viridis(1.0));
        let lum = |c: [u8; 3]| c.iter().map(|&x| x as u32).sum::<u32>();
        assert!(lum(strain_rgb(1e-5)) < lum(strain_rgb(1e-3)));
    }

    #[test]
    fn polar_strip_is_closed_and_flips_y() {
        let s = polar_strip(&[0.0, 90.0, 180.0], &[2.0, 3.0, f64::NAN]);
        assert_eq!(s.len(), 3);
        assert_eq!(s[0], s[2]);
        assert!((s[0][0] - 2.0).abs() < 1e-6 && s[0][1].abs() < 1e-6);
        assert!(s[1][0].abs() < 1e-6 && (s[1][1] + 3.0).abs() < 1e-6);
    }

    #[test]
    fn lattice_strip_closes() {
        let s = lattice_strip(DVec2::new(1.0, 0.0), DVec2::new(0.5, 1.0));
        assert_eq!(s.len(), 5);
        assert_eq!(s[0], s[4]);
        assert_eq!(s[2], [1.5, -1.0]);
    }

    #[test]
    fn tiled_frame_matches_tile() {
        use crate::pattern::lattice::Lattice;
        let lattice = Lattice {
            a: DVec2::new(1.0, 0.0),
            b: DVec2::new(0.3, 1.0),
        };
        let mesh = PeriodicMesh::regular(lattice, 3, 2).unwrap();
        let mut config = CellConfig::flat(&mesh);
        for (k, p) in config.positions.iter_mut().enumerate() {
            p.z = 0.01 * k as f64;
        }
        config.ta.x = 1.1;
        let topo = TiledTopology::new(&mesh, 2);
        let strain = vec![1e-3; mesh.vertex_count()];
        let f = topo.frame(&config, &strain);
        let t = tile(&mesh, &config.positions, config.ta, config.tb, [2, 2]);
        assert_eq!(topo.triangles, t.triangles);
        assert_eq!(f.positions.len(), t.positions.len());
        for (a, b) in f.positions.iter().zip(&t.positions) {
            assert!((glam::Vec3::from_array(*a) - b.as_vec3()).length() < 1e-6);
        }
        assert!(f.colors.iter().all(|&c| c == strain_rgb(1e-3)));
        assert!(
            f.normals
                .iter()
                .all(|n| (glam::Vec3::from_array(*n).length() - 1.0).abs() < 1e-5)
        );
        assert_eq!(topology_key(&mesh), topology_key(&mesh.clone()));
    }

    #[test]
    fn stiffness_markdown_has_blocks() {
        let k = PlateStiffness::from_blocks(
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.5]],
            [[0.0; 3]; 3],
            [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]],
        );
        let s = stiffness_markdown(&k, "K");
        for needle in ["**A** [N/m]", "**B** [N]", "**D** [N m]", "2.0000e0"] {
            assert!(s.contains(needle), "{needle} missing in\n{s}");
        }
    }
}
