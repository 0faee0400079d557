//! The one error type of scene loading.
//!
//! A scene author fixes a file, so every message says where: the file, the line, the
//! field path inside the file (`link "upper".inertia`, `world.dt`) and what is wrong —
//! `double.toml:14: link "upper".inertia: not positive semi-definite (eigenvalue -0.2)`.

use thiserror::Error;

/// A scene that cannot be read or is not valid.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Read {
        /// The file as it was named.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file was read but is not a valid scene.
    #[error("{file}:{line}: {path}: {reason}")]
    Invalid {
        /// The file as it was named.
        file: String,
        /// 1-based line of the offending field (1 when the error concerns the whole file).
        line: usize,
        /// Field path within the file: `world.dt`, `link "upper".joint.axis`, …
        path: String,
        /// What is wrong.
        reason: String,
    },
}

impl SceneError {
    /// The field path of an [`SceneError::Invalid`] error (`None` for a read error).
    pub fn path(&self) -> Option<&str> {
        match self {
            SceneError::Invalid { path, .. } => Some(path),
            SceneError::Read { .. } => None,
        }
    }

    /// The same finding as a [`Scene::notes`](crate::Scene::notes) line, for what plume
    /// accepts but points out: `line 16: link "upper".inertia: …` (the file is said by
    /// whoever prints the notes).
    pub(crate) fn into_note(self) -> String {
        match self {
            SceneError::Invalid {
                line, path, reason, ..
            } => format!("line {line}: {path}: {reason}"),
            SceneError::Read { file, source } => format!("{file}: {source}"),
        }
    }

    /// The 1-based line of an [`SceneError::Invalid`] error.
    pub fn line(&self) -> Option<usize> {
        match self {
            SceneError::Invalid { line, .. } => Some(*line),
            SceneError::Read { .. } => None,
        }
    }
}

/// Builds [`SceneError::Invalid`] values for one file.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reporter<'a> {
    pub file: &'a str,
    pub text: &'a str,
}

impl Reporter<'_> {
    /// An error at byte offset `at` of the text.
    pub fn at(&self, at: usize, path: impl Into<String>, reason: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            file: self.file.to_owned(),
            line: line_of(self.text, at),
            path: path.into(),
            reason: reason.into(),
        }
    }
}

/// The 1-based line holding byte offset `at`.
pub(crate) fn line_of(text: &str, at: usize) -> usize {
    let at = at.min(text.len());
    1 + text.as_bytes()[..at]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}
