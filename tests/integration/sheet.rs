//! Finite sheets (issue 15): the folded Miura-ori as native tiles and as its homogenized plate.

use foldmat::pipeline::{self, RunSettings};
use foldmat::sheet::{LoadCase, Which};

/// The Miura-ori bent in its soft direction bends anticlastically, native and homogenized
/// alike: the curvature it takes across the load has the opposite sign of the imposed one.
#[test]
fn miura_bends_anticlastically_native_and_homogenized() {
    // A coarse uniform mesh (89 vertices; the shipped pattern is graded, 941) and a moderate
    // fold keep the test fast.
    let (p, mut s) = crate::fixtures::uniform_miura(2.5e-3);
    s.fold.target_magnitude_deg = 40.0;
    s.sheet.load_steps = 4;
    s.sheet.plate_triangles = Some(400);
    let m = pipeline::mesh(&p, &s).unwrap();
    let folded = pipeline::fold(&m.mesh, &p.material, &s, &mut |_, _| true).unwrap();
    let h = pipeline::homogenize(&m.mesh, &p.material, folded.last_state(), &s).unwrap();
    let load: LoadCase = "bend:0:30".parse().unwrap();
    let both = Which {
        native: true,
        homogenized: true,
    };
    let c = pipeline::sheet(
        &m.mesh,
        &h,
        &p.material,
        [3, 3],
        &load,
        both,
        &s,
        &mut |_| true,
    )
    .unwrap();
    for (name, r) in [
        ("native", c.native.as_ref().unwrap().report),
        ("homogenized", c.homogenized.as_ref().unwrap().report),
    ] {
        println!(
            "{name}: k_along {:.3e} 1/m, k_orth {:.3e} 1/m, energy {:.3e} J, {} Newton steps",
            r.along_curvature, r.orthogonal_curvature, r.energy_j, r.newton_steps
        );
        assert!(
            r.along_curvature > 0.0,
            "{name}: the imposed curvature is positive"
        );
        assert!(
            r.orthogonal_curvature < -0.05 * r.along_curvature,
            "{name}: anticlastic ({r:?})"
        );
        assert_eq!(r.curvature_kind, "anticlastic");
    }
    let rms = c.rms_distance_over_size.unwrap();
    println!("rms distance / size {rms:.3e}");
    assert!(
        rms < 0.02,
        "the plate follows the native mid-surface: rms {rms:e}"
    );
}

/// Native tiles over the vertex budget are refused before anything is built (200 x 200 tiles
/// of a shipped cell would be tens of millions of vertices).
#[test]
fn native_tiles_over_the_vertex_budget_are_refused_before_anything_is_built() {
    use foldmat::mesh::PeriodicMesh;
    use foldmat::pattern::lattice::Lattice;
    use foldmat::pattern::material::Material;
    use foldmat::shell::config::CellConfig;
    use glam::DVec2;
    let mesh = PeriodicMesh::regular(
        Lattice {
            a: DVec2::new(0.01, 0.0),
            b: DVec2::new(0.0, 0.01),
        },
        4,
        4,
    )
    .unwrap();
    let m = Material::default();
    let mut settings = RunSettings::default();
    settings.mesh.max_vertices = Some(10_000);
    let h = pipeline::homogenize(&mesh, &m, &CellConfig::flat(&mesh), &settings).unwrap();
    let load: LoadCase = "bend:0:30".parse().unwrap();
    let both = Which {
        native: true,
        homogenized: true,
    };
    // 16 cell vertices x 200 x 200 tiles: 640 000, over the budget.
    let r = pipeline::sheet(
        &mesh,
        &h,
        &m,
        [200, 200],
        &load,
        both,
        &settings,
        &mut |_| true,
    );
    let Err(e) = r else {
        panic!("a 200 x 200 native sheet was accepted");
    };
    assert!(
        matches!(
            e,
            pipeline::PipelineError::VertexBudget { limit: 10_000, .. }
        ),
        "{e}"
    );
}
