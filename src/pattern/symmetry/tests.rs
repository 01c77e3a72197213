//! Group closure and descriptions on hand-made groups.

use std::f64::consts::{FRAC_PI_2, TAU};

use glam::DVec2;

use super::*;

fn square() -> Lattice {
    Lattice {
        a: DVec2::new(1.0, 0.0),
        b: DVec2::new(0.0, 1.0),
    }
}

fn hexagonal() -> Lattice {
    Lattice {
        a: DVec2::new(1.0, 0.0),
        b: DVec2::new(0.5, 0.5 * 3f64.sqrt()),
    }
}

#[test]
fn closures_have_the_wallpaper_orders() {
    let c = DVec2::new(0.5, 0.5);
    // p4: 4 elements; p4m: 8.
    let p4 = SymmetryGroup::generate(&square(), &[Affine::rotation(c, FRAC_PI_2)]).unwrap();
    assert_eq!(p4.order(), 4);
    assert_eq!(p4.rotation_order(), 4);
    let p4m = SymmetryGroup::generate(
        &square(),
        &[Affine::rotation(c, FRAC_PI_2), Affine::mirror(c, 0.0, 0.0)],
    )
    .unwrap();
    assert_eq!(p4m.order(), 8);
    assert!(p4m.has_mirror());
    // p6m on the hexagonal lattice: 12.
    let p6m = SymmetryGroup::generate(
        &hexagonal(),
        &[
            Affine::rotation(DVec2::ZERO, TAU / 6.0),
            Affine::mirror(DVec2::ZERO, 0.0, 0.0),
        ],
    )
    .unwrap();
    assert_eq!(p6m.order(), 12);
    assert_eq!(p6m.rotation_order(), 6);
    // A glide whose square is a lattice translation: pg, 2 elements.
    let pg = SymmetryGroup::generate(&square(), &[Affine::mirror(c, 0.0, 0.5)]).unwrap();
    assert_eq!(pg.order(), 2);
    let Some(SymmetryOp::Mirror { glide, .. }) = pg.describe(&pg.elements[1]) else {
        panic!()
    };
    assert!((glide.abs() - 0.5).abs() < 1e-12);
}

#[test]
fn incompatible_operations_are_refused_and_sub_periods_kept() {
    // A 90 degree rotation does not preserve a 1 x 2 rectangle.
    let rect = Lattice {
        a: DVec2::new(1.0, 0.0),
        b: DVec2::new(0.0, 2.0),
    };
    assert!(matches!(
        SymmetryGroup::generate(&rect, &[Affine::rotation(DVec2::ZERO, FRAC_PI_2)]),
        Err(SymmetryError::NotLatticeCompatible { .. })
    ));
    // A glide by a third of the cell along x squares to a translation by 2/3: the cell is
    // three times the period, and the group holds the translations by 1/3 and 2/3.
    let g =
        SymmetryGroup::generate(&square(), &[Affine::mirror(DVec2::ZERO, 0.0, 1.0 / 3.0)]).unwrap();
    assert_eq!(g.order(), 6);
    assert_eq!(g.translations().len(), 2);
}

#[test]
fn described_operations_regenerate_the_group() {
    let c = DVec2::new(0.3, 0.2);
    let g = SymmetryGroup::generate(
        &square(),
        &[Affine::rotation(c, FRAC_PI_2), Affine::mirror(c, 45.0, 0.0)],
    )
    .unwrap();
    let s = g.symmetry();
    assert_eq!(s.rotation_order(), 4);
    let again = s.group(&square()).unwrap();
    assert_eq!(again.order(), g.order());
    for e in &g.elements {
        assert!(again.index_of(e).is_some());
    }
}
