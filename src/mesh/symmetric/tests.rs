//! The symmetric mesher: invariance of the mesh under every element on the shipped
//! symmetric patterns, quality against the Delaunay mesher.

use super::*;
use crate::pattern::symmetry::{DETECT_REL_TOL, detect};

/// A shipped pattern file (the library's defaults; the mesh layer may not use the library).
fn shipped(name: &str) -> Pattern {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("patterns")
        .join(format!("{name}.toml"));
    Pattern::load(&path).unwrap()
}

fn check_family(name: &str) -> (usize, f64) {
    let p = shipped(name);
    let d = detect(&p, DETECT_REL_TOL);
    let (mesh, q, info) =
        mesh_pattern_symmetric(&p, &d.group, 200_000).unwrap_or_else(|e| panic!("{name}: {e}"));
    let maps = vertex_maps(&mesh, &d.group).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(maps.len(), d.group.order());
    // Every map is a permutation.
    for m in &maps {
        let mut seen = vec![false; m.len()];
        for &w in m {
            assert!(!seen[w as usize], "{name}: not a permutation");
            seen[w as usize] = true;
        }
    }
    // Every crease is covered: crease edge length against the crease length in the cell.
    let crease_len: f64 = mesh
        .edges
        .iter()
        .filter(|e| e.crease.is_some())
        .map(|e| (mesh.rest_corner(e.ends[1]) - mesh.rest_corner(e.ends[0])).length())
        .sum();
    let expected = p.total_crease_length();
    assert!(
        (crease_len - expected).abs() < 0.02 * expected,
        "{name}: crease edges {crease_len} m, creases {expected} m"
    );
    let (_, dq) = crate::mesh::mesh_pattern(&p).unwrap();
    println!(
        "{name:24} order {:2}: {} vertices (Delaunay {}), min angle {:.1} deg (Delaunay {:.1}), max edge {:.2e} (Delaunay {:.2e}), domain {} vertices",
        info.order,
        q.vertices,
        dq.vertices,
        q.min_angle_deg,
        dq.min_angle_deg,
        q.max_edge_length,
        dq.max_edge_length,
        info.domain.len()
    );
    (q.vertices, q.min_angle_deg)
}

#[test]
fn symmetric_meshes_are_invariant_spiral_3() {
    check_family("spiral-3");
}

#[test]
fn symmetric_meshes_are_invariant_spiral_4() {
    check_family("spiral-4");
}

#[test]
fn symmetric_meshes_are_invariant_curved_squares() {
    check_family("curved-squares");
}

#[test]
fn symmetric_meshes_are_invariant_tri_wing() {
    check_family("mitani-tri-wing");
}

#[test]
fn symmetric_meshes_are_invariant_miura() {
    check_family("miura-ori");
}

#[test]
fn a_trivial_group_is_refused() {
    let p = shipped("sheared-curved-miura");
    let g = SymmetryGroup::trivial(&p.lattice);
    assert!(matches!(
        mesh_pattern_symmetric(&p, &g, 200_000),
        Err(SymmetricMeshError::Trivial)
    ));
}

/// Every shipped pattern file with a symmetry meshes symmetrically, invariant under its group,
/// with a minimum angle within 3 degrees of what it asks.
#[test]
fn every_shipped_symmetric_pattern_meshes_invariantly() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("patterns");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    let mut meshed = 0;
    for path in names {
        let p = Pattern::load(&path).unwrap();
        let d = detect(&p, DETECT_REL_TOL);
        if d.group.order() <= 1 {
            continue;
        }
        let (mesh, q, _) = mesh_pattern_symmetric(&p, &d.group, 200_000)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        vertex_maps(&mesh, &d.group).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let (_, dq) = crate::mesh::mesh_pattern(&p).unwrap();
        println!(
            "{:40} order {:2}: {:5} vertices, min angle {:.1} deg (Delaunay: {} vertices, {:.1} deg)",
            path.file_name().unwrap().to_string_lossy(),
            d.group.order(),
            q.vertices,
            q.min_angle_deg,
            dq.vertices,
            dq.min_angle_deg
        );
        // Input angles (between creases) bound both meshers.
        assert!(
            q.min_angle_deg > (p.mesh.min_angle_deg - 3.0).min(dq.min_angle_deg - 1.0),
            "{}: min angle {}",
            path.display(),
            q.min_angle_deg
        );
        meshed += 1;
    }
    assert!(meshed >= 20, "{meshed}");
}

