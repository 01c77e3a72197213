//! Binary STL of a tiled (folded) sheet.

use crate::mesh::obj::TiledMesh;

/// The sheet as binary STL (one facet per triangle, normals from the corner order, lengths
/// as stored, metres).
pub fn write_stl(title: &str, mesh: &TiledMesh) -> Vec<u8> {
    let mut out = Vec::with_capacity(84 + 50 * mesh.triangles.len());
    let mut header = [b' '; 80];
    let t = format!("foldmat {title}");
    for (i, b) in t.bytes().take(80).enumerate() {
        header[i] = b;
    }
    out.extend_from_slice(&header);
    out.extend_from_slice(&(mesh.triangles.len() as u32).to_le_bytes());
    for tri in &mesh.triangles {
        let [a, b, c] = tri.map(|v| mesh.positions[v as usize]);
        let n = (b - a).cross(c - a).normalize_or_zero();
        for v in [n, a, b, c] {
            for x in [v.x, v.y, v.z] {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&0u16.to_le_bytes());
    }
    out
}
