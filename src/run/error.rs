/// Why a run could not be made (a pose that fails is reported in the run instead).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A sweep could not be simulated or scanned.
    #[error("acquisition failed: {0}")]
    Acquisition(#[from] crate::instrument::InstrumentError),
    /// A physical sweep (a scanner's, a mounting's or the nominal finger's) could not be
    /// simulated.
    #[error("acquisition failed: {0}")]
    Physics(#[from] crate::physics::PhysicsError),
    /// The external reconstructor's folder could not be made.
    #[error("external reconstructor: {0}")]
    Reconstructor(String),
    /// A study could not go on (its records cannot be kept).
    #[error(transparent)]
    Study(#[from] crate::study::StudyError),
}
