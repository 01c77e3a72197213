//! Tiling a periodic mesh into a plain triangle mesh, and Wavefront OBJ export.
//!
//! A corner `(v, (i, j))` of a triangle in tile `(I, J)` is the copy of master vertex `v` in
//! lattice cell `(I + i, J + j)`, at `x_v + (I + i) t_a + (J + j) t_b` (DESIGN §3). Copies with
//! the same vertex and cell are one vertex of the tiled mesh, so tiles are welded.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use super::{CreaseTag, PeriodicMesh};

/// A plain (non-periodic) triangle mesh made of tiles of a periodic cell.
#[derive(Clone, Debug, PartialEq)]
pub struct TiledMesh {
    /// Vertex positions \[m\].
    pub positions: Vec<DVec3>,
    /// Triangles (vertex indices), in the orientation of the cell's triangles.
    pub triangles: Vec<[u32; 3]>,
    /// For each vertex: its master vertex in the cell and the lattice cell of the copy.
    pub source: Vec<(u32, [i32; 2])>,
    /// For each triangle: the cell triangle and the tile it came from.
    pub triangle_source: Vec<(u32, [i32; 2])>,
    /// Crease edges (vertex pairs) with their tags; edges shared by two tiles appear once.
    pub crease_edges: Vec<([u32; 2], CreaseTag)>,
}

/// Rest (flat) state in 3D: master positions at z = 0 and the flat lattice vectors.
pub fn rest_state(mesh: &PeriodicMesh) -> (Vec<DVec3>, DVec3, DVec3) {
    let x = mesh.rest_positions.iter().map(|p| p.extend(0.0)).collect();
    (x, mesh.lattice.a.extend(0.0), mesh.lattice.b.extend(0.0))
}

/// Tiles the cell `n\[0\] x n\[1\]` times with master positions `x` and tiling vectors `t_a`,
/// `t_b`, welding the vertices that tiles share.
///
/// # Panics
/// If `x.len()` differs from the mesh's vertex count.
pub fn tile(mesh: &PeriodicMesh, x: &[DVec3], t_a: DVec3, t_b: DVec3, n: [usize; 2]) -> TiledMesh {
    assert_eq!(
        x.len(),
        mesh.vertex_count(),
        "one position per master vertex"
    );
    let mut index: HashMap<(u32, [i32; 2]), u32> = HashMap::new();
    let mut out = TiledMesh {
        positions: Vec::new(),
        triangles: Vec::with_capacity(mesh.triangles.len() * n[0] * n[1]),
        source: Vec::new(),
        triangle_source: Vec::new(),
        crease_edges: Vec::new(),
    };
    let mut vertex = |out: &mut TiledMesh, v: u32, cell: [i32; 2]| -> u32 {
        *index.entry((v, cell)).or_insert_with(|| {
            out.positions
                .push(x[v as usize] + cell[0] as f64 * t_a + cell[1] as f64 * t_b);
            out.source.push((v, cell));
            (out.positions.len() - 1) as u32
        })
    };
    let mut seen_creases = std::collections::HashSet::new();
    for tj in 0..n[1] as i32 {
        for ti in 0..n[0] as i32 {
            for (t, tri) in mesh.triangles.iter().enumerate() {
                let ids =
                    tri.map(|c| vertex(&mut out, c.vertex, [ti + c.offset[0], tj + c.offset[1]]));
                out.triangles.push(ids);
                out.triangle_source.push((t as u32, [ti, tj]));
            }
            for e in &mesh.edges {
                let Some(tag) = e.crease else { continue };
                let ids = e
                    .ends
                    .map(|c| vertex(&mut out, c.vertex, [ti + c.offset[0], tj + c.offset[1]]));
                let key = (ids[0].min(ids[1]), ids[0].max(ids[1]));
                if seen_creases.insert(key) {
                    out.crease_edges.push((ids, tag));
                }
            }
        }
    }
    out
}

fn obj_text(t: &TiledMesh, comment: &str) -> String {
    let mut s = String::with_capacity(64 * (t.positions.len() + t.triangles.len()));
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
    let _ = writeln!(
        s,
        "# {} vertices, {} triangles, {} crease edges (as lines, group creases)",
        t.positions.len(),
        t.triangles.len(),
        t.crease_edges.len()
    );
    for p in &t.positions {
        let _ = writeln!(s, "v {:?} {:?} {:?}", p.x, p.y, p.z);
    }
    let _ = writeln!(s, "g sheet");
    for f in &t.triangles {
        let _ = writeln!(s, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    if !t.crease_edges.is_empty() {
        let _ = writeln!(s, "g creases");
        for (e, _) in &t.crease_edges {
            let _ = writeln!(s, "l {} {}", e[0] + 1, e[1] + 1);
        }
    }
    s
}

/// Writes the cell (one tile) as OBJ, atomically. `x`, `t_a`, `t_b`: master positions and
/// tiling vectors (use [`rest_state`] for the flat pattern).
pub fn write_cell_obj(
    path: impl AsRef<Path>,
    mesh: &PeriodicMesh,
    x: &[DVec3],
    t_a: DVec3,
    t_b: DVec3,
) -> std::io::Result<()> {
    write_tiled_obj(path, mesh, x, t_a, t_b, 1)
}

/// The OBJ text of a `k x k` patch of tiles (what [`write_tiled_obj`] writes).
pub fn tiled_obj_text(
    mesh: &PeriodicMesh,
    x: &[DVec3],
    t_a: DVec3,
    t_b: DVec3,
    k: usize,
) -> String {
    let t = tile(mesh, x, t_a, t_b, [k, k]);
    obj_text(
        &t,
        &format!("foldmat periodic cell, {k} x {k} tiles, units: m"),
    )
}

/// Writes a `k x k` patch of tiles as OBJ, atomically (temporary file, then rename).
pub fn write_tiled_obj(
    path: impl AsRef<Path>,
    mesh: &PeriodicMesh,
    x: &[DVec3],
    t_a: DVec3,
    t_b: DVec3,
    k: usize,
) -> std::io::Result<()> {
    let text = tiled_obj_text(mesh, x, t_a, t_b, k);
    crate::pattern::write_atomic(path.as_ref(), text.as_bytes())
}
