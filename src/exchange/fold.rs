//! The FOLD format (1.1 / 1.2; edemaine/fold): reading a crease pattern frame, and writing a
//! cell, a tiled sheet and folded states.
//!
//! Read: `vertices_coords` (2D, or 3D in one plane; of a folded frame,
//! `vertices_flatUnfoldCoords` when it has them; distinct vertices at one point are refused as a
//! flat-folded form), `edges_vertices`, `edges_assignment`
//! (M, V, B, F, U, C, J; missing means U), `edges_foldAngle` (degrees, positive valley, kept as
//! metadata), `frame_unit`, and `file_frames` (a frame of class `creasePattern`, or the first
//! flat frame, with `frame_inherit`). foldmat's own custom keys: `foldmat:lattice`
//! (`{"a": [x, y], "b": [x, y]}` in file units) and `foldmat:pattern` (the whole pattern in
//! the fields of the TOML format, metres: curved creases travel there exactly, while the
//! edges hold them as polylines for other tools).
//!
//! Written: frame 0 is the flat crease pattern (wrapped into the cell, or tiled), with the
//! outline as `B` edges and `edges_foldAngle` +-180 for V / M (the target of Origami
//! Simulator); folded states go into `file_frames` as `foldedForm` frames with
//! `vertices_coords` (3D) and `edges_foldAngle` (degrees, positive = valley, from the dihedral
//! angle of the two faces at the edge).

use std::collections::HashMap;

use glam::{DVec2, DVec3};
use serde_json::{Map, Value, json};

use super::{Drawing, DrawnLine, ExchangeError, LineKind};
use crate::mesh::obj::TiledMesh;
use crate::pattern::file::PatternFile;
use crate::pattern::geometry;
use crate::pattern::{Assignment, CreaseCurve, Lattice, Pattern};

/// Relative flatness a 3D frame must have to be read as a crease pattern.
const FLAT_TOL: f64 = 1e-7;

/// Pieces a Bezier crease is written as, in the edges of a FOLD file.
pub const BEZIER_PIECES: usize = 16;

fn kind_of(s: &str) -> Option<LineKind> {
    Some(match s {
        "M" | "m" => LineKind::Mountain,
        "V" | "v" => LineKind::Valley,
        "B" | "b" => LineKind::Boundary,
        "F" | "f" => LineKind::Flat,
        "U" | "u" => LineKind::Undriven,
        "C" | "c" => LineKind::Cut,
        "J" | "j" => LineKind::Join,
        _ => return None,
    })
}

fn letter(k: LineKind) -> &'static str {
    match k {
        LineKind::Mountain => "M",
        LineKind::Valley => "V",
        LineKind::Boundary => "B",
        LineKind::Flat => "F",
        LineKind::Undriven => "U",
        LineKind::Cut => "C",
        LineKind::Join => "J",
    }
}

fn unit_metres(u: &str) -> Option<f64> {
    Some(match u {
        "m" => 1.0,
        "cm" => 1e-2,
        "mm" => 1e-3,
        "um" => 1e-6,
        "nm" => 1e-9,
        "in" => 0.0254,
        "pt" => 0.0254 / 72.0,
        _ => return None,
    })
}

fn numbers(v: &Value, file: &str, element: &str) -> Result<Vec<f64>, ExchangeError> {
    let a = v
        .as_array()
        .ok_or_else(|| ExchangeError::element(file, element, "expected an array of numbers"))?;
    a.iter()
        .map(|x| {
            x.as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| ExchangeError::element(file, element, "expected finite numbers"))
        })
        .collect()
}

