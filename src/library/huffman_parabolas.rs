//! Huffman-style scaled parabolas, curved variant (after Huffman's conic crease patterns as
//! analysed by Koschitz 2014; paper Fig. 10 row 2). Columns of width `column` are separated by
//! straight vertical creases; in each column, parabolic arcs (exact: a parabola is a quadratic
//! Bezier) are stacked `spacing` apart, opening upwards, alternately M and V, the V parabolas
//! `scale` times as deep as the M ones (Huffman's scaled parabolas; scale 1 gives translates).
//!
//! At each join the two arcs of a row meet the vertical line as mirror images, like a Miura
//! vertex with the zigzag across x: the vertical segment between the two smaller sectors is
//! the odd crease (Maekawa 3-1), so the vertical lines alternate M (from an M row up to the V
//! row) and V (from a V row up to the next M row). The straight counterpart is
//! [`super::huffman_parabolas_straight`].
//!
//! Symmetry: mirrors along the column axis and along the vertical creases (90 deg), no
//! rotation (the parabolas open one way): orthotropic.

use glam::DVec2;

use super::ops::{crease, quadratic, segment};
use super::{Built, Family, LibraryError, ParamSpec, Params, Symmetry};
use crate::pattern::Assignment::{Mountain as M, Valley as V};
use crate::pattern::Crease;
use crate::pattern::lattice::Lattice;

pub(crate) const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "column",
        default: 0.012,
        min: 0.004,
        max: 0.05,
        unit: "m",
        description: "column width: distance between the vertical creases",
    },
    ParamSpec {
        name: "spacing",
        default: 0.006,
        min: 0.002,
        max: 0.045,
        unit: "m",
        description: "distance between neighbouring M and V parabolas at the column axis",
    },
    ParamSpec {
        name: "depth",
        default: 0.003,
        min: 0.0005,
        max: 0.012,
        unit: "m",
        description: "depth (sagitta) of the M parabolas",
    },
    ParamSpec {
        name: "scale",
        default: 1.4,
        min: 0.5,
        max: 2.0,
        unit: "-",
        description: "depth of the V parabolas over that of the M parabolas",
    },
];

pub const FAMILY: Family = Family {
    name: "huffman-parabolas",
    description: "Huffman-style scaled parabolas: stacked parabolic arcs, alternately M and V, between straight vertical creases.",
    follows: "Huffman's scaled-parabola conic designs (Koschitz 2014), periodic version; Miura-like vertices, Maekawa 3-1.",
    params: PARAMS,
    build,
};

/// Geometry shared with the straight variant.
pub(crate) struct Parabolas {
    pub lattice: Lattice,
    /// Column axis x \[m\] (the joins are half a column to the right).
    pub xc: f64,
    pub half: f64,
    /// (row name, assignment, vertex y, depth) of the M and the V row.
    pub rows: [(&'static str, crate::pattern::Assignment, f64, f64); 2],
}

impl Parabolas {
    pub fn new(p: &Params) -> Result<Self, LibraryError> {
        let (col, w, d, s) = (
            p.get("column"),
            p.get("spacing"),
            p.get("depth"),
            p.get("scale"),
        );
        // The gap between neighbouring rows varies by (s - 1) d across the column.
        let gap = w - 0.5 * (s - 1.0).abs() * d;
        if gap < 0.3 * w || col < 0.25 * w || col > 10.0 * w || d.max(s * d) > 1.5 * col {
            return Err(LibraryError::Incompatible {
                family: p.family().into(),
                message: format!(
                    "rows too close or cell too thin: need spacing - |scale - 1| depth / 2 >= 0.3 spacing (got {gap:.3e} m), column within [spacing / 4, 10 spacing] and depth, scale x depth <= 1.5 column"
                ),
            });
        }
        let xc = 0.25 * col;
        // Rows centred on their mean height so the cell holds both.
        let y_m = 0.5 * w - 0.5 * d;
        let y_v = 1.5 * w - 0.5 * s * d;
        Ok(Self {
            lattice: Lattice {
                a: DVec2::new(col, 0.0),
                b: DVec2::new(0.0, 2.0 * w),
            },
            xc,
            half: 0.5 * col,
            rows: [("m-row", M, y_m, d), ("v-row", V, y_v, s * d)],
        })
    }

    /// Left end, vertex and right end of a row's parabola.
    pub fn row_points(&self, row: usize) -> [DVec2; 3] {
        let (_, _, y, d) = self.rows[row];
        [
            DVec2::new(self.xc - self.half, y + d),
            DVec2::new(self.xc, y),
            DVec2::new(self.xc + self.half, y + d),
        ]
    }

    /// The vertical creases through the joins (x = xc + half): M from the M row up to the V
    /// row, V from the V row up to the next M row.
    pub fn join_lines(&self) -> Vec<Crease> {
        let m_end = self.row_points(0)[2];
        let v_end = self.row_points(1)[2];
        vec![
            crease("join-m", M, segment(m_end, v_end)),
            crease("join-v", V, segment(v_end, m_end + self.lattice.b)),
        ]
    }

    pub fn symmetry(&self) -> Symmetry {
        Symmetry::none().mirror(DVec2::new(self.xc, 0.0), 90.0, 0.0)
    }
}

fn build(p: &Params) -> Result<Built, LibraryError> {
    let g = Parabolas::new(p)?;
    let mut creases = Vec::new();
    for r in 0..2 {
        let (name, asg, y, d) = g.rows[r];
        let [l, _, rt] = g.row_points(r);
        // Tangents at the ends meet at the axis, 2 d below the ends: the quadratic's middle
        // control point.
        let q1 = DVec2::new(g.xc, y - d);
        creases.push(crease(name, asg, quadratic(l, q1, rt)));
    }
    creases.extend(g.join_lines());
    Ok(Built {
        lattice: g.lattice,
        creases,
        symmetry: g.symmetry(),
    })
}
