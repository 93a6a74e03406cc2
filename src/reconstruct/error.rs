use crate::scenario::Phalanx;

/// Failures of the reconstruction stage. A failure belongs to one pose; the other poses of a
/// sweep still reconstruct.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReconstructError {
    #[error("too few points: {found}, expected at least {needed}")]
    TooFewPoints { found: usize, needed: usize },
    #[error("the points are collinear or coincident: no direction is defined")]
    Degenerate,
    #[error("point {index} has a non-finite coordinate")]
    NonFinite { index: usize },
    #[error("no point has the {phalanx} phalanx's colour")]
    EmptyClass { phalanx: Phalanx },
    #[error("{phalanx} phalanx: {error}")]
    InPhalanx {
        phalanx: Phalanx,
        error: Box<ReconstructError>,
    },
    #[error("{0}")]
    Solver(String),
    #[error("{0}")]
    Input(String),
}

impl ReconstructError {
    pub(crate) fn in_phalanx(self, j: usize) -> ReconstructError {
        ReconstructError::InPhalanx {
            phalanx: Phalanx::ALL[j],
            error: Box::new(self),
        }
    }
}