/// A graded symmetric mesh follows the size field as the Delaunay mesher's does (crease
/// edges at about `h / crease_refinement`, a similar vertex count) and stays invariant.
#[test]
fn graded_symmetric_meshes_follow_the_size_field() {
    let mut p = shipped("spiral-3");
    p.mesh.crease_refinement = 4.0;
    p.mesh.vertex_refinement = 2.0;
    let h = p.mesh.target_edge_length;
    let d = detect(&p, DETECT_REL_TOL);
    let (mesh, q, _) = mesh_pattern_symmetric(&p, &d.group, 200_000).unwrap();
    vertex_maps(&mesh, &d.group).unwrap();
    let (_, dq) = crate::mesh::mesh_pattern(&p).unwrap();
    let crease: Vec<f64> = mesh
        .edges
        .iter()
        .filter(|e| e.crease.is_some())
        .map(|e| (mesh.rest_corner(e.ends[1]) - mesh.rest_corner(e.ends[0])).length())
        .collect();
    let mean = crease.iter().sum::<f64>() / crease.len() as f64;
    println!(
        "graded spiral-3: {} vertices (Delaunay {}), min angle {:.1} deg, crease edges {:.3} h",
        q.vertices,
        dq.vertices,
        q.min_angle_deg,
        mean / h
    );
    assert!(mean < 0.35 * h, "crease edges {} h", mean / h);
    let ratio = q.vertices as f64 / dq.vertices as f64;
    assert!(
        (0.75..1.33).contains(&ratio),
        "{} against {}",
        q.vertices,
        dq.vertices
    );
    assert!(
        q.min_angle_deg > p.mesh.min_angle_deg - 3.0,
        "{}",
        q.min_angle_deg
    );
}

/// The point lookup finds a point across a bucket's side and across the cell's boundary (where
/// the lattice coordinates wrap from 1 to 0), within its tolerance and not beyond it.
#[test]
fn torus_points_are_found_across_bucket_sides_and_the_cell_boundary() {
    let lattice = Lattice {
        a: DVec2::new(0.02, 0.0),
        b: DVec2::new(0.007, 0.015),
    };
    let tol = 1e-9 * 0.02;
    let mut torus = TorusPoints::new(&lattice, tol);
    // On the cell's side u = 0, on a bucket side (v = 1 / 4096 exactly), just below one (by
    // a quarter of the tolerance in v, 1.3e-9 here), and inside.
    let rest: Vec<DVec2> = [
        (0.0, 0.3),
        (0.5, 1.0 / 4096.0),
        (0.25, 2.0 / 4096.0 - 3e-10),
        (0.37, 0.61),
    ]
    .iter()
    .map(|&(u, v)| lattice.from_lattice(DVec2::new(u, v)))
    .collect();
    for (v, x) in rest.iter().enumerate() {
        torus.insert(v as u32, *x);
    }
    let along_a = lattice.a / lattice.a.length();
    let up = lattice.b / lattice.b.length();
    for (v, x) in rest.iter().enumerate() {
        for shift in [
            0.3 * tol * along_a,
            -0.3 * tol * along_a,
            0.3 * tol * up,
            -0.3 * tol * up,
        ] {
            // The point itself, nudged, and its image one cell over.
            for y in [*x + shift, *x + shift + lattice.a, *x + shift - lattice.b] {
                assert_eq!(torus.find(y, &rest), Some(v as u32), "{v}: {y}");
            }
        }
        assert_eq!(torus.find(*x + 3.0 * tol * along_a, &rest), None, "{v}");
    }
}
