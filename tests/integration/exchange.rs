//! File exchange (issue 17): FOLD and SVG round trips of every shipped pattern, unit-cell
//! detection on tiled exports and on other tools' files, the FOLD sign convention, CLI errors.

use std::path::{Path, PathBuf};

use foldmat::exchange::cell::find_cell;
use foldmat::exchange::compare::{is_sublattice, periodic_distance, same_lattice, translated};
use foldmat::exchange::fold::{read_fold, write_fold_folded, write_fold_pattern};
use foldmat::exchange::svg::{SvgStyle, read_svg, write_svg};
use foldmat::exchange::{
    Drawing, ExchangeError, ImportOptions, Imported, LineKind, import_drawing, read_drawing,
};
use foldmat::mesh::CreaseTag;
use foldmat::mesh::mesh_pattern;
use foldmat::mesh::obj::TiledMesh;
use foldmat::pattern::{Assignment, CreaseCurve, Pattern};
use glam::{DVec2, DVec3};
use serde_json::Value;

use crate::common::{foldmat, scratch_dir};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn shipped() -> Vec<(String, Pattern)> {
    let mut out: Vec<(String, Pattern)> = std::fs::read_dir(root().join("patterns"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| (p.display().to_string(), Pattern::load(&p).unwrap()))
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() >= 20, "only {} shipped patterns", out.len());
    out
}

fn data(name: &str) -> PathBuf {
    root().join("tests/data/exchange").join(name)
}

fn curved(p: &Pattern) -> bool {
    p.creases
        .iter()
        .any(|c| matches!(c.curve, CreaseCurve::CubicBezier { .. }))
}

/// The imported cell moved back into the frame of the pattern the file was written from: the
/// file's point `zero` (file units) is that pattern's origin.
fn aligned(imp: &Imported, zero: glam::DVec2) -> Pattern {
    let r = &imp.report;
    translated(&imp.pattern, (r.origin - zero) * r.metres_per_unit)
}

/// Where a foldmat SVG put the pattern's origin: the first corner of its outline.
fn svg_zero(d: &Drawing) -> glam::DVec2 {
    let l = d
        .lines
        .iter()
        .find(|l| l.element.contains("\"outline\""))
        .expect("foldmat's outline");
    l.curve.start()
}

/// Compares a detected cell with the pattern: the same periodic creases, and the pattern's
/// lattice a sublattice of the detected one (the detected cell may be smaller: the shipped
/// cell is then not primitive). Returns whether it was smaller.
fn check_detected(
    name: &str,
    p: &Pattern,
    imp: &Imported,
    zero: glam::DVec2,
) -> Result<bool, String> {
    let q = aligned(imp, zero);
    if !is_sublattice(&p.lattice, &q.lattice, 1e-9) {
        return Err(format!(
            "{name}: detected lattice a = {:?}, b = {:?} does not generate the pattern's a = {:?}, b = {:?}",
            q.lattice.a, q.lattice.b, p.lattice.a, p.lattice.b
        ));
    }
    let dist = periodic_distance(p, &q);
    if dist > 1e-9 * p.cell_scale() {
        return Err(format!(
            "{name}: detected creases differ by {dist:e} m ({:e} of the cell)",
            dist / p.cell_scale()
        ));
    }
    if imp.report.relative_residual > 1e-9 {
        return Err(format!(
            "{name}: residual {:e}",
            imp.report.relative_residual
        ));
    }
    Ok(!same_lattice(&p.lattice, &q.lattice, 1e-9))
}

#[test]
fn fold_round_trip_is_exact_for_every_shipped_pattern() {
    for (name, p) in shipped() {
        let text = write_fold_pattern(&p, [1, 1]);
        let d = read_fold(&text, &name).unwrap();
        let back = import_drawing(&d, &ImportOptions::default())
            .unwrap()
            .pattern;
        assert_eq!(back, p, "{name}: the FOLD cell reads back different");
    }
}

