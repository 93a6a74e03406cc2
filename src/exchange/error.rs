/// Failures of reading or writing a file format.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExchangeError {
    /// A PLY file that cannot be read or written.
    #[error("{file}: {message}")]
    Ply { file: String, message: String },
    /// A JSON or CSV document that is not what its reader expects.
    #[error("{file}: {message}")]
    Document { file: String, message: String },
    /// A mesh file (STL, OBJ, PLY with faces) that cannot be read, or is not a closed surface.
    #[error("{file}: {message}")]
    Mesh { file: String, message: String },
}
