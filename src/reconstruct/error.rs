/// Failures of the reconstruction stage, per pose and phalanx.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReconstructError {
    #[error("too few points: {found}, expected at least {needed}")]
    TooFewPoints { found: usize, needed: usize },
    #[error("the points are collinear or coincident: no direction is defined")]
    Degenerate,
    #[error("point {index} has a non-finite coordinate")]
    NonFinite { index: usize },
}
