//! What the reconstruction may know of the finger: its nominal phalanx radii and hinge-to-hinge
//! lengths (paper §3.3), nothing else.

use crate::Phalanx;
use crate::scenario::Scenario;

/// Nominal geometry, mm, proximal to distal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NominalFinger {
    pub radius_mm: [f64; 3],
    /// Hinge to hinge; for the distal phalanx, hinge to fingertip.
    pub length_mm: [f64; 3],
}

impl NominalFinger {
    pub fn from_scenario(s: &Scenario) -> NominalFinger {
        let g = |p: Phalanx| s.phalanges.get(p);
        NominalFinger {
            radius_mm: Phalanx::ALL.map(|p| g(p).radius_mm),
            length_mm: Phalanx::ALL.map(|p| g(p).length_mm),
        }
    }
}
