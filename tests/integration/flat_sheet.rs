//! The flat, uncreased sheet against the closed-form plate (DESIGN §6.6).

use foldmat::homogenize::{HomogenizeSettings, homogenize};
use foldmat::mesh::mesh_pattern;
use foldmat::pattern::Pattern;
use foldmat::shell::config::CellConfig;
use foldmat::{Material, PlateStiffness};

/// Stated error of the paper's bending operator on Delaunay meshes (DESIGN §4.2), measured on
/// patterns/flat.toml from 169 to 45k vertices: D11, D22 +13..15 %, D12 -21..-23 %,
/// D33 (twist) +27..33 %; it does not shrink with refinement. The bounds below leave a few
/// percent over the worst measured value.
const D_NORMAL_ERROR: f64 = 0.17;
const D_COUPLING_ERROR: f64 = 0.25;
const D_TWIST_ERROR: f64 = 0.36;

fn flat_k(edge_length: f64) -> (PlateStiffness, usize) {
    let mut p = Pattern::load(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/flat.toml")).unwrap();
    p.mesh.target_edge_length = edge_length;
    let (mesh, q) = mesh_pattern(&p).unwrap();
    let h = homogenize(
        &mesh,
        &p.material,
        &CellConfig::flat(&mesh),
        &HomogenizeSettings::default(),
    )
    .unwrap();
    (h.stiffness, q.vertices)
}

#[test]
fn delaunay_flat_sheet_a_exact_b_zero_d_within_stated_error() {
    let m = Material::default();
    let q = m.plane_stress_matrix();
    let d0 = m.bending_modulus();
    println!("vertices | D11 err | D22 err | D12 err | D33 err");
    for l in [2e-3, 1e-3, 5e-4] {
        let (k, n) = flat_k(l);
        let (a, b, d) = (k.a(), k.b(), k.d());
        for i in 0..3 {
            for j in 0..3 {
                let want = m.thickness * q[i][j];
                assert!(
                    (a[i][j] - want).abs() <= 1e-9 * q[0][0] * m.thickness,
                    "A[{i}][{j}] = {} vs {want}",
                    a[i][j]
                );
                // B vanishes to round-off: the sheet is its own reference plane.
                assert!(
                    b[i][j].abs() <= 1e-12 * q[0][0] * m.thickness.powi(2),
                    "B[{i}][{j}] = {}",
                    b[i][j]
                );
            }
        }
        let nu = m.poisson_ratio;
        let errs = [
            d[0][0] / d0 - 1.0,
            d[1][1] / d0 - 1.0,
            d[0][1] / (nu * d0) - 1.0,
            d[2][2] / (d0 * (1.0 - nu) / 2.0) - 1.0,
        ];
        println!(
            "{n:8} | {:+.3} | {:+.3} | {:+.3} | {:+.3}",
            errs[0], errs[1], errs[2], errs[3]
        );
        assert!(
            errs[0].abs() < D_NORMAL_ERROR && errs[1].abs() < D_NORMAL_ERROR,
            "{errs:?}"
        );
        assert!(errs[2].abs() < D_COUPLING_ERROR, "{errs:?}");
        assert!(errs[3].abs() < D_TWIST_ERROR, "{errs:?}");
        // The operator errs on the stiff side in bending and twist: never softer than Kirchhoff.
        assert!(errs[0] > 0.0 && errs[1] > 0.0 && errs[3] > 0.0, "{errs:?}");
    }
}

#[test]
fn rotated_and_sheared_delaunay_cells_keep_a_and_zero_b() {
    use foldmat::Lattice;
    use glam::DVec2;
    let m = Material::default();
    let q = m.plane_stress_matrix();
    let d0 = m.bending_modulus();
    let l = 0.02;
    let rot = |v: DVec2| DVec2::from_angle(30f64.to_radians()).rotate(v);
    for (name, lattice) in [
        (
            "rotated 30 deg",
            Lattice {
                a: rot(DVec2::new(l, 0.0)),
                b: rot(DVec2::new(0.0, l)),
            },
        ),
        (
            "sheared",
            Lattice {
                a: DVec2::new(l, 0.0),
                b: DVec2::new(0.3 * l, l),
            },
        ),
    ] {
        let mut p =
            Pattern::load(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/flat.toml")).unwrap();
        p.lattice = lattice;
        let (mesh, _) = mesh_pattern(&p).unwrap();
        let h = homogenize(
            &mesh,
            &p.material,
            &CellConfig::flat(&mesh),
            &HomogenizeSettings::default(),
        )
        .unwrap();
        let (a, b, d) = (h.stiffness.a(), h.stiffness.b(), h.stiffness.d());
        for i in 0..3 {
            for j in 0..3 {
                // The material is isotropic, so "rotated back" A equals A.
                assert!(
                    (a[i][j] - m.thickness * q[i][j]).abs() <= 1e-9 * m.thickness * q[0][0],
                    "{name}: A[{i}][{j}]"
                );
                assert!(
                    b[i][j].abs() <= 1e-12 * q[0][0] * m.thickness.powi(2),
                    "{name}: B[{i}][{j}] = {}",
                    b[i][j]
                );
            }
        }
        // D within the stated Delaunay error of every block entry, measured against its scale.
        let errs = [
            d[0][0] / d0 - 1.0,
            d[1][1] / d0 - 1.0,
            d[2][2] / (d0 * (1.0 - m.poisson_ratio) / 2.0) - 1.0,
        ];
        println!("{name}: D errors {errs:?}");
        assert!(
            errs[0].abs() < D_NORMAL_ERROR
                && errs[1].abs() < D_NORMAL_ERROR
                && errs[2].abs() < D_TWIST_ERROR,
            "{name}: {errs:?}"
        );
    }
}
