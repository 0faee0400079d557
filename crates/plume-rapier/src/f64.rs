//! The reference in double precision: rapier3d-f64, the same precision as plume. This
//! is the build every comparison and benchmark uses; its types are re-exported at the
//! crate root.

/// The rapier build this module runs on (for reaching its types: bodies, multibodies).
pub use rapier3d_f64 as rapier;

/// rapier's scalar in this build.
pub type Real = f64;

/// The step of the probe [`RapierWorld::forward`] takes. rapier's implicit terms enter
/// its q̈ as `(M + h·K)⁻¹`, with K the velocity-product Jacobian plus damping; at this h
/// they change q̈ by under 1e-10 relative for joint speeds up to ~100 rad/s, far below
/// the 1e-6 the comparison asks for.
const PROBE_DT: f64 = 1e-12;

/// A rapier scalar as f64 (exact in both builds).
#[inline]
fn to_f64(x: Real) -> f64 {
    x
}

// The same file is compiled once per rapier build on purpose: this module supplies
// `rapier`, `Real` and the conversions it is written against.
#[allow(clippy::duplicate_mod)]
#[path = "engine/mod.rs"]
mod engine;

pub use engine::{LinkVelocity, RapierId, RapierWorld};
