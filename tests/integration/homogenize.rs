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

/// A straight pleat with physical hinge creases against the closed form of a zigzag of
/// Euler-Bernoulli strips joined by rotational springs.
///
/// The zigzag: strips of length s = L/2 inclined at +-beta (beta = fold / 2) to x, joined by
/// crease hinges of stiffness kappa per unit length [N m/(m rad)]. Pulled across the pleats by
/// N per unit length (with eps_yy = gamma = 0, the definition of A11, so every strip is in
/// cylindrical bending: plate modulus D = E h^3/(12(1-nu^2)) and plane-strain stretching
/// modulus A_s = E h/(1-nu^2)), each strip carries the axial force N cos(beta) and, by the
/// centrosymmetry of every strip about its midpoint, the moment M(t) = N t sin(beta) at arc
/// length t from its midpoint: zero there, N (s/2) sin(beta) at its creases. The complementary
/// energy of one strip (one crease per strip) is
///
/// U = N^2 sin^2(beta) s^3 / (24 D) + N^2 cos^2(beta) s / (2 A_s) + N^2 s^2 sin^2(beta) / (8 kappa),
///
/// and the period (two strips, length 2 s cos(beta)) stretches by 4 U / N, so
///
/// A11 = cos(beta) / ( s^2 sin^2(beta) / (12 D) + cos^2(beta) / A_s + s sin^2(beta) / (4 kappa) ).
///
/// Shear deformation of the strips is neglected (Kirchhoff, h/s = 0.015). The mid-edge
/// operator's constant curvature per triangle represents the linear moment with a relative
/// bending-energy error of order 1 / m^2 for m elements per strip: m = 16 here. Measured:
/// -1.90 %, -0.48 %, -0.12 % at n = 16, 32, 64 (second order; the non-conforming mid-edge
/// element errs on the soft side).
#[test]
fn straight_pleat_with_hinge_creases_matches_the_zigzag_of_strips_and_springs() {
    let (l, fold_deg, n) = (0.02, 60.0, 32);
    let state = pleat_zigzag(l, fold_deg, n).unwrap();
    let m = state.material;
    let h = homogenize(
        &state.mesh,
        &m,
        &state.config,
        &HomogenizeSettings::default(),
    )
    .unwrap();
    let a11 = h.stiffness.a()[0][0];
    let beta = 0.5 * f64::to_radians(fold_deg);
    let (s, d, kappa) = (0.5 * l, m.bending_modulus(), m.crease_hinge_stiffness());
    let a_s = m.youngs_modulus * m.thickness / (1.0 - m.poisson_ratio.powi(2));
    let (sb, cb) = beta.sin_cos();
    let compliance = s * s * sb * sb / (12.0 * d) + cb * cb / a_s + s * sb * sb / (4.0 * kappa);
    let want = cb / compliance;
    println!(
        "pleat A11 = {a11:.6} N/m, closed form {want:.6} N/m ({:+.3} %)",
        100.0 * (a11 / want - 1.0)
    );
    assert!((a11 / want - 1.0).abs() < 0.01, "{a11} vs {want}");
}

