//! Why a report could not be made or written.

use plume_core::BuildError;
use std::path::PathBuf;
use thiserror::Error;

/// An error of [`crate::accuracy`], [`crate::stability`] or of writing their reports.
/// Step failures are not errors: they are recorded in each row's [`crate::Status`]
/// (or [`crate::StabilityStatus`]).
#[derive(Debug, Error)]
pub enum ReportError {
    /// The articulation does not validate.
    #[error("scene: {0}")]
    Build(#[from] BuildError),
    /// A scene file could not be read or is invalid.
    #[error("{0}")]
    Scene(#[from] plume_scene::SceneError),
    /// rapier could not build a scene that plume accepts.
    #[error("rapier: {0}")]
    Rapier(#[from] plume_rapier::RapierError),
    /// An option is out of range.
    #[error("options: {0}")]
    Options(String),
    /// A file could not be written (or a scene directory listed).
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