/// Projects 3D points that lie in one plane onto 2D; `None` with the largest distance when
/// they do not.
fn planar(points: &[DVec3]) -> Result<Vec<DVec2>, (f64, f64)> {
    let lo = points
        .iter()
        .fold(DVec3::splat(f64::INFINITY), |m, p| m.min(*p));
    let hi = points
        .iter()
        .fold(DVec3::splat(f64::NEG_INFINITY), |m, p| m.max(*p));
    let size = (hi - lo).max_element().max(f64::MIN_POSITIVE);
    let ext = hi - lo;
    // A coordinate plane first (the usual case: z = 0, or Origami Simulator's y = 0).
    for axis in [2usize, 1, 0] {
        if ext[axis] <= FLAT_TOL * size {
            return Ok(points
                .iter()
                .map(|p| match axis {
                    2 => DVec2::new(p.x, p.y),
                    1 => DVec2::new(p.x, p.z),
                    _ => DVec2::new(p.y, p.z),
                })
                .collect());
        }
    }
    // A general plane through three well-spread points.
    let p0 = points[0];
    let p1 = *points
        .iter()
        .max_by(|a, b| (**a - p0).length().total_cmp(&(**b - p0).length()))
        .unwrap();
    let e1 = (p1 - p0).normalize();
    let p2 = *points
        .iter()
        .max_by(|a, b| {
            (**a - p0)
                .cross(e1)
                .length()
                .total_cmp(&(**b - p0).cross(e1).length())
        })
        .unwrap();
    let n = e1.cross(p2 - p0);
    if n.length() <= 1e-12 * size * size {
        return Err((size, size));
    }
    let n = n.normalize();
    let dist = points
        .iter()
        .map(|p| (*p - p0).dot(n).abs())
        .fold(0.0, f64::max);
    if dist > FLAT_TOL * size {
        return Err((dist, size));
    }
    let e2 = n.cross(e1);
    Ok(points
        .iter()
        .map(|p| DVec2::new((*p - p0).dot(e1), (*p - p0).dot(e2)))
        .collect())
}

/// The frame to read: the top level, with a `file_frames` entry of class `creasePattern`
/// (keys inherited from its parent when `frame_inherit` is true) preferred when the top level
/// is not flat.
fn frames(root: &Map<String, Value>) -> Vec<(String, Map<String, Value>)> {
    let mut out = vec![("frame 0".to_owned(), root.clone())];
    if let Some(Value::Array(fs)) = root.get("file_frames") {
        for (i, f) in fs.iter().enumerate() {
            let Some(obj) = f.as_object() else { continue };
            let mut merged = if obj.get("frame_inherit") == Some(&Value::Bool(true)) {
                let parent = obj
                    .get("frame_parent")
                    .and_then(|p| p.as_u64())
                    .unwrap_or(0) as usize;
                if parent == 0 {
                    root.clone()
                } else {
                    out.get(parent).map(|(_, m)| m.clone()).unwrap_or_default()
                }
            } else {
                Map::new()
            };
            for (k, v) in obj {
                merged.insert(k.clone(), v.clone());
            }
            out.push((format!("file_frames[{i}] (frame {})", i + 1), merged));
        }
    }
    out
}

fn is_crease_pattern(f: &Map<String, Value>) -> bool {
    f.get("frame_classes")
        .and_then(|c| c.as_array())
        .is_some_and(|c| c.iter().any(|x| x.as_str() == Some("creasePattern")))
}

