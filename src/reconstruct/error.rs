use crate::Phalanx;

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
    #[error("the finger fit did not converge ({termination} after {evaluations} evaluations)")]
    NotConverged {
        termination: String,
        evaluations: usize,
    },
    #[error(
        "the {phalanx} phalanx's points do not lie on a cylinder of its nominal radius          ({radius_mm} mm): robust residual spread {sigma_mm:.3} mm"
    )]
    PoorFit {
        phalanx: Phalanx,
        sigma_mm: f64,
        radius_mm: f64,
    },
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
