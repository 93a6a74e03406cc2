use std::path::PathBuf;

/// Why a scenario could not be used. Every variant names the file and, where the fault is in
/// the text, the line and column (1-based) and the dotted key path.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read; why is the error's source (shown after it by a chain
    /// printer such as `anyhow`'s `{:#}`, not repeated in this message).
    #[error("{file}: cannot read")]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Malformed TOML, an unknown key, a missing key or a value of the wrong type.
    #[error("{file}:{line}:{column}: {key}: {message}")]
    Syntax {
        file: PathBuf,
        line: usize,
        column: usize,
        /// Dotted key path (`phalanges.medial.length_mm`), or `<document>` when none applies.
        key: String,
        message: String,
    },
    /// A well-typed value outside its allowed range, or values inconsistent with each other.
    #[error("{file}:{line}:{column}: {key}: {message}")]
    Invalid {
        file: PathBuf,
        line: usize,
        column: usize,
        key: String,
        message: String,
    },
}

impl ScenarioError {
    /// The dotted key path the error is about, if any.
    pub fn key(&self) -> Option<&str> {
        match self {
            ScenarioError::Io { .. } => None,
            ScenarioError::Syntax { key, .. } | ScenarioError::Invalid { key, .. } => Some(key),
        }
    }

    /// The 1-based line of the fault, if it is in the text.
    pub fn line(&self) -> Option<usize> {
        match self {
            ScenarioError::Io { .. } => None,
            ScenarioError::Syntax { line, .. } | ScenarioError::Invalid { line, .. } => Some(*line),
        }
    }
}
