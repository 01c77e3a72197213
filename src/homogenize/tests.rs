use glam::DVec2;

use super::*;
use crate::pattern::lattice::Lattice;

fn flat_k(lattice: Lattice, n: usize) -> PlateStiffness {
    let mesh = PeriodicMesh::regular(lattice, n, n).unwrap();
    let m = Material::default();
    let h = homogenize(
        &mesh,
        &m,
        &CellConfig::flat(&mesh),
        &HomogenizeSettings::default(),
    )
    .unwrap();
    h.stiffness
}

fn rel_err(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> f64 {
    let mut num: f64 = 0.0;
    let mut den: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            num = num.max((a[i][j] - b[i][j]).abs());
            den = den.max(b[i][j].abs());
        }
    }
    num / den
}

fn scaled(q: [[f64; 3]; 3], s: f64) -> [[f64; 3]; 3] {
    q.map(|r| r.map(|v| v * s))
}

#[test]
fn flat_sheet_on_a_lattice_mesh_gives_the_closed_form_plate() {
    let m = Material::default();
    let l = 0.02;
    let k = flat_k(
        Lattice {
            a: DVec2::new(l, 0.0),
            b: DVec2::new(0.0, l),
        },
        6,
    );
    let q = m.plane_stress_matrix();
    let a_err = rel_err(k.a(), scaled(q, m.thickness));
    let d_err = rel_err(k.d(), scaled(q, m.thickness.powi(3) / 12.0));
    let b_max = k.b().iter().flatten().fold(0.0f64, |x, v| x.max(v.abs()));
    println!("A err {a_err:e}, D err {d_err:e}, |B| {b_max:e}");
    assert!(a_err < 1e-9, "A rel err {a_err:e}");
    assert!(d_err < 1e-9, "D rel err {d_err:e}");
    // Round-off scale of B: |A| * h * eps-ish.
    assert!(
        b_max < 1e-9 * m.thickness * q[0][0] * m.thickness,
        "B {b_max:e}"
    );
}

#[test]
fn rotated_and_sheared_lattices_give_the_same_isotropic_plate() {
    let m = Material::default();
    let q = m.plane_stress_matrix();
    let l = 0.02;
    let r = |v: DVec2, deg: f64| DVec2::from_angle(deg.to_radians()).rotate(v);
    let cases = [
        (
            "rotated 30 deg",
            Lattice {
                a: r(DVec2::new(l, 0.0), 30.0),
                b: r(DVec2::new(0.0, l), 30.0),
            },
        ),
        (
            "sheared",
            Lattice {
                a: DVec2::new(l, 0.0),
                b: DVec2::new(0.3 * l, l),
            },
        ),
        (
            "rotated and sheared",
            Lattice {
                a: r(DVec2::new(l, 0.0), -50.0),
                b: r(DVec2::new(-0.4 * l, 0.8 * l), -50.0),
            },
        ),
    ];
    for (name, lattice) in cases {
        let k = flat_k(lattice, 5);
        let a_err = rel_err(k.a(), scaled(q, m.thickness));
        let d_err = rel_err(k.d(), scaled(q, m.thickness.powi(3) / 12.0));
        let b_max = k.b().iter().flatten().fold(0.0f64, |x, v| x.max(v.abs()));
        println!("{name}: A err {a_err:e}, D err {d_err:e}, |B| {b_max:e}");
        assert!(a_err < 1e-9, "{name}: A rel err {a_err:e}");
        assert!(d_err < 1e-9, "{name}: D rel err {d_err:e}");
        assert!(
            b_max < 1e-9 * m.thickness * q[0][0] * m.thickness,
            "{name}: B {b_max:e}"
        );
    }
}
