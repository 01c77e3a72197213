//! Homogenization of hand-made states with known geometry.

use foldmat::homogenize::{HomogenizeSettings, homogenize};
use foldmat::pattern::Assignment;
use foldmat::shell::energy::edge_angles;
use foldmat::state::CellState;

use crate::fixtures::pleat_zigzag;

#[test]
fn hand_folded_pleat_zigzag_homogenizes_with_zero_coupling_and_soft_cross_pleat_membrane() {
    let state = pleat_zigzag(0.02, 60.0, 8).unwrap();
    // The crease angles follow the FOLD sign convention: mountain -60, valley +60 degrees.
    let angles = edge_angles(&state.mesh, &state.config).unwrap();
    for (e, edge) in state.mesh.edges.iter().enumerate() {
        let deg = angles[e].to_degrees();
        match edge.crease.map(|c| c.assignment) {
            Some(Assignment::Mountain) => {
                assert!((deg + 60.0).abs() < 1e-9, "M edge {e}: {deg}")
            }
            Some(Assignment::Valley) => {
                assert!((deg - 60.0).abs() < 1e-9, "V edge {e}: {deg}")
            }
            None => assert!(deg.abs() < 1e-9, "facet edge {e}: {deg}"),
        }
    }
    // Round trip through a state file.
    let dir = std::env::temp_dir().join(format!("foldmat-zigzag-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("pleat-zigzag.json");
    state.save(&path).unwrap();
    let loaded = CellState::load(&path).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(loaded.config, state.config);

    let h = homogenize(
        &loaded.mesh,
        &loaded.material,
        &loaded.config,
        &HomogenizeSettings::default(),
    )
    .unwrap();
    let k = h.stiffness;
    let a = k.a();
    let b = k.b();
    let d = k.d();
    let norm = |m: [[f64; 3]; 3]| m.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
    let ratio = norm(b) / (norm(a) * norm(d)).sqrt();
    println!(
        "A = {a:?}\nB = {b:?}\nD = {d:?}\n|B|/sqrt(|A||D|) = {ratio:e}, relaxed by {:e} m",
        h.relaxation_max_displacement
    );
    println!("A_yy / A_xx = {}", a[1][1] / a[0][0]);
    // The zigzag is centrosymmetric about the middle of a facet: B vanishes to round-off.
    assert!(ratio < 1e-8, "coupling {ratio:e}");
    // Rigid facets: the state is an equilibrium already.
    assert!(
        h.relaxation_max_displacement < 1e-12,
        "relaxation moved {:e}",
        h.relaxation_max_displacement
    );
    // Across the pleats (x) the sheet unfolds: far softer than along them (y).
    assert!(
        a[0][0] < 1e-3 * a[1][1],
        "A_xx {} vs A_yy {}",
        a[0][0],
        a[1][1]
    );
}
