use std::collections::HashMap;

use glam::DVec2;

use super::*;
use crate::mesh::obj;
use crate::pattern::{Crease, CreaseCurve, MeshSettings};

fn shipped(name: &str) -> Pattern {
    Pattern::load(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("patterns")
            .join(format!("{name}.toml")),
    )
    .unwrap()
}

fn segment(from: [f64; 2], to: [f64; 2], assignment: Assignment) -> Crease {
    Crease {
        id: None,
        stiffness: None,
        assignment,
        curve: CreaseCurve::Segment {
            from: DVec2::from(from),
            to: DVec2::from(to),
        },
    }
}

use crate::pattern::Assignment;

/// Checks everything a mesh of `p` must satisfy; returns its quality.
fn check(p: &Pattern) -> (PeriodicMesh, MeshQuality) {
    let (mesh, q) = mesh_pattern(p).unwrap_or_else(|e| panic!("{}: {e}", p.name));
    let lat = mesh.lattice;
    // Masters in [0, 1)^2, triangles counter-clockwise (PeriodicMesh::new checks the latter).
    for x in &mesh.rest_positions {
        let uv = lat.to_lattice(*x);
        assert!(
            uv.x >= -1e-15 && uv.x < 1.0 && uv.y >= -1e-15 && uv.y < 1.0,
            "{uv:?}"
        );
    }
    // Area.
    let area: f64 = (0..mesh.triangles.len()).map(|t| mesh.rest_area(t)).sum();
    let cell = lat.signed_area();
    assert!(
        ((area - cell) / cell).abs() < 1e-12,
        "{}: area {area} vs {cell}",
        p.name
    );
    // Crease coverage (straight creases: crease-edge length equals crease length).
    let mut per_crease = vec![0.0; p.creases.len()];
    for e in &mesh.edges {
        if let Some(t) = e.crease {
            per_crease[t.crease as usize] +=
                (mesh.rest_corner(e.ends[1]) - mesh.rest_corner(e.ends[0])).length();
            assert_eq!(t.assignment, p.creases[t.crease as usize].assignment);
        }
    }
    for (i, c) in p.creases.iter().enumerate() {
        let len = c.curve.length();
        let tol = if matches!(c.curve, CreaseCurve::CubicBezier { .. }) {
            2e-3
        } else {
            1e-9
        };
        assert!(
            ((per_crease[i] - len) / len).abs() < tol,
            "{} crease {i}: edges {} vs curve {len}",
            p.name,
            per_crease[i]
        );
    }
    // Quality.
    assert!(
        q.min_angle_deg >= p.mesh.min_angle_deg - 3.0,
        "{}: {q:?}",
        p.name
    );
    assert!(
        q.max_edge_length <= 2.0 * p.mesh.target_edge_length,
        "{}: {q:?}",
        p.name
    );
    // Boundary matching: a 2 x 2 patch is a manifold whose only boundary edges lie on its
    // outline, and whose outline length is that of a 2 x 2 block of cells.
    let (x, ta, tb) = obj::rest_state(&mesh);
    let t = obj::tile(&mesh, &x, ta, tb, [2, 2]);
    let mut count: HashMap<(u32, u32), i32> = HashMap::new();
    for f in &t.triangles {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut outline = 0.0;
    for (&(a, b), &c) in &count {
        assert!(c == 1 || c == 2, "edge used {c} times");
        if c == 1 {
            let (pa, pb) = (t.positions[a as usize], t.positions[b as usize]);
            for pt in [pa, pb] {
                let uv = lat.to_lattice(pt.truncate());
                let on = |s: f64| s.abs() < 1e-9 || (s - 2.0).abs() < 1e-9;
                assert!(on(uv.x) || on(uv.y), "inner boundary edge at {uv:?}");
            }
            outline += (pb - pa).length();
        }
    }
    let expect = 2.0 * lat.perimeter();
    assert!(
        ((outline - expect) / expect).abs() < 1e-12,
        "{outline} vs {expect}"
    );
    let tiled_area: f64 = t
        .triangles
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| t.positions[i as usize].truncate());
            0.5 * (b - a).perp_dot(c - a)
        })
        .sum();
    assert!(((tiled_area - 4.0 * cell) / cell).abs() < 1e-11);
    eprintln!("{}: {q:?}", p.name);
    (mesh, q)
}

#[test]
fn shipped_patterns_mesh() {
    for name in ["flat", "pleat", "miura"] {
        let p = shipped(name);
        let (mesh, q) = check(&p);
        assert_eq!(q.crease_edges > 0, !p.creases.is_empty());
        // Every crease has crease edges.
        for i in 0..p.creases.len() {
            assert!(
                mesh.edges
                    .iter()
                    .any(|e| e.crease.map(|t| t.crease as usize) == Some(i))
            );
        }
    }
}

