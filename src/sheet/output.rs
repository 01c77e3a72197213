//! Text meshes of a solved sheet: Wavefront OBJ and ASCII PLY (positions in metres).

use std::fmt::Write as _;

use glam::DVec3;

/// OBJ text of a triangle mesh, `comment` lines first.
pub fn obj_text(positions: &[DVec3], triangles: &[[u32; 3]], comment: &str) -> String {
    let mut s = String::with_capacity(40 * (positions.len() + triangles.len()));
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
    for p in positions {
        let _ = writeln!(s, "v {:?} {:?} {:?}", p.x, p.y, p.z);
    }
    for t in triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// ASCII PLY text of a triangle mesh, `comment` lines in the header.
pub fn ply_text(positions: &[DVec3], triangles: &[[u32; 3]], comment: &str) -> String {
    let mut s = String::with_capacity(40 * (positions.len() + triangles.len()));
    let _ = writeln!(s, "ply\nformat ascii 1.0");
    for line in comment.lines() {
        let _ = writeln!(s, "comment {line}");
    }
    let _ = writeln!(
        s,
        "element vertex {}\nproperty double x\nproperty double y\nproperty double z\nelement face {}\nproperty list uchar int vertex_indices\nend_header",
        positions.len(),
        triangles.len()
    );
    for p in positions {
        let _ = writeln!(s, "{:?} {:?} {:?}", p.x, p.y, p.z);
    }
    for t in triangles {
        let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
    }
    s
}
