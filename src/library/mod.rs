//! Built-in parametric pattern families (paper Sec. 6): each family has a name, named f64
//! parameters with defaults and valid ranges, a description of the design it follows, the
//! symmetry of its crease pattern, and a generator producing a valid periodic [`Pattern`].
//!
//! The artists' geometries (Huffman, Mitani, Lukasheva) are not published; the generators
//! build versions that honour the named symmetry exactly and say in their docs what they follow
//! and where their M/V assignment is not flat-foldable. Foldability is for the folding
//! simulation to confirm.
//!
//! ```
//! let f = foldmat::library::family("miura-ori").unwrap();
//! let p = f.params(&[("gamma", 70.0)]).unwrap();
//! let pattern = f.generate(&p).unwrap();
//! assert_eq!(pattern.creases.len(), 6);
//! ```

pub mod ops;
pub mod symmetry;

mod curved_miura;
mod curved_squares;
mod eggbox;
pub mod eggbox_grid;
mod huffman_lens;
mod huffman_parabolas;
mod huffman_parabolas_straight;
mod leafy;
mod leafy_curved;
mod leafy_straight;
mod miura_ori;
mod pleats_curved;
mod pleats_straight;
mod sheared_curved_miura;
mod sine_waves;
mod spiral_3;
mod spiral_4;
mod tri_wing;
mod tri_wing_lens;
mod twist_grid;

use glam::DVec2;

pub use symmetry::{Symmetry, SymmetryOp};

use crate::pattern::lattice::Lattice;
use crate::pattern::material::Material;
use crate::pattern::{Crease, MeshSettings, Pattern, PatternError};

/// Master vertices a generated cell aims for (the mesh lands at roughly 1k to 3k).
pub const TARGET_VERTICES: f64 = 1500.0;

/// Minimum triangle angle of generated mesh settings \[deg\].
pub const MIN_ANGLE_DEG: f64 = 25.0;

/// One named parameter of a family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    /// Name, as given on the command line (`--param name=value`).
    pub name: &'static str,
    /// Default value.
    pub default: f64,
    /// Smallest valid value.
    pub min: f64,
    /// Largest valid value.
    pub max: f64,
    /// Unit, e.g. "m", "deg" or "-".
    pub unit: &'static str,
    /// What the parameter means.
    pub description: &'static str,
}

/// Errors of the pattern library.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// No family of that name.
    #[error("unknown pattern family \"{name}\"; the families are: {}", known.join(", "))]
    UnknownFamily {
        /// The name asked for.
        name: String,
        /// All family names.
        known: Vec<String>,
    },
    /// The family has no parameter of that name.
    #[error("{family}: unknown parameter \"{name}\"; its parameters are: {}", known.join(", "))]
    UnknownParameter {
        /// Family name.
        family: String,
        /// The parameter asked for.
        name: String,
        /// The family's parameters with their ranges.
        known: Vec<String>,
    },
    /// A parameter value outside its range (or not finite).
    #[error("{family}: parameter {name} = {value} is out of range [{min}, {max}] {unit}")]
    OutOfRange {
        /// Family name.
        family: String,
        /// Parameter name.
        name: String,
        /// The value given.
        value: f64,
        /// Smallest valid value.
        min: f64,
        /// Largest valid value.
        max: f64,
        /// Unit of the parameter.
        unit: String,
    },
    /// Parameters each in range but together giving no valid pattern (e.g. touching rows).
    #[error("{family}: {message}")]
    Incompatible {
        /// Family name.
        family: String,
        /// What is wrong, naming the parameters.
        message: String,
    },
    /// Parameters of another family were passed to this one.
    #[error("parameters of family {given} passed to family {family}")]
    WrongFamily {
        /// The generating family.
        family: String,
        /// The family the parameters belong to.
        given: String,
    },
    /// The generated pattern failed validation (a bug or an untested corner of the ranges).
    #[error("generated pattern is invalid: {0}")]
    Pattern(#[from] PatternError),
}

/// Resolved parameter values of one family (defaults filled in, ranges checked).
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    family: &'static str,
    values: Vec<(&'static str, f64)>,
}

