//! Mountain / valley assignment of a crease.

use serde::{Deserialize, Serialize};

/// Mountain or valley (FOLD convention: valley folds have positive angle).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Assignment {
    /// Mountain fold: negative fold angle.
    #[serde(rename = "M")]
    Mountain,
    /// Valley fold: positive fold angle.
    #[serde(rename = "V")]
    Valley,
}

impl Assignment {
    /// Sign of the fold angle this assignment asks for: +1 valley, -1 mountain.
    pub fn sign(self) -> f64 {
        match self {
            Assignment::Mountain => -1.0,
            Assignment::Valley => 1.0,
        }
    }

    /// The other assignment: what a mountain is seen from the other side of the sheet.
    pub fn opposite(self) -> Self {
        match self {
            Assignment::Mountain => Assignment::Valley,
            Assignment::Valley => Assignment::Mountain,
        }
    }
}
