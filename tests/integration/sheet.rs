//! Finite sheets (issue 15): the folded Miura-ori as native tiles and as its homogenized plate.

use foldmat::pattern::Pattern;
use foldmat::pipeline::{self, RunSettings};
use foldmat::sheet::{LoadCase, Which};

/// The Miura-ori bent in its soft direction bends anticlastically, native and homogenized
/// alike: the curvature it takes across the load has the opposite sign of the imposed one.
#[test]
fn miura_bends_anticlastically_native_and_homogenized() {
    let p = Pattern::load(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/miura.toml")).unwrap();
    let mut s = RunSettings::default();
    // A coarse uniform mesh (89 vertices; the shipped pattern is graded, 941) and a moderate
    // fold keep the test fast.
    s.mesh.edge_length = Some(2.5e-3);
    s.mesh.crease_refinement = Some(1.0);
    s.mesh.vertex_refinement = Some(1.0);
    s.fold.target_magnitude_deg = 40.0;
    s.sheet.load_steps = 4;
    s.sheet.plate_triangles = 400;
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
