//! Where K sits: each element's share of the homogenized stiffness.
//!
//! K is a sum over elements (paper eq. 20): `K = (1/|cell|) sum_e K_e` with
//! `K_e[i][j] = u_i^T H_e u_j`, u = u_bar + u~ the macro field of unit strain i plus its
//! fluctuation at the element's corners. The energy an element stores under a macro strain s is
//! `s^T K_e s / 2`, so the map of K_e over the cell shows which elements carry a stiffness, and
//! comparing the maps of two meshes shows where the discretization error of K is made (the
//! tri-wing's spherical bending stiffness: 78 % membrane energy, a quarter of the total within 0.1 mm of
//! a crease, in the triangles next to it; docs/results/speed-vs-error/tri-wing-crease-layer.md).
//!
//! The map re-solves the six fluctuation fields (one factorization of the fluctuation Hessian,
//! as a homogenization does) at the homogenized state with its reset energy.

use glam::DVec2;

use super::{HomogenizeError, Homogenized, fluctuation_rhs, for_each_share};
use crate::mesh::PeriodicMesh;
use crate::shell::Order;
use crate::shell::dofs::Gauge;
use crate::shell::energy::ShellSystem;
use crate::solve::SparseLdlt;

/// What kind of element a share belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ElementKind {
    /// A triangle's membrane energy.
    Membrane,
    /// A triangle's bending energy (with its three flaps).
    Bending,
    /// A crease hinge (the physical rotational spring of one crease edge).
    Crease,
}

impl ElementKind {
    /// Name for CSV files.
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Membrane => "membrane",
            ElementKind::Bending => "bending",
            ElementKind::Crease => "crease",
        }
    }

    fn of_hessian_size(n: usize) -> Self {
        match n {
            9 => ElementKind::Membrane,
            12 | 14 => ElementKind::Crease,
            _ => ElementKind::Bending,
        }
    }
}

/// One element's share of K.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementShare {
    /// Membrane, bending or crease.
    pub kind: ElementKind,
    /// Rest (flat pattern) position of the element: the centroid of its triangle, or the
    /// midpoint of its crease edge \[m\].
    pub position: DVec2,
    /// Distance of `position` to the nearest crease edge (at rest, modulo the lattice) \[m\].
    pub crease_distance: f64,
    /// Distance of `position` to the nearest crease vertex: a junction of three or more crease
    /// edges or a crease end (at rest, modulo the lattice; infinite without one) \[m\].
    pub vertex_distance: f64,
    /// `K_e / |cell|` (full symmetric 6x6, K's units): the shares sum to K.
    pub k: [[f64; 6]; 6],
}

/// Each element's share of the stiffness of `homogenized` (computed on `mesh`): the shares
/// sum to `homogenized.stiffness` (to round-off of the re-solve).
pub fn energy_map(
    mesh: &PeriodicMesh,
    homogenized: &Homogenized,
) -> Result<Vec<ElementShare>, HomogenizeError> {
    let relaxed = &homogenized.relaxed;
    let mut system = ShellSystem::new(
        homogenized.energy.clone(),
        mesh,
        Gauge::Fluctuation { pinned: 0 },
    );
    let ndofs = system.dofs().len();
    let mut grad = vec![0.0; ndofs];
    let mut hess = vec![0.0; system.pattern().nnz()];
    system.evaluate(relaxed, Order::Hessian, &mut grad, Some(&mut hess))?;
    let mut ldlt = SparseLdlt::new(system.pattern().clone())?;
    ldlt.factorize(&hess)?;
    let (mut fields, _) = fluctuation_rhs(&system, mesh, relaxed, &hess)?;
    ldlt.solve_in_place(fields.as_mut())?;
    let creases = CreaseGeometry::of(mesh);
    let area = homogenized.cell_area;
    let mut out = Vec::new();
    for_each_share(&system, mesh, relaxed, &fields, |corners, n, share| {
        let kind = ElementKind::of_hessian_size(n);
        let position = match kind {
            ElementKind::Crease => {
                0.5 * (mesh.rest_corner(corners[0]) + mesh.rest_corner(corners[1]))
            }
            _ => {
                (mesh.rest_corner(corners[0])
                    + mesh.rest_corner(corners[1])
                    + mesh.rest_corner(corners[2]))
                    / 3.0
            }
        };
        let mut k = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in i..6 {
                k[i][j] = share[i][j] / area;
                k[j][i] = k[i][j];
            }
        }
        let (crease_distance, vertex_distance) = creases.distances(mesh, position);
        out.push(ElementShare {
            kind,
            position,
            crease_distance,
            vertex_distance,
            k,
        });
    })?;
    Ok(out)
}