#[test]
fn fold_edges_alone_give_the_same_straight_cells() {
    // Without foldmat:pattern, the edges (wrapped into the cell, outline B) and the lattice
    // key still give the same periodic creases (straight patterns: curves travel as polylines).
    let mut checked = 0;
    for (name, p) in shipped() {
        if curved(&p) || p.creases.is_empty() {
            continue;
        }
        let mut v: Value = serde_json::from_str(&write_fold_pattern(&p, [1, 1])).unwrap();
        v.as_object_mut().unwrap().remove("foldmat:pattern");
        let d = read_fold(&v.to_string(), &name).unwrap();
        assert!(d.exact.is_none() && d.lattice.is_some());
        let imp =
            import_drawing(&d, &ImportOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let finer = check_detected(&name, &p, &imp, glam::DVec2::ZERO).unwrap();
        assert!(!finer, "{name}: the lattice key was given");
        checked += 1;
    }
    assert!(checked >= 8, "{checked}");
}

#[test]
fn svg_round_trip_is_exact_for_every_shipped_pattern() {
    for (name, p) in shipped() {
        for style in [SvgStyle::OrigamiSimulator, SvgStyle::Cut] {
            let text = write_svg(&p, [2, 2], style);
            let d = read_svg(&text, &name).unwrap();
            let back = import_drawing(&d, &ImportOptions::default())
                .unwrap()
                .pattern;
            assert_eq!(back, p, "{name}: the SVG cell reads back different");
        }
    }
}

/// Detects the cell of a tiled SVG export (ignoring foldmat's metadata) and compares.
fn detect_from_tiled_svg(
    p: &Pattern,
    tiles: [usize; 2],
    name: &str,
) -> Result<(bool, Pattern), String> {
    let text = write_svg(p, tiles, SvgStyle::OrigamiSimulator);
    let mut d = read_svg(&text, name).unwrap();
    d.exact = None;
    d.lattice = None;
    let imp = import_drawing(&d, &ImportOptions::default()).map_err(|e| format!("{name}: {e}"))?;
    let finer = check_detected(name, p, &imp, svg_zero(&d))?;
    Ok((finer, imp.pattern))
}

#[test]
fn tiled_svg_of_every_shipped_pattern_detects_its_cell() {
    let mut failures = Vec::new();
    let mut finer = Vec::new();
    for (name, p) in shipped() {
        if p.creases.is_empty() {
            continue;
        }
        match detect_from_tiled_svg(&p, [3, 3], &name) {
            Ok((true, _)) => finer.push(name),
            Ok((false, _)) => {}
            Err(e) => failures.push(e),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    eprintln!("cells smaller than the shipped ones: {finer:?}");
}

#[test]
fn tiled_miura_svg_reimported_detects_the_miura_lattice_and_meshes() {
    let p = Pattern::load(root().join("patterns/miura.toml")).unwrap();
    let dir = scratch_dir("exchange-miura");
    let svg = dir.join("miura.svg");
    let cell = dir.join("miura-cell.toml");
    let out = foldmat(&[
        "export",
        "patterns/miura.toml",
        "--svg",
        svg.to_str().unwrap(),
        "--tiles",
        "4x3",
        "--style",
        "cut",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = foldmat(&[
        "import",
        svg.to_str().unwrap(),
        "--detect",
        "-o",
        cell.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let q = Pattern::load(&cell).unwrap();
    assert!(
        same_lattice(&p.lattice, &q.lattice, 1e-9),
        "{:?} vs {:?}",
        q.lattice,
        p.lattice
    );
    // The same creases, up to where the cell was cut.
    let (_, q2) = detect_from_tiled_svg(&p, [4, 3], "miura").unwrap();
    assert_eq!(q2.creases.len(), q.creases.len());
    mesh_pattern(&q).unwrap();
}

/// Two triangles over the edge (0,0,0)-(0,1,0), the second one turned about it by `angle`.
fn hinge(angle: f64, asg: Assignment) -> (TiledMesh, Vec<DVec3>, Vec<DVec3>) {
    let rest = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(-1.0, 0.5, 0.0),
        DVec3::new(1.0, 0.5, 0.0),
    ];
    // Valley (positive): both flaps rise towards +z, the side the sheet is drawn on.
    let (s, c) = (0.5 * angle).sin_cos();
    let mut x = rest.clone();
    x[2] = DVec3::new(-c, 0.5, s);
    x[3] = DVec3::new(c, 0.5, s);
    let mesh = TiledMesh {
        positions: rest.clone(),
        triangles: vec![[0, 1, 2], [1, 0, 3]],
        source: vec![(0, [0, 0]); 4],
        triangle_source: vec![(0, [0, 0]); 2],
        crease_edges: vec![(
            [0, 1],
            CreaseTag {
                crease: 0,
                assignment: asg,
            },
        )],
    };
    (mesh, rest, x)
}

#[test]
fn folded_fold_frames_follow_the_spec_and_its_sign_convention() {
    for (angle, asg) in [
        (1.0f64, Assignment::Valley),
        (-0.7, Assignment::Mountain),
        (3.0, Assignment::Valley),
    ] {
        let (mesh, rest, x) = hinge(angle, asg);
        let text = write_fold_folded("hinge", &mesh, &rest, std::slice::from_ref(&x));
        let v: Value = serde_json::from_str(&text).unwrap();
        // Field definitions of FOLD 1.2.
        assert_eq!(v["file_spec"], 1.2);
        assert_eq!(v["frame_classes"][0], "creasePattern");
        let n = v["vertices_coords"].as_array().unwrap().len();
        assert_eq!(n, 4);
        for e in v["edges_vertices"].as_array().unwrap() {
            let e = e.as_array().unwrap();
            assert_eq!(e.len(), 2);
            assert!(e.iter().all(|i| (i.as_u64().unwrap() as usize) < n));
        }
        for f in v["faces_vertices"].as_array().unwrap() {
            assert!(
                f.as_array()
                    .unwrap()
                    .iter()
                    .all(|i| (i.as_u64().unwrap() as usize) < n)
            );
        }
        let letter = v["edges_assignment"][0].as_str().unwrap();
        assert_eq!(letter, if asg == Assignment::Valley { "V" } else { "M" });
        assert_eq!(v["edges_foldAngle"][0].as_f64().unwrap(), 0.0, "flat frame");
        let fr = &v["file_frames"][0];
        assert_eq!(fr["frame_classes"][0], "foldedForm");
        assert_eq!(fr["frame_inherit"], true);
        assert_eq!(fr["frame_parent"], 0);
        assert_eq!(fr["vertices_coords"].as_array().unwrap().len(), n);
        let deg = fr["edges_foldAngle"][0].as_f64().unwrap();
        // Positive = valley, degrees: the deviation from flat, `angle` for this hinge.
        let want = fold_deviation_deg(angle);
        assert!(
            (deg - want).abs() < 1e-9,
            "{asg:?}: {deg} deg, expected {want}"
        );
        assert_eq!(deg > 0.0, asg == Assignment::Valley);
    }
}

/// The fold angle (deviation from flat) of `hinge(angle)`: each flap turned by angle / 2.
fn fold_deviation_deg(angle: f64) -> f64 {
    angle.to_degrees()
}

#[test]
fn a_fold_cell_file_reads_back_its_lattice_key_and_tiles() {
    let p = Pattern::load(root().join("patterns/pleat.toml")).unwrap();
    let v: Value = serde_json::from_str(&write_fold_pattern(&p, [2, 3])).unwrap();
    assert_eq!(
        v["foldmat:lattice"]["a"][0].as_f64().unwrap(),
        p.lattice.a.x
    );
    let asg: Vec<&str> = v["edges_assignment"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert!(asg.contains(&"B") && asg.contains(&"M") && asg.contains(&"V"));
    let ang = v["edges_foldAngle"].as_array().unwrap();
    for (a, x) in asg.iter().zip(ang) {
        let x = x.as_f64().unwrap();
        match *a {
            "V" => assert!(x > 0.0),
            "M" => assert!(x < 0.0),
            _ => assert_eq!(x, 0.0),
        }
    }
    // The tiled sheet without foldmat's keys: the lattice is detected again.
    let mut v = v;
    v.as_object_mut().unwrap().remove("foldmat:pattern");
    v.as_object_mut().unwrap().remove("foldmat:lattice");
    let d = read_fold(&v.to_string(), "pleat-2x3.fold").unwrap();
    let imp = import_drawing(&d, &ImportOptions::default()).unwrap();
    check_detected("pleat-2x3.fold", &p, &imp, glam::DVec2::ZERO).unwrap();
}

/// What each sample of other tools gives: the cell's crease count, or the error.
fn import_sample(path: &Path) -> Result<(Pattern, f64), ExchangeError> {
    let d = read_drawing(path)?;
    let imp = import_drawing(&d, &ImportOptions::default())?;
    Ok((imp.pattern, imp.report.relative_residual))
}

#[test]
fn origami_simulator_svgs_import_into_cells_that_mesh() {
    for name in ["miura_sharpangle.svg", "waterbomb.svg", "wavy_pleats.svg"] {
        let (p, res) = import_sample(&data(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(res < 1e-4, "{name}: residual {res:e}");
        assert!(!p.creases.is_empty());
        mesh_pattern(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    // The Miura sample: a rectangular cell, both lattice vectors along the axes.
    let (p, _) = import_sample(&data("miura_sharpangle.svg")).unwrap();
    assert!(p.lattice.a.y.abs() < 1e-6 * p.lattice.a.length());
    assert!(p.lattice.b.x.abs() < 1e-6 * p.lattice.b.length());
    // Wavy pleats: one M/V pair of pleats per cell, the height of the sheet from its outline.
    let (p, _) = import_sample(&data("wavy_pleats.svg")).unwrap();
    let wavy_px = 425.2 * 0.0254 / 96.0;
    assert!(
        (p.lattice.b.length() - wavy_px).abs() < 1e-6 * wavy_px,
        "{:?}",
        p.lattice
    );
}

/// Origami Simulator's importer (`typeForStroke` in its `js/pattern.js`) reads green as a cut
/// and magenta as an undriven crease, in any CSS form of the colour: a drawing with green
/// lines is a kirigami pattern, which foldmat refuses naming the first cut, and magenta lines
/// are dropped as undriven. ORIPA's gray auxiliary lines are dropped as flat.
#[test]
fn svg_colours_are_read_as_origami_simulator_reads_them() {
    // Vertical pleats, M V M V, 10 units apart, in a 40 x 20 outline, and one more line.
    let pleats = |extra: &str| {
        let mut body = String::from(
            r##"<rect x="0" y="0" width="40" height="20" fill="none" stroke="#000"/>"##,
        );
        for (i, c) in ["#f00", "blue", "rgb(255,0,0)", "#0000ff"]
            .iter()
            .enumerate()
        {
            let x = 5 + 10 * i;
            body += &format!(r#"<line x1="{x}" y1="0" x2="{x}" y2="20" stroke="{c}"/>"#);
        }
        body += extra;
        format!(r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 40 20">{body}</svg>"#)
    };
    let undriven = read_svg(
        &pleats(r##"<line x1="0" y1="10" x2="40" y2="10" stroke="#f0f"/>"##),
        "undriven.svg",
    )
    .unwrap();
    assert_eq!(undriven.count(LineKind::Undriven), 1);
    assert_eq!(undriven.count(LineKind::Cut), 0);
    assert_eq!(undriven.count(LineKind::Mountain), 2);
    assert_eq!(undriven.count(LineKind::Valley), 2);
    let imp = import_drawing(&undriven, &ImportOptions::default()).unwrap();
    assert_eq!(imp.pattern.creases.len(), 2, "{:?}", imp.pattern.creases);
    assert!(imp.report.dropped.contains(&(LineKind::Undriven, 1)));
    // ORIPA's auxiliary lines are gray, which flat-folder reads as flat: dropped.
    for gray in ["gray", "#808080", "rgb(128,128,128)"] {
        let aux = read_svg(
            &pleats(&format!(
                r#"<line x1="0" y1="10" x2="40" y2="10" style="stroke:{gray};stroke-width:1;"/>"#
            )),
            "oripa.svg",
        )
        .unwrap();
        assert_eq!(aux.count(LineKind::Flat), 1, "{gray}");
        let imp = import_drawing(&aux, &ImportOptions::default()).unwrap();
        assert_eq!(
            imp.pattern.creases.len(),
            2,
            "{gray}: {:?}",
            imp.pattern.creases
        );
        assert!(imp.report.dropped.contains(&(LineKind::Flat, 1)), "{gray}");
    }
    for green in ["#00ff00", "#0f0", "lime", "green", "rgb(0,255,0)"] {
        let cut = read_svg(
            &pleats(&format!(
                r#"<line x1="12" y1="10" x2="18" y2="10" stroke="{green}" id="slit"/>"#
            )),
            "kirigami.svg",
        )
        .unwrap();
        assert_eq!(cut.count(LineKind::Cut), 1, "{green}");
        let err = import_drawing(&cut, &ImportOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("kirigami.svg") && err.contains("slit") && err.contains("no cuts"),
            "{green}: {err}"
        );
    }
}

/// Real drawings of Origami Simulator's examples that exercise what drawing tools write:
/// - `langRattanWeave.svg` (Lang's weave, 2 x 2 cells): its cells match each other only to
///   2e-4 of the drawing's size, twice the default tolerance, and creases cross the cell's
///   sides at shallow angles, where that offset across a crease is several times longer
///   along the side;
/// - `Tri-Wing_Boomerang_Tiling.svg`: Illustrator joins some curves with `v0.002` or
///   `l0.002,0.002` (a thousandth of a pixel), which weld to a point;
/// - `scale.svg`: Beziers with coincident inner control points (P1 = P2), a regular curve.
///
/// Each imports with the default options into a cell that meshes.
#[test]
fn origami_simulator_drawings_with_imprecise_cells_tiny_joins_and_retracted_handles_import() {
    let px = 0.0254 / 96.0;
    // The residual bounds: the weave's cells differ by up to 2.4e-3 of the cell at its raised
    // tolerance (0.66 px of 280), which its crossings are snapped by.
    for (name, period_px, max_residual) in [
        ("langRattanWeave.svg", [280.294, 280.294], 3e-3),
        ("Tri-Wing_Boomerang_Tiling.svg", [152.827, 152.827], 1e-4),
        ("scale.svg", [144.0, 288.0], 1e-4),
    ] {
        let (p, res) = import_sample(&data(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(res < max_residual, "{name}: residual {res:e}");
        let lengths = [p.lattice.a.length() / px, p.lattice.b.length() / px];
        for (got, want) in lengths.iter().zip(period_px) {
            assert!((got - want).abs() < 1e-3 * want, "{name}: {lengths:?} px");
        }
        mesh_pattern(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    // The weave's tolerance was raised to twice its match residual; held at the default, the
    // cell keeps lines that were meant to meet 0.2 px apart, which the mesher refuses.
    let d = read_drawing(&data("langRattanWeave.svg")).unwrap();
    let imp = import_drawing(&d, &ImportOptions::default()).unwrap();
    let raised = imp.report.tolerance;
    assert_eq!(imp.report.tolerance_raised_from, Some(1e-4));
    assert!(raised > 2e-4 && raised < 1e-3, "{raised:e}");
    let strict = ImportOptions {
        adapt_tolerance: false,
        ..Default::default()
    };
    let imp = import_drawing(&d, &strict).unwrap();
    assert_eq!(imp.report.tolerance_raised_from, None);
    let err = mesh_pattern(&imp.pattern).unwrap_err().to_string();
    assert!(err.contains("without meeting"), "{err}");
}

/// A crease that runs through a corner of the cell in the design but misses it by the
/// drawing's imprecision (Huffman's stars and triangles: under 1 um in a 67 mm cell) passes
/// through the corner exactly after the import, with a kink within the tolerance there; cut
/// within the tolerance of the corner, it left a 0.02 degree triangle that the mesher
/// refused.
#[test]
fn a_crease_that_nearly_passes_a_corner_of_the_cell_is_put_through_it() {
    let (p, res) = import_sample(&data("huffmanStarsTriangles.svg")).unwrap();
    assert!(res < 1e-4, "residual {res:e}");
    let (a, b) = (p.lattice.a, p.lattice.b);
    let corners = [DVec2::ZERO, a, b, a + b, a - b, b - a, -a, -b];
    let through: Vec<DVec2> = p
        .creases
        .iter()
        .filter_map(|c| match &c.curve {
            CreaseCurve::Polyline { points } => Some(points[1..points.len() - 1].to_vec()),
            _ => None,
        })
        .flatten()
        .collect();
    assert!(!through.is_empty(), "{:?}", p.creases);
    for x in &through {
        let off = corners
            .iter()
            .map(|c| (*x - *c).length())
            .fold(f64::INFINITY, f64::min);
        assert!(
            off < 1e-12 * a.length(),
            "{x:?} is {off:e} m from every corner"
        );
    }
    let (_, quality) = mesh_pattern(&p).unwrap();
    assert!(quality.min_angle_deg >= p.mesh.min_angle_deg, "{quality:?}");
}

/// Huffman's waterbomb: the drawing's own test of translations, which counts points that
/// leave the drawing, passes only a five-cell supercell (71.4 mm square); on the cut cell,
/// where the creases are periodic, the shorter (2, 1) and (-1, 2) translations of a 14.3 mm
/// grid are symmetries, and the cell is theirs: a fifth of the area with a fifth of the
/// creases.
#[test]
fn a_supercell_found_in_the_drawing_is_refined_to_the_cell() {
    let (p, res) = import_sample(&data("huffmanWaterbomb.svg")).unwrap();
    assert!(res < 4e-3, "residual {res:e}");
    let (a, b) = (p.lattice.a, p.lattice.b);
    let grid = 71.445e-3 / 5.0;
    for v in [a, b] {
        assert!(
            (v.length() - grid * 5f64.sqrt()).abs() < 1e-3 * grid,
            "{a:?} {b:?}"
        );
    }
    let area = a.perp_dot(b);
    assert!((area - 5.0 * grid * grid).abs() < 1e-3 * area, "{area:e}");
    assert_eq!(p.creases.len(), 14);
    mesh_pattern(&p).unwrap();
}

/// Importing is a function of the file: the same drawing gives the same pattern every time
/// (the intersections of a drawing's lines were merged in hash order, which std's hasher
/// reseeds per map: Huffman's waterbomb came out as a cell or as a five-cell supercell by
/// chance).
#[test]
fn the_same_drawing_imports_to_the_same_pattern_every_time() {
    for name in ["huffmanWaterbomb.svg", "langRattanWeave.svg"] {
        let d = read_drawing(&data(name)).unwrap();
        let first = import_drawing(&d, &ImportOptions::default())
            .unwrap()
            .pattern
            .to_toml_string();
        for _ in 0..3 {
            let again = import_drawing(&d, &ImportOptions::default())
                .unwrap()
                .pattern
                .to_toml_string();
            assert!(again == first, "{name}: two imports differ");
        }
    }
}

/// Origami Simulator's kirigami example: its green lines are cuts, which foldmat refuses
/// naming the first one.
#[test]
fn a_kirigami_drawing_is_refused_at_its_first_cut() {
    let err = import_sample(&data("honeycombKiri.svg"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("honeycombKiri.svg") && err.contains("<line> #") && err.contains("no cuts"),
        "{err}"
    );
}

#[test]
fn other_samples_are_refused_with_a_reason() {
    let msg = |name: &str| match import_sample(&data(name)) {
        Ok(_) => panic!("{name} imported"),
        Err(e) => e.to_string(),
    };
    assert!(
        msg("simple.fold").contains("not in one plane"),
        "{}",
        msg("simple.fold")
    );
    assert!(msg("squaretwist.fold").contains("folded form"));
}

/// The square with one diagonal valley, as a crease pattern and as its flat-folded form
/// (read through `vertices_flatUnfoldCoords`): the outline is the cell, and the crease runs
/// corner to corner, through the lattice point where the four corners meet, so the tiling
/// is the family of parallel valleys x + y = const.
#[test]
fn the_fold_specs_diagonal_square_is_a_cell_with_a_crease_through_its_corners() {
    for name in ["diagonal-cp.fold", "diagonal-folded.fold"] {
        let (p, res) = import_sample(&data(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(res, 0.0, "{name}");
        let l = p.lattice.a.length();
        assert!((p.lattice.b.length() - l).abs() < 1e-12 * l, "{name}");
        assert!(p.lattice.a.perp_dot(p.lattice.b) > 0.0);
        assert_eq!(p.creases.len(), 1, "{name}");
        assert_eq!(p.creases[0].assignment, Assignment::Valley);
        let CreaseCurve::Segment { from, to } = p.creases[0].curve else {
            panic!("{name}: {:?}", p.creases[0].curve)
        };
        // Anti-diagonal: from one corner to the opposite one, a - b apart.
        let d = to - from;
        let diagonal = p.lattice.a - p.lattice.b;
        assert!(
            (d - diagonal).length() < 1e-12 * l || (d + diagonal).length() < 1e-12 * l,
            "{name}: {from} to {to}"
        );
        mesh_pattern(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

/// A FOLD crease pattern: a unit square outline (B) and the given (x0, y0, x1, y1, assignment)
/// creases.
fn square_fold(creases: &[(f64, f64, f64, f64, &str)]) -> String {
    let mut coords = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let mut edges = vec![[0, 1], [1, 2], [2, 3], [3, 0]];
    let mut asg = vec!["B"; 4];
    for &(x0, y0, x1, y1, a) in creases {
        for p in [[x0, y0], [x1, y1]] {
            if !coords.contains(&p) {
                coords.push(p);
            }
        }
        let at = |p: [f64; 2]| coords.iter().position(|q| *q == p).unwrap();
        edges.push([at([x0, y0]), at([x1, y1])]);
        asg.push(a);
    }
    serde_json::json!({
        "file_spec": 1.1,
        "frame_classes": ["creasePattern"],
        "vertices_coords": coords,
        "edges_vertices": edges,
        "edges_assignment": asg,
    })
    .to_string()
}

#[test]
fn creases_at_the_cells_corners_meet_at_one_lattice_point() {
    let import = |creases: &[(f64, f64, f64, f64, &str)]| {
        let d = read_fold(&square_fold(creases), "corners.fold").unwrap();
        import_drawing(&d, &ImportOptions::default()).map(|i| i.pattern)
    };
    // Four creases from the corners to the middle, two mountains side by side and two
    // valleys (no smaller cell): vertices of degree four in the middle and at the lattice
    // point, where no two of them continue each other.
    let star = import(&[
        (0.0, 0.0, 0.5, 0.5, "M"),
        (1.0, 0.0, 0.5, 0.5, "M"),
        (1.0, 1.0, 0.5, 0.5, "V"),
        (0.0, 1.0, 0.5, 0.5, "V"),
    ])
    .unwrap();
    assert_eq!(star.creases.len(), 4);
    assert!((star.lattice.a.length() - star.lattice.b.length()).abs() < 1e-12);
    mesh_pattern(&star).unwrap();
    // One crease from a corner to the middle: nothing continues it at the lattice point.
    let e = import(&[(0.0, 0.0, 0.5, 0.5, "V")]).unwrap_err();
    assert!(
        matches!(
            e,
            ExchangeError::DanglingEnd { .. } | ExchangeError::NoSymmetry { .. }
        ),
        "{e}"
    );
}

#[test]
fn box_pleat_fold_from_the_shared_samples() {
    let p = root().join("../shared/samples/origami-simulator/BoxPleatTessellation.fold");
    if !p.exists() {
        eprintln!("skipped: {} is not here", p.display());
        return;
    }
    let (cell, res) = import_sample(&p).unwrap();
    assert!(res < 1e-6);
    assert!((cell.lattice.a.length() - cell.lattice.b.length()).abs() < 1e-6 * cell.cell_scale());
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn cli_import_errors_name_the_file_and_the_element() {
    let dir = scratch_dir("exchange-errors");
    let svg = |body: &str| {
        format!(r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">{body}</svg>"#)
    };
    // An unknown colour (orange).
    let f = write(
        &dir,
        "orange.svg",
        &svg(r##"<path d="M 0 0 L 10 10" stroke="#ff8000"/>"##),
    );
    let out = foldmat(&["import", &f]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("orange.svg") && err.contains("<path> #0") && err.contains("#ff8000"),
        "{err}"
    );
    // Pleats with one crease that stops in the middle of the sheet: it ends nowhere.
    let mut body = String::new();
    for i in 0..8 {
        let x = 10.0 * i as f64 + 5.0;
        let c = if i % 2 == 0 { "#ff0000" } else { "#0000ff" };
        let y1 = if i == 4 { 50.0 } else { 100.0 };
        body.push_str(&format!(
            r##"<line x1="{x}" y1="0" x2="{x}" y2="{y1}" stroke="{c}"/>"##
        ));
    }
    body.push_str(r##"<rect x="0" y="0" width="80" height="100" stroke="#000000" fill="none"/>"##);
    let f = write(&dir, "open.svg", &svg(&body));
    let out = foldmat(&["import", &f, "--lattice", "20,0,0,100"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("open.svg"), "{err}");
    assert!(
        err.contains("does not map") || err.contains("ends nowhere"),
        "{err}"
    );
    // A lattice that does not fit.
    let f = write(
        &dir,
        "pleats.svg",
        &svg(&body.replace("y2=\"50\"", "y2=\"100\"")),
    );
    let out = foldmat(&["import", &f, "--lattice", "30,0,0,100"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("does not map the creases"),
        "{err}"
    );
    // The right one imports: two pleats per cell.
    let cell = dir.join("pleats.toml");
    let out = foldmat(&["import", &f, "-o", cell.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let p = Pattern::load(&cell).unwrap();
    assert_eq!(p.creases.len(), 2);
    let px = 0.0254 / 96.0;
    assert!(
        (p.lattice.a.length() - 20.0 * px).abs() < 1e-9 * p.cell_scale(),
        "{:?}",
        p.lattice
    );
}

#[test]
fn find_cell_reports_the_residual_of_a_perturbed_tiling() {
    // Tile the Miura cell 3 x 3 in SVG, then jitter one vertex copy by 1e-6 of the cell:
    // still detected, and the residual says how far.
    let p = Pattern::load(root().join("patterns/miura.toml")).unwrap();
    let text = write_svg(&p, [3, 3], SvgStyle::OrigamiSimulator);
    let mut d = read_svg(&text, "miura.svg").unwrap();
    d.exact = None;
    d.lattice = None;
    let shift = 1e-6 * p.cell_scale() / (0.0254 / 96.0);
    if let CreaseCurve::Segment { from, .. } = &mut d.lines[40].curve {
        from.x += shift;
    }
    let c = find_cell(&d, None, 1e-4).unwrap();
    assert!(c.residual > 0.0);
}

#[test]
fn a_folded_trajectory_and_state_export_as_fold_frames_and_stl() {
    let dir = scratch_dir("exchange-folded");
    let out = foldmat(&[
        "fold",
        "patterns/pleat.toml",
        "--steps",
        "2",
        "--quiet",
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let traj = dir.join("pleat.trajectory.jsonl");
    let state = dir.join("pleat.state.json");
    let fold = dir.join("pleat.fold");
    let stl = dir.join("pleat.stl");
    let out = foldmat(&[
        "export",
        traj.to_str().unwrap(),
        "--fold",
        fold.to_str().unwrap(),
        "--tiles",
        "2x2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&fold).unwrap()).unwrap();
    let frames = v["file_frames"].as_array().unwrap();
    assert!(!frames.is_empty());
    let n = v["vertices_coords"].as_array().unwrap().len();
    // The pleat folds its valley up and its mountain down: the signs follow the assignment.
    let last = frames.last().unwrap();
    assert_eq!(last["vertices_coords"].as_array().unwrap().len(), n);
    let mut folded = 0;
    for (a, x) in v["edges_assignment"]
        .as_array()
        .unwrap()
        .iter()
        .zip(last["edges_foldAngle"].as_array().unwrap())
    {
        let x = x.as_f64().unwrap();
        if x.abs() > 1.0 {
            folded += 1;
            assert_eq!(x > 0.0, a == "V", "{a} crease at {x} deg");
        }
    }
    assert!(folded > 0);
    let out = foldmat(&[
        "export",
        state.to_str().unwrap(),
        "--stl",
        stl.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&stl).unwrap();
    let tris = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert!(tris > 0 && bytes.len() == 84 + 50 * tris);
}

/// Two cases the import fuzzer found (`tests/integration/fuzz.rs`, SVG kind): a viewBox that
/// scales the drawing to 1e-296 units, whose squared extent underflowed to a zero tolerance
/// (an integer overflow in the weld's grid), and a stroke opacity `nan` (a panic sorting the
/// fold angles). The first is refused with the extent; the second is ignored as CSS ignores
/// an invalid value, and percentages and out-of-range opacities follow CSS too.
#[test]
fn svg_drawings_at_absurd_scales_or_with_invalid_opacities_are_handled() {
    let pleats = |view_box: &str, opacity: &str| {
        format!(
            r##"<svg xmlns="http://www.w3.org/2000/svg" width="300" height="100" viewBox="{view_box}"><rect x="0" y="0" width="300" height="100" fill="none" stroke="#000000"/><path d="M 50 0 L 50 100 M 150 0 L 150 100 M 250 0 L 250 100" stroke="#ff0000"/><path d="M 100 0 L 100 100 M 200 0 L 200 100" stroke="#0000ff" stroke-opacity="{opacity}"/></svg>"##
        )
    };
    let import = |text: String| {
        let d = read_svg(&text, "scale.svg").unwrap();
        import_drawing(&d, &ImportOptions::default())
    };
    let e = import(pleats("0 0 3e300 1e300", "1"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("scale.svg") && e.contains("span"), "{e}");
    for (opacity, valley_deg) in [("nan", 180.0), ("50%", 90.0), ("2", 180.0), ("inf", 180.0)] {
        let imp = import(pleats("0 0 300 100", opacity)).unwrap_or_else(|e| panic!("{e}"));
        let valleys: Vec<f64> = imp
            .report
            .fold_angles
            .iter()
            .filter(|(a, _, _)| *a == Assignment::Valley)
            .map(|(_, deg, _)| *deg)
            .collect();
        assert_eq!(valleys, [valley_deg], "opacity {opacity}");
    }
}

/// A drawing that is one cell (Origami Simulator's and ORIPA's single sheets) takes its lattice
/// from the outline, and the report says so, as it does for a strip that repeats along one
/// vector only; coordinates that tools write 1e-19 off the axes give a lattice without them.
#[test]
fn a_lattice_from_the_outline_is_named_so_and_has_no_round_off() {
    // Four creases from the corners to the middle (no smaller cell), the square's corners
    // written as a tool writes them, a hair off the axes.
    let star = serde_json::json!({
        "file_spec": 1.1,
        "vertices_coords": [[0.0, 0.0], [1.0, -3.7e-19], [1.0, 1.0], [-3.7e-19, 1.0], [0.5, 0.5]],
        "edges_vertices": [[0, 1], [1, 2], [2, 3], [3, 0], [0, 4], [1, 4], [2, 4], [3, 4]],
        "edges_assignment": ["B", "B", "B", "B", "M", "M", "V", "V"],
    })
    .to_string();
    let imp = import_drawing(
        &read_fold(&star, "star.fold").unwrap(),
        &ImportOptions::default(),
    )
    .unwrap();
    assert!(
        imp.report.lattice_source.starts_with("the outline"),
        "{}",
        imp.report.lattice_source
    );
    let l = imp.pattern.lattice;
    assert_eq!((l.a.y, l.b.x), (0.0, 0.0), "{l:?}");
    assert!(l.a.x > 0.0 && l.b.y > 0.0, "{l:?}");
    // Vertical pleats M V M V, 10 apart, in a 40 x 20 outline: a from the creases, b the
    // outline's height.
    let mut body =
        String::from(r##"<rect x="0" y="0" width="40" height="20" fill="none" stroke="#000"/>"##);
    for (i, c) in ["#f00", "#00f", "#f00", "#00f"].iter().enumerate() {
        let x = 5 + 10 * i;
        body += &format!(r#"<line x1="{x}" y1="0" x2="{x}" y2="20" stroke="{c}"/>"#);
    }
    let svg =
        format!(r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 40 20">{body}</svg>"#);
    let imp = import_drawing(
        &read_svg(&svg, "strip.svg").unwrap(),
        &ImportOptions::default(),
    )
    .unwrap();
    assert!(
        imp.report
            .lattice_source
            .starts_with("detected: a among the creases, b from the outline"),
        "{}",
        imp.report.lattice_source
    );
    let l = imp.pattern.lattice;
    assert!((l.a.x - l.b.y).abs() < 1e-12 * l.a.x, "{l:?}");
}
