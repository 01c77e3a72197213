//! A periodic mesh as stored in files (cell states, trajectories): lattice, rest positions,
//! triangles as corners, crease edges.

use serde::{Deserialize, Serialize};

use super::{Corner, CreaseTag, MeshError, PeriodicMesh};
use crate::pattern::{Assignment, Lattice};

/// A crease edge of a stored mesh.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CreaseEdgeRecord {
    /// The edge's two corners.
    pub ends: [Corner; 2],
    /// Crease index in the pattern.
    pub crease: u32,
    /// Mountain or valley.
    pub assignment: Assignment,
}

/// A periodic mesh as stored in a state file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshRecord {
    /// Lattice vectors \[m\].
    pub lattice: Lattice,
    /// Rest positions of master vertices \[m\].
    pub rest_positions: Vec<glam::DVec2>,
    /// Triangles as corners.
    pub triangles: Vec<[Corner; 3]>,
    /// Crease edges.
    pub creases: Vec<CreaseEdgeRecord>,
    /// Per-crease hinge stiffness overrides (see [`PeriodicMesh::crease_stiffness`]); absent
    /// in files written before they existed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub crease_stiffness: Vec<Option<f64>>,
}

impl MeshRecord {
    /// Record of a mesh.
    pub fn from_mesh(mesh: &PeriodicMesh) -> Self {
        Self {
            lattice: mesh.lattice,
            rest_positions: mesh.rest_positions.clone(),
            triangles: mesh.triangles.clone(),
            creases: mesh
                .edges
                .iter()
                .filter_map(|e| {
                    e.crease.map(|t| CreaseEdgeRecord {
                        ends: e.ends,
                        crease: t.crease,
                        assignment: t.assignment,
                    })
                })
                .collect(),
            crease_stiffness: mesh.crease_stiffness.clone(),
        }
    }

    /// Most master vertices a stored mesh may have (the mesher's vertex budget is checked
    /// again before any factorization; this bounds what a file alone can ask for).
    pub const MAX_VERTICES: usize = 2_000_000;
    /// Most a corner's lattice offset may reach (the mesher writes 0 and 1).
    pub const MAX_OFFSET: i32 = 4;

    /// Checks sizes and ranges before the topology is built: a non-empty mesh of at most
    /// [`Self::MAX_VERTICES`] vertices, a right-handed lattice, finite rest positions within
    /// a few cells, offsets of at most [`Self::MAX_OFFSET`] cells.
    fn check_ranges(&self) -> Result<(), MeshError> {
        let (n, t) = (self.rest_positions.len(), self.triangles.len());
        if n == 0 || t == 0 {
            return Err(MeshError::Empty {
                vertices: n,
                triangles: t,
            });
        }
        let bad = |m: String| Err(MeshError::OutOfRange(m));
        if n > Self::MAX_VERTICES || t > 4 * Self::MAX_VERTICES {
            return bad(format!(
                "{n} vertices and {t} triangles; a stored mesh holds at most {} vertices",
                Self::MAX_VERTICES
            ));
        }
        let lat = &self.lattice;
        let area = lat.signed_area();
        if !(lat.a.is_finite() && lat.b.is_finite() && area > 0.0) {
            return bad(format!(
                "lattice a = {}, b = {}: the vectors must be finite with a x b > 0",
                lat.a, lat.b
            ));
        }
        let scale = lat.a.length().max(lat.b.length());
        for (v, p) in self.rest_positions.iter().enumerate() {
            let uv = lat.to_lattice(*p);
            if !(p.is_finite() && uv.abs().max_element() <= 2.0) {
                return bad(format!(
                    "rest position {v} ({}, {}) m is not finite or lies outside the cell (size {scale:e} m)",
                    p.x, p.y
                ));
            }
        }
        let corners = self
            .triangles
            .iter()
            .flatten()
            .chain(self.creases.iter().flat_map(|c| c.ends.iter()));
        for c in corners {
            if c.offset.iter().any(|o| o.abs() > Self::MAX_OFFSET) {
                return bad(format!(
                    "corner (vertex {}, offset {:?}) is more than {} cells away",
                    c.vertex,
                    c.offset,
                    Self::MAX_OFFSET
                ));
            }
        }
        Ok(())
    }

    /// Rebuilds and validates the mesh (sizes and ranges first, then the torus topology).
    pub fn to_mesh(&self) -> Result<PeriodicMesh, MeshError> {
        self.check_ranges()?;
        let creases: Vec<_> = self
            .creases
            .iter()
            .map(|c| {
                (
                    c.ends[0],
                    c.ends[1],
                    CreaseTag {
                        crease: c.crease,
                        assignment: c.assignment,
                    },
                )
            })
            .collect();
        let mut mesh = PeriodicMesh::new(
            self.lattice,
            self.rest_positions.clone(),
            self.triangles.clone(),
            &creases,
        )?;
        mesh.crease_stiffness = self.crease_stiffness.clone();
        Ok(mesh)
    }
}
