//! Tests of the finite sheets: the plate kernel through the shared finite-difference checker,
//! its closed forms, and the flat sheet native against homogenized on every load case.

use glam::{DVec2, DVec3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::load::{LoadCase, LoadKind};
use super::plate::{self, PlateRest, PlateSide};
use super::*;
use crate::homogenize::{HomogenizeSettings, homogenize};
use crate::mesh::PeriodicMesh;
use crate::pattern::lattice::Lattice;
use crate::shell::fd_check::{FdSettings, check_kernel, min_triangle_height};
use crate::shell::membrane::{self, MembraneRest};
use crate::shell::{Order, Projection};
use crate::stiffness::PlateStiffness;

/// A random symmetric positive definite K with coupling, scaled like a 1 cm polymer sheet.
fn random_k(rng: &mut StdRng) -> [[f64; 6]; 6] {
    let scale: [f64; 6] = [4e5, 4e5, 2e5, 1e-3, 1e-3, 5e-4];
    let mut m = [[0.0; 6]; 6];
    for r in m.iter_mut() {
        for v in r.iter_mut() {
            *v = rng.random_range(-1.0..1.0);
        }
    }
    let mut k = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            let s: f64 =
                (0..6).map(|l| m[i][l] * m[j][l]).sum::<f64>() + if i == j { 2.0 } else { 0.0 };
            k[i][j] = s * (scale[i] * scale[j]).sqrt();
        }
    }
    k
}

fn stencil(rng: &mut StdRng, size: f64, amplitude: f64) -> ([DVec2; 3], [DVec3; 6]) {
    let rest = [
        DVec2::new(0.0, 0.0),
        DVec2::new(size, 0.1 * size),
        DVec2::new(0.3 * size, 0.9 * size),
    ];
    // Flaps: each edge's corner mirrored across the edge.
    let mut x = [DVec3::ZERO; 6];
    for k in 0..3 {
        x[k] = rest[k].extend(0.0);
    }
    for k in 0..3 {
        let (a, b) = (rest[(k + 1) % 3], rest[(k + 2) % 3]);
        let m = 0.5 * (a + b);
        x[3 + k] = (2.0 * m - rest[k]).extend(0.0);
    }
    for p in x.iter_mut() {
        *p += DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * amplitude
            * size;
    }
    (rest, x)
}

fn check_plate(seed: u64, sides: [PlateSide; 3], size: f64, amplitude: f64) {
    let mut rng = StdRng::seed_from_u64(seed);
    let k = random_k(&mut rng);
    let (rest, x) = stencil(&mut rng, size, amplitude);
    let r = PlateRest::new(rest, sides).unwrap();
    let mut q = [0.0; 21];
    for (i, p) in x.iter().enumerate() {
        q[3 * i..3 * i + 3].copy_from_slice(&p.to_array());
    }
    for v in &mut q[18..] {
        *v = rng.random_range(-0.3..0.3);
    }
    let h = min_triangle_height(x[0], x[1], x[2]);
    check_kernel(
        &q,
        |q, o| {
            let x: [DVec3; 6] =
                std::array::from_fn(|i| DVec3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2]));
            plate::evaluate(&r, &k, &x, &[q[18], q[19], q[20]], o)
        },
        &FdSettings::new(h),
    )
    .unwrap_or_else(|e| panic!("seed {seed}, sides {sides:?}: {e}"));
}

const INTERIOR: [PlateSide; 3] = [
    PlateSide::Interior { sign: 1.0 },
    PlateSide::Interior { sign: -1.0 },
    PlateSide::Interior { sign: 1.0 },
];

#[test]
fn plate_kernel_passes_the_fd_checker_on_random_states() {
    for seed in 0..6 {
        check_plate(seed, INTERIOR, 0.01, 0.15);
    }
}

#[test]
fn plate_kernel_passes_the_fd_checker_with_free_edges() {
    let sides = [
        PlateSide::Free,
        PlateSide::Interior { sign: -1.0 },
        PlateSide::Free,
    ];
    for seed in 10..14 {
        check_plate(seed, sides, 0.01, 0.15);
    }
    check_plate(20, [PlateSide::Free; 3], 0.01, 0.15);
}

#[test]
fn plate_kernel_passes_the_fd_checker_near_degenerate_states() {
    // Nearly flat (tiny perturbation), tiny and huge scales, strongly folded flaps.
    check_plate(30, INTERIOR, 0.01, 1e-4);
    check_plate(31, INTERIOR, 1e-6, 0.1);
    check_plate(32, INTERIOR, 10.0, 0.1);
    check_plate(33, INTERIOR, 0.01, 0.6);
}

