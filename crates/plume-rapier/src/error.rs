//! Why a scene could not be put into rapier, or a request could not be served.

use plume_core::BuildError;
use thiserror::Error;

/// Something [`crate::RapierWorld`] or [`crate::compare()`] could not do.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum RapierError {
    /// The articulation fails plume's own validation (the same checks
    /// [`plume_core::World::add_articulation`] runs).
    #[error("invalid articulation: {0}")]
    Invalid(#[from] BuildError),
    /// A link that plume accepts but rapier cannot represent (e.g. a value outside the
    /// range of rapier's `Real` in the f32 build).
    #[error("link \"{link}\": rapier cannot represent it: {reason}")]
    Unsupported {
        /// Name of the offending link.
        link: String,
        /// What rapier cannot take.
        reason: String,
    },
    /// rapier refused a multibody joint (it would close a loop or attach a link twice).
    #[error("link \"{link}\": rapier rejected its multibody joint")]
    Rejected {
        /// Name of the offending link.
        link: String,
    },
    /// A time step, duration or gravity that is not finite (and positive, for times).
    #[error("{quantity} must be finite{} (got {value})", if *quantity == "gravity" { "" } else { " and > 0" })]
    InvalidSetting {
        /// `h`, `dt`, `duration` or `gravity`.
        quantity: &'static str,
        /// The offending value (the first non-finite component for gravity).
        value: f64,
    },
    /// A state vector of the wrong length.
    #[error("{quantity}: expected {expected} values, got {got}")]
    Length {
        /// `q`, `qd` or `tau`.
        quantity: &'static str,
        /// The articulation's nq (for `q`) or nv (for `qd`, `tau`).
        expected: usize,
        /// The length passed.
        got: usize,
    },
    /// A state value that is not finite.
    #[error("{quantity}[{index}] is not finite ({value})")]
    NonFinite {
        /// `q`, `qd` or `tau`.
        quantity: &'static str,
        /// Index of the first offending value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A ball or free joint's quaternion in a state that is not unit to 1e-6 (plume's
    /// own rule for q).
    #[error("link \"{link}\": the joint's quaternion has norm {norm}, not 1 (to 1e-6)")]
    NotUnit {
        /// Name of the joint's link.
        link: String,
        /// The norm found.
        norm: f64,
    },
    /// No articulation with this index in the world.
    #[error("no articulation {0}")]
    NotFound(usize),
}
