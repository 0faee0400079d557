//! The reference in single precision: rapier3d (f32), the build most rapier users run.
//! Behind the `f32` cargo feature because it is a second full copy of rapier and parry
//! to compile. Same API as [`crate::f64`]; values cross into f32 on the way in and back
//! to f64 on the way out.

/// The rapier build this module runs on (for reaching its types: bodies, multibodies).
pub use rapier3d as rapier;

/// rapier's scalar in this build.
pub type Real = f32;

/// The step of the probe [`RapierWorld::forward`] takes: short enough that rapier's
/// implicit terms (`h·K` next to M) sit below f32's resolution of M (6e-8 relative).
const PROBE_DT: f64 = 1e-9;

/// A rapier scalar as f64 (exact in both builds).
#[inline]
fn to_f64(x: Real) -> f64 {
    f64::from(x)
}

// The same file is compiled once per rapier build on purpose: this module supplies
// `rapier`, `Real` and the conversions it is written against.
#[allow(clippy::duplicate_mod)]
#[path = "engine/mod.rs"]
mod engine;

pub use engine::{LinkVelocity, RapierId, RapierWorld};
