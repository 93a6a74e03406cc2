/// Why a study could not be set up or go on (a trial's own failure is recorded in its record
/// instead).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A parameter sweep names a key the scenario lacks, or a value it rejects.
    #[error("montecarlo.sweep: {0}")]
    Sweep(String),
    /// A finished trial could not be kept (a file that cannot be written).
    #[error("{0}")]
    Sink(String),
    /// A study folder that cannot be read, or holds another study.
    #[error("{0}")]
    Folder(String),
}
