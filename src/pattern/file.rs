//! The TOML file format of a pattern: serde structs that mirror the file, their conversion to
//! and from [`Pattern`], and a hand-written writer that keeps the file readable.
//!
//! ```toml
//! name = "pleat"
//! description = "two parallel creases"
//!
//! [lattice]              # lattice vectors [m]; a x b must be positive
//! a = [0.02, 0.0]
//! b = [0.0, 0.02]
//!
//! [material]             # optional; defaults E = 3e9 Pa, nu = 0.3, h = 1.5e-4 m
//! youngs_modulus = 3e9   # [Pa]
//! poisson_ratio = 0.3    # [-]
//! thickness = 1.5e-4     # [m]
//! crease_length_scale = 8.6e-3  # optional L* = D / kappa [m] (default 8.6 mm), or
//! # crease_stiffness = 0.1      # kappa [N m/(m rad)] (give one, not both)
//!
//! [mesh]                 # optional; defaults 1e-3 m, 25 deg
//! target_edge_length = 1e-3   # [m]
//! min_angle_deg = 25.0        # [deg]
//!
//! [[crease]]             # one table per crease
//! id = "m1"              # optional label
//! assignment = "M"       # "M" mountain or "V" valley
//! stiffness = 0.1        # optional hinge stiffness kappa [N m/(m rad)], overrides [material]
//! segment = [[0.005, 0.0], [0.005, 0.02]]   # or bezier = [p0, p1, p2, p3], polyline = [...]
//! ```

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::{Crease, CreaseCurve, MeshSettings, Pattern};
use crate::pattern::Assignment;
use crate::pattern::lattice::Lattice;
use crate::pattern::material::Material;

/// `\[lattice\]`: the two lattice vectors \[m\].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct LatticeFile {
    #[serde(deserialize_with = "exact::point")]
    pub a: [f64; 2],
    #[serde(deserialize_with = "exact::point")]
    pub b: [f64; 2],
}

/// One `[\[crease\]]` table: exactly one of `segment`, `bezier`, `polyline`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct CreaseFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    pub assignment: Assignment,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact::points_n"
    )]
    pub segment: Option<[[f64; 2]; 2]>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact::points_n"
    )]
    pub bezier: Option<[[f64; 2]; 4]>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "exact::polyline"
    )]
    pub polyline: Option<Vec<[f64; 2]>>,
}

/// The whole file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PatternFile {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub lattice: LatticeFile,
    #[serde(default)]
    pub material: Material,
    #[serde(default)]
    pub mesh: MeshSettings,
    #[serde(default, rename = "crease")]
    pub creases: Vec<CreaseFile>,
}

/// Fixed-length arrays read exactly: serde's `[T; N]` stops after N items and some formats
/// (toml) then drop the rest silently, so `b = [0.0, 0.02, 5.0]` would read as `[0.0, 0.02]`.
mod exact {
    use serde::Deserialize;
    use serde::de::{Deserializer, Error};

    fn to_point<E: Error>(p: Vec<f64>) -> Result<[f64; 2], E> {
        match p[..] {
            [x, y] => Ok([x, y]),
            _ => Err(E::invalid_length(
                p.len(),
                &"a point of exactly 2 numbers [x, y]",
            )),
        }
    }

    /// A point `[x, y]`: exactly two numbers.
    pub fn point<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
        to_point(Vec::<f64>::deserialize(d)?)
    }

    /// Exactly `N` points of exactly two numbers each.
    pub fn points_n<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<[[f64; 2]; N]>, D::Error> {
        let ps = Vec::<Vec<f64>>::deserialize(d)?;
        if ps.len() != N {
            return Err(D::Error::invalid_length(
                ps.len(),
                &format!("exactly {N} points [[x, y], ...]").as_str(),
            ));
        }
        let mut out = [[0.0; 2]; N];
        for (o, p) in out.iter_mut().zip(ps) {
            *o = to_point(p)?;
        }
        Ok(Some(out))
    }

    /// Any number of points of exactly two numbers each.
    pub fn polyline<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<[f64; 2]>>, D::Error> {
        let ps = Vec::<Vec<f64>>::deserialize(d)?;
        ps.into_iter()
            .map(to_point)
            .collect::<Result<_, _>>()
            .map(Some)
    }
}

fn v(p: [f64; 2]) -> DVec2 {
    DVec2::from(p)
}

impl CreaseFile {
    /// The crease, or a message saying which curve keys are wrong.
    pub fn to_crease(&self) -> Result<Crease, String> {
        let given: Vec<&str> = [
            ("segment", self.segment.is_some()),
            ("bezier", self.bezier.is_some()),
            ("polyline", self.polyline.is_some()),
        ]
        .iter()
        .filter(|(_, g)| *g)
        .map(|(k, _)| *k)
        .collect();
        let curve = match given.len() {
            0 => {
                return Err(
                    "no curve: give exactly one of `segment`, `bezier` or `polyline`".into(),
                );
            }
            1 => {
                if let Some([p, q]) = self.segment {
                    CreaseCurve::Segment {
                        from: v(p),
                        to: v(q),
                    }
                } else if let Some(b) = self.bezier {
                    CreaseCurve::CubicBezier { points: b.map(v) }
                } else {
                    CreaseCurve::Polyline {
                        points: self
                            .polyline
                            .as_ref()
                            .unwrap()
                            .iter()
                            .map(|&p| v(p))
                            .collect(),
                    }
                }
            }
            _ => {
                return Err(format!(
                    "several curves ({}): give exactly one of `segment`, `bezier` or `polyline`",
                    given.join(", ")
                ));
            }
        };
        Ok(Crease {
            id: self.id.clone(),
            assignment: self.assignment,
            curve,
            stiffness: self.stiffness,
        })
    }

