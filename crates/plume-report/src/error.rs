//! Why a report could not be made or written.

use plume_core::BuildError;
use std::path::PathBuf;
use thiserror::Error;

/// An error of [`crate::accuracy`] or of writing its report. Step failures are not
/// errors: they are recorded in each row's [`crate::Status`].
#[derive(Debug, Error)]
pub enum ReportError {
    /// The articulation does not validate.
    #[error("scene: {0}")]
    Build(#[from] BuildError),
    /// An option is out of range.
    #[error("options: {0}")]
    Options(String),
    /// A file could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A chart could not be drawn.
    #[error("{}: {reason}", path.display())]
    Chart {
        /// The chart file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}
