/// Failures of the report stage.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReportError {
    #[error("plot {figure}: {message}")]
    Plot { figure: String, message: String },
    #[error("recording: {0}")]
    Recording(String),
}
