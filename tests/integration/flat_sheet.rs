//! The flat, uncreased sheet against the closed-form plate (DESIGN §6.6), with both bending
//! operators: the mid-edge one (the default) is exact on any mesh, the paper's is biased on
//! Delaunay meshes by the stated amount.

use foldmat::homogenize::{HomogenizeSettings, homogenize};
use foldmat::mesh::{PeriodicMesh, mesh_pattern};
use foldmat::pattern::Pattern;
use foldmat::shell::config::CellConfig;
use foldmat::shell::energy::BendingModel;
use foldmat::{Lattice, Material, PlateStiffness};
use glam::DVec2;

/// Stated error of the paper's bending operator on Delaunay meshes (DESIGN §4.2), measured on
/// patterns/flat.toml from 169 to 45k vertices: D11, D22 +13..15 %, D12 -21..-23 %,
/// D33 (twist) +27..33 %; it does not shrink with refinement. The bounds below leave a few
/// percent over the worst measured value.
const D_NORMAL_ERROR: f64 = 0.17;
const D_COUPLING_ERROR: f64 = 0.25;
const D_TWIST_ERROR: f64 = 0.36;

/// The mid-edge operator passes the constant-curvature patch test: with the edge normals free,
/// every triangle of a flat periodic cell under a uniform macro curvature takes exactly that
/// curvature, whatever its shape, so D is the Kirchhoff plate's to round-off on every mesh.
const MIDEDGE_D_ERROR: f64 = 1e-9;

fn settings(bending: BendingModel) -> HomogenizeSettings {
    HomogenizeSettings {
        bending,
        ..Default::default()
    }
}

fn flat_k_with(edge_length: f64, bending: BendingModel) -> (PlateStiffness, usize) {
    let mut p = Pattern::load(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/flat.toml")).unwrap();
    p.mesh.target_edge_length = edge_length;
    let (mesh, q) = mesh_pattern(&p).unwrap();
    let h = homogenize(
        &mesh,
        &p.material,
        &CellConfig::flat(&mesh),
        &settings(bending),
    )
    .unwrap();
    (h.stiffness, q.vertices)
}

fn flat_k(edge_length: f64) -> (PlateStiffness, usize) {
    flat_k_with(edge_length, BendingModel::Paper)
}

/// Relative errors of D11, D22, D12, D66 against E h^3/(12(1-nu^2)) [[1,nu,0],[nu,1,0],
/// [0,0,(1-nu)/2]].
fn d_errors(k: &PlateStiffness, m: &Material) -> [f64; 4] {
    let (d, d0, nu) = (k.d(), m.bending_modulus(), m.poisson_ratio);
    [
        d[0][0] / d0 - 1.0,
        d[1][1] / d0 - 1.0,
        d[0][1] / (nu * d0) - 1.0,
        d[2][2] / (d0 * (1.0 - nu) / 2.0) - 1.0,
    ]
}

fn assert_midedge_exact(name: &str, k: &PlateStiffness, m: &Material) {
    let errs = d_errors(k, m);
    println!("{name}: mid-edge D errors {errs:?}");
    assert!(
        errs.iter().all(|e| e.abs() < MIDEDGE_D_ERROR),
        "{name}: {errs:?}"
    );
    // The off-diagonal D13, D23 vanish too (isotropy on an irregular mesh).
    let d = k.d();
    let d0 = m.bending_modulus();
    assert!(
        d[0][2].abs() < MIDEDGE_D_ERROR * d0 && d[1][2].abs() < MIDEDGE_D_ERROR * d0,
        "{name}: {d:?}"
    );
}

#[test]
fn midedge_flat_sheet_d_is_exact_on_delaunay_meshes_at_every_resolution() {
    let m = Material::default();
    for l in [2e-3, 1e-3, 5e-4] {
        let (k, n) = flat_k_with(l, BendingModel::Midedge);
        assert_midedge_exact(&format!("Delaunay, {n} vertices"), &k, &m);
    }
}

/// A regular grid with every vertex but those on the cell boundary lines moved by up to 30 % of
/// the spacing (irregular triangles of every shape and orientation).
fn jittered_mesh(lattice: Lattice, n: usize, seed: u64) -> PeriodicMesh {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let base = PeriodicMesh::regular(lattice, n, n).unwrap();
    let rest: Vec<DVec2> = base
        .rest_positions
        .iter()
        .map(|&p| {
            let uv = lattice.to_lattice(p);
            let h = 1.0 / n as f64;
            let du = if uv.x == 0.0 {
                0.0
            } else {
                rng.random_range(-0.3..0.3) * h
            };
            let dv = if uv.y == 0.0 {
                0.0
            } else {
                rng.random_range(-0.3..0.3) * h
            };
            lattice.from_lattice(uv + DVec2::new(du, dv))
        })
        .collect();
    PeriodicMesh::new(lattice, rest, base.triangles, &[]).unwrap()
}

#[test]
fn midedge_flat_sheet_d_is_exact_on_jittered_rotated_and_sheared_meshes() {
    let m = Material::default();
    let l = 0.02;
    let rot = |v: DVec2| DVec2::from_angle(30f64.to_radians()).rotate(v);
    for (name, lattice) in [
        (
            "square",
            Lattice {
                a: DVec2::new(l, 0.0),
                b: DVec2::new(0.0, l),
            },
        ),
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
        for seed in [1, 2] {
            let mesh = jittered_mesh(lattice, 12, seed);
            let h = homogenize(
                &mesh,
                &m,
                &CellConfig::flat(&mesh),
                &settings(BendingModel::Midedge),
            )
            .unwrap();
            assert_midedge_exact(&format!("jittered {name} seed {seed}"), &h.stiffness, &m);
        }
    }
}

/// STYLE item 8: on a regular one-diagonal mesh both operators are exact, so they agree to
/// round-off (the mid-edge unknowns relax to zero there).
#[test]
fn both_operators_agree_on_a_regular_one_diagonal_mesh() {
    let m = Material::default();
    let lattice = Lattice {
        a: DVec2::new(0.02, 0.0),
        b: DVec2::new(0.0, 0.02),
    };
    let mesh = PeriodicMesh::regular(lattice, 10, 10).unwrap();
    let k = |b| {
        homogenize(&mesh, &m, &CellConfig::flat(&mesh), &settings(b))
            .unwrap()
            .stiffness
    };
    let (p, q) = (k(BendingModel::Paper), k(BendingModel::Midedge));
    let scale = m.bending_modulus();
    for i in 0..6 {
        for j in 0..6 {
            let s = if i < 3 && j < 3 {
                m.youngs_modulus * m.thickness
            } else if i >= 3 && j >= 3 {
                scale
            } else {
                m.youngs_modulus * m.thickness * m.thickness
            };
            assert!(
                (p.k[i][j] - q.k[i][j]).abs() <= 1e-10 * s,
                "K[{i}][{j}]: paper {} vs mid-edge {}",
                p.k[i][j],
                q.k[i][j]
            );
        }
    }
    let errs = d_errors(&p, &m);
    assert!(errs.iter().all(|e| e.abs() < 1e-9), "{errs:?}");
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
            &settings(BendingModel::Paper),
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