/// The crease edges and crease vertices of a mesh at rest, for distances modulo the lattice.
struct CreaseGeometry {
    segments: Vec<(DVec2, DVec2)>,
    vertices: Vec<DVec2>,
}

impl CreaseGeometry {
    fn of(mesh: &PeriodicMesh) -> Self {
        let mut degree = vec![0usize; mesh.vertex_count()];
        let mut segments = Vec::new();
        for e in mesh.edges.iter().filter(|e| e.crease.is_some()) {
            segments.push((mesh.rest_corner(e.ends[0]), mesh.rest_corner(e.ends[1])));
            for c in e.ends {
                degree[c.vertex as usize] += 1;
            }
        }
        let vertices = degree
            .iter()
            .enumerate()
            .filter(|&(_, &d)| d == 1 || d >= 3)
            .map(|(v, _)| mesh.rest_positions[v])
            .collect();
        Self { segments, vertices }
    }

    /// Distances of `p` to the nearest crease edge and crease vertex, modulo the lattice
    /// (brute force over the creases and the 3 x 3 nearest cell copies: a diagnostic).
    fn distances(&self, mesh: &PeriodicMesh, p: DVec2) -> (f64, f64) {
        let lat = &mesh.lattice;
        let reduce = |d: DVec2| -> DVec2 {
            let uv = lat.to_lattice(d);
            lat.from_lattice(DVec2::new(uv.x - uv.x.round(), uv.y - uv.y.round()))
        };
        let images = |q: DVec2| {
            let r = reduce(q - p);
            (-1..=1).flat_map(move |i| (-1..=1).map(move |j| r + lat.offset([i, j])))
        };
        let mut dc = f64::INFINITY;
        for &(a, b) in &self.segments {
            let ab = b - a;
            for ra in images(a) {
                // Segment from ra to ra + ab, relative to p (at the origin).
                let t = (-ra.dot(ab) / ab.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
                dc = dc.min((ra + t * ab).length());
            }
        }
        let mut dv = f64::INFINITY;
        for &v in &self.vertices {
            for r in images(v) {
                dv = dv.min(r.length());
            }
        }
        (dc, dv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::homogenize::{HomogenizeSettings, homogenize};
    use crate::shell::config::CellConfig;

    fn pattern(name: &str) -> crate::pattern::Pattern {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("patterns")
            .join(format!("{name}.toml"));
        crate::pattern::Pattern::load(&path).expect("shipped pattern")
    }

    #[test]
    fn the_shares_sum_to_k_and_a_flat_sheet_keeps_bending_out_of_a() {
        // Flat Miura cell (creases at rest angle 0): K is the plate's, and its membrane
        // stiffness comes from membrane elements only, its bending stiffness from bending and
        // crease elements only (a flat sheet does not couple them).
        let p = pattern("miura");
        let (mesh, _) = crate::mesh::mesh_pattern(&p).expect("mesh");
        let flat = CellConfig::flat(&mesh);
        let h = homogenize(&mesh, &p.material, &flat, &HomogenizeSettings::default())
            .expect("homogenize");
        let shares = energy_map(&mesh, &h).expect("map");
        let k = h.stiffness.k;
        let mut sum = [[0.0; 6]; 6];
        let mut membrane_in_d = 0.0f64;
        let mut bending_in_a = 0.0f64;
        for s in &shares {
            for i in 0..6 {
                for j in 0..6 {
                    sum[i][j] += s.k[i][j];
                }
            }
            match s.kind {
                ElementKind::Membrane => membrane_in_d = membrane_in_d.max(s.k[3][3].abs()),
                _ => bending_in_a = bending_in_a.max(s.k[0][0].abs()),
            }
        }
        for i in 0..6 {
            for j in 0..6 {
                let scale = (k[i][i] * k[j][j]).sqrt();
                assert!(
                    (sum[i][j] - k[i][j]).abs() <= 1e-9 * scale,
                    "K[{i}][{j}] {} vs sum {}",
                    k[i][j],
                    sum[i][j]
                );
            }
        }
        assert!(
            membrane_in_d <= 1e-12 * k[3][3],
            "membrane share of D {membrane_in_d}"
        );
        assert!(
            bending_in_a <= 1e-12 * k[0][0],
            "bending share of A {bending_in_a}"
        );
        // Distances: every crease element sits on a crease.
        assert!(
            shares
                .iter()
                .filter(|s| s.kind == ElementKind::Crease)
                .all(|s| s.crease_distance < 1e-12)
        );
        assert!(shares.iter().all(|s| s.vertex_distance.is_finite()));
    }
}