#[test]
fn miura_vertices_are_shared() {
    // The degree-4 vertices of the Miura cell are single mesh vertices joining 4 crease edges.
    let p = shipped("miura");
    let (mesh, _) = mesh_pattern(&p).unwrap();
    let mut degree = vec![0; mesh.vertex_count()];
    for e in &mesh.edges {
        if e.crease.is_some() {
            degree[e.ends[0].vertex as usize] += 1;
            degree[e.ends[1].vertex as usize] += 1;
        }
    }
    assert_eq!(degree.iter().filter(|&&d| d == 4).count(), 4);
    assert!(degree.iter().all(|&d| d == 0 || d == 2 || d == 4));
}

fn sheared(creases: Vec<Crease>) -> Pattern {
    let l = 0.02;
    Pattern {
        name: "sheared".into(),
        description: String::new(),
        lattice: Lattice {
            a: DVec2::new(l, 0.0),
            b: DVec2::new(0.3 * l, l),
        },
        material: Default::default(),
        creases,
        mesh: MeshSettings {
            target_edge_length: 1e-3,
            min_angle_deg: 25.0,
            ..MeshSettings::default()
        },
    }
}

#[test]
fn sheared_lattice_meshes() {
    check(&sheared(vec![]));
    // A crease along b through the corner, and a diagonal crease a + b, crossing it at the
    // corner only and the boundary at the corners.
    let l = 0.02;
    let p = sheared(vec![
        segment([0.005, 0.0], [0.005 + 0.3 * l, l], Assignment::Mountain),
        segment([0.0, 0.0], [1.3 * l, l], Assignment::Valley),
    ]);
    check(&p);
}

#[test]
fn diagonal_crease_crossing_boundary() {
    // A crease of direction a + 2b starting inside the cell: it leaves through the top twice
    // and through the right once before it closes up at the translate of its start.
    let mut p = shipped("flat");
    p.creases = vec![segment([0.007, 0.003], [0.027, 0.043], Assignment::Valley)];
    p.name = "diagonal".into();
    let (mesh, _) = check(&p);
    // Plus a crossing crease: an exact shared vertex where they cross.
    p.creases
        .push(segment([0.0, 0.011], [0.02, 0.011], Assignment::Mountain));
    let (mesh2, _) = check(&p);
    assert!(mesh2.vertex_count() > mesh.vertex_count() / 2);
    let mut degree = vec![0; mesh2.vertex_count()];
    for e in &mesh2.edges {
        if e.crease.is_some() {
            degree[e.ends[0].vertex as usize] += 1;
            degree[e.ends[1].vertex as usize] += 1;
        }
    }
    // The diagonal crosses y = 0.011 twice per cell.
    assert_eq!(degree.iter().filter(|&&d| d == 4).count(), 2);
}

#[test]
fn sheared_diagonal_crease() {
    let l = 0.02;
    let p = sheared(vec![segment(
        [0.002, 0.001],
        [0.002 + l + 0.3 * l, 0.001 + l],
        Assignment::Mountain,
    )]);
    check(&p);
}

#[test]
fn bezier_crease_meshes() {
    let mut p = shipped("flat");
    p.name = "bezier".into();
    p.creases = vec![Crease {
        id: Some("wave".into()),
        stiffness: None,
        assignment: Assignment::Valley,
        curve: CreaseCurve::CubicBezier {
            points: [
                DVec2::new(0.01, 0.0),
                DVec2::new(0.016, 0.007),
                DVec2::new(0.004, 0.013),
                DVec2::new(0.01, 0.02),
            ],
        },
    }];
    let (mesh, q) = check(&p);
    assert!(q.crease_edges >= 20, "{q:?}");
    // Crease vertices lie on the curve.
    let c = crate::pattern::geometry::cubic(match &p.creases[0].curve {
        CreaseCurve::CubicBezier { points } => points,
        _ => unreachable!(),
    });
    use kurbo::ParamCurveNearest;
    for e in &mesh.edges {
        if e.crease.is_some() {
            let x = mesh.rest_corner(e.ends[0]);
            let n = c.nearest(kurbo::Point::new(x.x, x.y), 1e-12);
            assert!(n.distance_sq.sqrt() < 1e-12, "{}", n.distance_sq.sqrt());
        }
    }
}

