//! Bad states and mechanisms get typed errors, never numbers.

use foldmat::homogenize::{HomogenizeError, HomogenizeSettings, homogenize};
use foldmat::mesh::mesh_pattern;
use foldmat::pattern::Pattern;
use foldmat::shell::config::CellConfig;

fn pleat() -> Pattern {
    Pattern::load(concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/pleat.toml")).unwrap()
}

#[test]
fn free_creases_make_a_mechanism_and_homogenization_refuses() {
    // With zero-stiffness hinges the flat pleat folds along its creases at no first-order
    // cost: the fluctuation Hessian is singular and K is undefined.
    let p = pleat();
    let (mut mesh, _) = mesh_pattern(&p).unwrap();
    // Zero-stiffness hinges on every crease (the mesh's per-crease overrides; a pattern file
    // cannot ask for them).
    mesh.crease_stiffness = vec![Some(0.0); p.creases.len()];
    let settings = HomogenizeSettings {
        skip_relaxation: true,
        ..Default::default()
    };
    match homogenize(&mesh, &p.material, &CellConfig::flat(&mesh), &settings) {
        Err(HomogenizeError::Indefinite { inertia }) => {
            let msg = HomogenizeError::Indefinite { inertia }.to_string();
            assert!(msg.contains("not positive definite"), "{msg}");
        }
        other => panic!("expected an indefinite fluctuation Hessian, got {other:?}"),
    }
}

#[test]
fn non_finite_and_mismatched_states_are_rejected() {
    let p = pleat();
    let (mesh, _) = mesh_pattern(&p).unwrap();
    let mut c = CellConfig::flat(&mesh);
    c.positions[3].z = f64::NAN;
    assert!(matches!(
        homogenize(&mesh, &p.material, &c, &Default::default()),
        Err(HomogenizeError::NonFiniteState)
    ));
    let mut c = CellConfig::flat(&mesh);
    c.positions.pop();
    assert!(matches!(
        homogenize(&mesh, &p.material, &c, &Default::default()),
        Err(HomogenizeError::StateMismatch { .. })
    ));
    let mut c = CellConfig::flat(&mesh);
    c.edges = vec![0.0; 3];
    assert!(matches!(
        homogenize(&mesh, &p.material, &c, &Default::default()),
        Err(HomogenizeError::EdgeUnknownMismatch { .. })
    ));
    c.edges = vec![0.0; 2 * mesh.edges.len()];
    c.edges[1] = f64::NAN;
    assert!(matches!(
        homogenize(&mesh, &p.material, &c, &Default::default()),
        Err(HomogenizeError::NonFiniteState)
    ));
    let mut c = CellConfig::flat(&mesh);
    c.tb = c.ta * 2.0;
    assert!(matches!(
        homogenize(&mesh, &p.material, &c, &Default::default()),
        Err(HomogenizeError::DegenerateTiling { .. })
    ));
}