#[test]
fn flat_isotropic_plate_membrane_is_the_stvk_membrane() {
    let m = crate::pattern::material::Material::default();
    let q = m.plane_stress_matrix();
    let h = m.thickness;
    let k = PlateStiffness::from_blocks(
        q.map(|r| r.map(|v| v * h)),
        [[0.0; 3]; 3],
        q.map(|r| r.map(|v| v * h * h * h / 12.0)),
    );
    let mut rng = StdRng::seed_from_u64(7);
    let (rest, mut x) = stencil(&mut rng, 0.01, 0.0);
    // In-plane stretch and shear plus a rigid rotation: no bending.
    let rot = glam::DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 0.7);
    for p in x.iter_mut() {
        *p = rot * DVec3::new(1.03 * p.x + 0.02 * p.y, 0.99 * p.y, 0.0);
    }
    let r = PlateRest::new(rest, INTERIOR).unwrap();
    let w = plate::evaluate(&r, &k.k, &x, &[0.0; 3], Order::Energy)
        .unwrap()
        .energy;
    let mr = MembraneRest::new(rest).unwrap();
    let wm = membrane::evaluate(
        &mr,
        &m,
        &[x[0], x[1], x[2]],
        Order::Energy,
        Projection::None,
    )
    .unwrap()
    .energy;
    assert!((w - wm).abs() <= 1e-12 * wm, "plate {w:e}, membrane {wm:e}");
}

#[test]
fn load_strings_parse_and_print() {
    let l: LoadCase = "bend:90:30".parse().unwrap();
    assert_eq!(
        l.kind,
        LoadKind::Bend {
            angle: 30f64.to_radians()
        }
    );
    assert!((l.direction - 90f64.to_radians()).abs() < 1e-15);
    assert_eq!(l.to_string(), "bend:90:30");
    let t: LoadCase = "twist:30".parse().unwrap();
    assert_eq!(t.to_string(), "twist:0:30");
    assert!("stretch:0:0.01".parse::<LoadCase>().is_ok());
    assert!("pull-corner:0.1".parse::<LoadCase>().is_ok());
    for bad in [
        "bend:0",
        "stretch:0:NaN",
        "stretch:0:2",
        "twist:400",
        "pull:1",
        "",
    ] {
        assert!(bad.parse::<LoadCase>().is_err(), "{bad}");
    }
}

/// Pull-corner on a 60 degree rhombus outline (the tri-wing's lattice): every corner region
/// holds vertices of the outline and lies at its corner, and the (+u, +v) corner is the lifted
/// one. (The corners of the (u, v) bounding box, used before, lie outside such an outline.)
#[test]
fn pull_corner_regions_sit_in_the_corners_of_a_rhombus() {
    use super::load::{Anchor, SheetFrame, constraints};
    let (l, n) = (0.06, 30);
    let sides = [
        DVec3::new(l, 0.0, 0.0),
        DVec3::new(0.5 * l, 0.75f64.sqrt() * l, 0.0),
    ];
    let origin = DVec3::new(0.01, -0.02, 0.003);
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (s, t) = (i as f64 / n as f64, j as f64 / n as f64);
            positions.push(origin + s * sides[0] + t * sides[1]);
        }
    }
    let weights = vec![1.0; positions.len()];
    let load: LoadCase = "pull-corner:0.1".parse().unwrap();
    let frame = SheetFrame::new(origin, sides, load.direction, 0.15);
    let cs = constraints(&load, &frame, &positions, &weights, 300).unwrap();
    assert_eq!(cs.len(), 12);
    let mut lifted = 0;
    for (k, corner) in frame.corners.iter().enumerate() {
        let c = &cs[3 * k];
        assert!(!c.vertices.is_empty());
        // Every vertex of the region within w of its corner along both sides.
        for &v in &c.vertices {
            let q = positions[v as usize] - *corner;
            assert!(q.length() < 2.0 * frame.width, "corner {k}: {q}");
        }
        if c.anchor == Anchor::Lifted {
            lifted += 1;
            assert_eq!(
                k, 2,
                "the (+u, +v) corner of this rhombus is origin + sides[0] + sides[1]"
            );
        }
    }
    assert_eq!(lifted, 1);
}

