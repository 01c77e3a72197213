//! glTF 2.0 of a tiled (folded) sheet: one mesh, one triangle primitive with POSITION and
//! NORMAL (per vertex, area-weighted) and 32-bit indices, in one buffer embedded as a base64
//! data URI, so the `.gltf` file stands alone. Units are metres (glTF's own unit); glTF is
//! y-up, so the sheet's z (its normal when flat) is written as y and y as -z.

use glam::DVec3;
use serde_json::json;

use crate::mesh::obj::TiledMesh;

/// Standard base64 (RFC 4648) with padding.
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// The sheet as a self-contained glTF 2.0 JSON document.
pub fn write_gltf(title: &str, mesh: &TiledMesh) -> String {
    let to_gltf = |p: DVec3| [p.x as f32, p.z as f32, -p.y as f32];
    let mut normals = vec![DVec3::ZERO; mesh.positions.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
        let n = (b - a).cross(c - a);
        for &v in t {
            normals[v as usize] += n;
        }
    }
    let mut bin: Vec<u8> = Vec::new();
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for &p in &mesh.positions {
        let q = to_gltf(p);
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
            bin.extend_from_slice(&q[k].to_le_bytes());
        }
    }
    let normal_offset = bin.len();
    for n in &normals {
        for x in to_gltf(n.normalize_or(DVec3::Z)) {
            bin.extend_from_slice(&x.to_le_bytes());
        }
    }
    let index_offset = bin.len();
    for t in &mesh.triangles {
        for v in t {
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let n = mesh.positions.len();
    let doc = json!({
        "asset": { "version": "2.0", "generator": "foldmat" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0, "name": title }],
        "meshes": [{
            "name": title,
            "primitives": [{ "attributes": { "POSITION": 0, "NORMAL": 1 }, "indices": 2, "mode": 4 }],
        }],
        "buffers": [{
            "byteLength": bin.len(),
            "uri": format!("data:application/octet-stream;base64,{}", base64(&bin)),
        }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": normal_offset, "target": 34962 },
            { "buffer": 0, "byteOffset": normal_offset, "byteLength": index_offset - normal_offset, "target": 34962 },
            { "buffer": 0, "byteOffset": index_offset, "byteLength": bin.len() - index_offset, "target": 34963 },
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi },
            { "bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3" },
            { "bufferView": 2, "componentType": 5125, "count": 3 * mesh.triangles.len(), "type": "SCALAR" },
        ],
    });
    serde_json::to_string(&doc).expect("glTF serializes")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn a_two_triangle_sheet_has_consistent_accessors_and_buffer() {
        let m = TiledMesh {
            positions: vec![
                DVec3::ZERO,
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(1.0, 1.0, 0.0),
                DVec3::new(0.0, 1.0, 0.5),
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            source: vec![(0, [0, 0]); 4],
            triangle_source: vec![(0, [0, 0]); 2],
            crease_edges: Vec::new(),
        };
        let v: serde_json::Value = serde_json::from_str(&write_gltf("t", &m)).unwrap();
        assert_eq!(v["asset"]["version"], "2.0");
        assert_eq!(v["accessors"][0]["count"], 4);
        assert_eq!(v["accessors"][2]["count"], 6);
        // 4 positions + 4 normals (12 bytes each) + 6 indices (4 bytes each).
        let len = 4 * 12 * 2 + 6 * 4;
        assert_eq!(v["buffers"][0]["byteLength"], len);
        let uri = v["buffers"][0]["uri"].as_str().unwrap();
        let b64 = uri.split(',').nth(1).unwrap();
        assert_eq!(b64.len(), (len as usize).div_ceil(3) * 4);
        // y-up: the point at z = 0.5 is at glTF y = 0.5.
        assert_eq!(v["accessors"][0]["max"][1], 0.5);
    }
}
