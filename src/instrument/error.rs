/// Failures of the instrument stage.
#[derive(Debug, thiserror::Error)]
pub enum InstrumentError {
    #[error("unknown instrument `{0}`: expected `laser` or `white_light`")]
    UnknownInstrument(String),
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
