//! What the stage reads of the scenario's `[reconstruct]` table: the split's settings and the
//! fit's, nothing else (the external reconstructor's timeout belongs to whoever runs it).

use super::fit::FitSettings;
use super::split::SplitSettings;
use crate::scenario::Reconstruction;

/// The reconstruction's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReconstructSettings {
    pub split: SplitSettings,
    pub fit: FitSettings,
}

impl From<&Reconstruction> for ReconstructSettings {
    fn from(r: &Reconstruction) -> ReconstructSettings {
        ReconstructSettings {
            split: SplitSettings {
                purge_radius_mm: r.purge_radius_mm,
                purge_min_neighbours: r.purge_min_neighbours,
                vote_radius_mm: r.vote_radius_mm,
                cluster_gap_mm: r.cluster_gap_mm,
                cluster_min_share: r.cluster_min_share,
            },
            fit: FitSettings {
                method: r.method,
                loss: r.loss,
                loss_scale_sigmas: r.loss_scale_sigmas,
                constraint_weight: r.constraint_weight,
            },
        }
    }
}
