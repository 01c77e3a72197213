//! Per-state measures of a fold: folding magnitude, membrane strain, facet planarity.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::mesh::PeriodicMesh;
use crate::shell::config::CellConfig;
use crate::shell::membrane::{self, MembraneRest};

/// Folding magnitude: the RMS crease angle over crease edges, weighted by rest edge length
/// \[deg\]: sqrt(sum_e l_e theta_e^2 / sum_e l_e).
pub fn folding_magnitude_deg(lengths: &[f64], angles: &[f64]) -> f64 {
    let (num, den) = lengths
        .iter()
        .zip(angles)
        .fold((0.0, 0.0), |(n, d), (l, t)| (n + l * t * t, d + l));
    if den > 0.0 {
        (num / den).sqrt().to_degrees()
    } else {
        0.0
    }
}

/// Membrane strain statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StrainStats {
    /// Largest principal Green strain magnitude over all triangles \[-\].
    pub max: f64,
    /// Area-weighted RMS of the per-triangle largest principal strain magnitude \[-\].
    pub rms: f64,
}

/// Largest |principal value| of a symmetric 2x2 tensor.
fn principal_magnitude(g: [[f64; 2]; 2]) -> f64 {
    let m = 0.5 * (g[0][0] + g[1][1]);
    let r = (0.25 * (g[0][0] - g[1][1]).powi(2) + g[0][1] * g[1][0])
        .max(0.0)
        .sqrt();
    (m + r).abs().max((m - r).abs())
}

/// Membrane (Green) strain statistics of a configuration.
pub fn membrane_strain(
    rest: &[MembraneRest],
    mesh: &PeriodicMesh,
    config: &CellConfig,
) -> StrainStats {
    let (mut max, mut sum, mut area) = (0.0f64, 0.0, 0.0);
    for (r, tri) in rest.iter().zip(&mesh.triangles) {
        let e = principal_magnitude(membrane::green_strain(r, &config.corners(tri)));
        max = max.max(e);
        sum += r.area() * e * e;
        area += r.area();
    }
    StrainStats {
        max,
        rms: (sum / area).sqrt(),
    }
}

/// Membrane rest data of every triangle of `mesh`, in triangle order (what [`membrane_strain`]
/// and [`triangle_strains`] take). Fails on a degenerate rest triangle.
pub fn membrane_rest(mesh: &PeriodicMesh) -> Result<Vec<MembraneRest>, crate::shell::ShellError> {
    mesh.triangles
        .iter()
        .map(|tri| MembraneRest::new(tri.map(|c| mesh.rest_corner(c))))
        .collect()
}

/// Per-triangle largest principal Green strain magnitude \[-\], in triangle order.
pub fn triangle_strains(
    rest: &[MembraneRest],
    mesh: &PeriodicMesh,
    config: &CellConfig,
) -> Vec<f64> {
    rest.iter()
        .zip(&mesh.triangles)
        .map(|(r, tri)| principal_magnitude(membrane::green_strain(r, &config.corners(tri))))
        .collect()
}

/// Per-master-vertex strain: the largest of [`triangle_strains`] over the triangles that touch
/// the vertex (0 for a vertex no triangle touches) \[-\].
pub fn vertex_max_strain(mesh: &PeriodicMesh, triangle_strains: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0f64; mesh.vertex_count()];
    for (tri, &e) in mesh.triangles.iter().zip(triangle_strains) {
        for c in tri {
            let v = &mut out[c.vertex as usize];
            *v = v.max(e);
        }
    }
    out
}

/// Facets: groups of triangles connected across non-crease edges.
pub fn facets(mesh: &PeriodicMesh) -> Vec<Vec<u32>> {
    let n = mesh.triangles.len();
    let mut label = vec![u32::MAX; n];
    let mut out = Vec::new();
    for seed in 0..n {
        if label[seed] != u32::MAX {
            continue;
        }
        let id = out.len() as u32;
        let mut members = vec![seed as u32];
        label[seed] = id;
        let mut k = 0;
        while k < members.len() {
            let t = members[k] as usize;
            k += 1;
            for &e in &mesh.triangle_edges[t] {
                let edge = &mesh.edges[e as usize];
                if edge.crease.is_some() {
                    continue;
                }
                for side in edge.sides {
                    let o = side.triangle as usize;
                    if label[o] == u32::MAX {
                        label[o] = id;
                        members.push(o as u32);
                    }
                }
            }
        }
        out.push(members);
    }
    out
}

