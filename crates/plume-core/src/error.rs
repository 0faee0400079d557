//! Error types. Each names what is wrong and where, so that a scene author can fix it.

use thiserror::Error;

/// A link description that cannot be built.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum BuildError {
    /// A field of a link is invalid; the message reads `link "upper".inertia: …`.
    #[error("link \"{link}\".{field}: {reason}")]
    Field {
        /// Name of the offending link.
        link: String,
        /// Field path within the link (`mass`, `inertia`, `joint.axis`, …).
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// An articulation without links.
    #[error("articulation has no links")]
    Empty,
    /// More copies than memory can hold ([`crate::World::add_articulations`]).
    #[error(
        "{count} copies of {links} links need about {bytes} bytes, more than can be allocated"
    )]
    TooLarge {
        /// Copies asked for.
        count: usize,
        /// Links per copy.
        links: usize,
        /// The estimate (`usize::MAX` if it overflows).
        bytes: usize,
    },
}

impl BuildError {
    pub(crate) fn field(link: &str, field: &'static str, reason: impl Into<String>) -> Self {
        BuildError::Field {
            link: link.to_owned(),
            field,
            reason: reason.into(),
        }
    }
}

/// Where in a run a step failed: the context every [`StepError`] but `InvalidDt` has.
/// Shown as `step 3 (t = 0.05 s)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepAt {
    /// Index of the step that failed (0 = the first step of the world).
    pub step: u64,
    /// Simulated time at the start of the failed step, in s.
    pub time: f64,
}

impl std::fmt::Display for StepAt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "step {} (t = {} s)", self.step, self.time)
    }
}

/// A step that could not be taken. The world keeps the state it had before the step.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum StepError {
    /// A quantity came out NaN or infinite.
    #[error("{at}: link \"{link}\": {quantity} is not finite ({value})")]
    NonFinite {
        /// Which step.
        at: StepAt,
        /// Name of the first link whose value is not finite.
        link: String,
        /// Index of that link's articulation ([`crate::ArticulationId::index`]).
        articulation: usize,
        /// Which quantity: `qdd`, `qd` or `q`.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A quantity exceeded its configured bound ([`crate::World::set_limits`]).
    #[error("{at}: link \"{link}\": |{quantity}| = {} exceeds the limit {limit}", value.abs())]
    LimitExceeded {
        /// Which step.
        at: StepAt,
        /// Name of the first link over the limit.
        link: String,
        /// Index of that link's articulation ([`crate::ArticulationId::index`]).
        articulation: usize,
        /// Which quantity: `qdd` or `qd`.
        quantity: &'static str,
        /// The offending value.
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// The implicit integrator's Newton iteration did not converge.
    #[error("{at}: implicit solve did not converge in {iterations} iterations (last update {residual:e})")]
    NotConverged {
        /// Which step.
        at: StepAt,
        /// Iterations taken.
        iterations: usize,
        /// Size of the last Newton update.
        residual: f64,
    },
    /// The adaptive integrator's substep shrank below what it can resolve.
    #[error("{at}: adaptive substep fell to {h:e} s")]
    StepTooSmall {
        /// Which step.
        at: StepAt,
        /// The substep size reached.
        h: f64,
    },
    /// The time step is not finite and positive.
    #[error("time step dt = {0}: must be finite and > 0")]
    InvalidDt(f64),
}

impl StepError {
    /// Which step failed (`None` for [`StepError::InvalidDt`], refused before any step).
    pub fn at(&self) -> Option<StepAt> {
        match self {
            StepError::NonFinite { at, .. }
            | StepError::LimitExceeded { at, .. }
            | StepError::NotConverged { at, .. }
            | StepError::StepTooSmall { at, .. } => Some(*at),
            StepError::InvalidDt(_) => None,
        }
    }
}

/// A state assignment that does not fit the articulation.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum StateError {
    /// The slice length does not match the articulation's coordinates (nq for `q`,
    /// nv for the others).
    #[error("{quantity}: expected {expected} values, got {got}")]
    Length {
        /// Which quantity was being set.
        quantity: &'static str,
        /// The articulation's dof count.
        expected: usize,
        /// The slice length given.
        got: usize,
    },
    /// A value is NaN or infinite.
    #[error("{quantity}[{index}]: not finite ({value})")]
    NonFinite {
        /// Which quantity was being set.
        quantity: &'static str,
        /// Index in dof order.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A value that must not be negative is.
    #[error("{quantity}: must be ≥ 0 (got {value})")]
    Negative {
        /// Which quantity was being set.
        quantity: &'static str,
        /// The value.
        value: f64,
    },
    /// A joint's quaternion is not of unit norm (to 1e-6).
    #[error("{quantity}[{index}..{}]: the quaternion [qx, qy, qz, qw] of joint \"{link}\" has norm {norm}, not 1", index + 4)]
    NotUnit {
        /// Which quantity was being set.
        quantity: &'static str,
        /// The joint's link.
        link: String,
        /// Index of the quaternion's first entry.
        index: usize,
        /// Its norm.
        norm: f64,
    },
    /// An id that names no articulation, or an entity that is not a moving link.
    #[error("{0}")]
    NotFound(String),
    /// A value out of its range for another reason (a joint limit's `lower > upper`).
    #[error("{quantity}: {message}")]
    Invalid {
        /// Which quantity was being set.
        quantity: &'static str,
        /// What is wrong with it.
        message: String,
    },
}
