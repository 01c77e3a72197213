//! How a homogenized plate compares with the native sheet (DESIGN §8): distances of the native
//! cells' mid-surface samples (per-tile centroids) to the plate's deformed surface, and the
//! curvatures each model takes, fitted to the mid-surface.

use glam::DVec3;
use serde::Serialize;

use super::load::SheetFrame;

/// Curvatures fitted to a sheet's mid-surface \[1/m\], Kirchhoff convention (DESIGN §2:
/// `k = -grad grad w`, engineering twist), in the load frame (d the load direction, e the
/// orthogonal one).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FittedCurvature {
    /// `k_dd`: along the load direction.
    pub along: f64,
    /// `k_ee`: orthogonal to the load direction.
    pub orthogonal: f64,
    /// `k_de` (engineering, `-2 w_de`).
    pub twist: f64,
}

impl FittedCurvature {
    /// "anticlastic" when the two normal curvatures have opposite signs, "synclastic" when the
    /// same, "single" when one of them is below `rel` times the other.
    pub fn kind(&self, rel: f64) -> &'static str {
        let (a, o) = (self.along, self.orthogonal);
        let big = a.abs().max(o.abs());
        if big == 0.0 || a.abs() < rel * big || o.abs() < rel * big {
            "single"
        } else if a * o < 0.0 {
            "anticlastic"
        } else {
            "synclastic"
        }
    }
}

/// Least-squares fit of `dz = c0 + c1 u + c2 v + c3 u^2/2 + c4 u v + c5 v^2/2` to samples
/// `(reference position, z displacement)` with `u, v` the reference coordinates in `frame`;
/// returns the Kirchhoff curvatures `(-c3, -c5, -2 c4)`, or zeros when the samples do not
/// determine a quadric (fewer than six, or collinear).
pub fn fit_curvature(frame: &SheetFrame, samples: &[(DVec3, f64)]) -> FittedCurvature {
    let mut ata = [[0.0f64; 6]; 6];
    let mut atb = [0.0f64; 6];
    let s = frame.size.max(f64::MIN_POSITIVE);
    for &(p, dz) in samples {
        // Scaled coordinates keep the normal equations well conditioned.
        let u = (p - frame.centre).dot(frame.d) / s;
        let v = (p - frame.centre).dot(frame.e) / s;
        let row = [1.0, u, v, 0.5 * u * u, u * v, 0.5 * v * v];
        for i in 0..6 {
            atb[i] += row[i] * dz;
            for j in 0..6 {
                ata[i][j] += row[i] * row[j];
            }
        }
    }
    match solve6(ata, atb) {
        Some(c) if samples.len() >= 6 => FittedCurvature {
            along: -c[3] / (s * s),
            orthogonal: -c[5] / (s * s),
            twist: -2.0 * c[4] / (s * s),
        },
        _ => FittedCurvature::default(),
    }
}

/// Gaussian elimination with partial pivoting; `None` when singular.
fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for c in 0..6 {
        let p = (c..6).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if !(a[p][c].abs() > 1e-12 * scale) {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..6 {
            let f = a[r][c] / a[c][c];
            for k in c..6 {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 6];
    for r in (0..6).rev() {
        let s: f64 = (r + 1..6).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Distance from `p` to the triangle `(a, b, c)` \[m\] (closest point by Voronoi regions,
/// Ericson, "Real-Time Collision Detection", 5.1.5).
pub fn point_triangle_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (p - (a + v * ab)).length();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (p - (a + w * ac)).length();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + w * (c - b))).length();
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (p - (a + ab * v + ac * w)).length()
}

/// Distance from `p` to a triangle mesh (brute force over the triangles) \[m\].
pub fn point_mesh_distance(p: DVec3, positions: &[DVec3], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            point_triangle_distance(
                p,
                positions[t[0] as usize],
                positions[t[1] as usize],
                positions[t[2] as usize],
            )
        })
        .fold(f64::INFINITY, f64::min)
}

/// The area-weighted centroid of each tile's triangles at `positions`, row-major over tiles
/// (`j * n + i`) \[m\]; `tile_of` and `areas` (rest areas, the weights) per triangle.
pub fn tile_centroids(
    triangles: &[[u32; 3]],
    tile_of: &[[i32; 2]],
    areas: &[f64],
    tiles: [usize; 2],
    positions: &[DVec3],
) -> Vec<DVec3> {
    let [n, m] = tiles;
    let mut sum = vec![DVec3::ZERO; n * m];
    let mut area = vec![0.0; n * m];
    for ((tri, tile), &a) in triangles.iter().zip(tile_of).zip(areas) {
        let k = tile[1] as usize * n + tile[0] as usize;
        let c = tri.iter().map(|&v| positions[v as usize]).sum::<DVec3>() / 3.0;
        sum[k] += a * c;
        area[k] += a;
    }
    sum.iter()
        .zip(&area)
        .map(|(s, a)| if *a > 0.0 { *s / *a } else { DVec3::ZERO })
        .collect()
}