/// Bend and stretch on a 60 degree rhombus outline (the tri-wing's lattice): each end is a
/// full strip along one pair of the outline's sides, not a cut of the (u, v) bounding box
/// (which, loaded along 0 deg, holds only the acute corners). Along 90 deg the bend axis runs
/// along sides[0], so the ends are the strips along sides[0]; along 0 deg the ends are the
/// strips along sides[1], the sides nearest to the axis.
#[test]
fn end_regions_are_strips_along_the_sides_of_a_rhombus() {
    use super::load::{Anchor, SheetFrame, constraints};
    let (l, n) = (0.06, 30);
    let sides = [
        DVec3::new(l, 0.0, 0.0),
        DVec3::new(0.5 * l, 0.75f64.sqrt() * l, 0.0),
    ];
    let origin = DVec3::new(0.01, -0.02, 0.003);
    let mut st = Vec::new();
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (s, t) = (i as f64 / n as f64, j as f64 / n as f64);
            st.push((s, t));
            positions.push(origin + s * sides[0] + t * sides[1]);
        }
    }
    let weights = vec![1.0; positions.len()];
    let f = 0.15;
    for (spec, along_first) in [
        ("bend:90:30", true),
        ("bend:0:30", false),
        ("stretch:0:0.01", false),
        ("bend:-90:30", true),
    ] {
        let load: LoadCase = spec.parse().unwrap();
        let frame = SheetFrame::new(origin, sides, load.direction, f);
        let cs = constraints(&load, &frame, &positions, &weights, 10_000).unwrap();
        let [um, up] = frame.end_middles();
        assert!((um + up).abs() < 1e-12 * l, "{spec}: ends symmetric");
        for sign in [1i8, -1] {
            let mut across = Vec::new();
            let mut along = Vec::new();
            let mut centroid = DVec3::ZERO;
            let mut count = 0.0;
            for c in cs.iter().filter(|c| c.anchor == Anchor::End(sign)) {
                for &v in &c.vertices {
                    let (s, t) = st[v as usize];
                    let (b, a) = if along_first { (t, s) } else { (s, t) };
                    across.push(b);
                    along.push(a);
                    centroid += positions[v as usize];
                    count += 1.0;
                }
            }
            assert!(!across.is_empty(), "{spec}: end {sign} empty");
            // The end lies within f of one side ...
            let (bmin, bmax) = across
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |r, b| {
                    (r.0.min(*b), r.1.max(*b))
                });
            assert!(
                bmax - bmin <= f + 1e-9,
                "{spec}: end {sign} spans {bmin}..{bmax} across"
            );
            assert!(
                bmin < 1e-9 || bmax > 1.0 - 1e-9,
                "{spec}: end {sign} off the sides"
            );
            // ... and runs its whole length.
            let (amin, amax) = along
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |r, a| {
                    (r.0.min(*a), r.1.max(*a))
                });
            assert!(
                amin < 1e-9 && amax > 1.0 - 1e-9,
                "{spec}: end {sign} spans {amin}..{amax} along the side"
            );
            // The +u end is the one farther along d, and its centroid's u is the end's middle.
            let u = ((centroid / count) - frame.centre).dot(frame.d);
            let middle = if sign > 0 { up } else { um };
            assert!(u * sign as f64 > 0.0, "{spec}: end {sign} at u = {u}");
            assert!(
                (u - middle).abs() < 0.02 * (up - um),
                "{spec}: end {sign} centroid u {u} against its middle {middle}"
            );
        }
    }
}

/// A flat, uncreased 1 cm cell on a regular 4 x 4 mesh, homogenized (K exact on it).
fn flat_cell() -> (
    PeriodicMesh,
    Homogenized,
    crate::pattern::material::Material,
) {
    let l = 0.01;
    let mesh = PeriodicMesh::regular(
        Lattice {
            a: DVec2::new(l, 0.0),
            b: DVec2::new(0.0, l),
        },
        4,
        4,
    )
    .unwrap();
    let m = crate::pattern::material::Material::default();
    let h = homogenize(
        &mesh,
        &m,
        &crate::shell::config::CellConfig::flat(&mesh),
        &HomogenizeSettings::default(),
    )
    .unwrap();
    (mesh, h, m)
}

fn small_settings() -> SheetSettings {
    SheetSettings {
        load_steps: 3,
        plate_triangles: Some(288),
        ..SheetSettings::default()
    }
}

