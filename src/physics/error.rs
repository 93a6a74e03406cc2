/// Failures of the physics stage.
#[derive(Debug, thiserror::Error)]
pub enum PhysicsError {
    #[error("the quasi-static oracle did not converge at motor {motor_deg:.3}°: {reason}")]
    OracleDiverged { motor_deg: f64, reason: String },
    #[error(
        "the simulation diverged at motor {motor_deg:.3}° (non-finite joint angles): the scenario's masses, springs, tendon and time step do not make a stable finger"
    )]
    Diverged { motor_deg: f64 },
    #[error("the rapier model could not be built: {0}")]
    Build(String),
    #[error("calibration target {file}: {message}")]
    Target { file: String, message: String },
    #[error("calibration failed: {0}")]
    Calibration(String),
}
