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

    /// Rebuilds and validates the mesh.
    pub fn to_mesh(&self) -> Result<PeriodicMesh, MeshError> {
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