/// Largest facet non-planarity: over all facets, the largest distance of a corner from the
/// facet's least-squares plane, divided by the facet's size (bounding-box diagonal) \[-\]. Facets are unwrapped
/// across the periodic boundary by walking their triangles, so a facet that crosses the cell
/// boundary is measured in one piece.
pub fn max_facet_nonplanarity(mesh: &PeriodicMesh, config: &CellConfig) -> f64 {
    let mut worst = 0.0f64;
    for facet in facets(mesh) {
        // Unwrap: place each triangle by a lattice shift that makes it share an edge with an
        // already placed neighbour, breadth first from the first triangle.
        let mut shift: std::collections::HashMap<u32, [i32; 2]> = std::collections::HashMap::new();
        shift.insert(facet[0], [0, 0]);
        let members: std::collections::HashSet<u32> = facet.iter().copied().collect();
        let mut queue = vec![facet[0]];
        let mut k = 0;
        while k < queue.len() {
            let t = queue[k];
            k += 1;
            let st = shift[&t];
            for (local, &e) in mesh.triangle_edges[t as usize].iter().enumerate() {
                let edge = &mesh.edges[e as usize];
                if edge.crease.is_some() {
                    continue;
                }
                let other = if edge.sides[0].triangle == t && edge.sides[0].local as usize == local
                {
                    edge.sides[1]
                } else {
                    edge.sides[0]
                };
                let o = other.triangle;
                if !members.contains(&o) || shift.contains_key(&o) {
                    continue;
                }
                // Corner k+1 of t is corner k'+2 of o: align their offsets.
                let here = mesh.triangles[t as usize][(local + 1) % 3];
                let there = mesh.triangles[o as usize][(other.local as usize + 2) % 3];
                let so = [
                    st[0] + here.offset[0] - there.offset[0],
                    st[1] + here.offset[1] - there.offset[1],
                ];
                shift.insert(o, so);
                queue.push(o);
            }
        }
        let points: Vec<DVec3> = facet
            .iter()
            .flat_map(|&t| {
                let s = shift[&t];
                mesh.triangles[t as usize].map(|c| config.corner(c.shifted(s)))
            })
            .collect();
        worst = worst.max(nonplanarity(&points));
    }
    worst
}

/// Largest distance of points from their least-squares plane over their diameter.
fn nonplanarity(points: &[DVec3]) -> f64 {
    let n = points.len() as f64;
    let c = points.iter().copied().sum::<DVec3>() / n;
    let mut cov = [[0.0f64; 3]; 3];
    for p in points {
        let d = *p - c;
        let d = [d.x, d.y, d.z];
        for i in 0..3 {
            for j in 0..3 {
                cov[i][j] += d[i] * d[j];
            }
        }
    }
    let (values, vectors) = crate::shell::projection::symmetric_eigen(&cov);
    let k = (0..3)
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap();
    let normal = DVec3::new(vectors[0][k], vectors[1][k], vectors[2][k]).normalize();
    // Size of the facet: the diagonal of its bounding box (within a factor sqrt(3) of the
    // diameter, and linear in the number of points).
    let lo = points
        .iter()
        .fold(DVec3::splat(f64::INFINITY), |m, p| m.min(*p));
    let hi = points
        .iter()
        .fold(DVec3::splat(f64::NEG_INFINITY), |m, p| m.max(*p));
    let diameter = (hi - lo).length();
    let dmax = points
        .iter()
        .map(|p| (*p - c).dot(normal).abs())
        .fold(0.0, f64::max);
    if diameter > 0.0 { dmax / diameter } else { 0.0 }
}
