/// Failures of the scoring stage.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScoreError {
    #[error("a logistic fit needs at least {needed} points, found {found}")]
    TooFewPoints { found: usize, needed: usize },
    #[error("{0}")]
    Input(String),
    #[error("the logistic fit did not converge: {0}")]
    NotConverged(String),
}
