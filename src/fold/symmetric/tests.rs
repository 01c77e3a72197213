//! The projection onto symmetric states and the symmetric branch, on a coarse spiral-3.

use glam::DVec3;

use super::*;
use crate::fold::{Branch, FoldSettings, fold};
use crate::mesh::symmetric::mesh_pattern_symmetric;
use crate::pattern::Pattern;
use crate::pattern::symmetry::{DETECT_REL_TOL, detect};

fn coarse_spiral() -> (Pattern, PeriodicMesh) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/spiral-3.toml");
    let mut p = Pattern::load(path).unwrap();
    p.mesh.target_edge_length *= 2.0;
    let d = detect(&p, DETECT_REL_TOL);
    let (mesh, _, _) = mesh_pattern_symmetric(&p, &d.group, 100_000).unwrap();
    (p, mesh)
}

#[test]
fn projection_is_symmetric_idempotent_and_keeps_symmetric_states() {
    let (_, mesh) = coarse_spiral();
    let sym =
        StateSymmetry::new(&mesh, mesh.symmetry.as_ref().unwrap(), &mesh.crease_edges()).unwrap();
    assert_eq!(sym.order(), 3);
    let flat = CellConfig::flat(&mesh);
    let l = mesh.lattice.a.length();
    assert!(sym.asymmetry(&flat) < 1e-12 * l);
    // A state pushed off symmetry by a smooth non-symmetric bump.
    let mut x = flat.clone();
    for (p, r) in x.positions.iter_mut().zip(&mesh.rest_positions) {
        p.z += 1e-3 * l * (40.0 * r.x / l).sin();
        *p += DVec3::new(1e-4 * l * (13.0 * r.y / l).cos(), 0.0, 0.0);
    }
    assert!(sym.asymmetry(&x) > 1e-5 * l);
    let y = sym.symmetrize(&x);
    assert!(sym.asymmetry(&y) < 1e-12 * l, "{}", sym.asymmetry(&y));
    let z = sym.symmetrize(&y);
    let moved = y
        .positions
        .iter()
        .zip(&z.positions)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(moved < 1e-12 * l, "{moved}");
    // Crease vectors: the average is symmetric, a symmetric vector is kept.
    let c: Vec<f64> = (0..sym.actions[0].crease_perm.len())
        .map(|i| (i as f64 * 0.37).sin())
        .collect();
    let cs = sym.symmetrize_crease(&c);
    assert!((sym.symmetric_fraction(&cs) - 1.0).abs() < 1e-12);
    assert!(sym.symmetric_fraction(&c) < 0.9);
}

#[test]
fn the_symmetric_branch_stays_symmetric_and_watches_stability() {
    let (p, mesh) = coarse_spiral();
    let settings = FoldSettings {
        target_magnitude_deg: 8.0,
        branch: Branch::Symmetric,
        ..FoldSettings::default()
    };
    let out = fold(&mesh, &p.material, &settings, &mut |_, _| true).unwrap();
    let l = mesh.lattice.a.length();
    let sym =
        StateSymmetry::new(&mesh, mesh.symmetry.as_ref().unwrap(), &mesh.crease_edges()).unwrap();
    for (s, x) in out.steps.iter().zip(&out.states).skip(1) {
        assert!(s.asymmetry.unwrap() < 1e-8 * l, "{:?}", s.asymmetry);
        assert!(sym.asymmetry(x) < 1e-12 * l);
        assert!(s.negative_eigenvalues.is_some());
    }
    crate::fold::tests::assert_reported_energies_are_fresh(&mesh, p.material, &settings, &out);
    // Without symmetry the symmetric branch is refused.
    let mut plain = mesh.clone();
    plain.symmetry = None;
    assert!(matches!(
        fold(&plain, &p.material, &settings, &mut |_, _| true),
        Err(crate::fold::FoldError::NotSymmetric(_))
    ));
}

/// On a symmetric mesh the assignment response is symmetric to round-off: it is the static
/// response `H^-1 J^T L s`, which no gauge sees (the eigensolver's shifted
/// `(H - sigma M)^-1 J^T L s` was 99.91 % symmetric here: the gauge-fixed mass breaks the group).
#[test]
fn the_assignment_response_is_symmetric_on_a_symmetric_mesh() {
    use crate::fold::modes::{ModeSource, crease_modes};
    use crate::shell::dofs::Gauge;
    use crate::shell::energy::{ShellEnergy, ShellSystem};
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/patterns/spiral-4.toml");
    let mut p = Pattern::load(path).unwrap();
    p.mesh.target_edge_length *= 2.0;
    let d = detect(&p, DETECT_REL_TOL);
    let (mesh, _, _) = mesh_pattern_symmetric(&p, &d.group, 100_000).unwrap();
    let free = ShellEnergy::free_creases(&mesh, p.material).unwrap();
    let mut system = ShellSystem::new(free, &mesh, Gauge::Folding);
    let sym = StateSymmetry::new(
        &mesh,
        mesh.symmetry.as_ref().unwrap(),
        system.crease_edges(),
    )
    .unwrap();
    assert_eq!(sym.order(), 4);
    let modes = crease_modes(&mesh, &mut system, &CellConfig::flat(&mesh), 6).unwrap();
    let response = modes
        .iter()
        .find(|m| m.source == ModeSource::AssignmentResponse)
        .unwrap();
    let f = sym.symmetric_fraction(&response.c);
    assert!(f > 1.0 - 1e-9, "{f}");
    assert!(response.agreement > 0.8, "{}", response.agreement);
}

/// The kept action is the one built for the same mesh, group and crease list, and another is
/// built where any of them differs: a mesh whose crease assignment changed (a valley made a
/// mountain: same geometry, another fold) and another crease list.
#[test]
fn the_kept_action_is_the_meshs_own() {
    let (_, mesh) = coarse_spiral();
    let group = mesh.symmetry.clone().unwrap();
    let creases = mesh.crease_edges();
    let first = StateSymmetry::kept(&mesh, &group, &creases).unwrap();
    let again = StateSymmetry::kept(&mesh, &group, &creases).unwrap();
    assert!(Arc::ptr_eq(&first, &again), "built twice for one mesh");
    let fewer = StateSymmetry::kept(&mesh, &group, &creases[..0]).unwrap();
    assert!(!Arc::ptr_eq(&first, &fewer), "kept for another crease list");
    let mut flipped = mesh.clone();
    let e = creases[0] as usize;
    let tag = flipped.edges[e].crease.as_mut().unwrap();
    tag.assignment = match tag.assignment {
        crate::pattern::Assignment::Mountain => crate::pattern::Assignment::Valley,
        _ => crate::pattern::Assignment::Mountain,
    };
    assert!(
        !StateSymmetry::kept(&flipped, &group, &creases)
            .is_ok_and(|other| Arc::ptr_eq(&first, &other)),
        "kept for a mesh with another assignment"
    );
}
