//! Hand-made cell states with known geometry, and shipped patterns set up for tests, for
//! validation (test fixtures, not public API).

use glam::{DVec2, DVec3};

use foldmat::mesh::{Corner, CreaseTag, MeshError, PeriodicMesh};
use foldmat::pattern::{Assignment, Lattice, Material};
use foldmat::shell::config::CellConfig;
use foldmat::state::CellState;

/// The pleat (square cell of side `length`, a mountain crease at x = L/4 and a valley at
/// x = 3L/4, both along y) folded rigidly into a zigzag: flat facets inclined at
/// +-fold/2, so both creases have fold angle `fold_angle_deg` (mountain negative). The
/// mesh is the regular `n x n` lattice mesh (`n` a multiple of 4), so the creases are
/// mesh edges. The tiling vector across the pleats shortens to L cos(fold/2).
pub fn pleat_zigzag(length: f64, fold_angle_deg: f64, n: usize) -> Result<CellState, MeshError> {
    assert!(
        n.is_multiple_of(4) && n >= 4,
        "n must be a positive multiple of 4"
    );
    let lattice = Lattice {
        a: DVec2::new(length, 0.0),
        b: DVec2::new(0.0, length),
    };
    let base = PeriodicMesh::regular(lattice, n, n)?;
    let mut creases = vec![];
    for (i, crease, assignment) in [
        (n / 4, 0, Assignment::Mountain),
        (3 * n / 4, 1, Assignment::Valley),
    ] {
        for j in 0..n {
            let v0 = (i + j * n) as u32;
            let v1 = (i + ((j + 1) % n) * n) as u32;
            let off = if j + 1 == n { [0, 1] } else { [0, 0] };
            creases.push((
                Corner::new(v0, [0, 0]),
                Corner::new(v1, off),
                CreaseTag { crease, assignment },
            ));
        }
    }
    let mesh = PeriodicMesh::new(
        lattice,
        base.rest_positions.clone(),
        base.triangles.clone(),
        &creases,
    )?;
    let phi = 0.5 * fold_angle_deg.to_radians();
    let (c, s) = (phi.cos(), phi.sin());
    // Arc length X along the profile -> (x, z): up at slope phi to L/4, down to 3L/4, up to L.
    let profile = |x: f64| {
        let q = length / 4.0;
        if x <= q {
            (x * c, x * s)
        } else if x <= 3.0 * q {
            (x * c, (2.0 * q - x) * s)
        } else {
            (x * c, (x - length) * s)
        }
    };
    let positions = mesh
        .rest_positions
        .iter()
        .map(|p| {
            let (x, z) = profile(p.x);
            DVec3::new(x, p.y, z)
        })
        .collect();
    let config = CellConfig {
        positions,
        ta: DVec3::new(length * c, 0.0, 0.0),
        tb: DVec3::new(0.0, length, 0.0),
        edges: Vec::new(),
    };
    Ok(CellState {
        pattern: None,
        pattern_path: None,
        material: Material::default(),
        mesh,
        config,
    })
}

/// The shipped Miura-ori (`patterns/miura.toml`) with default settings and a uniform mesh of
/// edge length `edge` (no refinement towards creases or vertices; the shipped mesh is graded).
pub fn uniform_miura(edge: f64) -> (foldmat::pattern::Pattern, foldmat::pipeline::RunSettings) {
    let p = foldmat::pattern::Pattern::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/patterns/miura.toml"
    ))
    .unwrap();
    let mut s = foldmat::pipeline::RunSettings::default();
    s.mesh.edge_length = Some(edge);
    s.mesh.crease_refinement = Some(1.0);
    s.mesh.vertex_refinement = Some(1.0);
    (p, s)
}