/// A flat, stress-free cell's Hessian has no coupling between in-plane and normal unknowns,
/// and homogenization factors only its non-zero part (`SparseLdlt::sparser_for`); the same
/// cell turned by a rigid rotation is flat only to rounding once canonicalized, nothing is
/// exactly zero and the full pattern is factored. K belongs to the sheet, not to how it lies
/// in space: the two must agree to rounding (each 3 x 3 block relative to its own size, B to
/// the geometric mean of A and D). Measured: A 2e-15, B 1e-14 to 7e-14, D 9e-12 to 1.4e-11
/// (the turned cell's factorization mixes the in-plane stiffness, A / D = 12 / h^2 = 7e8
/// times the bending one here, into D at rounding); the bound 1e-9 leaves a factor of 70.
#[test]
fn a_flat_cell_factors_its_decoupled_hessian_and_matches_the_turned_cell() {
    use foldmat::pattern::Pattern;
    use foldmat::pipeline::{self, RunSettings};
    use foldmat::shell::config::CellConfig;
    use glam::{DQuat, DVec3};
    // The whole Hessian's factorization is what this is about: the symmetry blocks (which
    // skip exact zeros too) are checked on their own below.
    let mut settings = RunSettings::default();
    settings.homogenize.symmetric_solve = false;
    for name in ["miura", "curved-pleat"] {
        let p = Pattern::load(format!(
            "{}/patterns/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let mesh = pipeline::mesh(&p, &settings).unwrap().mesh;
        let flat = CellConfig::flat(&mesh);
        let q = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 0.4);
        let turned = CellConfig {
            positions: flat.positions.iter().map(|&x| q * x).collect(),
            ta: q * flat.ta,
            tb: q * flat.tb,
            edges: flat.edges.clone(),
        };
        let kf = pipeline::homogenize(&mesh, &p.material, &flat, &settings).unwrap();
        let kt = pipeline::homogenize(&mesh, &p.material, &turned, &settings).unwrap();
        println!(
            "{name}: factor non-zeros {} flat, {} turned",
            kf.factor_nnz, kt.factor_nnz
        );
        assert!(2 * kf.factor_nnz < kt.factor_nnz, "{name}");
        let (a, d) = (kt.stiffness.a(), kt.stiffness.d());
        let size = |m: [[f64; 3]; 3]| m.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
        let b_scale = (size(a) * size(d)).sqrt();
        let gap = |x: [[f64; 3]; 3], y: [[f64; 3]; 3]| {
            x.iter()
                .flatten()
                .zip(y.iter().flatten())
                .fold(0.0f64, |s, (u, v)| s.max((u - v).abs()))
        };
        let errs = [
            gap(kf.stiffness.a(), a) / size(a),
            gap(kf.stiffness.b(), kt.stiffness.b()) / b_scale,
            gap(kf.stiffness.d(), d) / size(d),
        ];
        println!("{name}: relative A, B, D differences {errs:?}");
        for e in errs {
            assert!(e < 1e-9, "{name}: {errs:?}");
        }
    }
}

/// The symmetry-blocked fluctuation solve (`homogenize::symmetric`) gives the K of one
/// factorization of the whole Hessian, on a folded Miura-ori (group of order 4 modulo the
/// lattice: a half turn and two mirrors) with both bending operators, and is the path taken.
/// A sign wrong in the action on the mid-edge unknowns, a missing stabilizer constraint or a
/// gauge column left in would leave a residual of order one and the fallback would be taken
/// (or K would differ). Measured: K agrees to 4.5e-11 (mid-edge) and 3.5e-11 (paper) of
/// sqrt(K_ii K_jj) within the characters (bound 1e-9; the full solve takes the state as
/// folded, the blocks its projection); across them the blocked K is zero and the full solve
/// leaves its rounding, up to 4.2e-8 (mid-edge D_{xx,xy}: the factorization mixes A, 12 / h^2
/// times larger, into D; bound 1e-7).
#[test]
fn the_symmetry_blocked_solve_gives_the_stiffness_of_the_full_solve() {
    use foldmat::pipeline;
    use foldmat::shell::energy::BendingModel;
    let (p, mut s) = crate::fixtures::uniform_miura(1.5e-3);
    s.fold.target_magnitude_deg = 30.0;
    let m = pipeline::mesh(&p, &s).unwrap();
    let folded = pipeline::fold(&m.mesh, &p.material, &s, &mut |_, _| true).unwrap();
    for bending in [BendingModel::Midedge, BendingModel::Paper] {
        let mut settings = HomogenizeSettings {
            bending,
            ..HomogenizeSettings::default()
        };
        let blocked = homogenize(&m.mesh, &p.material, folded.last_state(), &settings).unwrap();
        // Again, with the blocks' reduction plans and analyses kept from the first: the same
        // bits.
        let again = homogenize(&m.mesh, &p.material, folded.last_state(), &settings).unwrap();
        assert_eq!(again.stiffness.k, blocked.stiffness.k, "{bending:?}");
        settings.symmetric_solve = false;
        let full = homogenize(&m.mesh, &p.material, folded.last_state(), &settings).unwrap();
        let report = blocked.symmetry.as_ref().unwrap_or_else(|| {
            panic!(
                "{bending:?}: not solved by symmetry: {:?}",
                blocked.symmetry_fallback
            )
        });
        assert_eq!(report.order, 4, "{bending:?}");
        assert_eq!(report.blocks.len(), 2, "{bending:?}");
        assert!(full.symmetry.is_none() && full.symmetry_fallback.is_none());
        // Each block holds about a quarter of the unknowns.
        for b in &report.blocks {
            let share = b.unknowns as f64 / full.fluctuation_unknowns as f64;
            assert!(
                (0.2..0.3).contains(&share),
                "{bending:?}: block share {share}"
            );
        }
        // A state moved off the symmetric ones by far more than a fold's round-off (1e-5 of
        // the cell at one vertex) is homogenized as it is, in full.
        let mut moved = folded.last_state().clone();
        moved.positions[7].x += 1e-5 * moved.projected_area().sqrt();
        settings.symmetric_solve = true;
        let asym = homogenize(&m.mesh, &p.material, &moved, &settings).unwrap();
        assert!(
            asym.symmetry.is_none(),
            "{bending:?}: an asymmetric state was blocked"
        );
        let (kb, kf) = (blocked.stiffness.k, full.stiffness.k);
        // The shear and twist are uncoupled from the normal loads and bendings exactly (the
        // full solve leaves round-off there).
        for i in [0, 1, 3, 4] {
            for j in [2, 5] {
                assert_eq!((kb[i][j], kb[j][i]), (0.0, 0.0), "{bending:?}: K[{i}][{j}]");
            }
        }
        let odd = |k: usize| k == 2 || k == 5;
        let mut worst = [0.0f64; 2];
        for i in 0..6 {
            for j in 0..6 {
                let d = (kb[i][j] - kf[i][j]).abs() / (kf[i][i] * kf[j][j]).sqrt();
                let across = usize::from(odd(i) != odd(j));
                worst[across] = worst[across].max(d);
                let bound = if across == 0 { 1e-9 } else { 1e-7 };
                assert!(
                    d < bound,
                    "{bending:?}: K[{i}][{j}] {} vs {} ({d:e})",
                    kb[i][j],
                    kf[i][j]
                );
            }
        }
        eprintln!(
            "{bending:?}: K blocked - full, within the characters {:.1e}, across {:.1e}",
            worst[0], worst[1]
        );
    }
}

/// The flat state of a symmetric cell is solved in its symmetry blocks too (their non-zero
/// parts: in-plane and out-of-plane unknowns decouple, see `SparseLdlt::sparser_of`), and its
/// K is the full solve's: on the flat Miura-ori (order 4), both bending operators. Bound 1e-9
/// of sqrt(K_ii K_jj), as for the folded state (the two factorizations order the same matrix
/// differently; measured 2.4e-12 mid-edge, 2.1e-12 paper).
#[test]
fn a_flat_symmetric_cell_is_solved_in_its_blocks_with_the_full_solves_stiffness() {
    use foldmat::pipeline;
    use foldmat::shell::energy::BendingModel;
    let (p, s) = crate::fixtures::uniform_miura(1.5e-3);
    let m = pipeline::mesh(&p, &s).unwrap();
    let flat = foldmat::shell::config::CellConfig::flat(&m.mesh);
    for bending in [BendingModel::Midedge, BendingModel::Paper] {
        let mut settings = HomogenizeSettings {
            bending,
            ..HomogenizeSettings::default()
        };
        let blocked = homogenize(&m.mesh, &p.material, &flat, &settings).unwrap();
        settings.symmetric_solve = false;
        let full = homogenize(&m.mesh, &p.material, &flat, &settings).unwrap();
        let report = blocked.symmetry.as_ref().unwrap_or_else(|| {
            panic!(
                "{bending:?}: not solved by symmetry: {:?}",
                blocked.symmetry_fallback
            )
        });
        assert_eq!(report.order, 4, "{bending:?}");
        // The blocks factor only their non-zero parts: fewer factor entries than the whole
        // non-zero part's.
        assert!(
            blocked.factor_nnz < full.factor_nnz,
            "{bending:?}: {} against {}",
            blocked.factor_nnz,
            full.factor_nnz
        );
        let (kb, kf) = (blocked.stiffness.k, full.stiffness.k);
        let mut worst = 0.0f64;
        for i in 0..6 {
            for j in 0..6 {
                let scale = (kf[i][i] * kf[j][j]).sqrt();
                let d = (kb[i][j] - kf[i][j]).abs() / scale;
                worst = worst.max(d);
                assert!(
                    d < 1e-9,
                    "{bending:?}: K[{i}][{j}] {} vs {} ({d:e})",
                    kb[i][j],
                    kf[i][j]
                );
            }
        }
        eprintln!("{bending:?}: flat K blocked - full {worst:.1e}");
    }
}