impl Params {
    /// The value of parameter `name`; panics on a name the family does not have (a bug in
    /// the generator).
    pub fn get(&self, name: &str) -> f64 {
        self.values
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
            .unwrap_or_else(|| panic!("family {} has no parameter {name}", self.family))
    }

    /// (name, value) pairs in the family's order.
    pub fn values(&self) -> &[(&'static str, f64)] {
        &self.values
    }

    /// The family these parameters belong to.
    pub fn family(&self) -> &'static str {
        self.family
    }

    /// "a = 0.01 m, gamma = 60 deg", for descriptions.
    pub fn summary(&self, specs: &[ParamSpec]) -> String {
        specs
            .iter()
            .zip(&self.values)
            .map(|(s, (n, v))| {
                if s.unit == "-" {
                    format!("{n} = {v}")
                } else {
                    format!("{n} = {v} {}", s.unit)
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// What a generator returns: the cell, its creases and the symmetry they have.
pub(crate) struct Built {
    pub lattice: Lattice,
    pub creases: Vec<Crease>,
    pub symmetry: Symmetry,
}

/// A parametric pattern family.
pub struct Family {
    /// Name (the `foldmat pattern NAME` argument).
    pub name: &'static str,
    /// One line: what the pattern is.
    pub description: &'static str,
    /// What the design follows, and what is not certain about it (M/V, foldability).
    pub follows: &'static str,
    /// Parameters with defaults and ranges.
    pub params: &'static [ParamSpec],
    build: fn(&Params) -> Result<Built, LibraryError>,
}

impl std::fmt::Debug for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Family").field("name", &self.name).finish()
    }
}

impl Family {
    /// The default parameters.
    pub fn defaults(&self) -> Params {
        Params {
            family: self.name,
            values: self.params.iter().map(|s| (s.name, s.default)).collect(),
        }
    }

    /// Parameters with the given overrides, checked: unknown names and out-of-range values
    /// are errors that list the valid choices.
    pub fn params(&self, overrides: &[(&str, f64)]) -> Result<Params, LibraryError> {
        let mut p = self.defaults();
        for &(name, value) in overrides {
            let Some(k) = self.params.iter().position(|s| s.name == name) else {
                return Err(LibraryError::UnknownParameter {
                    family: self.name.into(),
                    name: name.into(),
                    known: self.params.iter().map(describe_range).collect(),
                });
            };
            p.values[k].1 = value;
        }
        self.check(&p)?;
        Ok(p)
    }

    fn check(&self, p: &Params) -> Result<(), LibraryError> {
        if p.family != self.name {
            return Err(LibraryError::WrongFamily {
                family: self.name.into(),
                given: p.family.into(),
            });
        }
        for (s, &(_, v)) in self.params.iter().zip(&p.values) {
            if !(v >= s.min && v <= s.max) {
                return Err(LibraryError::OutOfRange {
                    family: self.name.into(),
                    name: s.name.into(),
                    value: v,
                    min: s.min,
                    max: s.max,
                    unit: s.unit.into(),
                });
            }
        }
        Ok(())
    }

    /// Generates the pattern (validated; material defaults; mesh settings for roughly 1k-3k
    /// vertices at a 25 degree minimum angle).
    pub fn generate(&self, p: &Params) -> Result<Pattern, LibraryError> {
        Ok(self.generate_with_symmetry(p)?.0)
    }

    /// The symmetry of the pattern generated from `p`.
    pub fn symmetry(&self, p: &Params) -> Result<Symmetry, LibraryError> {
        Ok(self.generate_with_symmetry(p)?.1)
    }

    /// The pattern and its symmetry.
    pub fn generate_with_symmetry(&self, p: &Params) -> Result<(Pattern, Symmetry), LibraryError> {
        self.check(p)?;
        let b = (self.build)(p)?;
        let lattice = b.lattice;
        let creases = b
            .creases
            .iter()
            .map(|c| ops::wrap_start(c, &lattice))
            .collect();
        let pattern = Pattern {
            name: self.name.into(),
            description: format!(
                "{} Symmetry: {}. Follows {} Generated by `foldmat pattern {}` ({}).",
                self.description,
                b.symmetry,
                self.follows,
                self.name,
                p.summary(self.params)
            ),
            lattice,
            material: Material::default(),
            creases,
            mesh: mesh_settings(&lattice),
        };
        pattern.validate(&format!("generated pattern \"{}\"", self.name))?;
        Ok((pattern, b.symmetry))
    }

    /// The parameter as listed: "name = default unit in \[min, max\]: description".
    pub fn describe_param(s: &ParamSpec) -> String {
        format!(
            "{} = {} {} in [{}, {}]: {}",
            s.name, s.default, s.unit, s.min, s.max, s.description
        )
    }
}

fn describe_range(s: &ParamSpec) -> String {
    format!("{} in [{}, {}] {}", s.name, s.min, s.max, s.unit)
}

/// Mesh settings for a cell: the target edge length that gives about [`TARGET_VERTICES`]
/// vertices on a plain cell (a Delaunay mesh at 25 degrees has about 1.76 area / h^2 vertices),
/// rounded to two significant digits, at most a quarter of the cell's narrowest width.
pub fn mesh_settings(lattice: &Lattice) -> MeshSettings {
    let area = lattice.signed_area();
    let h = (1.76 * area / TARGET_VERTICES).sqrt();
    let narrow = area / lattice.a.length().max(lattice.b.length());
    MeshSettings {
        target_edge_length: ops::round_sig(h.min(narrow / 4.0), 2),
        min_angle_deg: MIN_ANGLE_DEG,
        ..MeshSettings::default()
    }
}

static FAMILIES: &[Family] = &[
    miura_ori::FAMILY,
    curved_miura::FAMILY,
    sheared_curved_miura::FAMILY,
    eggbox::FAMILY,
    eggbox_grid::FAMILY,
    pleats_straight::FAMILY,
    pleats_curved::FAMILY,
    sine_waves::FAMILY,
    huffman_parabolas::FAMILY,
    huffman_parabolas_straight::FAMILY,
    huffman_lens::FAMILY,
    curved_squares::FAMILY,
    tri_wing::FAMILY,
    tri_wing_lens::FAMILY,
    spiral_3::FAMILY,
    spiral_4::FAMILY,
    leafy_straight::FAMILY,
    leafy_curved::FAMILY,
];

/// All families, in listing order.
pub fn families() -> &'static [Family] {
    FAMILIES
}

/// The family called `name`, or an error listing the families.
pub fn family(name: &str) -> Result<&'static Family, LibraryError> {
    FAMILIES
        .iter()
        .find(|f| f.name == name)
        .ok_or_else(|| LibraryError::UnknownFamily {
            name: name.into(),
            known: FAMILIES.iter().map(|f| f.name.to_owned()).collect(),
        })
}

/// A shipped pattern file: (file stem, family, parameter overrides).
pub type ShippedFile = (&'static str, &'static str, Vec<(&'static str, f64)>);

/// The pattern files shipped in `patterns/` that the library writes: (file stem, family,
/// parameter overrides). Regenerate them with
/// `cargo test --lib library::tests::regenerate_pattern_files -- --ignored`.
pub fn shipped_files() -> Vec<ShippedFile> {
    let mut v: Vec<ShippedFile> = FAMILIES.iter().map(|f| (f.name, f.name, vec![])).collect();
    for (stem, amp) in [
        ("sine-wave-0", 0.0),
        ("sine-wave-1", 0.0015),
        ("sine-wave-2", 0.003),
        ("sine-wave-3", 0.0045),
    ] {
        v.push((stem, "sine-waves", vec![("amplitude", amp)]));
    }
    for (stem, k) in [("curved-squares-1", 0.06), ("curved-squares-2", 0.15)] {
        v.push((stem, "curved-squares", vec![("curvature", k)]));
    }
    v
}

/// The point u a + v b.
pub(crate) fn at(l: &Lattice, u: f64, v: f64) -> DVec2 {
    l.from_lattice(DVec2::new(u, v))
}

#[cfg(test)]
mod tests;