#[test]
fn unmatched_creases_are_rejected() {
    let mut p = shipped("flat");
    p.creases = vec![segment([0.005, 0.0], [0.006, 0.02], Assignment::Mountain)];
    match mesh_pattern(&p) {
        Err(MeshingError::Pattern(PatternError::DanglingEnd { crease, .. })) => {
            assert_eq!(crease.index, 0)
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn fine_mesh_builds() {
    let mut p = shipped("miura");
    p.mesh.target_edge_length = 1.5e-4;
    let t0 = std::time::Instant::now();
    let (_, q) = mesh_pattern(&p).unwrap();
    let dt = t0.elapsed();
    eprintln!("fine miura: {q:?} in {dt:?}");
    assert!(q.vertices > 15_000, "{q:?}");
}

#[test]
fn obj_export() {
    let p = shipped("pleat");
    let (mesh, _) = mesh_pattern(&p).unwrap();
    let dir = std::env::temp_dir().join(format!("foldmat-obj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (x, ta, tb) = obj::rest_state(&mesh);
    obj::write_cell_obj(dir.join("cell.obj"), &mesh, &x, ta, tb).unwrap();
    obj::write_tiled_obj(dir.join("tiled.obj"), &mesh, &x, ta, tb, 3).unwrap();
    let text = std::fs::read_to_string(dir.join("tiled.obj")).unwrap();
    let t = obj::tile(&mesh, &x, ta, tb, [3, 3]);
    assert_eq!(
        text.lines().filter(|l| l.starts_with("v ")).count(),
        t.positions.len()
    );
    assert_eq!(
        text.lines().filter(|l| l.starts_with("f ")).count(),
        9 * mesh.triangles.len()
    );
    // Welded: a k x k patch of a torus mesh has n k^2 + (k+1)-ish extra boundary copies.
    assert!(t.positions.len() < 9 * mesh.vertex_count() + 8 * 60);
    std::fs::remove_dir_all(&dir).ok();
}

fn crease_degrees(mesh: &PeriodicMesh) -> Vec<usize> {
    let mut degree = vec![0; mesh.vertex_count()];
    for e in &mesh.edges {
        if e.crease.is_some() {
            degree[e.ends[0].vertex as usize] += 1;
            degree[e.ends[1].vertex as usize] += 1;
        }
    }
    degree
}

#[test]
fn star_of_creases_and_crease_on_boundary() {
    let mut p = shipped("flat");
    p.name = "star".into();
    let c = [0.01, 0.01];
    let ends = [
        [0.0, 0.0],
        [0.02, 0.0],
        [0.0, 0.02],
        [0.02, 0.02],
        [0.01, 0.0],
        [0.01, 0.02],
        [0.0, 0.01],
        [0.02, 0.01],
    ];
    p.creases = ends
        .iter()
        .enumerate()
        .map(|(i, &e)| {
            let a = if i % 2 == 0 {
                Assignment::Mountain
            } else {
                Assignment::Valley
            };
            segment(c, e, a)
        })
        .collect();
    let (mesh, _) = check(&p);
    let d = crease_degrees(&mesh);
    let mut hist = [0usize; 9];
    for &k in &d {
        hist[k] += 1;
    }
    // Centre: 8; the corner (one vertex): 4; edge midpoints (two vertices): 2 each.
    assert_eq!(hist[8], 1, "{hist:?}");
    assert_eq!(hist[4], 1, "{hist:?}");
    // A crease lying on the cell boundary (left side = right side).
    p.creases = vec![segment([0.0, 0.0], [0.0, 0.02], Assignment::Valley)];
    p.name = "boundary crease".into();
    let (mesh, q) = check(&p);
    assert_eq!(q.crease_edges, 20);
    assert!(mesh.crease_edges().iter().all(|&e| {
        mesh.rest_corner(mesh.edges[e as usize].ends[0]).x.abs() < 1e-15
            || (mesh.rest_corner(mesh.edges[e as usize].ends[0]).x - 0.02).abs() < 1e-15
    }));
}

#[test]
fn bezier_crossing_a_straight_crease() {
    let mut p = shipped("flat");
    p.name = "bezier x line".into();
    p.creases = vec![
        Crease {
            id: Some("wave".into()),
            stiffness: None,
            assignment: Assignment::Valley,
            curve: CreaseCurve::CubicBezier {
                points: [
                    DVec2::new(0.01, 0.0),
                    DVec2::new(0.02, 0.012),
                    DVec2::new(0.0, 0.008),
                    DVec2::new(0.01, 0.02),
                ],
            },
        },
        segment([0.0, 0.006], [0.02, 0.006], Assignment::Mountain),
    ];
    let (mesh, _) = check(&p);
    let d = crease_degrees(&mesh);
    assert_eq!(d.iter().filter(|&&k| k == 4).count(), 1);
    assert!(d.iter().all(|&k| k == 0 || k == 2 || k == 4));
}

/// Crease edges of a graded mesh have about the crease size h / r, every triangle away from
/// the constraints is no larger than the field asks, the far field keeps the uniform size,
/// and the mesh passes every check of a uniform one (matched boundary, crease coverage).
#[test]
fn graded_mesh_follows_its_size_field() {
    for (name, r, rv) in [("miura", 4.0, 4.0), ("curved-pleat", 3.0, 1.0)] {
        let mut p = shipped(name);
        p.mesh.target_edge_length = 2e-3;
        p.mesh.crease_refinement = 1.0;
        p.mesh.vertex_refinement = 1.0;
        let uniform = mesh_pattern(&p).unwrap().1;
        p.mesh.crease_refinement = r;
        p.mesh.vertex_refinement = rv;
        let (mesh, q) = check(&p);
        let h = p.mesh.target_edge_length;
        let (mut crease_sum, mut crease_n) = (0.0, 0);
        for e in mesh.edges.iter().filter(|e| e.crease.is_some()) {
            crease_sum += (mesh.rest_corner(e.ends[1]) - mesh.rest_corner(e.ends[0])).length();
            crease_n += 1;
        }
        let mean = crease_sum / crease_n as f64;
        assert!(
            mean > 0.6 * h / r && mean < 1.1 * h / r,
            "{name}: mean crease edge {mean:e} vs h/r {:e}",
            h / r
        );
        // The field, rebuilt from the crease edges.
        let segs = mesh
            .edges
            .iter()
            .filter(|e| e.crease.is_some())
            .map(|e| {
                let (a, b) = (mesh.rest_corner(e.ends[0]), mesh.rest_corner(e.ends[1]));
                let uv = mesh.lattice.to_lattice(a);
                let shift = mesh.lattice.from_lattice(uv.floor());
                [a - shift, b - shift]
            })
            .collect();
        // Crease vertices: mesh vertices with three or more crease edges.
        let mut crease_degree = vec![0; mesh.vertex_count()];
        for e in mesh.edges.iter().filter(|e| e.crease.is_some()) {
            crease_degree[e.ends[0].vertex as usize] += 1;
            crease_degree[e.ends[1].vertex as usize] += 1;
        }
        let vertices = (0..mesh.vertex_count())
            .filter(|&v| crease_degree[v] >= 3)
            .map(|v| mesh.rest_positions[v])
            .collect::<Vec<_>>();
        if rv > 1.0 {
            assert!(!vertices.is_empty(), "{name}");
        }
        let field =
            SizeField::graded(mesh.lattice, h, r, p.mesh.grading, segs).with_vertices(vertices, rv);
        let mut over = 0;
        for t in 0..mesh.triangles.len() {
            let c = mesh.triangles[t].map(|c| mesh.rest_corner(c));
            let centroid = (c[0] + c[1] + c[2]) / 3.0;
            let size = sizing::equilateral_size(mesh.rest_area(t));
            let s = field.at(centroid);
            assert!(
                size <= 1.0001 * h,
                "{name}: triangle {t} of size {size:e} > h"
            );
            if size > 1.3 * s {
                over += 1;
            }
        }
        let frac = over as f64 / mesh.triangles.len() as f64;
        assert!(frac < 0.05, "{name}: {over} triangles over 1.3 x the field");
        assert!(
            q.min_angle_deg >= p.mesh.min_angle_deg - 3.0,
            "{name}: {q:?}"
        );
        assert!(q.vertices > uniform.vertices, "{name}");
        // The budget estimate is an upper estimate, within a factor 2.
        let est = estimate_vertices(&p);
        assert!(
            est as f64 >= 0.9 * q.vertices as f64 && est < 2 * q.vertices,
            "{name}: estimate {est} for {} vertices",
            q.vertices
        );
    }
}

/// `crease_refinement = 1` is the uniform mesher, vertex for vertex (the Miura at 1 mm has
/// 587 vertices, as in every study before grading existed).
#[test]
fn ungraded_mesh_is_unchanged() {
    let mut p = shipped("miura");
    p.mesh.target_edge_length = 1e-3;
    p.mesh.crease_refinement = 1.0;
    p.mesh.vertex_refinement = 1.0;
    assert!(!p.mesh.is_graded());
    assert_eq!(mesh_pattern(&p).unwrap().1.vertices, 587);
}

#[test]
fn bad_grading_settings_are_refused_with_their_name() {
    for (r, g, what) in [
        (0.5, 0.3, "crease_refinement"),
        (f64::NAN, 0.3, "crease_refinement"),
        (100.0, 0.3, "crease_refinement"),
        (4.0, 0.0, "grading"),
        (4.0, f64::INFINITY, "grading"),
    ] {
        let mut p = shipped("miura");
        p.mesh.crease_refinement = r;
        p.mesh.grading = g;
        let e = mesh_pattern(&p).unwrap_err().to_string();
        assert!(e.contains(what), "{r} {g}: {e}");
    }
}