    pub fn from_crease(c: &Crease) -> Self {
        let mut f = CreaseFile {
            id: c.id.clone(),
            assignment: c.assignment,
            stiffness: c.stiffness,
            segment: None,
            bezier: None,
            polyline: None,
        };
        match &c.curve {
            CreaseCurve::Segment { from, to } => f.segment = Some([from.to_array(), to.to_array()]),
            CreaseCurve::CubicBezier { points } => f.bezier = Some(points.map(|p| p.to_array())),
            CreaseCurve::Polyline { points } => {
                f.polyline = Some(points.iter().map(|p| p.to_array()).collect())
            }
        }
        f
    }
}

impl TryFrom<PatternFile> for Pattern {
    type Error = String;
    fn try_from(f: PatternFile) -> Result<Self, String> {
        let creases = f
            .creases
            .iter()
            .enumerate()
            .map(|(i, c)| c.to_crease().map_err(|m| format!("crease[{i}]: {m}")))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Pattern {
            name: f.name,
            description: f.description,
            lattice: Lattice {
                a: v(f.lattice.a),
                b: v(f.lattice.b),
            },
            material: f.material,
            mesh: f.mesh,
            creases,
        })
    }
}

impl From<Pattern> for PatternFile {
    fn from(p: Pattern) -> Self {
        PatternFile {
            name: p.name,
            description: p.description,
            lattice: LatticeFile {
                a: p.lattice.a.to_array(),
                b: p.lattice.b.to_array(),
            },
            material: p.material,
            mesh: p.mesh,
            creases: p.creases.iter().map(CreaseFile::from_crease).collect(),
        }
    }
}

/// A float as TOML: the shortest text that reads back to the same number.
fn num(x: f64) -> String {
    // `{:?}` is the shortest round-trip form and always has a '.' or an exponent.
    format!("{x:?}")
}

fn pair(p: DVec2) -> String {
    format!("[{}, {}]", num(p.x), num(p.y))
}

fn points(ps: &[DVec2]) -> String {
    let items: Vec<String> = ps.iter().map(|&p| pair(p)).collect();
    format!("[{}]", items.join(", "))
}

fn string(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

/// Writes a pattern as commented TOML that [`Pattern::from_toml_str`] reads back unchanged.
pub(crate) fn write_toml(p: &Pattern) -> String {
    let mut o = String::new();
    o.push_str("# foldmat crease pattern (units: SI; lengths in metres).\n");
    o.push_str(&format!("name = {}\n", string(&p.name)));
    o.push_str(&format!("description = {}\n\n", string(&p.description)));
    o.push_str("# Unit cell: parallelogram spanned by a and b [m]; a x b must be positive.\n");
    o.push_str("[lattice]\n");
    o.push_str(&format!("a = {}\n", pair(p.lattice.a)));
    o.push_str(&format!("b = {}\n\n", pair(p.lattice.b)));
    o.push_str("[material]\n");
    o.push_str(&format!(
        "youngs_modulus = {} # [Pa]\n",
        num(p.material.youngs_modulus)
    ));
    o.push_str(&format!(
        "poisson_ratio = {} # [-]\n",
        num(p.material.poisson_ratio)
    ));
    o.push_str(&format!(
        "thickness = {} # [m]\n",
        num(p.material.thickness)
    ));
    if let Some(k) = p.material.crease_stiffness {
        o.push_str(&format!(
            "crease_stiffness = {} # hinge kappa [N m/(m rad)]\n",
            num(k)
        ));
    }
    if let Some(l) = p.material.crease_length_scale {
        o.push_str(&format!(
            "crease_length_scale = {} # L* = D / kappa [m]\n",
            num(l)
        ));
    }
    o.push('\n');
    o.push_str("[mesh]\n");
    o.push_str(&format!(
        "target_edge_length = {} # [m]\n",
        num(p.mesh.target_edge_length)
    ));
    o.push_str(&format!(
        "min_angle_deg = {} # [deg]\n",
        num(p.mesh.min_angle_deg)
    ));
    if p.mesh.is_graded() {
        o.push_str(&format!(
            "crease_refinement = {} # h / (size at the creases)\n",
            num(p.mesh.crease_refinement)
        ));
        o.push_str(&format!(
            "grading = {} # growth of the size per distance from a crease\n",
            num(p.mesh.grading)
        ));
        if p.mesh.vertex_refinement > 1.0 {
            o.push_str(&format!(
                "vertex_refinement = {} # (size at creases) / (size at crease vertices)\n",
                num(p.mesh.vertex_refinement)
            ));
        }
    }
    for c in &p.creases {
        o.push_str("\n[[crease]]\n");
        if let Some(id) = &c.id {
            o.push_str(&format!("id = {}\n", string(id)));
        }
        let a = match c.assignment {
            Assignment::Mountain => "M",
            Assignment::Valley => "V",
        };
        o.push_str(&format!("assignment = \"{a}\"\n"));
        if let Some(k) = c.stiffness {
            o.push_str(&format!(
                "stiffness = {} # hinge kappa [N m/(m rad)]\n",
                num(k)
            ));
        }
        match &c.curve {
            CreaseCurve::Segment { from, to } => {
                o.push_str(&format!("segment = {}\n", points(&[*from, *to])))
            }
            CreaseCurve::CubicBezier { points: b } => {
                o.push_str(&format!("bezier = {}\n", points(b)))
            }
            CreaseCurve::Polyline { points: ps } => {
                o.push_str(&format!("polyline = {}\n", points(ps)))
            }
        }
    }
    o
}
