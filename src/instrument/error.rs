/// Failures of the instrument stage.
#[derive(Debug, thiserror::Error)]
pub enum InstrumentError {
    #[error("{instrument}: {message}")]
    Placement {
        instrument: &'static str,
        message: String,
    },
    #[error("{instrument}: the scan casts no rays ({message})")]
    NoRays {
        instrument: &'static str,
        message: String,
    },
    #[error(transparent)]
    Physics(#[from] crate::physics::PhysicsError),
}