/// Reads a FOLD file's crease pattern into a drawing (file units).
pub fn read_fold(text: &str, file: &str) -> Result<Drawing, ExchangeError> {
    let root: Value = serde_json::from_str(text).map_err(|e| ExchangeError::Syntax {
        file: file.to_owned(),
        message: format!("not valid JSON: {e}"),
    })?;
    let root = root.as_object().ok_or_else(|| ExchangeError::Syntax {
        file: file.to_owned(),
        message: "a FOLD file is a JSON object".into(),
    })?;
    let mut d = Drawing {
        source: file.to_owned(),
        ..Default::default()
    };
    if let Some(v) = root.get("foldmat:pattern") {
        let pf: PatternFile = serde_json::from_value(v.clone())
            .map_err(|e| ExchangeError::element(file, "foldmat:pattern", e.to_string()))?;
        let p = Pattern::try_from(pf)
            .map_err(|m| ExchangeError::element(file, "foldmat:pattern", m))?;
        p.validate(&format!("{file}: foldmat:pattern"))
            .map_err(|e| ExchangeError::InvalidCell {
                file: file.to_owned(),
                source: Box::new(e),
            })?;
        d.exact = Some(p);
    }
    if let Some(v) = root.get("foldmat:lattice") {
        let get = |k: &str| -> Result<DVec2, ExchangeError> {
            let n = numbers(
                v.get(k).unwrap_or(&Value::Null),
                file,
                &format!("foldmat:lattice.{k}"),
            )?;
            if n.len() != 2 {
                return Err(ExchangeError::element(
                    file,
                    format!("foldmat:lattice.{k}"),
                    "expected [x, y]",
                ));
            }
            Ok(DVec2::new(n[0], n[1]))
        };
        d.lattice = Some(Lattice {
            a: get("a")?,
            b: get("b")?,
        });
    }
    // Pick the frame: the first flat one, a creasePattern frame first.
    let mut candidates = frames(root);
    candidates.sort_by_key(|(_, f)| !is_crease_pattern(f));
    let mut first_err = None;
    for (name, f) in &candidates {
        if !f.contains_key("vertices_coords") || !f.contains_key("edges_vertices") {
            continue;
        }
        match read_frame(f, file, name) {
            Ok((lines, unit)) => {
                d.lines = lines;
                d.metres_per_unit = unit;
                return Ok(d);
            }
            Err(e @ ExchangeError::NotFlat { .. }) => {
                first_err.get_or_insert(e);
            }
            Err(e) => return Err(e),
        }
    }
    if d.exact.is_some() {
        return Ok(d);
    }
    Err(first_err.unwrap_or_else(|| {
        ExchangeError::element(
            file,
            "frame 0",
            "no frame has both vertices_coords and edges_vertices",
        )
    }))
}

type FrameLines = (Vec<DrawnLine>, Option<f64>);

