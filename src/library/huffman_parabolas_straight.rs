//! Huffman-style scaled parabolas, straight variant (paper Fig. 10 row 1): each parabola of
//! [`super::huffman_parabolas`] replaced by the chevron through its ends and its vertex, with
//! a second set of vertical creases through the vertices. Every vertex is then a symmetric
//! Miura-type vertex (the two chevron arms mirror images about the vertical line), so Kawasaki
//! holds exactly and the odd crease (Maekawa 3-1) is the vertical segment between the two
//! smaller sectors: below a row at the joins, above it at the vertices. This is a Miura-ori
//! with its zigzag across x whose rows alternate between two zigzag depths (the scale).
//!
//! Symmetry: mirrors along the vertex lines and the join lines (90 deg): orthotropic.

use super::huffman_parabolas::{PARAMS, Parabolas};
use super::ops::{crease, polyline, segment};
use super::{Built, Family, LibraryError, Params};
use crate::pattern::Assignment::{Mountain as M, Valley as V};

pub const FAMILY: Family = Family {
    name: "huffman-parabolas-straight",
    description: "Huffman-style scaled parabolas, straight: chevrons through each parabola's ends and vertex, vertical creases through all vertices.",
    follows: "straight-crease counterpart of the scaled parabolas; symmetric Miura vertices, Kawasaki and Maekawa hold.",
    params: PARAMS,
    build,
};

fn build(p: &Params) -> Result<Built, LibraryError> {
    let g = Parabolas::new(p)?;
    let mut creases = Vec::new();
    for r in 0..2 {
        let (name, asg, _, _) = g.rows[r];
        creases.push(crease(name, asg, polyline(&g.row_points(r))));
    }
    creases.extend(g.join_lines());
    // Vertex lines: V from the M row's vertex up to the V row's, M from there to the next M.
    let (m_v, v_v) = (g.row_points(0)[1], g.row_points(1)[1]);
    creases.push(crease("axis-v", V, segment(m_v, v_v)));
    creases.push(crease("axis-m", M, segment(v_v, m_v + g.lattice.b)));
    Ok(Built {
        lattice: g.lattice,
        creases,
        symmetry: g.symmetry(),
    })
}