/// The shipped uncreased pattern (2 cm cell) on a coarse Delaunay mesh, homogenized.
fn flat_delaunay_cell(
    edge: f64,
) -> (
    PeriodicMesh,
    Homogenized,
    crate::pattern::material::Material,
) {
    let p =
        crate::pattern::Pattern::load(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/flat.toml"))
            .unwrap();
    let mut p = p;
    p.mesh.target_edge_length = edge;
    let (mesh, _) = crate::mesh::mesh_pattern(&p).unwrap();
    let h = homogenize(
        &mesh,
        &p.material,
        &crate::shell::config::CellConfig::flat(&mesh),
        &HomogenizeSettings::default(),
    )
    .unwrap();
    (mesh, h, p.material)
}

#[test]
fn flat_sheet_native_and_homogenized_agree_on_every_load_case() {
    // The same regular grid in both models: they agree to round-off (K itself is a linear
    // solve's result, good to ~1e-12 relative; the twist energy is small).
    agree_on_every_load_case(flat_cell(), 288, 1e-10, 1e-10);
}

#[test]
fn flat_delaunay_sheet_and_plate_agree_to_the_discretization_error() {
    // A Delaunay native mesh against the structured plate: to the discretization error.
    agree_on_every_load_case(flat_delaunay_cell(3e-3), 648, 2e-3, 0.12);
}

/// The flat-sheet discrepancy under refinement of both meshes (slow: `--ignored`).
#[test]
#[ignore]
fn flat_delaunay_discrepancy_shrinks_under_refinement() {
    for (edge, tris) in [(4e-3, 288), (2.8e-3, 648), (2e-3, 1152), (1.4e-3, 2592)] {
        println!("edge {edge:e} m, plate {tris} triangles");
        agree_on_every_load_case(flat_delaunay_cell(edge), tris, 1.0, 1.0);
    }
}

fn agree_on_every_load_case(
    cell: (
        PeriodicMesh,
        Homogenized,
        crate::pattern::material::Material,
    ),
    plate_triangles: usize,
    distance_tol: f64,
    energy_tol: f64,
) {
    let (mesh, h, m) = cell;
    let both = Which {
        native: true,
        homogenized: true,
    };
    for load in [
        "stretch:0:0.01",
        "stretch:90:0.01",
        "bend:0:40",
        "bend:90:40",
        "twist:2",
        "pull-corner:0.1",
    ] {
        let load: LoadCase = load.parse().unwrap();
        let settings = SheetSettings {
            plate_triangles: Some(plate_triangles),
            ..small_settings()
        };
        let c = compare(&mesh, &h, m, [3, 3], &load, both, &settings, &mut |_| true).unwrap();
        let (n, p) = (c.native.as_ref().unwrap(), c.homogenized.as_ref().unwrap());
        let rms = c.rms_distance_over_size.unwrap();
        let max = c.max_distance_over_size.unwrap();
        let de = (n.report.energy_j - p.report.energy_j).abs() / n.report.energy_j.abs();
        println!(
            "penalty native {:.3e} plate {:.3e}; native {} tri {} verts, plate {} tri",
            n.report.penalty_energy_j,
            p.report.penalty_energy_j,
            n.report.triangles,
            n.report.vertices,
            p.report.triangles
        );
        println!(
            "  newton native {} ({:.3} s/step), plate {} ({:.3} s/step)",
            n.report.newton_steps,
            n.report.step_time_s,
            p.report.newton_steps,
            p.report.step_time_s
        );
        println!(
            "{load}: rms {rms:.2e} max {max:.2e} energy native {:.4e} plate {:.4e} (rel {de:.2e}) k_orth {:.3e} / {:.3e} k_along {:.3e} / {:.3e}",
            n.report.energy_j,
            p.report.energy_j,
            n.report.orthogonal_curvature,
            p.report.orthogonal_curvature,
            n.report.along_curvature,
            p.report.along_curvature
        );
        assert!(max < distance_tol, "{load}: max distance / size {max:e}");
        assert!(de < energy_tol, "{load}: energies differ by {de:e}");
    }
}

/// The default plate keeps its elements' size against the material's bending length: twice
/// the tiles along each side, four times the triangles (the old fixed count kept ~1000 and let
/// the elements grow with the sheet); a K with a shorter bending length gets a finer plate; an
/// explicit count or edge length overrides it, and the per-tile floor holds for a stiff-bending
/// K.
#[test]
fn default_plate_follows_the_bending_length() {
    use super::solve::bending_length;
    use crate::stiffness::PlateStiffness;
    let iso = |a: f64, d: f64| {
        let m = |x: f64| [[x, 0.3 * x, 0.0], [0.3 * x, x, 0.0], [0.0, 0.0, 0.35 * x]];
        PlateStiffness::from_blocks(m(a), [[0.0; 3]; 3], m(d))
    };
    // Bending length 1 mm: 12 D / A = 1e-6 m^2.
    let k = iso(1e4, 1e4 * 1e-6 / 12.0);
    let l = bending_length(&k).unwrap();
    assert!((l - 1e-3).abs() < 1e-12, "{l}");
    let s = SheetSettings::default();
    let cell = 0.02 * 0.02;
    let n3 = s.plate_size(&k, 9.0 * cell, [3, 3]);
    let n6 = s.plate_size(&k, 36.0 * cell, [6, 6]);
    assert_eq!(n3, 7200, "two triangles per square bending length");
    assert_eq!(n6, 4 * n3);
    // Half the bending length: four times the triangles.
    let k2 = iso(1e4, 1e4 * 0.25e-6 / 12.0);
    assert_eq!(s.plate_size(&k2, 9.0 * cell, [3, 3]), 4 * n3);
    // Bending length 10 mm: the floor of 112 per tile.
    let k3 = iso(1e4, 1e4 * 1e-4 / 12.0);
    assert_eq!(s.plate_size(&k3, 9.0 * cell, [3, 3]), 9 * 112);
    assert_eq!(s.plate_size(&k3, 36.0 * cell, [6, 6]), 36 * 112);
    let given = SheetSettings {
        plate_triangles: Some(500),
        ..s
    };
    assert_eq!(given.plate_size(&k, 36.0 * cell, [6, 6]), 500);
    let edge = SheetSettings {
        plate_edge_length: Some(2e-3),
        ..s
    };
    assert_eq!(edge.plate_size(&k, 9.0 * cell, [3, 3]), 1800);
    let capped = SheetSettings {
        plate_max_triangles: 1000,
        ..s
    };
    assert_eq!(capped.plate_size(&k, 36.0 * cell, [6, 6]), 1000);
}

/// The plate's grid on a 60 degree rhombus is split along the quads' shorter diagonal (every
/// triangle equilateral: no angle above 60 deg + rounding; the longer diagonal gave 30-30-120
/// deg triangles), a rectangle's grid keeps the (i, j)-(i+1, j+1) diagonal, and `sample`
/// interpolates on the triangles the plate has: at each triangle's centroid it returns the
/// centroid of the deformed triangle.
#[test]
fn plate_grid_takes_the_short_diagonal_and_sample_follows_it() {
    use crate::stiffness::PlateStiffness;
    let m = |x: f64| [[x, 0.3 * x, 0.0], [0.3 * x, x, 0.0], [0.0, 0.0, 0.35 * x]];
    let k = PlateStiffness::from_blocks(m(1e4), [[0.0; 3]; 3], m(1e-3));
    let l = 0.06;
    let origin = DVec3::new(0.01, -0.02, 0.003);
    let rhombus = [
        DVec3::new(l, 0.0, 0.0),
        DVec3::new(0.5 * l, 0.75f64.sqrt() * l, 0.0),
    ];
    let rectangle = [DVec3::new(l, 0.0, 0.0), DVec3::new(0.0, 0.8 * l, 0.0)];
    for (sides, max_deg) in [(rhombus, 60.0 + 1e-6), (rectangle, 90.0 + 1e-6)] {
        let p = PlateSheet::new(&k, origin, sides, [3, 3], 600).unwrap();
        let x = &p.reference().positions;
        let mut deformed = p.reference().clone();
        for q in &mut deformed.positions {
            let r = *q - origin;
            *q += DVec3::new(
                0.1 * r.y * r.y / l,
                0.05 * r.x * r.y / l,
                0.2 * r.x * r.x / l,
            );
        }
        for t in p.triangles() {
            let c = t.map(|v| x[v as usize]);
            for i in 0..3 {
                let (a, b) = (c[(i + 1) % 3] - c[i], c[(i + 2) % 3] - c[i]);
                let deg = a.angle_between(b).to_degrees();
                assert!(deg <= max_deg, "a {deg} deg corner on {sides:?}");
            }
            let centre = (c[0] + c[1] + c[2]) / 3.0;
            let want = t
                .iter()
                .map(|&v| deformed.positions[v as usize])
                .sum::<DVec3>()
                / 3.0;
            let got = p.sample(&deformed, centre);
            assert!((got - want).length() < 1e-12, "{got} against {want}");
        }
    }
}