fn read_frame(
    f: &Map<String, Value>,
    file: &str,
    frame: &str,
) -> Result<FrameLines, ExchangeError> {
    // A folded form that carries its crease pattern (fold-convert's flat-fold output).
    let key = if !is_crease_pattern(f) && f.contains_key("vertices_flatUnfoldCoords") {
        "vertices_flatUnfoldCoords"
    } else {
        "vertices_coords"
    };
    let vc = f[key]
        .as_array()
        .ok_or_else(|| ExchangeError::element(file, "vertices_coords", "expected an array"))?;
    let mut pts3 = Vec::with_capacity(vc.len());
    for (i, v) in vc.iter().enumerate() {
        let n = numbers(v, file, &format!("vertices_coords[{i}]"))?;
        match n.len() {
            2 => pts3.push(DVec3::new(n[0], n[1], 0.0)),
            3 => pts3.push(DVec3::new(n[0], n[1], n[2])),
            k => {
                return Err(ExchangeError::element(
                    file,
                    format!("vertices_coords[{i}]"),
                    format!("expected 2 or 3 coordinates, got {k}"),
                ));
            }
        }
    }
    if pts3.is_empty() {
        return Err(ExchangeError::element(
            file,
            "vertices_coords",
            "no vertices",
        ));
    }
    let pts = planar(&pts3).map_err(|(distance, size)| ExchangeError::NotFlat {
        file: file.to_owned(),
        frame: frame.to_owned(),
        distance,
        size,
    })?;
    // Distinct vertices at one point: a flat-folded form, not a crease pattern.
    {
        let mut seen: HashMap<(u64, u64), usize> = HashMap::new();
        for (i, p) in pts.iter().enumerate() {
            if let Some(j) = seen.insert(((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits()), i) {
                return Err(ExchangeError::element(
                    file,
                    format!("{frame}: {key}[{i}]"),
                    format!(
                        "vertices {j} and {i} lie at the same point ({}, {}): a folded form (flat-folded), not a crease pattern; export the crease pattern frame",
                        p.x, p.y
                    ),
                ));
            }
        }
    }
    let ev = f["edges_vertices"]
        .as_array()
        .ok_or_else(|| ExchangeError::element(file, "edges_vertices", "expected an array"))?;
    let asg = f.get("edges_assignment").and_then(|a| a.as_array());
    let ang = f.get("edges_foldAngle").and_then(|a| a.as_array());
    let mut lines = Vec::with_capacity(ev.len());
    for (i, e) in ev.iter().enumerate() {
        let el = format!("edges_vertices[{i}]");
        let n = e
            .as_array()
            .filter(|a| a.len() == 2)
            .ok_or_else(|| ExchangeError::element(file, &el, "expected [v0, v1]"))?;
        let idx = |x: &Value| -> Result<usize, ExchangeError> {
            x.as_u64()
                .map(|v| v as usize)
                .filter(|&v| v < pts.len())
                .ok_or_else(|| {
                    ExchangeError::element(
                        file,
                        &el,
                        format!("vertex index {x} is not one of the {} vertices", pts.len()),
                    )
                })
        };
        let (v0, v1) = (idx(&n[0])?, idx(&n[1])?);
        let kind = match asg.and_then(|a| a.get(i)) {
            None => LineKind::Undriven,
            Some(s) => s.as_str().and_then(kind_of).ok_or_else(|| {
                ExchangeError::element(
                    file,
                    format!("edges_assignment[{i}]"),
                    format!("{s} is not one of M, V, B, F, U, C, J"),
                )
            })?,
        };
        let fold_angle_deg = ang.and_then(|a| a.get(i)).and_then(|x| x.as_f64());
        if pts[v0] == pts[v1] {
            // A zero-length edge carries nothing; FOLD files from some tools have them.
            continue;
        }
        lines.push(DrawnLine {
            kind,
            curve: CreaseCurve::Segment {
                from: pts[v0],
                to: pts[v1],
            },
            fold_angle_deg,
            element: el,
        });
    }
    let unit = f
        .get("frame_unit")
        .and_then(|u| u.as_str())
        .and_then(unit_metres);
    Ok((lines, unit))
}

/// Vertices and edges of a planar graph, with vertices merged by exact position.
struct Graph {
    vertices: Vec<DVec2>,
    index: HashMap<(i64, i64), usize>,
    edges: Vec<[usize; 2]>,
    kinds: Vec<LineKind>,
    /// Points closer than this are one vertex.
    quantum: f64,
}

impl Graph {
    fn new(quantum: f64) -> Self {
        Graph {
            vertices: Vec::new(),
            index: HashMap::new(),
            edges: Vec::new(),
            kinds: Vec::new(),
            quantum,
        }
    }

    fn vertex(&mut self, p: DVec2) -> usize {
        let key = (
            (p.x / self.quantum).round() as i64,
            (p.y / self.quantum).round() as i64,
        );
        *self.index.entry(key).or_insert_with(|| {
            self.vertices.push(p);
            self.vertices.len() - 1
        })
    }

    fn edge(&mut self, p: DVec2, q: DVec2, kind: LineKind) {
        let (i, j) = (self.vertex(p), self.vertex(q));
        if i != j {
            self.edges.push([i, j]);
            self.kinds.push(kind);
        }
    }
}

/// The creases of a pattern wrapped into `tiles` copies of its cell, as straight pieces in
/// pattern coordinates \[m\] (Beziers as [`BEZIER_PIECES`]-piece polylines), with the tiled
/// outline split at every crossing. Shared by the FOLD and SVG writers.
pub(crate) fn tiled_pieces(p: &Pattern, tiles: [usize; 2]) -> Vec<(DVec2, DVec2, LineKind)> {
    let lat = &p.lattice;
    let mut out = Vec::new();
    // Lattice coordinates of outline crossings, per side: u = 0, u = n0 (param v) and v = 0,
    // v = n1 (param u).
    let (n0, n1) = (tiles[0] as f64, tiles[1] as f64);
    let mut on_u: Vec<f64> = vec![0.0, n1];
    let mut on_v: Vec<f64> = vec![0.0, n0];
    for c in &p.creases {
        let (pts, _) = geometry::sample_curve(&c.curve, f64::INFINITY, BEZIER_PIECES);
        let pieces = geometry::wrap_polyline(lat, &pts);
        for tj in 0..tiles[1] {
            for ti in 0..tiles[0] {
                let s = DVec2::new(ti as f64, tj as f64);
                for w in &pieces {
                    let (a, b) = (w.p + s, w.q + s);
                    for x in [a, b] {
                        if x.x == 0.0 || x.x == n0 {
                            on_u.push(x.y);
                        }
                        if x.y == 0.0 || x.y == n1 {
                            on_v.push(x.x);
                        }
                    }
                    out.push((
                        lat.from_lattice(a),
                        lat.from_lattice(b),
                        LineKind::of(c.assignment),
                    ));
                }
            }
        }
    }
    // A piece along the outline is the outline: drop it from the creases.
    out.retain(|(a, b, _)| {
        let (ua, ub) = (lat.to_lattice(*a), lat.to_lattice(*b));
        let along = |x: f64, y: f64, k: f64| (x - k).abs() < 1e-12 && (y - k).abs() < 1e-12;
        !(along(ua.x, ub.x, 0.0)
            || along(ua.x, ub.x, n0)
            || along(ua.y, ub.y, 0.0)
            || along(ua.y, ub.y, n1))
    });
    let mut side = |ts: &mut Vec<f64>, point: &dyn Fn(f64) -> DVec2| {
        ts.sort_by(|a, b| a.total_cmp(b));
        ts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        for w in ts.windows(2) {
            out.push((point(w[0]), point(w[1]), LineKind::Boundary));
        }
    };
    side(&mut on_u.clone(), &|v| lat.from_lattice(DVec2::new(0.0, v)));
    side(&mut on_u, &|v| lat.from_lattice(DVec2::new(n0, v)));
    side(&mut on_v.clone(), &|u| lat.from_lattice(DVec2::new(u, 0.0)));
    side(&mut on_v, &|u| lat.from_lattice(DVec2::new(u, n1)));
    out
}

fn pattern_json(p: &Pattern) -> Value {
    serde_json::to_value(PatternFile::from(p.clone())).expect("a pattern serializes")
}

/// Writes the crease pattern of `p` tiled `tiles[0] x tiles[1]` times (`[1, 1]`: the cell) as
/// FOLD 1.2 text, in metres, with the custom keys `foldmat:lattice` and `foldmat:pattern`.
pub fn write_fold_pattern(p: &Pattern, tiles: [usize; 2]) -> String {
    // Computed crossings of one point agree to round-off: merge them.
    let mut g = Graph::new(1e-12 * p.cell_scale() * tiles[0].max(tiles[1]) as f64);
    for (a, b, k) in tiled_pieces(p, tiles) {
        g.edge(a, b, k);
    }
    let mut root = Map::new();
    root.insert("file_spec".into(), json!(1.2));
    root.insert("file_creator".into(), json!("foldmat"));
    root.insert("file_title".into(), json!(p.name));
    root.insert("file_description".into(), json!(p.description));
    root.insert("file_classes".into(), json!(["singleModel"]));
    root.insert("frame_classes".into(), json!(["creasePattern"]));
    root.insert("frame_attributes".into(), json!(["2D"]));
    root.insert("frame_unit".into(), json!("m"));
    root.insert(
        "vertices_coords".into(),
        json!(g.vertices.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>()),
    );
    root.insert("edges_vertices".into(), json!(g.edges));
    root.insert(
        "edges_assignment".into(),
        json!(g.kinds.iter().map(|k| letter(*k)).collect::<Vec<_>>()),
    );
    root.insert(
        "edges_foldAngle".into(),
        json!(g.kinds.iter().map(|k| target_angle(*k)).collect::<Vec<_>>()),
    );
    root.insert(
        "foldmat:lattice".into(),
        json!({"a": p.lattice.a.to_array(), "b": p.lattice.b.to_array()}),
    );
    root.insert("foldmat:tiles".into(), json!(tiles));
    root.insert("foldmat:pattern".into(), pattern_json(p));
    serde_json::to_string_pretty(&Value::Object(root)).expect("JSON")
}

fn target_angle(k: LineKind) -> f64 {
    match k {
        LineKind::Mountain => -180.0,
        LineKind::Valley => 180.0,
        _ => 0.0,
    }
}

/// Signed fold angle \[deg\] at the edge `i`-`j` between the triangles `t0` (which has the edge
/// as `i -> j`, counter-clockwise) and `t1` (which has it as `j -> i`): zero when flat,
/// positive for a valley (the faces rise towards their normals' side, +z of the flat sheet),
/// by atan2.
pub fn fold_angle_deg(x: &[DVec3], t0: [u32; 3], t1: [u32; 3], i: u32, j: u32) -> f64 {
    let n = |t: [u32; 3]| {
        let (a, b, c) = (x[t[0] as usize], x[t[1] as usize], x[t[2] as usize]);
        (b - a).cross(c - a)
    };
    let (n0, n1) = (n(t0), n(t1));
    let e = (x[j as usize] - x[i as usize]).normalize_or_zero();
    // Rotating n0 about e (i -> j) by the angle gives n1; a valley turns it by a negative angle
    // about that axis (the second face turns up, towards n0).
    let s = n0.cross(n1).dot(e);
    let c = n0.dot(n1);
    -s.atan2(c).to_degrees()
}

/// Crease edges of a tiled mesh with their two faces, and the fold angle at each.
/// A crease edge, its assignment and its two faces (when it has two).
type CreaseFaces = ([u32; 2], Assignment, Option<(usize, usize)>);

fn crease_faces(t: &TiledMesh) -> Vec<CreaseFaces> {
    let mut by_edge: HashMap<(u32, u32), usize> = HashMap::new();
    for (k, tri) in t.triangles.iter().enumerate() {
        for s in 0..3 {
            by_edge.insert((tri[s], tri[(s + 1) % 3]), k);
        }
    }
    t.crease_edges
        .iter()
        .map(|(e, tag)| {
            let f = match (by_edge.get(&(e[0], e[1])), by_edge.get(&(e[1], e[0]))) {
                (Some(&a), Some(&b)) => Some((a, b)),
                _ => None,
            };
            (*e, tag.assignment, f)
        })
        .collect()
}

/// Writes a tiled mesh as a FOLD file: frame 0 the flat sheet (`rest`, z = 0) with its faces
/// and crease edges (M / V; mesh edges that are no crease are not listed), and one
/// `foldedForm` frame per configuration in `steps` (3D `vertices_coords` and
/// `edges_foldAngle`, degrees, positive valley). Every configuration lists one position per
/// vertex of `mesh`.
pub fn write_fold_folded(
    title: &str,
    mesh: &TiledMesh,
    rest: &[DVec3],
    steps: &[Vec<DVec3>],
) -> String {
    let creases = crease_faces(mesh);
    let angles = |x: &[DVec3]| -> Vec<f64> {
        creases
            .iter()
            .map(|(e, _, f)| match f {
                Some((a, b)) => {
                    fold_angle_deg(x, mesh.triangles[*a], mesh.triangles[*b], e[0], e[1])
                }
                None => 0.0,
            })
            .collect()
    };
    let coords = |x: &[DVec3]| json!(x.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>());
    let mut root = Map::new();
    root.insert("file_spec".into(), json!(1.2));
    root.insert("file_creator".into(), json!("foldmat"));
    root.insert("file_title".into(), json!(title));
    root.insert("file_classes".into(), json!(["singleModel"]));
    root.insert("frame_classes".into(), json!(["creasePattern"]));
    root.insert("frame_unit".into(), json!("m"));
    root.insert("vertices_coords".into(), coords(rest));
    root.insert("faces_vertices".into(), json!(mesh.triangles));
    root.insert(
        "edges_vertices".into(),
        json!(creases.iter().map(|c| c.0).collect::<Vec<_>>()),
    );
    root.insert(
        "edges_assignment".into(),
        json!(
            creases
                .iter()
                .map(|c| letter(LineKind::of(c.1)))
                .collect::<Vec<_>>()
        ),
    );
    root.insert("edges_foldAngle".into(), json!(angles(rest)));
    let frames: Vec<Value> = steps
        .iter()
        .map(|x| {
            json!({
                "frame_classes": ["foldedForm"],
                "frame_attributes": ["3D"],
                "frame_inherit": true,
                "frame_parent": 0,
                "vertices_coords": coords(x),
                "edges_foldAngle": angles(x),
            })
        })
        .collect();
    if !frames.is_empty() {
        root.insert("file_frames".into(), Value::Array(frames));
    }
    serde_json::to_string_pretty(&Value::Object(root)).expect("JSON")
}
